#include "spinner/physics/multibody_spec.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Eigenvalues>

namespace spinner::physics {

namespace {

std::string Fmt(double value) {
  std::ostringstream out;
  out.precision(12);
  out << value;
  return out.str();
}

std::string Fmt(const Eigen::Vector3d& v) {
  return "(" + Fmt(v[0]) + ", " + Fmt(v[1]) + ", " + Fmt(v[2]) + ")";
}

void CheckIsometry(const std::string& where, const char* what, const Eigen::Isometry3d& X) {
  const Eigen::Matrix3d R = X.linear();
  if (!X.matrix().allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-9 ||
      R.determinant() < 0.0) {
    throw std::invalid_argument(where + ": " + what +
                                " must be a finite rigid transform (orthonormal, right-handed "
                                "rotation)");
  }
}

}  // namespace

void MultibodySpec::CheckNewBody(const std::string& name, const RigidBodySpec& mass) const {
  const std::string where = "MultibodySpec: body '" + name + "'";
  if (name.empty()) throw std::invalid_argument("MultibodySpec: a body needs a non-empty name");
  for (const auto& b : bodies_) {
    if (b.name == name) throw std::invalid_argument(where + " was already added");
  }
  if (!(std::isfinite(mass.mass_kg) && mass.mass_kg > 0.0)) {
    throw std::invalid_argument(where + ": mass_kg must be positive and finite, got " +
                                Fmt(mass.mass_kg));
  }
  if (!mass.com_m.allFinite()) {
    throw std::invalid_argument(where + ": com_m must be finite, got " + Fmt(mass.com_m));
  }
  const Eigen::Matrix3d& I = mass.inertia_kg_m2;
  if (!I.allFinite()) throw std::invalid_argument(where + ": inertia_kg_m2 must be finite");
  const double scale = I.cwiseAbs().maxCoeff();
  if ((I - I.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) {
    throw std::invalid_argument(where + ": inertia_kg_m2 must be symmetric");
  }
  const Eigen::Vector3d moments =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(0.5 * (I + I.transpose()),
                                                     Eigen::EigenvaluesOnly)
          .eigenvalues();  // ascending
  if (!(moments[0] > 0.0)) {
    throw std::invalid_argument(where +
                                ": inertia_kg_m2 must be positive definite, principal moments " +
                                Fmt(moments));
  }
  if (moments[0] + moments[1] < moments[2] * (1.0 - 1e-9)) {
    throw std::invalid_argument(where +
                                ": inertia_kg_m2 violates the triangle inequality "
                                "(I1 + I2 >= I3), principal moments " +
                                Fmt(moments));
  }
}

int MultibodySpec::AddFreeBody(const std::string& name, const RigidBodySpec& mass, bool ports) {
  CheckNewBody(name, mass);
  BodyDescription b;
  b.name = name;
  b.mass = mass;
  b.joint = JointType::kFree;
  b.parent = -1;
  b.ports = ports;
  bodies_.push_back(std::move(b));
  return num_bodies() - 1;
}

int MultibodySpec::AddPinBody(const std::string& name, const RigidBodySpec& mass, int parent,
                              const Eigen::Isometry3d& X_PF, const Eigen::Isometry3d& X_BM,
                              bool ports) {
  CheckNewBody(name, mass);
  const std::string where = "MultibodySpec: pin body '" + name + "'";
  if (parent < -1 || parent >= num_bodies()) {
    throw std::invalid_argument(where + ": parent " + std::to_string(parent) +
                                " is not a body index (there are " + std::to_string(num_bodies()) +
                                " bodies; -1 is the world)");
  }
  CheckIsometry(where, "X_PF", X_PF);
  CheckIsometry(where, "X_BM", X_BM);
  BodyDescription b;
  b.name = name;
  b.mass = mass;
  b.joint = JointType::kPin;
  b.parent = parent;
  b.X_PF = X_PF;
  b.X_BM = X_BM;
  b.ports = ports;
  bodies_.push_back(std::move(b));
  return num_bodies() - 1;
}

void MultibodySpec::RemoveLoadInputs(int body) {
  if (body < 0 || body >= num_bodies())
    throw std::out_of_range("MultibodySpec::RemoveLoadInputs: body " + std::to_string(body) +
                            " does not exist");
  bodies_[static_cast<size_t>(body)].load_inputs = false;
}

void MultibodySpec::set_gravity(const Eigen::Vector3d& gravity_W) {
  if (!gravity_W.allFinite()) {
    throw std::invalid_argument("MultibodySpec: gravity must be finite, got " + Fmt(gravity_W));
  }
  gravity_ = gravity_W;
}

void MultibodySpec::AddSimbodyHook(SimbodyHook hook) {
  if (!hook) throw std::invalid_argument("MultibodySpec: AddSimbodyHook needs a callable");
  hooks_.push_back(std::move(hook));
}

const BodyDescription& MultibodySpec::body(int index) const {
  if (index < 0 || index >= num_bodies()) {
    throw std::out_of_range("MultibodySpec: body " + std::to_string(index) +
                            " does not exist (there are " + std::to_string(num_bodies()) + ")");
  }
  return bodies_[static_cast<size_t>(index)];
}

int MultibodySpec::GetBodyIndex(std::string_view name) const {
  std::string known;
  for (int i = 0; i < num_bodies(); ++i) {
    if (bodies_[static_cast<size_t>(i)].name == name) return i;
    known += (i ? ", '" : "'") + bodies_[static_cast<size_t>(i)].name + "'";
  }
  throw std::out_of_range("MultibodySpec: no body named '" + std::string(name) + "' (bodies: " +
                          (known.empty() ? "none" : known) + ")");
}

}  // namespace spinner::physics
