// RpmSensor: the delay in samples, the quantization, the noise's sigma.
#include "spinner/systems/sensors/rpm_sensor.h"

#include <cmath>

#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/primitives/vector_log.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems {
namespace {

/// rpm_i(t) = 10000 + 1000 i + 2000 t: a ramp per rotor.
class Ramp final : public LeafSystem {
 public:
  Ramp() { DeclareVectorOutputPort("rpm", 3, &Ramp::Calc, OutputDependence::kStateOnly); }
  static double Value(int i, double t) { return 10000.0 + 1000.0 * i + 2000.0 * t; }

 private:
  void Calc(const Context& c, Eigen::VectorXd* y) const {
    y->resize(3);
    for (int i = 0; i < 3; ++i) (*y)[i] = Value(i, c.get_time());
  }
};

VectorLogRecord RunEsc(const RpmSensorParams& p, double t_end) {
  DiagramBuilder builder;
  auto* ramp = builder.AddNamedSystem<Ramp>("ramp");
  auto* esc = builder.AddNamedSystem<RpmSensor>("esc", p);
  VectorLogOptions o;
  o.period = 1.0 / p.rate_hz;
  o.offset = 0.5 / p.rate_hz;
  auto* log = builder.AddNamedSystem<VectorLog>("log", 3, o);
  builder.Connect(ramp->get_output_port(0), esc->get_rpm_input_port());
  builder.Connect(esc->get_rpm_measured_output_port(), log->get_input_port(0));
  auto diagram = builder.Build();
  Simulator sim(*diagram);
  sim.AdvanceTo(t_end);
  return log->GetLog(diagram->GetSubsystemContext(*log, sim.get_context()));
}

TEST(RpmSensorTest, DelaysByWholeSamplesAndQuantizes) {
  RpmSensorParams p;
  p.noise_rpm = 0.0;
  p.quantum_rpm = 10.0;
  const RpmSensor esc(p);
  EXPECT_EQ(esc.delay_samples(), 2);  // 4 ms at 500 Hz
  const VectorLogRecord log = RunEsc(p, 0.2);
  for (int k = 0; k < log.num_samples(); ++k) {
    // Logged between samples k and k+1: the measurement of sample k - 2 (or the first).
    const double t_sampled = std::max(0, k - 2) / p.rate_hz;
    for (int i = 0; i < 3; ++i) {
      const double expected = 10.0 * std::round(Ramp::Value(i, t_sampled) / 10.0);
      EXPECT_DOUBLE_EQ(log.value(k)[i], expected) << k << " " << i;
      EXPECT_EQ(std::fmod(log.value(k)[i], 10.0), 0.0);
    }
  }
}

TEST(RpmSensorTest, NoiseHasItsSigmaAndIsSeeded) {
  RpmSensorParams p;
  p.noise_rpm = 25.0;
  p.quantum_rpm = 0.0;
  p.delay_s = 0.0;
  const VectorLogRecord a = RunEsc(p, 20.0), b = RunEsc(p, 20.0);
  double sum2 = 0, sum = 0;
  int n = 0;
  for (int k = 0; k < a.num_samples(); ++k) {
    for (int i = 0; i < 3; ++i) {
      const double e = a.value(k)[i] - Ramp::Value(i, k / p.rate_hz);
      sum += e;
      sum2 += e * e;
      ++n;
      EXPECT_EQ(a.value(k)[i], b.value(k)[i]);
    }
  }
  EXPECT_NEAR(sum / n, 0.0, 0.5);
  EXPECT_NEAR(std::sqrt(sum2 / n), 25.0, 0.5);
}

TEST(RpmSensorTest, BadParametersAreNamed) {
  RpmSensorParams p;
  p.delay_s = 0.003;  // 1.5 samples at 500 Hz
  EXPECT_MESSAGE(RpmSensor{p}, "delay_s", "whole number of samples");
  p = RpmSensorParams{};
  p.noise_rpm = -1.0;
  EXPECT_MESSAGE(RpmSensor{p}, "noise_rpm");
}

}  // namespace
}  // namespace spinner::systems
