#pragma once
/// @file
/// For the Imu's tests: the samples of an Imu on a PrescribedSpin body, logged between
/// samples (the held value).

#include <vector>

#include <Eigen/Core>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/primitives/constant.h"
#include "spinner/systems/primitives/prescribed_spin.h"
#include "spinner/systems/primitives/vector_log.h"
#include "spinner/systems/sensors/imu.h"

namespace spinner::systems::testing {

inline /// imu_stamped samples [t; gyro; accel] of a run, one per IMU sample; rotor speeds `rpm` if
/// the IMU has the port.
std::vector<Eigen::Matrix<double, 7, 1>> RunStamped(const ImuParams& ip, const PrescribedSpinParams& bp, double t_end,
                                             const Eigen::Vector3d& rpm = Eigen::Vector3d::Zero()) {
  DiagramBuilder builder;
  auto* body = builder.AddNamedSystem<PrescribedSpin>("body", bp);
  auto* imu = builder.AddNamedSystem<Imu>("imu", ip);
  VectorLogOptions log_options;
  log_options.period = 1.0 / ip.rate_hz;
  log_options.offset = 0.5 / ip.rate_hz;  // between samples: the held value
  auto* log = builder.AddNamedSystem<VectorLog>("log", 7, log_options);
  builder.Connect(body->get_pose_output_port(), imu->get_pose_input_port());
  builder.Connect(body->get_velocity_output_port(), imu->get_velocity_input_port());
  builder.Connect(body->get_acceleration_output_port(), imu->get_acceleration_input_port());
  if (imu->has_rotor_speed_input_port()) {
    auto* rotors = builder.AddNamedSystem<Constant>("rotors", Eigen::VectorXd(rpm));
    builder.Connect(rotors->get_output_port(0), imu->get_rotor_speed_input_port());
  }
  builder.Connect(imu->get_imu_stamped_output_port(), log->get_input_port(0));
  auto diagram = builder.Build();
  Simulator sim(*diagram);
  sim.AdvanceTo(t_end);
  const VectorLogRecord& rec = log->GetLog(diagram->GetSubsystemContext(*log, sim.get_context()));
  std::vector<Eigen::Matrix<double, 7, 1>> out;
  for (int k = 0; k < rec.num_samples(); ++k) out.emplace_back(rec.value(k));
  return out;
}

/// Imu samples of a run: rows [gyro; accel] (imu_stamped without its stamp).
inline std::vector<Eigen::Matrix<double, 6, 1>> RunImu(const ImuParams& ip, const PrescribedSpinParams& bp,
                                                       double t_end) {
  std::vector<Eigen::Matrix<double, 6, 1>> out;
  for (const auto& y : RunStamped(ip, bp, t_end)) out.emplace_back(y.tail<6>());
  return out;
}

}  // namespace spinner::systems::testing
