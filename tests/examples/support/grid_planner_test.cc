#include "examples/support/grid_planner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace spinner::examples {
namespace {

constexpr double kSqrt2 = 1.4142135623730951;

/// A grid from rows of text, top row = highest j; '#' blocked.
OccupancyGrid2d FromText(const std::vector<std::string>& rows, double cell_m) {
  const int ny = static_cast<int>(rows.size()), nx = static_cast<int>(rows[0].size());
  OccupancyGrid2d g = OccupancyGrid2d::Free(0.0, 0.0, cell_m, nx, ny);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) g.Set(i, j, rows[ny - 1 - j][i] == '#');
  }
  return g;
}

OccupancyGrid2d Random(int nx, int ny, double fill, unsigned seed) {
  OccupancyGrid2d g = OccupancyGrid2d::Free(-1.0, 2.0, 0.25, nx, ny);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (auto& o : g.occupied) o = u(rng) < fill ? 1 : 0;
  return g;
}

/// Brute-force Dijkstra (O(N^2), no heap) with the planner's moves and costs; +inf if unreachable.
double DijkstraCost(const OccupancyGrid2d& g, int s, int t) {
  const int n = g.nx * g.ny;
  std::vector<double> d(n, std::numeric_limits<double>::infinity());
  std::vector<bool> done(n, false);
  d[s] = 0.0;
  for (;;) {
    int best = -1;
    for (int m = 0; m < n; ++m) {
      if (!done[m] && std::isfinite(d[m]) && (best < 0 || d[m] < d[best])) best = m;
    }
    if (best < 0 || best == t) break;
    done[best] = true;
    const int i = best % g.nx, j = best / g.nx;
    for (int di = -1; di <= 1; ++di) {
      for (int dj = -1; dj <= 1; ++dj) {
        if ((di == 0 && dj == 0) || g.Occupied(i + di, j + dj)) continue;
        if (di != 0 && dj != 0 && (g.Occupied(i + di, j) || g.Occupied(i, j + dj))) continue;
        const int m = i + di + g.nx * (j + dj);
        d[m] = std::min(d[m], d[best] + g.cell_m * (di != 0 && dj != 0 ? kSqrt2 : 1.0));
      }
    }
  }
  return d[t];
}

/// Every point of a PlanPath path is in a free cell, and consecutive cells are legal moves.
void ExpectLegalMoves(const OccupancyGrid2d& g, const std::vector<Eigen::Vector2d>& path) {
  for (std::size_t k = 1; k < path.size(); ++k) {
    int i0, j0, i1, j1;
    ASSERT_TRUE(g.CellOf(path[k - 1], &i0, &j0));
    ASSERT_TRUE(g.CellOf(path[k], &i1, &j1));
    EXPECT_FALSE(g.Occupied(i1, j1));
    ASSERT_LE(std::abs(i1 - i0), 1);
    ASSERT_LE(std::abs(j1 - j0), 1);
    if (i1 != i0 && j1 != j0) {
      EXPECT_FALSE(g.Occupied(i1, j0) || g.Occupied(i0, j1)) << "corner cut at step " << k;
    }
  }
}

TEST(GridPlannerTest, StraightLinesInFreeSpace) {
  const OccupancyGrid2d g = OccupancyGrid2d::Free(0.0, 0.0, 0.25, 40, 40);
  const double diag = 0.25 * kSqrt2;
  for (const auto& [a, b] : std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>{
           {{0.6, 1.1}, {8.3, 1.1}}, {{0.6, 0.6}, {7.6, 7.6}}, {{9.9, 0.1}, {0.1, 9.9}}, {{5.0, 5.0}, {5.1, 5.2}}}) {
    const auto path = PlanPath(g, a, b);
    ASSERT_TRUE(path.has_value());
    EXPECT_EQ(path->front(), a);
    EXPECT_EQ(path->back(), b);
    EXPECT_NEAR(PathLength(*path), (b - a).norm(), diag) << a.transpose() << " -> " << b.transpose();
    ExpectLegalMoves(g, *path);
  }
  // Same cell: just the two points.
  EXPECT_EQ(PlanPath(g, {1.01, 1.01}, {1.2, 1.2})->size(), 2u);
}

TEST(GridPlannerTest, GoesThroughTheGapInAWall) {
  OccupancyGrid2d g = OccupancyGrid2d::Free(0.0, 0.0, 0.5, 40, 40);
  for (int j = 0; j < 40; ++j) g.Set(20, j, !(j >= 30 && j <= 32));
  const auto path = PlanPath(g, g.Center(4, 4), g.Center(36, 4));
  ASSERT_TRUE(path.has_value());
  ExpectLegalMoves(g, *path);
  bool crossed = false;
  for (const auto& p : *path) {
    int i, j;
    ASSERT_TRUE(g.CellOf(p, &i, &j));
    if (i == 20) {
      EXPECT_GE(j, 30);
      EXPECT_LE(j, 32);
      crossed = true;
    }
  }
  EXPECT_TRUE(crossed);
  // Optimal (the ends are at cell centres, so the length is the cell path's cost).
  EXPECT_NEAR(PathLength(*path), DijkstraCost(g, 4 + 40 * 4, 36 + 40 * 4), 1e-9);
  // Closing the gap leaves no path.
  for (int j = 30; j <= 32; ++j) g.Set(20, j, true);
  EXPECT_FALSE(PlanPath(g, g.Center(4, 4), g.Center(36, 4)).has_value());
}

TEST(GridPlannerTest, NoCornerCutting) {
  // Two diagonal blocks: the diagonal between them is closed, the path must go around.
  const OccupancyGrid2d g = FromText({"...#", "..#.", ".#..", "#..."}, 1.0);
  const auto path = PlanPath(g, {0.5, 3.5}, {3.5, 0.5});
  EXPECT_FALSE(path.has_value());  // the anti-diagonal wall has no 4-connected gap
  const OccupancyGrid2d h = FromText({"....", ".#..", "..#.", "...."}, 1.0);
  const auto p2 = PlanPath(h, {0.5, 0.5}, {3.5, 3.5});
  ASSERT_TRUE(p2.has_value());
  ExpectLegalMoves(h, *p2);
  // (1, 1) -> (2, 2) is closed, so around the blocks along the edge: 6 straight steps.
  EXPECT_NEAR(PathLength(*p2), 6.0, 1e-9);
  EXPECT_NEAR(PathLength(*p2), DijkstraCost(h, 0, 15), 1e-9);
}

TEST(GridPlannerTest, BlockedOrOutsideEndpointsAreNamed) {
  OccupancyGrid2d g = OccupancyGrid2d::Free(0.0, 0.0, 1.0, 10, 10);
  g.Set(3, 4, true);
  auto message = [&](const Eigen::Vector2d& s, const Eigen::Vector2d& t) -> std::string {
    try {
      PlanPath(g, s, t);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "no throw";
  };
  EXPECT_NE(message({3.5, 4.5}, {8, 8}).find("start (3.5, 4.5) lies in occupied cell (3, 4)"), std::string::npos);
  EXPECT_NE(message({8, 8}, {3.5, 4.5}).find("goal (3.5, 4.5) lies in occupied cell (3, 4)"), std::string::npos);
  EXPECT_NE(message({-1, 2}, {8, 8}).find("start (-1, 2) is outside the grid [0, 10) x [0, 10)"),
            std::string::npos);
  EXPECT_NE(message({8, 8}, {2, 10}).find("goal (2, 10) is outside"), std::string::npos);
  EXPECT_THROW(PlanPath(OccupancyGrid2d{}, {0, 0}, {1, 1}), std::invalid_argument);
}

TEST(GridPlannerTest, OctileOptimalOnAMazeAndRandomGrids) {
  const OccupancyGrid2d maze = FromText(
      {
          "..........#.........",
          ".########.#.######..",
          ".#......#.#......#..",
          ".#.####.#.######.#..",
          ".#.#..#.#......#.#..",
          ".#.#..#.######.#.##.",
          ".#.#...........#....",
          ".#.####.########.###",
          ".#..................",
          ".################.#.",
          "..................#.",
      },
      0.5);
  const auto path = PlanPath(maze, maze.Center(4, 6), maze.Center(19, 10));
  ASSERT_TRUE(path.has_value());
  ExpectLegalMoves(maze, *path);
  EXPECT_NEAR(PathLength(*path), DijkstraCost(maze, 4 + 20 * 6, 19 + 20 * 10), 1e-9);
  int reachable = 0;
  for (unsigned seed = 1; seed <= 12; ++seed) {
    const OccupancyGrid2d g = Random(30, 25, 0.3, seed);
    std::mt19937 rng(seed + 100);
    std::vector<int> free;
    for (int m = 0; m < g.nx * g.ny; ++m) {
      if (!g.occupied[m]) free.push_back(m);
    }
    const int s = free[rng() % free.size()], t = free[rng() % free.size()];
    const auto p = PlanPath(g, g.Center(s % g.nx, s / g.nx), g.Center(t % g.nx, t / g.nx));
    const double truth = DijkstraCost(g, s, t);
    ASSERT_EQ(p.has_value(), std::isfinite(truth)) << "seed " << seed;
    if (!p) continue;
    ++reachable;
    ExpectLegalMoves(g, *p);
    EXPECT_NEAR(PathLength(*p), truth, 1e-9) << "seed " << seed;
  }
  EXPECT_GE(reachable, 4);
}

TEST(GridPlannerTest, InflateMarksExactlyTheCellsWithinTheRadius) {
  for (const double r : {0.0, 0.25, 0.5, 0.55, 0.9, 1.3}) {  // 0.5 = exactly 2 cells: inclusive
    OccupancyGrid2d one = OccupancyGrid2d::Free(0.0, 0.0, 0.25, 21, 17);
    one.Set(10, 8, true);
    const OccupancyGrid2d g = Random(23, 19, 0.04, 7);
    for (const OccupancyGrid2d* in : {static_cast<const OccupancyGrid2d*>(&one), &g}) {
      const OccupancyGrid2d out = Inflate(*in, r);
      for (int j = 0; j < in->ny; ++j) {
        for (int i = 0; i < in->nx; ++i) {
          bool near = false;
          for (int b = 0; b < in->ny; ++b) {
            for (int a = 0; a < in->nx; ++a) {
              // Integer cell units, so r = 2 cells is decided exactly.
              const double d2 = double((a - i) * (a - i) + (b - j) * (b - j));
              near = near || (in->Occupied(a, b) && d2 <= (r / 0.25) * (r / 0.25) + 1e-9);
            }
          }
          ASSERT_EQ(out.Occupied(i, j), near) << "r " << r << " cell " << i << ", " << j;
        }
      }
    }
    if (r == 0.5) {
      EXPECT_EQ(Inflate(one, r).CountOccupied(), 13);  // |d|^2 <= 4: 13 lattice points
    }
  }
  EXPECT_THROW(Inflate(OccupancyGrid2d::Free(0, 0, 1, 2, 2), -1.0), std::invalid_argument);
}

/// Truth for SegmentFree: the segment meets the closed square of an occupied cell (Liang-Barsky).
bool SegmentHitsCell(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& lo, double c) {
  double t0 = 0.0, t1 = 1.0;
  const Eigen::Vector2d d = b - a;
  for (int k = 0; k < 2; ++k) {
    if (d[k] == 0.0) {
      if (a[k] < lo[k] || a[k] > lo[k] + c) return false;
      continue;
    }
    double u = (lo[k] - a[k]) / d[k], v = (lo[k] + c - a[k]) / d[k];
    if (u > v) std::swap(u, v);
    t0 = std::max(t0, u);
    t1 = std::min(t1, v);
  }
  return t0 <= t1;
}

TEST(GridPlannerTest, SegmentFreeMatchesExactSegmentSquareTests) {
  const OccupancyGrid2d g = Random(30, 30, 0.05, 3);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ux(g.x0_m, g.x0_m + 30 * 0.25), uy(g.y0_m, g.y0_m + 30 * 0.25);
  int free_count = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Eigen::Vector2d a(ux(rng), uy(rng));
    const Eigen::Vector2d step(ux(rng) - ux(rng), uy(rng) - uy(rng));
    const Eigen::Vector2d b = trial % 2 ? Eigen::Vector2d(ux(rng), uy(rng)) : Eigen::Vector2d(a + step / 4);
    int i, j;
    if (!g.CellOf(b, &i, &j)) continue;
    bool hit = false;
    for (int n = 0; n < g.nx * g.ny && !hit; ++n) {
      hit = g.occupied[n] && SegmentHitsCell(a, b, g.Center(n % g.nx, n / g.nx) - Eigen::Vector2d(0.125, 0.125), 0.25);
    }
    ASSERT_EQ(SegmentFree(g, a, b), !hit) << a.transpose() << " -> " << b.transpose();
    free_count += !hit;
  }
  EXPECT_GT(free_count, 300);
  // Through the shared corner of two diagonal blocks: not free; off the grid: not free.
  const OccupancyGrid2d h = FromText({"....", "..#.", ".#..", "...."}, 1.0);
  EXPECT_FALSE(SegmentFree(h, {0.5, 3.5}, {3.5, 0.5}));
  EXPECT_TRUE(SegmentFree(h, {0.5, 0.5}, {0.5, 3.5}));
  EXPECT_FALSE(SegmentFree(h, {0.5, 0.5}, {4.5, 0.5}));
}

TEST(GridPlannerTest, SimplifiedPathsAreFreeSpacedAndKeepTheirEnds) {
  for (unsigned seed = 1; seed <= 10; ++seed) {
    const OccupancyGrid2d g = Inflate(Random(60, 50, 0.02, seed), 0.3);
    std::vector<int> free;
    for (int m = 0; m < g.nx * g.ny; ++m) {
      if (!g.occupied[m]) free.push_back(m);
    }
    std::mt19937 rng(seed);
    const int s = free[rng() % free.size()], t = free[rng() % free.size()];
    const Eigen::Vector2d a = g.Center(s % g.nx, s / g.nx) + Eigen::Vector2d(0.05, -0.03);
    const Eigen::Vector2d b = g.Center(t % g.nx, t / g.nx) + Eigen::Vector2d(-0.1, 0.08);
    const auto path = PlanPath(g, a, b);
    if (!path) continue;
    for (const double spacing : {0.7, 4.0}) {
      const auto simple = SimplifyPath(g, *path, spacing);
      ASSERT_GE(simple.size(), 2u);
      EXPECT_EQ(simple.front(), a);
      EXPECT_EQ(simple.back(), b);
      for (std::size_t k = 1; k < simple.size(); ++k) {
        EXPECT_TRUE(SegmentFree(g, simple[k - 1], simple[k])) << "seed " << seed << " segment " << k;
        EXPECT_LE((simple[k] - simple[k - 1]).norm(), spacing + 1e-12);
      }
      EXPECT_LE(PathLength(simple), PathLength(*path) + 1e-9);  // shortcuts never lengthen
    }
  }
  // Free space: one straight segment, split evenly.
  const OccupancyGrid2d open = OccupancyGrid2d::Free(0.0, 0.0, 0.25, 80, 80);
  const auto s = SimplifyPath(open, *PlanPath(open, {1.0, 1.3}, {17.0, 9.1}), 4.0);
  EXPECT_NEAR(PathLength(s), (Eigen::Vector2d(17.0, 9.1) - Eigen::Vector2d(1.0, 1.3)).norm(), 1e-9);
  EXPECT_EQ(s.size(), 6u);  // 17.8 m in 5 pieces of 3.56 m
  EXPECT_THROW(SimplifyPath(open, s, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace spinner::examples
