#pragma once
/// @file
/// The LIO's test rig: a PrescribedSpin body carrying the simulated Mid-360 (its default mount
/// on SPINNER: 15 deg tilt, 8 cm above the CoM) and the Mid-360's IMU (its default noise
/// model, seed 7), feeding a LidarInertialOdometry told the nominal mounts. With known_start
/// the LIO starts at the body's initial state (which defines the map's frame); without, from
/// rest at the IMU's true position.

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/physics/scene.h"
#include "spinner/systems/estimators/lidar_inertial_odometry.h"
#include "spinner/systems/primitives/prescribed_spin.h"
#include "spinner/systems/sensors/imu.h"
#include "spinner/systems/sensors/lidar.h"
#include "spinner/vehicle/body_state.h"

namespace spinner::testing {

struct LioRig {
  const systems::PrescribedSpin* body = nullptr;
  const systems::Lidar* lidar = nullptr;
  const systems::Imu* imu = nullptr;
  const systems::estimators::LidarInertialOdometry* lio = nullptr;
};

inline LioRig AddLioRig(systems::DiagramBuilder* builder, const physics::Scene& scene,
                        const systems::PrescribedSpinParams& bp, bool known_start) {
  using namespace spinner::systems;
  LidarParams lp;
  ImuParams ip;
  ip.seed = 7;
  SetMid360ImuMount(lp.p_BS_m, lp.q_BS, &ip);
  estimators::LidarInertialOdometryParams op;
  op.q_BI = ip.q_BI;
  op.p_BI_m = ip.p_BI_m;
  const Eigen::Isometry3d X_BI = Eigen::Translation3d(ip.p_BI_m) * ip.q_BI;
  const Eigen::Isometry3d X_BS = Eigen::Translation3d(lp.p_BS_m) * lp.q_BS;
  op.filter.X_IL = X_BI.inverse(Eigen::Isometry) * X_BS;
  op.filter.rest_position_W = bp.p0_m + Eigen::AngleAxisd(bp.yaw0_rad, Eigen::Vector3d::UnitZ()) * ip.p_BI_m;
  if (known_start) {
    vehicle::BodyState x0;
    x0.p_W = bp.p0_m;
    x0.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(bp.yaw0_rad, Eigen::Vector3d::UnitZ()));
    x0.v_W = bp.v0_m_s;
    x0.w_B.z() = bp.yaw_rate_rad_s;
    op.initial_state = x0.ToVector();
  }
  LioRig rig;
  auto* body = builder->AddNamedSystem<PrescribedSpin>("body", bp);
  auto* lidar = builder->AddNamedSystem<Lidar>("lidar", scene, lp);
  auto* imu = builder->AddNamedSystem<Imu>("imu", ip);
  auto* lio = builder->AddNamedSystem<estimators::LidarInertialOdometry>("lio", op);
  builder->Connect(body->get_pose_output_port(), lidar->get_pose_input_port());
  builder->Connect(body->get_pose_output_port(), imu->get_pose_input_port());
  builder->Connect(body->get_velocity_output_port(), imu->get_velocity_input_port());
  builder->Connect(body->get_acceleration_output_port(), imu->get_acceleration_input_port());
  builder->Connect(imu->get_imu_stamped_output_port(), lio->get_imu_input_port());
  builder->Connect(lidar->get_point_cloud_output_port(), lio->get_point_cloud_input_port());
  rig.body = body;
  rig.lidar = lidar;
  rig.imu = imu;
  rig.lio = lio;
  return rig;
}

}  // namespace spinner::testing
