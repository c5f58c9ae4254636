#include "spinner/systems/mapping/occupancy_map.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <string>

namespace spinner::systems::mapping {
namespace {

inline void SetBit(std::vector<std::uint64_t>* bits, std::uint32_t slot) {
  (*bits)[slot >> 6] |= std::uint64_t{1} << (slot & 63);
}
constexpr double kMaxKey = 1073741824.0;  // 2^30

[[noreturn]] void Bad(const std::string& name, const std::string& rule, double value) {
  std::ostringstream os;
  os << "OccupancyMap: parameter " << name << " must be " << rule << ", got " << value;
  throw std::invalid_argument(os.str());
}

std::string Format(const Eigen::Vector3d& p) {
  std::ostringstream os;
  os << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return os.str();
}

// Calls f(key) for every key in the box [lo, hi) (exclusive upper bounds).
template <typename F>
void ForEachKey(const std::array<int, 3>& lo, const std::array<int, 3>& hi, F&& f) {
  for (int x = lo[0]; x < hi[0]; ++x)
    for (int y = lo[1]; y < hi[1]; ++y)
      for (int z = lo[2]; z < hi[2]; ++z) f(VoxelKey{x, y, z});
}

// Calls f(key) for every key of box A = [a_lo, a_hi) outside box B = [b_lo, b_hi), as
// up to six disjoint boxes: the slabs of A beside B in x, then in y within B's x range,
// then in z within B's x and y ranges.
template <typename F>
void ForEachKeyInDifference(std::array<int, 3> a_lo, std::array<int, 3> a_hi, const std::array<int, 3>& b_lo,
                            const std::array<int, 3>& b_hi, F&& f) {
  for (int axis = 0; axis < 3; ++axis) {
    std::array<int, 3> lo = a_lo, hi = a_hi;
    hi[axis] = std::min(a_hi[axis], b_lo[axis]);
    ForEachKey(lo, hi, f);
    lo[axis] = std::max(a_lo[axis], b_hi[axis]);
    hi[axis] = a_hi[axis];
    ForEachKey(lo, hi, f);
    a_lo[axis] = std::max(a_lo[axis], b_lo[axis]);
    a_hi[axis] = std::min(a_hi[axis], b_hi[axis]);
    if (a_lo[axis] >= a_hi[axis]) return;
  }
}

}  // namespace

OccupancyMap::OccupancyMap(const OccupancyMapParams& params) : params_(params) {
  const auto& p = params_;
  if (!(p.resolution_m > 0) || !std::isfinite(p.resolution_m)) Bad("resolution_m", "> 0 and finite", p.resolution_m);
  double total = 1;
  for (int i = 0; i < 3; ++i) {
    const std::string name = "window_size_m[" + std::to_string(i) + "]";
    if (!(p.window_size_m[i] >= p.resolution_m) || !std::isfinite(p.window_size_m[i])) {
      Bad(name, ">= resolution_m (" + std::to_string(p.resolution_m) + ") and finite", p.window_size_m[i]);
    }
    const double n = std::round(p.window_size_m[i] / p.resolution_m);
    if (n > 1e6) Bad(name, "at most 1e6 resolutions", p.window_size_m[i]);
    n_[i] = static_cast<int>(n);
    total *= n;
  }
  if (total > 2147483648.0) Bad("window_size_m", "at most 2^31 voxels in all (product of the three)", total);
  if (!(p.log_odds_hit > 0) || !std::isfinite(p.log_odds_hit)) Bad("log_odds_hit", "> 0 and finite", p.log_odds_hit);
  if (!(p.log_odds_miss < 0) || !std::isfinite(p.log_odds_miss)) Bad("log_odds_miss", "< 0 and finite", p.log_odds_miss);
  if (!(p.free_threshold < 0)) Bad("free_threshold", "< 0", p.free_threshold);
  if (!(p.occupied_threshold > 0) || !std::isfinite(p.occupied_threshold)) {
    Bad("occupied_threshold", "> 0 and finite", p.occupied_threshold);
  }
  if (!(p.log_odds_min <= p.free_threshold) || !std::isfinite(p.log_odds_min)) {
    Bad("log_odds_min", "finite and <= free_threshold (" + std::to_string(p.free_threshold) + ")", p.log_odds_min);
  }
  if (!(p.log_odds_max >= p.occupied_threshold) || !std::isfinite(p.log_odds_max)) {
    Bad("log_odds_max", "finite and >= occupied_threshold (" + std::to_string(p.occupied_threshold) + ")",
        p.log_odds_max);
  }
  if (!(p.max_ray_length_m > 0) || !std::isfinite(p.max_ray_length_m)) {
    Bad("max_ray_length_m", "> 0 and finite", p.max_ray_length_m);
  }
  if (!(p.inflation_radius_m >= 0) || !(p.inflation_radius_m <= 30 * p.resolution_m)) {
    Bad("inflation_radius_m", ">= 0 and <= 30 resolutions (" + std::to_string(30 * p.resolution_m) + " m)",
        p.inflation_radius_m);
  }
  occupied_threshold_f_ = static_cast<float>(p.occupied_threshold);
  free_threshold_f_ = static_cast<float>(p.free_threshold);

  // Offsets between voxel centres within the inflation radius, the voxel itself included.
  const int r = static_cast<int>(std::floor(p.inflation_radius_m / p.resolution_m));
  const double r2 = p.inflation_radius_m * p.inflation_radius_m;
  for (int dx = -r; dx <= r; ++dx)
    for (int dy = -r; dy <= r; ++dy)
      for (int dz = -r; dz <= r; ++dz) {
        const double d2 = (dx * dx + dy * dy + dz * dz) * p.resolution_m * p.resolution_m;
        if (d2 <= r2) inflation_offsets_.push_back({dx, dy, dz});
      }
  inflation_offsets_.shrink_to_fit();
  inflation_reach_ = r;

  const std::size_t voxels = static_cast<std::size_t>(n_[0]) * n_[1] * n_[2];
  log_odds_.assign(voxels, 0.0f);
  inflation_.assign(voxels, 0);
  miss_bits_.assign((voxels + 63) / 64, 0);
  hit_bits_.assign((voxels + 63) / 64, 0);
  at_min_bits_.assign((voxels + 63) / 64, 0);
  slot_x_.resize(n_[0]);
  slot_y_.resize(n_[1]);
  slot_z_.resize(n_[2]);
  SetOrigin(VoxelKey{-(n_[0] / 2), -(n_[1] / 2), -(n_[2] / 2)});
}

void OccupancyMap::SetOrigin(const VoxelKey& origin) {
  origin_ = origin;
  const std::uint32_t stride[3] = {static_cast<std::uint32_t>(n_[1]) * static_cast<std::uint32_t>(n_[2]),
                                   static_cast<std::uint32_t>(n_[2]), 1};
  std::vector<std::uint32_t>* tables[3] = {&slot_x_, &slot_y_, &slot_z_};
  for (int i = 0; i < 3; ++i) {
    for (int r = 0; r < n_[i]; ++r) {
      const long long k = static_cast<long long>(origin_[i]) + r;
      const long long m = ((k % n_[i]) + n_[i]) % n_[i];
      (*tables[i])[r] = static_cast<std::uint32_t>(m) * stride[i];
    }
  }
}

Eigen::Vector3d OccupancyMap::CenterOf(const VoxelKey& k) const {
  const double res = params_.resolution_m;
  return Eigen::Vector3d((k.x + 0.5) * res, (k.y + 0.5) * res, (k.z + 0.5) * res);
}

bool OccupancyMap::KeyInWindow(const Eigen::Vector3d& p, VoxelKey* k) const {
  if (!p.allFinite()) throw std::invalid_argument("OccupancyMap: query point p_W is not finite: " + Format(p));
  const double res = params_.resolution_m;
  for (int i = 0; i < 3; ++i) {
    const double f = std::floor(p[i] / res);
    if (f < origin_[i] || f >= static_cast<double>(origin_[i]) + n_[i]) return false;
    (*k)[i] = static_cast<int>(f);
  }
  return true;
}

void OccupancyMap::InsertFrame(const Eigen::Vector3d& sensor_origin_W, const std::vector<Eigen::Vector3f>& points_W) {
  const double res = params_.resolution_m;
  if (!sensor_origin_W.allFinite()) {
    throw std::invalid_argument("OccupancyMap::InsertFrame: sensor_origin_W is not finite: " +
                                Format(sensor_origin_W) + "; the frame was not inserted");
  }
  if ((sensor_origin_W.cwiseAbs() / res).maxCoeff() >= kMaxKey - 1e3) {
    throw std::invalid_argument("OccupancyMap::InsertFrame: sensor_origin_W " + Format(sensor_origin_W) +
                                " is beyond +-2^30 resolutions; the frame was not inserted");
  }
  for (std::size_t i = 0; i < points_W.size(); ++i) {
    if (!points_W[i].allFinite()) {
      throw std::invalid_argument("OccupancyMap::InsertFrame: points_W[" + std::to_string(i) +
                                  "] is not finite: " + Format(points_W[i].cast<double>()) +
                                  "; the frame was not inserted");
    }
  }
  ++version_;

  // Pass 1: flags along every ray.
  VoxelKey origin_key;
  const bool origin_inside = KeyInWindow(sensor_origin_W, &origin_key);
  const double max_len = params_.max_ray_length_m;
  for (const Eigen::Vector3f& pf : points_W) {
    const Eigen::Vector3d p = pf.cast<double>();
    const Eigen::Vector3d d = p - sensor_origin_W;
    const double len2 = d.squaredNorm();
    if (len2 > max_len * max_len) {
      InsertRay(sensor_origin_W, origin_inside, sensor_origin_W + d * (max_len / std::sqrt(len2)), false);
    } else {
      const VoxelKey k = KeyOf(p, res);
      if (!InWindow(k)) {
        InsertRay(sensor_origin_W, origin_inside, p, false);
        continue;
      }
      const std::uint32_t slot = Slot(k);
      std::uint64_t& word = hit_bits_[slot >> 6];
      const std::uint64_t bit = std::uint64_t{1} << (slot & 63);
      if (!params_.discretize_endpoints) {
        InsertRay(sensor_origin_W, origin_inside, p, true);
      } else if ((word & bit) == 0) {
        InsertRay(sensor_origin_W, origin_inside, CenterOf(k), true);  // the first ray into this voxel
      }
      word |= bit;
    }
  }

  // Pass 2: one update per flagged voxel, in slot order, 64 flags a word.
  const float hit = static_cast<float>(params_.log_odds_hit);
  const float miss = static_cast<float>(params_.log_odds_miss);
  const float lo = static_cast<float>(params_.log_odds_min);
  const float hi = static_cast<float>(params_.log_odds_max);
  float* L = log_odds_.data();
  for (std::size_t w = 0; w < miss_bits_.size(); ++w) {
    const std::uint64_t hits = hit_bits_[w];
    std::uint64_t any = miss_bits_[w] | hits;
    if (any == 0) continue;
    miss_bits_[w] = 0;
    hit_bits_[w] = 0;
    // A voxel at log_odds_min with only misses stays there: skipped without reading it.
    std::uint64_t at_min = at_min_bits_[w];
    any &= ~(at_min & ~hits);
    while (any != 0) {
      const int b = __builtin_ctzll(any);
      any &= any - 1;
      const std::size_t s = w * 64 + static_cast<std::size_t>(b);
      const float before = L[s];
      const float after = std::min(hi, std::max(lo, before + (((hits >> b) & 1) != 0 ? hit : miss)));
      L[s] = after;
      const std::uint64_t bit = std::uint64_t{1} << b;
      at_min = after == lo ? (at_min | bit) : (at_min & ~bit);
      if (IsOccupiedValue(before) != IsOccupiedValue(after)) AddInflation(KeyOfSlot(s), IsOccupiedValue(after) ? 1 : -1);
    }
    at_min_bits_[w] = at_min;
  }
}

VoxelKey OccupancyMap::KeyOfSlot(std::size_t s) const {
  // The unique key in the window with this slot.
  const int slot_index[3] = {static_cast<int>(s / (static_cast<std::size_t>(n_[1]) * n_[2])),
                             static_cast<int>((s / n_[2]) % n_[1]), static_cast<int>(s % n_[2])};
  VoxelKey k;
  for (int i = 0; i < 3; ++i) {
    const int o_mod = ((origin_[i] % n_[i]) + n_[i]) % n_[i];
    k[i] = origin_[i] + ((slot_index[i] - o_mod) % n_[i] + n_[i]) % n_[i];
  }
  return k;
}

void OccupancyMap::InsertRay(const Eigen::Vector3d& origin, bool origin_inside, const Eigen::Vector3d& end,
                             bool end_inside) {
  Eigen::Vector3d start = origin;
  if (!origin_inside) {
    // Clip to the window's box (slab test); the segment starts where it enters.
    const double res = params_.resolution_m;
    double t0 = 0, t1 = 1;
    for (int i = 0; i < 3; ++i) {
      const double lo = origin_[i] * res, hi = (static_cast<double>(origin_[i]) + n_[i]) * res;
      const double d = end[i] - origin[i];
      if (d == 0) {
        if (origin[i] < lo || origin[i] >= hi) return;
        continue;
      }
      double ta = (lo - origin[i]) / d, tb = (hi - origin[i]) / d;
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    if (t0 > t1) return;
    start = origin + t0 * (end - origin);
  }
  SegmentTraversal walk(start, end, params_.resolution_m);
  bool entered = false;
  std::uint64_t* bits = miss_bits_.data();
  const std::uint32_t *tx = slot_x_.data(), *ty = slot_y_.data(), *tz = slot_z_.data();
  const unsigned nx = n_[0], ny = n_[1], nz = n_[2];
  const int ox = origin_.x, oy = origin_.y, oz = origin_.z;
  if (origin_inside && end_inside) {
    // Both ends in the window: so is every voxel between (the keys are monotone per
    // axis between key(start) and key(end), and the window is a box) -- no check.
    walk.ForEach([&](int x, int y, int z) {
      const std::uint32_t slot = tx[x - ox] + ty[y - oy] + tz[z - oz];
      bits[slot >> 6] |= std::uint64_t{1} << (slot & 63);
      return true;
    });
    return;
  }
  walk.ForEach([&](int x, int y, int z) {
    const unsigned rx = static_cast<unsigned>(x - ox), ry = static_cast<unsigned>(y - oy),
                   rz = static_cast<unsigned>(z - oz);
    if (rx < nx && ry < ny && rz < nz) {
      const std::uint32_t slot = tx[rx] + ty[ry] + tz[rz];
      bits[slot >> 6] |= std::uint64_t{1} << (slot & 63);
      entered = true;
      return true;
    }
    return !entered;  // stop once the segment has left the window
  });
}

void OccupancyMap::AddInflation(const VoxelKey& k, int delta) {
  for (const Offset& o : inflation_offsets_) {
    const VoxelKey q{k.x + o.dx, k.y + o.dy, k.z + o.dz};
    if (InWindow(q)) inflation_[Slot(q)] = static_cast<std::uint16_t>(inflation_[Slot(q)] + delta);
  }
}

void OccupancyMap::Recenter(const Eigen::Vector3d& center_W) {
  const double res = params_.resolution_m;
  if (!center_W.allFinite() || (center_W.cwiseAbs() / res).maxCoeff() >= kMaxKey - 2e6) {
    throw std::invalid_argument("OccupancyMap::Recenter: center_W " + Format(center_W) +
                                " must be finite and within +-2^30 resolutions less the window");
  }
  ++version_;
  const VoxelKey c = KeyOf(center_W, res);
  const VoxelKey next{c.x - n_[0] / 2, c.y - n_[1] / 2, c.z - n_[2] / 2};
  if (next == origin_) return;
  bool disjoint = false;
  for (int i = 0; i < 3; ++i) disjoint |= std::abs(static_cast<long long>(next[i]) - origin_[i]) >= n_[i];
  if (disjoint) {
    std::fill(log_odds_.begin(), log_odds_.end(), 0.0f);
    std::fill(inflation_.begin(), inflation_.end(), 0);
    std::fill(at_min_bits_.begin(), at_min_bits_.end(), 0);
    SetOrigin(next);
    return;
  }
  const std::array<int, 3> old_lo{origin_.x, origin_.y, origin_.z};
  const std::array<int, 3> old_hi{origin_.x + n_[0], origin_.y + n_[1], origin_.z + n_[2]};
  const std::array<int, 3> new_lo{next.x, next.y, next.z};
  const std::array<int, 3> new_hi{next.x + n_[0], next.y + n_[1], next.z + n_[2]};
  // Leaving voxels: withdraw the inflation of the occupied ones, then clear to unknown.
  ForEachKeyInDifference(old_lo, old_hi, new_lo, new_hi, [&](const VoxelKey& k) {
    const std::uint32_t slot = Slot(k);
    float& L = log_odds_[slot];
    if (IsOccupiedValue(L)) AddInflation(k, -1);
    L = 0.0f;
    at_min_bits_[slot >> 6] &= ~(std::uint64_t{1} << (slot & 63));
  });
  SetOrigin(next);
  // Entering voxels (in the slots just cleared): unknown, with the counter of the occupied
  // voxels of the new window around them -- all of them in the kept part (old and new), and
  // within the inflation's reach R of the entering slabs. So the counters start at 0 and every
  // occupied voxel of that band stamps +1 on the entering voxels among its offsets: a read per
  // band voxel and a stamp per occupied one, rather than every offset of every entering voxel.
  ForEachKeyInDifference(new_lo, new_hi, old_lo, old_hi, [&](const VoxelKey& k) { inflation_[Slot(k)] = 0; });
  std::array<int, 3> kept_lo, kept_hi, inner_lo, inner_hi;
  bool inner_empty = false;
  for (int i = 0; i < 3; ++i) {
    kept_lo[i] = std::max(old_lo[i], new_lo[i]);
    kept_hi[i] = std::min(old_hi[i], new_hi[i]);
    inner_lo[i] = new_lo[i] < old_lo[i] ? kept_lo[i] + inflation_reach_ : kept_lo[i];
    inner_hi[i] = new_hi[i] > old_hi[i] ? kept_hi[i] - inflation_reach_ : kept_hi[i];
    inner_empty |= inner_lo[i] >= inner_hi[i];
  }
  const auto in_old = [&](const VoxelKey& q) {
    return q.x >= old_lo[0] && q.x < old_hi[0] && q.y >= old_lo[1] && q.y < old_hi[1] && q.z >= old_lo[2] &&
           q.z < old_hi[2];
  };
  const auto stamp = [&](const VoxelKey& k) {
    if (!IsOccupiedValue(log_odds_[Slot(k)])) return;
    for (const Offset& o : inflation_offsets_) {
      const VoxelKey q{k.x + o.dx, k.y + o.dy, k.z + o.dz};
      if (InWindow(q) && !in_old(q)) ++inflation_[Slot(q)];
    }
  };
  if (inner_empty) {
    ForEachKey(kept_lo, kept_hi, stamp);
  } else {
    ForEachKeyInDifference(kept_lo, kept_hi, inner_lo, inner_hi, stamp);
  }
}

OccupancyMap::State OccupancyMap::At(const Eigen::Vector3d& p_W) const {
  VoxelKey k;
  if (!KeyInWindow(p_W, &k)) return State::kUnknown;
  const float L = log_odds_[Slot(k)];
  if (L >= occupied_threshold_f_) return State::kOccupied;
  if (L <= free_threshold_f_) return State::kFree;
  return State::kUnknown;
}

float OccupancyMap::LogOdds(const Eigen::Vector3d& p_W) const {
  VoxelKey k;
  return KeyInWindow(p_W, &k) ? log_odds_[Slot(k)] : 0.0f;
}

bool OccupancyMap::IsOccupiedInflated(const Eigen::Vector3d& p_W) const {
  VoxelKey k;
  return KeyInWindow(p_W, &k) && inflation_[Slot(k)] > 0;
}

double OccupancyMap::DistanceToNearestOccupied(const Eigen::Vector3d& p_W, double max_distance_m) const {
  if (!p_W.allFinite()) throw std::invalid_argument("OccupancyMap: query point p_W is not finite: " + Format(p_W));
  if (!(max_distance_m >= 0) || !std::isfinite(max_distance_m)) {
    throw std::invalid_argument("OccupancyMap::DistanceToNearestOccupied: max_distance_m must be >= 0 and finite, got " +
                                std::to_string(max_distance_m));
  }
  const double res = params_.resolution_m;
  // Keys far outside the window: nothing can be near (the window holds every occupied voxel).
  Eigen::Vector3d lo_corner(origin_.x * res, origin_.y * res, origin_.z * res);
  Eigen::Vector3d hi_corner = lo_corner + Eigen::Vector3d(n_[0], n_[1], n_[2]) * res;
  const Eigen::Vector3d gap = (lo_corner - p_W).cwiseMax(p_W - hi_corner).cwiseMax(0.0);
  if (gap.norm() > max_distance_m) return max_distance_m;
  if ((p_W.cwiseAbs() / res).maxCoeff() >= kMaxKey) return max_distance_m;
  const VoxelKey kp = KeyOf(p_W, res);
  double best2 = max_distance_m * max_distance_m;
  bool found = false;
  // No shell beyond the window's far corner holds a voxel of the window.
  long long r_window = 0;
  for (int i = 0; i < 3; ++i) {
    r_window = std::max(r_window, std::max(std::llabs(static_cast<long long>(kp[i]) - origin_[i]),
                                           std::llabs(static_cast<long long>(kp[i]) - origin_[i] - n_[i])));
  }
  const int r_max = static_cast<int>(std::min<double>(std::ceil(max_distance_m / res) + 1, r_window));
  auto visit = [&](int x, int y, int z) {
    const VoxelKey q{x, y, z};
    if (!InWindow(q) || !IsOccupiedValue(log_odds_[Slot(q)])) return;
    const double d2 = (CenterOf(q) - p_W).squaredNorm();
    if (d2 <= best2) {
      best2 = d2;
      found = true;
    }
  };
  for (int r = 0; r <= r_max; ++r) {
    const double bound = (r - 0.5) * res;
    if (r > 0 && bound > 0 && bound * bound > best2) break;
    for (int dx = -r; dx <= r; ++dx)
      for (int dy = -r; dy <= r; ++dy) {
        if (std::abs(dx) == r || std::abs(dy) == r) {
          for (int dz = -r; dz <= r; ++dz) visit(kp.x + dx, kp.y + dy, kp.z + dz);
        } else {
          visit(kp.x + dx, kp.y + dy, kp.z - r);
          if (r > 0) visit(kp.x + dx, kp.y + dy, kp.z + r);
        }
      }
  }
  return found ? std::min(std::sqrt(best2), max_distance_m) : max_distance_m;
}

std::vector<VoxelKey> OccupancyMap::OccupiedVoxels() const {
  std::vector<VoxelKey> out;
  ForEachKey({origin_.x, origin_.y, origin_.z}, {origin_.x + n_[0], origin_.y + n_[1], origin_.z + n_[2]},
             [&](const VoxelKey& k) {
               if (IsOccupiedValue(log_odds_[Slot(k)])) out.push_back(k);
             });
  return out;
}

std::size_t OccupancyMap::memory_bytes() const {
  return log_odds_.capacity() * sizeof(float) + inflation_.capacity() * sizeof(std::uint16_t) +
         (miss_bits_.capacity() + hit_bits_.capacity() + at_min_bits_.capacity()) * sizeof(std::uint64_t) +
         (slot_x_.capacity() + slot_y_.capacity() + slot_z_.capacity()) * sizeof(std::uint32_t) +
         inflation_offsets_.capacity() * sizeof(Offset);
}

}  // namespace spinner::systems::mapping
