// The flight stack flying a plant that is not its model: a plant 10 % heavier than the
// controllers believe (spinner.airframe.mass_kg against controller.model.mass_kg, through the
// flight configuration's keys). The full stack (NMPC + INDI + disturbance observer) still
// hovers, and the observer measures the missing thrust.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "examples/support/flight_config.h"
#include "spinner/diagrams/diagram.h"
#include "spinner/diagrams/simulator/integrator_factory.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/diagrams/spinner/flight_stack.h"
#include "spinner/diagrams/spinner/simulated_vehicle.h"
#include "spinner/physics/spinner_params.h"
#include "spinner/physics/spinner_plant.h"
#include "spinner/study/config.h"
#include "spinner/systems/planning/hover_trajectory.h"
#include "spinner/systems/primitives/constant.h"

namespace spinner::diagrams {
namespace {

constexpr double kModelMassKg = 1.15;   // the paper's, what the controllers believe
constexpr double kPlantMassKg = 1.265;  // 10 % more
const Eigen::Vector3d kHover(0.0, 0.0, 1.0);

struct Hover {
  double max_error_m = 0;              ///< over the evaluation window
  Eigen::Vector3d disturbance_m_s2 = Eigen::Vector3d::Zero();  ///< the observer's mean there
  double failures = 0;
};

// A hover at kHover from the plant's own trimmed spinning hover, on the true state (no
// sensor noise), evaluated over [t_eval_s, t_end_s].
Hover Fly(double plant_mass_kg, bool use_observer, double t_eval_s, double t_end_s) {
  study::Config config = study::Config::FromDefaults(std::string(physics::DefaultSpinnerYaml()) +
                                                     std::string(examples::FlightConfigYaml()));
  config.Set("spinner.airframe.mass_kg", std::to_string(plant_mass_kg));
  config.Set("controller.model.mass_kg", std::to_string(kModelMassKg));
  config.Set("controller.disturbance_observer.enabled", use_observer ? "true" : "false");
  // No timing in tests: a loaded machine must not turn a slow solve into a fallback.
  config.Set("controller.nmpc.max_solve_time_s", "1.0");
  const physics::SpinnerParams plant_params = physics::LoadSpinnerParams(config.Sub("spinner"));
  const FlightStackParams params = examples::LoadFlightStackParams(config, plant_params);
  EXPECT_EQ(params.model.mass_kg, kModelMassKg);
  EXPECT_EQ(plant_params.mass_kg, plant_mass_kg);

  systems::DiagramBuilder builder;
  auto* plant = builder.AddNamedSystem<physics::SpinnerPlant>("plant", plant_params);
  auto* air = builder.AddNamedSystem<systems::Constant>("still_air", Eigen::Vector3d::Zero());
  builder.Connect(air->get_output_port(0), plant->get_wind_input_port());
  const auto hover = std::make_shared<systems::planning::HoverTrajectory>(kHover);
  const FlightStack stack = AddFlightStack(&builder, hover, params);
  ConnectFlightStackToPlant(&builder, *plant, stack);
  auto diagram = builder.Build();
  systems::Simulator sim(*diagram);
  SetTrimmedSpinningHover(*plant, &diagram->GetMutableSubsystemContext(*plant, &sim.get_mutable_context()),
                          kHover);
  systems::IntegratorConfig integrator;
  integrator.step = 1e-3;
  sim.set_integrator(systems::MakeIntegrator("rk4", integrator));
  sim.Initialize();
  Hover h;
  int n = 0;
  for (double t = 0.01; t <= t_end_s + 1e-9; t += 0.01) {
    sim.AdvanceTo(t);
    if (t < t_eval_s) continue;
    const auto& pc = diagram->GetSubsystemContext(*plant, sim.get_context());
    h.max_error_m = std::max(h.max_error_m, (plant->GetSpinnerState(pc).p_W - kHover).norm());
    if (stack.disturbance != nullptr) {
      h.disturbance_m_s2 += stack.disturbance->get_disturbance_output_port().Eval(
          diagram->GetSubsystemContext(*stack.disturbance, sim.get_context()));
    }
    ++n;
  }
  h.disturbance_m_s2 /= std::max(n, 1);
  h.failures = stack.nmpc->get_stats_output_port().Eval(
      diagram->GetSubsystemContext(*stack.nmpc, sim.get_context()))[systems::NmpcStats::kFailures];
  return h;
}

TEST(ModelMismatchTest, TheStackHoversAHeavierPlantAndTheObserverMeasuresTheMissingThrust) {
  const double g = physics::DefaultSpinnerParams().gravity_m_s2;
  const Hover exact = Fly(kModelMassKg, true, 3.0, 6.0);
  const Hover heavy = Fly(kPlantMassKg, true, 3.0, 6.0);
  const Hover blind = Fly(kPlantMassKg, false, 3.0, 6.0);
  std::printf("max error after 3 s: exact model %.6f m, heavy plant %.6f m, heavy without observer "
              "%.6f m\nobserver: exact (%.3e, %.3e, %.6f), heavy (%.3e, %.3e, %.6f) m/s^2\n",
              exact.max_error_m, heavy.max_error_m, blind.max_error_m, exact.disturbance_m_s2.x(),
              exact.disturbance_m_s2.y(), exact.disturbance_m_s2.z(), heavy.disturbance_m_s2.x(),
              heavy.disturbance_m_s2.y(), heavy.disturbance_m_s2.z());
  EXPECT_EQ(exact.failures + heavy.failures + blind.failures, 0);

  // It hovers: after settling the heavy plant stays within 0.16 mm of the set point (measured
  // 0.000161 m; bound about 2x). Without the observer the same stack, which has no integral
  // action, sits 2.8 cm low (measured 0.0279 m): the observer is what removes the offset.
  EXPECT_LT(heavy.max_error_m, 3.5e-4);
  EXPECT_GT(blind.max_error_m, 50.0 * heavy.max_error_m);

  // Closed form. In a steady hover the plant's thrust carries its weight, T = m_plant g, and
  // its accelerometer reads R s = g e_z; the observer's model explains T / m_model of it, so
  //   d = g e_z - T e_z / m_model = -(m_plant - m_model) g / m_model e_z = -0.1 g e_z,
  // the missing thrust 0.1 m_model g over the model's mass, downwards: -0.981 m/s^2.
  // Measured -0.954212 (0.0268 off; bound 2x): the plant's rotors give slightly more than
  // k_t rpm^2 in the spin (the inflow correction at the hubs' edgewise speed; with
  // spinner.rotor_aero.inflow_correction off the estimate is -0.981000), so its thrust is
  // T = m_plant g while k_t sum rpm^2 = m_plant g / (1 + e).
  const double missing = -(kPlantMassKg - kModelMassKg) * g / kModelMassKg;
  EXPECT_NEAR(heavy.disturbance_m_s2.z(), missing, 0.055);
  // The factor 1 + e is what the observer measures with the exact model: d_0 = g e / (1 + e).
  // With it the closed form is d = g - (m_plant / m_model) (g - d_0); measured 1.4e-7 from it
  // (bound 2x).
  const double predicted = g - kPlantMassKg / kModelMassKg * (g - exact.disturbance_m_s2.z());
  std::printf("closed form %.9f, with the plant's thrust factor %.9f, measured %.9f\n", missing,
              predicted, heavy.disturbance_m_s2.z());
  EXPECT_NEAR(heavy.disturbance_m_s2.z(), predicted, 3e-7);
  // Nothing horizontal is missing (measured 1.2e-5 m/s^2; bound 2x).
  EXPECT_LT(heavy.disturbance_m_s2.head<2>().norm(), 2.5e-5);
}

}  // namespace
}  // namespace spinner::diagrams
