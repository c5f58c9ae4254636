#pragma once
/// @file
/// Integrator settings and construction by name (for configuration files and
/// the accuracy study).
///
/// | name            | method                                              | order  |
/// | --------------- | --------------------------------------------------- | ------ |
/// | `euler`         | explicit Euler, fixed step                          | 1      |
/// | `rk4`           | classical Runge-Kutta, fixed step                   | 4      |
/// | `cvode-bdf`     | CVODE BDF, dense Newton (stiff)                     | 1..5   |
/// | `cvode-adams`   | CVODE Adams-Moulton, fixed-point iteration          | 1..12  |
/// | `arkode-erk`    | ARKODE ERKStep default (Zonneveld 5(3)4 in 6.4)     | 4(3)   |
/// | `arkode-dp`     | ERKStep Dormand-Prince 5(4) (ARKODE_DORMAND_PRINCE_7_4_5) | 5(4) |
/// | `arkode-bs`     | ERKStep Bogacki-Shampine 3(2) (ARKODE_BOGACKI_SHAMPINE_4_2_3) | 3(2) |
/// | `arkode-verner` | ERKStep Verner 6(5), 8 stages (ARKODE_VERNER_8_5_6) | 6(5)   |
/// | `arkode-fehlberg45` | ERKStep Fehlberg 5(4), 6 stages (ARKODE_FEHLBERG_6_4_5) | 5(4) |
/// | `arkode-fehlberg78` | ERKStep Fehlberg 8(7), 13 stages (ARKODE_FEHLBERG_13_7_8) | 8(7) |
/// | `arkode-dirk`   | ARKStep implicit ESDIRK 4(3), 6 stages, L-stable (ARKODE_ARK436L2SA_DIRK_6_3_4), dense Newton (stiff) | 4(3) |
///
/// SUNDIALS 6.4 has no Verner 8(7) table: its only Verner table is the
/// 8-stage 6(5) pair, and its 8th-order pair is Fehlberg's 13-stage 8(7).

#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "spinner/diagrams/simulator/integrator.h"
#include "spinner/systems/framework/context.h"

namespace spinner::systems {

/// Error control of the variable-step (SUNDIALS) integrators. The local error
/// of each state component i is kept below rtol * |x_i| + atol_i.
struct VariableStepSettings {
  double rtol = 1e-6;
  /// Absolute tolerance for every state component...
  double atol = 1e-6;
  /// ...unless this is non-empty: one absolute tolerance per continuous state
  /// (size = the context's number of continuous states), e.g. from
  /// AbsoluteTolerances().
  Eigen::VectorXd atol_per_state;
  /// Largest step the method may take (s).
  double max_step = std::numeric_limits<double>::infinity();
  /// First step (s) after Initialize; 0 lets SUNDIALS estimate it. After a
  /// Reinitialize the integrator starts from this, or if it is 0 from the
  /// last accepted step size (ARKODE) or SUNDIALS' estimate (CVODE).
  double initial_step = 0.0;
  /// SUNDIALS' mxstep: internal steps allowed in one solver call. Spinner calls
  /// the solvers in one-step mode, so this only guards against a solver that
  /// keeps rejecting steps; kept for parity with SUNDIALS' configuration.
  int max_steps_per_call = 500;
  /// cvode-bdf only: project inside CVODE's corrector (CVodeSetProjFn), so the
  /// history stays on the manifold, instead of projecting each accepted step's
  /// output (the default, as for every other method). Off by default because
  /// it measured less accurate: on the spinning rigid body of the accuracy
  /// study at rtol 1e-8 over 10 s the error was 5.3e-5 with it and 1.4e-6
  /// with output projection; the cause is not known.
  bool cvode_projection_function = false;
};

/// Throws std::invalid_argument, naming the field and `who`, unless rtol > 0,
/// atol >= 0, every atol_per_state >= 0, max_step > 0, initial_step >= 0 and
/// max_steps_per_call > 0 (all finite except max_step, which may be +inf).
void ValidateVariableStepSettings(const VariableStepSettings& settings, const std::string& who);

/// Per-state absolute tolerances for `context` (a root or leaf context): each
/// leaf's q components get `atol_q`, its v components `atol_v` and its z
/// components `atol_z`, at the leaf's offset in `context`'s state vector.
/// Throws std::invalid_argument unless all three are finite and >= 0.
Eigen::VectorXd AbsoluteTolerances(const Context& context, double atol_q, double atol_v,
                                   double atol_z);

/// Everything MakeIntegrator needs.
struct IntegratorConfig {
  double step = 1e-3;              ///< fixed-step methods ("euler", "rk4"), s
  VariableStepSettings variable;   ///< SUNDIALS methods
};

/// All names MakeIntegrator accepts, in the order of the table above.
const std::vector<std::string>& IntegratorNames();

/// Makes the integrator called `name` (see the table above). Throws
/// std::invalid_argument listing the valid names if there is none; settings
/// are validated as by the integrators' constructors.
std::unique_ptr<Integrator> MakeIntegrator(const std::string& name,
                                           const IntegratorConfig& config = IntegratorConfig());

}  // namespace spinner::systems
