#include "spinner/physics/simbody_native_run.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

#include "spinner/physics/simbody_plant_internal.h"

namespace spinner::physics {

namespace {

struct Named {
  SimbodyIntegratorKind kind;
  std::string_view name;
};
constexpr Named kNames[] = {
    {SimbodyIntegratorKind::kRungeKuttaMerson, "simbody-rk-merson"},
    {SimbodyIntegratorKind::kRungeKuttaFeldberg, "simbody-rk-feldberg"},
    {SimbodyIntegratorKind::kCPodesBdf, "simbody-cpodes-bdf"},
};

std::string Fmt(double value) {
  std::ostringstream out;
  out.precision(12);
  out << value;
  return out.str();
}

std::unique_ptr<SimTK::Integrator> MakeIntegrator(SimbodyIntegratorKind kind,
                                                  const SimTK::System& system) {
  switch (kind) {
    case SimbodyIntegratorKind::kRungeKuttaMerson:
      return std::make_unique<SimTK::RungeKuttaMersonIntegrator>(system);
    case SimbodyIntegratorKind::kRungeKuttaFeldberg:
      return std::make_unique<SimTK::RungeKuttaFeldbergIntegrator>(system);
    case SimbodyIntegratorKind::kCPodesBdf:
      return std::make_unique<SimTK::CPodesIntegrator>(system, SimTK::CPodes::BDF,
                                                       SimTK::CPodes::Newton);
  }
  throw std::invalid_argument("RunSimbodyNative: unknown integrator kind");
}

}  // namespace

std::string_view SimbodyIntegratorName(SimbodyIntegratorKind kind) {
  for (const Named& n : kNames) {
    if (n.kind == kind) return n.name;
  }
  return "unknown";
}

SimbodyIntegratorKind ParseSimbodyIntegrator(std::string_view name) {
  std::string known;
  for (const Named& n : kNames) {
    if (n.name == name) return n.kind;
    known += (known.empty() ? "" : ", ") + std::string(n.name);
  }
  throw std::invalid_argument("unknown Simbody integrator '" + std::string(name) +
                              "' (known: " + known + ")");
}

NativeRunResult RunSimbodyNative(const MultibodySpec& spec, const NativeRunOptions& options) {
  if (!(std::isfinite(options.accuracy) && options.accuracy > 0.0)) {
    throw std::invalid_argument("RunSimbodyNative: accuracy must be positive and finite, got " +
                                Fmt(options.accuracy));
  }
  if (!(std::isfinite(options.duration_s) && options.duration_s > 0.0)) {
    throw std::invalid_argument("RunSimbodyNative: duration_s must be positive and finite, got " +
                                Fmt(options.duration_s));
  }
  if (spec.num_bodies() == 0) {
    throw std::invalid_argument("RunSimbodyNative: the spec has no bodies");
  }
  const std::unique_ptr<internal::SimbodyModel> model = internal::BuildSimbodyModel(spec);
  SimTK::State state = model->default_state;
  const int nq = state.getNQ(), nu = state.getNU();
  if (options.x0.size() != 0) {
    if (options.x0.size() != nq + nu || !options.x0.allFinite()) {
      throw std::invalid_argument("RunSimbodyNative: x0 must be " + std::to_string(nq + nu) +
                                  " finite values [q; u], got " +
                                  std::to_string(options.x0.size()));
    }
    for (int i = 0; i < nq; ++i) state.updQ()[i] = options.x0[i];
    for (int i = 0; i < nu; ++i) state.updU()[i] = options.x0[nq + i];
  }
  state.setTime(0.0);

  const std::unique_ptr<SimTK::Integrator> integrator =
      MakeIntegrator(options.integrator, model->system);
  integrator->setAccuracy(options.accuracy);
  integrator->setFinalTime(options.duration_s);
  // Return to the loop below only at the end (CPodes otherwise prints an
  // "mxstep steps taken" error every 500 steps).
  integrator->setInternalStepLimit(std::numeric_limits<int>::max());

  const auto start = std::chrono::steady_clock::now();
  SimTK::TimeStepper stepper(model->system, *integrator);
  stepper.initialize(state);
  while (integrator->getTime() < options.duration_s && !integrator->isSimulationOver()) {
    stepper.stepTo(options.duration_s);
  }
  const auto stop = std::chrono::steady_clock::now();

  const SimTK::State& final_state = integrator->getState();
  NativeRunResult r;
  r.q.resize(nq);
  r.u.resize(nu);
  for (int i = 0; i < nq; ++i) r.q[i] = final_state.getQ()[i];
  for (int i = 0; i < nu; ++i) r.u[i] = final_state.getU()[i];
  r.time_s = final_state.getTime();
  r.steps = integrator->getNumStepsTaken();
  r.steps_attempted = integrator->getNumStepsAttempted();
  r.realizations = integrator->getNumRealizations();
  r.error_test_failures = integrator->getNumErrorTestFailures();
  r.projections = integrator->getNumProjections();
  r.wall_s = std::chrono::duration<double>(stop - start).count();
  return r;
}

}  // namespace spinner::physics
