#include "spinner/physics/wind_field.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/primitives/constant.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::physics {
namespace {

using Eigen::Vector3d;

using ::spinner::testing::MessageOf;

WindFieldParams GustTest() {  // the paper's: 4.8 m/s at 1.2 m from the fan, on at t = 2 s
  WindFieldParams p;
  p.jet.enabled = true;
  p.jet.position_m = Vector3d(-1.2, 0.0, 1.0);
  p.jet.direction = Vector3d(2.0, 0.0, 0.0);  // normalized by the block
  p.jet.on_time_s = 2.0;
  p.jet.rise_time_s = 0.5;
  return p;
}

TEST(WindFieldTest, FanJetCentrelineIs4_8MetresPerSecondAt1_2Metres) {
  const WindField wind(GustTest(), 1);
  const Vector3d hover(0.0, 0.0, 1.0);  // 1.2 m downstream of the fan, 1 m high
  EXPECT_EQ(wind.CalcWind(1.9, hover), Vector3d::Zero());  // before it is switched on
  EXPECT_LT((wind.CalcWind(3.0, hover) - Vector3d(4.8, 0.0, 0.0)).norm(), 1e-12);
  // Rising smoothly: half way through the rise, half the speed.
  EXPECT_NEAR(wind.CalcWind(2.25, hover).x(), 2.4, 1e-12);
  // Far field: U_c ~ 1/x, so doubling the distance halves the speed.
  const double u30 = wind.CalcJet(5.0, Vector3d(30.0 - 1.2, 0, 1)).x();
  const double u60 = wind.CalcJet(5.0, Vector3d(60.0 - 1.2, 0, 1)).x();
  EXPECT_NEAR(u60 / u30, 0.5, 0.01);
  // Gaussian profile: half the centreline speed at the half-width r_h(x).
  const FanJetParams& j = wind.params().jet;
  const double x = 1.2;
  const double r_h = std::sqrt(std::pow(j.spreading_rate * x, 2) + std::pow(0.5 * j.diameter_m, 2));
  EXPECT_NEAR(wind.CalcJet(5.0, hover + Vector3d(0, r_h, 0)).x(), 2.4, 1e-12);
  // Upstream of the fan, nothing.
  EXPECT_EQ(wind.CalcJet(5.0, Vector3d(-2.0, 0, 1)), Vector3d::Zero());
}

TEST(WindFieldTest, AsABlockItReadsThePositionAndTheTime) {
  systems::DiagramBuilder builder;
  WindFieldParams p = GustTest();
  p.constant_m_s = Vector3d(0.0, 0.5, 0.0);
  auto* wind = builder.AddNamedSystem<WindField>("wind", p, 7);
  auto* position = builder.AddNamedSystem<systems::Constant>("position", Vector3d(0, 0, 1));
  builder.Connect(position->get_output_port(0), wind->get_position_input_port());
  builder.ExportOutput(wind->get_wind_output_port(), "wind");
  auto diagram = builder.Build();
  systems::Simulator sim(*diagram);
  sim.AdvanceTo(4.0);
  const Eigen::VectorXd w = diagram->get_output_port(0).Eval(sim.get_context());
  EXPECT_LT((w - Vector3d(4.8, 0.5, 0.0)).norm(), 1e-12);
  EXPECT_TRUE(wind->HasDirectFeedthrough(0, 0));
}

struct Moments {
  double mean = 0, variance = 0, lag_covariance = 0;
};

// Time averages of component c (in the turbulence axes) over n samples dt apart;
// the covariance at a lag of `lag` samples.
Moments Sample(const WindField& wind, int c, double dt, int n, int lag) {
  const Eigen::Vector3d e = wind.turbulence_axes().col(c);
  std::vector<double> u(static_cast<size_t>(n + lag));
  for (size_t k = 0; k < u.size(); ++k) {
    u[k] = e.dot(wind.CalcTurbulence(static_cast<double>(k) * dt, Vector3d::Zero()));
  }
  Moments m;
  for (int k = 0; k < n; ++k) m.mean += u[static_cast<size_t>(k)] / n;
  for (int k = 0; k < n; ++k) {
    const double a = u[static_cast<size_t>(k)] - m.mean, b = u[static_cast<size_t>(k + lag)] - m.mean;
    m.variance += a * a / n;
    m.lag_covariance += a * b / n;
  }
  return m;
}

TEST(WindFieldTest, DrydenTurbulenceHasTheDrydenVarianceAndCorrelation) {
  WindFieldParams p;
  p.constant_m_s = Vector3d(2.0, 2.0, 0.0);  // convection along the diagonal
  p.dryden.enabled = true;
  p.dryden.sigma_m_s = Vector3d(0.8, 0.6, 0.4);
  p.dryden.length_scale_m = Vector3d(20.0, 10.0, 4.0);
  p.dryden.convection_speed_m_s = 2.0;
  const double V = p.dryden.convection_speed_m_s;
  // Averaged over a few seeds, each over 2000 integral time scales.
  for (int c = 0; c < 3; ++c) {
    const double L = p.dryden.length_scale_m[c], sigma2 = std::pow(p.dryden.sigma_m_s[c], 2);
    double var = 0, cov = 0, mean = 0;
    const int seeds = 4;
    for (int seed = 1; seed <= seeds; ++seed) {
      const WindField wind(p, static_cast<std::uint64_t>(seed));
      const Moments m = Sample(wind, c, 0.1 * L / V, 20000, 10);
      var += m.variance / seeds;
      cov += m.lag_covariance / seeds;
      mean += m.mean / seeds;
    }
    // R_u(L/V) = sigma^2 / e;  R_v(L/V) = R_w(L/V) = sigma^2 / (2 e).
    const double rho = c == 0 ? std::exp(-1.0) : 0.5 * std::exp(-1.0);
    std::printf("component %d: variance %.4f sigma^2, R(L/V) %.4f sigma^2 (Dryden %.4f)\n", c,
                var / sigma2, cov / sigma2, rho);
    EXPECT_NEAR(var / sigma2, 1.0, 0.03) << "component " << c;
    EXPECT_NEAR(cov / sigma2, rho, 0.03) << "component " << c;
    EXPECT_LT(std::abs(mean), 0.05 * std::sqrt(sigma2)) << "component " << c;
  }
  const WindField wind(p, 1);
  const Eigen::Matrix3d& axes = wind.turbulence_axes();
  EXPECT_LT((axes.col(0) - Vector3d(1, 1, 0).normalized()).norm(), 1e-15);
  EXPECT_LT((axes.col(2) - Vector3d::UnitZ()).norm(), 1e-15);
}

TEST(WindFieldTest, TurbulenceIsSeededAndFrozen) {
  WindFieldParams p;
  p.dryden.enabled = true;
  const WindField a(p, 42), b(p, 42), c(p, 43);
  const Vector3d x(1.0, 2.0, 3.0);
  EXPECT_EQ(a.CalcTurbulence(12.5, x), b.CalcTurbulence(12.5, x));
  EXPECT_GT((a.CalcTurbulence(12.5, x) - c.CalcTurbulence(12.5, x)).norm(), 1e-6);
  // Taylor: the field moves with the convection speed along e_u (x_W in calm air).
  const double V = p.dryden.convection_speed_m_s, dt = 3.0;
  EXPECT_LT((a.CalcTurbulence(12.5 + dt, x + V * dt * Vector3d::UnitX()) -
             a.CalcTurbulence(12.5, x))
                .norm(),
            1e-9);
  // Off, nothing.
  const WindField calm(WindFieldParams(), 1);
  EXPECT_EQ(calm.CalcWind(5.0, x), Vector3d::Zero());
}

TEST(WindFieldTest, BadParametersAreRejectedNamingThem) {
  WindFieldParams p;
  p.jet.direction.setZero();
  EXPECT_NE(MessageOf([&] { WindField w(p, 1); }).find("jet.direction"), std::string::npos);
  p = WindFieldParams();
  p.dryden.length_scale_m.y() = -1.0;
  EXPECT_NE(MessageOf([&] { WindField w(p, 1); }).find("dryden.length_scale_m"), std::string::npos);
  p = WindFieldParams();
  p.jet.reference_speed_m_s = std::nan("");
  EXPECT_NE(MessageOf([&] { WindField w(p, 1); }).find("jet.reference_speed_m_s"),
            std::string::npos);
  p = WindFieldParams();
  p.dryden.num_modes = 0;
  EXPECT_NE(MessageOf([&] { WindField w(p, 1); }).find("dryden.num_modes"), std::string::npos);
}

}  // namespace
}  // namespace spinner::physics
