#include "examples/support/sphere_grid.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace spinner::examples {
namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

EqualAreaSphereGrid::EqualAreaSphereGrid(int n) : num_cells_(n) {
  if (n < 3) throw std::invalid_argument("EqualAreaSphereGrid: num_cells must be >= 3, got " + std::to_string(n));
  const double area = 4.0 * kPi / n;
  const double cap = std::acos(1.0 - 2.0 / n);  // colatitude of the north cap's edge
  const double ideal = std::sqrt(area);
  const int collars = std::max(1, static_cast<int>(std::lround((kPi - 2.0 * cap) / ideal)));
  const double fit = (kPi - 2.0 * cap) / collars;
  double carry = 0.0;
  int total = 1;  // the north cap
  z_.push_back(1.0 - 2.0 / n);
  first_.clear();
  for (int i = 0; i < collars; ++i) {
    const double top = cap + i * fit, bottom = cap + (i + 1) * fit;
    const double y = 2.0 * kPi * (std::cos(top) - std::cos(bottom)) / area + carry;
    int m = std::max(1, static_cast<int>(std::lround(y)));
    if (i == collars - 1) m = n - 1 - total;  // what is left for the last collar
    carry = y - m;
    first_.push_back(total);
    cells_.push_back(m);
    total += m;
    z_.push_back(1.0 - 2.0 * total / n);  // the cumulative area is exactly total cells
  }
}

double EqualAreaSphereGrid::cell_area_sr() const { return 4.0 * kPi / num_cells_; }

int EqualAreaSphereGrid::CellOf(const Eigen::Vector3d& d) const {
  const double norm = d.norm();
  const double z = d.z() / norm;
  if (z >= z_.front()) return 0;
  if (z < z_.back()) return num_cells_ - 1;
  // Collar i spans z in [z_[i+1], z_[i]); z_ decreases.
  const auto it = std::upper_bound(z_.begin(), z_.end(), z, [](double value, double b) { return value > b; });
  const int i = std::clamp(static_cast<int>(it - z_.begin()) - 1, 0, num_collars() - 1);
  double phi = std::atan2(d.y(), d.x());
  if (phi < 0) phi += 2.0 * kPi;
  const int m = cells_[static_cast<size_t>(i)];
  const int k = std::min(m - 1, static_cast<int>(phi / (2.0 * kPi) * m));
  return first_[static_cast<size_t>(i)] + k;
}

physics::TriangleMesh MakeInwardSphere(double r, int n_lon, int n_lat) {
  physics::TriangleMesh m{"sphere", {}, {}, 0.9f};
  for (int i = 0; i <= n_lat; ++i) {
    const double theta = kPi * i / n_lat;
    for (int j = 0; j < n_lon; ++j) {
      const double phi = 2 * kPi * j / n_lon;
      m.vertices.emplace_back(static_cast<float>(r * std::sin(theta) * std::cos(phi)),
                              static_cast<float>(r * std::sin(theta) * std::sin(phi)),
                              static_cast<float>(r * std::cos(theta)));
    }
  }
  for (int i = 0; i < n_lat; ++i) {
    for (int j = 0; j < n_lon; ++j) {
      const int a = i * n_lon + j, b = i * n_lon + (j + 1) % n_lon, c = a + n_lon, d = b + n_lon;
      m.triangles.emplace_back(a, c, d);
      m.triangles.emplace_back(a, d, b);
    }
  }
  return m;
}

}  // namespace spinner::examples
