#pragma once
/// @file
/// RunSimbodyNative: integrates a MultibodySpec as a plain Simbody system with
/// Simbody's own integrators — the peers of the integrator accuracy study
/// (spinner-integrators). No Spinner framework is involved: the same Simbody model that a
/// SimbodyPlant builds, with no applied loads (torque-free unless the spec
/// has gravity or hook-added force elements), stepped by SimTK::TimeStepper.
///
/// @code
///   integrator.setAccuracy(accuracy); integrator.setFinalTime(duration)
///   TimeStepper(system, integrator).initialize(state(x0)); stepTo(duration)
/// @endcode
/// Everything else is Simbody's default, in particular its projection: after
/// each step Simbody projects q and u (renormalizing quaternions) whenever
/// the constraint error exceeds the constraint tolerance, which defaults to
/// the accuracy. The wall time covers initialize + stepTo (not model building).

#include <string>
#include <string_view>

#include <Eigen/Core>

#include "spinner/physics/simbody_plant.h"

namespace spinner::physics {

enum class SimbodyIntegratorKind {
  kRungeKuttaMerson,    ///< "simbody-rk-merson": RK 4(5) Merson, error controlled
  kRungeKuttaFeldberg,  ///< "simbody-rk-feldberg": RK 4(5) Fehlberg
  kCPodesBdf,           ///< "simbody-cpodes-bdf": Simbody's CPodes, BDF with Newton
};

/// The names above; Parse throws std::invalid_argument listing them.
std::string_view SimbodyIntegratorName(SimbodyIntegratorKind kind);
SimbodyIntegratorKind ParseSimbodyIntegrator(std::string_view name);

struct NativeRunOptions {
  SimbodyIntegratorKind integrator = SimbodyIntegratorKind::kRungeKuttaMerson;
  double accuracy = 1e-6;    ///< Simbody's relative accuracy
  double duration_s = 10.0;
  /// Initial [q; u] in SimbodyPlant's state layout (e.g. a plant context's
  /// continuous state vector); empty = the model's default state.
  Eigen::VectorXd x0;
};

struct NativeRunResult {
  Eigen::VectorXd q, u;                ///< at duration_s
  double time_s = 0.0;                 ///< reached (== duration_s)
  long long steps = 0;                 ///< steps taken
  long long steps_attempted = 0;
  long long realizations = 0;          ///< realize(Acceleration) calls: Simbody's rhs evaluations
  long long error_test_failures = 0;
  long long projections = 0;           ///< q and u projections
  double wall_s = 0.0;
};

/// Throws std::invalid_argument if accuracy or duration is not positive and
/// finite or x0 has the wrong size, naming the value.
NativeRunResult RunSimbodyNative(const MultibodySpec& spec, const NativeRunOptions& options);

}  // namespace spinner::physics
