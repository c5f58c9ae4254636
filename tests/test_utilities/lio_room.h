#pragma once
/// @file
/// A 14 x 10 x 3 m room with six pillars and a crate, as an Embree scene and as the boxes it is
/// made of (for exact distances to its surfaces): the world of the LIO's and the onboard map's
/// tests, where the simulated Mid-360 flies a prescribed spinning path.

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "spinner/physics/scene.h"

namespace spinner::testing {

/// The room's boxes [lo, hi]: the room itself (seen from inside), six pillars, a crate.
inline std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> RoomBoxes() {
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> boxes{{{0, 0, 0}, {14, 10, 3}}};
  int i = 0;
  for (double x : {3.5, 7.0, 10.5}) {
    for (double y : {3.0, 7.0}) {
      const Eigen::Vector3d c(x + 0.3 * (i++ % 2), y, 0.0);
      boxes.push_back({c - Eigen::Vector3d(0.3, 0.3, 0.0), c + Eigen::Vector3d(0.3, 0.3, 3.0)});
    }
  }
  boxes.push_back({{1.0, 8.0, 0.0}, {2.2, 9.0, 1.1}});
  return boxes;
}

/// An axis-aligned box [lo, hi] as 12 triangles.
inline physics::TriangleMesh BoxMesh(const std::string& name, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi,
                                     float reflectivity) {
  physics::TriangleMesh m{name, {}, {}, reflectivity};
  for (int i = 0; i < 8; ++i) {
    m.vertices.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  }
  m.triangles = {{0, 1, 3}, {0, 3, 2}, {4, 6, 7}, {4, 7, 5}, {0, 4, 5}, {0, 5, 1},
                 {2, 3, 7}, {2, 7, 6}, {0, 2, 6}, {0, 6, 4}, {1, 5, 7}, {1, 7, 3}};
  return m;
}

/// The room as a committed scene (reflectivity 0.4 walls, 0.5 pillars, 0.3 crate).
inline physics::Scene MakeRoom() {
  physics::Scene s;
  const auto boxes = RoomBoxes();
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const float refl = i == 0 ? 0.4f : (i + 1 == boxes.size() ? 0.3f : 0.5f);
    const std::string name = i == 0 ? "room" : (i + 1 == boxes.size() ? "crate" : "pillar" + std::to_string(i - 1));
    s.AddMesh(BoxMesh(name, boxes[i].first.cast<float>(), boxes[i].second.cast<float>(), refl));
  }
  s.Commit();
  return s;
}

/// Distance from p to the nearest face of the box [lo, hi] (from inside or outside).
inline double DistanceToBoxSurface(const Eigen::Vector3d& p, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  const Eigen::Vector3d outside = (lo - p).cwiseMax(p - hi).cwiseMax(0.0);
  if (outside.squaredNorm() > 0.0) return outside.norm();
  return std::min((p - lo).minCoeff(), (hi - p).minCoeff());
}

/// Distance from p to the room's nearest surface.
inline double DistanceToRoom(const Eigen::Vector3d& p) {
  double d = 1e300;
  for (const auto& [lo, hi] : RoomBoxes()) d = std::min(d, DistanceToBoxSurface(p, lo, hi));
  return d;
}

}  // namespace spinner::testing
