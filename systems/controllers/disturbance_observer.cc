#include "spinner/systems/controllers/disturbance_observer.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/Geometry>

#include "spinner/systems/framework/state.h"
#include "spinner/vehicle/body_state.h"

namespace spinner::systems {

using vehicle::BodyState;

void ValidateDisturbanceObserverParams(const DisturbanceObserverParams& p) {
  auto bad = [](const char* field, const char* why, double value) {
    std::ostringstream os;
    os << "DisturbanceObserverParams: " << field << " " << why << ", got " << value;
    throw std::invalid_argument(os.str());
  };
  auto positive = [&](const char* field, double v) {
    if (!(v > 0.0) || !std::isfinite(v)) bad(field, "must be finite and > 0", v);
  };
  positive("rate_hz", p.rate_hz);
  positive("cutoff_hz", p.cutoff_hz);
  if (!(p.cutoff_hz < 0.5 * p.rate_hz)) bad("cutoff_hz", "must be below rate_hz / 2", p.cutoff_hz);
  positive("max_accel_m_s2", p.max_accel_m_s2);
}

DisturbanceObserver::DisturbanceObserver(const vehicle::VehicleModel& model,
                                         const DisturbanceObserverParams& params)
    : model_((vehicle::ValidateVehicleModel(model), model)),
      params_((ValidateDisturbanceObserverParams(params), params)) {
  alpha_ = 1.0 - std::exp(-2.0 * M_PI * params_.cutoff_hz / params_.rate_hz);
  DeclareVectorInputPort("state", BodyState::kSize);
  DeclareVectorInputPort("specific_force", 3);
  DeclareVectorInputPort("rpm_meas", 3);
  DeclareDiscreteState(Eigen::VectorXd::Zero(5));  // d (3), updates, rejected
  DeclareVectorOutputPort("disturbance", 3, &DisturbanceObserver::CalcDisturbance,
                          OutputDependence::kStateOnly);
  DeclareVectorOutputPort("status", 2, &DisturbanceObserver::CalcStatus,
                          OutputDependence::kStateOnly);
  DeclarePeriodicDiscreteUpdateEvent(1.0 / params_.rate_hz, 0.0, &DisturbanceObserver::Update);
}

Eigen::Vector3d DisturbanceObserver::CalcRawDisturbance(const Eigen::VectorXd& x,
                                                        const Eigen::Vector3d& s,
                                                        const Eigen::Vector3d& rpm) const {
  const Eigen::Matrix3d r = BodyState::Attitude(x).normalized().toRotationMatrix();
  const Eigen::Vector3d v = BodyState::Velocity(x);
  const double thrust = model_.thrust_coeff_n_per_rpm2 * rpm.squaredNorm();
  const Eigen::Vector3d drag_w = r * model_.drag_kg_s.cwiseProduct(r.transpose() * v);
  return r * s - (thrust * r.col(2) - drag_w) / model_.mass_kg;
}

void DisturbanceObserver::Update(const Context& context, DiscreteValues* next) const {
  Eigen::VectorXd& d = next->get_mutable_vector(0);
  const Eigen::VectorXd& x = get_state_input_port().Eval(context);
  const Eigen::VectorXd& s = get_specific_force_input_port().Eval(context);
  const Eigen::VectorXd& rpm = get_rpm_meas_input_port().Eval(context);
  d[3] += 1.0;
  if (!x.allFinite() || !s.allFinite() || !rpm.allFinite() || BodyState::QuaternionCoeffs(x).norm() < 0.5) {
    d[4] += 1.0;
    return;
  }
  const Eigen::Vector3d raw = CalcRawDisturbance(x, s, rpm);
  Eigen::Vector3d filtered = d.head<3>() + alpha_ * (raw - d.head<3>());
  const double norm = filtered.norm();
  if (norm > params_.max_accel_m_s2) filtered *= params_.max_accel_m_s2 / norm;
  d.head<3>() = filtered;
}

void DisturbanceObserver::CalcDisturbance(const Context& context, Eigen::VectorXd* y) const {
  *y = context.get_discrete_state(0).head<3>();
}

void DisturbanceObserver::CalcStatus(const Context& context, Eigen::VectorXd* y) const {
  *y = context.get_discrete_state(0).tail<2>();
}

}  // namespace spinner::systems
