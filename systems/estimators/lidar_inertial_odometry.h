#pragma once
/// @file
/// LidarInertialOdometry: the LioFilter (lio_filter.h) as a block, with the estimate in the
/// flight stack's terms.
///
/// @code
///                          +------------------------+--> state [13]   p_WB, q_WB (w,x,y,z), v_W, w_B
///   imu_stamped [7] ------>|                        |    (the body B's estimate at the IMU rate)
///   (t, gyro, accel in I)  | LidarInertialOdometry  |--> health [14]  (kHealth* below)
///   point_cloud ---------->|                        |--> biases [6]   b_g (rad/s), b_a (m/s^2), in I
///   (PointCloud, in L)     |                        |--> registered_frame  RegisteredFrameHandle
///                          +------------------------+    (the last frame, de-skewed, in W)
/// @endcode
/// A periodic discrete update at update_rate_hz (at least the IMU's rate) reads imu_stamped;
/// a sample newer than the last one is added to the filter (propagation). When the input
/// frame is new and the IMU has reached its end, the frame is processed in the same update
/// (de-skew, iterated update, map). A frame whose first point is older than the kept IMU
/// poses (it came too late) is skipped and counted. Outputs depend on state only.
///
/// The filter estimates the IMU's frame I; the outputs are B's, through the IMU's mount X_BI
/// and the bias-corrected rate of the last sample w_I = w_m - b_g:
/// @code
///   R_WB = R_WI R_BI^T,   w_B = R_BI w_I,   p_WB = p_WI - R_WB p_BI,   v_WB = v_WI - (R_WB w_B) x (R_WB p_BI)
/// @endcode
/// Initialization: with `initial_state` (a [13] body state at the first IMU sample, e.g. the
/// start of a mission, which defines the map's frame) the filter starts there at the first
/// sample; without it (empty), from rest (LioParams::rest_samples). Before initialization
/// the state output holds `initial_state` (or the rest position, level) and health's
/// initialized flag is 0.
///
/// registered_frame (registered_frame.h) is the last processed frame's returns, all of them,
/// de-skewed to its update time and placed in W by the estimate the filter mapped it with, with
/// the LiDAR's origin then; null before the first frame. It is made once per frame, when the
/// port is first evaluated after it (a diagram that does not read it pays nothing), and shared:
/// reading it copies nothing.
///
/// The filter (its map of up to ~100k points) lives in a per-context workspace, not in the
/// context's state: copying it at every IMU step would cost more than the filter. `filter()`
/// gives it (for the map as PLY, and tests).

#include <memory>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "spinner/systems/estimators/lio_filter.h"
#include "spinner/systems/estimators/registered_frame.h"
#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems::estimators {

struct LidarInertialOdometryParams {
  LioParams filter;
  /// The IMU's frame I in the body frame B.
  Eigen::Quaterniond q_BI = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_BI_m = Eigen::Vector3d::Zero();
  double update_rate_hz = 200.0;
  /// After the IMU's sample at the same instant (an update at the sample's time would read
  /// the sample before: one IMU period of lag, 2.7 deg of yaw at 9.3 rad/s).
  double update_offset_s = 0.001;
  /// [13] p_WB, q_WB, v_W, w_B at the first IMU sample; empty: initialize from rest.
  Eigen::VectorXd initial_state;
};

/// health's layout.
enum LioHealthIndex {
  kHealthInitialized = 0,  ///< 1 once the filter runs
  kHealthFrames,           ///< frames processed
  kHealthSkippedFrames,    ///< frames that came too late
  kHealthFrameIndex,       ///< of the last frame processed (-1 before)
  kHealthPointsIn,
  kHealthPointsDownsampled,
  kHealthPointsMatched,
  kHealthIterations,
  kHealthUpdated,          ///< 1 if the last frame updated the state
  kHealthResidualRms,      ///< m
  kHealthDegeneracy,       ///< LioFrameStats::degeneracy
  kHealthWallMs,           ///< wall time of the last frame
  kHealthMapPoints,
  kHealthMapBytes,
  kHealthSize
};

class LidarInertialOdometry final : public LeafSystem {
 public:
  /// Throws std::invalid_argument naming the parameter (LioFilter's, or a bad rate,
  /// mount or initial_state).
  explicit LidarInertialOdometry(const LidarInertialOdometryParams& params = {});

  const LidarInertialOdometryParams& params() const { return params_; }

  const InputPort& get_imu_input_port() const { return get_input_port(0); }
  const InputPort& get_point_cloud_input_port() const { return get_input_port(1); }
  const OutputPort& get_state_output_port() const { return get_output_port(0); }
  const OutputPort& get_health_output_port() const { return get_output_port(1); }
  const OutputPort& get_biases_output_port() const { return get_output_port(2); }
  const OutputPort& get_registered_frame_output_port() const { return get_output_port(3); }

  /// The filter of `context` (this system's context).
  const LioFilter& filter(const Context& context) const;

  /// The I-frame nominal state for a body state [13] (the initialization's conversion).
  NominalState ImuStateFromBody(const Eigen::Ref<const Eigen::VectorXd>& x_B) const;

  struct Workspace;  // .cc

 private:
  void Update(const Context& context, DiscreteValues* next) const;
  void CalcState(const Context& context, Eigen::VectorXd* y) const;
  void CalcRegisteredFrame(const Context& context, RegisteredFrameHandle* frame) const;
  void CalcHealth(const Context& context, Eigen::VectorXd* y) const;
  void CalcBiases(const Context& context, Eigen::VectorXd* y) const;

  LidarInertialOdometryParams params_;
  int workspace_ = -1;
};

}  // namespace spinner::systems::estimators
