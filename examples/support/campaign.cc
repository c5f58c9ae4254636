#include "examples/support/campaign.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "spinner/study/csv_table.h"
#include "spinner/study/statistics.h"
#include "spinner/study/sweep/case_outcome.h"
#include "spinner/study/sweep/sweep_runner.h"
#include "spinner/study/sweep/sweep_spec.h"
#include "spinner/study/sweep/sweep_tables.h"

namespace spinner::examples {

namespace fs = std::filesystem;
using study::Between;
using study::sweep::SweepCase;
using study::sweep::SweepSpec;

namespace {

constexpr const char* kYaml = R"(campaign:                                # study: campaign (examples/support/campaign.h)
  worlds: 20                             # seeded forests per density (scene.seed from seed_from)
  seed_from: 1
  densities_trees_per_m2: [0.05, 0.10, 0.15]
  jobs: 0                                # flights at once on this machine; 0: one per core
  sweep_dir: ""                          # "": fly; a folder: aggregate that finished sweep (e.g. from MPI)
  sweep_file_only: false                 # true: write campaign_sweep.yaml (for spinner-sweep / mpirun) and stop
)";

// What each flight reports, as sweep figures (dotted paths into its results.json).
const std::vector<std::pair<std::string, std::string>> kFigures = {
    {"success", "success"},
    {"reached", "reached"},
    {"collision", "collision"},
    {"duration_s", "duration_s"},
    {"path_length_m", "path_length_m"},
    {"min_clearance_m", "min_clearance_m"},
    {"ate_rmse_m", "ate_rmse_m"},
    {"replans", "planner.replans"},
    {"braking_stops", "planner.braking_stops"},
    {"map_coverage", "map_coverage.fraction"},
    {"plan_ms_p99", "planner.plan_ms.p99"},
    {"real_time_factor", "real_time_factor"},
};

// The shortest text that reads back to v (0.1, not 0.10000000000000001).
std::string Number(double v) {
  for (int precision = 1; precision < 17; ++precision) {
    std::ostringstream os;
    os.precision(precision);
    os << v;
    if (std::stod(os.str()) == v) return os.str();
  }
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

std::string DensityKey(double d) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "d%.2f", d);
  std::string key = buf;
  std::replace(key.begin(), key.end(), '.', '_');  // d0_10: a results path has no dots in a name
  return key;
}

// The sweep file of the campaign: every flight a spinner-navigate mission in a seeded forest.
std::string SweepYaml(const std::string& executable, const fs::path& config_file, const CampaignConfig& c) {
  std::ostringstream y;
  y << "# The campaign of spinner-navigate (examples/support/campaign.h): written by it, runnable with\n"
    << "# spinner-sweep (e.g. under mpirun); aggregate with --set study=campaign --set campaign.sweep_dir=DIR.\n";
  y << "study: " << executable << "\n";
  y << "args: [--config, " << config_file.string() << "]\n";
  y << "set:\n  study: mission\n  scene.name: forest\n  mission.planner: onboard\n";
  y << "grid:\n  scene.density_trees_per_m2: [";
  for (std::size_t i = 0; i < c.densities.size(); ++i) y << (i ? ", " : "") << Number(c.densities[i]);
  y << "]\n  sensors.lidar.despun: [false, true]\n  scene.seed: [";
  for (int i = 0; i < c.worlds; ++i) y << (i ? ", " : "") << c.seed_from + i;
  y << "]\nfigures:\n";
  for (const auto& [name, path] : kFigures) {
    const bool min_is_worst = name == "min_clearance_m" || name == "map_coverage" || name == "success" ||
                              name == "reached" || name == "real_time_factor";
    y << "  " << name << ": {path: " << path << (min_is_worst ? ", worst: min" : "") << "}\n";
  }
  return y.str();
}

struct Run {
  std::string dir;
  bool finished = false;  // the flight ran to its end (results.json written)
  std::map<std::string, std::optional<double>> figures;
  double Get(const std::string& k, double fallback = NAN) const {
    const auto it = figures.find(k);
    return it != figures.end() && it->second ? *it->second : fallback;
  }
};

double Median(std::vector<double> v) { return v.empty() ? NAN : study::Percentile(v, 0.5); }
// NaN (nothing to take the figure over) as null.
std::optional<double> Opt(double v) { return std::isnan(v) ? std::nullopt : std::optional<double>(v); }
double Mean(const std::vector<double>& v) {
  double sum = 0;
  for (const double x : v) sum += x;
  return v.empty() ? NAN : sum / static_cast<double>(v.size());
}

}  // namespace

void CampaignConfig::Serialize(study::Archive* a) {
  study::Archive s = a->Sub("campaign");
  s.Visit("worlds", &worlds, Between(1, 100000));
  s.Visit("seed_from", &seed_from, Between(0, 1000000000));
  s.Visit("densities_trees_per_m2", &densities, Between(0.0, 4.0), study::Lengths(1, 50));
  s.Visit("jobs", &jobs, Between(0, 4096));
  s.Visit("sweep_dir", &sweep_dir, study::TextRule{"a folder, or empty", [](const std::string&) { return std::string(); }});
  s.Visit("sweep_file_only", &sweep_file_only);
}

const char* CampaignConfigYaml() { return kYaml; }

void RunCampaign(const study::StudyOptions& options, const CampaignConfig& c, study::Results* results) {
  const fs::path out = options.out_dir();
  fs::create_directories(out);
  // The flights' configuration: this one, as given (their study, scene and sensor are set per case).
  const fs::path config_file = fs::absolute(out / "campaign_config.yaml");
  {
    std::ofstream f(config_file);
    f << options.config().ToYaml();
    if (!f) throw std::runtime_error("campaign: cannot write " + config_file.string());
  }
  const std::string executable = fs::read_symlink("/proc/self/exe").string();
  const std::string yaml = SweepYaml(executable, config_file, c);
  {
    std::ofstream f(out / "campaign_sweep.yaml");
    f << yaml;
  }
  results->Set("campaign.sweep_file", (out / "campaign_sweep.yaml").string());
  if (c.sweep_file_only) return;

  // Fly the sweep here, or read one that ran elsewhere (its own sweep.yaml, as it ran).
  const bool fly = c.sweep_dir.empty();
  const fs::path sweep_dir = fly ? out / "sweep" : fs::path(c.sweep_dir);
  if (!fly && !fs::exists(sweep_dir / "sweep.yaml")) {
    throw std::runtime_error("campaign.sweep_dir: " + sweep_dir.string() + " holds no sweep.yaml (not a sweep's folder)");
  }
  const SweepSpec spec = fly ? SweepSpec::Parse(yaml, (out / "campaign_sweep.yaml").string())
                             : SweepSpec::Load(sweep_dir / "sweep.yaml");
  study::sweep::SweepRunOptions run;
  run.out_dir = sweep_dir;
  run.executable = executable;
  run.jobs = c.jobs > 0 ? c.jobs : std::max(1u, std::thread::hardware_concurrency());
  run.progress = !options.quiet();
  study::sweep::SweepRunner runner(spec, run);
  std::optional<study::sweep::SweepRunStats> stats;
  if (fly) {
    fs::create_directories(sweep_dir);
    fs::copy_file(out / "campaign_sweep.yaml", sweep_dir / "sweep.yaml", fs::copy_options::overwrite_existing);
    stats = runner.Coordinate(nullptr);
    if (stats->interrupted) throw std::runtime_error("campaign: interrupted; rerun the same command to resume");
    study::sweep::WriteSweepTables(spec, runner.cases(), sweep_dir, executable, &*stats);
  }
  results->Set("campaign.sweep_dir", sweep_dir.string());

  // Gather: per sensor, per density.
  std::vector<std::string> paths;
  for (const auto& f : kFigures) paths.push_back(f.second);
  std::map<std::pair<int, int>, std::vector<Run>> groups;  // (sensor 0/1, density index)
  for (const SweepCase& k : runner.cases()) {
    const study::sweep::Parameter* density_key = k.Find("scene.density_trees_per_m2");
    const study::sweep::Parameter* sensor_key = k.Find("sensors.lidar.despun");
    if (density_key == nullptr || sensor_key == nullptr || density_key->numbers.empty()) {
      throw std::runtime_error("campaign: the sweep in " + sweep_dir.string() +
                               " is not a campaign's (no scene.density_trees_per_m2 and sensors.lidar.despun grid)");
    }
    const double density = density_key->numbers[0];
    const int sensor = sensor_key->text == "true" ? 1 : 0;
    const int di = static_cast<int>(std::find(c.densities.begin(), c.densities.end(), density) - c.densities.begin());
    if (di == static_cast<int>(c.densities.size())) {
      throw std::runtime_error("campaign: the sweep in " + sweep_dir.string() + " flew density " + Number(density) +
                               ", which campaign.densities_trees_per_m2 does not list");
    }
    Run r;
    const fs::path dir = runner.CaseDir(k);
    r.dir = fly ? fs::relative(dir, out).string() : dir.string();
    const std::optional<study::sweep::CaseOutcome> rec = study::sweep::ReadCaseRecord(dir);
    r.finished = rec && rec->exit_status == 0 && fs::exists(dir / "results.json");
    if (r.finished) {
      const std::vector<std::optional<double>> v = study::sweep::ReadJsonNumbers(dir / "results.json", paths);
      for (std::size_t i = 0; i < kFigures.size(); ++i) r.figures[kFigures[i].first] = v[i];
    }
    groups[{sensor, di}].push_back(r);
  }
  const char* sensor_names[2] = {"spinning", "despun"};
  study::CsvTable table;
  // Densities in ascending order for the table and the figure (the sweep flies them as listed,
  // e.g. the goal's 0.10 first).
  std::vector<std::size_t> order(c.densities.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return c.densities[a] < c.densities[b]; });
  std::vector<double> density_column;
  for (const std::size_t i : order) density_column.push_back(c.densities[i]);
  table.Add("density_trees_per_m2", density_column);
  for (int s = 0; s < 2; ++s) {
    std::vector<double> rates;
    for (const std::size_t di : order) {
      const std::vector<Run>& runs = groups[{s, static_cast<int>(di)}];
      const std::string p = std::string("campaign.") + sensor_names[s] + "." + DensityKey(c.densities[di]) + ".";
      int finished = 0, success = 0, collisions = 0;
      std::vector<double> duration, path, clearance, ate, coverage, replans, brakes;
      for (const Run& r : runs) {
        if (!r.finished) continue;
        ++finished;
        success += r.Get("success", 0) > 0.5;
        collisions += r.Get("collision", 0) > 0.5;
        if (r.Get("reached", 0) > 0.5) {
          duration.push_back(r.Get("duration_s"));
          path.push_back(r.Get("path_length_m"));
        }
        clearance.push_back(r.Get("min_clearance_m"));
        ate.push_back(r.Get("ate_rmse_m"));
        if (!std::isnan(r.Get("map_coverage"))) coverage.push_back(r.Get("map_coverage"));
        replans.push_back(r.Get("replans", 0));
        brakes.push_back(r.Get("braking_stops", 0));
      }
      const double rate = runs.empty() ? NAN : static_cast<double>(success) / static_cast<double>(runs.size());
      rates.push_back(rate);
      results->Set(p + "runs", static_cast<long long>(runs.size()));
      results->Set(p + "crashed", static_cast<long long>(runs.size() - finished));  // counted as failures
      results->Set(p + "success_rate", Opt(rate));
      results->Set(p + "collisions", static_cast<long long>(collisions));
      results->Set(p + "median_duration_s", Opt(Median(duration)));
      results->Set(p + "median_path_length_m", Opt(Median(path)));
      results->Set(p + "median_min_clearance_m", Opt(Median(clearance)));
      results->Set(p + "worst_min_clearance_m",
                   Opt(clearance.empty() ? NAN : *std::min_element(clearance.begin(), clearance.end())));
      results->Set(p + "median_ate_rmse_m", Opt(Median(ate)));
      results->Set(p + "worst_ate_rmse_m", Opt(ate.empty() ? NAN : *std::max_element(ate.begin(), ate.end())));
      results->Set(p + "median_map_coverage", Opt(Median(coverage)));
      results->Set(p + "mean_replans", Opt(Mean(replans)));
      results->Set(p + "mean_braking_stops", Opt(Mean(brakes)));
      if (std::abs(c.densities[di] - 0.10) < 1e-9 && s == 0) {
        results->Set("goals.success_rate_at_least_95_pct", rate >= 0.95);
        results->Set("goals.no_collision", collisions == 0 && finished == static_cast<int>(runs.size()));
        results->Set("goals.min_clearance_above_0_2_m",
                     !clearance.empty() && *std::min_element(clearance.begin(), clearance.end()) > 0.2);
        results->Set("goals.ate_at_most_0_05_m", !ate.empty() && *std::max_element(ate.begin(), ate.end()) <= 0.05);
      }
    }
    table.Add(std::string(sensor_names[s]) + "_success_rate", rates);
    results->Set(std::string("campaign.") + sensor_names[s] + ".success_rate", rates);
  }
  results->Set("campaign.densities_trees_per_m2", density_column);
  results->Set("campaign.worlds", static_cast<long long>(c.worlds));
  table.Write(out / "success_vs_density.csv");
  results->AddFigure({"success_vs_density.png", "success_vs_density.csv", "density_trees_per_m2",
                      {"spinning_success_rate", "despun_success_rate"},
                      "Success rate (goal reached, no collision) against forest density", "trees per m^2",
                      "success rate", false, false, "line"});
  // The worst run of each sensor at the highest density: a failure, else the least clearance.
  const int last = static_cast<int>(order.back());  // the highest density
  for (int s = 0; s < 2; ++s) {
    const std::vector<Run>& runs = groups[{s, last}];
    const Run* worst = nullptr;
    double worst_score = 1e300;
    for (const Run& r : runs) {
      if (!r.finished) continue;
      const double score = (r.Get("success", 0) > 0.5 ? 10.0 : 0.0) + r.Get("min_clearance_m", 0);
      if (score < worst_score) worst_score = score, worst = &r;
    }
    const fs::path worst_dir = worst == nullptr ? fs::path() : fly ? out / worst->dir : fs::path(worst->dir);
    if (worst == nullptr || !fs::exists(worst_dir / "top_view.csv")) continue;
    const std::string name = std::string("top_view_worst_") + sensor_names[s];
    fs::copy_file(worst_dir / "top_view.csv", out / (name + ".csv"), fs::copy_options::overwrite_existing);
    results->Set(std::string("campaign.") + sensor_names[s] + ".worst_run", worst->dir);
    results->AddFigure({name + ".png", name + ".csv", "t",
                        {"map_x_m", "map_y_m", "ref_x_m", "ref_y_m", "est_x_m", "est_y_m", "true_x_m", "true_y_m"},
                        std::string("Worst ") + sensor_names[s] + " run at " + Number(c.densities[last]) +
                            " trees/m^2 (" + worst->dir + "): map at flight height, paths",
                        "", "", false, false, "map"});
  }
  if (stats) results->Set("campaign.wall_s", stats->wall_s);
}

}  // namespace spinner::examples
