// The NMPC's latency compensation (nmpc_latency.h, NmpcParams::latency_compensation_s):
// the prediction against an independent fine RK4 integration of the model, the shifted
// reference against its definition, and the closed loop on the NMPC's own model behind a
// pure delay, with and without compensation.
#include "spinner/systems/controllers/nmpc_latency.h"

#include <gtest/gtest.h>

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "spinner/diagrams/diagram.h"
#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/physics/spinner_params.h"
#include "spinner/systems/controllers/nmpc.h"
#include "spinner/systems/framework/state.h"
#include "spinner/systems/planning/lemniscate.h"
#include "spinner/systems/planning/trajectory_source.h"
#include "spinner/systems/primitives/constant.h"
#include "spinner/vehicle/body_state.h"
#include "tests/test_utilities/expect_message.h"
#include "tests/test_utilities/nmpc_model_plant.h"

namespace spinner::systems {
namespace {

using ModelPlant = ::spinner::testing::NmpcModelPlant;  // the NMPC's model as the plant

using Eigen::Vector3d;
using S = vehicle::BodyState;
using State13 = S::Vector<double>;

constexpr double kSpinRate = 9.3;

vehicle::VehicleModel Vehicle() { return physics::MakeVehicleModel(physics::DefaultSpinnerParams()); }
NmpcModel TestModel() { return NmpcModel(Vehicle(), CalcYawDampingForSpinRate(Vehicle(), kSpinRate)); }
double SteadyYawRate(const NmpcModel& m) {
  return m.Torque<double>(m.vehicle().CalcHoverThrusts())[2] / m.yaw_damping_n_m_s();
}

NmpcParams TestParams() {
  NmpcParams p;
  p.yaw_damping_n_m_s = TestModel().yaw_damping_n_m_s();
  p.max_solve_time_s = 2.0;  // no assertion depends on the machine's speed
  return p;
}

// A tilted, moving, spinning state.
State13 MovingState() {
  S s;
  s.p_W = Vector3d(0.3, -0.2, 1.1);
  s.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(0.15, Vector3d(1.0, 0.4, 0.0).normalized()) *
                              Eigen::AngleAxisd(0.7, Vector3d::UnitZ()));
  s.v_W = Vector3d(0.8, -0.3, 0.2);
  s.w_B = Vector3d(0.4, -0.6, 9.0);
  return s.ToVector();
}

// The truth: u(tau) = schedule[clamp(floor((tau + offset) / dt))], 4000 fixed RK4 steps with
// the input sampled at each step's midpoint time (steps that straddle a switch are few and
// tiny, so the error is far below the tolerance used).
State13 FineRk4(const NmpcModel& m, State13 x, const std::vector<Vector3d>& schedule, double dt,
                double offset, double duration) {
  const int steps = 4000;
  const double h = duration / steps;
  for (int i = 0; i < steps; ++i) {
    const double mid = (i + 0.5) * h + offset;
    int j = static_cast<int>(std::floor(mid / dt));
    j = std::max(0, std::min(j, static_cast<int>(schedule.size()) - 1));
    const Vector3d u = schedule[static_cast<size_t>(j)];
    const State13 k1 = m.Dynamics<double>(x, u);
    const State13 k2 = m.Dynamics<double>(State13(x + 0.5 * h * k1), u);
    const State13 k3 = m.Dynamics<double>(State13(x + 0.5 * h * k2), u);
    const State13 k4 = m.Dynamics<double>(State13(x + h * k3), u);
    x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return x;
}

TEST(NmpcLatencyTest, PredictionEqualsAFineRk4IntegrationOfTheModel) {
  NmpcModel m = TestModel();
  m.set_disturbance(Vector3d(0.3, -0.1, 0.2));
  const Vector3d hover = m.vehicle().CalcHoverThrusts();
  const std::vector<Vector3d> schedule = {hover + Vector3d(0.2, -0.1, 0.05),
                                          hover + Vector3d(-0.1, 0.3, 0.0), hover};
  const State13 x = MovingState();
  // Offsets that start inside the first entry, before it (held), and cross one and two
  // switches; a duration past the schedule's end (the last entry held). Every switch falls
  // on a step of the fine integration, so that the truth is exact up to its own RK4 error.
  struct Case { double offset, duration; };
  for (const Case c : {Case{0.0, 0.02}, Case{-0.01, 0.03}, Case{0.04, 0.02}, Case{0.03, 0.08},
                       Case{0.01, 0.2}}) {
    const State13 want = FineRk4(m, x, schedule, 0.05, c.offset, c.duration);
    const State13 got = PredictNmpcState(m, x, schedule, 0.05, c.offset, c.duration, 1e-3);
    const double err = (got - want).cwiseAbs().maxCoeff();
    std::printf("offset %.3f duration %.3f |prediction - fine RK4| %.2e\n", c.offset, c.duration,
                err);
    EXPECT_LT(err, 1e-10) << "offset " << c.offset << " duration " << c.duration;
  }
  // Within one constant-input segment the error falls as h^4 (16 per halving of the step;
  // > 12 leaves room for the higher-order terms).
  const State13 want = FineRk4(m, x, schedule, 0.05, 0.0, 0.04);
  const double coarse = (PredictNmpcState(m, x, schedule, 0.05, 0.0, 0.04, 0.02) - want).cwiseAbs().maxCoeff();
  const double fine = (PredictNmpcState(m, x, schedule, 0.05, 0.0, 0.04, 0.01) - want).cwiseAbs().maxCoeff();
  std::printf("one segment of 40 ms: error %.2e (20 ms steps), %.2e (10 ms steps)\n", coarse, fine);
  EXPECT_GT(coarse / fine, 12.0);
  EXPECT_LT(coarse / fine, 20.0);
  // Nothing to predict over zero time.
  EXPECT_EQ(PredictNmpcState(m, x, schedule, 0.05, 0.0, 0.0, 0.05), x);
  EXPECT_MESSAGE(PredictNmpcState(m, x, {}, 0.05, 0.0, 0.01, 0.05), "schedule is empty");
  EXPECT_MESSAGE(PredictNmpcState(m, x, schedule, 0.05, 0.0, -0.01, 0.05), "duration_s");
  EXPECT_MESSAGE(PredictNmpcState(m, x, schedule, 0.0, 0.0, 0.01, 0.05), "schedule_dt_s");
  EXPECT_MESSAGE(PredictNmpcState(m, x, schedule, 0.05, 0.0, 0.01, 0.0), "max_step_s");
}

planning::ReferenceHorizon SomeHorizon(int points, double dt) {
  planning::ReferenceHorizon h;
  h.dt_s = dt;
  for (int k = 0; k < points; ++k) {
    planning::ReferencePoint r;
    r.time_s = 1.0 + k * dt;
    r.position = Vector3d(k, 2.0 * k, -k);
    r.velocity = Vector3d(0.5 * k, 1.0, k * k);
    r.thrust_axis_rate = Vector3d(0.1 * k, -0.2 * k, 0.0);
    r.collective_thrust_n = 10.0 + k;
    r.attitude = Eigen::Quaterniond(Eigen::AngleAxisd(0.05 * k, Vector3d(1.0, 2.0, 0.0).normalized()));
    r.thrust_axis = r.attitude * Vector3d::UnitZ();
    h.points.push_back(r);
  }
  return h;
}

TEST(NmpcLatencyTest, ShiftedReferenceInterpolatesAndHoldsTheLastPoint) {
  const planning::ReferenceHorizon in = SomeHorizon(6, 0.05);
  planning::ReferenceHorizon out;
  ShiftReferenceHorizon(in, 0.0, &out);  // no shift: the same points
  for (size_t k = 0; k < in.points.size(); ++k) {
    EXPECT_EQ(out.points[k].position, in.points[k].position);
    EXPECT_LT(out.points[k].attitude.angularDistance(in.points[k].attitude), 1e-12);
  }
  ShiftReferenceHorizon(in, 0.02, &out);  // 0.4 stages
  ASSERT_EQ(out.points.size(), in.points.size());
  EXPECT_EQ(out.dt_s, in.dt_s);
  for (int k = 0; k < 6; ++k) {
    const planning::ReferencePoint& r = out.points[static_cast<size_t>(k)];
    EXPECT_NEAR(r.time_s, 1.0 + k * 0.05 + 0.02, 1e-12);
    const double s = std::min(k + 0.4, 5.0);  // the input's continuous index, held at 5
    // Linear fields are linear in k, so interpolation gives them at s exactly.
    EXPECT_LT((r.position - Vector3d(s, 2.0 * s, -s)).norm(), 1e-12) << k;
    EXPECT_NEAR(r.collective_thrust_n, 10.0 + s, 1e-12) << k;
    EXPECT_LT((r.thrust_axis_rate - Vector3d(0.1 * s, -0.2 * s, 0.0)).norm(), 1e-12) << k;
    // v_z = k^2 is not linear: the chord between the neighbours.
    const int j = static_cast<int>(std::floor(s));
    const double a = s - j;
    const int j1 = std::min(j + 1, 5);
    EXPECT_NEAR(r.velocity.z(), (1.0 - a) * j * j + a * j1 * j1, 1e-12) << k;
    // The attitude rotates uniformly about one axis: nlerp stays on it, unit, and between.
    EXPECT_NEAR(r.attitude.norm(), 1.0, 1e-12);
    const double angle = 2.0 * std::acos(std::min(1.0, r.attitude.w()));
    EXPECT_NEAR(angle, 0.05 * s, 2e-5) << k;  // nlerp's angle error at 0.05 rad steps
  }
  // The last point held.
  EXPECT_EQ(out.points.back().position, in.points.back().position);
  EXPECT_MESSAGE(ShiftReferenceHorizon(in, -0.01, &out), "shift_s");
  EXPECT_MESSAGE(ShiftReferenceHorizon(planning::ReferenceHorizon{}, 0.01, &out), "no points");
}

planning::ReferenceHorizon HoverHorizon(const NmpcParams& p, const Vector3d& position) {
  planning::ReferenceHorizon h;
  h.dt_s = p.stage_dt_s;
  for (int k = 0; k <= p.horizon_stages; ++k) {
    planning::ReferencePoint r;
    r.time_s = k * h.dt_s;
    r.position = position;
    r.collective_thrust_n = Vehicle().mass_kg * Vehicle().gravity_m_s2;
    h.points.push_back(r);
  }
  return h;
}

// The plan starts from the prediction: x_0 of the first plan is the model integrated from
// the measured state under hover thrusts (the output before any update) over L; x_0 of the
// second is the model integrated from the new measurement under hover until the first
// update's command arrives (t = L, i.e. L - T after the second update) and that command
// after; wdot_ref is the model's dw/dt at (x_0, the output thrusts). 5 ms RK4 steps, so
// that the comparison with the fine integration is not about the step.
TEST(NmpcLatencyTest, ThePlanStartsFromThePredictedState) {
  NmpcParams p = TestParams();
  p.latency_compensation_s = 0.025;
  p.rk4_substeps = 10;
  const Nmpc nmpc(Vehicle(), p);
  const NmpcModel& m = nmpc.model();
  systems::Simulator sim(nmpc);
  Context& context = sim.get_mutable_context();
  const State13 x1 = MovingState();
  nmpc.get_state_input_port().FixValue(&context, x1);
  nmpc.get_reference_input_port().FixValue(&context, HoverHorizon(p, Vector3d(0.0, 0.0, 1.0)));
  nmpc.get_disturbance_input_port().FixValue(&context, Vector3d::Zero());
  sim.AdvanceTo(0.005);  // the update at t = 0
  const auto plan1 = nmpc.GetPlannedStates(context);
  ASSERT_EQ(plan1.size(), static_cast<size_t>(p.horizon_stages + 1));
  State13 want = FineRk4(m, x1, {nmpc.hover_thrusts()}, p.stage_dt_s, 0.0, 0.025);
  S::QuaternionCoeffs(want).normalize();
  EXPECT_LT((plan1[0] - want).cwiseAbs().maxCoeff(), 1e-8) << "first plan's x_0";
  const std::vector<Vector3d> inputs1 = nmpc.GetPlannedInputs(context);
  ASSERT_EQ(inputs1.size(), static_cast<size_t>(p.horizon_stages));
  const Vector3d u = nmpc.get_thrusts_output_port().Eval(context);
  EXPECT_LT((u - inputs1[0]).norm(), 1e-12) << "the output is u_0 of the plan";
  const Vector3d wdot = nmpc.get_wdot_ref_output_port().Eval(context);
  EXPECT_LT((wdot - m.AngularAcceleration<double>(Vector3d(S::AngularVelocity(plan1[0])), u)).norm(),
            1e-9);

  State13 x2 = x1;
  S::Position(x2) += Vector3d(0.01, 0.0, -0.005);
  nmpc.get_state_input_port().FixValue(&context, x2);
  sim.AdvanceTo(0.015);  // the update at t = T
  const auto plan2 = nmpc.GetPlannedStates(context);
  const Vector3d h = nmpc.hover_thrusts();
  want = FineRk4(m, x2, {h, h, u}, nmpc.period_s(), 3.0 * nmpc.period_s() - 0.025, 0.025);
  S::QuaternionCoeffs(want).normalize();
  EXPECT_LT((plan2[0] - want).cwiseAbs().maxCoeff(), 1e-8) << "second plan's x_0";
}

// A pure delay of (D - 1/2) periods on a signal that changes once per period: samples its
// input half a period after each change and outputs the sample taken D - 1 samples before.
class SampledDelay final : public LeafSystem {
 public:
  SampledDelay(double period, int samples, const Vector3d& initial) : samples_(samples) {
    DeclareVectorInputPort("u", 3);
    Eigen::VectorXd x0(3 * samples);
    for (int i = 0; i < samples; ++i) x0.segment<3>(3 * i) = initial;
    state_ = DeclareDiscreteState(x0);
    DeclareVectorOutputPort("y", 3, &SampledDelay::CalcOutput, OutputDependence::kStateOnly);
    DeclarePeriodicUnrestrictedUpdateEvent(period, 0.5 * period, &SampledDelay::Sample);
  }

 private:
  void Sample(const Context& context, State* state) const {
    Eigen::VectorXd& x = state->get_mutable_discrete_state(state_);
    for (int i = samples_ - 1; i > 0; --i) x.segment<3>(3 * i) = x.segment<3>(3 * (i - 1));
    x.head<3>() = get_input_port(0).Eval(context);
  }
  void CalcOutput(const Context& context, Eigen::VectorXd* y) const {
    *y = context.get_discrete_state(state_).tail<3>();
  }
  int samples_;
  int state_ = -1;
};

// The NMPC on its own model with its command delayed by L = 35 ms before it reaches the
// plant, flying the lemniscate (2 m/s peak) from a hover at its start: the position error's
// RMS and maximum over t in [2, 6] s, uncompensated and with latency_compensation_s = L
// (whose prediction is then exact up to the RK4 step). Without compensation the vehicle
// acts on a state and a reference L old.
TEST(NmpcLatencyTest, CompensationReducesTheClosedLoopErrorBehindAPureDelay) {
  const double delay = 0.035;  // (4 - 1/2) periods of 10 ms (at 55 ms the uncompensated loop diverges)
  auto lemniscate = std::make_shared<planning::Lemniscate>(planning::LemniscateParams{});
  struct Flight { double rms, max; };
  auto fly = [&](double compensation) {
    NmpcParams p = TestParams();
    p.latency_compensation_s = compensation;
    const NmpcModel model(Vehicle(), p.yaw_damping_n_m_s);
    S s;
    s.p_W = lemniscate->Eval(0.0).position;
    s.w_B.z() = SteadyYawRate(model);
    DiagramBuilder builder;
    auto* plant = builder.AddNamedSystem<ModelPlant>("plant", model, s.ToVector());
    planning::TrajectorySourceParams sp;
    sp.horizon_steps = p.horizon_stages;
    sp.horizon_dt_s = p.stage_dt_s;
    auto* source = builder.AddNamedSystem<planning::TrajectorySource>("trajectory", lemniscate,
                                                                      Vehicle(), sp);
    auto* nmpc = builder.AddNamedSystem<Nmpc>("nmpc", Vehicle(), p);
    auto* delay_block = builder.AddNamedSystem<SampledDelay>("delay", 1.0 / p.rate_hz, 4,
                                                             nmpc->hover_thrusts());
    auto* zero = builder.AddNamedSystem<Constant>("no_disturbance", Vector3d::Zero());
    builder.Connect(zero->get_output_port(0), nmpc->get_disturbance_input_port());
    builder.Connect(plant->get_output_port(0), nmpc->get_state_input_port());
    builder.Connect(source->get_horizon_output_port(), nmpc->get_reference_input_port());
    builder.Connect(nmpc->get_thrusts_output_port(), delay_block->get_input_port(0));
    builder.Connect(delay_block->get_output_port(0), plant->get_input_port(0));
    auto diagram = builder.Build();
    Simulator sim(*diagram);
    Flight f{0.0, 0.0};
    int samples = 0;
    for (int i = 1; i <= 600; ++i) {
      const double t = 0.01 * i;
      sim.AdvanceTo(t);
      if (t < 2.0) continue;
      const Context& pc = diagram->GetSubsystemContext(*plant, sim.get_context());
      const double e = (S::Position(State13(pc.get_continuous_state_vector())) -
                        lemniscate->Eval(t).position).norm();
      f.rms += e * e;
      f.max = std::max(f.max, e);
      ++samples;
    }
    f.rms = std::sqrt(f.rms / samples);
    const Context& nc = diagram->GetSubsystemContext(*nmpc, sim.get_context());
    EXPECT_EQ(nmpc->get_stats_output_port().Eval(nc)[NmpcStats::kFailures], 0.0);
    return f;
  };
  const Flight plain = fly(0.0);
  const Flight compensated = fly(delay);
  std::printf("delay %.3f s, lemniscate t in [2, 6] s: rms %.4f m, max %.4f m uncompensated; "
              "rms %.4f m, max %.4f m compensated\n",
              delay, plain.rms, plain.max, compensated.rms, compensated.max);
  EXPECT_LT(compensated.rms, 0.75 * plain.rms);  // measured: 0.62
  EXPECT_LT(compensated.max, plain.max);
}

TEST(NmpcLatencyTest, ValidateNamesLatencyCompensation) {
  NmpcParams p = TestParams();
  for (double bad : {-0.01, std::nan(""), 1.0 /* = N dt */, 2.0}) {
    p.latency_compensation_s = bad;
    EXPECT_MESSAGE(ValidateNmpcParams(p), "NmpcParams: latency_compensation_s");
  }
  p.latency_compensation_s = 0.99;
  EXPECT_NO_THROW(ValidateNmpcParams(p));
}

}  // namespace
}  // namespace spinner::systems
