#include "spinner/physics/simbody_native_run.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <iomanip>
#include <sstream>
#include <string>

#include "tests/physics/torque_free_body.h"

namespace spinner::physics {
namespace {

using Eigen::VectorXd;

std::string Sci(double v) {
  std::ostringstream out;
  out << std::scientific << std::setprecision(3) << v;
  return out.str();
}

NativeRunOptions TorqueFreeOptions(SimbodyIntegratorKind kind, double accuracy) {
  SimbodyPlant plant(test::VehicleSpec(false));
  NativeRunOptions options;
  options.integrator = kind;
  options.accuracy = accuracy;
  options.duration_s = 10.0;
  options.x0 = test::InitialContext(plant)->get_continuous_state_vector();
  return options;
}

// The largest of the quaternion difference and the relative differences of
// w and p between two final states [q; u].
double Discrepancy(const VectorXd& a, const VectorXd& b) {
  const double dq = (a.head<4>() - b.head<4>()).norm();
  const double dw = (a.segment<3>(7) - b.segment<3>(7)).norm() / b.segment<3>(7).norm();
  const double dp = (a.segment<3>(4) - b.segment<3>(4)).norm() / b.segment<3>(4).norm();
  return std::max({dq, dw, dp});
}

VectorXd Final(const NativeRunResult& r) {
  VectorXd x(r.q.size() + r.u.size());
  x << r.q, r.u;
  return x;
}

NativeRunResult RunNative(SimbodyIntegratorKind kind, double accuracy) {
  return RunSimbodyNative(test::VehicleSpec(false), TorqueFreeOptions(kind, accuracy));
}

// Simbody's tightest run here, the reference of the two tests after this one.
const VectorXd& MersonReference() {
  static const VectorXd x = Final(RunNative(SimbodyIntegratorKind::kRungeKuttaMerson, 1e-10));
  return x;
}

TEST(SimbodyNativeRun, RungeKuttaMersonAgreesWithSpinnerRk4) {
  const NativeRunResult r = RunNative(SimbodyIntegratorKind::kRungeKuttaMerson, 1e-8);
  EXPECT_DOUBLE_EQ(r.time_s, 10.0);
  EXPECT_GT(r.steps, 100);
  EXPECT_GE(r.realizations, 4 * r.steps);
  // Spinner: RK4, h = 1e-4, 10 s (energy conserved to ~1e-13, see
  // simbody_plant_test). Merson's global error at 1e-8 (~2e-6) dominates...
  const VectorXd& rk4 = test::TorqueFreeRun().x_final;
  const double d = Discrepancy(Final(r), rk4);
  EXPECT_LT(d, 5e-6);
  RecordProperty("discrepancy", Sci(d));
  RecordProperty("steps", std::to_string(r.steps));
  RecordProperty("realizations", std::to_string(r.realizations));
  RecordProperty("wall_s", Sci(r.wall_s));
  // ...and shrinks with the accuracy: the two agree, not just come close.
  const double d_tight = Discrepancy(MersonReference(), rk4);
  EXPECT_LT(d_tight, 1e-7);
  EXPECT_LT(d_tight, 0.05 * d);
}

TEST(SimbodyNativeRun, RungeKuttaFeldbergConverges) {
  const NativeRunResult r = RunNative(SimbodyIntegratorKind::kRungeKuttaFeldberg, 1e-8);
  EXPECT_DOUBLE_EQ(r.time_s, 10.0);
  const double d = Discrepancy(Final(r), MersonReference());
  EXPECT_LT(d, 1e-5);
  EXPECT_LT(Discrepancy(Final(RunNative(SimbodyIntegratorKind::kRungeKuttaFeldberg, 1e-6)),
                        MersonReference()),
            1e-3);
  RecordProperty("discrepancy", Sci(d));
  RecordProperty("steps", std::to_string(r.steps));
}

TEST(SimbodyNativeRun, CPodesBdfRuns) {
  // Simbody's CPodes is its bundled SUNDIALS 2.x: this also guards the link
  // clash with SUNDIALS 6 (docs/design.md, "Dependencies").
  const NativeRunResult r = RunNative(SimbodyIntegratorKind::kCPodesBdf, 1e-6);
  EXPECT_DOUBLE_EQ(r.time_s, 10.0);
  EXPECT_GT(r.steps, 100);
  EXPECT_LT(std::abs(1.0 - r.q.head<4>().norm()), 1e-5);
  const double d = Discrepancy(Final(r), MersonReference());
  EXPECT_LT(d, 1e-3);
  const NativeRunResult tight = RunNative(SimbodyIntegratorKind::kCPodesBdf, 1e-8);
  EXPECT_LT(Discrepancy(Final(tight), MersonReference()), 1e-5);
  RecordProperty("discrepancy", Sci(d));
  RecordProperty("steps", std::to_string(r.steps));
  RecordProperty("realizations", std::to_string(r.realizations));
  RecordProperty("wall_s", Sci(r.wall_s));
}

TEST(SimbodyNativeRun, NamesAndBadOptions) {
  for (auto kind :
       {SimbodyIntegratorKind::kRungeKuttaMerson, SimbodyIntegratorKind::kRungeKuttaFeldberg,
        SimbodyIntegratorKind::kCPodesBdf}) {
    EXPECT_EQ(ParseSimbodyIntegrator(SimbodyIntegratorName(kind)), kind);
  }
  try {
    ParseSimbodyIntegrator("simbody-verlet");
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "unknown Simbody integrator 'simbody-verlet' (known: simbody-rk-merson, "
              "simbody-rk-feldberg, simbody-cpodes-bdf)");
  }
  NativeRunOptions options;
  options.accuracy = 0.0;
  EXPECT_THROW(RunSimbodyNative(test::VehicleSpec(false), options), std::invalid_argument);
  options.accuracy = 1e-6;
  options.x0 = VectorXd::Zero(5);
  EXPECT_THROW(RunSimbodyNative(test::VehicleSpec(false), options), std::invalid_argument);
  // The default state (at rest) stays at rest.
  options.x0.resize(0);
  options.duration_s = 0.5;
  const NativeRunResult r = RunSimbodyNative(test::VehicleSpec(false), options);
  EXPECT_LT(r.u.norm(), 1e-15);
}

}  // namespace
}  // namespace spinner::physics
