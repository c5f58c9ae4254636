// sweep_fake_study: a study executable for spinner-sweep's tests, with the output contract of
// every study (study/study_options.h) and behaviour chosen by its keys: its figures are closed
// forms of its inputs (y = x * seed, norm of v), and `mode` makes it crash, exit 3, skip
// results.json or stop on a configuration error. It appends "start <out>" to `log` when it
// starts and "end <out>" when it has written its results, so a test can count runs.
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <thread>

#include "spinner/study/study_options.h"

namespace {

constexpr const char* kDefaults = R"(x: 1.0
v: [0.0, 0.0, 0.0]
mode: ok           # ok | crash | exit3 | no_results | config_error
sleep_ms: 0
log: ""
)";

const spinner::study::StudySpec kSpec{"fake", "spinner-sweep's test study.", kDefaults};

void Log(const std::string& path, const std::string& line) {
  if (!path.empty()) std::ofstream(path, std::ios::app) << line << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  return spinner::study::RunStudy(argc, argv, kSpec, [](const spinner::study::StudyOptions& o) {
    const spinner::study::Config& c = o.config();
    const std::string log = c.GetString("log"), mode = c.GetString("mode");
    Log(log, "start " + o.out_dir().string());
    std::this_thread::sleep_for(std::chrono::milliseconds(c.GetInt("sleep_ms")));
    if (mode == "crash") {
      std::fprintf(stderr, "fake: about to crash\n");
      std::fflush(stderr);
      std::raise(SIGSEGV);
    }
    if (mode == "exit3") {
      std::fprintf(stderr, "fake: giving up with status 3\n");
      return 3;
    }
    if (mode == "config_error") c.ThrowInvalid("mode", "is config_error, as asked");
    if (mode != "no_results") {
      const std::vector<double> v = c.GetDoubles("v");
      double n = 0;
      for (double e : v) n += e * e;
      spinner::study::Results r;
      r.Set("y", c.GetDouble("x") * static_cast<double>(o.seed()));
      r.Set("norm_v", std::sqrt(n));
      r.Set("flag", c.GetDouble("x") > 1.0);
      r.Set("per_mode." + mode + ".value", 7.0);
      r.Write(o.out_dir(), kSpec.name, o.seed());
    }
    Log(log, "end " + o.out_dir().string());
    return 0;
  });
}
