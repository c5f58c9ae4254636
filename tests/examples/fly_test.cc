// Hardware in the loop on 127.0.0.1: spinner-fly (the flight stack on the RealtimeExecutor,
// MAVLink to the FCU, Livox SDK2 from the Mid-360) against spinner-fcu-emulator (the simulated
// vehicle behind those protocols), both as child processes with ephemeral ports, stopped only
// by their pids, every wait bounded. The tests: a 15 s real-time hover within 0.1 m RMS
// (the emulator's truth) and compared with the same hover in the Simulator; a 0.5 s link loss
// detected within 100 ms and answered by the safe state.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "spinner/systems/hardware/udp_transport.h"
#include "tests/test_utilities/child_process.h"
#include "tests/test_utilities/run_study.h"

namespace spinner {
namespace {

using ::spinner::testing::ChildProcess;
using ::spinner::testing::ReadFile;

/// A UDP port that was free a moment ago (the emulator sends Livox data to ports the flyer binds).
int FreeUdpPort() {
  systems::hardware::UdpTransportParams p;
  p.bind_port = 0;
  const systems::hardware::UdpTransport probe(p);
  return probe.local_port();
}

nlohmann::json ReadJson(const std::filesystem::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

std::filesystem::path FreshDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

struct HilRun {
  nlohmann::json emulator, fly;
  std::string fly_log;
  int fly_status = -2;
};

/// Starts the emulator, reads its port, flies spinner-fly against it, then lets the emulator
/// end on the silence of the flyer's commands.
HilRun FlyAgainstEmulator(const std::string& name, const std::vector<std::string>& emulator_sets,
                          const std::vector<std::string>& fly_sets, double fly_timeout_s) {
  const auto emu_dir = FreshDir(name + "-emulator"), fly_dir = FreshDir(name + "-fly");
  const int point_port = FreeUdpPort(), imu_port = FreeUdpPort();
  std::vector<std::string> emu_args = {"--quiet", "--out", emu_dir.string(),
                                       "--set", "livox.point_port=" + std::to_string(point_port),
                                       "--set", "livox.imu_port=" + std::to_string(imu_port),
                                       "--set", "stop_after_silence_s=1.5", "--set", "mavlink.bind_port=0"};
  for (const std::string& s : emulator_sets) emu_args.insert(emu_args.end(), {"--set", s});
  ChildProcess emulator("spinner-fcu-emulator", emu_args, emu_dir / "log.txt");
  const std::string ready = emulator.ReadLine(20.0);
  EXPECT_FALSE(ready.empty()) << ReadFile(emu_dir / "log.txt");
  HilRun run;
  if (ready.empty()) return run;
  const int mavlink_port = nlohmann::json::parse(ready).at("mavlink_port").get<int>();
  std::vector<std::string> fly_args = {"--out", fly_dir.string(),
                                       "--set", "fcu.port=" + std::to_string(mavlink_port),
                                       "--set", "livox.point_port=" + std::to_string(point_port),
                                       "--set", "livox.imu_port=" + std::to_string(imu_port),
                                       "--set", "flight.realtime_priority=false"};
  for (const std::string& s : fly_sets) fly_args.insert(fly_args.end(), {"--set", s});
  {
    ChildProcess fly("spinner-fly", fly_args, fly_dir / "stderr.txt");
    std::string out, line;
    const auto t0 = std::chrono::steady_clock::now();
    while (::spinner::testing::SecondsSince(t0) < fly_timeout_s) {
      line = fly.ReadLine(0.5);
      if (!line.empty()) out += line + "\n";
      if (fly.Wait(0.0)) break;
    }
    EXPECT_TRUE(fly.Wait(5.0)) << "spinner-fly did not end within " << fly_timeout_s << " s";
    run.fly_status = fly.exit_status();
    run.fly_log = out + ReadFile(fly_dir / "stderr.txt");
  }
  EXPECT_TRUE(emulator.Wait(15.0)) << "the emulator did not end after the flyer's silence";
  EXPECT_EQ(emulator.exit_status(), 0) << ReadFile(emu_dir / "log.txt");
  if (std::filesystem::exists(emu_dir / "results.json")) run.emulator = ReadJson(emu_dir / "results.json");
  if (std::filesystem::exists(fly_dir / "results.json")) run.fly = ReadJson(fly_dir / "results.json");
  return run;
}

TEST(FlyEmulatorTest, HoversFifteenSecondsInRealTimeAndAgreesWithTheSimulator) {
  const HilRun run = FlyAgainstEmulator("spinner-hil-hover", {}, {"flight.duration_s=15"}, 60.0);
  ASSERT_EQ(run.fly_status, 0) << run.fly_log;
  ASSERT_FALSE(run.fly.is_null()) << run.fly_log;
  ASSERT_FALSE(run.emulator.is_null());
  EXPECT_EQ(run.fly.at("stop_reason").get<std::string>(), "duration elapsed") << run.fly_log;
  EXPECT_FALSE(run.fly.at("link_lost").at("detected").get<bool>());
  // The truth (the emulator's): a hover within 0.03 m RMS, no crash.
  const double rms = run.emulator.at("hover").at("rms_error_m").get<double>();
  std::printf("HIL hover: truth RMS %.4f m, max %.4f m; estimate RMS %.4f m; LIO %g frames; NMPC %g solves, %g "
              "failures; lateness p99 %.0f us\n",
              rms, run.emulator.at("hover").at("max_error_m").get<double>(), run.fly.at("hover_rms_m").get<double>(),
              run.fly.at("lio").at("frames").get<double>(), run.fly.at("nmpc").at("solves").get<double>(),
              run.fly.at("nmpc").at("failures").get<double>(), run.fly.at("executor").at("lateness_us").at("p99").get<double>());
  // Measured 0.0120-0.0130 m in three flights (0.0109-0.0144 m over the five runs the
  // comparison below cites); bound about 2x, which the comparison with the Simulator tightens
  // further. With another study running on the 2 cores the flight itself can fail (NMPC solves
  // over the period, the link timing out, RMS of metres), whatever the bound: the test runs
  // alone (RUN_SERIAL). LIO frames: measured 145-147 of the 150 in every flight that lasted.
  EXPECT_LE(rms, 0.03);
  EXPECT_FALSE(run.emulator.at("crashed").get<bool>());
  EXPECT_GT(run.fly.at("lio").at("frames").get<double>(), 140.0);

  // The same hover in the Simulator: spinner-gust's still-air flight on the LIO, in the same
  // garage at the same point (lio_scene's origin is the emulator's start), 15 s; its metrics
  // are over [gust_on_s, duration_s] = [0.5, 15] s.
  const auto sim_dir = FreshDir("spinner-hil-sim");
  ASSERT_EQ(::spinner::testing::RunStudyBinary(
                "spinner-gust",
                "--set estimator=lio --set study.hover_position_m=[0.0,0.0,1.2] --set study.duration_s=15 "
                "--set study.gust_on_s=0.5 --out " + sim_dir.string(),
                sim_dir / "log.txt"),
            0)
      << ReadFile(sim_dir / "log.txt");
  const nlohmann::json sim = ReadJson(sim_dir / "results.json");
  const double sim_rms = sim.at("still_air").at("rms_deviation_m").get<double>();
  const double hil_yaw = run.emulator.at("mean_yaw_rate_rad_s").get<double>();
  const double sim_yaw = sim.at("still_air").at("mean_yaw_rate_rad_s").get<double>();
  std::printf("Simulator hover: RMS %.4f m, yaw rate %.3f rad/s; HIL: RMS %.4f m, yaw rate %.3f rad/s\n", sim_rms,
              sim_yaw, rms, hil_yaw);
  // The spin is the plates': measured 0.05-0.12 % off the Simulator's in three flights (in
  // flights that failed other checks on a loaded machine 0.02-0.65 %, and 6.5 % in one that
  // drifted 3.9 m away); tolerance 0.5 %.
  EXPECT_NEAR(hil_yaw, sim_yaw, 0.005 * std::abs(sim_yaw));
  // The hover sits at the noise floor (~1 cm), where a real-time run varies by a few mm from run
  // to run (0.0109 to 0.0144 m over five runs against the Simulator's 0.0114):
  // within 20 %, or within 4 mm when 20 % of 1 cm is below that spread.
  EXPECT_LE(std::abs(rms - sim_rms), std::max(0.2 * sim_rms, 0.004))
      << "hover RMS: HIL " << rms << " m, Simulator " << sim_rms << " m";
}

TEST(FlyEmulatorTest, ALostLinkIsDetectedWithin100MsAndTheMotorsAreStopped) {
  const HilRun run = FlyAgainstEmulator("spinner-hil-loss", {"silence.at_s=4.0", "silence.duration_s=0.5"},
                                        {"flight.duration_s=10"}, 40.0);
  ASSERT_EQ(run.fly_status, 0) << run.fly_log;
  ASSERT_FALSE(run.fly.is_null()) << run.fly_log;
  const auto& loss = run.fly.at("link_lost");
  EXPECT_TRUE(loss.at("detected").get<bool>()) << run.fly_log;
  // Detected within 100 ms of the last frame, inside the silence.
  EXPECT_LE(loss.at("age_s").get<double>(), 0.1);
  EXPECT_EQ(run.fly.at("stop_reason").get<std::string>(), "stop requested");
  EXPECT_NE(run.fly_log.find("FCU link lost"), std::string::npos) << run.fly_log;
  // The safe state: the motors' stop went out; the emulator's own failsafe stopped them when the
  // commands ended (its truth ends at the last command); nothing crashed on either side.
  EXPECT_GE(run.fly.at("safe_state").at("stop_commands_sent").get<double>(), 1.0);
  ASSERT_FALSE(run.emulator.is_null());
  EXPECT_TRUE(run.emulator.at("silence").at("applied").get<bool>());
  EXPECT_GE(run.emulator.at("failsafe").at("events").get<double>(), 1.0);
  EXPECT_FALSE(run.emulator.at("crashed").get<bool>());
}

}  // namespace
}  // namespace spinner
