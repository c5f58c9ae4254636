#pragma once
/// @file
/// The NMPC's prediction model and cost residuals (the paper's Eqs. 2-6 and 8-11), templated
/// on the scalar for automatic differentiation; see nmpc.h for the controller around it.
///
/// State x = [p (3) m W; q_WB (4) w,x,y,z; v (3) m/s W; w_B (3) rad/s] (13, vehicle::BodyState,
/// the layout of SpinnerPlant's `state` port); input u = the three rotor thrusts, N.
/// @code
///   T     = u0 + u1 + u2,   z_b = R(q) e_z
///   p'    = v
///   q'    = 1/2 q (x) (0, w_B)
///   v'    = (T z_b - R D R^T v) / m - g e_z + d                              (Eq. 2)
///   w_B'  = J^-1 (tau - w_B x J w_B - c_psi w_z e_z)                         (Eq. 4)
///   tau   = (sum y_i u_i, -sum x_i u_i, -k_y sum spin_i u_i)                  (Eq. 5, M_t)
/// @endcode
/// m, g, J, D and M_t are those of the vehicle::VehicleModel the model is built with.
/// d is an acceleration the model does not explain (wind, thrust and drag mismatch), measured
/// by DisturbanceObserver and held constant over the horizon (zero by default; set before
/// each solve).
///
/// tau_drag of Eq. 4 is modelled as a linear yaw damping c_psi w_z: the anti-torque plates'
/// aerodynamic moment that balances the rotors' yaw torque in the steady spin. Without it the
/// model's spin would grow by ~9 rad/s per second of horizon, so that the predicted body
/// frame, and with it the direction of every planned torque, would drift by radians over
/// the 1 s horizon. c_psi comes from the spin rate one hover test measures
/// (CalcYawDampingForSpinRate; the paper's 9.3 rad/s for 30 mm plates).
///
/// Cost residuals, with parameters p_k = [p_ref (3); q_ref (4); v_ref (3); zdot_ref (3);
/// u_ref (3)] (16) from the reference (planning/reference.h):
/// @code
///   r   = [p - p_ref (3);                    Q_p = diag(100, 100, 800)
///          (x_xy, y_xy) of q^-1 (x) q_ref (2);  Q_q = diag(60, 60)        tilt only (Eq. 9-10)
///          v - v_ref (3);                    Q_v = diag(1, 1, 1)
///          R(q) (w_B x e_z) - zdot_ref (3);  Q_w = diag(1, 1, 1)
///          u - u_ref (3)]                    Q_u = diag(1, 1, 1)          (14)
///   r_N = the first 11 entries (no input), Q_N = Q                         (Eq. 11)
/// @endcode
/// Table III's Q_q = diag(60, 60, 60, 0) weights the error quaternion's vector part and not
/// its yaw; with the tilt-prioritized split the tilt part has no z component, so its x and y
/// carry the weight and yaw is free. Table III's Q_w = diag(1, 1, 0) weights the roll and
/// pitch rates; R(q) (w_B x e_z) = dz_b/dt is exactly what those rates do to the thrust
/// axis, written in W so that it does not depend on the yaw angle of the reference (which
/// the spinning vehicle does not track): |R (w x e_z) - zdot_ref| = |(w_x, w_y) - (w_x,ref,
/// w_y,ref)| whenever the reference's yaw equals the vehicle's.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "spinner/systems/controllers/attitude_error.h"
#include "spinner/vehicle/body_state.h"
#include "spinner/vehicle/vehicle_model.h"

namespace spinner::systems {

/// c_psi such that the model's hover (vehicle::VehicleModel::CalcHoverThrusts) spins steadily
/// at `spin_rate_rad_s`: c_psi = |tau_z(hover thrusts)| / spin_rate. @throws
/// std::invalid_argument unless the spin rate is finite and positive.
double CalcYawDampingForSpinRate(const vehicle::VehicleModel& model, double spin_rate_rad_s);

class NmpcModel {
 public:
  static constexpr int NX = vehicle::BodyState::kSize, NU = 3, NY = 14, NYN = 11, NP = 16;
  /// Offsets in the parameters p_k (file comment).
  static constexpr int kRefPosition = 0, kRefQuaternion = 3, kRefVelocity = 7,
                       kRefThrustAxisRate = 10, kRefThrusts = 13;
  template <class T, int N>
  using Vec = Eigen::Matrix<T, N, 1>;

  /// `vehicle` as given (the NMPC validates it); c_psi = yaw_damping_n_m_s >= 0.
  NmpcModel(const vehicle::VehicleModel& vehicle, double yaw_damping_n_m_s)
      : vehicle_(vehicle),
        allocation_(vehicle.CalcFullAllocationMatrix()),
        yaw_damping_n_m_s_(yaw_damping_n_m_s) {}
  const vehicle::VehicleModel& vehicle() const { return vehicle_; }
  double yaw_damping_n_m_s() const { return yaw_damping_n_m_s_; }
  /// d of the file comment, m/s^2, W.
  const Eigen::Vector3d& disturbance() const { return disturbance_; }
  void set_disturbance(const Eigen::Vector3d& d) { disturbance_ = d; }

  /// R(q) for a unit q = (w, x, y, z).
  template <class T>
  static Eigen::Matrix<T, 3, 3> Rotation(const Vec<T, 4>& q) {
    const T w = q[0], x = q[1], y = q[2], z = q[3];
    const T one(1.0), two(2.0);
    Eigen::Matrix<T, 3, 3> r;
    r << one - two * (y * y + z * z), two * (x * y - w * z), two * (x * z + w * y),
        two * (x * y + w * z), one - two * (x * x + z * z), two * (y * z - w * x),
        two * (x * z - w * y), two * (y * z + w * x), one - two * (x * x + y * y);
    return r;
  }

  /// Body torque of thrusts u (Eq. 5's rows 2-4, M_t of the vehicle model).
  template <class T>
  Vec<T, 3> Torque(const Vec<T, 3>& u) const {
    Vec<T, 3> tau;
    tau[0] = T(0.0);
    tau[1] = T(0.0);
    tau[2] = T(0.0);
    for (int i = 0; i < 3; ++i) {
      for (int row = 0; row < 3; ++row) tau[row] += T(allocation_(row + 1, i)) * u[i];
    }
    return tau;
  }

  /// dw_B/dt (Eq. 4 with the yaw damping).
  template <class T>
  Vec<T, 3> AngularAcceleration(const Vec<T, 3>& w, const Vec<T, 3>& u) const {
    const Eigen::Vector3d& j = vehicle_.inertia_kg_m2;
    const Vec<T, 3> jw(static_cast<T>(j[0]) * w[0], static_cast<T>(j[1]) * w[1], static_cast<T>(j[2]) * w[2]);
    Vec<T, 3> net = Torque<T>(u) - w.cross(jw);
    net[2] -= T(yaw_damping_n_m_s_) * w[2];
    return Vec<T, 3>(net[0] / T(j[0]), net[1] / T(j[1]), net[2] / T(j[2]));
  }

  template <class T>
  Vec<T, NX> Dynamics(const Vec<T, NX>& x, const Vec<T, NU>& u) const {
    using S = vehicle::BodyState;
    const Vec<T, 4> q = S::QuaternionCoeffs(x);
    const Vec<T, 3> v = S::Velocity(x);
    const Vec<T, 3> w = S::AngularVelocity(x);
    const Eigen::Matrix<T, 3, 3> r = Rotation<T>(q);
    const T thrust = u[0] + u[1] + u[2];
    const Vec<T, 3> v_b = r.transpose() * v;
    const Eigen::Vector3d& d = vehicle_.drag_kg_s;
    const Vec<T, 3> drag_b(static_cast<T>(d[0]) * v_b[0], static_cast<T>(d[1]) * v_b[1], static_cast<T>(d[2]) * v_b[2]);
    const T inv_m(1.0 / vehicle_.mass_kg);
    Vec<T, NX> xdot;
    S::Position(xdot) = v;
    Vec<T, 4> w4;
    w4 << T(0.0), w[0], w[1], w[2];
    S::QuaternionCoeffs(xdot) = T(0.5) * QuaternionProduct<T>(q, w4);
    Vec<T, 3> a = (thrust * r.col(2) - r * drag_b) * inv_m;
    a[0] += T(disturbance_[0]);
    a[1] += T(disturbance_[1]);
    a[2] += T(disturbance_[2] - vehicle_.gravity_m_s2);
    S::Velocity(xdot) = a;
    S::AngularVelocity(xdot) = AngularAcceleration<T>(w, u);
    return xdot;
  }

  /// The first 11 residuals (the state part).
  template <class T>
  Vec<T, NYN> StateResidual(const Vec<T, NX>& x, const Vec<double, NP>& p) const {
    using S = vehicle::BodyState;
    const Vec<T, 4> q = S::QuaternionCoeffs(x);
    const Vec<T, 4> q_ref = p.template segment<4>(kRefQuaternion).template cast<T>();
    const TiltYaw<T> split = SplitTiltYaw<T>(BodyAttitudeError<T>(q, q_ref));
    const Vec<T, 3> w = S::AngularVelocity(x);
    const Vec<T, 3> w_cross_ez(w[1], -w[0], T(0.0));
    Vec<T, NYN> r;
    r.template segment<3>(0) = S::Position(x) - p.template segment<3>(kRefPosition).template cast<T>();
    r[3] = split.tilt[1];
    r[4] = split.tilt[2];
    r.template segment<3>(5) = S::Velocity(x) - p.template segment<3>(kRefVelocity).template cast<T>();
    r.template segment<3>(8) =
        Rotation<T>(q) * w_cross_ez - p.template segment<3>(kRefThrustAxisRate).template cast<T>();
    return r;
  }

  template <class T>
  Vec<T, NY> StageResidual(const Vec<T, NX>& x, const Vec<T, NU>& u,
                           const Vec<double, NP>& p) const {
    Vec<T, NY> r;
    r.template head<NYN>() = StateResidual<T>(x, p);
    r.template tail<3>() = u - p.template segment<3>(kRefThrusts).template cast<T>();
    return r;
  }

  template <class T>
  Vec<T, NYN> TerminalResidual(const Vec<T, NX>& x, const Vec<double, NP>& p) const {
    return StateResidual<T>(x, p);
  }

 private:
  vehicle::VehicleModel vehicle_;
  Eigen::Matrix<double, 4, 3> allocation_;  ///< M_t
  double yaw_damping_n_m_s_ = 0.0;
  Eigen::Vector3d disturbance_ = Eigen::Vector3d::Zero();
};

}  // namespace spinner::systems
