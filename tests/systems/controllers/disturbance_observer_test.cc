#include "spinner/systems/controllers/disturbance_observer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Geometry>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/integrator_factory.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/physics/spinner_plant.h"
#include "spinner/systems/framework/state.h"
#include "spinner/vehicle/body_state.h"
#include "spinner/systems/primitives/constant.h"
#include "tests/test_utilities/expect_message.h"
#include "tests/test_utilities/paper_vehicle_model.h"

namespace spinner::systems {
namespace {

using Eigen::Vector3d;
using ::spinner::testing::MessageOf;
using ::spinner::testing::PaperVehicleModel;

Eigen::VectorXd State(const Eigen::Quaterniond& q, const Vector3d& v) {
  vehicle::BodyState s;
  s.q_WB = q;
  s.v_W = v;
  return s.ToVector();
}

void Step(const DisturbanceObserver& o, Context* c) {
  DiscreteValues next = c->get_discrete_state();
  o.periodic_events().at(0).discrete(*c, &next);
  c->get_mutable_discrete_state().get_mutable_vector(0) = next.get_vector(0);
}

// The truth the observer is checked against is not its own formula: a SpinnerPlant reduced to
// the paper's model (Eqs. 2-6: no plates, rotor drag, inflow, gyroscopics or ground) with an
// isotropic drag D = d I, integrated by Simbody and read through the plant's own accelerometer
// port, in a constant wind w. The wind's drag d w is then the one force the observer's model
// (drag -R D R^T v of still air) does not have, the same in W whatever the attitude: the
// observer must find d w / m, approached as the closed-form step response of a first-order low
// pass of cutoff f_c sampled at rate_hz: after n updates, (1 - exp(-n / (rate_hz tau))) d w / m,
// tau = 1 / (2 pi f_c). The vehicle tumbles on purpose (unequal rotor speeds, a tilted start
// with roll, pitch and yaw rates and a velocity) so that the attitude, the thrust direction and
// the drag all change while the push stays constant.
constexpr double kIsotropicDragKgS = 0.5;

physics::SpinnerParams PaperModelWithIsotropicDrag() {
  physics::SpinnerParams v = physics::DefaultSpinnerParams();
  v.rotor_drag = false;
  v.inflow_correction = false;
  v.plates_enabled = false;
  v.ground_enabled = false;
  v.rotor_gyroscopics = false;
  v.drag_kg_s = Vector3d::Constant(kIsotropicDragKgS);
  return v;
}

struct WindFlight {
  std::vector<double> t_s;              // the sample times, n / rate_hz
  std::vector<Vector3d> disturbance;    // the observer's output after n updates
  std::vector<double> updates;          // its count of updates then
  std::vector<double> tilt_rad;         // the vehicle's tilt then
};

WindFlight FlyInWind(const Vector3d& wind_m_s, double duration_s) {
  const physics::SpinnerParams vehicle = PaperModelWithIsotropicDrag();
  const DisturbanceObserverParams op;  // the default filter; its model is the vehicle's own
  DiagramBuilder builder;
  auto* plant = builder.AddNamedSystem<physics::SpinnerPlant>("plant", vehicle);
  const Vector3d rpm = vehicle.CalcHoverRpm().cwiseProduct(Vector3d(1.02, 0.99, 1.0));
  auto* motors = builder.AddNamedSystem<Constant>("rpm_cmd", rpm);
  auto* wind = builder.AddNamedSystem<Constant>("wind", wind_m_s);
  auto* observer =
      builder.AddNamedSystem<DisturbanceObserver>("observer", physics::MakeVehicleModel(vehicle), op);
  builder.Connect(motors->get_output_port(0), plant->get_rpm_cmd_input_port());
  builder.Connect(wind->get_output_port(0), plant->get_wind_input_port());
  builder.Connect(plant->get_state_output_port(), observer->get_state_input_port());
  builder.Connect(plant->get_specific_force_output_port(), observer->get_specific_force_input_port());
  builder.Connect(plant->get_rotor_rpm_output_port(), observer->get_rpm_meas_input_port());
  auto diagram = builder.Build();
  Simulator sim(*diagram);
  physics::SpinnerState x0;
  x0.p_W = Vector3d(0, 0, 20);
  x0.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(0.25, Vector3d(1, 2, 0).normalized()));
  x0.v_W = Vector3d(1.0, -0.5, 0.3);
  x0.w_B = Vector3d(0.4, -0.3, 9.0);
  x0.rotor_rpm = rpm;
  plant->SetSpinnerState(&diagram->GetMutableSubsystemContext(*plant, &sim.get_mutable_context()), x0);
  IntegratorConfig config;
  config.step = 1e-3;
  sim.set_integrator(MakeIntegrator("rk4", config));
  sim.Initialize();
  WindFlight f;
  const int n_end = static_cast<int>(std::lround(duration_s * op.rate_hz));
  for (int n = 1; n <= n_end; ++n) {
    const double t = n / op.rate_hz;
    sim.AdvanceTo(t);  // the updates at 0, 1/rate_hz, ..., (n - 1)/rate_hz: n of them
    const Context& oc = diagram->GetSubsystemContext(*observer, sim.get_context());
    f.t_s.push_back(t);
    f.disturbance.push_back(observer->get_disturbance_output_port().Eval(oc));
    f.updates.push_back(observer->get_status_output_port().Eval(oc)[0]);
    const physics::SpinnerState st =
        plant->GetSpinnerState(diagram->GetSubsystemContext(*plant, sim.get_context()));
    f.tilt_rad.push_back(std::acos(std::clamp((st.q_WB * Vector3d::UnitZ()).z(), -1.0, 1.0)));
  }
  return f;
}

TEST(DisturbanceObserverTest, InStillAirATumblingVehicleOfItsModelHasNoDisturbance) {
  const WindFlight f = FlyInWind(Vector3d::Zero(), 1.0);
  double max_d = 0.0, max_tilt = 0.0;
  for (size_t k = 0; k < f.t_s.size(); ++k) {
    max_d = std::max(max_d, f.disturbance[k].norm());
    max_tilt = std::max(max_tilt, f.tilt_rad[k]);
  }
  EXPECT_GT(max_tilt, 0.3);  // it did tumble
  // m/s^2: the plant's accelerometer at each state against the model, to rounding (measured 2.5e-15).
  EXPECT_LT(max_d, 1e-10);
}

TEST(DisturbanceObserverTest, AConstantWindIsFoundAsItsDragOverMassWithTheCutoffsTimeConstant) {
  const Vector3d wind(3.0, -1.5, 0.8);
  const WindFlight f = FlyInWind(wind, 1.5);
  const physics::SpinnerParams vehicle = PaperModelWithIsotropicDrag();
  const DisturbanceObserverParams p;
  const Vector3d push = kIsotropicDragKgS * wind / vehicle.mass_kg;  // m/s^2, W
  const double tau = 1.0 / (2.0 * M_PI * p.cutoff_hz);
  double max_error = 0.0, max_tilt = 0.0;
  for (size_t k = 0; k < f.t_s.size(); ++k) {
    const double n = static_cast<double>(k + 1);
    ASSERT_EQ(f.updates[k], n);
    const Vector3d expected = push * (1.0 - std::exp(-n / (p.rate_hz * tau)));
    max_error = std::max(max_error, (f.disturbance[k] - expected).norm());
    max_tilt = std::max(max_tilt, f.tilt_rad[k]);
  }
  EXPECT_GT(max_tilt, 0.3);
  // Measured 3e-15 m/s^2 (of a 1.5 m/s^2 push): the observer and the plant agree to rounding.
  EXPECT_LT(max_error, 1e-10 * push.norm());
  // One time constant after the start (n = tau rate_hz updates) it holds 1 - 1/e of the push.
  const size_t at_tau = static_cast<size_t>(std::lround(tau * p.rate_hz)) - 1;
  EXPECT_NEAR(f.disturbance[at_tau].dot(push) / push.squaredNorm(), 1.0 - std::exp(-1.0), 0.005);
}

TEST(DisturbanceObserverTest, NonFiniteInputIsHeldAndCountedAndTheLimitHolds) {
  const vehicle::VehicleModel m = PaperVehicleModel();
  DisturbanceObserverParams p;
  p.max_accel_m_s2 = 2.0;
  const DisturbanceObserver o(m, p);
  auto context = o.CreateDefaultContext();
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  const Vector3d rpm = Vector3d::Zero();
  o.get_state_input_port().FixValue(context.get(), State(q, Vector3d::Zero()));
  // Level, at rest and with the rotors stopped the model has no force: an accelerometer that
  // reads 50 m/s^2 along x_B measures a push of 50 m/s^2 along x_W, far over the limit.
  o.get_specific_force_input_port().FixValue(context.get(), Vector3d(50, 0, 0));
  o.get_rpm_meas_input_port().FixValue(context.get(), rpm);
  for (int k = 0; k < 3000; ++k) Step(o, context.get());
  EXPECT_NEAR(o.get_disturbance_output_port().Eval(*context).norm(), 2.0, 1e-12);
  const Eigen::VectorXd held = o.get_disturbance_output_port().Eval(*context);
  o.get_rpm_meas_input_port().FixValue(context.get(), Vector3d(NAN, 0, 0));
  Step(o, context.get());
  EXPECT_EQ(o.get_disturbance_output_port().Eval(*context), held);
  const Eigen::VectorXd status = o.get_status_output_port().Eval(*context);
  EXPECT_EQ(status[0], 3001);
  EXPECT_EQ(status[1], 1);
}

TEST(DisturbanceObserverTest, BadParamsAreNamed) {
  const vehicle::VehicleModel m = PaperVehicleModel();
  DisturbanceObserverParams p;
  p.cutoff_hz = 150.0;
  EXPECT_NE(MessageOf([&] { DisturbanceObserver o(m, p); }).find("DisturbanceObserverParams: cutoff_hz"),
            std::string::npos);
  vehicle::VehicleModel bad = m;
  bad.mass_kg = -1;
  EXPECT_NE(MessageOf([&] { DisturbanceObserver o(bad); }).find("VehicleModel: mass_kg"), std::string::npos);
  bad = m;
  bad.drag_kg_s.x() = NAN;
  EXPECT_NE(MessageOf([&] { DisturbanceObserver o(bad); }).find("VehicleModel: drag_kg_s"), std::string::npos);
}

}  // namespace
}  // namespace spinner::systems
