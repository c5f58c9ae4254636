#include "spinner/physics/scene_generators.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace spinner::physics {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// splitmix64 (Steele, Lea, Flood 2014): a tiny, well-mixed, portable stream.
class Rng {
 public:
  Rng(std::uint64_t seed, std::uint64_t stream) : state_(seed * 0x9E3779B97F4A7C15ull ^ (stream + 0x632BE59BD9B4E019ull)) {
    Next();
  }
  std::uint64_t Next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1).
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }

 private:
  std::uint64_t state_;
};

Eigen::Vector3f F(const Eigen::Vector3d& v) { return v.cast<float>(); }

int AddVertex(TriangleMesh* m, const Eigen::Vector3d& v) {
  m->vertices.push_back(F(v));
  return m->num_vertices() - 1;
}

/// Quad a, b, c, d (counter-clockwise seen from the side it faces).
void AddQuad(TriangleMesh* m, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
             const Eigen::Vector3d& d) {
  const int i = AddVertex(m, a), j = AddVertex(m, b), k = AddVertex(m, c), l = AddVertex(m, d);
  m->triangles.emplace_back(i, j, k);
  m->triangles.emplace_back(i, k, l);
}

/// Axis-aligned rectangle in z = const, x in [x0, x1], y in [y0, y1], facing up or down.
void AddHorizontalRect(TriangleMesh* m, double x0, double x1, double y0, double y1, double z, bool up) {
  const Eigen::Vector3d a(x0, y0, z), b(x1, y0, z), c(x1, y1, z), d(x0, y1, z);
  if (up) {
    AddQuad(m, a, b, c, d);
  } else {
    AddQuad(m, a, d, c, b);
  }
}

/// A box of half extents `half` centred at `center`, turned by `yaw` about z;
/// outward faces. `caps` = false leaves out the top and bottom faces.
void AddBox(TriangleMesh* m, const Eigen::Vector3d& center, const Eigen::Vector3d& half, double yaw,
            bool caps = true) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  auto corner = [&](int sx, int sy, int sz) {
    return Eigen::Vector3d(center + R * Eigen::Vector3d(sx * half.x(), sy * half.y(), sz * half.z()));
  };
  const Eigen::Vector3d p000 = corner(-1, -1, -1), p100 = corner(1, -1, -1), p110 = corner(1, 1, -1),
                        p010 = corner(-1, 1, -1), p001 = corner(-1, -1, 1), p101 = corner(1, -1, 1),
                        p111 = corner(1, 1, 1), p011 = corner(-1, 1, 1);
  AddQuad(m, p000, p100, p101, p001);  // -y
  AddQuad(m, p100, p110, p111, p101);  // +x
  AddQuad(m, p110, p010, p011, p111);  // +y
  AddQuad(m, p010, p000, p001, p011);  // -x
  if (caps) {
    AddQuad(m, p001, p101, p111, p011);  // +z
    AddQuad(m, p000, p010, p110, p100);  // -z
  }
}

/// Two unit vectors perpendicular to a and to each other.
void Basis(const Eigen::Vector3d& a, Eigen::Vector3d* u, Eigen::Vector3d* v) {
  const Eigen::Vector3d helper = std::abs(a.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  *u = a.cross(helper).normalized();
  *v = a.cross(*u);
}

/// A tapered n-gon prism (no caps) from `base` along unit `axis`.
void AddTrunk(TriangleMesh* m, const Eigen::Vector3d& base, const Eigen::Vector3d& axis, double length, double r0,
              double r1, int n) {
  Eigen::Vector3d u, v;
  Basis(axis, &u, &v);
  const int first = m->num_vertices();
  for (int i = 0; i < n; ++i) {
    const double phi = 2.0 * kPi * i / n;
    const Eigen::Vector3d radial = std::cos(phi) * u + std::sin(phi) * v;
    AddVertex(m, base + r0 * radial);
    AddVertex(m, base + length * axis + r1 * radial);
  }
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    const int b0 = first + 2 * i, t0 = b0 + 1, b1 = first + 2 * j, t1 = b1 + 1;
    m->triangles.emplace_back(b0, b1, t1);
    m->triangles.emplace_back(b0, t1, t0);
  }
}

/// An ellipsoid (UV sphere, n_lon x n_lat) of radii (rh, rh, rv) centred at c.
void AddEllipsoid(TriangleMesh* m, const Eigen::Vector3d& c, double rh, double rv, int n_lon, int n_lat) {
  const int bottom = AddVertex(m, c - Eigen::Vector3d(0, 0, rv));
  const int first = m->num_vertices();
  for (int k = 1; k < n_lat; ++k) {
    const double theta = -kPi / 2 + kPi * k / n_lat;
    for (int i = 0; i < n_lon; ++i) {
      const double phi = 2.0 * kPi * i / n_lon;
      AddVertex(m, c + Eigen::Vector3d(rh * std::cos(theta) * std::cos(phi), rh * std::cos(theta) * std::sin(phi),
                                       rv * std::sin(theta)));
    }
  }
  const int top = AddVertex(m, c + Eigen::Vector3d(0, 0, rv));
  auto at = [&](int ring, int i) { return first + ring * n_lon + (i % n_lon); };
  for (int i = 0; i < n_lon; ++i) m->triangles.emplace_back(bottom, at(0, i + 1), at(0, i));
  for (int ring = 0; ring + 1 < n_lat - 1; ++ring) {
    for (int i = 0; i < n_lon; ++i) {
      m->triangles.emplace_back(at(ring, i), at(ring, i + 1), at(ring + 1, i + 1));
      m->triangles.emplace_back(at(ring, i), at(ring + 1, i + 1), at(ring + 1, i));
    }
  }
  for (int i = 0; i < n_lon; ++i) m->triangles.emplace_back(top, at(n_lat - 2, i), at(n_lat - 2, i + 1));
}

/// A cone with an n-gon base of radius r at `base` and its apex at base + h axis.
void AddCone(TriangleMesh* m, const Eigen::Vector3d& base, const Eigen::Vector3d& axis, double h, double r, int n) {
  Eigen::Vector3d u, v;
  Basis(axis, &u, &v);
  const int center = AddVertex(m, base);
  const int apex = AddVertex(m, base + h * axis);
  const int first = m->num_vertices();
  for (int i = 0; i < n; ++i) {
    const double phi = 2.0 * kPi * i / n;
    AddVertex(m, base + r * (std::cos(phi) * u + std::sin(phi) * v));
  }
  for (int i = 0; i < n; ++i) {
    const int a = first + i, b = first + (i + 1) % n;
    m->triangles.emplace_back(a, b, apex);
    m->triangles.emplace_back(center, b, a);
  }
}

void Require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument(what);
}

void CheckPositive(double v, const char* who, const char* name) {
  Require(std::isfinite(v) && v > 0.0, std::string(who) + ": option " + name + " must be positive, got " +
                                           std::to_string(v));
}

constexpr double kBayDepth = 5.0;  // perpendicular parking bay, m
constexpr double kMinAisle = 3.0;

}  // namespace

// --- Garage -----------------------------------------------------------------------

double GarageFloorArea(const GarageOptions& o) { return o.length_m * o.width_m; }

std::vector<TriangleMesh> MakeGarageMeshes(const GarageOptions& o) {
  const char* who = "MakeGarageMeshes";
  CheckPositive(o.length_m, who, "length_m");
  CheckPositive(o.width_m, who, "width_m");
  CheckPositive(o.ceiling_height_m, who, "ceiling_height_m");
  CheckPositive(o.pillar_spacing_m, who, "pillar_spacing_m");
  CheckPositive(o.pillar_width_m, who, "pillar_width_m");
  CheckPositive(o.bay_width_m, who, "bay_width_m");
  Require(o.car_occupancy >= 0.0 && o.car_occupancy <= 1.0,
          "MakeGarageMeshes: option car_occupancy must be in [0, 1], got " + std::to_string(o.car_occupancy));
  if (o.beams) {
    CheckPositive(o.beam_width_m, who, "beam_width_m");
    Require(std::isfinite(o.beam_depth_m) && o.beam_depth_m > 0.0 && o.beam_depth_m <= o.ceiling_height_m / 2,
            "MakeGarageMeshes: option beam_depth_m must be in (0, ceiling_height_m / 2], got " +
                std::to_string(o.beam_depth_m));
  }
  Require(o.pipes >= 0 && o.pipes <= 50, "MakeGarageMeshes: option pipes must be in [0, 50], got " +
                                             std::to_string(o.pipes));
  if (o.blocked_aisle != GarageAisle::kNone) {
    Require(std::isfinite(o.blocked_aisle_x_m) && o.blocked_aisle_x_m >= 0.0 && o.blocked_aisle_x_m <= o.length_m,
            "MakeGarageMeshes: option blocked_aisle_x_m must be in [0, length_m], got " +
                std::to_string(o.blocked_aisle_x_m));
  }
  Require(o.width_m >= 4 * kBayDepth + 2 * kMinAisle,
          "MakeGarageMeshes: option width_m = " + std::to_string(o.width_m) +
              " is too small for the layout (two wall rows and a double row of 5 m bays and two aisles of at "
              "least 3 m need 26 m)");
  if (o.ramp) {
    CheckPositive(o.ramp_length_m, who, "ramp_length_m");
    CheckPositive(o.ramp_width_m, who, "ramp_width_m");
    Require(o.ramp_length_m < o.length_m && o.ramp_width_m <= 2 * kBayDepth,
            "MakeGarageMeshes: the ramp (ramp_length_m, ramp_width_m) must fit in the middle row: length < "
            "length_m and width <= 10 m");
  }
  const double L = o.length_m, W = o.width_m, H = o.ceiling_height_m;
  const double yc = W / 2;
  // Ramp footprint (middle row, from the west wall x = 0).
  const double rx1 = o.ramp ? o.ramp_length_m : 0.0;
  const double ry0 = yc - o.ramp_width_m / 2, ry1 = yc + o.ramp_width_m / 2;

  std::vector<TriangleMesh> meshes;
  TriangleMesh floor{"floor", {}, {}, o.floor_reflectivity};
  AddHorizontalRect(&floor, 0, L, 0, W, 0.0, true);
  meshes.push_back(std::move(floor));

  TriangleMesh ceiling{"ceiling", {}, {}, o.ceiling_reflectivity};
  if (o.ramp) {
    AddHorizontalRect(&ceiling, 0, L, 0, ry0, H, false);
    AddHorizontalRect(&ceiling, 0, L, ry1, W, H, false);
    AddHorizontalRect(&ceiling, rx1, L, ry0, ry1, H, false);
  } else {
    AddHorizontalRect(&ceiling, 0, L, 0, W, H, false);
  }
  meshes.push_back(std::move(ceiling));

  TriangleMesh walls{"walls", {}, {}, o.wall_reflectivity};
  AddQuad(&walls, {0, 0, 0}, {0, 0, H}, {L, 0, H}, {L, 0, 0});  // y = 0, facing +y
  AddQuad(&walls, {L, 0, 0}, {L, 0, H}, {L, W, H}, {L, W, 0});  // x = L, facing -x
  AddQuad(&walls, {L, W, 0}, {L, W, H}, {0, W, H}, {0, W, 0});  // y = W, facing -y
  AddQuad(&walls, {0, W, 0}, {0, W, H}, {0, 0, H}, {0, 0, 0});  // x = 0, facing +x
  meshes.push_back(std::move(walls));

  // Pillars at the bay fronts of the wall rows and on the centre line.
  TriangleMesh pillars{"pillars", {}, {}, o.pillar_reflectivity};
  std::vector<Eigen::Vector2d> pillar_xy;
  const double hp = o.pillar_width_m / 2;
  for (double x = o.pillar_spacing_m; x < L - 1.0; x += o.pillar_spacing_m) {
    for (double y : {kBayDepth, yc, W - kBayDepth}) {
      if (o.ramp && x - hp < rx1 + 0.5 && y + hp > ry0 - 0.5 && y - hp < ry1 + 0.5) continue;
      pillar_xy.emplace_back(x, y);
      AddBox(&pillars, {x, y, H / 2}, {hp, hp, H / 2}, 0.0, /*caps=*/false);
    }
  }
  meshes.push_back(std::move(pillars));

  if (o.ramp) {
    TriangleMesh ramp{"ramp", {}, {}, o.floor_reflectivity};
    // Rises from z = 0 at x = rx1 to z = H at the west wall, under the opening.
    AddQuad(&ramp, {rx1, ry0, 0}, {rx1, ry1, 0}, {0, ry1, H}, {0, ry0, H});
    // Solid side walls from the floor to 1 m above the ramp (capped at the ceiling).
    const double top_low = std::min(1.0, H);
    for (double y : {ry0, ry1}) {
      AddQuad(&ramp, {0, y, 0}, {rx1, y, 0}, {rx1, y, top_low}, {0, y, H});
    }
    meshes.push_back(std::move(ramp));
  }

  // Bays: rows along x; a car's length lies along y, its nose towards the row's back.
  struct Row {
    double y_back, y_front;  // the bay spans y between these (back = wall or centre line)
  };
  const Row rows[] = {{0.0, kBayDepth},
                      {yc, yc - kBayDepth},
                      {yc, yc + kBayDepth},
                      {W, W - kBayDepth}};
  const int n_bays = static_cast<int>(std::floor((L - 0.6) / o.bay_width_m));
  // A bay that a pillar or the ramp takes holds no car.
  auto bay_taken = [&](const Row& row, int j) {
    const double y_lo = std::min(row.y_back, row.y_front), y_hi = std::max(row.y_back, row.y_front);
    const double x0 = 0.3 + j * o.bay_width_m, x1 = x0 + o.bay_width_m;
    bool blocked = false;
    for (const Eigen::Vector2d& p : pillar_xy) {
      if (p.x() + hp > x0 && p.x() - hp < x1 && p.y() + hp > y_lo && p.y() - hp < y_hi) blocked = true;
    }
    if (o.ramp && x0 < rx1 + 0.5 && y_hi > ry0 && y_lo < ry1) blocked = true;
    return blocked;
  };
  // The blocked aisle's rows (rows[first], rows[first + 1]) and the bay of the block: the one
  // nearest blocked_aisle_x_m that neither row has taken.
  const int block_row = o.blocked_aisle == GarageAisle::kSouth ? 0 : 2;
  int block_bay = -1;
  if (o.blocked_aisle != GarageAisle::kNone) {
    double best = 0.0;
    for (int j = 0; j < n_bays; ++j) {
      if (bay_taken(rows[block_row], j) || bay_taken(rows[block_row + 1], j)) continue;
      const double d = std::abs(0.3 + (j + 0.5) * o.bay_width_m - o.blocked_aisle_x_m);
      if (block_bay < 0 || d < best) {
        block_bay = j;
        best = d;
      }
    }
    Require(block_bay >= 0, "MakeGarageMeshes: option blocked_aisle: no bay of the aisle's rows is free of "
                            "pillars and the ramp to park the block in");
  }
  Rng rng(o.seed, 1);
  int car = 0;
  for (int r = 0; r < 4; ++r) {
    const Row& row = rows[r];
    const double sign = row.y_front > row.y_back ? 1.0 : -1.0;  // from the back towards the aisle
    for (int j = 0; j < n_bays; ++j) {
      const double x0 = 0.3 + j * o.bay_width_m, x1 = x0 + o.bay_width_m;
      const bool blocked = bay_taken(row, j) || (j == block_bay && (r == block_row || r == block_row + 1));
      // Draw every bay's numbers, so that occupancy changes only which cars exist.
      const double occupied = rng.Uniform();
      const double length = rng.Uniform(4.2, 4.9), width = rng.Uniform(1.7, 1.9);
      const double body_h = rng.Uniform(0.55, 0.75), cabin_h = rng.Uniform(0.4, 0.6);
      const double dx = rng.Uniform(-0.15, 0.15), gap = rng.Uniform(0.3, 0.6);
      const double yaw = rng.Uniform(-3.0, 3.0) * kPi / 180.0;
      const float paint = static_cast<float>(rng.Uniform(0.08, 0.7));
      if (blocked || occupied >= o.car_occupancy) continue;
      const double clearance = 0.18;
      const double cx = 0.5 * (x0 + x1) + dx;
      const double cy = row.y_back + sign * (gap + length / 2);
      TriangleMesh body{"car_" + std::to_string(car++), {}, {}, paint};
      // The car's length is along y: half extents (width/2, length/2, h/2), yaw about that.
      AddBox(&body, {cx, cy, clearance + body_h / 2}, {width / 2, length / 2, body_h / 2}, yaw);
      const Eigen::Vector3d cabin_center(cx, cy + sign * 0.05 * length, clearance + body_h + cabin_h / 2);
      AddBox(&body, cabin_center, {0.45 * width, 0.28 * length, cabin_h / 2}, yaw);
      meshes.push_back(std::move(body));
    }
  }

  if (block_bay >= 0) {
    // Vans (one box each, length along y, yaw 0): in the wall row's and the middle row's bay,
    // 0.3 m from its back and 0.1 m from its front, and across the aisle 0.2 m from both bay
    // fronts (more than one if the aisle is longer than a van, 0.2 m apart).
    Rng vans(o.seed, 4);
    const double cx = 0.3 + (block_bay + 0.5) * o.bay_width_m;
    std::vector<std::pair<double, double>> spans;  // y extents
    for (int r : {block_row, block_row + 1}) {
      const double a = rows[r].y_back, b = rows[r].y_front, sign = b > a ? 1.0 : -1.0;
      spans.emplace_back(std::min(a + 0.3 * sign, b - 0.1 * sign), std::max(a + 0.3 * sign, b - 0.1 * sign));
    }
    const double aisle_lo = std::min(rows[block_row].y_front, rows[block_row + 1].y_front) + 0.2;
    const double aisle_len = std::abs(rows[block_row].y_front - rows[block_row + 1].y_front) - 0.4;
    const int n_aisle = static_cast<int>(std::ceil(aisle_len / 5.5));
    const double van_len = (aisle_len - 0.2 * (n_aisle - 1)) / n_aisle;
    for (int k = 0; k < n_aisle; ++k) {
      const double y0 = aisle_lo + k * (van_len + 0.2);
      spans.emplace_back(y0, y0 + van_len);
    }
    for (const auto& [y0, y1] : spans) {
      const double width = vans.Uniform(1.9, 2.1), top = vans.Uniform(1.7, 1.85);
      const float paint = static_cast<float>(vans.Uniform(0.08, 0.7));
      const double clearance = 0.18;
      TriangleMesh van{"car_" + std::to_string(car++), {}, {}, paint};
      AddBox(&van, {cx, (y0 + y1) / 2, (clearance + top) / 2}, {width / 2, (y1 - y0) / 2, (top - clearance) / 2}, 0.0);
      meshes.push_back(std::move(van));
    }
  }

  if (o.beams) {
    // At every pillar line, the whole width but the ramp's opening: sides, ends and bottom.
    TriangleMesh beams{"beams", {}, {}, o.beam_reflectivity};
    const double hw = o.beam_width_m / 2, z0 = H - o.beam_depth_m;
    auto beam = [&](double x, double y0, double y1) {
      const double xa = x - hw, xb = x + hw;
      AddQuad(&beams, {xa, y1, z0}, {xa, y0, z0}, {xa, y0, H}, {xa, y1, H});  // -x
      AddQuad(&beams, {xb, y0, z0}, {xb, y1, z0}, {xb, y1, H}, {xb, y0, H});  // +x
      AddQuad(&beams, {xa, y0, z0}, {xb, y0, z0}, {xb, y0, H}, {xa, y0, H});  // -y
      AddQuad(&beams, {xb, y1, z0}, {xa, y1, z0}, {xa, y1, H}, {xb, y1, H});  // +y
      AddHorizontalRect(&beams, xa, xb, y0, y1, z0, false);
    };
    for (double x = o.pillar_spacing_m; x < L - 1.0; x += o.pillar_spacing_m) {
      if (o.ramp && x - hw < rx1) {
        beam(x, 0.0, ry0);
        beam(x, ry1, W);
      } else {
        beam(x, 0.0, W);
      }
    }
    meshes.push_back(std::move(beams));
  }

  if (o.pipes > 0) {
    TriangleMesh pipes{"pipes", {}, {}, o.pipe_reflectivity};
    Rng rng_pipes(o.seed, 5);
    for (int k = 0; k < o.pipes; ++k) {
      const double r = rng_pipes.Uniform(0.1, 0.2), hang = rng_pipes.Uniform(0.2, 0.5);
      double y = rng_pipes.Uniform(0.3 + r, W - 0.3 - r);
      // Off the pillar lines (to the side away from the nearer wall).
      for (double line : {kBayDepth, yc, W - kBayDepth}) {
        const double keep = hp + r + 0.1;
        if (std::abs(y - line) < keep) y = line + (line < yc ? keep : -keep);
      }
      const bool over_ramp = o.ramp && y + r > ry0 && y - r < ry1;
      const double x0 = over_ramp ? rx1 : 0.0;
      AddTrunk(&pipes, {x0, y, H - hang}, Eigen::Vector3d::UnitX(), L - x0, r, r, 8);
    }
    meshes.push_back(std::move(pipes));
  }
  return meshes;
}

Scene MakeGarage(const GarageOptions& options, BuildQuality quality) {
  Scene scene;
  for (TriangleMesh& m : MakeGarageMeshes(options)) scene.AddMesh(std::move(m));
  scene.Commit(quality);
  return scene;
}

// --- Forest -----------------------------------------------------------------------

namespace {

struct Wave {
  double amplitude, kx, ky, phase;
};

std::vector<Wave> TerrainWaves(const ForestOptions& o) {
  Rng rng(o.seed, 2);
  const double scales[] = {1.0, 0.61, 0.37, 0.23};
  const double weights[] = {0.5, 0.25, 0.15, 0.1};
  std::vector<Wave> waves;
  for (int i = 0; i < 4; ++i) {
    const double theta = rng.Uniform(0.0, 2 * kPi);
    const double lambda = o.terrain_wavelength_m * scales[i];
    const double k = 2 * kPi / lambda;
    waves.push_back({o.terrain_amplitude_m * weights[i], k * std::cos(theta), k * std::sin(theta),
                     rng.Uniform(0.0, 2 * kPi)});
  }
  return waves;
}

double Height(const std::vector<Wave>& waves, double x, double y) {
  double h = 0.0;
  for (const Wave& w : waves) h += w.amplitude * std::sin(w.kx * x + w.ky * y + w.phase);
  return h;
}

constexpr int kMaxBranches = 8;
/// Each tree's own stream (its grid cell's) for the numbers of its branches and lowered crown.
constexpr std::uint64_t kTreeStreams = std::uint64_t{1} << 32;

void CheckForest(const ForestOptions& o) {
  const char* who = "MakeForestMeshes";
  CheckPositive(o.size_x_m, who, "size_x_m");
  CheckPositive(o.size_y_m, who, "size_y_m");
  CheckPositive(o.terrain_wavelength_m, who, "terrain_wavelength_m");
  CheckPositive(o.terrain_cell_m, who, "terrain_cell_m");
  CheckPositive(o.tree_height_min_m, who, "tree_height_min_m");
  CheckPositive(o.trunk_radius_min_m, who, "trunk_radius_min_m");
  Require(std::isfinite(o.density_trees_per_m2) && o.density_trees_per_m2 >= 0.0 && o.density_trees_per_m2 <= 4.0,
          "MakeForestMeshes: option density_trees_per_m2 must be in [0, 4], got " +
              std::to_string(o.density_trees_per_m2));
  Require(o.tree_height_max_m >= o.tree_height_min_m,
          "MakeForestMeshes: option tree_height_max_m must be >= tree_height_min_m");
  Require(o.trunk_radius_max_m >= o.trunk_radius_min_m,
          "MakeForestMeshes: option trunk_radius_max_m must be >= trunk_radius_min_m");
  Require(o.max_lean_deg >= 0.0 && o.max_lean_deg < 45.0, "MakeForestMeshes: option max_lean_deg must be in [0, 45)");
  Require(o.conifer_fraction >= 0.0 && o.conifer_fraction <= 1.0,
          "MakeForestMeshes: option conifer_fraction must be in [0, 1]");
  Require(std::isfinite(o.terrain_amplitude_m) && o.terrain_amplitude_m >= 0.0,
          "MakeForestMeshes: option terrain_amplitude_m must be >= 0");
  Require(o.size_x_m / o.terrain_cell_m <= 4096 && o.size_y_m / o.terrain_cell_m <= 4096,
          "MakeForestMeshes: the terrain grid (size / terrain_cell_m) is limited to 4096 cells per side");
  Require(o.max_branches_per_tree >= 0 && o.max_branches_per_tree <= kMaxBranches,
          "MakeForestMeshes: option max_branches_per_tree must be in [0, 8], got " +
              std::to_string(o.max_branches_per_tree));
  if (o.max_branches_per_tree > 0) {
    CheckPositive(o.branch_height_min_m, who, "branch_height_min_m");
    CheckPositive(o.branch_length_min_m, who, "branch_length_min_m");
    CheckPositive(o.branch_radius_min_m, who, "branch_radius_min_m");
    Require(o.branch_height_max_m >= o.branch_height_min_m && std::isfinite(o.branch_height_max_m),
            "MakeForestMeshes: option branch_height_max_m must be >= branch_height_min_m");
    Require(o.branch_length_max_m >= o.branch_length_min_m && std::isfinite(o.branch_length_max_m),
            "MakeForestMeshes: option branch_length_max_m must be >= branch_length_min_m");
    Require(o.branch_radius_max_m >= o.branch_radius_min_m && std::isfinite(o.branch_radius_max_m),
            "MakeForestMeshes: option branch_radius_max_m must be >= branch_radius_min_m");
  }
  if (o.low_crowns) {
    CheckPositive(o.crown_base_min_m, who, "crown_base_min_m");
    Require(o.crown_base_max_m >= o.crown_base_min_m && std::isfinite(o.crown_base_max_m),
            "MakeForestMeshes: option crown_base_max_m must be >= crown_base_min_m");
  }
  Require(std::isfinite(o.bushes_per_m2) && o.bushes_per_m2 >= 0.0 && o.bushes_per_m2 <= 1.0,
          "MakeForestMeshes: option bushes_per_m2 must be in [0, 1], got " + std::to_string(o.bushes_per_m2));
}

/// The jittered grid: cells of side ~1/sqrt(density), one tree (or bush) in each.
void GridCells(const ForestOptions& o, double density, int* nx, int* ny) {
  if (density <= 0.0) {
    *nx = *ny = 0;
    return;
  }
  const double cell = 1.0 / std::sqrt(density);
  *nx = std::max(1, static_cast<int>(std::lround(o.size_x_m / cell)));
  *ny = std::max(1, static_cast<int>(std::lround(o.size_y_m / cell)));
}

struct Tree {
  double x, y, height, radius, lean, lean_dir, crown_a, crown_b;
  bool conifer;
  std::uint64_t cell;  // its grid cell, the index of its own stream
};

/// The trees of the jittered grid, outside the clearing.
std::vector<Tree> Trees(const ForestOptions& o) {
  int nx = 0, ny = 0;
  GridCells(o, o.density_trees_per_m2, &nx, &ny);
  Rng rng(o.seed, 3);
  std::vector<Tree> trees;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      // Every cell draws the same count of numbers, so one tree's change moves no other.
      Tree t;
      t.x = (i + rng.Uniform(0.1, 0.9)) * o.size_x_m / nx;
      t.y = (j + rng.Uniform(0.1, 0.9)) * o.size_y_m / ny;
      t.height = rng.Uniform(o.tree_height_min_m, o.tree_height_max_m);
      const double size = o.tree_height_max_m > o.tree_height_min_m
                              ? (t.height - o.tree_height_min_m) / (o.tree_height_max_m - o.tree_height_min_m)
                              : 0.5;
      t.radius = o.trunk_radius_min_m + (o.trunk_radius_max_m - o.trunk_radius_min_m) *
                                            std::clamp(size * rng.Uniform(0.7, 1.3), 0.0, 1.0);
      t.lean = rng.Uniform(0.0, o.max_lean_deg) * kPi / 180.0;
      t.lean_dir = rng.Uniform(0.0, 2 * kPi);
      t.conifer = rng.Uniform() < o.conifer_fraction;
      t.crown_a = rng.Uniform();
      t.crown_b = rng.Uniform();
      t.cell = static_cast<std::uint64_t>(j) * static_cast<std::uint64_t>(nx) + static_cast<std::uint64_t>(i);
      if (o.clearing_radius_m > 0.0 && std::hypot(t.x - o.clear_x_m, t.y - o.clear_y_m) < o.clearing_radius_m) {
        continue;
      }
      trees.push_back(t);
    }
  }
  return trees;
}

/// Horizontal distance from the clearing's centre to the segment a-b.
double ClearingDistance(const ForestOptions& o, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector2d c(o.clear_x_m, o.clear_y_m), p = a.head<2>(), d = b.head<2>() - p;
  const double t = d.squaredNorm() > 0.0 ? std::clamp((c - p).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
  return (p + t * d - c).norm();
}

/// The bushes of their own jittered grid (stream 6), outside the clearing.
void AddBushes(const ForestOptions& o, const std::vector<Wave>& waves, TriangleMesh* bushes) {
  int nx = 0, ny = 0;
  GridCells(o, o.bushes_per_m2, &nx, &ny);
  Rng rng(o.seed, 6);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const double x = (i + rng.Uniform(0.1, 0.9)) * o.size_x_m / nx;
      const double y = (j + rng.Uniform(0.1, 0.9)) * o.size_y_m / ny;
      const double rh = rng.Uniform(0.4, 1.0), rv = 0.5 * rng.Uniform(0.5, 1.3);
      if (o.clearing_radius_m > 0.0 && std::hypot(x - o.clear_x_m, y - o.clear_y_m) < o.clearing_radius_m + rh) {
        continue;
      }
      AddEllipsoid(bushes, {x, y, Height(waves, x, y) - 0.05 + rv}, rh, rv, 8, 4);
    }
  }
}

}  // namespace

double ForestTerrainHeight(const ForestOptions& o, double x, double y) { return Height(TerrainWaves(o), x, y); }

std::vector<TriangleMesh> MakeForestMeshes(const ForestOptions& o) {
  CheckForest(o);
  const std::vector<Wave> waves = TerrainWaves(o);
  TriangleMesh terrain{"terrain", {}, {}, o.terrain_reflectivity};
  const int gx = std::max(1, static_cast<int>(std::ceil(o.size_x_m / o.terrain_cell_m)));
  const int gy = std::max(1, static_cast<int>(std::ceil(o.size_y_m / o.terrain_cell_m)));
  const double hx = o.size_x_m / gx, hy = o.size_y_m / gy;
  for (int j = 0; j <= gy; ++j) {
    for (int i = 0; i <= gx; ++i) {
      const double x = i * hx, y = j * hy;
      AddVertex(&terrain, {x, y, Height(waves, x, y)});
    }
  }
  for (int j = 0; j < gy; ++j) {
    for (int i = 0; i < gx; ++i) {
      const int a = j * (gx + 1) + i, b = a + 1, c = a + gx + 2, d = a + gx + 1;
      terrain.triangles.emplace_back(a, b, c);
      terrain.triangles.emplace_back(a, c, d);
    }
  }

  TriangleMesh trunks{"trunks", {}, {}, o.trunk_reflectivity};
  TriangleMesh crowns{"crowns", {}, {}, o.crown_reflectivity};
  TriangleMesh branches{"branches", {}, {}, o.branch_reflectivity};
  for (const Tree& t : Trees(o)) {
    const Eigen::Vector3d axis(std::sin(t.lean) * std::cos(t.lean_dir), std::sin(t.lean) * std::sin(t.lean_dir),
                               std::cos(t.lean));
    const Eigen::Vector3d base(t.x, t.y, Height(waves, t.x, t.y) - 0.3);
    const double h = t.height;
    // The tree's own numbers, a fixed count: the lowered crown's base, then the branches'.
    Rng extra(o.seed, kTreeStreams + t.cell);
    const double crown_u = extra.Uniform();
    const int n_branches = std::min(o.max_branches_per_tree,
                                    static_cast<int>(extra.Uniform() * (o.max_branches_per_tree + 1)));
    // The lowered crown's lowest point above the foot's terrain, and whether it may be lowered:
    // not if its reach (radius, and the lean's offset up to the top) could enter the clearing.
    const double low =
        o.crown_base_min_m + (std::min(o.crown_base_max_m, 0.6 * h) - o.crown_base_min_m) * crown_u;
    const double reach = 0.3 * h + (0.3 + h) * std::sin(t.lean);
    const bool lower =
        o.low_crowns && o.crown_base_min_m <= 0.6 * h &&
        (o.clearing_radius_m <= 0.0 || std::hypot(t.x - o.clear_x_m, t.y - o.clear_y_m) - reach >= o.clearing_radius_m);
    const double trunk_length = t.conifer ? 0.3 + 0.85 * h : 0.3 + 0.62 * h;
    const double r_top = t.conifer ? 0.35 * t.radius : 0.6 * t.radius;
    AddTrunk(&trunks, base, axis, trunk_length, t.radius, r_top, 8);
    if (t.conifer) {
      const double r_crown = (0.15 + 0.1 * t.crown_a) * h;
      if (lower) {
        // The cone's base circle is tilted with the trunk: its lowest point is r sin(lean) below its centre.
        const double s = std::min((low + r_crown * std::sin(t.lean) + 0.3) / axis.z(), 0.6 * (0.3 + h));
        AddCone(&crowns, base + s * axis, axis, 0.3 + h - s, r_crown, 8);
      } else {
        const double z0 = (0.2 + 0.1 * t.crown_b) * h;
        AddCone(&crowns, base + (0.3 + z0) * axis, axis, h - z0, r_crown, 8);
      }
    } else {
      const double rh = std::min(4.0, (0.15 + 0.15 * t.crown_a) * h);
      if (lower) {
        // The (untilted) ellipsoid, centred on the axis, spans from `low` above the foot's
        // terrain up to the trunk axis' top height.
        const double rv = std::max(0.1 * h, 0.5 * ((0.3 + h) * axis.z() - 0.3 - low));
        AddEllipsoid(&crowns, base + (low + 0.3 + rv) / axis.z() * axis, rh, rv, 8, 4);
      } else {
        const double rv = (0.2 + 0.1 * t.crown_b) * h;
        AddEllipsoid(&crowns, base + (0.3 + h - rv) * axis, rh, rv, 8, 4);
      }
    }
    for (int k = 0; k < kMaxBranches; ++k) {
      const double height = extra.Uniform(o.branch_height_min_m, o.branch_height_max_m);
      const double azimuth = extra.Uniform(0.0, 2 * kPi);
      const double rise = extra.Uniform(5.0, 25.0) * kPi / 180.0;
      const double length = extra.Uniform(o.branch_length_min_m, o.branch_length_max_m);
      const double radius = extra.Uniform(o.branch_radius_min_m, o.branch_radius_max_m);
      if (k >= n_branches) continue;
      const double s = (height + 0.3) / axis.z();  // along the axis, `height` above the foot's terrain
      if (s > 0.9 * trunk_length) continue;
      const double r_trunk = t.radius + (r_top - t.radius) * s / trunk_length;
      const Eigen::Vector3d dir(std::cos(rise) * std::cos(azimuth), std::cos(rise) * std::sin(azimuth),
                                std::sin(rise));
      const Eigen::Vector3d root = base + s * axis, tip = root + (r_trunk + length) * dir;
      const double r = std::min(radius, 0.8 * r_trunk);
      if (o.clearing_radius_m > 0.0 && ClearingDistance(o, root, tip) < o.clearing_radius_m + r) continue;
      AddTrunk(&branches, root, dir, r_trunk + length, r, 0.3 * r, 8);
    }
  }
  std::vector<TriangleMesh> meshes;
  meshes.push_back(std::move(terrain));
  meshes.push_back(std::move(trunks));
  meshes.push_back(std::move(crowns));
  if (o.max_branches_per_tree > 0) meshes.push_back(std::move(branches));
  if (o.bushes_per_m2 > 0.0) {
    TriangleMesh bushes{"bushes", {}, {}, o.bush_reflectivity};
    AddBushes(o, waves, &bushes);
    meshes.push_back(std::move(bushes));
  }
  return meshes;
}

int ForestTreeCount(const ForestOptions& o) {
  CheckForest(o);
  return static_cast<int>(Trees(o).size());
}

Scene MakeForest(const ForestOptions& options, BuildQuality quality) {
  Scene scene;
  for (TriangleMesh& m : MakeForestMeshes(options)) scene.AddMesh(std::move(m));
  scene.Commit(quality);
  return scene;
}

}  // namespace spinner::physics
