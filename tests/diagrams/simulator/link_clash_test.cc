// SUNDIALS 6 (Spinner's CVODE integrator) and Simbody's bundled SUNDIALS 2.x
// (inside libSimTKmath) work in one process. Linked naively, either CVODE
// returns wrong numbers (exp(-1) = 1) or Simbody's CPodes aborts; see
// cmake/SpinnerDependencies.cmake (spinner_deps_sundials_simbody) and
// docs/design.md, "Dependencies". Both are exercised here, in one binary.
#include <cmath>

#include <Simbody.h>
#include <gtest/gtest.h>

#include "spinner/diagrams/simulator/cvode_integrator.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {
namespace {

// dy/dt = -y, y(0) = 1.
class Decay final : public LeafSystem {
 public:
  Decay() { DeclareContinuousState(Eigen::VectorXd::Ones(1), 0, 0, 1); }

 private:
  void DoCalcTimeDerivatives(const Context& c, ContinuousState* d) const override {
    (*d)[0] = -c.get_continuous_state()[0];
  }
};

double CvodeDecayAtOne(CvodeMethod method) {
  Decay decay;
  Simulator simulator(decay);
  VariableStepSettings settings;
  settings.rtol = 1e-10;
  settings.atol = 1e-10;
  simulator.set_integrator(std::make_unique<CvodeIntegrator>(method, settings));
  simulator.AdvanceTo(1.0);
  EXPECT_EQ(simulator.get_context().get_time(), 1.0);
  EXPECT_GT(simulator.get_integrator().statistics().rhs_evals, 10);
  return simulator.get_context().get_continuous_state()[0];
}

TEST(LinkClashTest, CvodeBdfDecay) {
  EXPECT_NEAR(CvodeDecayAtOne(CvodeMethod::kBdf), std::exp(-1.0), 1e-8);
}

TEST(LinkClashTest, CvodeAdamsDecay) {
  EXPECT_NEAR(CvodeDecayAtOne(CvodeMethod::kAdams), std::exp(-1.0), 1e-8);
}

// A body on a slider held by a linear spring: x'' = -(k/m) x, so
// x(t) = x0 cos(w t) with w = sqrt(k/m), and the energy is conserved.
TEST(LinkClashTest, SimbodyCPodesOscillator) {
  const double mass = 2.0, stiffness = 8.0, x0 = 0.3;
  const double w = std::sqrt(stiffness / mass);
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter(system);
  SimTK::GeneralForceSubsystem forces(system);
  SimTK::Body::Rigid body(SimTK::MassProperties(mass, SimTK::Vec3(0), SimTK::UnitInertia(1)));
  SimTK::MobilizedBody::Slider slider(matter.Ground(), SimTK::Transform(), body, SimTK::Transform());
  SimTK::Force::MobilityLinearSpring spring(forces, slider, 0, stiffness, 0.0);
  SimTK::State state = system.realizeTopology();
  slider.setQ(state, x0);
  system.realize(state, SimTK::Stage::Dynamics);
  const double energy0 = system.calcEnergy(state);
  EXPECT_NEAR(energy0, 0.5 * stiffness * x0 * x0, 1e-14);

  SimTK::CPodesIntegrator integrator(system, SimTK::CPodes::BDF);
  integrator.setAccuracy(1e-10);
  SimTK::TimeStepper stepper(system, integrator);
  stepper.initialize(state);
  const double t_final = 3.0;
  stepper.stepTo(t_final);
  const SimTK::State& s = integrator.getState();
  EXPECT_DOUBLE_EQ(s.getTime(), t_final);
  EXPECT_NEAR(slider.getQ(s), x0 * std::cos(w * t_final), 1e-5);
  EXPECT_NEAR(slider.getU(s), -x0 * w * std::sin(w * t_final), 1e-5);
  system.realize(s, SimTK::Stage::Dynamics);
  EXPECT_NEAR(system.calcEnergy(s), energy0, 1e-6 * energy0);
  EXPECT_GT(integrator.getNumStepsTaken(), 10);
}

}  // namespace
}  // namespace spinner::systems
