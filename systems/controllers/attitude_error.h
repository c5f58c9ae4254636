#pragma once
/// @file
/// Tilt-prioritized attitude error (Brescianini and D'Andrea, "Tilt-prioritized quadrocopter
/// attitude control", IEEE TCST 2020; the paper's Eqs. 9-10), templated on the scalar so that
/// the NMPC's cost can be differentiated through it.
///
/// Quaternions are 4-vectors (w, x, y, z), Hamilton convention, q_WB rotating B into W.
/// The error is taken in the body frame, q_e = q^-1 (x) q_ref: the rotation that takes the
/// current body frame onto the reference one, expressed in the current body frame. It is split
/// into a tilt followed by a yaw about the (reference) body z axis,
/// @code
///   q_e = q_xy (x) q_z,   q_xy = (w_xy, x_xy, y_xy, 0),   q_z = (w_z, 0, 0, z_z)
///   n    = sqrt(w^2 + z^2)                                  (q_e = (w, x, y, z))
///   q_xy = (n^2, w x - y z, w y + x z, 0) / n
///   q_z  = (w, 0, 0, z) / n
/// @endcode
/// (multiply out to check: q_xy (x) q_z = q_e). q_xy is the same for q_e and -q_e, and
/// does not change when either attitude turns about its own z axis (a pure yaw error gives
/// q_xy = identity), so a cost on (x_xy, y_xy) ignores the spin entirely.
///
/// Why the body-frame order: the paper writes q_e = q_r (x) q^-1 (world frame) and
/// q_e = q_z (x) q_xy. In the world frame a yaw of the body about its own tilted z axis is
/// not a rotation about z_W, so that split does not give zero tilt error for a pure body
/// yaw; in the body frame it does, which is the property the tilt-prioritized law needs.
///
/// When the tilt error reaches 180 degrees (n = 0) the yaw part is undefined: SplitTiltYaw
/// then returns q_z = identity and q_xy = q_e (whose w and z are then 0).

#include <cmath>

#include <Eigen/Core>

namespace spinner::systems {

template <class T>
using Quaternion4 = Eigen::Matrix<T, 4, 1>;  ///< (w, x, y, z)

/// a (x) b.
template <class T>
Quaternion4<T> QuaternionProduct(const Quaternion4<T>& a, const Quaternion4<T>& b) {
  Quaternion4<T> c;
  c[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  c[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  c[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  c[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
  return c;
}

template <class T>
Quaternion4<T> QuaternionConjugate(const Quaternion4<T>& q) {
  Quaternion4<T> c;
  c << q[0], -q[1], -q[2], -q[3];
  return c;
}

template <class T>
struct TiltYaw {
  Quaternion4<T> tilt;  ///< q_xy
  Quaternion4<T> yaw;   ///< q_z
};

/// The split of the file comment; q_e should be a unit quaternion.
template <class T>
TiltYaw<T> SplitTiltYaw(const Quaternion4<T>& q_e) {
  using std::sqrt;
  const T w = q_e[0], x = q_e[1], y = q_e[2], z = q_e[3];
  const T n2 = w * w + z * z;
  TiltYaw<T> out;
  if (!(n2 > T(1e-24))) {  // 180 degrees of tilt: no defined yaw
    out.tilt = q_e;
    out.yaw << T(1.0), T(0.0), T(0.0), T(0.0);
    return out;
  }
  const T n = sqrt(n2);
  out.tilt << n, (w * x - y * z) / n, (w * y + x * z) / n, T(0.0);
  out.yaw << w / n, T(0.0), T(0.0), z / n;
  return out;
}

/// q_e = q^-1 (x) q_ref (file comment).
template <class T>
Quaternion4<T> BodyAttitudeError(const Quaternion4<T>& q, const Quaternion4<T>& q_ref) {
  return QuaternionProduct<T>(QuaternionConjugate<T>(q), q_ref);
}

}  // namespace spinner::systems
