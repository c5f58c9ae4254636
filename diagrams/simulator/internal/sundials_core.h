#pragma once
/// @file
/// SundialsIntegrator's internals, shared by sundials_integrator.cc, cvode_integrator.cc and
/// arkode_integrator.cc. Includes SUNDIALS headers: not installed, not for other code.
///
/// SUNDIALS calls C callbacks; a C++ exception must not cross them. Each callback runs its
/// work through GuardCallback, which stores the exception and returns -1 (unrecoverable); the
/// integrator rethrows it once the solver has returned.

#include <cstdint>
#include <exception>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>
#include <sundials/sundials_nonlinearsolver.h>

#include "spinner/diagrams/simulator/sundials_integrator.h"

namespace spinner::systems {
namespace internal {

inline Eigen::Map<Eigen::VectorXd> View(N_Vector v) {
  return Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(v), N_VGetLength(v));
}

template <class Work>
int GuardCallback(std::exception_ptr* pending, Work&& work) noexcept {
  try {
    work();
    return 0;
  } catch (...) {
    *pending = std::current_exception();
    return -1;
  }
}

}  // namespace internal

/// The functions with one signature in CVODE, ERKStep and ARKStep, for one of them.
struct SundialsIntegrator::Api {
  using RhsFn = int (*)(realtype t, N_Vector y, N_Vector ydot, void* user_data);
  using RootFn = int (*)(realtype t, N_Vector y, realtype* g, void* user_data);
  using ErrHandlerFn = void (*)(int code, const char* module, const char* function, char* msg,
                                void* data);

  const char* prefix;     ///< of the function names in messages: "CVode", "ERKStep", ...
  const char* step_name;  ///< the stepping function: "CVode", "ERKStepEvolve", ...
  const char* restart_name;      ///< without the prefix: "ReInit", "Reset"
  bool restart_zeroes_counters;  ///< CVodeReInit zeroes the counters; the Resets keep them
  int one_step;                  ///< CV_ONE_STEP / ARK_ONE_STEP
  int tstop_return;              ///< CV_TSTOP_RETURN / ARK_TSTOP_RETURN
  int root_return;               ///< CV_ROOT_RETURN / ARK_ROOT_RETURN
  char* (*get_return_flag_name)(long int flag);
  int (*set_err_handler_fn)(void* mem, ErrHandlerFn handler, void* data);
  /// nullptr if creating the solver initialized it.
  int (*init)(void* mem, RhsFn f, realtype t0, N_Vector y0);
  int (*set_user_data)(void* mem, void* data);
  int (*ss_tolerances)(void* mem, realtype rtol, realtype atol);
  int (*sv_tolerances)(void* mem, realtype rtol, N_Vector atol);
  int (*set_max_num_steps)(void* mem, long int steps);
  int (*set_max_step)(void* mem, realtype h);
  int (*set_init_step)(void* mem, realtype h);
  int (*root_init)(void* mem, int n, RootFn g);
  int (*set_root_direction)(void* mem, int* direction);
  int (*set_no_inactive_root_warn)(void* mem);
  int (*set_stop_time)(void* mem, realtype t);
  int (*step)(void* mem, realtype tout, N_Vector yout, realtype* tret, int task);
  int (*restart)(void* mem, realtype t, N_Vector y);
  int (*get_root_info)(void* mem, int* found);
  int (*get_last_step)(void* mem, realtype* h);
  int (*get_current_step)(void* mem, realtype* h);
  void (*free)(void** mem);
};

/// The SUNDIALS objects and the state of the stepping.
struct SundialsIntegrator::Core {
  explicit Core(SundialsIntegrator* o) : owner(o) {}
  ~Core() { Free(); }
  Core(const Core&) = delete;
  Core& operator=(const Core&) = delete;

  /// Destroys every SUNDIALS object (safe to call twice).
  void Free();
  /// Throws std::runtime_error naming the integrator, api->prefix + call, the flag's name
  /// and the solver's message, if flag < 0.
  void Check(int flag, const char* call) const;
  std::string FlagName(int flag) const;
  /// A serial N_Vector of n entries; throws if out of memory.
  N_Vector NewVector();
  /// Adds the solver's counts since the last call to the integrator's statistics.
  void UpdateStatistics();
  /// Restarts the solver from the context's time and state.
  void Restart();
  /// Puts the last accepted (t, x) back and throws (the system's exception, or the flag's).
  [[noreturn]] void Fail(int flag, double t);
  /// Projects the context's state; asks for a restart if the solver's own solution drifted.
  void ProjectOutput();

  // The integrator's members the solver-specific code needs.
  Context& context() { return owner->context(); }
  const System& system() const { return owner->system(); }
  const VariableStepSettings& settings() const { return owner->settings_; }
  bool ApplyProjection() { return owner->ApplyProjection(); }

  // Callbacks; `data` is the Core.
  static int Rhs(realtype t, N_Vector y, N_Vector ydot, void* data);
  static int Roots(realtype t, N_Vector y, realtype* g, void* data);
  static void OnError(int code, const char* module, const char* function, char* msg, void* data);

  SundialsIntegrator* owner;
  const Api* api = nullptr;
  SUNContext sunctx = nullptr;
  void* mem = nullptr;
  N_Vector y = nullptr;     ///< the state, as the solver sees it
  N_Vector atol = nullptr;  ///< per-state absolute tolerances, if any
  N_Vector local_error = nullptr;   ///< workspace a RestartStep may use
  N_Vector error_weight = nullptr;  ///< workspace a RestartStep may use
  SUNMatrix jac = nullptr;
  SUNLinearSolver ls = nullptr;
  SUNNonlinearSolver nls = nullptr;
  int n = 0;
  bool project_output = false;  ///< project the state written to the context
  bool needs_restart = false;
  std::uint64_t written_epoch = 0;
  double last_t = 0.0;
  Eigen::VectorXd last_x;  ///< the last accepted state, restored on failure
  SolverCounters last;     ///< the solver's counters, as last read
  double last_h = 0.0;     ///< the last accepted step
  double restart_h = 0.0;  ///< the step the solver was taking (for a restart's first step)
  long long projection_restarts = 0;
  std::vector<int> root_direction;  ///< per witness: +1 rising, -1 falling, 0 both
  std::vector<int> root_info;
  std::exception_ptr pending;  ///< thrown by the system inside a callback
  std::string message;         ///< the solver's last error message
};

}  // namespace spinner::systems
