// BuildSimbodyModel: a MultibodySpec as a Simbody MultibodySystem (see simbody_plant_internal.h).
#include <memory>

#include "spinner/physics/simbody_plant_internal.h"

namespace spinner::physics {

namespace {

SimTK::Transform ToTransform(const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond q(X.linear());
  const Eigen::Vector3d p = X.translation();
  return SimTK::Transform(SimTK::Rotation(SimTK::Quaternion(q.w(), q.x(), q.y(), q.z())),
                          SimTK::Vec3(p[0], p[1], p[2]));
}

// Inertia about Bo from the inertia about Bcm (parallel-axis theorem).
SimTK::Inertia InertiaAboutOrigin(const RigidBodySpec& mass) {
  const Eigen::Vector3d& c = mass.com_m;
  const Eigen::Matrix3d I =
      mass.inertia_kg_m2 +
      mass.mass_kg * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
  return SimTK::Inertia(SimTK::Vec3(I(0, 0), I(1, 1), I(2, 2)),
                        SimTK::Vec3(0.5 * (I(0, 1) + I(1, 0)), 0.5 * (I(0, 2) + I(2, 0)),
                                    0.5 * (I(1, 2) + I(2, 1))));
}

}  // namespace

// --- The Simbody model -------------------------------------------------------

namespace internal {

std::unique_ptr<SimbodyModel> BuildSimbodyModel(const MultibodySpec& spec) {
  auto m = std::make_unique<SimbodyModel>();
  if (spec.gravity().squaredNorm() > 0.0) {
    SimTK::Force::Gravity(m->forces, m->matter, ToVec3(spec.gravity()));
  }
  for (const BodyDescription& b : spec.bodies()) {
    const SimTK::Body::Rigid info(
        SimTK::MassProperties(b.mass.mass_kg, ToVec3(b.mass.com_m), InertiaAboutOrigin(b.mass)));
    if (b.joint == JointType::kFree) {
      m->bodies.push_back(SimTK::MobilizedBody::Free(m->matter.Ground(), SimTK::Transform(), info,
                                                     SimTK::Transform()));
    } else {
      SimTK::MobilizedBody parent = m->matter.Ground();
      if (b.parent >= 0) parent = m->bodies[static_cast<size_t>(b.parent)];
      m->bodies.push_back(
          SimTK::MobilizedBody::Pin(parent, ToTransform(b.X_PF), info, ToTransform(b.X_BM)));
    }
  }
  for (const auto& hook : spec.hooks()) hook(m.get());
  if (m->matter.getNumBodies() != spec.num_bodies() + 1) {
    throw std::invalid_argument(
        "MultibodySpec: a Simbody hook added bodies; add them with AddFreeBody/AddPinBody");
  }
  m->system.realizeTopology();
  m->default_state = m->system.getDefaultState();
  m->system.realizeModel(m->default_state);
  return m;
}

}  // namespace internal

}  // namespace spinner::physics
