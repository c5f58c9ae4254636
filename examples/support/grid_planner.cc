#include "examples/support/grid_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace spinner::examples {
namespace {

constexpr double kSqrt2 = 1.4142135623730951;

void CheckGrid(const OccupancyGrid2d& g, const char* who) {
  if (!(std::isfinite(g.cell_m) && g.cell_m > 0.0) || g.nx < 0 || g.ny < 0 ||
      g.occupied.size() != static_cast<std::size_t>(g.nx) * static_cast<std::size_t>(g.ny) ||
      !std::isfinite(g.x0_m) || !std::isfinite(g.y0_m)) {
    std::ostringstream s;
    s << who << ": malformed OccupancyGrid2d (cell_m = " << g.cell_m << ", nx = " << g.nx << ", ny = " << g.ny
      << ", occupied.size() = " << g.occupied.size() << "; need cell_m > 0 and size nx * ny)";
    throw std::invalid_argument(s.str());
  }
}

/// Throws naming `which` if p is outside the grid or in an occupied cell; returns its cell.
int CheckEndpoint(const OccupancyGrid2d& g, const Eigen::Vector2d& p, const char* which) {
  int i = 0, j = 0;
  std::ostringstream s;
  s << "PlanPath: " << which << " (" << p.x() << ", " << p.y() << ") ";
  if (!g.CellOf(p, &i, &j)) {
    s << "is outside the grid [" << g.x0_m << ", " << g.x0_m + g.nx * g.cell_m << ") x [" << g.y0_m << ", "
      << g.y0_m + g.ny * g.cell_m << ")";
    throw std::invalid_argument(s.str());
  }
  if (g.Occupied(i, j)) {
    s << "lies in occupied cell (" << i << ", " << j << ")";
    throw std::invalid_argument(s.str());
  }
  return i + g.nx * j;
}

}  // namespace

OccupancyGrid2d OccupancyGrid2d::Free(double x0_m, double y0_m, double cell_m, int nx, int ny) {
  OccupancyGrid2d g;
  g.x0_m = x0_m;
  g.y0_m = y0_m;
  g.cell_m = cell_m;
  g.nx = nx;
  g.ny = ny;
  g.occupied.assign(static_cast<std::size_t>(std::max(nx, 0)) * static_cast<std::size_t>(std::max(ny, 0)), 0);
  CheckGrid(g, "OccupancyGrid2d::Free");
  return g;
}

bool OccupancyGrid2d::CellOf(const Eigen::Vector2d& p, int* i, int* j) const {
  const double u = std::floor((p.x() - x0_m) / cell_m), v = std::floor((p.y() - y0_m) / cell_m);
  if (!(u >= 0.0 && v >= 0.0 && u < nx && v < ny)) return false;  // also rejects NaN
  *i = static_cast<int>(u);
  *j = static_cast<int>(v);
  return true;
}

Eigen::Vector2d OccupancyGrid2d::Center(int i, int j) const {
  return {x0_m + (i + 0.5) * cell_m, y0_m + (j + 0.5) * cell_m};
}

int OccupancyGrid2d::CountOccupied() const {
  return static_cast<int>(std::count_if(occupied.begin(), occupied.end(), [](std::uint8_t o) { return o != 0; }));
}

OccupancyGrid2d Inflate(const OccupancyGrid2d& grid, double radius_m) {
  CheckGrid(grid, "Inflate");
  if (!(std::isfinite(radius_m) && radius_m >= 0.0)) {
    throw std::invalid_argument("Inflate: radius_m must be finite and >= 0, got " + std::to_string(radius_m));
  }
  const double r = radius_m / grid.cell_m;
  const double r2 = r * r * (1.0 + 1e-12);  // inclusive, robust to the rounding of radius / cell
  const int k = static_cast<int>(std::floor(r));
  std::vector<std::pair<int, int>> disk;
  for (int dj = -k; dj <= k; ++dj) {
    for (int di = -k; di <= k; ++di) {
      if (static_cast<double>(di * di + dj * dj) <= r2) disk.emplace_back(di, dj);
    }
  }
  OccupancyGrid2d out = grid;
  for (int j = 0; j < grid.ny; ++j) {
    for (int i = 0; i < grid.nx; ++i) {
      if (!grid.Occupied(i, j)) continue;
      // Interior cells (all four neighbours inside and occupied) are never the nearest.
      const bool interior = grid.Inside(i - 1, j) && grid.Inside(i + 1, j) && grid.Inside(i, j - 1) &&
                            grid.Inside(i, j + 1) && grid.Occupied(i - 1, j) && grid.Occupied(i + 1, j) &&
                            grid.Occupied(i, j - 1) && grid.Occupied(i, j + 1);
      if (interior) continue;
      for (const auto& [di, dj] : disk) {
        if (out.Inside(i + di, j + dj)) out.Set(i + di, j + dj, true);
      }
    }
  }
  return out;
}

std::optional<std::vector<Eigen::Vector2d>> PlanPath(const OccupancyGrid2d& grid, const Eigen::Vector2d& start,
                                                     const Eigen::Vector2d& goal) {
  CheckGrid(grid, "PlanPath");
  const int s = CheckEndpoint(grid, start, "start");
  const int t = CheckEndpoint(grid, goal, "goal");
  if (s == t) return std::vector<Eigen::Vector2d>{start, goal};
  const int nx = grid.nx, ti = t % nx, tj = t / nx;
  const double c = grid.cell_m;
  auto heuristic = [&](int i, int j) {
    const int dx = std::abs(i - ti), dy = std::abs(j - tj);
    return c * (std::max(dx, dy) + (kSqrt2 - 1.0) * std::min(dx, dy));
  };
  const std::size_t n = grid.occupied.size();
  std::vector<double> g(n, std::numeric_limits<double>::infinity());
  std::vector<int> parent(n, -1);
  std::vector<std::uint8_t> closed(n, 0);
  struct Entry {
    double f, g;
    int cell;
    bool operator<(const Entry& o) const { return f != o.f ? f > o.f : g < o.g; }  // min f, then max g
  };
  std::priority_queue<Entry> open;
  g[s] = 0.0;
  open.push({heuristic(s % nx, s / nx), 0.0, s});
  static constexpr int kDi[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  static constexpr int kDj[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  bool found = false;
  while (!open.empty()) {
    const Entry e = open.top();
    open.pop();
    if (closed[e.cell]) continue;  // a stale entry (lazy deletion)
    closed[e.cell] = 1;
    if (e.cell == t) {
      found = true;
      break;
    }
    const int i = e.cell % nx, j = e.cell / nx;
    for (int k = 0; k < 8; ++k) {
      const int a = i + kDi[k], b = j + kDj[k];
      if (grid.Occupied(a, b)) continue;
      const bool diagonal = k >= 4;
      if (diagonal && (grid.Occupied(a, j) || grid.Occupied(i, b))) continue;  // no corner cutting
      const int m = a + nx * b;
      if (closed[m]) continue;
      const double gm = e.g + (diagonal ? kSqrt2 * c : c);
      if (gm < g[m]) {
        g[m] = gm;
        parent[m] = e.cell;
        open.push({gm + heuristic(a, b), gm, m});
      }
    }
  }
  if (!found) return std::nullopt;
  std::vector<int> cells;
  for (int m = t; m != -1; m = parent[m]) cells.push_back(m);
  std::reverse(cells.begin(), cells.end());
  std::vector<Eigen::Vector2d> path;
  path.reserve(cells.size());
  path.push_back(start);
  for (std::size_t k = 1; k + 1 < cells.size(); ++k) path.push_back(grid.Center(cells[k] % nx, cells[k] / nx));
  path.push_back(goal);
  return path;
}

bool SegmentFree(const OccupancyGrid2d& grid, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  int i = 0, j = 0, ie = 0, je = 0;
  if (!grid.CellOf(a, &i, &j) || !grid.CellOf(b, &ie, &je)) return false;
  if (grid.Occupied(i, j) || grid.Occupied(ie, je)) return false;
  // Amanatides & Woo in cell units: t in [0, 1] along a -> b.
  const double ux = (a.x() - grid.x0_m) / grid.cell_m, uy = (a.y() - grid.y0_m) / grid.cell_m;
  const double dx = (b.x() - a.x()) / grid.cell_m, dy = (b.y() - a.y()) / grid.cell_m;
  const double inf = std::numeric_limits<double>::infinity();
  const int sx = dx > 0 ? 1 : -1, sy = dy > 0 ? 1 : -1;
  double tx = dx > 0 ? (i + 1 - ux) / dx : dx < 0 ? (ux - i) / -dx : inf;
  double ty = dy > 0 ? (j + 1 - uy) / dy : dy < 0 ? (uy - j) / -dy : inf;
  const double tdx = dx != 0 ? 1.0 / std::abs(dx) : inf, tdy = dy != 0 ? 1.0 / std::abs(dy) : inf;
  constexpr double kCorner = 1e-9;  // closer than this in t: through the vertex, test both sides
  // At most |ie - i| + |je - j| steps (+ slack for rounding near the end).
  for (int steps = std::abs(ie - i) + std::abs(je - j) + 2; steps > 0; --steps) {
    if (i == ie && j == je) return true;
    const double t = std::min(tx, ty);
    if (t > 1.0) return true;  // rounding: the end's cell was tested above
    if (std::abs(tx - ty) <= kCorner) {
      if (grid.Occupied(i + sx, j) || grid.Occupied(i, j + sy)) return false;
      i += sx;
      j += sy;
      tx += tdx;
      ty += tdy;
    } else if (tx < ty) {
      i += sx;
      tx += tdx;
    } else {
      j += sy;
      ty += tdy;
    }
    if (grid.Occupied(i, j)) return false;
  }
  return true;
}

std::vector<Eigen::Vector2d> SimplifyPath(const OccupancyGrid2d& grid, const std::vector<Eigen::Vector2d>& path,
                                          double max_spacing_m) {
  if (!(std::isfinite(max_spacing_m) && max_spacing_m > 0.0)) {
    throw std::invalid_argument("SimplifyPath: max_spacing_m must be positive, got " +
                                std::to_string(max_spacing_m));
  }
  if (path.empty()) return {};
  // Line of sight: from the last kept point, advance while the segment to the next point is free.
  std::vector<Eigen::Vector2d> kept{path.front()};
  std::size_t anchor = 0;
  while (anchor + 1 < path.size()) {
    std::size_t next = anchor + 1;
    while (next + 1 < path.size() && SegmentFree(grid, path[anchor], path[next + 1])) ++next;
    kept.push_back(path[next]);
    anchor = next;
  }
  // Subdivide into equal pieces (the pieces of a free segment are free).
  std::vector<Eigen::Vector2d> out{kept.front()};
  for (std::size_t k = 1; k < kept.size(); ++k) {
    const Eigen::Vector2d d = kept[k] - kept[k - 1];
    const int pieces = std::max(1, static_cast<int>(std::ceil(d.norm() / max_spacing_m)));
    for (int p = 1; p < pieces; ++p) out.push_back(kept[k - 1] + d * (static_cast<double>(p) / pieces));
    out.push_back(kept[k]);
  }
  return out;
}

double PathLength(const std::vector<Eigen::Vector2d>& path) {
  double length = 0.0;
  for (std::size_t k = 1; k < path.size(); ++k) length += (path[k] - path[k - 1]).norm();
  return length;
}

}  // namespace spinner::examples
