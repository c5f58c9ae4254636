#include "spinner/physics/spinner_params.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>

#include "spinner/physics/rotor_aero.h"
#include "spinner/study/config.h"

namespace spinner::physics {

namespace internal {
extern const char kSpinnerYaml[];  // generated from configs/spinner.yaml (physics/CMakeLists.txt)
}  // namespace internal

namespace {

constexpr double kRpmToRadS = 2.0 * M_PI / 60.0;

/// A validation failure that knows its config key (relative to `spinner`).
class KeyedError : public std::invalid_argument {
 public:
  KeyedError(std::string key, std::string why)
      : std::invalid_argument("SpinnerParams: " + key + ": " + why),
        key_(std::move(key)),
        why_(std::move(why)) {}
  const std::string& key() const { return key_; }
  const std::string& why() const { return why_; }

 private:
  std::string key_, why_;
};

std::string Num(double v) {
  std::ostringstream out;
  out.precision(6);
  out << v;
  return out.str();
}

void Require(bool ok, const std::string& key, const std::string& why) {
  if (!ok) throw KeyedError(key, why);
}

void Positive(double v, const std::string& key) {
  Require(std::isfinite(v) && v > 0.0, key, "must be positive, got " + Num(v));
}

void NonNegative(double v, const std::string& key) {
  Require(std::isfinite(v) && v >= 0.0, key, "must be >= 0, got " + Num(v));
}

// Principal moments must be positive and satisfy the triangle inequality.
std::string InertiaProblem(const Eigen::Matrix3d& J) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(0.5 * (J + J.transpose()));
  const Eigen::Vector3d m = eig.eigenvalues();
  if (!(m.minCoeff() > 0.0)) {
    return "is not positive definite (principal moments " + Num(m[0]) + ", " + Num(m[1]) + ", " +
           Num(m[2]) + " kg m^2)";
  }
  for (int i = 0; i < 3; ++i) {
    if (m[i] > m[(i + 1) % 3] + m[(i + 2) % 3] * (1.0 + 1e-12)) {
      return "violates the triangle inequality (principal moments " + Num(m[0]) + ", " +
             Num(m[1]) + ", " + Num(m[2]) + " kg m^2)";
    }
  }
  return "";
}

// --- The schema ---------------------------------------------------------------

struct Section {
  const char* name;
  std::vector<const char*> keys;
};

const std::vector<Section>& Schema() {
  static const std::vector<Section> schema = {
      {"airframe", {"mass_kg", "inertia_g_m2", "drag_kg_s"}},
      {"environment", {"gravity_m_s2", "air_density_kg_m3"}},
      {"rotors",
       {"xy_m", "hub_height_m", "spin", "thrust_coeff_n_per_rpm2", "torque_coeff_m", "radius_m",
        "mass_kg", "axial_inertia_kg_m2", "gyroscopics"}},
      {"motors", {"time_constant_s", "min_rpm", "max_rpm"}},
      {"rotor_aero",
       {"drag", "inflow_correction", "solidity", "lift_slope_per_rad", "profile_drag_coeff"}},
      {"plates",
       {"enabled", "width_m", "length_m", "depth_m", "crossflow_drag_coeff", "swirl_ratio"}},
      {"ground",
       {"enabled", "gear_height_m", "stiffness_n_m", "dissipation_s_m", "friction_coeff",
        "slip_speed_m_s"}},
  };
  return schema;
}

template <class Names>
std::string ListOf(const Names& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + std::string(n);
  return out;
}

// The full path of `path` under the view `c` (the `spinner` subtree of a study's config).
std::string FullPath(const study::Config& c, std::string_view path) {
  return c.prefix().empty() ? std::string(path) : c.prefix() + "." + std::string(path);
}

[[noreturn]] void ThrowUnknown(const study::Config& c, const std::string& path,
                               const std::string& expected) {
  throw study::ConfigError(c.Where(path) + ": unknown config key '" + FullPath(c, path) +
                           "' (expected one of: " + expected + ")");
}

void CheckSchema(const study::Config& c) {
  const auto& schema = Schema();
  for (const std::string& key : c.Keys()) {
    const auto s = std::find_if(schema.begin(), schema.end(),
                                [&](const Section& sec) { return key == sec.name; });
    if (s == schema.end()) {
      std::vector<const char*> names;
      for (const auto& sec : schema) names.push_back(sec.name);
      ThrowUnknown(c, key, ListOf(names));
    }
    for (const std::string& leaf : c.Sub(key).Keys()) {
      if (std::find(s->keys.begin(), s->keys.end(), leaf) == s->keys.end()) {
        ThrowUnknown(c, key + "." + leaf, ListOf(s->keys));
      }
    }
  }
  for (const auto& sec : schema) {
    for (const char* leaf : sec.keys) {
      const std::string path = std::string(sec.name) + "." + leaf;
      if (!c.Has(path)) throw study::ConfigError("missing config key '" + FullPath(c, path) + "'");
    }
  }
}

std::vector<double> Numbers(const study::Config& c, const std::string& key, size_t n) {
  std::vector<double> v = c.GetDoubles(key);
  if (v.size() != n) {
    c.ThrowInvalid(key, "expects " + std::to_string(n) + " numbers, got " +
                            std::to_string(v.size()));
  }
  return v;
}

}  // namespace

// --- Derived quantities ---------------------------------------------------------

double SpinnerParams::thrust_coeff_n_s2() const {
  return thrust_coeff_n_per_rpm2 / (kRpmToRadS * kRpmToRadS);
}

Eigen::Vector3d SpinnerParams::CalcHoverThrusts() const {
  return MakeVehicleModel(*this).CalcHoverThrusts();
}

Eigen::Vector3d SpinnerParams::CalcHoverRpm() const {
  return (CalcHoverThrusts() / thrust_coeff_n_per_rpm2).cwiseSqrt();
}

// --- Validation -----------------------------------------------------------------

void ValidateSpinnerParams(const SpinnerParams& p) {
  Positive(p.mass_kg, "airframe.mass_kg");
  for (int i = 0; i < 3; ++i) {
    Require(std::isfinite(p.inertia_kg_m2[i]), "airframe.inertia_g_m2", "must be finite");
    Require(std::isfinite(p.drag_kg_s[i]) && p.drag_kg_s[i] >= 0.0, "airframe.drag_kg_s",
            "entries must be >= 0, got " + Num(p.drag_kg_s[i]));
  }
  {
    const std::string problem = InertiaProblem(p.inertia_kg_m2.asDiagonal());
    Require(problem.empty(), "airframe.inertia_g_m2", problem);
  }
  NonNegative(p.gravity_m_s2, "environment.gravity_m_s2");
  Positive(p.air_density_kg_m3, "environment.air_density_kg_m3");

  for (int i = 0; i < 3; ++i) {
    Require(p.rotor_xy_m[static_cast<size_t>(i)].allFinite(), "rotors.xy_m", "must be finite");
    Require(p.spin[i] == 1.0 || p.spin[i] == -1.0, "rotors.spin",
            "entries must be +1 or -1, got " + Num(p.spin[i]));
  }
  Require(std::isfinite(p.hub_height_m), "rotors.hub_height_m", "must be finite");
  const double det = MakeVehicleModel(p).CalcAllocationMatrix().determinant();
  Require(std::abs(det) > 1e-6, "rotors.xy_m",
          "gives a singular allocation matrix (Eq. 5; det = " + Num(det) +
              "): the hubs must not be collinear");
  Positive(p.thrust_coeff_n_per_rpm2, "rotors.thrust_coeff_n_per_rpm2");
  Positive(p.torque_coeff_m, "rotors.torque_coeff_m");
  Positive(p.rotor_radius_m, "rotors.radius_m");
  Positive(p.rotor_mass_kg, "rotors.mass_kg");
  Require(3.0 * p.rotor_mass_kg < p.mass_kg, "rotors.mass_kg",
          "three rotors of " + Num(p.rotor_mass_kg) + " kg leave no mass for the airframe (" +
              Num(p.mass_kg) + " kg in all)");
  Positive(p.rotor_axial_inertia_kg_m2, "rotors.axial_inertia_kg_m2");
  {
    // The airframe gets what the rotors (point masses at the hubs plus a thin
    // disk's inertia) leave of the vehicle's J.
    Eigen::Matrix3d J = p.inertia_kg_m2.asDiagonal();
    const double Ia = p.rotor_axial_inertia_kg_m2;
    for (const auto& xy : p.rotor_xy_m) {
      const Eigen::Vector3d r(xy.x(), xy.y(), p.hub_height_m);
      J -= Eigen::Vector3d(0.5 * Ia, 0.5 * Ia, Ia).asDiagonal();
      J -= p.rotor_mass_kg * (r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose());
    }
    const double m_air = p.mass_kg - 3.0 * p.rotor_mass_kg;
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& xy : p.rotor_xy_m) c -= p.rotor_mass_kg * Eigen::Vector3d(xy.x(), xy.y(), p.hub_height_m);
    c /= m_air;
    J -= m_air * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
    const std::string problem = InertiaProblem(J);
    Require(problem.empty(), "airframe.inertia_g_m2",
            "minus the rotors' share (rotors.mass_kg at rotors.xy_m, rotors.axial_inertia_kg_m2) "
            "leaves an airframe inertia that " + problem);
  }

  Positive(p.motor_time_constant_s, "motors.time_constant_s");
  NonNegative(p.min_rpm, "motors.min_rpm");
  Positive(p.max_rpm, "motors.max_rpm");
  Require(p.min_rpm < p.max_rpm, "motors.min_rpm",
          "must be below motors.max_rpm (" + Num(p.min_rpm) + " >= " + Num(p.max_rpm) + ")");
  Require(p.CalcHoverRpm().maxCoeff() < p.max_rpm, "motors.max_rpm",
          "is below the hover speed " + Num(p.CalcHoverRpm().maxCoeff()) + " rpm");

  Positive(p.solidity, "rotor_aero.solidity");
  Positive(p.lift_slope_per_rad, "rotor_aero.lift_slope_per_rad");
  Positive(p.profile_drag_coeff, "rotor_aero.profile_drag_coeff");
  if (p.rotor_drag) {
    // The H-forces carry part of the identified horizontal drag (see spinner_plant.h).
    RotorAeroParams aero;
    aero.radius_m = p.rotor_radius_m;
    aero.solidity = p.solidity;
    aero.lift_slope_per_rad = p.lift_slope_per_rad;
    aero.profile_drag_coeff = p.profile_drag_coeff;
    aero.air_density_kg_m3 = p.air_density_kg_m3;
    aero.thrust_coeff_n_s2 = p.thrust_coeff_n_s2();
    const double hover_rad_s = p.CalcHoverRpm().mean() * kRpmToRadS;
    const double c_h = 3.0 * RotorAero(aero).h_force_coeff() * hover_rad_s;
    Require(p.drag_kg_s.x() >= c_h && p.drag_kg_s.y() >= c_h, "airframe.drag_kg_s",
            "x and y must be at least the rotors' hover H-force coefficient " + Num(c_h) +
                " kg/s (rotor_aero.drag is on)");
  }

  Positive(p.plate.width_m, "plates.width_m");
  Positive(p.plate.length_m, "plates.length_m");
  NonNegative(p.plate.depth_m, "plates.depth_m");
  Positive(p.plate.crossflow_drag_coeff, "plates.crossflow_drag_coeff");
  NonNegative(p.plate.swirl_ratio, "plates.swirl_ratio");
  {
    // A plate centred on the rotor axis must not reach the vehicle's centre.
    double hub_radius = 1e300;
    for (const auto& xy : p.rotor_xy_m) hub_radius = std::min(hub_radius, xy.norm());
    Require(p.plate.width_m < 2.0 * hub_radius, "plates.width_m",
            "must be less than twice the smallest hub radius (" + Num(2.0 * hub_radius) + " m)");
  }

  Positive(p.gear_height_m, "ground.gear_height_m");
  Positive(p.ground.stiffness_n_m, "ground.stiffness_n_m");
  NonNegative(p.ground.dissipation_s_m, "ground.dissipation_s_m");
  NonNegative(p.ground.friction_coeff, "ground.friction_coeff");
  Positive(p.ground.slip_speed_m_s, "ground.slip_speed_m_s");
}

// --- Loading ----------------------------------------------------------------------

std::string_view DefaultSpinnerYaml() { return internal::kSpinnerYaml; }

SpinnerParams LoadSpinnerParams(const study::Config& c) {
  CheckSchema(c);
  SpinnerParams p;
  p.mass_kg = c.GetDouble("airframe.mass_kg");
  {
    const auto J = Numbers(c, "airframe.inertia_g_m2", 3);
    p.inertia_kg_m2 = 1e-3 * Eigen::Vector3d(J[0], J[1], J[2]);
    const auto D = Numbers(c, "airframe.drag_kg_s", 3);
    p.drag_kg_s = Eigen::Vector3d(D[0], D[1], D[2]);
  }
  p.gravity_m_s2 = c.GetDouble("environment.gravity_m_s2");
  p.air_density_kg_m3 = c.GetDouble("environment.air_density_kg_m3");
  {
    const auto xy = Numbers(c, "rotors.xy_m", 6);
    for (size_t i = 0; i < 3; ++i) p.rotor_xy_m[i] = Eigen::Vector2d(xy[2 * i], xy[2 * i + 1]);
    const auto s = Numbers(c, "rotors.spin", 3);
    p.spin = Eigen::Vector3d(s[0], s[1], s[2]);
  }
  p.hub_height_m = c.GetDouble("rotors.hub_height_m");
  p.thrust_coeff_n_per_rpm2 = c.GetDouble("rotors.thrust_coeff_n_per_rpm2");
  p.torque_coeff_m = c.GetDouble("rotors.torque_coeff_m");
  p.rotor_radius_m = c.GetDouble("rotors.radius_m");
  p.rotor_mass_kg = c.GetDouble("rotors.mass_kg");
  p.rotor_axial_inertia_kg_m2 = c.GetDouble("rotors.axial_inertia_kg_m2");
  p.rotor_gyroscopics = c.GetBool("rotors.gyroscopics");
  p.motor_time_constant_s = c.GetDouble("motors.time_constant_s");
  p.min_rpm = c.GetDouble("motors.min_rpm");
  p.max_rpm = c.GetDouble("motors.max_rpm");
  p.rotor_drag = c.GetBool("rotor_aero.drag");
  p.inflow_correction = c.GetBool("rotor_aero.inflow_correction");
  p.solidity = c.GetDouble("rotor_aero.solidity");
  p.lift_slope_per_rad = c.GetDouble("rotor_aero.lift_slope_per_rad");
  p.profile_drag_coeff = c.GetDouble("rotor_aero.profile_drag_coeff");
  p.plates_enabled = c.GetBool("plates.enabled");
  p.plate.width_m = c.GetDouble("plates.width_m");
  p.plate.length_m = c.GetDouble("plates.length_m");
  p.plate.depth_m = c.GetDouble("plates.depth_m");
  p.plate.crossflow_drag_coeff = c.GetDouble("plates.crossflow_drag_coeff");
  p.plate.swirl_ratio = c.GetDouble("plates.swirl_ratio");
  p.ground_enabled = c.GetBool("ground.enabled");
  p.gear_height_m = c.GetDouble("ground.gear_height_m");
  p.ground.stiffness_n_m = c.GetDouble("ground.stiffness_n_m");
  p.ground.dissipation_s_m = c.GetDouble("ground.dissipation_s_m");
  p.ground.friction_coeff = c.GetDouble("ground.friction_coeff");
  p.ground.slip_speed_m_s = c.GetDouble("ground.slip_speed_m_s");
  try {
    ValidateSpinnerParams(p);
  } catch (const KeyedError& e) {
    c.ThrowInvalid(e.key(), e.why());
  }
  return p;
}

SpinnerParams DefaultSpinnerParams() {
  static const SpinnerParams params =
      LoadSpinnerParams(study::Config::FromDefaults(DefaultSpinnerYaml()).Sub("spinner"));
  return params;
}

SpinnerParams LoadSpinnerParamsFile(const std::filesystem::path& path) {
  study::Config config = study::Config::FromDefaults(DefaultSpinnerYaml());
  config.MergeFile(path);
  return LoadSpinnerParams(config.Sub("spinner"));
}

vehicle::VehicleModel MakeVehicleModel(const SpinnerParams& p) {
  vehicle::VehicleModel m;
  m.mass_kg = p.mass_kg;
  m.gravity_m_s2 = p.gravity_m_s2;
  m.inertia_kg_m2 = p.inertia_kg_m2;
  m.drag_kg_s = p.drag_kg_s;
  m.rotor_xy_m = p.rotor_xy_m;
  m.spin = p.spin;
  m.thrust_coeff_n_per_rpm2 = p.thrust_coeff_n_per_rpm2;
  m.torque_coeff_m = p.torque_coeff_m;
  m.min_rpm = p.min_rpm;
  m.max_rpm = p.max_rpm;
  m.motor_time_constant_s = p.motor_time_constant_s;
  return m;
}

}  // namespace spinner::physics
