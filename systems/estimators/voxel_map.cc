#include "spinner/systems/estimators/voxel_map.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace spinner::systems::estimators {
namespace {

constexpr std::size_t kMallocOverheadBytes = 16;  // glibc: 8 B header, 16 B granularity
constexpr std::size_t kMinTableSize = 64;
constexpr std::size_t kFirstVoxelBlocks = 1;
constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr double kMaxLeafKey = 1073741824.0;  // 2^30
constexpr double kPadM = 1e-6;                // box pad: covers the rounding of keys and edges

// GCC/Clang vector extensions (SSE2 on x86-64, NEON on AArch64): the block's eight distances in
// two 4-wide operations, IEEE single as the scalar d2 = dx*dx + dy*dy + dz*dz.
using Float4 = float __attribute__((vector_size(16)));
using Int4 = std::int32_t __attribute__((vector_size(16)));
Float4 Load4(const float* p) {
  Float4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
// Bit j set iff lane j of (d0, d1) <= b.
unsigned LanesAtMost(Float4 d0, Float4 d1, Float4 b) {
#if defined(__SSE2__)
  return static_cast<unsigned>(_mm_movemask_ps(_mm_cmple_ps(d0, b)) | (_mm_movemask_ps(_mm_cmple_ps(d1, b)) << 4));
#else
  const Int4 bits = ((d0 <= b) & Int4{1, 2, 4, 8}) | ((d1 <= b) & Int4{16, 32, 64, 128});
  return static_cast<unsigned>(bits[0] | bits[1] | bits[2] | bits[3]);
#endif
}

std::int32_t FloorDiv(std::int32_t a, std::int32_t c) { return a >= 0 ? a / c : -((-a + c - 1) / c); }

std::string Format(const Eigen::Vector3f& p) {
  std::ostringstream os;
  os << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return os.str();
}

void CheckParam(bool ok, const char* name, double value, const char* requirement) {
  if (ok) return;
  std::ostringstream os;
  os << "VoxelMap: VoxelMapParams." << name << " must be " << requirement << ", got " << value;
  throw std::invalid_argument(os.str());
}

// Is (d2, p) nearer than n? Equal distances are ordered by x, then y, then z.
bool Better(float d2, float x, float y, float z, const MapNeighbor& n) {
  if (d2 != n.squared_distance_m2) return d2 < n.squared_distance_m2;
  if (x != n.point.x()) return x < n.point.x();
  if (y != n.point.y()) return y < n.point.y();
  return z < n.point.z();
}

}  // namespace

VoxelMap::VoxelMap(const VoxelMapParams& params) : params_(params) {
  const double leaf = params.leaf_size_m, voxel = params.voxel_size_m;
  CheckParam(std::isfinite(leaf) && leaf > 0.0, "leaf_size_m", leaf, "positive and finite");
  CheckParam(std::isfinite(voxel) && voxel > 0.0, "voxel_size_m", voxel, "positive and finite");
  const double ratio = voxel / leaf, cells = std::round(ratio);
  if (!(cells >= 1.0 && cells <= 1000.0 && std::abs(ratio - cells) <= 1e-6 * cells)) {
    std::ostringstream os;
    os << "VoxelMap: VoxelMapParams.voxel_size_m (" << voxel << ") must be a whole multiple (1 to 1000) of "
       << "leaf_size_m (" << leaf << "); the ratio is " << ratio;
    throw std::invalid_argument(os.str());
  }
  CheckParam(params.max_points >= 1, "max_points", static_cast<double>(params.max_points), ">= 1");
  leaves_per_voxel_ = static_cast<int>(cells);
  inv_side_ = 1.0 / (leaf * cells);
  max_abs_coordinate_m_ = leaf * kMaxLeafKey;
}

std::size_t VoxelMap::Hash(const Key& k) {
  const std::uint64_t h = static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.x)) * 0x9E3779B97F4A7C15ull ^
                          static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.y)) * 0xC2B2AE3D27D4EB4Full ^
                          static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.z)) * 0x165667B19E3779F9ull;
  return static_cast<std::size_t>(h ^ (h >> 29));
}

VoxelMap::Key VoxelMap::LeafKey(const Eigen::Vector3f& p) const {
  return {static_cast<std::int32_t>(std::floor(static_cast<double>(p.x()) / params_.leaf_size_m)),
          static_cast<std::int32_t>(std::floor(static_cast<double>(p.y()) / params_.leaf_size_m)),
          static_cast<std::int32_t>(std::floor(static_cast<double>(p.z()) / params_.leaf_size_m))};
}

VoxelMap::Key VoxelMap::VoxelOfLeaf(const Key& l) const {
  const std::int32_t c = leaves_per_voxel_;
  return {FloorDiv(l.x, c), FloorDiv(l.y, c), FloorDiv(l.z, c)};
}

std::size_t VoxelMap::SlotOf(const Key& key) const {
  const std::size_t mask = table_.size() - 1;
  std::size_t s = Hash(key) & mask;
  while (table_[s].index != kEmpty && !(table_[s].key == key)) s = (s + 1) & mask;
  return s;
}

std::uint32_t VoxelMap::Find(const Key& key) const {
  if (table_.empty()) return kEmpty;
  return table_[SlotOf(key)].index;
}

void VoxelMap::Rehash(std::size_t table_size) {
  std::vector<Slot>(table_size, Slot{{0, 0, 0}, kEmpty}).swap(table_);
  for (std::size_t i = 0; i < voxels_.size(); ++i) {
    table_[SlotOf(voxels_[i].key)] = Slot{voxels_[i].key, static_cast<std::uint32_t>(i)};
  }
}

std::uint32_t VoxelMap::AddVoxel(const Key& key) {
  if (2 * (voxels_.size() + 1) > table_.size()) Rehash(std::max(kMinTableSize, 2 * table_.size()));
  const auto index = static_cast<std::uint32_t>(voxels_.size());
  voxels_.push_back(Voxel{key, 0, {}});
  table_[SlotOf(key)] = Slot{key, index};
  return index;
}

void VoxelMap::EraseVoxel(std::uint32_t index) {
  // Backward-shift deletion keeps every probe sequence unbroken without tombstones.
  const std::size_t mask = table_.size() - 1;
  std::size_t hole = SlotOf(voxels_[index].key);
  table_[hole].index = kEmpty;
  for (std::size_t j = (hole + 1) & mask; table_[j].index != kEmpty; j = (j + 1) & mask) {
    const std::size_t home = Hash(table_[j].key) & mask;
    const bool stays = hole <= j ? (hole < home && home <= j) : (hole < home || home <= j);
    if (stays) continue;
    table_[hole] = table_[j];
    table_[j].index = kEmpty;
    hole = j;
  }
  block_capacity_ -= voxels_[index].blocks.capacity();
  if (index + 1 != voxels_.size()) {
    voxels_[index] = std::move(voxels_.back());
    table_[SlotOf(voxels_[index].key)].index = index;
  }
  voxels_.pop_back();
}

void VoxelMap::Shrink() {
  if (voxels_.capacity() > 64 && 4 * voxels_.size() < voxels_.capacity()) voxels_.shrink_to_fit();
  if (table_.size() > kMinTableSize && 8 * voxels_.size() < table_.size()) {
    std::size_t n = kMinTableSize;
    while (n < 4 * voxels_.size()) n *= 2;
    Rehash(n);
  }
}

void VoxelMap::BoxDistances(const Key& v, const Eigen::Vector3d& c, double* min_d2, double* max_d2) const {
  const double side = params_.leaf_size_m * leaves_per_voxel_;
  const std::int32_t key[3] = {v.x, v.y, v.z};
  double lo2 = 0.0, hi2 = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double lo = key[i] * side - kPadM, hi = (key[i] + 1.0) * side + kPadM;
    const double below = lo - c[i], above = c[i] - hi;
    const double d = below > 0.0 ? below : (above > 0.0 ? above : 0.0);
    const double far = std::max(c[i] - lo, hi - c[i]);
    lo2 += d * d;
    hi2 += far * far;
  }
  *min_d2 = lo2;
  *max_d2 = hi2;
}

void VoxelMap::ClearLane(Block* b, int lane) {
  b->x[lane] = b->y[lane] = b->z[lane] = kInf;
  b->leaf[lane] = kNoLeaf;
}

void VoxelMap::Reserve(Voxel* v, std::size_t blocks) {
  const std::size_t old = v->blocks.capacity();
  if (blocks > old) {
    v->blocks.reserve(blocks);
  } else if (blocks < old) {
    std::vector<Block> smaller;
    smaller.reserve(blocks);
    smaller.assign(v->blocks.begin(), v->blocks.end());
    v->blocks.swap(smaller);
  }
  block_capacity_ = block_capacity_ - old + v->blocks.capacity();
}

int VoxelMap::Insert(const Eigen::Vector3f* points, int n) {
  if (n < 0) throw std::invalid_argument("VoxelMap::Insert: n must be >= 0, got " + std::to_string(n));
  if (n > 0 && points == nullptr) throw std::invalid_argument("VoxelMap::Insert: points is null with n > 0");
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = points[i];
    if (!p.allFinite() || p.cwiseAbs().maxCoeff() >= max_abs_coordinate_m_) {
      std::ostringstream os;
      os << "VoxelMap::Insert: point " << i << " of " << n << " is " << Format(p) << ", "
         << (p.allFinite() ? "outside the map's range" : "not finite") << "; nothing was added";
      throw std::invalid_argument(os.str());
    }
  }
  const std::int32_t c = leaves_per_voxel_;
  int added = 0;
  Key last_key{0, 0, 0};
  std::uint32_t last = kEmpty;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = points[i];
    const Key leaf = LeafKey(p), key = VoxelOfLeaf(leaf);
    const auto id =
        static_cast<std::uint32_t>((leaf.x - key.x * c) + c * ((leaf.y - key.y * c) + c * (leaf.z - key.z * c)));
    std::uint32_t index = (last != kEmpty && key == last_key) ? last : Find(key);
    if (index != kEmpty) {
      bool taken = false;
      for (const Block& b : voxels_[index].blocks) {
        for (int j = 0; j < 8; ++j) taken |= (b.leaf[j] == id);
      }
      if (taken) {
        ++rejected_duplicate_;
        continue;
      }
    }
    if (size_ >= params_.max_points) {
      ++rejected_full_;
      continue;
    }
    if (index == kEmpty) index = AddVoxel(key);
    last_key = key;
    last = index;
    Voxel& voxel = voxels_[index];
    const std::uint32_t lane = voxel.count % 8;
    if (lane == 0) {  // a new block of unused lanes
      if (voxel.blocks.size() == voxel.blocks.capacity()) {
        Reserve(&voxel, voxel.blocks.empty() ? kFirstVoxelBlocks : 2 * voxel.blocks.size());
      }
      voxel.blocks.emplace_back();
      for (int j = 0; j < 8; ++j) ClearLane(&voxel.blocks.back(), j);
    }
    Block& b = voxel.blocks.back();
    b.x[lane] = p.x();
    b.y[lane] = p.y();
    b.z[lane] = p.z();
    b.leaf[lane] = id;
    ++voxel.count;
    ++size_;
    ++added;
  }
  inserted_ += added;
  return added;
}

int VoxelMap::Nearest(const Eigen::Vector3f& q, int k, float max_distance_m, MapNeighbor* out) const {
  if (k < 0 || !(max_distance_m >= 0.0f) || !std::isfinite(max_distance_m) || !q.allFinite() ||
      (k > 0 && out == nullptr)) {
    std::ostringstream os;
    os << "VoxelMap::Nearest: needs k >= 0 (got " << k << "), a finite max_distance_m >= 0 (got " << max_distance_m
       << "), a finite query (got " << Format(q) << ") and out != nullptr";
    throw std::invalid_argument(os.str());
  }
  if (k == 0 || size_ == 0) return 0;
  const float qx = q.x(), qy = q.y(), qz = q.z();
  int count = 0;
  float bound = std::min(max_distance_m * max_distance_m, std::numeric_limits<float>::max());  // finite
  auto offer = [&](float d2, float x, float y, float z) {
    // Called with d2 <= bound: only a tie with the k-th needs the coordinates.
    if (count == k && d2 == bound && !Better(d2, x, y, z, out[k - 1])) return;
    int j = count < k ? count++ : k - 1;
    for (; j > 0 && (d2 < out[j - 1].squared_distance_m2 ||
                     (d2 == out[j - 1].squared_distance_m2 && Better(d2, x, y, z, out[j - 1])));
         --j) {
      out[j] = out[j - 1];
    }
    out[j].point = Eigen::Vector3f(x, y, z);
    out[j].squared_distance_m2 = d2;
    if (count == k) bound = out[k - 1].squared_distance_m2;
  };
  const Float4 vx = {qx, qx, qx, qx}, vy = {qy, qy, qy, qy}, vz = {qz, qz, qz, qz};
  auto scan = [&](const Voxel& v) {
    for (const Block& b : v.blocks) {  // unused lanes give +inf
      const Float4 dx0 = Load4(b.x) - vx, dx1 = Load4(b.x + 4) - vx, dy0 = Load4(b.y) - vy, dy1 = Load4(b.y + 4) - vy,
                   dz0 = Load4(b.z) - vz, dz1 = Load4(b.z + 4) - vz;
      const Float4 d0 = dx0 * dx0 + dy0 * dy0 + dz0 * dz0, d1 = dx1 * dx1 + dy1 * dy1 + dz1 * dz1;
      const Float4 vb = {bound, bound, bound, bound};
      unsigned bits = LanesAtMost(d0, d1, vb);
      if (bits == 0) continue;  // the common case: nothing in this block is a candidate
      float d2[8];
      std::memcpy(d2, &d0, sizeof d0);
      std::memcpy(d2 + 4, &d1, sizeof d1);
      for (; bits != 0; bits &= bits - 1) {
        const int j = __builtin_ctz(bits);
        if (d2[j] <= bound) offer(d2[j], b.x[j], b.y[j], b.z[j]);
      }
    }
  };
  // A voxel may hold a candidate only if its padded cube is within the bound (float d2 has ~3e-7 relative error).
  auto may_hold = [&](double box_d2) { return box_d2 * (1.0 - 1e-6) <= static_cast<double>(bound); };

  // The voxel keys the padded ball (q, r) can reach, clamped to where points can be. Straight from
  // q / side (no integer division): the pad covers the rounding against the points' leaf-then-voxel keys.
  const Eigen::Vector3d qd = q.cast<double>();
  const double r = static_cast<double>(max_distance_m) * (1.0 + 1e-6) + kPadM + 1e-12 * qd.cwiseAbs().maxCoeff();
  const double max_key = kMaxLeafKey / leaves_per_voxel_ + 1.0;
  std::int32_t lo[3], hi[3];
  double span = 1.0;
  for (int i = 0; i < 3; ++i) {
    const double a = std::floor((qd[i] - r) * inv_side_), b = std::floor((qd[i] + r) * inv_side_);
    if (a > max_key || b < -max_key) return 0;
    lo[i] = static_cast<std::int32_t>(std::max(a, -max_key));
    hi[i] = static_cast<std::int32_t>(std::min(b, max_key));
    span *= static_cast<double>(hi[i]) - lo[i] + 1.0;
  }
  double box_d2, unused;
  if (span > static_cast<double>(voxels_.size())) {  // a ball wider than the map: scan the voxels
    for (const Voxel& v : voxels_) {
      BoxDistances(v.key, qd, &box_d2, &unused);
      if (may_hold(box_d2)) scan(v);
    }
    return count;
  }
  // The voxel of q first (any voxel would be exact; this one usually holds the answer).
  auto home_key = [&](int i) {
    return static_cast<std::int32_t>(
        std::clamp(std::floor(qd[i] * inv_side_), static_cast<double>(lo[i]), static_cast<double>(hi[i])));
  };
  const Key home{home_key(0), home_key(1), home_key(2)};
  const std::uint32_t h = Find(home);
  if (h != kEmpty) scan(voxels_[h]);
  const double side = params_.leaf_size_m * leaves_per_voxel_;
  auto axis_d2 = [&](std::int32_t key, double c) {
    const double below = key * side - kPadM - c, above = c - (key + 1.0) * side - kPadM;
    const double d = below > 0.0 ? below : (above > 0.0 ? above : 0.0);
    return d * d;
  };
  for (std::int32_t x = lo[0]; x <= hi[0]; ++x) {
    const double dx2 = axis_d2(x, qd.x());
    if (!may_hold(dx2)) continue;
    for (std::int32_t y = lo[1]; y <= hi[1]; ++y) {
      const double dxy2 = dx2 + axis_d2(y, qd.y());
      if (!may_hold(dxy2)) continue;
      for (std::int32_t z = lo[2]; z <= hi[2]; ++z) {
        const Key key{x, y, z};
        if (!may_hold(dxy2 + axis_d2(z, qd.z())) || key == home) continue;
        const std::uint32_t v = Find(key);
        if (v != kEmpty) scan(voxels_[v]);
      }
    }
  }
  return count;
}

std::size_t VoxelMap::RemoveOutside(const Eigen::Vector3d& center, double radius_m) {
  if (!center.allFinite() || !(radius_m >= 0.0)) {
    std::ostringstream os;
    os << "VoxelMap::RemoveOutside: needs a finite center (got " << center.transpose() << ") and radius_m >= 0 (got "
       << radius_m << ")";
    throw std::invalid_argument(os.str());
  }
  const double r2 = radius_m * radius_m;
  std::size_t removed = 0;
  for (std::uint32_t i = 0; i < voxels_.size();) {
    Voxel& v = voxels_[i];
    double min_d2, max_d2;
    BoxDistances(v.key, center, &min_d2, &max_d2);
    if (max_d2 < r2 * (1.0 - 1e-9)) {  // entirely inside
      ++i;
      continue;
    }
    if (min_d2 <= r2 * (1.0 + 1e-9)) {  // cut by the sphere: point by point, compacting
      std::uint32_t kept = 0;
      for (std::uint32_t from = 0; from < v.count; ++from) {
        const Block& src = v.blocks[from / 8];
        const std::uint32_t a = from % 8;
        const double dx = src.x[a] - center.x(), dy = src.y[a] - center.y(), dz = src.z[a] - center.z();
        if (dx * dx + dy * dy + dz * dz > r2) continue;
        Block& dst = v.blocks[kept / 8];
        const std::uint32_t b = kept % 8;
        dst.x[b] = src.x[a];
        dst.y[b] = src.y[a];
        dst.z[b] = src.z[a];
        dst.leaf[b] = src.leaf[a];
        ++kept;
      }
      removed += v.count - kept;
      if (kept > 0) {
        if (kept < v.count) {
          for (std::uint32_t j = kept; j < 8 * ((kept + 7) / 8); ++j) ClearLane(&v.blocks[j / 8], j % 8);
          v.count = kept;
          v.blocks.resize((kept + 7) / 8);
          if (v.blocks.capacity() > kFirstVoxelBlocks && 4 * v.blocks.size() <= v.blocks.capacity()) {
            Reserve(&v, std::max(kFirstVoxelBlocks, 2 * v.blocks.size()));
          }
        }
        ++i;
        continue;
      }
    } else {
      removed += v.count;
    }
    EraseVoxel(i);  // the last voxel moves to i: look at i again
  }
  size_ -= removed;
  removed_ += static_cast<std::int64_t>(removed);
  if (removed > 0) Shrink();
  return removed;
}

std::size_t VoxelMap::memory_bytes() const {
  std::size_t bytes = block_capacity_ * sizeof(Block) + voxels_.size() * kMallocOverheadBytes;
  if (table_.capacity() > 0) bytes += table_.capacity() * sizeof(Slot) + kMallocOverheadBytes;
  if (voxels_.capacity() > 0) bytes += voxels_.capacity() * sizeof(Voxel) + kMallocOverheadBytes;
  return bytes;
}

VoxelMapStats VoxelMap::stats() const {
  return VoxelMapStats{size_, voxels_.size(), memory_bytes(), inserted_, rejected_duplicate_, rejected_full_, removed_};
}

void VoxelMap::Clear() {
  std::vector<Slot>().swap(table_);
  std::vector<Voxel>().swap(voxels_);
  size_ = block_capacity_ = 0;
  inserted_ = rejected_duplicate_ = rejected_full_ = removed_ = 0;
}

void VoxelMap::CopyPoints(std::vector<Eigen::Vector3f>* out) const {
  out->clear();
  out->reserve(size_);
  for (const Voxel& v : voxels_) {
    for (std::uint32_t i = 0; i < v.count; ++i) {
      const Block& b = v.blocks[i / 8];
      out->emplace_back(b.x[i % 8], b.y[i % 8], b.z[i % 8]);
    }
  }
}

void VoxelMap::WritePly(const std::string& path) const {
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) throw std::runtime_error("VoxelMap::WritePly: cannot open '" + path + "' for writing");
  file << "ply\nformat binary_little_endian 1.0\ncomment spinner VoxelMap\nelement vertex " << size_
       << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  std::vector<unsigned char> buffer;
  buffer.reserve(12 * 4096);
  auto flush = [&] {
    file.write(reinterpret_cast<const char*>(buffer.data()), static_cast<std::streamsize>(buffer.size()));
    buffer.clear();
  };
  for (const Voxel& v : voxels_) {
    for (std::uint32_t i = 0; i < v.count; ++i) {
      const Block& blk = v.blocks[i / 8];
      for (const float f : {blk.x[i % 8], blk.y[i % 8], blk.z[i % 8]}) {
        std::uint32_t u;
        std::memcpy(&u, &f, sizeof u);
        for (int b = 0; b < 4; ++b) buffer.push_back(static_cast<unsigned char>(u >> (8 * b)));  // little-endian
      }
      if (buffer.size() >= 12 * 4096) flush();
    }
  }
  flush();
  file.close();
  if (!file) throw std::runtime_error("VoxelMap::WritePly: writing '" + path + "' failed");
}

}  // namespace spinner::systems::estimators
