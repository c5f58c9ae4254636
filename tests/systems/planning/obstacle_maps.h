#pragma once
// Hand-made worlds for the planner's tests: axis-aligned boxes and vertical cylinders, their
// surfaces sampled into one frame of points for an OccupancyMap, and the exact distance from a
// point to them (the truth a plan is checked against, independent of the map).
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "spinner/systems/mapping/occupancy_map.h"

namespace spinner::testing {

struct Box {
  Eigen::Vector3d lo, hi;
};
struct Cylinder {
  Eigen::Vector2d center;
  double radius;
  double z_lo, z_hi;
};

struct ObstacleWorld {
  std::vector<Box> boxes;
  std::vector<Cylinder> cylinders;

  // Surface points every `step` metres.
  std::vector<Eigen::Vector3f> SurfacePoints(double step = 0.05) const {
    std::vector<Eigen::Vector3f> out;
    for (const Box& b : boxes) {
      for (int axis = 0; axis < 3; ++axis) {
        const int u = (axis + 1) % 3, v = (axis + 2) % 3;
        for (double side : {b.lo[axis], b.hi[axis]}) {
          for (double a = b.lo[u]; a <= b.hi[u] + 1e-9; a += step) {
            for (double c = b.lo[v]; c <= b.hi[v] + 1e-9; c += step) {
              Eigen::Vector3d p;
              p[axis] = side, p[u] = a, p[v] = c;
              out.push_back(p.cast<float>());
            }
          }
        }
      }
    }
    for (const Cylinder& c : cylinders) {
      const int n = std::max(8, static_cast<int>(std::ceil(2 * M_PI * c.radius / step)));
      for (int i = 0; i < n; ++i) {
        const double a = 2 * M_PI * i / n;
        for (double z = c.z_lo; z <= c.z_hi + 1e-9; z += step) {
          out.push_back(Eigen::Vector3f(float(c.center.x() + c.radius * std::cos(a)),
                                        float(c.center.y() + c.radius * std::sin(a)), float(z)));
        }
      }
    }
    return out;
  }

  double Distance(const Eigen::Vector3d& p) const {
    double d = std::numeric_limits<double>::infinity();
    for (const Box& b : boxes) {
      const Eigen::Vector3d gap = (b.lo - p).cwiseMax(p - b.hi).cwiseMax(0.0);
      d = std::min(d, gap.norm());
    }
    for (const Cylinder& c : cylinders) {
      const double radial = std::max(0.0, (p.head<2>() - c.center).norm() - c.radius);
      const double vertical = std::max({0.0, c.z_lo - p.z(), p.z() - c.z_hi});
      d = std::min(d, std::hypot(radial, vertical));
    }
    return d;
  }

  // Inserts the surfaces as one frame seen from `origin`, twice (well past the occupied
  // threshold), after centring the window there.
  void InsertInto(systems::mapping::OccupancyMap* map, const Eigen::Vector3d& origin) const {
    map->Recenter(origin);
    const std::vector<Eigen::Vector3f> points = SurfacePoints();
    map->InsertFrame(origin, points);
    map->InsertFrame(origin, points);
  }
};

// A wall across x = 5 (0.3 m thick, y in [-8, 8], z in [0, 3]) with a 1.6 m gap at y in [1.5, 3.1].
inline ObstacleWorld WallWithGap() {
  ObstacleWorld w;
  w.boxes.push_back({{5.0, -8.0, 0.0}, {5.3, 1.5, 3.0}});
  w.boxes.push_back({{5.0, 3.1, 0.0}, {5.3, 8.0, 3.0}});
  return w;
}

// Trunks of 0.15-0.3 m radius on a jittered 2.5 m grid over x in [2, 9.5], y in [-5, 5], with a
// fixed pseudo-random jitter (a closed form, no <random>), keeping (0, 0) and (11.5, 0) clear.
inline ObstacleWorld ForestOfCylinders() {
  ObstacleWorld w;
  int i = 0;
  for (double x = 2.0; x <= 9.5 + 1e-9; x += 2.5) {
    for (double y = -5.0; y <= 5.0; y += 2.5, ++i) {
      const double jx = 0.6 * std::sin(1.7 * i + 0.3), jy = 0.6 * std::cos(2.3 * i + 1.1);
      const double r = 0.15 + 0.15 * (0.5 + 0.5 * std::sin(3.1 * i));
      w.cylinders.push_back({Eigen::Vector2d(x + jx, y + jy), r, 0.0, 4.0});
    }
  }
  return w;
}

inline systems::mapping::OccupancyMapParams TestMapParams() {
  systems::mapping::OccupancyMapParams p;
  p.window_size_m = {30.0, 30.0, 6.0};
  return p;
}

}  // namespace spinner::testing
