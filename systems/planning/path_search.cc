#include "spinner/systems/planning/path_search.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "spinner/systems/mapping/voxel_traversal.h"

namespace spinner::systems::planning {

using mapping::KeyOf;
using mapping::OccupancyMap;
using mapping::SegmentTraversal;
using mapping::VoxelKey;

namespace {

[[noreturn]] void Bad(const std::string& field, const std::string& rule, double value) {
  std::ostringstream os;
  os << "PathSearchParams: " << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(os.str());
}

void RequireFinite(const char* who, const Eigen::Vector3d& p) {
  if (!p.allFinite()) {
    std::ostringstream os;
    os << "PathSearch: " << who << " is not finite: (" << p.transpose() << ")";
    throw std::invalid_argument(os.str());
  }
}

int Dist2(const VoxelKey& a, const VoxelKey& b) {
  const int dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
  return dx * dx + dy * dy + dz * dz;
}

// Min-heap order on the f value.
struct HeapGreater {
  bool operator()(const std::pair<float, std::int32_t>& a, const std::pair<float, std::int32_t>& b) const {
    return a.first > b.first;
  }
};

}  // namespace

void PathSearchParams::Validate() const {
  if (!(max_range_m > 0) || !std::isfinite(max_range_m)) Bad("max_range_m", "> 0 and finite", max_range_m);
  if (!(vertical_band_m >= 0) || !std::isfinite(vertical_band_m)) {
    Bad("vertical_band_m", ">= 0 and finite", vertical_band_m);
  }
  if (!(heuristic_weight >= 1) || !std::isfinite(heuristic_weight)) {
    Bad("heuristic_weight", ">= 1 and finite", heuristic_weight);
  }
  if (max_expansions < 1) Bad("max_expansions", ">= 1", max_expansions);
  if (!(start_escape_radius_m >= 0) || !std::isfinite(start_escape_radius_m)) {
    Bad("start_escape_radius_m", ">= 0 and finite", start_escape_radius_m);
  }
  if (!(clearance_cost >= 0) || !std::isfinite(clearance_cost)) Bad("clearance_cost", ">= 0 and finite", clearance_cost);
  if (!(clearance_probe_m >= 0) || !(clearance_probe_m < 10)) {
    Bad("clearance_probe_m", ">= 0 and below 10", clearance_probe_m);
  }
}

PathSearch::PathSearch(const PathSearchParams& params) : params_(params) { params_.Validate(); }

const char* PathSearch::StatusName(Status status) {
  switch (status) {
    case Status::kFound: return "found";
    case Status::kNoPath: return "no_path";
    case Status::kBudget: return "budget";
    case Status::kStartOutside: return "start_outside";
    case Status::kGoalOutside: return "goal_outside";
    case Status::kGoalBlocked: return "goal_blocked";
  }
  return "?";
}

bool PathSearch::Blocked(const OccupancyMap& map, const VoxelKey& k, const VoxelKey& start, int escape2) const {
  if (Dist2(k, start) <= escape2) return false;
  return map.IsOccupiedInflated(k);
}

bool PathSearch::NearBlocked(const OccupancyMap& map, const VoxelKey& k, const VoxelKey& start, int escape2,
                             int probe) const {
  if (probe <= 0) return false;
  const VoxelKey probes[6] = {{k.x + probe, k.y, k.z}, {k.x - probe, k.y, k.z}, {k.x, k.y + probe, k.z},
                              {k.x, k.y - probe, k.z}, {k.x, k.y, k.z + probe}, {k.x, k.y, k.z - probe}};
  for (const VoxelKey& q : probes) {
    if (Blocked(map, q, start, escape2)) return true;
  }
  return false;
}

PathSearch::Result PathSearch::Search(const OccupancyMap& map, const Eigen::Vector3d& start,
                                      const Eigen::Vector3d& goal) {
  RequireFinite("start", start);
  RequireFinite("goal", goal);
  Result result;
  const double res = map.params().resolution_m;
  const VoxelKey ks = KeyOf(start, res), kg = KeyOf(goal, res);
  if (!map.InWindow(ks)) {
    result.status = Status::kStartOutside;
    return result;
  }
  // The box: x, y within R of the start; z over the band; clipped to the window.
  const int R = static_cast<int>(std::ceil(params_.max_range_m / res));
  const int band = static_cast<int>(std::ceil(params_.vertical_band_m / res));
  const VoxelKey& wo = map.window_origin();
  const std::array<int, 3>& wn = map.window_voxels();
  int lo[3] = {ks.x - R, ks.y - R, std::min(ks.z, kg.z) - band};
  int hi[3] = {ks.x + R + 1, ks.y + R + 1, std::max(ks.z, kg.z) + band + 1};  // exclusive
  for (int i = 0; i < 3; ++i) {
    lo[i] = std::max(lo[i], wo[i]);
    hi[i] = std::min(hi[i], wo[i] + wn[i]);
  }
  const auto inside = [&](const VoxelKey& k) {
    return k.x >= lo[0] && k.x < hi[0] && k.y >= lo[1] && k.y < hi[1] && k.z >= lo[2] && k.z < hi[2];
  };
  if (!inside(kg)) {
    result.status = Status::kGoalOutside;
    return result;
  }
  const double escape = params_.start_escape_radius_m / res;
  const int escape2 = static_cast<int>(std::floor(escape * escape));
  if (Blocked(map, kg, ks, escape2)) {
    result.status = Status::kGoalBlocked;
    return result;
  }
  const int nx = hi[0] - lo[0], ny = hi[1] - lo[1], nz = hi[2] - lo[2];
  const std::size_t n = static_cast<std::size_t>(nx) * ny * nz;
  if (g_.size() < n) {
    g_.resize(n);
    parent_.resize(n);
    stamp_.assign(n, 0);
    closed_.assign(n, 0);
    generation_ = 0;
  }
  if (++generation_ == 0) {  // wrapped: clear the stamps once in 2^32 searches
    std::fill(stamp_.begin(), stamp_.end(), 0);
    std::fill(closed_.begin(), closed_.end(), 0);
    generation_ = 1;
  }
  const auto index = [&](int x, int y, int z) {
    return static_cast<std::int32_t>(((x - lo[0]) * ny + (y - lo[1])) * nz + (z - lo[2]));
  };
  const auto key_of = [&](std::int32_t i) {
    const int z = i % nz, y = (i / nz) % ny, x = i / (nz * ny);
    return VoxelKey{x + lo[0], y + lo[1], z + lo[2]};
  };
  // The 26 moves and their costs (in voxels; scaled by res at the end).
  struct Move {
    int dx, dy, dz;
    float cost;
  };
  static const std::vector<Move> moves = [] {
    std::vector<Move> m;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz)
          if (dx != 0 || dy != 0 || dz != 0) {
            m.push_back({dx, dy, dz, static_cast<float>(std::sqrt(double(dx * dx + dy * dy + dz * dz)))});
          }
    return m;
  }();
  const float w = static_cast<float>(params_.heuristic_weight);
  const int probe = static_cast<int>(std::lround(params_.clearance_probe_m / res));
  const float near_factor = 1.0f + static_cast<float>(params_.clearance_cost);
  const auto h = [&](const VoxelKey& k) {
    const float dx = float(k.x - kg.x), dy = float(k.y - kg.y), dz = float(k.z - kg.z);
    return std::sqrt(dx * dx + dy * dy + dz * dz);
  };
  heap_.clear();
  const std::int32_t is = index(ks.x, ks.y, ks.z), ig = index(kg.x, kg.y, kg.z);
  g_[is] = 0.0f;
  parent_[is] = -1;
  stamp_[is] = generation_;
  heap_.emplace_back(w * h(ks), is);
  std::int32_t best = is;
  float best_h = h(ks);
  bool found = false;
  int expansions = 0;
  while (!heap_.empty()) {
    std::pop_heap(heap_.begin(), heap_.end(), HeapGreater());
    const std::int32_t i = heap_.back().second;
    heap_.pop_back();
    if (closed_[i] == generation_) continue;  // a stale entry
    closed_[i] = generation_;
    if (i == ig) {
      found = true;
      break;
    }
    if (++expansions > params_.max_expansions) break;
    const VoxelKey k = key_of(i);
    const float hk = h(k);
    if (hk < best_h) {
      best_h = hk;
      best = i;
    }
    const float gi = g_[i];
    for (const Move& m : moves) {
      const VoxelKey q{k.x + m.dx, k.y + m.dy, k.z + m.dz};
      if (!inside(q)) continue;
      const std::int32_t j = index(q.x, q.y, q.z);
      if (closed_[j] == generation_) continue;
      if (stamp_[j] == generation_ && g_[j] <= gi + m.cost) continue;  // cannot improve
      if (Blocked(map, q, ks, escape2)) continue;
      const float gj = gi + (NearBlocked(map, q, ks, escape2, probe) ? near_factor * m.cost : m.cost);
      if (stamp_[j] == generation_ && g_[j] <= gj) continue;
      g_[j] = gj;
      parent_[j] = i;
      stamp_[j] = generation_;
      heap_.emplace_back(gj + w * h(q), j);
      std::push_heap(heap_.begin(), heap_.end(), HeapGreater());
    }
  }
  result.expansions = expansions;
  if (found) {
    result.status = Status::kFound;
  } else {
    result.status = heap_.empty() ? Status::kNoPath : Status::kBudget;
  }
  const std::int32_t last = found ? ig : best;
  std::vector<std::int32_t> chain;
  for (std::int32_t i = last; i != -1; i = parent_[i]) chain.push_back(i);
  std::reverse(chain.begin(), chain.end());
  result.path.reserve(chain.size() + 1);
  result.path.push_back(start);
  for (std::size_t c = 1; c < chain.size(); ++c) result.path.push_back(map.CenterOf(key_of(chain[c])));
  if (found) {
    if (chain.size() == 1) {
      result.path.push_back(goal);
    } else {
      result.path.back() = goal;
    }
    result.remaining_m = 0.0;
  } else {
    result.remaining_m = (result.path.back() - goal).norm();
  }
  return result;
}

bool PathSearch::SegmentFree(const OccupancyMap& map, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const Eigen::Vector3d& start) const {
  const double res = map.params().resolution_m;
  const VoxelKey ks = KeyOf(start, res);
  const double escape = params_.start_escape_radius_m / res;
  const int escape2 = static_cast<int>(std::floor(escape * escape));
  bool free = true;
  SegmentTraversal(a, b, res).ForEach([&](int x, int y, int z) {
    if (Blocked(map, VoxelKey{x, y, z}, ks, escape2)) free = false;
    return free;
  });
  return free;
}

std::vector<Eigen::Vector3d> PathSearch::ShortcutPath(const OccupancyMap& map, const std::vector<Eigen::Vector3d>& path,
                                                      std::vector<int>* kept) const {
  std::vector<Eigen::Vector3d> out;
  if (kept != nullptr) kept->clear();
  if (path.empty()) return out;
  const Eigen::Vector3d& start = path.front();
  const int n = static_cast<int>(path.size());
  int anchor = 0;
  out.push_back(path[0]);
  if (kept != nullptr) kept->push_back(0);
  while (anchor < n - 1) {
    int next = anchor + 1;
    for (int j = anchor + 2; j < n; ++j) {
      if (!SegmentFree(map, path[anchor], path[j], start)) break;
      next = j;
    }
    out.push_back(path[next]);
    if (kept != nullptr) kept->push_back(next);
    anchor = next;
  }
  return out;
}

}  // namespace spinner::systems::planning
