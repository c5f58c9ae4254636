#include "examples/support/fcu_frame_loop.h"

#include "spinner/systems/hardware/udp_transport.h"

namespace spinner::examples {

FcuFrameLoop::FcuFrameLoop(systems::RealtimeExecutor* executor, const systems::Diagram& diagram,
                           const diagrams::HardwareVehicle& v, const diagrams::FlightStack& stack) {
  systems::Context& root = executor->get_mutable_context();
  systems::Context* imu_context = &diagram.GetMutableSubsystemContext(*v.imu, &root);
  systems::Context* indi_context = stack.indi ? &diagram.GetMutableSubsystemContext(*stack.indi, &root) : nullptr;
  const systems::Context* motor_context = &diagram.GetSubsystemContext(*v.motors, root);
  const auto handler = [this, v, stack, imu_context, indi_context, motor_context](systems::Context&) {
    systems::RunDiscreteUpdateNow(imu_context, [&](const systems::Context& ctx, systems::DiscreteValues* next) {
      v.imu->Update(ctx, next);
    });
    const double count = v.imu->get_sample_count_output_port().Eval(*imu_context)[0];
    if (count > imu_samples_) {
      imu_samples_ = count;
      if (indi_context != nullptr) {
        systems::RunDiscreteUpdateNow(indi_context, [&](const systems::Context& ctx, systems::DiscreteValues* next) {
          stack.indi->Update(ctx, next);
        });
      }
      v.motors->SendCommand(*motor_context);
    }
    notifier_->Acknowledge();
  };
  const int id = executor->AddMessageHandler(handler);
  notifier_ = std::make_unique<systems::FdNotifier>(
      static_cast<const systems::hardware::UdpTransport&>(v.link->transport()).fd(), executor, id);
}

FcuFrameLoop::~FcuFrameLoop() = default;

}  // namespace spinner::examples
