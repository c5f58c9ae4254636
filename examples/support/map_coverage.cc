#include "examples/support/map_coverage.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace spinner::examples {
namespace {

using systems::mapping::OccupancyMap;
using systems::mapping::VoxelKey;

constexpr double kChunkM = 8.0;  // the widest chunk of samples, x and y

void Require(bool ok, const std::string& name, double value, const char* rule) {
  if (ok) return;
  std::ostringstream s;
  s << "MapCoverage: " << name << " must be " << rule << ", got " << value;
  throw std::invalid_argument(s.str());
}

/// The path's samples along its length at most `step` apart: the first vertex, then a point
/// every `step` of arc length, then the last vertex.
std::vector<Eigen::Vector3d> Resample(const std::vector<Eigen::Vector3d>& pts, double step) {
  std::vector<Eigen::Vector3d> out;
  if (pts.empty()) return out;
  out.push_back(pts.front());
  double carry = 0.0;  // arc length from the last emitted point to the segment's start
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const Eigen::Vector3d a = pts[i - 1], d = pts[i] - pts[i - 1];
    const double L = d.norm();
    if (L <= 0.0) continue;
    double s = step - carry;
    for (; s <= L; s += step) out.push_back(a + d * (s / L));
    carry = L - (s - step);
  }
  if (carry > 0.0) out.push_back(pts.back());
  return out;
}

}  // namespace

MapCoverage::MapCoverage(const physics::Scene& scene, const MapCoverageParams& params)
    : params_(params), clearance_(scene) {
  Require(std::isfinite(params.corridor_radius_m) && params.corridor_radius_m > 0.0, "corridor_radius_m",
          params.corridor_radius_m, "finite and > 0");
  Require(std::isfinite(params.band_m) && params.band_m >= 0.0, "band_m", params.band_m, "finite and >= 0");
  Require(std::isfinite(params.surface_distance_m) && params.surface_distance_m >= 0.0, "surface_distance_m",
          params.surface_distance_m, "finite and >= 0 (0: half the voxel diagonal)");
}

double MapCoverage::fraction() const {
  return surface_ > 0 ? static_cast<double>(caught_) / static_cast<double>(surface_) : 0.0;
}

bool MapCoverage::Caught(const OccupancyMap& map, const VoxelKey& k) const {
  if (!params_.count_neighbours) return map.At(k) == OccupancyMap::State::kOccupied;
  for (int dx = -1; dx <= 1; ++dx) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dz = -1; dz <= 1; ++dz) {
        if (map.At(VoxelKey{k.x + dx, k.y + dy, k.z + dz}) == OccupancyMap::State::kOccupied) return true;
      }
    }
  }
  return false;
}

void MapCoverage::Observe(const OccupancyMap& map, const std::vector<Eigen::Vector3d>& path_since_last) {
  const double res = map.params().resolution_m;
  if (resolution_m_ != 0.0 && res != resolution_m_) {
    std::ostringstream s;
    s << "MapCoverage::Observe: map's resolution " << res << " m differs from the first call's " << resolution_m_
      << " m";
    throw std::invalid_argument(s.str());
  }
  const double limit = res * 536870912.0;  // 2^29 resolutions
  for (std::size_t i = 0; i < path_since_last.size(); ++i) {
    const Eigen::Vector3d& p = path_since_last[i];
    if (!p.allFinite() || p.cwiseAbs().maxCoeff() > limit) {
      std::ostringstream s;
      s << "MapCoverage::Observe: path_since_last[" << i << "] = (" << p.x() << ", " << p.y() << ", " << p.z()
        << ") is not finite or beyond 2^29 resolutions";
      throw std::invalid_argument(s.str());
    }
  }
  if (resolution_m_ == 0.0) {
    resolution_m_ = res;
    surface_distance_m_ =
        params_.surface_distance_m > 0.0 ? params_.surface_distance_m : 0.5 * res * std::sqrt(3.0);
  }
  // 1. The surface keys seen before: caught now?
  for (std::size_t i = 0; i < pending_.size();) {
    if (map.InWindow(pending_[i]) && Caught(map, pending_[i])) {
      ++caught_;
      pending_[i] = pending_.back();
      pending_.pop_back();
    } else {
      ++i;
    }
  }
  // 2. The new corridor, in chunks of samples.
  std::vector<Eigen::Vector3d> polyline;
  if (path_since_last.empty()) return;
  polyline.reserve(path_since_last.size() + 1);
  if (has_last_) polyline.push_back(last_);
  polyline.insert(polyline.end(), path_since_last.begin(), path_since_last.end());
  last_ = path_since_last.back();
  has_last_ = true;
  const std::vector<Eigen::Vector3d> samples = Resample(polyline, res);
  std::vector<Eigen::Vector3d> chunk;
  Eigen::Vector2d lo = Eigen::Vector2d::Zero(), hi = Eigen::Vector2d::Zero();
  for (const Eigen::Vector3d& p : samples) {
    if (!chunk.empty()) {
      const Eigen::Vector2d lo2 = lo.cwiseMin(p.head<2>()), hi2 = hi.cwiseMax(p.head<2>());
      if ((hi2 - lo2).maxCoeff() > kChunkM) {
        VisitChunk(map, chunk);
        chunk.clear();
      }
    }
    if (chunk.empty()) lo = hi = p.head<2>();
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
    chunk.push_back(p);
  }
  if (!chunk.empty()) VisitChunk(map, chunk);
}

void MapCoverage::VisitChunk(const OccupancyMap& map, const std::vector<Eigen::Vector3d>& samples) {
  const double res = resolution_m_, R = params_.corridor_radius_m, band = params_.band_m;
  const double R2 = R * R;
  // The box of keys: the samples' bounds grown by the cylinder, one key of margin.
  Eigen::Vector3d lo = samples.front(), hi = samples.front();
  for (const Eigen::Vector3d& p : samples) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3d grow(R, R, band);
  const VoxelKey b0 = systems::mapping::KeyOf(lo - grow, res), b1 = systems::mapping::KeyOf(hi + grow, res);
  const VoxelKey o{b0.x - 1, b0.y - 1, b0.z - 1};
  const int nx = b1.x - b0.x + 3, ny = b1.y - b0.y + 3, nz = b1.z - b0.z + 3;
  marks_.assign(static_cast<std::size_t>(nx) * ny * nz, 0);
  const auto centre = [res](int k) { return (k + 0.5) * res; };  // OccupancyMap::CenterOf, per axis
  for (const Eigen::Vector3d& p : samples) {
    // Candidate ranges one key wider than the exact ones; the tests below decide.
    const int x0 = static_cast<int>(std::floor((p.x() - R) / res)) - 1, x1 = x0 + static_cast<int>(2 * R / res) + 3;
    const int z0 = static_cast<int>(std::floor((p.z() - band) / res)) - 1,
              z1 = z0 + static_cast<int>(2 * band / res) + 3;
    int zlo = z1 + 1, zhi = z0 - 1;
    for (int z = z0; z <= z1; ++z) {
      if (std::abs(centre(z) - p.z()) <= band) zlo = std::min(zlo, z), zhi = std::max(zhi, z);
    }
    if (zlo > zhi) continue;
    for (int x = std::max(x0, o.x); x <= std::min(x1, o.x + nx - 1); ++x) {
      const double dx = centre(x) - p.x(), rem = R2 - dx * dx;
      if (rem < 0.0) continue;
      const double ry = std::sqrt(rem);
      const int y0 = std::max(static_cast<int>(std::floor((p.y() - ry) / res)) - 1, o.y);
      const int y1 = std::min(static_cast<int>(std::floor((p.y() + ry) / res)) + 1, o.y + ny - 1);
      for (int y = y0; y <= y1; ++y) {
        const double dy = centre(y) - p.y();
        if (dx * dx + dy * dy > R2) continue;
        std::uint8_t* m = &marks_[(static_cast<std::size_t>(x - o.x) * ny + (y - o.y)) * nz];
        for (int z = std::max(zlo, o.z); z <= std::min(zhi, o.z + nz - 1); ++z) m[z - o.z] = 1;
      }
    }
  }
  // 3. Each marked key in the window, decided once.
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      const std::uint8_t* m = &marks_[(static_cast<std::size_t>(i) * ny + j) * nz];
      for (int k = 0; k < nz; ++k) {
        if (m[k] == 0) continue;
        const VoxelKey key{o.x + i, o.y + j, o.z + k};
        if (!map.InWindow(key) || !decided_.insert(key).second) continue;
        const double s = surface_distance_m_;
        if (!(clearance_.Distance(map.CenterOf(key), s) < s)) continue;
        ++surface_;
        if (Caught(map, key)) {
          ++caught_;
        } else {
          pending_.push_back(key);
        }
      }
    }
  }
}

}  // namespace spinner::examples
