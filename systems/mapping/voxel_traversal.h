#pragma once
/// @file
/// SegmentTraversal: the voxels a line segment passes through, in order, by the
/// 3D DDA of Amanatides and Woo ("A Fast Voxel Traversal Algorithm for Ray
/// Tracing", Eurographics 1987), on the grid of voxels
/// @code
///   voxel k = [k res, (k+1) res) per axis  (half-open), key k = floor(p / res)
/// @endcode
/// The traversal visits exactly the set { key(a + t (b - a)) : t in [0, 1] },
/// each voxel once, from key(a) to key(b):
/// @code
///   key = floor(a / res); d = b - a
///   per axis: step = sign(d); t_max = t of the first boundary crossed; t_delta = res / |d|
///             remaining = |floor(b_i / res) - key_i|   (an axis with none left has t_max = inf)
///   Next():  t = min t_max;  if t = inf: the segment ends here
///            if some axis moving up (+) has t_max == t: step all of those     (p(t) is already
///                                                       in the next voxel: boundary (k+1) res
///                                                       belongs to k+1)
///            else step the axes moving down with t_max == t                   (p(t) = k res is still
///                                                       in k; it leaves just after t)
///            per axis stepped: key += step, t_max += t_delta, --remaining
/// @endcode
/// Ties (a segment through an edge or a corner of voxels) step the tied axes
/// together, so the voxels beside the edge or corner, which the segment only
/// touches on their boundary and never enters, are not visited; an up-step and a
/// down-step at the same t visit the voxel in between, which holds p(t).
/// The step counts make the last voxel key(b) exactly. t_max accumulates t_delta,
/// so the boundary times carry rounding of a few ulp: a segment passing within
/// that of an edge or corner may visit a voxel beside it (or skip the one between
/// an up-step and a down-step). The times are exact when res, the endpoints and
/// res / d are dyadic (0.25, 0.5, ...); the tests use that for corner cases.
///
/// Next() takes one step; ForEach() runs the same steps with the state in registers
/// and calls a visitor per voxel. The caller guarantees finite endpoints with
/// |p / res| < 2^30 (int keys). Header-only and inline: the occupancy map runs
/// ForEach in its per-ray hot loop.
/// No allocation.

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Core>

namespace spinner::systems::mapping {

/// A voxel's integer coordinates, floor(p / res) per axis.
struct VoxelKey {
  int x = 0, y = 0, z = 0;
  int operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  int& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  bool operator==(const VoxelKey& o) const { return x == o.x && y == o.y && z == o.z; }
  bool operator!=(const VoxelKey& o) const { return !(*this == o); }
};

/// The key of the voxel holding p: floor(p_i / resolution_m) per axis (no range check).
inline VoxelKey KeyOf(const Eigen::Vector3d& p, double resolution_m) {
  return {static_cast<int>(std::floor(p.x() / resolution_m)),
          static_cast<int>(std::floor(p.y() / resolution_m)),
          static_cast<int>(std::floor(p.z() / resolution_m))};
}

class SegmentTraversal {
 public:
  /// Starts at key(a); the segment is a -> b.
  SegmentTraversal(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double resolution_m) {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    const VoxelKey start = KeyOf(a, resolution_m), end = KeyOf(b, resolution_m);
    for (int i = 0; i < 3; ++i) {
      k_[i] = start[i];
      remaining_[i] = end[i] > k_[i] ? end[i] - k_[i] : k_[i] - end[i];
      const double d = b[i] - a[i];
      if (d > 0) {
        step_[i] = 1;
        t_max_[i] = ((k_[i] + 1) * resolution_m - a[i]) / d;
        t_delta_[i] = resolution_m / d;
      } else if (d < 0) {
        step_[i] = -1;
        t_max_[i] = (k_[i] * resolution_m - a[i]) / d;
        t_delta_[i] = -resolution_m / d;
      } else {
        step_[i] = 0;
        t_max_[i] = kInf;
        t_delta_[i] = kInf;
      }
      if (remaining_[i] == 0) t_max_[i] = kInf;
    }
  }

  /// The voxel the traversal is in.
  VoxelKey key() const { return VoxelKey{k_[0], k_[1], k_[2]}; }
  /// +1, -1 or 0: the direction of axis i.
  int step(int i) const { return step_[i]; }

  /// Moves to the next voxel. Returns the axes stepped as a bit mask (bit i: axis
  /// i), or 0 when the segment ends in the current voxel (key() is then key(b)).
  int Next() {
    const double tx = t_max_[0], ty = t_max_[1], tz = t_max_[2];
    int i;
    if (tx < ty) {
      if (tx < tz) i = 0;
      else if (tz < tx) i = 2;
      else return NextTied();
    } else if (ty < tx) {
      if (ty < tz) i = 1;
      else if (tz < ty) i = 2;
      else return NextTied();
    } else {
      return NextTied();
    }
    Advance(i);
    return 1 << i;
  }

  /// Calls visit(x, y, z) for the current voxel and every later one, in order, until the
  /// segment ends or visit returns false: the same steps as Next(), with the state in
  /// registers (the occupancy map's hot loop).
  template <typename Visit>
  void ForEach(Visit&& visit) {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    for (;;) {
      int x = k_[0], y = k_[1], z = k_[2];
      double tx = t_max_[0], ty = t_max_[1], tz = t_max_[2];
      int rx = remaining_[0], ry = remaining_[1], rz = remaining_[2];
      const int sx = step_[0], sy = step_[1], sz = step_[2];
      const double dx = t_delta_[0], dy = t_delta_[1], dz = t_delta_[2];
      for (;;) {
        if (!visit(x, y, z)) return;
        if (tx < ty) {
          if (tx < tz) {
            x += sx;
            tx = --rx == 0 ? kInf : tx + dx;
            continue;
          }
          if (tz < tx) {
            z += sz;
            tz = --rz == 0 ? kInf : tz + dz;
            continue;
          }
        } else if (ty < tx) {
          if (ty < tz) {
            y += sy;
            ty = --ry == 0 ? kInf : ty + dy;
            continue;
          }
          if (tz < ty) {
            z += sz;
            tz = --rz == 0 ? kInf : tz + dz;
            continue;
          }
        }
        break;  // a tie, or the end
      }
      k_[0] = x, k_[1] = y, k_[2] = z;
      t_max_[0] = tx, t_max_[1] = ty, t_max_[2] = tz;
      remaining_[0] = rx, remaining_[1] = ry, remaining_[2] = rz;
      if (NextTied() == 0) return;
    }
  }

 private:
  void Advance(int i) {
    k_[i] += step_[i];
    t_max_[i] = --remaining_[i] == 0 ? std::numeric_limits<double>::infinity() : t_max_[i] + t_delta_[i];
  }
  int NextTied() {
    const double t = std::min(t_max_[0], std::min(t_max_[1], t_max_[2]));
    if (t == std::numeric_limits<double>::infinity()) return 0;
    int up = 0, down = 0;
    for (int i = 0; i < 3; ++i) {
      if (t_max_[i] == t) (step_[i] > 0 ? up : down) |= 1 << i;
    }
    const int mask = up != 0 ? up : down;
    for (int i = 0; i < 3; ++i) {
      if (mask & (1 << i)) Advance(i);
    }
    return mask;
  }

  int k_[3];
  int step_[3];
  double t_max_[3];
  double t_delta_[3];
  int remaining_[3];
};

}  // namespace spinner::systems::mapping
