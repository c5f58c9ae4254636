#pragma once
/// @file
/// The torque-free asymmetric body of the accuracy study (the vehicle's mass
/// and inertia, spinning at 9.3 rad/s about body z with a small nutation),
/// and one 10 s run of it through Spinner's Simulator with RK4, h = 1e-4,
/// projecting the quaternion after every step. The run is computed once per
/// test binary and shared by the tests that need it.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "spinner/diagrams/simulator/runge_kutta4_integrator.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/physics/simbody_plant.h"

namespace spinner::physics::test {

inline RigidBodySpec VehicleBody() {
  RigidBodySpec body;
  body.mass_kg = 1.15;
  body.com_m.setZero();
  body.inertia_kg_m2 = Eigen::Vector3d(5.59e-3, 5.77e-3, 6.05e-3).asDiagonal();
  return body;
}

inline MultibodySpec VehicleSpec(bool gravity) {
  MultibodySpec spec;
  spec.AddFreeBody("body", VehicleBody());
  spec.set_gravity(gravity ? Eigen::Vector3d(0, 0, -9.81) : Eigen::Vector3d::Zero());
  return spec;
}

inline const Eigen::Vector3d kW0Body(0.3, -0.2, 9.3);  // rad/s, body frame
inline const Eigen::Vector3d kP0(0.5, -0.25, 1.0);      // m, world
inline const Eigen::Vector3d kV0(0.2, 0.1, 0.4);        // m/s, world
inline const Eigen::Quaterniond kQ0 =
    Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d(1, 2, 3).normalized()));

/// A context at the initial state, inputs fixed to zero.
inline std::unique_ptr<systems::Context> InitialContext(const SimbodyPlant& plant) {
  auto context = plant.CreateDefaultContext();
  plant.SetPose(context.get(), kP0, kQ0);
  plant.SetVelocity(context.get(), kQ0 * kW0Body, kV0);
  plant.get_force_input_port().FixValue(context.get(), Eigen::Vector3d::Zero());
  plant.get_torque_input_port().FixValue(context.get(), Eigen::Vector3d::Zero());
  return context;
}

/// Rotational kinetic energy, J, and angular momentum about the com in W,
/// kg m^2/s, computed here from the plant's outputs (com at Bo).
struct Invariants {
  double rotational_energy = 0;
  Eigen::Vector3d h_com_W = Eigen::Vector3d::Zero();
  double energy = 0;                                   ///< with translation
  Eigen::Vector3d h_origin_W = Eigen::Vector3d::Zero();  ///< about Wo
};

inline Invariants ComputeInvariants(const SimbodyPlant& plant, const systems::Context& context) {
  const RigidBodySpec body = VehicleBody();
  const Eigen::VectorXd pose = plant.get_pose_output_port().Eval(context);
  const Eigen::VectorXd vel = plant.get_velocity_output_port().Eval(context);
  const Eigen::Quaterniond q(pose[3], pose[4], pose[5], pose[6]);
  const Eigen::Vector3d p = pose.head<3>(), w_W = vel.head<3>(), v = vel.tail<3>();
  const Eigen::Vector3d w_B = q.conjugate() * w_W;
  Invariants inv;
  inv.rotational_energy = 0.5 * w_B.dot(body.inertia_kg_m2 * w_B);
  inv.h_com_W = q * (body.inertia_kg_m2 * w_B);
  inv.energy = inv.rotational_energy + 0.5 * body.mass_kg * v.squaredNorm();
  inv.h_origin_W = inv.h_com_W + body.mass_kg * p.cross(v);
  return inv;
}

struct Rk4Run {
  Eigen::VectorXd x_final;
  Invariants initial, final_;
  double max_energy_error = 0;        ///< relative, sampled every 1000 steps
  double max_momentum_error = 0;      ///< |h - h0| / |h0|
  double max_error_before_projection = 0;  ///< per-step quaternion drift
  double max_norm_error_after_projection = 0;
  double wall_s = 0;
};

/// Integrates 10 s with RK4 (h = 1e-4), projecting after every step.
inline Rk4Run RunRk4(bool gravity, double duration_s = 10.0, double h = 1e-4) {
  SimbodyPlant plant(VehicleSpec(gravity));
  systems::Simulator sim(plant, InitialContext(plant));
  sim.ResetIntegrator<systems::RungeKutta4Integrator>(h);
  sim.Initialize();
  Rk4Run run;
  run.initial = ComputeInvariants(plant, sim.get_context());
  const auto start = std::chrono::steady_clock::now();
  const long n = std::lround(duration_s / h);
  for (long k = 1; k <= n; ++k) {
    sim.AdvanceTo(static_cast<double>(k) * h);
    run.max_error_before_projection =
        std::max(run.max_error_before_projection, plant.CalcConstraintError(sim.get_context()));
    plant.ProjectState(&sim.get_mutable_context());
    run.max_norm_error_after_projection = std::max(run.max_norm_error_after_projection,
                                                   plant.CalcConstraintError(sim.get_context()));
    if (k % 1000 == 0 || k == n) {
      const Invariants inv = ComputeInvariants(plant, sim.get_context());
      const double e0 = gravity ? run.initial.rotational_energy : run.initial.energy;
      const double e = gravity ? inv.rotational_energy : inv.energy;
      const Eigen::Vector3d h0 = gravity ? run.initial.h_com_W : run.initial.h_origin_W;
      const Eigen::Vector3d hk = gravity ? inv.h_com_W : inv.h_origin_W;
      run.max_energy_error = std::max(run.max_energy_error, std::abs(e - e0) / e0);
      run.max_momentum_error = std::max(run.max_momentum_error, (hk - h0).norm() / h0.norm());
    }
  }
  run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  run.final_ = ComputeInvariants(plant, sim.get_context());
  run.x_final = sim.get_context().get_continuous_state_vector();
  return run;
}

/// The torque-free (no gravity) 10 s run, computed once.
inline const Rk4Run& TorqueFreeRun() {
  static const Rk4Run run = RunRk4(false);
  return run;
}

}  // namespace spinner::physics::test
