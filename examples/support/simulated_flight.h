#pragma once
/// @file
/// SimulatedFlight: one flight of the simulated SPINNER under its flight stack, as the flying
/// studies (spinner-track, -gust, -navigate) fly it, and what they record of it.
///
/// @code
///   [SimulatedVehicle: plant, wind, IMU, RPM sensor, state sensor (, LiDAR in `scene`)]
///        ^ rpm_cmd                                 | sensors
///        +------ [FlightStack on `trajectory`: NMPC, INDI, observer (, LIO)] <--+
///   (diagrams/spinner: AddSimulatedVehicle + AddFlightStack + ConnectFlightStack)
/// @endcode
///
/// The plant starts in the trimmed spinning hover at `start_m` (diagrams::
/// SetTrimmedSpinningHover) at `start_time_s`. With `scene` set and the stack's estimator
/// kLio, the vehicle carries its Mid-360 in the scene and the LIO starts there
/// (PrepareLioFlight); with FlightParams::lidar_despun (sensors.lidar.despun) the Mid-360 rides
/// on the de-spun platform and the stack's LIO estimates it (diagrams/spinner/simulated_vehicle.h). The integrator is MakeIntegrator(integrator.name, integrator.config).
///
/// Recorded:
/// * every NMPC solve, once (a monitor after each step reads the NMPC's stats port): its time,
///   status, iterations, wall-clock solve time, failures so far and cost -- NmpcLog;
/// * with the LIO, the wall time of every frame it processed; with the onboard map, of every
///   frame it inserted;
/// * at each Record(): the time, the reference, the estimate (the stack's `estimate` port)
///   and the true position, the roll and pitch (ZYX Euler) and thrust-axis tilt of the true
///   attitude, the true yaw rate, |p - p_ref|, |p_est - p|, the wind speed at the vehicle and,
///   with the LIO, its matched points and residual -- FlightTrace;
/// * with EnableMapCoverage and the onboard map, the map's coverage of the true surfaces near
///   the flown path (MapCoverage, map_coverage.h): every period_s of simulated time, Record()
///   hands the true positions it recorded since the last time to MapCoverage::Observe (with
///   the map as it is then), and Finish() the rest; the wall time of each call.
/// * with FlightParams::replay.enabled and FlightSetup::replay_dir set, the replay
///   (docs/replay.md): a StackReplay (stack_replay.h) samples the flight after every step (and
///   once at the start) with the plant's true state, into a viewer::ReplayWriter at replay_dir
///   and FlightSetup::replay_sinks; Finish() writes its manifest.
/// Recording changes nothing in the flight: it evaluates output ports only.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "spinner/diagrams/diagram.h"
#include "spinner/diagrams/simulator/integrator_factory.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/diagrams/spinner/flight_stack.h"
#include "spinner/diagrams/spinner/simulated_vehicle.h"
#include "spinner/physics/scene.h"
#include "spinner/study/config.h"
#include "examples/support/map_coverage.h"
#include "examples/support/spinner_config.h"
#include "spinner/study/progress_bar.h"

namespace spinner::viewer {
class RecordSink;
class ReplayWriter;
struct ReplayManifest;
}  // namespace spinner::viewer

namespace spinner::examples {

class StackReplay;

struct FlightSetup {
  FlightParams flight;  ///< the vehicle, its stack, the state feed
  std::shared_ptr<const systems::planning::Trajectory> trajectory;
  Eigen::Vector3d start_m = Eigen::Vector3d::Zero();
  std::uint64_t seed = 1;
  physics::WindFieldParams wind{};  ///< still air by default
  double start_time_s = 0.0;
  const physics::Scene* scene = nullptr;  ///< for the LIO; must outlive the flight
  IntegratorChoice integrator{"rk4", {}};
  struct Progress {
    std::string label;
    double end_time_s = 0.0;
    bool enabled = false;
  } progress{};  ///< the progress bar
  /// The replay's folder (the study's out_dir / "replay"); empty: none. Written only with
  /// flight.replay.enabled.
  std::filesystem::path replay_dir{};
  std::string replay_study{};  ///< manifest.json's "study"
  /// More sinks for the same records (a live stream); must outlive the flight.
  std::vector<viewer::RecordSink*> replay_sinks{};
};

/// For a study without a scene of its own: the world its flights fly in with estimator = lio
/// (LoadLioScene, flight_config.h), or null when they fly on the state feed.
std::unique_ptr<physics::Scene> LoadLioSceneIfNeeded(const FlightParams& flight, const study::Config& config);

/// One entry per NMPC solve.
struct NmpcLog {
  std::vector<double> t, status, iterations, solve_ms, failures, cost;
  /// The status of each solve that fell back (its failure count went up).
  std::vector<double> FailureStatuses() const;
  /// `other`'s solves after these (solve times of several flights, for their statistics).
  void Append(const NmpcLog& other);
  /// As CSV: t, status, iterations, solve_ms, failures, cost.
  void Write(const std::filesystem::path& file) const;
};

/// One entry per Record().
struct FlightTrace {
  std::vector<double> t, ref_x, ref_y, ref_z, est_x, est_y, est_z, true_x, true_y, true_z;
  std::vector<double> roll, pitch, tilt, yaw_rate, tracking_error, estimation_error, wind_speed;
  std::vector<double> lio_matched, lio_residual;  ///< empty without the LIO

  /// The mean of the yaw rate over the samples (0 if none).
  double MeanYawRate() const;
  /// The estimate's RMS error sqrt(mean |p_est - p|^2) over the samples (the ATE); 0 if none.
  double EstimationRms() const;

  /// A column by its CSV name: t, ref_x_m (y, z), est_x_m, true_x_m, roll_rad, pitch_rad,
  /// tilt_rad, yaw_rate_rad_s, tracking_error_m, estimation_error_m, wind_speed_m_s,
  /// lio_matched, lio_residual_m. @throws std::invalid_argument for another name.
  const std::vector<double>& Column(const std::string& name) const;
};

/// The tracking error |p - p_ref| and the yaw rate over the samples of `trace` with t in
/// [t0, t1] (t1 = infinity: to the end): RMS, maximum (and when), mean; the errors themselves.
struct WindowStats {
  double rms = 0, max = 0, mean = 0, peak_time_s = 0, mean_yaw_rate = 0;
  std::vector<double> errors;
};
/// @throws std::runtime_error if no sample lies in [t0, t1].
WindowStats CalcWindowStats(const FlightTrace& trace, double t0,
                            double t1 = std::numeric_limits<double>::infinity());

/// The stack's LIO at the end of a flight: frames processed and skipped, its map.
struct LioSummary {
  double frames = 0, skipped = 0, map_points = 0, map_bytes = 0;
  std::vector<Eigen::Vector3f> map;
};

class SimulatedFlight {
 public:
  explicit SimulatedFlight(const FlightSetup& setup);
  ~SimulatedFlight();
  SimulatedFlight(const SimulatedFlight&) = delete;
  SimulatedFlight& operator=(const SimulatedFlight&) = delete;

  void AdvanceTo(double t);
  /// Appends the current instant to trace().
  void Record();
  /// Record() at the start, then AdvanceTo and Record() at every multiple of sample_s after it
  /// up to end_s, which is always the last sample -- or, with `done`, up to the first sample
  /// after which done() is true.
  void FlySampled(double end_s, double sample_s, const std::function<bool()>& done = nullptr);
  /// Ends the progress bar; the wall time stops here. With the map coverage recorder, observes
  /// the positions recorded since its last call.
  void Finish();

  /// Records the onboard map's coverage of `scene`'s surfaces (which must outlive the flight)
  /// along the true path, every period_s of simulated time from the next Record() (see the
  /// file comment); a second call starts a new recorder. Without the onboard map
  /// (FlightStackParams::use_onboard_map) it records nothing. Throws std::invalid_argument
  /// naming period_s unless it is finite and > 0, and what MapCoverage's constructor throws.
  void EnableMapCoverage(const physics::Scene& scene, double period_s = 1.0,
                         const MapCoverageParams& params = MapCoverageParams());
  /// MapCoverage::fraction so far; none without the recorder (or without the onboard map).
  std::optional<double> map_coverage() const;
  /// Its surface and caught voxels so far (0 without it), and the recorder (null without it).
  long long map_coverage_surface_voxels() const;
  long long map_coverage_caught_voxels() const;
  const MapCoverage* map_coverage_recorder() const { return coverage_.get(); }
  /// The wall time of every MapCoverage::Observe call, ms.
  const std::vector<double>& map_coverage_ms() const { return coverage_ms_; }

  /// The LIO's figures and map now (zeros without the LIO); the map also as PLY at `ply_path`
  /// unless that is empty.
  LioSummary SummarizeLio(const std::string& ply_path) const;

  const FlightTrace& trace() const { return trace_; }
  const NmpcLog& nmpc() const { return nmpc_; }
  const std::vector<double>& lio_frame_ms() const { return lio_ms_; }
  const std::vector<double>& map_insert_ms() const { return map_ms_; }
  /// The onboard map now (null without it, FlightStackParams::use_onboard_map).
  const systems::mapping::OccupancyMap* onboard_map() const;
  /// With the local planner (FlightStackParams::use_local_planner): the wall time of every
  /// plan it attempted, ms (null without it); its status (LocalPlannerStatusIndex) and the
  /// mission's (WaypointMissionStatusIndex) now (empty without them).
  const std::vector<double>* plan_ms() const;
  Eigen::VectorXd PlannerStatusNow() const;
  Eigen::VectorXd MissionStatusNow() const;

  /// The true state now.
  physics::SpinnerState TrueState() const;
  /// The NMPC's stats now (systems::NmpcStats), and two of them.
  const Eigen::VectorXd& NmpcStatsNow() const;
  double nmpc_failures() const;  ///< solves that fell back, so far
  double nmpc_solves() const;
  long long integrator_steps() const;
  double trim_yaw_rate_rad_s() const { return trim_yaw_rate_; }
  /// The replay's manifest once Finish() wrote it (null without a replay, or before).
  const viewer::ReplayManifest* replay_manifest() const;
  /// The wall time spent sampling the replay (StackReplay::Sample, the encoding and the hand-over
  /// to the writer's thread) so far, s; 0 without a replay.
  double replay_wall_s() const { return replay_wall_s_; }
  /// Wall time from the end of construction to Finish() (or now).
  double wall_s() const;

  const systems::Diagram& diagram() const { return *diagram_; }
  const diagrams::SimulatedVehicle& vehicle() const { return vehicle_; }
  const diagrams::FlightStack& stack() const { return stack_; }
  const systems::Simulator& simulator() const { return *simulator_; }
  const systems::Context& context_of(const systems::System& subsystem) const;

 private:
  void OnStep(const systems::Context& root);
  void ObserveCoverage();
  void SampleReplay(double t);

  std::shared_ptr<const systems::planning::Trajectory> trajectory_;
  std::unique_ptr<systems::Diagram> diagram_;
  std::unique_ptr<systems::Simulator> simulator_;
  diagrams::SimulatedVehicle vehicle_;
  diagrams::FlightStack stack_;
  const systems::Context* plant_context_ = nullptr;
  const systems::Context* nmpc_context_ = nullptr;
  const systems::Context* estimate_context_ = nullptr;
  const systems::Context* lio_context_ = nullptr;
  const systems::Context* map_context_ = nullptr;
  const systems::Context* planner_context_ = nullptr;
  const systems::Context* source_context_ = nullptr;
  const systems::Context* mission_context_ = nullptr;
  std::unique_ptr<study::ProgressBar> bar_;
  double trim_yaw_rate_ = 0.0;
  double last_solves_ = 0.0, last_frames_ = 0.0, last_map_frames_ = 0.0;
  double wall0_ = 0.0, wall_s_ = -1.0;
  FlightTrace trace_;
  NmpcLog nmpc_;
  std::vector<double> lio_ms_, map_ms_;
  // The map coverage recorder: the true positions since its last Observe, and when the next is due.
  std::unique_ptr<MapCoverage> coverage_;
  double coverage_period_s_ = 1.0, coverage_next_t_ = 0.0;
  bool coverage_started_ = false;
  std::vector<Eigen::Vector3d> coverage_path_;
  std::vector<double> coverage_ms_;
  std::unique_ptr<viewer::ReplayWriter> replay_writer_;
  std::unique_ptr<StackReplay> replay_;
  const viewer::ReplayManifest* replay_manifest_ = nullptr;
  double replay_wall_s_ = 0.0;
};

}  // namespace spinner::examples
