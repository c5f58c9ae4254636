#pragma once
/// @file
/// Lidar: a Livox Mid-360 ray-cast into a Scene, every point from the pose the
/// sensor had when it was fired.
///
/// @code
///                                             +-------+
///   pose [7] p_WB (m, W), q_WB (w,x,y,z) ---->| Lidar |---> point_cloud  (abstract PointCloud:
///                                             +-------+     the last complete frame)
/// @endcode
/// Frames: W world, B the body whose pose is the input, S the sensor (the
/// Mid-360's point-cloud frame: z_S its rotation axis, x_S its forward).
/// X_BS, the mount, is a parameter: by default the paper's 15 deg tilt, a
/// rotation about y_B that points x_S 15 deg below the horizontal. The sensor is cast from
/// its true mount X_BS() = X_BS_nominal (Exp(extrinsic_error_rad), extrinsic_error_m): the
/// housing off its nominal place by a rotation and a translation expressed in S (0 by
/// default). Whoever uses the points with the nominal mount (an estimator, which is not told
/// the error) sees them displaced by the error.
/// The output depends on state only (no direct feedthrough).
///
/// ## Scan pattern (designed here; the Mid-360's own is proprietary)
/// Pulses are fired at a constant rate (200 kHz), pulse n at t_n = n / rate,
/// by lines l = n mod 4 in turn. A scan head turns about z_S at f_h = 20 rev/s;
/// each line's elevation swings sinusoidally across the field of view at
/// f_e = 1372.36 Hz, the four lines a quarter period apart:
///   azimuth_n   = 2 pi f_h t_n
///   elevation_n = e_c + e_a sin(2 pi (f_e t_n + l / 4)),
///   e_c = (e_max + e_min) / 2, e_a = (e_max - e_min) / 2  (-7 .. 52 deg),
///   d_S = (cos el cos az, cos el sin az, sin el).
/// f_e / f_h = 68.618... is irrational (68 + the golden ratio's fraction), so
/// each head revolution's elevation phase is shifted by 0.618 of a period
/// against the last: the pattern never repeats, and the gaps between the
/// swings of one frame are filled by the next ones. Coverage of the field of
/// view's 1-degree cells grows from 62 % in one frame (0.1 s) to 86 % in
/// 0.2 s, 99.5 % in 0.4 s and 100 % in 0.9 s (tests/systems/sensors/lidar_test.cc). The
/// sinusoid dwells at the field of view's edges, so every azimuth reaches
/// -7 and 52 deg within a frame (the per-direction vertical FoV of a static
/// sensor is 58.99 deg in examples/fov.cc). The phases at the start of each
/// 256-pulse chunk are 64-bit fixed-point counters (phase = n * increment mod
/// 2^64), exact however long the run; within a chunk they advance in float
/// and sin/cos are branch-free polynomials (so the loop vectorizes), good to
/// ~1e-7 rad. CalcBeamDirection gives the very same bits.
///
/// ## Frames and motion
/// Frame k holds the pulses fired in [k T, (k+1) T), T = 1 / frame_rate_hz
/// (20,000 pulses); it is cast at t = (k+1) T, by a periodic unrestricted
/// update, and is the output until the next one (an empty frame with
/// frame_index -1 before the first). The input pose is sampled by a periodic
/// discrete update at pose_sample_rate_hz (default 200 Hz) into a history in
/// the discrete state; at the frame's end the current input is its last
/// sample. Pulse n at time t between samples t_j and t_j+1 (s = (t - t_j)/h)
/// is cast from the sensor pose
///   R_WS(t) = R_j Exp(s log(R_j^T R_j+1))         (R_j = R_WS(t_j): the geodesic)
///   o_W(t)  = (1 - s) o_j + s o_j+1               (sensor origin, W)
/// i.e. constant body rates and constant velocity within each interval. For
/// a body spinning at a constant rate the rotation is exact; the origin of a
/// sensor offset rho from the spin axis is off its circle by at most
/// rho (omega h)^2 / 8 (3e-5 m for 0.11 m at 9.3 rad/s and 200 Hz). For a
/// general motion the errors are those of the interpolation, ~alpha h^2 / 8
/// in rotation and a h^2 / 8 in position (1e-5 rad and 3e-5 m at 10 rad/s^2,
/// 10 m/s^2 and 200 Hz). A frame whose history is incomplete (the simulation
/// started mid-frame) is skipped.
///
/// ## Returns
/// The closest hit of the ray (physics::Scene) at range r with surface
/// reflectivity rho (the mesh's) and incidence angle theta is detected if
///   r >= range_min_m  and  rho cos(theta) (r_ref / r)^4 >= rho_ref
/// (r_ref = range_max_m = 40 m at rho_ref = 10 %: the Mid-360's 40 m at 10 %
/// gives 67 m at 80 %, against the datasheet's 70 m), and then dropped with
/// probability dropout_probability. The measured range is r + N(0, sigma),
/// sigma = range_noise_m (2 cm, at every range; the datasheet gives <= 2 cm at
/// 10 m); the Gaussian is FastGaussianFromBits32 (noise.h), and the
/// point is r_meas d_S in S; optional beam jitter (angular_noise_deg, off by
/// default) perturbs d_S before the cast. Reflectivity is reported on Livox's
/// scale, 150 rho. All random numbers are counter-based (noise.h) on pulse
/// index n and the seed: the same seed gives the same points bit for bit, on
/// any number of threads.
///
/// ## Self returns
/// With self_returns.enabled, every ray is also intersected with the vehicle's own arms and
/// rotor discs (lidar_self_returns.h), in B from the true mount; a self hit nearer than the
/// scene's replaces it (reflectivity self_returns.reflectivity, normal incidence), and one
/// nearer than range_min_m blocks the ray (no return). Each frame counts its self returns
/// (PointCloud::num_self_returns; the points carry no mark).
///
/// ## Cost
/// Each frame is cast in chunks of 256 pulses: the directions and origins
/// of a chunk (vectorized: the pattern, then Rodrigues' formula with
/// polynomial sin/cos for the pose), then one rtcIntersect1 per pulse, then
/// the returns. With num_threads > 1 the threads of a pool owned by the
/// system take chunks as they come, each writing at its chunk's place, and
/// the frame is compacted in firing order after. Frames are recycled: in
/// steady state casting allocates nothing; evaluating `point_cloud` copies
/// the frame into the port's value (reusing its capacity).
/// benchmarks/bench_lidar.cc measures the block against a bare rtcIntersect1
/// loop over the same rays, on one and two threads (the goal: >= 90 % of it).

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "spinner/physics/scene.h"
#include "spinner/systems/framework/leaf_system.h"
#include "spinner/systems/sensors/lidar_self_returns.h"
#include "spinner/systems/sensors/point_cloud.h"

namespace spinner {
class WorkerPool;
}  // namespace spinner

namespace spinner::systems {

struct LidarParams {
  // --- Field of view and pattern (see the file comment) ---
  double elevation_min_deg = -7.0;
  double elevation_max_deg = 52.0;
  double points_per_second = 200000.0;
  double frame_rate_hz = 10.0;           ///< points_per_second / frame_rate_hz must be an integer
  int num_lines = 4;
  double head_rate_hz = 20.0;            ///< scan head revolutions per second about z_S
  double elevation_rate_hz = 1372.36068; ///< each line's elevation swings per second
  // --- Ranging ---
  double range_min_m = 0.1;
  double range_max_m = 40.0;             ///< at reference_reflectivity, normal incidence
  double reference_reflectivity = 0.1;
  double range_noise_m = 0.02;           ///< 1 sigma
  double angular_noise_deg = 0.0;        ///< 1 sigma per axis of beam jitter (0: off)
  double dropout_probability = 0.005;
  // --- Motion ---
  double pose_sample_rate_hz = 200.0;    ///< an integer multiple of frame_rate_hz
  // --- Mount X_BS: the sensor frame S in the body frame B ---
  Eigen::Vector3d p_BS_m = Eigen::Vector3d(0.0, 0.0, 0.08);
  Eigen::Quaterniond q_BS = Eigen::Quaterniond(Eigen::AngleAxisd(15.0 * 3.14159265358979323846 / 180.0,
                                                                 Eigen::Vector3d::UnitY()));
  /// The true mount's error against X_BS above: a rotation vector and a translation, both in S.
  Eigen::Vector3d extrinsic_error_rad = Eigen::Vector3d::Zero();
  Eigen::Vector3d extrinsic_error_m = Eigen::Vector3d::Zero();
  // --- The vehicle's own arms and rotors (off by default) ---
  LidarSelfReturnParams self_returns;
  // --- Execution ---
  int num_threads = 1;
  std::uint64_t seed = 1;
};

/// The mount rotation for a sensor tilted by `tilt_deg` about y_B (x_S below
/// the horizontal for tilt_deg > 0).
Eigen::Quaterniond LidarTiltRotation(double tilt_deg);

/// The true mount of a Lidar with `params`: q_BS Exp(extrinsic_error_rad) and
/// p_BS_m + q_BS extrinsic_error_m; exactly (p_BS_m, q_BS) when the errors are 0.
void LidarTrueMount(const LidarParams& params, Eigen::Vector3d* p_BS_m, Eigen::Quaterniond* q_BS);

class Lidar final : public LeafSystem {
 public:
  /// Keeps a reference to `scene` (committed; must outlive the system).
  /// Throws std::invalid_argument naming the parameter if one is out of
  /// range or the rates are not commensurate (see LidarParams).
  Lidar(const physics::Scene& scene, const LidarParams& params = {});
  ~Lidar() override;

  const LidarParams& params() const { return params_; }
  const physics::Scene& scene() const { return scene_; }
  /// The true mount, the one the frames are cast from (the nominal one composed with the error).
  Eigen::Isometry3d X_BS() const;
  /// The nominal mount (p_BS_m, q_BS): what an estimator is told.
  Eigen::Isometry3d X_BS_nominal() const;
  int pulses_per_frame() const { return pulses_per_frame_; }
  double frame_period_s() const { return 1.0 / params_.frame_rate_hz; }

  const InputPort& get_pose_input_port() const { return get_input_port(0); }
  const OutputPort& get_point_cloud_output_port() const { return get_output_port(0); }

  /// The pattern: the unit direction in S of pulse n (fired at n /
  /// points_per_second), and its line. Exactly what the frame casts (before
  /// beam jitter).
  Eigen::Vector3f CalcBeamDirection(std::int64_t pulse, int* line = nullptr) const;
  /// The same for pulses [first, first + count), in bulk (256 times cheaper per pulse).
  void CalcBeamDirections(std::int64_t first, int count, std::vector<Eigen::Vector3f>* out) const;
  /// True if a direction in S lies within the field of view's elevation band.
  bool InFieldOfView(const Eigen::Vector3d& direction_S) const;
  /// The largest range at which anything can be detected (rho = 1, normal incidence).
  double max_detection_range_m() const { return max_range_cap_m_; }

  /// Casts frame `frame_index` from the body poses `poses_WB` sampled at
  /// t_j = frame_index * T + j h, j = 0..S (S + 1 of them, h = 1 /
  /// pose_sample_rate_hz) into `cloud` -- what the frame event does, for
  /// tests and benchmarks that drive the model without a Simulator.
  void CastFrame(std::int64_t frame_index, const std::vector<Eigen::Isometry3d>& poses_WB, PointCloud* cloud) const;

 private:
  struct Workspace;
  void CalcPointCloud(const Context& context, PointCloud* out) const;
  void RecordPose(const Context& context, DiscreteValues* next) const;
  void FrameEvent(const Context& context, State* next) const;
  void CastFrameImpl(std::int64_t frame_index, const std::vector<Eigen::Isometry3d>& poses_WB, Workspace* ws,
                     PointCloud* cloud) const;
  /// Casts pulses [begin, begin + m) of a frame (m <= 256); writes the returns
  /// to out[0..count) and returns count.
  /// Adds the chunk's self returns to *self_returns.
  int CastChunk(std::int64_t frame_index, int begin, int m, const float* intervals, LidarPoint* out,
                int* self_returns) const;
  /// The pattern's unit directions in S of pulses n0 .. n0 + m - 1 (m <= 256) and their lines.
  void PatternChunk(std::uint64_t n0, int m, float* sx, float* sy, float* sz, std::uint8_t* lines) const;

  const physics::Scene& scene_;
  LidarParams params_;
  int pulses_per_frame_ = 0;
  int samples_per_frame_ = 0;
  double max_range_cap_m_ = 0.0;
  std::uint64_t head_increment_ = 0, elevation_increment_ = 0;
  std::uint64_t key_noise_ = 0, key_jitter_ = 0, key_blades_ = 0;
  Eigen::Isometry3d X_BS_true_ = Eigen::Isometry3d::Identity();
  std::vector<float> reflectivity_;  // per mesh
  double elevation_center_rad_ = 0.0, elevation_amplitude_rad_ = 0.0;
  std::unique_ptr<spinner::WorkerPool> pool_;
  int history_group_ = -1;
  int frame_state_ = -1;
  int workspace_scratch_ = -1;
};

}  // namespace spinner::systems
