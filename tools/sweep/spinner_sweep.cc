// spinner-sweep: runs a study over a sweep file's grid and draws of config keys, one process
// per case, on this machine's cores (-j N) or on the ranks of an MPI job, resumably, and
// gathers the figures into sweep.csv, summary.json and the figures' results.json
// (study/sweep/*.h; docs/sweeps.md).
//
//   spinner-sweep SWEEP.yaml [--out DIR] [-j N] [--quiet] [--list] [--tables]
//   mpirun -np 8 spinner-sweep SWEEP.yaml --out DIR       (srun under Slurm)
//
// Exit status: 0 every case ok; 1 some cases failed (the table has them); 2 a bad command
// line, sweep file or configuration key; 130 interrupted (rerun to finish).
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "spinner/study/sweep/sweep_runner.h"
#include "spinner/study/sweep/sweep_spec.h"
#include "spinner/study/sweep/sweep_tables.h"
#include "tools/sweep/mpi_links.h"

namespace spinner::tools {
namespace {

namespace fs = std::filesystem;
using study::sweep::SweepError;

constexpr const char* kUsage = R"(usage: spinner-sweep SWEEP.yaml [--out DIR] [-j N] [--quiet] [--list] [--tables]

Runs the study a sweep file names over its grid, draws, seeds and repeats: one process per
case, each with its own --out folder (DIR/cases/<id>/) and the --set overrides a user would
type. A rerun into the same DIR skips the finished cases. Under mpirun (or srun) the ranks
share the cases: rank 0 hands the next case to whichever rank is free, and gathers.

  --out DIR   the sweep's folder (default out/sweep-<file name>)
  -j N        cases at once in this process (default 1; under MPI, per rank)
  --quiet     no progress on stderr
  --list      print each case's command line and exit
  --tables    only rebuild sweep.csv, summary.json and results.json from DIR
  --help      this text

Writes DIR/sweep.csv (a row per case), DIR/summary.json (per grid cell: count, mean, median,
p05, p95, worst case; failed cases; which drawn keys the worst cases share) and
DIR/results.json (figures: draw them with tools/plot_study.py DIR).
Exit status: 0 all cases ok, 1 some failed, 2 usage or configuration error, 130 interrupted.
)";

struct Options {
  fs::path sweep_file, out_dir;
  int jobs = 1;
  bool quiet = false, list = false, tables = false, help = false;
};

[[noreturn]] void Usage(const std::string& why) { throw std::invalid_argument(why); }

Options Parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&](const std::string& name) -> std::string {
      const std::string prefix = name + "=";
      if (a.rfind(prefix, 0) == 0) return a.substr(prefix.size());
      if (i + 1 >= argc) Usage(name + " needs a value");
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      o.help = true;
    } else if (a == "--out" || a.rfind("--out=", 0) == 0) {
      o.out_dir = value("--out");
    } else if (a == "-j" || a.rfind("-j=", 0) == 0 || (a.size() > 2 && a.rfind("-j", 0) == 0 && std::isdigit(a[2]))) {
      const std::string v = a.size() > 2 && a[2] != '=' ? a.substr(2) : value("-j");
      char* end = nullptr;
      const long j = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end != '\0' || j < 1 || j > 1024) Usage("-j expects a whole number in [1, 1024], got '" + v + "'");
      o.jobs = static_cast<int>(j);
    } else if (a == "--quiet") {
      o.quiet = true;
    } else if (a == "--list") {
      o.list = true;
    } else if (a == "--tables") {
      o.tables = true;
    } else if (!a.empty() && a[0] == '-') {
      Usage("unknown option '" + a + "'");
    } else if (o.sweep_file.empty()) {
      o.sweep_file = a;
    } else {
      Usage("one sweep file only (got '" + o.sweep_file.string() + "' and '" + a + "')");
    }
  }
  if (!o.help && o.sweep_file.empty()) Usage("no sweep file");
  if (o.out_dir.empty()) o.out_dir = fs::path("out") / ("sweep-" + o.sweep_file.stem().string());
  return o;
}

bool Executable(const fs::path& p) { return ::access(p.c_str(), X_OK) == 0 && !fs::is_directory(p); }

// The study named by the sweep file: a path (relative to the sweep file's folder), or a bare
// name beside this executable or on PATH.
std::string ResolveStudy(const study::sweep::SweepSpec& spec) {
  const fs::path study = spec.study;
  if (spec.study.find('/') != std::string::npos) {
    const fs::path p = study.is_absolute() ? study : fs::absolute(spec.file.parent_path() / study);
    if (!Executable(p)) throw SweepError(spec.file.string() + ": study: " + p.string() + " is not an executable");
    return fs::weakly_canonical(p).string();
  }
  std::vector<fs::path> candidates;
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) candidates.push_back(self.parent_path() / study);
  if (const char* path = std::getenv("PATH")) {
    std::string all = path;
    std::size_t start = 0;
    while (start <= all.size()) {
      const std::size_t end = all.find(':', start);
      const std::string dir = all.substr(start, end == std::string::npos ? std::string::npos : end - start);
      if (!dir.empty()) candidates.push_back(fs::path(dir) / study);
      if (end == std::string::npos) break;
      start = end + 1;
    }
  }
  for (const fs::path& c : candidates) {
    if (Executable(c)) return fs::absolute(c).string();
  }
  throw SweepError(spec.file.string() + ": study: no executable '" + spec.study +
                   "' beside spinner-sweep or on PATH (build it, or give its path)");
}

void OnSignal(int) { study::sweep::RequestStop(); }

// Each cell's figures from summary.json, one line each: what a user looks at first.
void PrintSummary(const fs::path& out) {
  std::ifstream in(out / "summary.json");
  const nlohmann::json s = nlohmann::json::parse(in, nullptr, false);
  if (s.is_discarded()) return;
  for (const nlohmann::json& cell : s["cells"]) {
    std::printf("%s (%d of %d cases ok):\n", cell["label"].get<std::string>().c_str(), cell["ok"].get<int>(),
                cell["cases"].get<int>());
    for (const auto& [name, f] : cell["figures"].items()) {
      if (f["count"].get<int>() == 0 || !f["median"].is_number()) {
        std::printf("  %-24s no values\n", name.c_str());
        continue;
      }
      std::printf("  %-24s median %-10.4g p95 %-10.4g worst %-10.4g (%s)\n", name.c_str(), f["median"].get<double>(),
                  f["p95"].get<double>(), f["worst"]["value"].get<double>(),
                  f["worst"]["dir"].get<std::string>().c_str());
    }
  }
}

int Main(int argc, char** argv) {
  const Options options = Parse(argc, argv);
  if (options.help) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  study::sweep::SweepSpec spec = study::sweep::SweepSpec::Load(options.sweep_file);
  const std::string executable = ResolveStudy(spec);
  const fs::path out = fs::absolute(options.out_dir);

  if (options.list) {
    study::sweep::SweepRunner runner(spec, {out, executable, options.jobs, false, 0});
    for (const study::sweep::SweepCase& c : runner.cases()) {
      std::string line = executable;
      for (const std::string& a : c.Arguments(spec, runner.CaseDir(c))) line += " " + a;
      std::printf("%s\n", line.c_str());
    }
    return 0;
  }
  if (options.tables) {
    const auto totals = study::sweep::WriteSweepTables(spec, study::sweep::ExpandCases(spec), out, executable, nullptr);
    if (!options.quiet) PrintSummary(out);
    std::printf("spinner-sweep: %d cases: %d ok, %d failed, %d not run (%s)\n", totals.cases, totals.ok, totals.failed,
                totals.not_run, (out / "sweep.csv").c_str());
    return totals.failed > 0 || totals.not_run > 0 ? 1 : 0;
  }

  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  std::signal(SIGPIPE, SIG_IGN);

  std::unique_ptr<MpiSession> mpi;
  if (LaunchedByMpi()) mpi = std::make_unique<MpiSession>(&argc, &argv);
  const int rank = mpi ? mpi->rank() : 0;
  study::sweep::SweepRunner runner(spec, {out, executable, options.jobs, !options.quiet, rank});
  if (rank != 0) {
    MpiCoordinatorLink link;
    try {
      runner.Work(&link);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "spinner-sweep (rank %d): error: %s\n", rank, e.what());
      mpi->Abort(2);
    }
    return 0;
  }

  std::optional<MpiWorkerLink> workers;
  if (mpi && mpi->size() > 1) workers.emplace(mpi->size());
  study::sweep::SweepRunStats stats;
  study::sweep::SweepTotals totals;
  try {
    fs::create_directories(out);
    fs::copy_file(options.sweep_file, out / "sweep.yaml", fs::copy_options::overwrite_existing);
    stats = runner.Coordinate(workers ? &*workers : nullptr);
    totals = study::sweep::WriteSweepTables(spec, runner.cases(), out, executable, &stats);
  } catch (const std::exception& e) {
    if (!workers) throw;
    // Workers may still wait for a case: end the whole job, after saying why.
    std::fprintf(stderr, "spinner-sweep: error: %s\n", e.what());
    std::fflush(stderr);
    mpi->Abort(2);
  }
  if (!options.quiet) {
    PrintSummary(out);
    std::fprintf(stderr, "spinner-sweep: %d cases (%d run now, %d already finished): %d ok, %d failed, %d not run; %s\n",
                 totals.cases, stats.ran, stats.skipped, totals.ok, totals.failed, totals.not_run,
                 (out / "sweep.csv").c_str());
  }
  if (stats.interrupted) return 130;
  return totals.failed > 0 ? 1 : 0;
}

}  // namespace
}  // namespace spinner::tools

int main(int argc, char** argv) {
  try {
    return spinner::tools::Main(argc, argv);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "spinner-sweep: error: %s (see --help)\n", e.what());
    return 2;
  } catch (const spinner::study::sweep::SweepError& e) {
    std::fprintf(stderr, "spinner-sweep: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "spinner-sweep: failed: %s\n", e.what());
    return 1;
  }
}
