#include "examples/support/forest_route.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace spinner::examples {
namespace {


constexpr double kMaxPieceM = 1.0;  // split triangles until every xy edge is shorter
constexpr int kMaxSplitDepth = 12;

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

void CheckOptions(const ForestRouteOptions& o) {
  auto positive = [](double v, const char* name, bool zero_ok) {
    if (!std::isfinite(v) || v < 0.0 || (!zero_ok && v == 0.0)) {
      throw std::invalid_argument(std::string("ForestRouteOptions: ") + name + " must be " +
                                  (zero_ok ? "finite and >= 0" : "positive") + ", got " + Num(v));
    }
  };
  positive(o.altitude_m, "altitude_m", false);
  positive(o.band_m, "band_m", false);
  positive(o.clearance_m, "clearance_m", true);
  positive(o.cell_m, "cell_m", false);
  positive(o.max_spacing_m, "max_spacing_m", false);
}

/// A point in (x, y, h): h is the height above the terrain.
using Vh = Eigen::Vector3d;

class Rasterizer {
 public:
  Rasterizer(const physics::ForestOptions& forest, double lo, double hi, OccupancyGrid2d* grid)
      : forest_(forest), lo_(lo), hi_(hi), grid_(grid) {}

  /// The in-band part of triangle (a, b, c), splitting it while an xy edge is too long.
  void Triangle(const Vh& a, const Vh& b, const Vh& c, int depth) {
    if (std::max({a.z(), b.z(), c.z()}) < lo_ || std::min({a.z(), b.z(), c.z()}) > hi_) return;
    const double lab = (b - a).head<2>().norm(), lbc = (c - b).head<2>().norm(), lca = (a - c).head<2>().norm();
    if (std::max({lab, lbc, lca}) > kMaxPieceM && depth < kMaxSplitDepth) {
      // Split the longest xy edge; the new vertex's h is exact: the mesh point's z minus the terrain.
      const Vh* p[3] = {&a, &b, &c};
      const int e = lab >= lbc && lab >= lca ? 0 : (lbc >= lca ? 1 : 2);
      const Vh& u = *p[e];
      const Vh& v = *p[(e + 1) % 3];
      const Vh& w = *p[(e + 2) % 3];
      const double zu = u.z() + Terrain(u), zv = v.z() + Terrain(v);
      Vh m((u.x() + v.x()) / 2, (u.y() + v.y()) / 2, 0.0);
      m.z() = (zu + zv) / 2 - Terrain(m);
      Triangle(u, m, w, depth + 1);
      Triangle(m, v, w, depth + 1);
      return;
    }
    std::vector<Vh> poly{a, b, c};
    poly = Clip(poly, lo_, +1.0);
    poly = Clip(poly, hi_, -1.0);
    if (!poly.empty()) Mark(poly);
  }

  double Terrain(const Vh& p) const { return physics::ForestTerrainHeight(forest_, p.x(), p.y()); }

 private:
  /// Sutherland-Hodgman against the half-space sign (h - level) >= 0.
  static std::vector<Vh> Clip(const std::vector<Vh>& in, double level, double sign) {
    std::vector<Vh> out;
    for (std::size_t k = 0; k < in.size(); ++k) {
      const Vh& p = in[k];
      const Vh& q = in[(k + 1) % in.size()];
      const double sp = sign * (p.z() - level), sq = sign * (q.z() - level);
      if (sp >= 0.0) out.push_back(p);
      if ((sp >= 0.0) != (sq >= 0.0)) out.push_back(p + (q - p) * (sp / (sp - sq)));
    }
    return out;
  }

  /// Marks every cell the xy shadow of the convex polygon touches.
  void Mark(const std::vector<Vh>& poly) {
    const OccupancyGrid2d& g = *grid_;
    Eigen::Vector2d lo = poly[0].head<2>(), hi = lo;
    for (const Vh& p : poly) {
      lo = lo.cwiseMin(p.head<2>());
      hi = hi.cwiseMax(p.head<2>());
    }
    const int i0 = std::max(0, static_cast<int>(std::floor((lo.x() - g.x0_m) / g.cell_m)));
    const int j0 = std::max(0, static_cast<int>(std::floor((lo.y() - g.y0_m) / g.cell_m)));
    const int i1 = std::min(g.nx - 1, static_cast<int>(std::floor((hi.x() - g.x0_m) / g.cell_m)));
    const int j1 = std::min(g.ny - 1, static_cast<int>(std::floor((hi.y() - g.y0_m) / g.cell_m)));
    const double tol = 1e-9 * g.cell_m;
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        if (Touches(poly, g.x0_m + i * g.cell_m, g.y0_m + j * g.cell_m, g.cell_m, tol)) {
          grid_->Set(i, j, true);
        }
      }
    }
  }

  /// Separating axes: the polygon's edge normals (the square's axes are the box range).
  static bool Touches(const std::vector<Vh>& poly, double x0, double y0, double c, double tol) {
    const Eigen::Vector2d corners[4] = {{x0, y0}, {x0 + c, y0}, {x0, y0 + c}, {x0 + c, y0 + c}};
    for (std::size_t k = 0; k < poly.size(); ++k) {
      const Eigen::Vector2d e = poly[(k + 1) % poly.size()].head<2>() - poly[k].head<2>();
      if (e.squaredNorm() <= 1e-24) continue;
      const Eigen::Vector2d n(-e.y(), e.x());
      double pmin = 1e300, pmax = -1e300, smin = 1e300, smax = -1e300;
      for (const Vh& p : poly) {
        pmin = std::min(pmin, n.dot(p.head<2>()));
        pmax = std::max(pmax, n.dot(p.head<2>()));
      }
      for (const Eigen::Vector2d& q : corners) {
        smin = std::min(smin, n.dot(q));
        smax = std::max(smax, n.dot(q));
      }
      const double t = tol * n.norm();
      if (pmax < smin - t || smax < pmin - t) return false;
    }
    return true;
  }

  const physics::ForestOptions& forest_;
  double lo_, hi_;
  OccupancyGrid2d* grid_;
};

std::string Xy(const Eigen::Vector2d& p) {
  std::ostringstream s;
  s << "(" << p.x() << ", " << p.y() << ")";
  return s.str();
}

}  // namespace

OccupancyGrid2d RasterizeForestObstacles(const physics::Scene& scene, const physics::ForestOptions& forest,
                                         const ForestRouteOptions& options) {
  CheckOptions(options);
  const double c = options.cell_m;
  OccupancyGrid2d grid = OccupancyGrid2d::Free(0.0, 0.0, c, static_cast<int>(std::ceil(forest.size_x_m / c)),
                                               static_cast<int>(std::ceil(forest.size_y_m / c)));
  Rasterizer raster(forest, options.altitude_m - options.band_m, options.altitude_m + options.band_m, &grid);
  for (int m = 0; m < scene.num_meshes(); ++m) {
    const physics::TriangleMesh& mesh = scene.mesh(m);
    if (mesh.name == "terrain") continue;
    std::vector<Vh> v(mesh.vertices.size());
    for (std::size_t k = 0; k < v.size(); ++k) {
      const Eigen::Vector3d p = mesh.vertices[k].cast<double>();
      v[k] = Vh(p.x(), p.y(), p.z() - physics::ForestTerrainHeight(forest, p.x(), p.y()));
    }
    for (const Eigen::Vector3i& t : mesh.triangles) raster.Triangle(v[t[0]], v[t[1]], v[t[2]], 0);
  }
  return grid;
}

Eigen::Matrix3Xd PlanForestRoute(const physics::Scene& scene, const physics::ForestOptions& forest,
                                 const Eigen::Vector2d& start_xy, const Eigen::Vector2d& goal_xy,
                                 const ForestRouteOptions& options) {
  const OccupancyGrid2d inflated =
      Inflate(RasterizeForestObstacles(scene, forest, options), options.clearance_m);
  const std::string clearance = "clearance_m = " + Num(options.clearance_m) + " m";
  const std::string band = "between " + Num(options.altitude_m - options.band_m) + " and " +
                           Num(options.altitude_m + options.band_m) + " m above the terrain";
  auto check = [&](const Eigen::Vector2d& p, const char* which) {
    int i = 0, j = 0;
    if (!inflated.CellOf(p, &i, &j)) {
      throw std::runtime_error(std::string("PlanForestRoute: the ") + which + " " + Xy(p) +
                               " is outside the forest [0, " + Num(forest.size_x_m) + "] x [0, " +
                               Num(forest.size_y_m) + "]");
    }
    if (inflated.Occupied(i, j)) {
      throw std::runtime_error(std::string("PlanForestRoute: the ") + which + " " + Xy(p) + " is blocked: within " +
                               clearance + " of a trunk or crown " + band +
                               " (move it, or clear it: ForestOptions::clearing_radius_m)");
    }
  };
  check(start_xy, "start");
  check(goal_xy, "goal");
  const auto path = PlanPath(inflated, start_xy, goal_xy);
  if (!path) {
    throw std::runtime_error("PlanForestRoute: no path from the start " + Xy(start_xy) + " to the goal " +
                             Xy(goal_xy) + " keeps " + clearance + " from the trunks and crowns " + band +
                             " (" + std::to_string(inflated.CountOccupied()) + " of " +
                             std::to_string(inflated.occupied.size()) + " cells of " + Num(options.cell_m) +
                             " m blocked after inflation; a smaller clearance_m or another altitude_m may open a "
                             "way)");
  }
  const std::vector<Eigen::Vector2d> xy = SimplifyPath(inflated, *path, options.max_spacing_m);
  Eigen::Matrix3Xd waypoints(3, static_cast<Eigen::Index>(xy.size()));
  for (std::size_t k = 0; k < xy.size(); ++k) {
    waypoints.col(static_cast<Eigen::Index>(k))
        << xy[k], physics::ForestTerrainHeight(forest, xy[k].x(), xy[k].y()) + options.altitude_m;
  }
  return waypoints;
}

double PathLength(const Eigen::Matrix3Xd& waypoints) {
  double length = 0.0;
  for (Eigen::Index k = 1; k < waypoints.cols(); ++k) length += (waypoints.col(k) - waypoints.col(k - 1)).norm();
  return length;
}

}  // namespace spinner::examples
