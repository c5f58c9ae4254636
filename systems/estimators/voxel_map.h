#pragma once
/// @file
/// VoxelMap: the LiDAR-inertial odometry's incremental world map -- a
/// downsampled point set with an exact k-nearest-neighbour search, in the
/// manner of Faster-LIO's iVox (a hash of voxels, each a small contiguous array
/// of points) rather than FAST-LIO2's ikd-tree.
///
/// ## Two grids
/// @code
///   leaf key   l = floor(p / leaf_size_m)             (int, per axis; double arithmetic)
///   voxel key  v = floor(l / c),  c = voxel_size_m / leaf_size_m   (a whole number >= 1)
///   leaf id    (l - c v) as one index in [0, c^3)     (the leaf inside its voxel)
/// @endcode
/// Leaves nest exactly in voxels, so "is this leaf taken" is a scan of one
/// voxel's leaf ids. Each voxel stores its points in one std::vector of
/// blocks of eight (x[8], y[8], z[8], leaf id[8]: 16 B a point, structure of
/// arrays so that the distance loop vectorizes); an open-addressing table
/// (linear probing, load <= 1/2, backward-shift erase) maps voxel keys to voxels.
///
/// ## Insert: one point per leaf, the first one stays
/// A point whose leaf already holds a map point is rejected (rejected_duplicate).
/// The first point to land in a leaf is kept and never moved: a map point the
/// filter matched against stays where it was between iterations and frames, the
/// map does not drift towards later (possibly worse-posed) scans, and
/// re-inserting a cloud adds nothing. (FAST-LIO2 instead may add a point nearer
/// the leaf centre beside the old one; here a leaf never holds two.)
/// Cost: O(1) hash look-up plus a scan of the voxel's <= c^3 leaf ids per point.
/// Allocates only when a voxel is created or its array grows.
///
/// ## Nearest: exact k-NN within max_distance_m
/// @code
///   bound = max_distance_m^2
///   for the voxel holding q, then each voxel whose (padded) cube meets the ball (q, r), in x, y, z order:
///     skip it if its cube is farther from q than sqrt(bound)       (most are skipped before the look-up)
///     for each block of 8: d2 of all 8 lanes at once; skip the block if none <= bound
///       insert each lane with d2 <= bound into out[] (sorted, at most k); once k: bound = out[k-1].d2
/// @endcode
/// Distances are float, d2 = dx*dx + dy*dy + dz*dz with d = p - q; a point is
/// a candidate iff d2 <= max_distance_m^2 (as float). Equal distances are
/// ordered by x, then y, then z, so the result is unique. With the 1 m voxel,
/// k = 5 and max 1 m, a query near a surface looks up ~3 voxels, scans ~15
/// blocks and inserts ~16 candidates (bench_voxel_map times random queries
/// over a 107k-point garage map). If the ball spans more voxels than the map holds, the
/// voxels are scanned directly instead.
/// No allocation, no mutable state: safe for concurrent const calls.
///
/// ## RemoveOutside: bounded memory
/// Voxels entirely outside the ball are dropped, entirely inside kept, the rest
/// filtered point by point (|p - center| > radius_m in double: removed). Arrays
/// that fall to a quarter of their capacity, the voxel list and the table are
/// shrunk, so memory_bytes() follows size(). O(voxels + points of cut voxels):
/// cheap enough to call every frame.
///
/// ## Memory (memory_bytes)
/// table capacity x 16 B + voxel list capacity x 40 B + block capacity x 128 B
/// + 16 B malloc overhead per heap block (within 1 % of mallinfo2, tested). At
/// the defaults a surface map holds ~25 points per m^2 at ~27 B per point.
///
/// Coordinates must be finite and within +/- leaf_size_m x 2^30 (the keys are
/// 32-bit); a point outside that throws. Not thread-safe for Insert,
/// RemoveOutside or Clear concurrent with anything else.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace spinner::systems::estimators {

struct VoxelMapParams {
  /// Downsampling: at most one map point per leaf cube of this side.
  double leaf_size_m = 0.2;
  /// Hash cell for the neighbour search; must be a whole multiple (1 to 1000)
  /// of leaf_size_m. 1.0 m (5 leaves) suits k = 5, max 1 m: the search radius,
  /// so a query near a surface visits a few voxels of few points each
  /// (bench_voxel_map compares sizes).
  double voxel_size_m = 1.0;
  /// Hard cap; beyond it Insert drops (and counts) points. Must be >= 1.
  std::size_t max_points = 2'000'000;
};

struct MapNeighbor {
  Eigen::Vector3f point;
  float squared_distance_m2;
};

struct VoxelMapStats {
  std::size_t points, voxels, bytes;  // now: size(), voxels, memory_bytes()
  /// Cumulative since construction or Clear(): points added, rejected because
  /// their leaf was taken, rejected by max_points, removed by RemoveOutside.
  std::int64_t inserted, rejected_duplicate, rejected_full, removed;
};

class VoxelMap {
 public:
  /// Throws std::invalid_argument naming the bad parameter (non-positive,
  /// non-finite, or voxel_size_m not a whole multiple of leaf_size_m).
  explicit VoxelMap(const VoxelMapParams& params = {});

  const VoxelMapParams& params() const { return params_; }

  /// Adds world points (m). A point whose leaf already holds a map point is
  /// not added (the first stays). Non-finite or out-of-range points throw
  /// std::invalid_argument naming the index, and nothing is added. Returns the
  /// number added.
  int Insert(const Eigen::Vector3f* points, int n);

  /// The up-to-k nearest map points to q with squared distance <=
  /// max_distance_m^2, nearest first, written to out[0..count); returns count.
  /// out must have room for k. Exact. Allocates nothing. Throws std::invalid_argument for k < 0, a
  /// negative or non-finite max_distance_m, a non-finite q, or out == nullptr.
  int Nearest(const Eigen::Vector3f& q, int k, float max_distance_m, MapNeighbor* out) const;

  /// Removes every point farther than radius_m from center; returns the number removed.
  std::size_t RemoveOutside(const Eigen::Vector3d& center, double radius_m);

  std::size_t size() const { return size_; }
  std::size_t num_voxels() const { return voxels_.size(); }
  /// An estimate of the heap bytes held (see the file comment).
  std::size_t memory_bytes() const;
  VoxelMapStats stats() const;
  /// Empties the map, releases its memory and resets the counters.
  void Clear();

  /// All points (any order), for PLY output and tests. Replaces *out.
  void CopyPoints(std::vector<Eigen::Vector3f>* out) const;
  /// Binary little-endian PLY with float x y z; throws std::runtime_error
  /// naming the path on failure.
  void WritePly(const std::string& path) const;

 private:
  /// Eight points, structure of arrays (the distance loop vectorizes); unused
  /// lanes hold +inf coordinates (never within a finite bound) and leaf kNoLeaf.
  struct alignas(16) Block {
    float x[8], y[8], z[8];
    std::uint32_t leaf[8];
  };
  struct Key {
    std::int32_t x, y, z;
    friend bool operator==(const Key& a, const Key& b) { return a.x == b.x && a.y == b.y && a.z == b.z; }
  };
  struct Voxel {
    Key key;
    std::uint32_t count;  // points; blocks.size() == ceil(count / 8)
    std::vector<Block> blocks;
  };
  struct Slot {
    Key key;
    std::uint32_t index;  // into voxels_; kEmpty if free
  };
  static constexpr std::uint32_t kEmpty = 0xFFFFFFFFu, kNoLeaf = 0xFFFFFFFFu;

  static std::size_t Hash(const Key& key);
  Key LeafKey(const Eigen::Vector3f& p) const;
  Key VoxelOfLeaf(const Key& leaf) const;
  std::size_t SlotOf(const Key& key) const;  // the slot holding key, or the free slot ending its probe
  std::uint32_t Find(const Key& key) const;  // voxel index, or kEmpty
  std::uint32_t AddVoxel(const Key& key);
  void Rehash(std::size_t table_size);   // a power of two > 2 x voxels
  void EraseVoxel(std::uint32_t index);  // removes voxels_[index] (the last takes its place)
  void Shrink();                         // after removals: list and table follow the content
  /// Squared distance from c to the voxel's cube, lower (min) and upper (max) bounds, padded.
  void BoxDistances(const Key& voxel, const Eigen::Vector3d& c, double* min_d2, double* max_d2) const;
  void Reserve(Voxel* voxel, std::size_t blocks);  // exactly `blocks` capacity, keeps the points
  static void ClearLane(Block* block, int lane);     // an unused lane: +inf, kNoLeaf

  VoxelMapParams params_;
  int leaves_per_voxel_;
  double inv_side_;  // 1 / (leaf_size_m x leaves_per_voxel_)
  double max_abs_coordinate_m_;
  std::vector<Slot> table_;
  std::vector<Voxel> voxels_;
  std::size_t size_ = 0;
  std::size_t block_capacity_ = 0;  // sum of voxels' blocks.capacity()
  std::int64_t inserted_ = 0, rejected_duplicate_ = 0, rejected_full_ = 0, removed_ = 0;
};

}  // namespace spinner::systems::estimators
