#pragma once
/// @file
/// MultibodySpec: the light, Simbody-free description of rigid bodies and
/// joints that a SimbodyPlant (and RunSimbodyNative) is built from.
///
/// @code
///   MultibodySpec spec;
///   const int airframe = spec.AddFreeBody("airframe", {1.15, com, J});
///   spec.AddPinBody("rotor0", rotor, airframe, Eigen::Isometry3d(Eigen::Translation3d(hub)));
///   spec.set_gravity(Eigen::Vector3d(0, 0, -9.81));
/// @endcode
/// Frames and state layout: see simbody_plant.h. Every Add* validates its
/// arguments and throws std::invalid_argument naming the body and the value.

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace spinner::physics {

namespace internal {
struct SimbodyModel;  // simbody_plant_internal.h (Simbody types; physics/*.cc only)
}  // namespace internal

/// Mass properties of one rigid body.
struct RigidBodySpec {
  double mass_kg = 1.0;
  Eigen::Vector3d com_m = Eigen::Vector3d::Zero();               ///< Bcm from Bo, in B
  Eigen::Matrix3d inertia_kg_m2 = Eigen::Matrix3d::Identity();   ///< about Bcm, in B
};

enum class JointType { kFree, kPin };

/// One body as added to a MultibodySpec.
struct BodyDescription {
  std::string name;
  RigidBodySpec mass;
  JointType joint = JointType::kFree;
  int parent = -1;                                         ///< body index; -1 = world
  Eigen::Isometry3d X_PF = Eigen::Isometry3d::Identity();  ///< joint frame F in the parent
  Eigen::Isometry3d X_BM = Eigen::Isometry3d::Identity();  ///< joint frame M in this body
  bool ports = false;
  /// With ports: also the force/torque inputs (false: outputs only, for a plant that
  /// computes its own loads, like SpinnerPlant).
  bool load_inputs = true;
};

/// Bodies in the order added (that is the state's order). Validation: mass
/// positive; com finite; inertia finite, symmetric, positive definite and
/// satisfying the triangle inequality; unique non-empty names; parents that
/// exist; joint frames that are rigid transforms.
class MultibodySpec {
 public:
  /// Called with the Simbody model after the bodies are added and before
  /// Simbody's topology is realized: add force elements or constraints (not
  /// bodies). See simbody_plant_internal.h.
  using SimbodyHook = std::function<void(internal::SimbodyModel*)>;

  /// A body on a Free joint to the world (6 dof, quaternion). Returns its index.
  int AddFreeBody(const std::string& name, const RigidBodySpec& mass, bool ports = true);
  /// A body on a Pin joint to `parent` (a body index): it turns about the z
  /// axis of F, located in the parent by X_PF, which coincides with M, located
  /// in the body by X_BM. E.g. a rotor: X_PF = translation to the hub.
  int AddPinBody(const std::string& name, const RigidBodySpec& mass, int parent,
                 const Eigen::Isometry3d& X_PF,
                 const Eigen::Isometry3d& X_BM = Eigen::Isometry3d::Identity(),
                 bool ports = false);
  /// Uniform gravity in W, m/s^2; zero means none. Default (0, 0, -9.81).
  void set_gravity(const Eigen::Vector3d& gravity_W);
  /// Keeps `body`'s output ports but drops its force/torque inputs (see BodyDescription).
  void RemoveLoadInputs(int body);
  void AddSimbodyHook(SimbodyHook hook);

  int num_bodies() const { return static_cast<int>(bodies_.size()); }
  const BodyDescription& body(int index) const;
  const std::vector<BodyDescription>& bodies() const { return bodies_; }
  const Eigen::Vector3d& gravity() const { return gravity_; }
  const std::vector<SimbodyHook>& hooks() const { return hooks_; }
  /// The index of the body called `name`; throws listing the bodies.
  int GetBodyIndex(std::string_view name) const;

 private:
  void CheckNewBody(const std::string& name, const RigidBodySpec& mass) const;
  std::vector<BodyDescription> bodies_;
  Eigen::Vector3d gravity_{0.0, 0.0, -9.81};
  std::vector<SimbodyHook> hooks_;
};

}  // namespace spinner::physics
