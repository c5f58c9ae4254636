#pragma once
/// @file
/// The Simbody side of SimbodyPlant (internal to physics/): include this only
/// from physics/*.cc — it includes Simbody.h, which is slow and memory-hungry
/// to compile.
///
/// Debian's libsimbody is built without NDEBUG, and some Simbody classes
/// (StateImpl) have debug-only members: a TU that includes this header must
/// be compiled without NDEBUG too (list it with spinner_sources_include_simbody
/// in CMake), or Simbody crashes in realizeTopology; this header refuses to
/// compile under NDEBUG so the mistake cannot pass silently.
///
/// A hook given to MultibodySpec::AddSimbodyHook receives the model after the
/// bodies are added, e.g.:
/// @code
///   spec.AddSimbodyHook([](internal::SimbodyModel* m) {
///     SimTK::Force::MobilityLinearDamper(m->forces, m->bodies[rotor],
///                                        SimTK::MobilizerUIndex(0), c);
///   });
/// @endcode

#include <cstdint>
#include <memory>
#include <vector>

#ifdef NDEBUG
#error "Simbody.h must be compiled without NDEBUG: list this file with spinner_sources_include_simbody()"
#endif
#include <Simbody.h>

#include "spinner/physics/simbody_plant.h"

namespace spinner::physics::internal {

struct SimbodyModel {
  SimbodyModel() : matter(system), forces(system), applied(forces, matter) {}
  SimbodyModel(const SimbodyModel&) = delete;
  SimbodyModel& operator=(const SimbodyModel&) = delete;

  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter;
  SimTK::GeneralForceSubsystem forces;
  /// Carries the applied loads; its values live in each State.
  SimTK::Force::DiscreteForces applied;
  /// Index i is the spec's body i.
  std::vector<SimTK::MobilizedBody> bodies;
  /// Realized through Model (after BuildSimbodyModel).
  SimTK::State default_state;
};

/// Builds bodies, joints and gravity from `spec`, runs its hooks, realizes
/// the topology and the model. Throws std::invalid_argument if a hook adds
/// bodies.
std::unique_ptr<SimbodyModel> BuildSimbodyModel(const MultibodySpec& spec);

/// One context's Simbody state and the buffers of an evaluation.
struct SimbodyWorkspace {
  SimTK::State state;
  std::uint64_t epoch = 0;  ///< the context's cache epoch this was realized at
  int level = 0;            ///< 0 stale, 1 through Velocity, 2 through Acceleration with loads
  bool in_loads = false;    ///< inside DoCalcAppliedLoads (re-entrancy check)
  MultibodyKinematics kinematics;
  AppliedLoads loads;
  SimTK::Vector_<SimTK::SpatialVec> body_forces;  ///< by MobilizedBodyIndex, in W at Bo
  SimTK::Vector mobility_forces;
};

inline SimTK::Vec3 ToVec3(const Eigen::Vector3d& v) { return SimTK::Vec3(v[0], v[1], v[2]); }
inline Eigen::Vector3d ToEigen(const SimTK::Vec3& v) { return Eigen::Vector3d(v[0], v[1], v[2]); }

}  // namespace spinner::physics::internal
