#include "examples/support/hardware_log.h"

#include "spinner/study/csv_writer.h"
#include "spinner/systems/controllers/nmpc.h"
#include "spinner/systems/primitives/mux.h"

namespace spinner::examples {

namespace {
constexpr int kLio = 20;  // the LIO's health in the log, after estimate [13], rpm_cmd [3], link [4]
}  // namespace

HardwareLog AddHardwareLog(systems::DiagramBuilder* builder, const diagrams::HardwareVehicle& v,
                           const diagrams::FlightStack& stack, double sample_s, double duration_s,
                           double nmpc_rate_hz) {
  constexpr int kLioHealth = systems::estimators::kHealthSize;
  auto* mux = builder->AddNamedSystem<systems::Mux>("log_mux", std::vector<int>{13, 3, 4, kLioHealth});
  builder->Connect(*stack.estimate, mux->get_input_port(0));
  builder->Connect(*stack.rpm_cmd, mux->get_input_port(1));
  builder->Connect(v.link_health->get_link_health_output_port(), mux->get_input_port(2));
  builder->Connect(stack.lio->get_health_output_port(), mux->get_input_port(3));
  HardwareLog log;
  log.log = builder->AddNamedSystem<systems::VectorLog>(
      "log", kLio + kLioHealth, systems::VectorLogOptions{sample_s, 0.0, static_cast<int>(duration_s / sample_s) + 16});
  builder->Connect(mux->get_output_port(0), log.log->get_input_port(0));
  const double period = 1.0 / nmpc_rate_hz;
  log.nmpc = builder->AddNamedSystem<systems::VectorLog>(
      "nmpc_log", systems::NmpcStats::kSize,
      systems::VectorLogOptions{period / 2, period / 4, static_cast<int>(2 * duration_s / period) + 16});
  builder->Connect(stack.nmpc->get_stats_output_port(), log.nmpc->get_input_port(0));
  return log;
}

HardwareRecord ReadHardwareLog(const HardwareLog& log, const systems::Diagram& diagram, const systems::Context& root,
                               const Eigen::Vector3d& hover, const std::filesystem::path& file) {
  namespace h = systems::estimators;
  HardwareRecord r;
  const systems::VectorLogRecord& rec = log.log->GetLog(diagram.GetSubsystemContext(*log.log, root));
  study::CsvWriter csv(file, {"t", "est_x_m", "est_y_m", "est_z_m", "rpm_cmd_0", "rpm_cmd_1", "rpm_cmd_2",
                              "link_age_s", "link_frames", "lio_frames", "lio_matched", "lio_ms", "hover_error_m"});
  double last_frames = 0;
  for (int k = 0; k < rec.num_samples(); ++k) {
    const auto y = rec.value(k);
    const double e = (y.head<3>() - hover).norm();
    const double frames = y[kLio + h::kHealthFrames];
    if (frames > last_frames) r.lio_ms.push_back(y[kLio + h::kHealthWallMs]);
    last_frames = frames;
    if (y[kLio + h::kHealthInitialized] > 0.5) r.hover_error_m.push_back(e);
    csv.AddRow({rec.time(k), y[0], y[1], y[2], y[13], y[14], y[15], y[16], y[17], frames,
                y[kLio + h::kHealthPointsMatched], y[kLio + h::kHealthWallMs], e});
  }
  csv.Close();
  const systems::VectorLogRecord& solves = log.nmpc->GetLog(diagram.GetSubsystemContext(*log.nmpc, root));
  double last_solves = 0;
  for (int k = 0; k < solves.num_samples(); ++k) {
    const auto s = solves.value(k);
    if (s[systems::NmpcStats::kSolves] == last_solves) continue;
    last_solves = s[systems::NmpcStats::kSolves];
    r.solve_ms.push_back(s[systems::NmpcStats::kSolveMs]);
  }
  return r;
}

void SetExecutorResults(study::Results* results, const systems::RealtimeExecutor& executor, bool event_driven) {
  const systems::RealtimeStats& st = executor.Stats();
  results->Set("executor.lateness_us.p50", 1e6 * st.lateness.p50);
  results->Set("executor.lateness_us.p99", 1e6 * st.lateness.p99);
  results->Set("executor.lateness_us.max", 1e6 * st.lateness.max);
  results->Set("executor.deadline_misses", static_cast<double>(st.deadline_misses));
  results->Set("executor.overruns", static_cast<double>(st.overruns));
  results->Set("executor.max_handler_ms", 1e3 * st.max_handler_duration);
  results->Set("executor.environment", executor.environment().description);
  results->Set("executor.event_driven", event_driven);
  results->Set("executor.message_events", static_cast<double>(st.message_events));
  results->Set("executor.message_latency_us.p99", 1e6 * st.message_latency.p99);
}

void SetWireResults(study::Results* results, const diagrams::HardwareVehicle& v) {
  results->Set("wire.mavlink_frames", static_cast<double>(v.link->frames()));
  results->Set("wire.mavlink_dropped", static_cast<double>(v.link->dropped()));
  results->Set("wire.mavlink_lost", static_cast<double>(v.link->lost()));
  results->Set("wire.command_send_failures", static_cast<double>(v.motors->send_failures()));
}

}  // namespace spinner::examples
