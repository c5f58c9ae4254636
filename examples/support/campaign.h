#pragma once
/// @file
/// The campaign (spinner-navigate --set study=campaign): the paper's thesis as a study -- does
/// the spin's wider field of view change how the vehicle flies through worlds it has never seen?
///
/// It flies `worlds` seeded forests (scene.seed = seed_from .. seed_from + worlds - 1) at each of
/// `densities` (trees per m^2), each twice: with the spinning tilted Mid-360 (the vehicle as
/// built) and with the same sensor de-spun (sensors.lidar.despun: its yaw held in the world while
/// the vehicle spins, the field of view of a conventional drone). Every flight is
/// spinner-navigate's own mission (study=mission, scene.name=forest, mission.planner=onboard),
/// the rest of the configuration as given -- so any one run can be repeated alone with the
/// command in sweep/sweep.csv.
///
/// The flights are a sweep (study/sweep): one process each, `jobs` at a time on this machine
/// (0: one per core), with a progress bar, resumable (a rerun skips the finished flights), in
/// OUT/sweep/ (its own sweep.csv and summary.json). For MPI ranks: campaign.sweep_file_only
/// writes the sweep (OUT/campaign_sweep.yaml, with OUT/campaign_config.yaml, the configuration
/// every flight reads) and stops; run it with `mpirun -np K spinner-sweep OUT/campaign_sweep.yaml
/// --out DIR`, and aggregate DIR with campaign.sweep_dir=DIR (the sweep's own sweep.yaml says
/// which flights it holds; nothing is flown or rewritten there).
///
/// Per flight (from its results.json): success (the last goal reached with no approach closer
/// than the vehicle's radius), duration, path length, min clearance, replans, braking stops,
/// map coverage and LIO ATE. results.json, per sensor (spinning | despun) and density
/// (`d0.05`, ...): runs, crashed (a flight that did not finish), success_rate, collisions,
/// median duration_s, path_length_m, min_clearance_m, ate_rmse_m, map_coverage (over the runs
/// that have the figure), mean replans and braking stops, the worst clearance and ATE; the
/// figure of success rate against density for both sensors (success_vs_density.png), and the
/// top views of each sensor's worst run at the highest density (the one that failed, else the
/// one with the least clearance). The goals at 0.10 trees/m^2 with the spinning sensor: success
/// >= 95 %, no collision, every run's min clearance > 0.2 m and ATE <= 0.05 m.

#include <filesystem>
#include <string>
#include <vector>

#include "spinner/study/archive.h"
#include "spinner/study/results.h"
#include "spinner/study/study_options.h"

namespace spinner::examples {

struct CampaignConfig {
  int worlds = 20;
  int seed_from = 1;
  std::vector<double> densities{0.05, 0.10, 0.15};
  int jobs = 0;              ///< flights at once; 0: one per core
  std::string sweep_dir;     ///< "": run the flights; else aggregate this finished sweep folder
  bool sweep_file_only = false;  ///< write OUT/campaign_sweep.yaml and stop

  /// The `campaign.*` keys (CampaignConfigYaml() has their defaults).
  void Serialize(study::Archive* archive);
};

/// The defaults, a `campaign:` section for spinner-navigate's defaults.
const char* CampaignConfigYaml();

/// Runs (or aggregates) the campaign of the file comment. `config` is spinner-navigate's whole
/// effective configuration (passed on to every flight). @throws study::sweep::SweepError if the
/// sweep cannot run; std::runtime_error for a sweep folder that is not this campaign's.
void RunCampaign(const study::StudyOptions& options, const CampaignConfig& campaign, study::Results* results);

}  // namespace spinner::examples
