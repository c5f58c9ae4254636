#include "spinner/physics/simbody_plant.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "spinner/physics/simbody_plant_internal.h"

namespace spinner::physics {

using systems::Context;
using systems::ContinuousState;

namespace {

// Scope guard for the re-entrancy check of the applied-loads hook.
struct Flag {
  explicit Flag(bool* f) : flag(f) { *flag = true; }
  ~Flag() { *flag = false; }
  Flag(const Flag&) = delete;
  Flag& operator=(const Flag&) = delete;
  bool* flag;
};

const char* JointName(JointType joint) { return joint == JointType::kFree ? "Free" : "Pin"; }

}  // namespace

void AppliedLoads::AddForceAtPoint(int body, const Eigen::Vector3d& point_B,
                                   const Eigen::Vector3d& f_B) {
  const auto b = static_cast<size_t>(body);
  force_B[b] += f_B;
  torque_B[b] += (point_B - com_B[b]).cross(f_B);
}

// --- SimbodyPlant --------------------------------------------------------------

SimbodyPlant::SimbodyPlant(MultibodySpec spec) : spec_(std::move(spec)) {
  if (spec_.num_bodies() == 0) {
    throw std::invalid_argument("SimbodyPlant: the MultibodySpec has no bodies");
  }
  model_ = internal::BuildSimbodyModel(spec_);
  const SimTK::State& s = model_->default_state;
  nq_ = s.getNQ();
  nv_ = s.getNU();
  for (int b = 0; b < num_bodies(); ++b) {
    const SimTK::MobilizedBody& mobod = model_->bodies[static_cast<size_t>(b)];
    q_start_.push_back(mobod.getFirstQIndex(s));
    v_start_.push_back(mobod.getFirstUIndex(s));
    if (spec_.body(b).joint == JointType::kFree) quaternion_q_.push_back(q_start_.back());
  }
  has_constraints_ = model_->matter.getNumConstraints() > 0;

  Eigen::VectorXd x0(nq_ + nv_);
  for (int i = 0; i < nq_; ++i) x0[i] = s.getQ()[i];
  for (int i = 0; i < nv_; ++i) x0[nq_ + i] = s.getU()[i];
  DeclareContinuousState(x0, nq_, nv_, 0);

  internal::SimbodyWorkspace ws;
  ws.state = model_->default_state;
  ws.kinematics.resize(static_cast<size_t>(num_bodies()));
  ws.loads.force_B.assign(static_cast<size_t>(num_bodies()), Eigen::Vector3d::Zero());
  ws.loads.torque_B.assign(static_cast<size_t>(num_bodies()), Eigen::Vector3d::Zero());
  ws.loads.mobility = Eigen::VectorXd::Zero(nv_);
  for (const auto& b : spec_.bodies()) ws.loads.com_B.push_back(b.mass.com_m);
  ws.body_forces.resize(model_->matter.getNumBodies());
  ws.body_forces.setToZero();
  ws.mobility_forces.resize(nv_);
  ws.mobility_forces.setToZero();
  workspace_index_ = DeclareScratch(ws);

  ports_.resize(static_cast<size_t>(num_bodies()));
  for (int b = 0; b < num_bodies(); ++b) {
    if (spec_.body(b).ports) DeclareBodyPorts(b);
  }
}

SimbodyPlant::~SimbodyPlant() = default;

void SimbodyPlant::DeclareBodyPorts(int b) {
  const std::string in = b == 0 ? "body_" : spec_.body(b).name + "_";
  const std::string out = b == 0 ? "" : spec_.body(b).name + "_";
  BodyPorts& p = ports_[static_cast<size_t>(b)];
  if (spec_.body(b).load_inputs) {
    p.force = DeclareVectorInputPort(in + "force", 3).get_index();
    p.torque = DeclareVectorInputPort(in + "torque", 3).get_index();
  }
  using systems::OutputDependence;
  auto declare = [&](const std::string& name, int size,
                     void (SimbodyPlant::*calc)(int, const Context&, Eigen::VectorXd*) const,
                     OutputDependence dependence) {
    return DeclareVectorOutputPort(
               out + name, size,
               [this, b, calc](const Context& c, Eigen::VectorXd* y) { (this->*calc)(b, c, y); },
               dependence)
        .get_index();
  };
  p.pose = declare("pose", 7, &SimbodyPlant::CalcPose, OutputDependence::kStateOnly);
  p.velocity = declare("velocity", 6, &SimbodyPlant::CalcVelocity, OutputDependence::kStateOnly);
  p.angular_velocity_body = declare("angular_velocity_body", 3,
                                    &SimbodyPlant::CalcAngularVelocityBody,
                                    OutputDependence::kStateOnly);
  p.acceleration = declare("acceleration", 6, &SimbodyPlant::CalcAcceleration,
                           OutputDependence::kInputsAndState);
}

void SimbodyPlant::CheckBody(int body, const char* what) const {
  if (body < 0 || body >= num_bodies()) {
    throw std::out_of_range("SimbodyPlant '" + GetPathName() + "': " + what + ": body " +
                            std::to_string(body) + " does not exist (there are " +
                            std::to_string(num_bodies()) + ")");
  }
}

void SimbodyPlant::CheckFree(int body, const char* what) const {
  CheckBody(body, what);
  if (spec_.body(body).joint != JointType::kFree) {
    throw std::invalid_argument("SimbodyPlant '" + GetPathName() + "': " + what + ": body '" +
                                spec_.body(body).name + "' is on a " +
                                JointName(spec_.body(body).joint) + " joint, not a Free one");
  }
}

const SimbodyPlant::BodyPorts& SimbodyPlant::CheckPorts(int body) const {
  CheckBody(body, "port");
  const BodyPorts& p = ports_[static_cast<size_t>(body)];
  if (p.pose < 0) {
    throw std::invalid_argument("SimbodyPlant '" + GetPathName() + "': body '" +
                                spec_.body(body).name + "' was added without ports");
  }
  return p;
}

int SimbodyPlant::body_q_start(int body) const {
  CheckBody(body, "body_q_start");
  return q_start_[static_cast<size_t>(body)];
}

int SimbodyPlant::body_v_start(int body) const {
  CheckBody(body, "body_v_start");
  return v_start_[static_cast<size_t>(body)];
}

const systems::InputPort& SimbodyPlant::get_force_input_port(int body) const {
  return get_input_port(CheckLoadPorts(body).force);
}
const systems::InputPort& SimbodyPlant::get_torque_input_port(int body) const {
  return get_input_port(CheckLoadPorts(body).torque);
}

const SimbodyPlant::BodyPorts& SimbodyPlant::CheckLoadPorts(int body) const {
  const BodyPorts& p = CheckPorts(body);
  if (p.force < 0) {
    throw std::invalid_argument("SimbodyPlant '" + GetPathName() + "': body '" +
                                spec_.body(body).name + "' has no force/torque inputs");
  }
  return p;
}
const systems::OutputPort& SimbodyPlant::get_pose_output_port(int body) const {
  return get_output_port(CheckPorts(body).pose);
}
const systems::OutputPort& SimbodyPlant::get_velocity_output_port(int body) const {
  return get_output_port(CheckPorts(body).velocity);
}
const systems::OutputPort& SimbodyPlant::get_angular_velocity_body_output_port(int body) const {
  return get_output_port(CheckPorts(body).angular_velocity_body);
}
const systems::OutputPort& SimbodyPlant::get_acceleration_output_port(int body) const {
  return get_output_port(CheckPorts(body).acceleration);
}

// --- Setting state --------------------------------------------------------------

void SimbodyPlant::SetPose(Context* context, const Eigen::Vector3d& p_WBo_W,
                           const Eigen::Quaterniond& q_WB, int body) const {
  ValidateContext(*context);
  CheckFree(body, "SetPose");
  const double n = q_WB.norm();
  if (!(std::isfinite(n) && n > 0.0) || !p_WBo_W.allFinite()) {
    throw std::invalid_argument("SimbodyPlant '" + GetPathName() +
                                "': SetPose needs a finite position and a finite, non-zero "
                                "quaternion");
  }
  auto q = context->get_mutable_continuous_state().get_mutable_q();
  const int i = q_start_[static_cast<size_t>(body)];
  q[i] = q_WB.w() / n;
  q[i + 1] = q_WB.x() / n;
  q[i + 2] = q_WB.y() / n;
  q[i + 3] = q_WB.z() / n;
  q.segment<3>(i + 4) = p_WBo_W;
}

void SimbodyPlant::SetVelocity(Context* context, const Eigen::Vector3d& w_WB_W,
                               const Eigen::Vector3d& v_WBo_W, int body) const {
  ValidateContext(*context);
  CheckFree(body, "SetVelocity");
  if (!w_WB_W.allFinite() || !v_WBo_W.allFinite()) {
    throw std::invalid_argument("SimbodyPlant '" + GetPathName() +
                                "': SetVelocity needs finite velocities");
  }
  auto v = context->get_mutable_continuous_state().get_mutable_v();
  const int i = v_start_[static_cast<size_t>(body)];
  v.segment<3>(i) = w_WB_W;
  v.segment<3>(i + 3) = v_WBo_W;
}

void SimbodyPlant::SetAngularVelocityBody(Context* context, const Eigen::Vector3d& w_WB_B,
                                          int body) const {
  ValidateContext(*context);
  CheckFree(body, "SetAngularVelocityBody");
  const auto q = context->get_continuous_state().get_q();
  const int i = q_start_[static_cast<size_t>(body)];
  const Eigen::Quaterniond q_WB(q[i], q[i + 1], q[i + 2], q[i + 3]);
  const Eigen::Vector3d w_W = q_WB.normalized() * w_WB_B;
  auto v = context->get_mutable_continuous_state().get_mutable_v();
  v.segment<3>(v_start_[static_cast<size_t>(body)]) = w_W;
}

void SimbodyPlant::SetPinAngle(Context* context, int body, double angle_rad) const {
  ValidateContext(*context);
  CheckBody(body, "SetPinAngle");
  if (spec_.body(body).joint != JointType::kPin || !std::isfinite(angle_rad)) {
    throw std::invalid_argument("SimbodyPlant '" + GetPathName() + "': SetPinAngle needs a Pin "
                                "body and a finite angle (body '" + spec_.body(body).name + "')");
  }
  context->get_mutable_continuous_state().get_mutable_q()[q_start_[static_cast<size_t>(body)]] =
      angle_rad;
}

void SimbodyPlant::SetPinRate(Context* context, int body, double rate_rad_s) const {
  ValidateContext(*context);
  CheckBody(body, "SetPinRate");
  if (spec_.body(body).joint != JointType::kPin || !std::isfinite(rate_rad_s)) {
    throw std::invalid_argument("SimbodyPlant '" + GetPathName() + "': SetPinRate needs a Pin "
                                "body and a finite rate (body '" + spec_.body(body).name + "')");
  }
  context->get_mutable_continuous_state().get_mutable_v()[v_start_[static_cast<size_t>(body)]] =
      rate_rad_s;
}

// --- Evaluation -------------------------------------------------------------------

const internal::SimbodyWorkspace& SimbodyPlant::EvalSimbody(const Context& context,
                                                            bool with_loads) const {
  auto& ws = context.get_mutable_scratch<internal::SimbodyWorkspace>(workspace_index_);
  const std::uint64_t epoch = context.epoch();
  const int want = with_loads ? 2 : 1;
  if (ws.epoch == epoch && ws.level >= want) return ws;
  const SimTK::MultibodySystem& system = model_->system;

  if (ws.epoch != epoch || ws.level < 1) {
    ws.level = 0;
    const ContinuousState& x = context.get_continuous_state();
    ws.state.setTime(context.get_time());
    SimTK::Vector& q = ws.state.updQ();
    for (int i = 0; i < nq_; ++i) q[i] = x[i];
    SimTK::Vector& u = ws.state.updU();
    for (int i = 0; i < nv_; ++i) u[i] = x[nq_ + i];
    system.realize(ws.state, SimTK::Stage::Velocity);
    for (int b = 0; b < num_bodies(); ++b) {
      const SimTK::MobilizedBody& mobod = model_->bodies[static_cast<size_t>(b)];
      BodyKinematics& k = ws.kinematics[static_cast<size_t>(b)];
      const SimTK::Transform& X = mobod.getBodyTransform(ws.state);
      const SimTK::SpatialVec& V = mobod.getBodyVelocity(ws.state);
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) k.R_WB(r, c) = X.R().asMat33()(r, c);
      }
      if (spec_.body(b).joint == JointType::kFree) {
        const int i = q_start_[static_cast<size_t>(b)];
        k.q_WB = Eigen::Quaterniond(x[i], x[i + 1], x[i + 2], x[i + 3]).normalized();
      } else {
        k.q_WB = Eigen::Quaterniond(k.R_WB);
        if (k.q_WB.w() < 0.0) k.q_WB.coeffs() = -k.q_WB.coeffs();
      }
      k.p_WBo_W = internal::ToEigen(X.p());
      k.w_WB_W = internal::ToEigen(V[0]);
      k.v_WBo_W = internal::ToEigen(V[1]);
    }
    ws.epoch = epoch;
    ws.level = 1;
  }

  if (with_loads) {
    // The loads hook may evaluate inputs that evaluate this plant's state-only
    // outputs (they find level 1 and return); needing loads again is a loop.
    if (ws.in_loads) {
      throw std::logic_error("SimbodyPlant '" + GetPathName() +
                             "': DoCalcAppliedLoads needs the accelerations it determines "
                             "(an algebraic loop)");
    }
    AppliedLoads& loads = ws.loads;
    for (auto& f : loads.force_B) f.setZero();
    for (auto& t : loads.torque_B) t.setZero();
    loads.mobility.setZero();
    {
      Flag guard(&ws.in_loads);
      DoCalcAppliedLoads(context, ws.kinematics, &loads);
    }
    for (int b = 0; b < num_bodies(); ++b) {
      const auto i = static_cast<size_t>(b);
      const Eigen::Matrix3d& R = ws.kinematics[i].R_WB;
      const Eigen::Vector3d f_W = R * loads.force_B[i];
      const Eigen::Vector3d t_W = R * loads.torque_B[i] + (R * loads.com_B[i]).cross(f_W);
      ws.body_forces[model_->bodies[i].getMobilizedBodyIndex()] =
          SimTK::SpatialVec(internal::ToVec3(t_W), internal::ToVec3(f_W));
    }
    for (int i = 0; i < nv_; ++i) ws.mobility_forces[i] = loads.mobility[i];
    model_->applied.setAllBodyForces(ws.state, ws.body_forces);
    model_->applied.setAllMobilityForces(ws.state, ws.mobility_forces);
    system.realize(ws.state, SimTK::Stage::Acceleration);
    ws.level = 2;
  }
  return ws;
}

void SimbodyPlant::DoCalcAppliedLoads(const Context& context, const MultibodyKinematics&,
                                      AppliedLoads* loads) const {
  for (int b = 0; b < num_bodies(); ++b) {
    const BodyPorts& p = ports_[static_cast<size_t>(b)];
    if (p.force < 0) continue;
    loads->force_B[static_cast<size_t>(b)] += get_input_port(p.force).Eval(context);
    loads->torque_B[static_cast<size_t>(b)] += get_input_port(p.torque).Eval(context);
  }
}

void SimbodyPlant::DoCalcTimeDerivatives(const Context& context,
                                         ContinuousState* derivatives) const {
  const internal::SimbodyWorkspace& ws = EvalSimbody(context, true);
  const SimTK::Vector& qdot = ws.state.getQDot();
  const SimTK::Vector& udot = ws.state.getUDot();
  double* d = derivatives->data();
  for (int i = 0; i < nq_; ++i) d[i] = qdot[i];
  for (int i = 0; i < nv_; ++i) d[nq_ + i] = udot[i];
}

void SimbodyPlant::DoProjectState(Context* context) const {
  // Exact renormalization of each quaternion. Simbody's System::project only
  // renormalizes when |1 - |q|| exceeds its accuracy, and costs a realization;
  // it is still called when a hook added constraints.
  auto q = context->get_mutable_continuous_state().get_mutable_q();
  for (int i : quaternion_q_) {
    const double n = q.segment<4>(i).norm();
    if (n > 0.0) q.segment<4>(i) /= n;
  }
  if (has_constraints_) {
    auto& ws = context->get_mutable_scratch<internal::SimbodyWorkspace>(workspace_index_);
    ws.level = 0;
    ContinuousState& x = context->get_mutable_continuous_state();
    ws.state.setTime(context->get_time());
    for (int i = 0; i < nq_; ++i) ws.state.updQ()[i] = x[i];
    for (int i = 0; i < nv_; ++i) ws.state.updU()[i] = x[nq_ + i];
    model_->system.project(ws.state, 1e-10);
    for (int i = 0; i < nq_; ++i) x[i] = ws.state.getQ()[i];
    for (int i = 0; i < nv_; ++i) x[nq_ + i] = ws.state.getU()[i];
  }
}

double SimbodyPlant::DoCalcConstraintError(const Context& context) const {
  const auto q = context.get_continuous_state().get_q();
  double error = 0.0;
  for (int i : quaternion_q_) error = std::max(error, std::abs(1.0 - q.segment<4>(i).norm()));
  if (has_constraints_) {
    const SimTK::State& state = EvalSimbody(context, false).state;
    if (state.getNQErr() > 0) error = std::max(error, state.getQErr().normInf());
    if (state.getNUErr() > 0) error = std::max(error, state.getUErr().normInf());
  }
  return error;
}

// --- Outputs and queries ---------------------------------------------------------

void SimbodyPlant::CalcPose(int body, const Context& context, Eigen::VectorXd* y) const {
  if (spec_.body(body).joint == JointType::kFree) {  // q is the pose itself
    const auto q = context.get_continuous_state().get_q();
    const int i = q_start_[static_cast<size_t>(body)];
    const double n = q.segment<4>(i).norm();
    y->segment<3>(0) = q.segment<3>(i + 4);
    y->segment<4>(3) = q.segment<4>(i) / n;
    return;
  }
  const BodyKinematics& k = EvalSimbody(context, false).kinematics[static_cast<size_t>(body)];
  *y << k.p_WBo_W, k.q_WB.w(), k.q_WB.x(), k.q_WB.y(), k.q_WB.z();
}

void SimbodyPlant::CalcVelocity(int body, const Context& context, Eigen::VectorXd* y) const {
  if (spec_.body(body).joint == JointType::kFree) {  // u is (w_WB_W, v_WBo_W)
    *y = context.get_continuous_state().get_v().segment<6>(v_start_[static_cast<size_t>(body)]);
    return;
  }
  const BodyKinematics& k = EvalSimbody(context, false).kinematics[static_cast<size_t>(body)];
  *y << k.w_WB_W, k.v_WBo_W;
}

void SimbodyPlant::CalcAngularVelocityBody(int body, const Context& context,
                                           Eigen::VectorXd* y) const {
  if (spec_.body(body).joint == JointType::kFree) {
    const ContinuousState& x = context.get_continuous_state();
    const int i = q_start_[static_cast<size_t>(body)];
    const Eigen::Quaterniond q_WB(x[i], x[i + 1], x[i + 2], x[i + 3]);
    const Eigen::Vector3d w_W = x.get_v().segment<3>(v_start_[static_cast<size_t>(body)]);
    *y = q_WB.normalized().conjugate() * w_W;
    return;
  }
  const BodyKinematics& k = EvalSimbody(context, false).kinematics[static_cast<size_t>(body)];
  *y = k.R_WB.transpose() * k.w_WB_W;
}

void SimbodyPlant::CalcAcceleration(int body, const Context& context, Eigen::VectorXd* y) const {
  const internal::SimbodyWorkspace& ws = EvalSimbody(context, true);
  const SimTK::SpatialVec& A =
      model_->bodies[static_cast<size_t>(body)].getBodyAcceleration(ws.state);
  *y << internal::ToEigen(A[0]), internal::ToEigen(A[1]);
}

BodyKinematics SimbodyPlant::CalcBodyKinematics(const Context& context, int body) const {
  ValidateContext(context);
  CheckBody(body, "CalcBodyKinematics");
  return EvalSimbody(context, false).kinematics[static_cast<size_t>(body)];
}

Eigen::Matrix<double, 6, 1> SimbodyPlant::CalcBodyAcceleration(const Context& context,
                                                               int body) const {
  ValidateContext(context);
  CheckBody(body, "CalcBodyAcceleration");
  const internal::SimbodyWorkspace& ws = EvalSimbody(context, true);
  const SimTK::SpatialVec& A =
      model_->bodies[static_cast<size_t>(body)].getBodyAcceleration(ws.state);
  Eigen::Matrix<double, 6, 1> a;
  a << internal::ToEigen(A[0]), internal::ToEigen(A[1]);
  return a;
}

double SimbodyPlant::CalcKineticEnergy(const Context& context) const {
  ValidateContext(context);
  return model_->matter.calcKineticEnergy(EvalSimbody(context, false).state);
}

Eigen::Matrix<double, 6, 1> SimbodyPlant::CalcMomentumWorld(const Context& context) const {
  ValidateContext(context);
  const SimTK::SpatialVec h =
      model_->matter.calcSystemMomentumAboutGroundOrigin(EvalSimbody(context, false).state);
  Eigen::Matrix<double, 6, 1> out;
  out << internal::ToEigen(h[0]), internal::ToEigen(h[1]);
  return out;
}

}  // namespace spinner::physics
