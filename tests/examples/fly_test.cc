// Hardware in the loop on 127.0.0.1: spinner-fly (the flight stack on the RealtimeExecutor,
// MAVLink to the FCU, Livox SDK2 from the Mid-360) against spinner-fcu-emulator (the simulated
// vehicle behind those protocols), both as child processes with ephemeral ports, stopped only
// by their pids, every wait bounded. The tests: a 15 s real-time hover within 0.03 m RMS (the
// emulator's truth) and compared with the same hover in the Simulator, then a landing that
// ends on the ground at a low touchdown speed; a short link gap flown through (and a stranger's
// frames and malformed packets dropped and counted); a link loss beyond the hold answered by a
// landing; an operator's SIGINT answered by a landing too; no FCU at all: an error naming its
// address, and no motor command.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <cstring>
#include <vector>

#include <chrono>
#include <thread>

#include <signal.h>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <Eigen/Core>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "spinner/systems/hardware/mavlink_link.h"
#include "spinner/systems/hardware/udp_transport.h"
#include "spinner/viewer/replay_records.h"
#include "tests/test_utilities/child_process.h"
#include "tests/test_utilities/run_study.h"
#include "tests/viewer/ws_test_client.h"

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

// Per process: HIL tests of two builds (or two ctest runs) may run at once.
std::filesystem::path FreshDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / (name + "-" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// The emulator's truth (fcu_emulator.csv) of a flight that hovers until hover_end_s and then
/// lands: the hover's RMS distance from the start, and how the vehicle met the ground.
struct Truth {
  double hover_rms_m = std::numeric_limits<double>::quiet_NaN();
  double hover_max_tilt_deg = 0;
  double hover_yaw_rate_rad_s = 0;  ///< mean w_B.z over the hover
  bool touched_down = false;   ///< the feet reached the ground (z <= gear height + 5 mm)
  double touchdown_speed_m_s = std::numeric_limits<double>::quiet_NaN();  ///< max descent rate, last 0.1 s before
  double final_z_m = std::numeric_limits<double>::quiet_NaN(), final_tilt_deg = 0;
};

constexpr double kGearHeightM = 0.09;  // configs/spinner.yaml ground.gear_height_m: the origin at rest

Truth ReadTruth(const std::filesystem::path& csv, double hover_end_s) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  for (std::stringstream ss(line); std::getline(ss, line, ',');) names.push_back(line);
  const auto col = [&](const std::string& name) {
    return static_cast<int>(std::find(names.begin(), names.end(), name) - names.begin());
  };
  const int t_col = col("t"), z_col = col("z_m"), tilt_col = col("tilt_rad"), e_col = col("error_m"),
            yaw_col = col("yaw_rate_rad_s");
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> row;
    for (std::stringstream ss(line); std::getline(ss, line, ',');) row.push_back(std::stod(line));
    if (row.size() == names.size()) rows.push_back(row);
  }
  Truth truth;
  if (rows.empty()) return truth;
  double sum2 = 0;
  int n = 0;
  for (const auto& r : rows) {
    if (r[t_col] > hover_end_s) break;
    sum2 += r[e_col] * r[e_col], ++n;
    truth.hover_yaw_rate_rad_s += r[yaw_col];
    truth.hover_max_tilt_deg = std::max(truth.hover_max_tilt_deg, r[tilt_col] * 180.0 / M_PI);
  }
  truth.hover_rms_m = n > 0 ? std::sqrt(sum2 / n) : truth.hover_rms_m;
  if (n > 0) truth.hover_yaw_rate_rad_s /= n;
  for (std::size_t k = 1; k < rows.size(); ++k) {
    if (rows[k][z_col] > kGearHeightM + 0.005) continue;
    truth.touched_down = true;
    double v = 0;
    for (std::size_t j = k; j >= 1 && rows[k][t_col] - rows[j][t_col] <= 0.1; --j) {
      v = std::max(v, (rows[j - 1][z_col] - rows[j][z_col]) / (rows[j][t_col] - rows[j - 1][t_col]));
    }
    truth.touchdown_speed_m_s = v;
    break;
  }
  truth.final_z_m = rows.back()[z_col];
  truth.final_tilt_deg = rows.back()[tilt_col] * 180.0 / M_PI;
  return truth;
}

struct HilRun {
  nlohmann::json emulator, fly;
  std::filesystem::path emulator_csv;
  std::filesystem::path emulator_dir, fly_dir;
  std::string fly_log;
  int fly_status = -2;
};

/// What a test does while the flyer flies, given the flyer's stdout line that names its FCU
/// port ("our port N") and its Livox ports (once, when that line arrives).
using DuringFlight = std::function<void(const std::string& first_line, int point_port, int imu_port)>;

/// Starts the emulator, reads its port, flies spinner-fly against it, then lets the emulator
/// end on the silence of the flyer's commands.
/// With interrupt_after_s >= 0, SIGINT goes to the flyer that long after the line that names
/// its port (the flight's start, within the startup's few tens of ms), once.
HilRun FlyAgainstEmulator(const std::string& name, const std::vector<std::string>& emulator_sets,
                          const std::vector<std::string>& fly_sets, double fly_timeout_s,
                          const DuringFlight& during = nullptr, double interrupt_after_s = -1.0) {
  const auto emu_dir = FreshDir(name + "-emulator"), fly_dir = FreshDir(name + "-fly");
  const int point_port = FreeUdpPort(), imu_port = FreeUdpPort();
  std::vector<std::string> emu_args = {"--quiet", "--out", emu_dir.string(),
                                       "--set", "livox.point_port=" + std::to_string(point_port),
                                       "--set", "livox.imu_port=" + std::to_string(imu_port),
                                       "--set", "stop_after_silence_s=1.5", "--set", "mavlink.bind_port=0",
                                       "--set", "livox.discovery_port=0", "--set", "livox.command_port=0"};
  for (const std::string& s : emulator_sets) emu_args.insert(emu_args.end(), {"--set", s});
  ChildProcess emulator("spinner-fcu-emulator", emu_args, emu_dir / "log.txt");
  const std::string ready = emulator.ReadLine(20.0);
  EXPECT_FALSE(ready.empty()) << ReadFile(emu_dir / "log.txt");
  HilRun run;
  if (ready.empty()) return run;
  const nlohmann::json ports = nlohmann::json::parse(ready);
  const int mavlink_port = ports.at("mavlink_port").get<int>();
  // The flyer as on the vehicle: SCHED_FIFO and locked memory when permitted (as root), its
  // NMPC and LIO on worker threads below its loop; ephemeral control-plane ports.
  std::vector<std::string> fly_args = {"--out", fly_dir.string(),
                                       "--set", "fcu.port=" + std::to_string(mavlink_port),
                                       "--set", "livox.point_port=" + std::to_string(point_port),
                                       "--set", "livox.imu_port=" + std::to_string(imu_port),
                                       "--set", "livox.discovery_port=" +
                                                    std::to_string(ports.at("livox_discovery_port").get<int>()),
                                       "--set", "livox.discovery_bind_port=0", "--set", "livox.command_bind_port=0",
                                       "--set", "flight.realtime_priority=true"};
  for (const std::string& s : fly_sets) fly_args.insert(fly_args.end(), {"--set", s});
  {
    ChildProcess fly("spinner-fly", fly_args, fly_dir / "stderr.txt");
    std::string out, line;
    bool during_called = false, started = false, interrupted = false;
    const auto t0 = std::chrono::steady_clock::now();
    auto t_start = t0;
    while (::spinner::testing::SecondsSince(t0) < fly_timeout_s) {
      line = fly.ReadLine(interrupt_after_s >= 0.0 ? 0.02 : 0.5);
      if (!started && line.find("our port ") != std::string::npos) {
        started = true;
        t_start = std::chrono::steady_clock::now();
      }
      if (started && !interrupted && interrupt_after_s >= 0.0 &&
          ::spinner::testing::SecondsSince(t_start) >= interrupt_after_s) {
        fly.Signal(SIGINT);
        interrupted = true;
      }
      // The line that names the flyer's FCU port (after the Livox control plane's line).
      if (!during_called && during && line.find("our port ") != std::string::npos) {
        during(line, point_port, imu_port);
        during_called = true;
      }
      if (!line.empty()) out += line + "\n";
      if (fly.Wait(0.0)) break;
    }
    // What it printed just before it exited may still be in the pipe (a busy machine's run
    // missed "FCU link lost" so): read to the end (at the end of the pipe ReadLine returns at once).
    if (fly.Wait(0.0)) {
      for (int i = 0; i < 200; ++i) {
        line = fly.ReadLine(0.05);
        if (!line.empty()) out += line + "\n";
      }
    }
    EXPECT_TRUE(fly.Wait(5.0)) << "spinner-fly did not end within " << fly_timeout_s << " s";
    run.fly_status = fly.exit_status();
    run.fly_log = out + ReadFile(fly_dir / "stderr.txt");
  }
  EXPECT_TRUE(emulator.Wait(15.0)) << "the emulator did not end after the flyer's silence";
  EXPECT_EQ(emulator.exit_status(), 0) << ReadFile(emu_dir / "log.txt");
  if (std::filesystem::exists(emu_dir / "results.json")) run.emulator = ReadJson(emu_dir / "results.json");
  if (std::filesystem::exists(fly_dir / "results.json")) run.fly = ReadJson(fly_dir / "results.json");
  run.emulator_csv = emu_dir / "fcu_emulator.csv";
  run.emulator_dir = emu_dir;
  run.fly_dir = fly_dir;
  return run;
}

/// The landing's truth: on the ground (resting on its feet, level) after a touchdown slower
/// than a fall from the hover height (sqrt(2 g 1.11 m) = 4.7 m/s) by far.
void ExpectLanded(const Truth& truth, const std::string& log) {
  EXPECT_TRUE(truth.touched_down) << log;
  EXPECT_LE(truth.touchdown_speed_m_s, 0.5) << log;
  EXPECT_NEAR(truth.final_z_m, kGearHeightM, 0.02) << log;
  EXPECT_LE(truth.final_tilt_deg, 10.0) << log;
}

TEST(FlyEmulatorTest, HoversFifteenSecondsInRealTimeAgreesWithTheSimulatorAndLands) {
  const HilRun run = FlyAgainstEmulator("spinner-hil-hover", {}, {"flight.duration_s=15"}, 80.0);
  ASSERT_EQ(run.fly_status, 0) << run.fly_log;
  ASSERT_FALSE(run.fly.is_null()) << run.fly_log;
  ASSERT_FALSE(run.emulator.is_null());
  EXPECT_EQ(run.fly.at("stop_reason").get<std::string>(), "landed") << run.fly_log;
  EXPECT_EQ(run.fly.at("landing").at("cause").get<std::string>(), "mission end");
  EXPECT_TRUE(run.fly.at("landing").at("touched_down").get<bool>());
  EXPECT_FALSE(run.fly.at("link_lost").at("detected").get<bool>());
  // The truth (the emulator's, over the hover: the emulator's clock starts at the first
  // command, a few ms after the flyer's): a hover within 0.03 m RMS, then on the ground.
  const Truth truth = ReadTruth(run.emulator_csv, 14.9);
  const double rms = truth.hover_rms_m;
  std::printf("HIL hover: truth RMS %.4f m, max tilt %.1f deg; estimate RMS %.4f m; LIO %g frames; NMPC %g solves, "
              "%g failures; lateness p99 %.0f us; landing %.2f s, touchdown %.3f m/s, final z %.4f m; link gaps %g "
              "(longest %.3f s)\n",
              rms, truth.hover_max_tilt_deg, run.fly.at("hover_rms_m").get<double>(),
              run.fly.at("lio").at("frames").get<double>(), run.fly.at("nmpc").at("solves").get<double>(),
              run.fly.at("nmpc").at("failures").get<double>(), run.fly.at("executor").at("lateness_us").at("p99").get<double>(),
              run.fly.at("landing").at("duration_s").get<double>(), truth.touchdown_speed_m_s, truth.final_z_m,
              run.fly.at("link").at("gaps").get<double>(), run.fly.at("link").at("longest_gap_s").get<double>());
  // Measured 0.0120-0.0130 m in three flights (0.0109-0.0144 m over the five runs the
  // comparison below cites); bound about 2x, which the comparison with the Simulator tightens
  // further. With another study running on the 2 cores the flight itself can fail (NMPC solves
  // over the period, the link timing out, RMS of metres), whatever the bound: the test runs
  // alone (RUN_SERIAL). LIO frames: measured 145-147 of the 150 in every flight that lasted.
  EXPECT_LE(rms, 0.03);
  EXPECT_LE(truth.hover_max_tilt_deg, 30.0);
  ExpectLanded(truth, run.fly_log);
  EXPECT_GT(run.fly.at("lio").at("frames").get<double>(), 140.0);
  // Every dropping counter is reported (and nothing was dropped on a clean loopback flight).
  const nlohmann::json& wire = run.fly.at("wire");
  for (const char* key : {"bad_crc", "truncated", "unknown_message_id", "bad_length", "bad_incompat_flags",
                          "unsigned_rejected", "bad_signature", "replayed", "skipped_bytes"}) {
    EXPECT_EQ(wire.at("mavlink").at(key).get<double>(), 0.0) << key;
  }
  EXPECT_EQ(wire.at("fcu_udp").at("foreign_datagrams").get<double>(), 0.0);
  EXPECT_EQ(wire.at("fcu_imu").at("rejected").get<double>(), 0.0);
  EXPECT_EQ(run.fly.at("indi").at("rejected").get<double>(), 0.0);
  EXPECT_GT(run.fly.at("indi").at("updates").get<double>(), 0.0);
  for (const char* source : {"livox_points", "livox_imu"}) {
    for (const char* reason : {"too_short", "bad_version", "truncated", "length_mismatch", "bad_data_type",
                               "bad_dot_num", "bad_crc"}) {
      EXPECT_EQ(wire.at(source).at("dropped").at(reason).get<double>(), 0.0) << source << " " << reason;
    }
  }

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
  const double hil_yaw = truth.hover_yaw_rate_rad_s;  // the emulator's own mean includes the landing
  const double sim_yaw = sim.at("still_air").at("mean_yaw_rate_rad_s").get<double>();
  std::printf("Simulator hover: RMS %.4f m, yaw rate %.3f rad/s; HIL: RMS %.4f m, yaw rate %.3f rad/s\n", sim_rms,
              sim_yaw, rms, hil_yaw);
  // The spin is the plates': measured 0.05-0.12 % off the Simulator's in three flights (in
  // flights that failed other checks on a loaded machine 0.02-0.65 %, and 6.5 % in one that
  // drifted 3.9 m away); tolerance 0.5 %.
  EXPECT_NEAR(hil_yaw, sim_yaw, 0.005 * std::abs(sim_yaw));
  // The hover sits at the noise floor (~1 cm), where a real-time run varies by a few mm from run
  // to run: 0.0109 to 0.0144 m over five runs with whole LiDAR frames sent at the frame's end,
  // 0.0066 m since the emulator sends each packet when its points are due (the LIO gets each
  // frame ~100 ms sooner), against the Simulator's 0.0114 m. Not worse than the Simulator by
  // more than 20 %, or 4 mm when 20 % of 1 cm is below that spread.
  EXPECT_LE(rms - sim_rms, std::max(0.2 * sim_rms, 0.004))
      << "hover RMS: HIL " << rms << " m, Simulator " << sim_rms << " m";
  // The replays (docs/replay.md). spinner-fly's: what the stack knew (no truth), sampled on its
  // loop thread; the emulator's: the truth.
  {
    const nlohmann::json m = ReadJson(run.fly_dir / "replay" / "manifest.json");
    EXPECT_EQ(m.at("study"), "fly");
    EXPECT_TRUE(m.at("layers").contains("horizon"));
    EXPECT_FALSE(m.at("layers").contains("frames"));  // the LIO's filter is its worker's
    const auto poses = ::spinner::viewer::ReadRecordFile((run.fly_dir / "replay" / "poses.bin").string());
    EXPECT_EQ(m.at("layers").at("poses").at("records").get<std::size_t>(), poses.size());
    EXPECT_GT(poses.size(), 1500u);  // 100 Hz over the 15 s hover and the landing
    const auto mid = ::spinner::viewer::DecodePose(poses[poses.size() / 2].data(), poses[poses.size() / 2].size());
    EXPECT_TRUE(std::isnan(mid.true_p.x()));
    EXPECT_NEAR(mid.est_p.z(), 1.2f, 0.2f);
    EXPECT_TRUE(mid.ref_p.allFinite());
    EXPECT_GT(mid.rotor_rad_s.minCoeff(), 300.0f);
    EXPECT_GT(m.at("layers").at("horizon").at("records").get<double>(), 200.0);
    std::printf("HIL replay: spinner-fly's sampling on the loop thread median %.1f us, p99 %.1f us, max %.1f us\n",
                run.fly.at("replay").at("sample_us").at("median").get<double>(),
                run.fly.at("replay").at("sample_us").at("p99").get<double>(),
                run.fly.at("replay").at("sample_us").at("max").get<double>());
    const nlohmann::json e = ReadJson(run.emulator_dir / "replay" / "manifest.json");
    EXPECT_EQ(e.at("study"), "fcu_emulator");
    const auto truth_poses = ::spinner::viewer::ReadRecordFile((run.emulator_dir / "replay" / "poses.bin").string());
    ASSERT_GT(truth_poses.size(), 700u);  // 50 Hz (csv_rate_hz)
    const auto t = ::spinner::viewer::DecodePose(truth_poses[400].data(), truth_poses[400].size());
    EXPECT_NEAR(t.true_p.z(), 1.2f, 0.1f);
    EXPECT_TRUE(std::isnan(t.est_p.x()));
    EXPECT_NEAR(t.true_q.norm(), 1.0f, 1e-5f);
  }
}

// A 0.3 s silence of the emulator (a lagging FCU): shorter than flight.link_hold_s, flown
// through on the last commands; the gap is counted. Meanwhile a stranger on loopback sends the
// flyer's FCU port 30 valid HIGHRES_IMU frames of 20 rad/s, and malformed datagrams to both
// Livox ports: the frames reach nothing (the vehicle stays level) and all are counted.
TEST(FlyEmulatorTest, AShortGapIsFlownThroughAndForeignOrMalformedInputIsDroppedAndCounted) {
  const auto during = [](const std::string& first_line, int point_port, int imu_port) {
    const std::size_t at = first_line.find("our port ");
    ASSERT_NE(at, std::string::npos) << first_line;
    const int fly_port = std::stoi(first_line.substr(at + 9));
    systems::hardware::UdpTransportParams sp;
    sp.remote_address = "127.0.0.1";
    sp.remote_port = fly_port;
    systems::hardware::MavlinkLinkParams as_fcu;  // the FCU's ids: only the address differs
    as_fcu.component_id = 1;
    systems::hardware::MavlinkLink stranger(std::make_unique<systems::hardware::UdpTransport>(sp), as_fcu);
    systems::hardware::HighresImu forged;
    forged.xgyro = forged.ygyro = forged.zgyro = 20.0f;
    for (int i = 0; i < 30; ++i) stranger.Send(forged);
    for (const int port : {point_port, imu_port}) {
      sp.remote_port = port;
      systems::hardware::UdpTransport livox(sp);
      const std::uint8_t junk[10] = {0};  // shorter than a Livox header
      livox.Send(junk, sizeof(junk));
    }
  };
  const HilRun run = FlyAgainstEmulator("spinner-hil-gap", {"silence.at_s=4.0", "silence.duration_s=0.3"},
                                        {"flight.duration_s=8"}, 60.0, during);
  ASSERT_EQ(run.fly_status, 0) << run.fly_log;
  ASSERT_FALSE(run.fly.is_null()) << run.fly_log;
  ASSERT_FALSE(run.emulator.is_null());
  EXPECT_TRUE(run.emulator.at("silence").at("applied").get<bool>());
  EXPECT_EQ(run.fly.at("stop_reason").get<std::string>(), "landed") << run.fly_log;
  EXPECT_EQ(run.fly.at("landing").at("cause").get<std::string>(), "mission end");
  EXPECT_FALSE(run.fly.at("link_lost").at("detected").get<bool>());
  EXPECT_GE(run.fly.at("link").at("gaps").get<double>(), 1.0);
  const double longest = run.fly.at("link").at("longest_gap_s").get<double>();
  EXPECT_GE(longest, 0.25) << run.fly_log;
  EXPECT_LE(longest, 0.5) << run.fly_log;
  const nlohmann::json& wire = run.fly.at("wire");
  EXPECT_EQ(wire.at("fcu_udp").at("foreign_datagrams").get<double>(), 30.0);
  EXPECT_GE(wire.at("livox_points").at("dropped").at("too_short").get<double>(), 1.0);
  EXPECT_GE(wire.at("livox_imu").at("dropped").at("too_short").get<double>(), 1.0);
  const Truth truth = ReadTruth(run.emulator_csv, 7.9);
  EXPECT_LE(truth.hover_max_tilt_deg, 10.0);  // the forged 20 rad/s reached nothing
  EXPECT_LE(truth.hover_rms_m, 0.05);
  ExpectLanded(truth, run.fly_log);
}

// A 0.5 s silence, beyond a hold of 0.25 s (flight.link_hold_s), within link_cut_s (2 s): the
// flyer lands on its last estimate (the commands go on; the link returns during the descent)
// and says so. (The emulator's silence mutes the Livox data too, so the LIO is blind for as
// long: with a 1 s silence it lost its track in the one run tried, a limit of the LIO.)
TEST(FlyEmulatorTest, ALinkLossBeyondTheHoldLandsInsteadOfFalling) {
  const HilRun run = FlyAgainstEmulator("spinner-hil-loss", {"silence.at_s=4.0", "silence.duration_s=0.5"},
                                        {"flight.duration_s=20", "flight.link_hold_s=0.25"}, 60.0);
  ASSERT_EQ(run.fly_status, 0) << run.fly_log;
  ASSERT_FALSE(run.fly.is_null()) << run.fly_log;
  ASSERT_FALSE(run.emulator.is_null());
  EXPECT_TRUE(run.emulator.at("silence").at("applied").get<bool>());
  EXPECT_EQ(run.fly.at("stop_reason").get<std::string>(), "link lost") << run.fly_log;
  EXPECT_TRUE(run.fly.at("link_lost").at("detected").get<bool>());
  EXPECT_EQ(run.fly.at("landing").at("cause").get<std::string>(), "link lost");
  EXPECT_TRUE(run.fly.at("landing").at("touched_down").get<bool>()) << run.fly_log;
  // The landing began the hold into the silence (at the supervisor's next update).
  EXPECT_NEAR(run.fly.at("landing").at("start_s").get<double>(), 4.25, 0.1);
  EXPECT_NE(run.fly_log.find("FCU link lost"), std::string::npos) << run.fly_log;
  EXPECT_GE(run.fly.at("safe_state").at("stop_commands_sent").get<double>(), 1.0);
  ExpectLanded(ReadTruth(run.emulator_csv, 4.0), run.fly_log);
}

// The operator's Ctrl-C mid-hover: spinner-fly lands (as at the mission's end, from where the
// estimate is) and only then stops the motors, instead of cutting them 1.2 m up.
TEST(FlyEmulatorTest, ASignalLandsBeforeTheMotorsStop) {
  const HilRun run = FlyAgainstEmulator("spinner-hil-sigint", {}, {"flight.duration_s=30"}, 60.0, nullptr, 4.0);
  ASSERT_EQ(run.fly_status, 0) << run.fly_log;
  ASSERT_FALSE(run.fly.is_null()) << run.fly_log;
  ASSERT_FALSE(run.emulator.is_null());
  EXPECT_EQ(run.fly.at("stop_reason").get<std::string>(), "landed") << run.fly_log;
  EXPECT_EQ(run.fly.at("landing").at("cause").get<std::string>(), "land requested");
  EXPECT_TRUE(run.fly.at("landing").at("touched_down").get<bool>()) << run.fly_log;
  // The signal came 4 s into the flight (startup and scheduling add a little), far before the
  // 30 s mission's end.
  const double start_s = run.fly.at("landing").at("start_s").get<double>();
  EXPECT_GT(start_s, 3.5) << run.fly_log;
  EXPECT_LT(start_s, 8.0) << run.fly_log;
  const Truth truth = ReadTruth(run.emulator_csv, start_s - 0.05);
  EXPECT_LE(truth.hover_rms_m, 0.05);
  ExpectLanded(truth, run.fly_log);
}

/// A TCP port that was free a moment ago (for a live view's server).
int FreeTcpPort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  int port = 0;
  socklen_t length = sizeof(a);
  if (fd >= 0 && ::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof(a)) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &length) == 0) {
    port = ntohs(a.sin_port);
  }
  if (fd >= 0) ::close(fd);
  return port;
}

/// What a viewer saw of a live stream: the manifest, then the pose records (docs/replay.md:
/// f64 t at 0, f32 true_p at 8, est_p at 36, after the 4-byte layer header).
struct LiveSeen {
  nlohmann::json manifest;
  std::vector<double> t;
  std::vector<Eigen::Vector3d> true_p, est_p;
  int horizons = 0, others = 0;  ///< horizon records (layer 2), records of any other layer
};
LiveSeen WatchLive(int port, double seconds) {
  LiveSeen seen;
  ::spinner::viewer::testing::WsTestClient client(port);
  if (!client.Handshake("/live")) return seen;
  const auto first = client.ReadFrame(5.0);
  if (!first || first->opcode != 1) return seen;
  seen.manifest = nlohmann::json::parse(first->text());
  const auto t0 = std::chrono::steady_clock::now();
  while (::spinner::testing::SecondsSince(t0) < seconds) {
    const auto f = client.ReadFrame(1.0);
    if (!f) break;
    if (f->opcode != 2 || f->payload.size() < 12) continue;
    if (f->payload[0] == 2) ++seen.horizons;
    if (f->payload[0] != 1 || f->payload.size() != 4 + 112) {
      if (f->payload[0] != 2) ++seen.others;
      continue;
    }
    const std::uint8_t* r = f->payload.data() + 4;
    double t = 0;
    float p[3], e[3];
    std::memcpy(&t, r, 8);
    std::memcpy(p, r + 8, 12);
    std::memcpy(e, r + 36, 12);
    seen.t.push_back(t);
    seen.true_p.emplace_back(p[0], p[1], p[2]);
    seen.est_p.emplace_back(e[0], e[1], e[2]);
  }
  client.Close();
  return seen;
}

// The live view (viewer.live_port): a viewer connected to spinner-fly and one connected to the
// emulator mid-flight get the manifest, then the pose records as they are taken -- the flyer's
// estimate and the emulator's truth, both at the hover point, in increasing time -- and the
// flight is as good as without them.
TEST(FlyEmulatorTest, BothStreamTheFlightLiveToAViewer) {
  const int fly_port = FreeTcpPort(), emulator_port = FreeTcpPort();
  ASSERT_GT(fly_port, 0);
  ASSERT_GT(emulator_port, 0);
  LiveSeen fly_seen, emulator_seen;
  const auto during = [&](const std::string&, int, int) {
    std::thread emulator_viewer([&] { emulator_seen = WatchLive(emulator_port, 3.0); });
    fly_seen = WatchLive(fly_port, 3.0);
    emulator_viewer.join();
  };
  const HilRun run = FlyAgainstEmulator("spinner-hil-live", {"viewer.live_port=" + std::to_string(emulator_port)},
                                        {"flight.duration_s=6", "viewer.live_port=" + std::to_string(fly_port)},
                                        60.0, during);
  ASSERT_EQ(run.fly_status, 0) << run.fly_log;
  ASSERT_FALSE(run.fly.is_null()) << run.fly_log;
  ASSERT_FALSE(run.emulator.is_null());
  const Eigen::Vector3d hover(26.0, 7.5, 1.2);
  for (const LiveSeen* seen : {&fly_seen, &emulator_seen}) {
    ASSERT_TRUE(seen->manifest.is_object()) << run.fly_log;
    EXPECT_EQ(seen->manifest.at("format").get<std::string>(), "spinner-replay");
    EXPECT_TRUE(seen->manifest.at("live").get<bool>());
    EXPECT_EQ(seen->others, 0);
    // 3 s at 100 Hz (the flyer) and 50 Hz (the emulator's truth, its csv_rate_hz); a viewer
    // is allowed to miss records, so at least half.
    EXPECT_GE(seen->t.size(), 75u) << run.fly_log;
    EXPECT_TRUE(std::is_sorted(seen->t.begin(), seen->t.end()));
  }
  EXPECT_EQ(fly_seen.manifest.at("study").get<std::string>(), "fly");
  EXPECT_GE(fly_seen.horizons, 30) << "the NMPC's horizon at 20 Hz (replay.horizon_rate_hz)";
  EXPECT_EQ(emulator_seen.horizons, 0);  // the emulator has the truth's poses only
  EXPECT_EQ(emulator_seen.manifest.at("study").get<std::string>(), "fcu_emulator");
  for (std::size_t i = 0; i < fly_seen.est_p.size(); ++i) {
    EXPECT_TRUE(std::isnan(fly_seen.true_p[i].x()));  // the flyer has no truth
    EXPECT_LT((fly_seen.est_p[i] - hover).norm(), 0.3) << "t = " << fly_seen.t[i];
  }
  for (std::size_t i = 0; i < emulator_seen.true_p.size(); ++i) {
    EXPECT_TRUE(std::isnan(emulator_seen.est_p[i].x()));  // the emulator has no estimate
    EXPECT_LT((emulator_seen.true_p[i] - hover).norm(), 0.3) << "t = " << emulator_seen.t[i];
  }
  // What the flyer says it sent covers what the viewer read, and it dropped nothing for a
  // viewer that kept up.
  EXPECT_GE(run.fly.at("viewer").at("live").at("records_sent").get<double>(),
            static_cast<double>(fly_seen.t.size()));
  EXPECT_EQ(run.fly.at("viewer").at("live").at("dropped").at("queue_full").get<double>(), 0.0);
  EXPECT_GE(run.emulator.at("viewer").at("live").at("records_sent").get<double>(),
            static_cast<double>(emulator_seen.t.size()));
  EXPECT_EQ(run.fly.at("stop_reason").get<std::string>(), "landed") << run.fly_log;
  ExpectLanded(ReadTruth(run.emulator_csv, 5.9), run.fly_log);
}

// No FCU: a socket that listens and never answers. spinner-fly exits with an error naming the
// address within fcu.first_frame_timeout_s (and startup), and never commands a motor.
TEST(FlyEmulatorTest, NoFirstFrameIsAnErrorNamingTheFcuAndNothingIsArmed) {
  systems::hardware::MavlinkLink silent(std::make_unique<systems::hardware::UdpTransport>(
      systems::hardware::UdpTransportParams{}));
  const int port = static_cast<systems::hardware::UdpTransport&>(silent.transport()).local_port();
  const auto dir = FreshDir("spinner-hil-no-fcu");
  ChildProcess fly("spinner-fly",
                   {"--out", dir.string(), "--set", "fcu.port=" + std::to_string(port), "--set",
                    "livox.point_port=" + std::to_string(FreeUdpPort()), "--set",
                    "livox.imu_port=" + std::to_string(FreeUdpPort()), "--set", "flight.realtime_priority=false",
                    "--set", "livox.control=false",  // no sensor either: the FCU's silence is the error
                    "--set", "flight.duration_s=15", "--set", "fcu.first_frame_timeout_s=1.0"},
                   dir / "stderr.txt");
  std::uint64_t commands = 0, nonzero = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while (::spinner::testing::SecondsSince(t0) < 30.0 && !fly.Wait(0.0)) {
    silent.Poll(0.0);
    if (silent.actuator_target().count != commands) {
      commands = silent.actuator_target().count;
      for (float c : silent.actuator_target().message.controls) nonzero += c != 0.0f ? 1 : 0;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_TRUE(fly.Wait(5.0));
  silent.Poll(0.0);
  const std::string log = ReadFile(dir / "stderr.txt");
  EXPECT_NE(fly.exit_status(), 0) << log;
  EXPECT_LE(::spinner::testing::SecondsSince(t0), 10.0);
  EXPECT_NE(log.find("127.0.0.1:" + std::to_string(port)), std::string::npos) << log;
  EXPECT_NE(log.find("first_frame_timeout_s"), std::string::npos) << log;
  EXPECT_EQ(nonzero, 0u) << commands << " commands";  // only the safe state's stops, if any
  EXPECT_GE(silent.heartbeat().count, 1u);              // it did talk to the FCU
  EXPECT_FALSE(std::filesystem::exists(dir / "results.json"));
}

}  // namespace
}  // namespace spinner
