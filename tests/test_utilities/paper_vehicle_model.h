#pragma once
/// @file
/// The paper's vehicle (Table II, Eq. 5) as a vehicle::VehicleModel, written out for tests
/// that do not link the physics library (which builds the same from configs/spinner.yaml:
/// physics::MakeVehicleModel(physics::DefaultSpinnerParams())).

#include <Eigen/Core>

#include "spinner/vehicle/vehicle_model.h"

namespace spinner::testing {

inline vehicle::VehicleModel PaperVehicleModel() {
  vehicle::VehicleModel m;
  m.mass_kg = 1.15;
  m.gravity_m_s2 = 9.81;
  m.inertia_kg_m2 = Eigen::Vector3d(5.59e-3, 5.77e-3, 6.05e-3);
  m.drag_kg_s = Eigen::Vector3d(0.48, 0.50, 0.65);
  m.rotor_xy_m = {Eigen::Vector2d(0.125, 0.0), Eigen::Vector2d(-0.063, 0.108),
                  Eigen::Vector2d(-0.063, -0.108)};
  m.spin = Eigen::Vector3d(1.0, -1.0, -1.0);
  m.thrust_coeff_n_per_rpm2 = 1.41e-8;
  m.torque_coeff_m = 0.015;
  m.min_rpm = 0.0;
  m.max_rpm = 28000.0;
  m.motor_time_constant_s = 0.03;
  return m;
}

}  // namespace spinner::testing
