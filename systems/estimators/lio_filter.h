#pragma once
/// @file
/// LioFilter: LiDAR-inertial odometry by an iterated error-state Kalman filter, in the
/// manner of FAST-LIO2 -- the estimator's mathematics, free of ports and contexts (the block
/// around it is lidar_inertial_odometry.h).
///
/// ## Pipeline
/// @code
///   IMU sample  --> ImuIntegrator (imu_propagation.h: 3rd-order propagation, covariance,
///                   the pose at every sample)
///   LiDAR frame --> wait until the IMU has reached the frame's end; the update time t_u is
///                   the first IMU sample at or after it
///               --> Deskewer (deskew.h): each point into L(t_u) with the IMU poses at its own time
///               --> VoxelDownsampler (voxel_downsample.h): range gate, one point per leaf
///               --> iterated update against the VoxelMap (voxel_map.h), point-to-plane
///               --> the points, in W with the updated pose, into the map
/// @endcode
/// The first frame after initialization builds the map at the initial pose (no update).
///
/// ## Iterated update (FAST-LIO2's, in information form)
/// For a downsampled point p_L (in L at t_u), with X_IL the LiDAR's mount in I and the
/// iterate x_j (prior x^ = the propagated state, covariance P):
/// @code
///   p_I = X_IL p_L,   p_W = R_j p_I + p_j
///   q_1..5 = the 5 nearest map points (all within max_neighbor_distance_m), plane n.q + d = 0
///            fitted to them (rejected if any q_i is more than plane_threshold_m off it)
///   z    = n . p_W + d,    accepted if |z| <= residual_gate_m sqrt(|p_L|)    (FAST-LIO2's
///          "s > 0.9" test: farther points may miss by more)
///   H    = [n^T, 0, -n^T R_j [p_I]x, 0, 0, 0]          (18 columns: dp, dv, dtheta, dbg, dba, dg)
/// @endcode
/// With S = H^T H / sigma^2 and g = H^T z / sigma^2 summed over the accepted points and
/// e = x_j [-] x^, the Gauss-Newton step of  1/2 |x [-] x^|^2_P^-1 + 1/2 sum z^2 / sigma^2  is
/// @code
///   (P^-1 + S) delta = -(g + P^-1 e)   <=>   (I + P S) delta = -(P g + e)      (no P^-1 needed)
///   x_j+1 = x_j [+] delta;    stop when |delta_p| and |delta_theta| < convergence_eps, or after
///   max_iterations;    P+ = (I + P S)^-1 P  (= (I - K H) P), symmetrized.
/// @endcode
/// Neighbours are searched on the first iteration, and again after any step larger than
/// research_step_m (m or rad): a small step leaves every point near its plane's
/// neighbourhood, so later iterations re-linearize the residuals on the same planes (half the
/// cost of searching each time, as FAST-LIO2's "converge" flag does).
/// (FAST-LIO2 also multiplies by the Jacobian of [-] at x_j in e; it is I to first order and
/// left out.) sigma defaults to FAST-LIO2's LASER_POINT_COV = 0.001 m^2.
///
/// ## Health of a frame
/// points in, after the range gate and downsampling, matched (accepted residuals),
/// iterations, residual RMS, the degeneracy -- the smallest eigenvalue of the position block
/// of H^T H over the matched count (1 for points on three orthogonal planes in equal
/// shares, 1/3 each... 0 along a corridor's axis) -- and the wall time of the frame.
///
/// ## Initialization
/// Known pose: InitializeKnownPose (the state and its covariance at the first sample).
/// Rest: AddImu collects `rest_samples` samples; the mean specific force gives roll and pitch
/// (yaw 0) and |g|, the mean rate the gyro bias; position `rest_position_W`, velocity 0.
///
/// Allocation: buffers are reserved at construction and reused; after the first frames
/// (which grow them to the frame size) a frame allocates only what the map's growth needs.

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "spinner/systems/estimators/deskew.h"
#include "spinner/systems/estimators/imu_propagation.h"
#include "spinner/systems/estimators/plane_fit.h"
#include "spinner/systems/estimators/voxel_downsample.h"
#include "spinner/systems/estimators/voxel_map.h"
#include "spinner/systems/sensors/point_cloud.h"

namespace spinner::systems::estimators {

struct LioParams {
  /// The LiDAR's point-cloud frame L in the IMU frame I.
  Eigen::Isometry3d X_IL = Eigen::Isometry3d::Identity();
  /// The filter's IMU noise model (may be looser than the sensor's).
  ImuNoiseDensities imu_noise{1e-4, 2e-3, 2e-5, 2e-4};
  // --- Frame preprocessing ---
  double scan_leaf_m = 0.3;
  double min_range_m = 0.4;
  double max_range_m = 40.0;
  // --- Map ---
  VoxelMapParams map;
  /// Points farther than this from the vehicle are removed after each frame (bounded memory).
  double map_radius_m = 60.0;
  // --- Update ---
  int max_iterations = 4;
  double convergence_eps = 1e-3;          ///< m and rad
  double research_step_m = 0.05;          ///< a step above this (m or rad) searches the neighbours again
  int num_neighbors = 5;
  double max_neighbor_distance_m = 1.0;   ///< the k-th neighbour must be this near
  double plane_threshold_m = 0.1;
  double residual_gate_m = 0.111;         ///< |z| <= gate sqrt(|p_L|)  (FAST-LIO2: 1 - 0.9 |z| / sqrt(r) > 0.9)
  double point_sigma_m = 0.0316;          ///< sqrt(0.001)
  int min_matched_points = 20;            ///< fewer: the frame is not used to update (only mapped if mapping)
  // --- Initialization ---
  int rest_samples = 100;
  Eigen::Vector3d rest_position_W = Eigen::Vector3d::Zero();
  /// 1-sigma of the initial state (per axis): p, v, theta, b_g, b_a, g.
  double init_sigma_p = 1e-3, init_sigma_v = 0.05, init_sigma_theta = 2e-3;
  double init_sigma_bg = 5e-3, init_sigma_ba = 0.1, init_sigma_g = 1e-4;
  int reserve_points = 24000;
};

struct LioFrameStats {
  std::int64_t frame_index = -1;
  double time_s = 0.0;            ///< the update time t_u
  int points_in = 0;
  int points_downsampled = 0;
  int points_matched = 0;
  int iterations = 0;
  bool updated = false;           ///< false: the first frame, or too few matches
  double residual_rms_m = 0.0;
  double degeneracy = 0.0;
  double wall_ms = 0.0;
  std::size_t map_points = 0;
  std::size_t map_bytes = 0;
};

class LioFilter {
 public:
  /// Throws std::invalid_argument naming the parameter if one is out of range.
  explicit LioFilter(const LioParams& params = {});

  const LioParams& params() const { return params_; }

  /// Starts from a known state at the time of `sample` (which is consumed).
  void InitializeKnownPose(const NominalState& x, const ImuSample& sample);
  /// The initial covariance from the params' sigmas.
  ErrorCovariance InitialCovariance() const;

  bool initialized() const { return initialized_; }
  /// Propagates to the sample (or collects it for the rest initialization). Samples at or
  /// before the current time are ignored (returns false). Throws std::invalid_argument naming
  /// a non-finite field.
  bool AddImu(const ImuSample& sample);

  /// True if `frame` can be processed now: initialized and the IMU has reached its end.
  bool CanProcess(const PointCloud& frame) const;
  /// Runs the pipeline (file comment) on `frame`. Throws std::logic_error unless
  /// CanProcess(frame). A frame whose first point is older than the IMU poses kept (it came
  /// too late) is skipped: counted in frames_skipped(), stats with updated = false.
  const LioFrameStats& ProcessFrame(const PointCloud& frame);

  const NominalState& state() const { return imu_.state(); }
  const ErrorCovariance& covariance() const { return imu_.covariance(); }
  double time() const { return imu_.time(); }
  /// The last IMU sample (its rates, bias-corrected, are the body rates of the estimate).
  const ImuSample& last_sample() const { return last_; }
  const VoxelMap& map() const { return map_; }
  const LioFrameStats& last_frame() const { return stats_; }
  /// The last frame mapped (a skipped frame is not), de-skewed to its update time t_u, in L
  /// (all its returns); the pose X_WL it was mapped at; its frame index (-1 before the first)
  /// and t_u.
  const PointCloud& last_deskewed() const { return deskewed_; }
  const Eigen::Isometry3d& last_X_WL() const { return last_X_WL_; }
  std::int64_t last_mapped_frame_index() const { return last_mapped_index_; }
  double last_mapped_time_s() const { return last_mapped_time_s_; }
  std::int64_t frames_processed() const { return frames_processed_; }
  std::int64_t frames_skipped() const { return frames_skipped_; }

 private:
  void InitializeFromRest();
  /// Fills the normal equations at x for the current points; returns the matched count.
  /// With `search`, each point's plane comes from a new neighbour search (and is kept);
  /// without, the planes of the last search are reused (only the residuals move).
  int Linearize(const NominalState& x, bool search, Eigen::Matrix<double, 6, 6>* HtH,
                Eigen::Matrix<double, 6, 1>* Htz, double* sum_z2);

  LioParams params_;
  ImuIntegrator imu_;
  Deskewer deskewer_;
  VoxelDownsampler downsampler_;
  VoxelMap map_;
  bool initialized_ = false;
  bool map_empty_ = true;
  ImuSample last_;
  bool has_last_ = false;
  std::vector<ImuSample> rest_;
  PointCloud deskewed_;
  Eigen::Isometry3d last_X_WL_ = Eigen::Isometry3d::Identity();
  std::int64_t last_mapped_index_ = -1;
  double last_mapped_time_s_ = 0.0;
  std::vector<Eigen::Vector3f> points_L_;
  std::vector<Eigen::Vector3f> points_W_;
  std::vector<MapNeighbor> neighbors_;
  std::vector<Plane> planes_;          ///< per downsampled point, from the last search
  std::vector<std::uint8_t> has_plane_;
  LioFrameStats stats_;
  std::int64_t frames_processed_ = 0;
  std::int64_t frames_skipped_ = 0;
  std::int64_t last_frame_index_ = -1;
};

}  // namespace spinner::systems::estimators
