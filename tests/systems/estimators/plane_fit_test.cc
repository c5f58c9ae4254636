// FitPlane against known planes: tilted, far from the origin, through the
// origin (where FAST-LIO2's A n = -1 fails), with noise; and the rejections.
#include "spinner/systems/estimators/plane_fit.h"

#include <cmath>
#include <random>
#include <utility>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "tests/test_utilities/allocation_counter.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems::estimators {
namespace {

/// n points on the plane normal . p + offset = 0 through `center`, spread
/// around it like a point's map neighbours (angle 2 pi i / n +/- 0.3 rad, 0.6 to
/// 1 x radius out), with uniform noise +/- noise along the normal.
std::vector<MapNeighbor> OnPlane(const Eigen::Vector3d& normal, const Eigen::Vector3d& center, double radius,
                                 double noise, int n, std::mt19937* rng) {
  const Eigen::Vector3d u = normal.unitOrthogonal(), v = normal.cross(u);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3), out(0.6 * radius, radius), e(-noise, noise);
  std::vector<MapNeighbor> points;
  for (int i = 0; i < n; ++i) {
    const double angle = 2.0 * M_PI * i / n + jitter(*rng), r = out(*rng);
    const Eigen::Vector3d p = center + r * std::cos(angle) * u + r * std::sin(angle) * v + e(*rng) * normal;
    points.push_back({p.cast<float>(), 0.0f});
  }
  return points;
}

TEST(PlaneFitTest, RecoversATiltedPlaneWithNoise) {
  std::mt19937 rng(1);
  const Eigen::Vector3d normal = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  for (const Eigen::Vector3d& center : {Eigen::Vector3d(2, -1, 0.5), Eigen::Vector3d(120, -85, 3),
                                        Eigen::Vector3d(0, 0, 0)}) {  // far out, and through the origin
    for (const int n : {5, 8, 20}) {
      for (int trial = 0; trial < 50; ++trial) {
        const std::vector<MapNeighbor> points = OnPlane(normal, center, 0.4, 0.005, n, &rng);
        Plane plane{Eigen::Vector3f::Zero(), 0.0f};
        ASSERT_TRUE(FitPlane(points.data(), n, 0.1f, &plane)) << center.transpose() << " n " << n;
        EXPECT_NEAR(plane.normal.norm(), 1.0f, 1e-6f);
        const double sign = plane.normal.cast<double>().dot(normal) > 0 ? 1.0 : -1.0;
        // Noise 5 mm over 0.25-0.4 m: the normal within ~1.5 deg.
        EXPECT_LT((sign * plane.normal.cast<double>() - normal).norm(), 0.025)
            << center.transpose() << " n " << n;
        // The offset: d_fit - d = -(n_fit - n) . m - n . (m - c), m the centroid (within 0.4 m of c).
        const double normal_error = (sign * plane.normal.cast<double>() - normal).norm();
        EXPECT_NEAR(sign * plane.offset, -normal.dot(center), 0.005 + normal_error * (center.norm() + 0.4) + 1e-5)
            << center.transpose() << " n " << n;
        EXPECT_LT(std::abs(plane.normal.cast<double>().dot(center) + plane.offset), 0.005 + 0.4 * normal_error);
        for (const MapNeighbor& p : points) {
          EXPECT_LT(std::abs(plane.normal.dot(p.point) + plane.offset), 0.02f);
        }
      }
    }
  }
}

TEST(PlaneFitTest, AgreesWithEigensIterativeSolver) {
  // Random shapes, flat to thick to nearly linear: the closed form against Eigen's QR-iteration solver.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int planes = 0, degenerate = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const int n = 3 + trial % 8;
    const double scales[] = {0.0, 1e-4, 1e-3, 0.02, 0.1, 0.3};
    const Eigen::Vector3d axes(0.4, trial % 7 == 0 ? scales[trial % 3] : 0.3, scales[trial % 6]);
    const Eigen::Matrix3d rotation = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
    const Eigen::Vector3d center(20.0 * u(rng), 20.0 * u(rng), 3.0 * u(rng));
    std::vector<MapNeighbor> points;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d p = center + rotation * Eigen::Vector3d(u(rng), u(rng), u(rng)).cwiseProduct(axes);
      points.push_back({p.cast<float>(), 0.0f});
    }
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const MapNeighbor& p : points) mean += p.point.cast<double>() / n;
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const MapNeighbor& p : points) {
      const Eigen::Vector3d d = p.point.cast<double>() - mean;
      cov += d * d.transpose() / n;
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    const Eigen::Vector3d l = eig.eigenvalues();
    Plane plane{};
    const bool fitted = FitPlane(points.data(), n, 10.0f, &plane);
    if (l[1] > 1.2e-3 * l[2] && l[1] > 1.2e-8 && l[1] - l[0] > 1e-3 * l[2]) {
      ASSERT_TRUE(fitted) << "trial " << trial << " eigenvalues " << l.transpose();
      EXPECT_GT(std::abs(plane.normal.cast<double>().dot(eig.eigenvectors().col(0))), 1.0 - 1e-6) << trial;
      const double sign = plane.normal.cast<double>().dot(eig.eigenvectors().col(0)) > 0 ? 1.0 : -1.0;
      EXPECT_NEAR(sign * plane.offset, -eig.eigenvectors().col(0).dot(mean), 1e-5 * (1.0 + mean.norm())) << trial;
      ++planes;
    } else if (l[1] < 0.8e-3 * l[2] || l[1] < 0.8e-8) {
      EXPECT_FALSE(fitted) << "trial " << trial << " eigenvalues " << l.transpose();
      ++degenerate;
    }
  }
  EXPECT_GT(planes, 2000);
  EXPECT_GT(degenerate, 100);
}

TEST(PlaneFitTest, ExactPointsGiveTheExactPlane) {
  const std::vector<MapNeighbor> points = {
      {{1, 2, 3}, 0}, {{2, 2, 3}, 0}, {{1, 3, 3}, 0}, {{1.5f, 2.5f, 3}, 0}, {{1.2f, 2.9f, 3}, 0}};
  Plane plane{};
  ASSERT_TRUE(FitPlane(points.data(), 5, 0.1f, &plane));
  EXPECT_NEAR(std::abs(plane.normal.z()), 1.0f, 1e-6f);
  EXPECT_NEAR(plane.offset * plane.normal.z(), -3.0f, 1e-5f);
}

TEST(PlaneFitTest, RejectsAnOutlierBeyondTheThreshold) {
  // Five neighbours on a tilted plane: the corners of a 0.8 m square and its centre.
  const Eigen::Vector3d normal = Eigen::Vector3d(-0.2, 0.1, 1.0).normalized(), c(5, 5, 1);
  const Eigen::Vector3d u = normal.unitOrthogonal(), v = normal.cross(u);
  std::vector<MapNeighbor> points;
  for (const auto& [a, b] : {std::pair{-0.4, -0.4}, {0.4, -0.4}, {0.4, 0.4}, {-0.4, 0.4}, {0.0, 0.0}}) {
    points.push_back({(c + a * u + b * v).cast<float>(), 0.0f});
  }
  Plane plane{Eigen::Vector3f(1, 2, 3), 4.0f};
  ASSERT_TRUE(FitPlane(points.data(), 5, 0.1f, &plane));
  // The centre 0.2 m off the plane: the fit moves 0.04 m towards it, its residual is 0.16 > 0.1.
  points[4].point += 0.2f * normal.cast<float>();
  const Plane untouched{Eigen::Vector3f(1, 2, 3), 4.0f};
  plane = untouched;
  EXPECT_FALSE(FitPlane(points.data(), 5, 0.1f, &plane));
  EXPECT_EQ(plane.normal, untouched.normal);
  EXPECT_EQ(plane.offset, untouched.offset);
  EXPECT_TRUE(FitPlane(points.data(), 5, 0.2f, &plane));  // a looser threshold accepts it
}

TEST(PlaneFitTest, RejectsDegenerateAndTooFewPoints) {
  Plane plane{Eigen::Vector3f(1, 0, 0), 7.0f};
  std::vector<MapNeighbor> line;
  for (int i = 0; i < 6; ++i) line.push_back({Eigen::Vector3f(1.0f + 0.1f * i, 2.0f - 0.2f * i, 0.5f + 0.05f * i), 0});
  EXPECT_FALSE(FitPlane(line.data(), 6, 0.1f, &plane));  // collinear
  line[3].point += Eigen::Vector3f(0.0f, 0.0f, 1e-3f);   // 1 mm off a 1.1 m line: still a line
  EXPECT_FALSE(FitPlane(line.data(), 6, 0.1f, &plane));
  const std::vector<MapNeighbor> same(5, MapNeighbor{Eigen::Vector3f(3, 4, 5), 0});
  EXPECT_FALSE(FitPlane(same.data(), 5, 0.1f, &plane));  // coincident
  const std::vector<MapNeighbor> two = {{{0, 0, 0}, 0}, {{1, 0, 0}, 0}, {{0, 1, 0}, 0}};
  EXPECT_FALSE(FitPlane(two.data(), 2, 0.1f, &plane));   // n < 3
  EXPECT_FALSE(FitPlane(two.data(), 0, 0.1f, &plane));
  std::vector<MapNeighbor> with_nan = two;
  with_nan[1].point.x() = NAN;
  EXPECT_FALSE(FitPlane(with_nan.data(), 3, 0.1f, &plane));
  EXPECT_EQ(plane.normal, Eigen::Vector3f(1, 0, 0));
  EXPECT_EQ(plane.offset, 7.0f);
  EXPECT_TRUE(FitPlane(two.data(), 3, 0.1f, &plane));  // three points: their plane (z = 0)
  EXPECT_NEAR(std::abs(plane.normal.z()), 1.0f, 1e-6f);
  EXPECT_NEAR(plane.offset, 0.0f, 1e-6f);
}

TEST(PlaneFitTest, BadArgumentsThrowAndFittingAllocatesNothing) {
  const std::vector<MapNeighbor> three = {{{0, 0, 0}, 0}, {{1, 0, 0}, 0}, {{0, 1, 0}, 0}};
  Plane plane{};
  EXPECT_MESSAGE(FitPlane(three.data(), 3, -0.1f, &plane), "max_point_distance_m");
  EXPECT_MESSAGE(FitPlane(three.data(), 3, NAN, &plane), "max_point_distance_m");
  EXPECT_MESSAGE(FitPlane(three.data(), 3, 0.1f, nullptr), "plane is null");
  EXPECT_MESSAGE(FitPlane(nullptr, 3, 0.1f, &plane), "points is null");
  spinner::testing::CountAllocations count;
  EXPECT_TRUE(FitPlane(three.data(), 3, 0.1f, &plane));
  EXPECT_EQ(count.count(), 0);
}

}  // namespace
}  // namespace spinner::systems::estimators
