#include "examples/support/scene_clearance.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace spinner::examples {
namespace {

constexpr double kCellM = 2.0;
constexpr double kMaxCells = 2.0e6;

struct Tri {
  Eigen::Vector3f a, b, c;
  Eigen::Vector3f lo, hi;  // the triangle's box
  int mesh;
};

Eigen::Vector3d ClosestOnSegment(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double l2 = ab.squaredNorm();
  if (l2 <= 0.0) return a;
  return a + std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) * ab;
}

/// Squared distance from p to the box [lo, hi] (0 inside).
template <typename V>
double BoxDistance2(const Eigen::Vector3d& p, const V& lo, const V& hi) {
  double d2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double e = std::max({static_cast<double>(lo[k]) - p[k], 0.0, p[k] - static_cast<double>(hi[k])});
    d2 += e * e;
  }
  return d2;
}

}  // namespace

Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  // A (near-)degenerate triangle is its three edges: the region tests below take the
  // signs of products that vanish for it, which rounding would then decide.
  if (ab.cross(ac).squaredNorm() <= 1e-12 * ab.squaredNorm() * ac.squaredNorm()) {
    const Eigen::Vector3d q[3] = {ClosestOnSegment(p, a, b), ClosestOnSegment(p, b, c), ClosestOnSegment(p, c, a)};
    return *std::min_element(q, q + 3, [&](const auto& x, const auto& y) {
      return (x - p).squaredNorm() < (y - p).squaredNorm();
    });
  }
  // Ericson 5.1.5, ClosestPtPointTriangle.
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;  // vertex region a
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;  // vertex region b
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;  // edge ab
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;  // vertex region c
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;  // edge ac
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denom = va + vb + vc;  // = |ab x ac|^2 > 0 here
  return a + ab * (vb / denom) + ac * (vc / denom);  // face region
}

struct SceneClearance::Impl {
  const physics::Scene* scene = nullptr;
  std::vector<Tri> tris;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  double h = kCellM;
  Eigen::Vector3i n = Eigen::Vector3i::Ones();
  std::vector<int> cell_start;  // n.prod() + 1 offsets into cell_tris
  std::vector<int> cell_tris;

  int CellIndex(int i, int j, int k) const { return i + n.x() * (j + n.y() * k); }
  /// The cell range [lo, hi] a box overlaps, clamped to the grid.
  void Range(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, Eigen::Vector3i* a, Eigen::Vector3i* b) const {
    for (int k = 0; k < 3; ++k) {
      (*a)[k] = std::clamp(static_cast<int>(std::floor((lo[k] - origin[k]) / h)), 0, n[k] - 1);
      (*b)[k] = std::clamp(static_cast<int>(std::floor((hi[k] - origin[k]) / h)), 0, n[k] - 1);
    }
  }
};

SceneClearance::SceneClearance(const physics::Scene& scene) {
  if (!scene.is_committed()) {
    throw std::invalid_argument("SceneClearance: the scene is not committed (call Scene::Commit() first)");
  }
  auto impl = std::make_unique<Impl>();
  impl->scene = &scene;
  for (int m = 0; m < scene.num_meshes(); ++m) {
    const physics::TriangleMesh& mesh = scene.mesh(m);
    for (const Eigen::Vector3i& t : mesh.triangles) {
      Tri tri{mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]], {}, {}, m};
      tri.lo = tri.a.cwiseMin(tri.b).cwiseMin(tri.c);
      tri.hi = tri.a.cwiseMax(tri.b).cwiseMax(tri.c);
      impl->tris.push_back(tri);
    }
  }
  Eigen::AlignedBox3d bounds;
  for (const Tri& t : impl->tris) {
    bounds.extend(t.lo.cast<double>());
    bounds.extend(t.hi.cast<double>());
  }
  if (impl->tris.empty()) bounds = Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  const Eigen::Vector3d extent = bounds.sizes();
  // Enlarge the cells until the grid has at most kMaxCells.
  auto cells_for = [&](double h) {
    double c = 1.0;
    for (int k = 0; k < 3; ++k) c *= std::max(1.0, std::ceil(extent[k] / h));
    return c;
  };
  while (cells_for(impl->h) > kMaxCells) impl->h *= 1.25;
  impl->origin = bounds.min();
  for (int k = 0; k < 3; ++k) {
    // One extra layer so a box touching the upper bound floor()s into the grid.
    impl->n[k] = std::max(1, static_cast<int>(std::floor(extent[k] / impl->h)) + 1);
  }
  const int num_cells = impl->n.prod();
  // Compressed rows: count, prefix-sum, fill.
  impl->cell_start.assign(num_cells + 1, 0);
  Eigen::Vector3i a, b;
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<int> fill;
    if (pass == 1) {
      for (int c = 0; c < num_cells; ++c) impl->cell_start[c + 1] += impl->cell_start[c];
      impl->cell_tris.resize(impl->cell_start[num_cells]);
      fill.assign(impl->cell_start.begin(), impl->cell_start.end() - 1);
    }
    for (int t = 0; t < static_cast<int>(impl->tris.size()); ++t) {
      impl->Range(impl->tris[t].lo, impl->tris[t].hi, &a, &b);
      for (int k = a.z(); k <= b.z(); ++k) {
        for (int j = a.y(); j <= b.y(); ++j) {
          for (int i = a.x(); i <= b.x(); ++i) {
            const int c = impl->CellIndex(i, j, k);
            if (pass == 0) {
              ++impl->cell_start[c + 1];
            } else {
              impl->cell_tris[fill[c]++] = t;
            }
          }
        }
      }
    }
  }
  impl_ = std::move(impl);
}

SceneClearance::~SceneClearance() = default;
SceneClearance::SceneClearance(SceneClearance&&) noexcept = default;
SceneClearance& SceneClearance::operator=(SceneClearance&&) noexcept = default;

const physics::Scene& SceneClearance::scene() const { return *impl_->scene; }
double SceneClearance::grid_cell_m() const { return impl_->h; }
Eigen::Vector3i SceneClearance::grid_size() const { return impl_->n; }

double SceneClearance::Distance(const Eigen::Vector3d& p_W, double max_distance_m) const {
  return Distance(p_W, max_distance_m, nullptr);
}

double SceneClearance::Distance(const Eigen::Vector3d& p, double max_distance_m, int* mesh) const {
  if (!p.allFinite() || !(max_distance_m >= 0.0)) {
    std::ostringstream s;
    s << "SceneClearance::Distance: need a finite point and max_distance_m >= 0, got p = (" << p.x() << ", "
      << p.y() << ", " << p.z() << "), max_distance_m = " << max_distance_m;
    throw std::invalid_argument(s.str());
  }
  const Impl& g = *impl_;
  if (mesh != nullptr) *mesh = -1;
  double best = max_distance_m, best2 = best * best;
  if (g.tris.empty()) return best;
  // p's cell (possibly outside the grid) and its distance to its own cell's faces.
  Eigen::Vector3i c;
  double m0 = g.h;
  for (int k = 0; k < 3; ++k) {
    const double u = (p[k] - g.origin[k]) / g.h;
    const double cu = std::clamp(std::floor(u), -1e8, 1e8);
    c[k] = static_cast<int>(cu);
    m0 = std::min({m0, (u - cu) * g.h, (cu + 1.0 - u) * g.h});
  }
  // The nearest and the farthest rings that hold grid cells.
  int r_min = 0, r_max = 0;
  for (int k = 0; k < 3; ++k) {
    r_min = std::max({r_min, -c[k], c[k] - (g.n[k] - 1)});
    r_max = std::max({r_max, c[k], g.n[k] - 1 - c[k]});
  }
  auto visit = [&](int i, int j, int k) {
    const Eigen::Vector3d lo = g.origin + g.h * Eigen::Vector3d(i, j, k);
    const Eigen::Vector3d hi = lo + Eigen::Vector3d::Constant(g.h);
    if (BoxDistance2(p, lo, hi) >= best2) return;
    const int cell = g.CellIndex(i, j, k);
    for (int e = g.cell_start[cell]; e < g.cell_start[cell + 1]; ++e) {
      const Tri& t = g.tris[g.cell_tris[e]];
      if (BoxDistance2(p, t.lo, t.hi) >= best2) continue;
      const double d2 = (ClosestPointOnTriangle(p, t.a.cast<double>(), t.b.cast<double>(), t.c.cast<double>()) - p)
                            .squaredNorm();
      if (d2 < best2) {
        best2 = d2;
        best = std::sqrt(d2);
        if (mesh != nullptr) *mesh = t.mesh;
      }
    }
  };
  for (int r = r_min; r <= r_max; ++r) {
    if (r > 0 && (r - 1) * g.h + m0 >= best) break;  // every cell of ring r is at least this far
    const int k0 = std::max(-r, -c.z()), k1 = std::min(r, g.n.z() - 1 - c.z());
    const int j0 = std::max(-r, -c.y()), j1 = std::min(r, g.n.y() - 1 - c.y());
    const int i0 = std::max(-r, -c.x()), i1 = std::min(r, g.n.x() - 1 - c.x());
    for (int dk = k0; dk <= k1; ++dk) {
      for (int dj = j0; dj <= j1; ++dj) {
        if (std::abs(dk) == r || std::abs(dj) == r) {
          for (int di = i0; di <= i1; ++di) visit(c.x() + di, c.y() + dj, c.z() + dk);
        } else {
          if (-r >= i0) visit(c.x() - r, c.y() + dj, c.z() + dk);
          if (r <= i1 && r != 0) visit(c.x() + r, c.y() + dj, c.z() + dk);
        }
      }
    }
  }
  return best;
}

}  // namespace spinner::examples
