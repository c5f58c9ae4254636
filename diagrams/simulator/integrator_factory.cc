#include "spinner/diagrams/simulator/integrator_factory.h"

#include <cmath>
#include <stdexcept>

#include "spinner/diagrams/simulator/arkode_integrator.h"
#include "spinner/diagrams/simulator/cvode_integrator.h"
#include "spinner/diagrams/simulator/explicit_euler_integrator.h"
#include "spinner/diagrams/simulator/runge_kutta4_integrator.h"

namespace spinner::systems {

void ValidateVariableStepSettings(const VariableStepSettings& s, const std::string& who) {
  auto require = [&who](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument("Integrator '" + who + "': " + what);
  };
  require(std::isfinite(s.rtol) && s.rtol > 0.0, "rtol must be positive and finite, got " +
                                                     std::to_string(s.rtol));
  require(std::isfinite(s.atol) && s.atol >= 0.0, "atol must be >= 0 and finite, got " +
                                                      std::to_string(s.atol));
  for (int i = 0; i < s.atol_per_state.size(); ++i) {
    require(std::isfinite(s.atol_per_state[i]) && s.atol_per_state[i] >= 0.0,
            "atol_per_state[" + std::to_string(i) + "] must be >= 0 and finite, got " +
                std::to_string(s.atol_per_state[i]));
  }
  require(!std::isnan(s.max_step) && s.max_step > 0.0,
          "max_step must be positive (or +inf), got " + std::to_string(s.max_step));
  require(std::isfinite(s.initial_step) && s.initial_step >= 0.0,
          "initial_step must be >= 0 (0: automatic) and finite, got " +
              std::to_string(s.initial_step));
  require(s.max_steps_per_call > 0,
          "max_steps_per_call must be positive, got " + std::to_string(s.max_steps_per_call));
}

Eigen::VectorXd AbsoluteTolerances(const Context& context, double atol_q, double atol_v,
                                   double atol_z) {
  for (double a : {atol_q, atol_v, atol_z}) {
    if (!(std::isfinite(a) && a >= 0.0)) {
      throw std::invalid_argument("AbsoluteTolerances: tolerances must be >= 0 and finite, got (" +
                                  std::to_string(atol_q) + ", " + std::to_string(atol_v) + ", " +
                                  std::to_string(atol_z) + ")");
    }
  }
  Eigen::VectorXd atol(context.num_continuous_states());
  for (const Context* leaf : context.continuous_leaves()) {
    const ContinuousState& x = leaf->get_continuous_state();
    const int offset = leaf->continuous_offset_in(context);
    atol.segment(offset, x.num_q()).setConstant(atol_q);
    atol.segment(offset + x.num_q(), x.num_v()).setConstant(atol_v);
    atol.segment(offset + x.num_q() + x.num_v(), x.num_z()).setConstant(atol_z);
  }
  return atol;
}

const std::vector<std::string>& IntegratorNames() {
  static const std::vector<std::string> names = {
      "euler",     "rk4",       "cvode-bdf",     "cvode-adams",       "arkode-erk",
      "arkode-dp", "arkode-bs", "arkode-fehlberg45", "arkode-verner", "arkode-fehlberg78",
      "arkode-dirk"};
  return names;
}

std::unique_ptr<Integrator> MakeIntegrator(const std::string& name, const IntegratorConfig& config) {
  const VariableStepSettings& v = config.variable;
  if (name == "euler") return std::make_unique<ExplicitEulerIntegrator>(config.step);
  if (name == "rk4") return std::make_unique<RungeKutta4Integrator>(config.step);
  if (name == "cvode-bdf") return std::make_unique<CvodeIntegrator>(CvodeMethod::kBdf, v);
  if (name == "cvode-adams") return std::make_unique<CvodeIntegrator>(CvodeMethod::kAdams, v);
  if (name == "arkode-erk") return std::make_unique<ArkodeIntegrator>(ArkodeMethod::kErk, v);
  if (name == "arkode-dp") return std::make_unique<ArkodeIntegrator>(ArkodeMethod::kDormandPrince, v);
  if (name == "arkode-bs") {
    return std::make_unique<ArkodeIntegrator>(ArkodeMethod::kBogackiShampine, v);
  }
  if (name == "arkode-verner") return std::make_unique<ArkodeIntegrator>(ArkodeMethod::kVerner, v);
  if (name == "arkode-fehlberg45") {
    return std::make_unique<ArkodeIntegrator>(ArkodeMethod::kFehlberg45, v);
  }
  if (name == "arkode-fehlberg78") {
    return std::make_unique<ArkodeIntegrator>(ArkodeMethod::kFehlberg78, v);
  }
  if (name == "arkode-dirk") return std::make_unique<ArkodeIntegrator>(ArkodeMethod::kDirk, v);
  std::string valid;
  for (const std::string& n : IntegratorNames()) valid += (valid.empty() ? "" : ", ") + n;
  throw std::invalid_argument("MakeIntegrator: unknown integrator '" + name + "'; valid names: " +
                              valid);
}

}  // namespace spinner::systems
