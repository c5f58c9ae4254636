#pragma once
/// @file
/// BodyState: the layout of the 13-element rigid-body state that SpinnerPlant's `state` port
/// produces and every block reading or writing a vehicle state uses (the state and IMU
/// sensors, the LIO, the controllers, the FCU odometry sink, the NMPC's prediction model):
/// @code
///   index   0..2          3..6                 7..9           10..12
///           p_W [3] m     q_WB [4] w, x, y, z  v_W [3] m/s    w_B [3] rad/s
///           position, W   attitude (B -> W)    velocity, W    angular velocity, B
/// @endcode
/// The quaternion is stored w first (as the paper writes it; Eigen's coeffs() are x, y, z, w),
/// not necessarily of unit norm: a reader normalizes where it needs a rotation.
///
/// The static accessors take any Eigen vector of kSize entries (VectorXd, a fixed-size vector,
/// a segment of a longer one, any scalar type) and return its segment, writable when the
/// vector is; the value form (p_W, q_WB, v_W, w_B) packs and unpacks a whole state.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace spinner::vehicle {

struct BodyState {
  static constexpr int kPosition = 0;         ///< p_W [3] m, W
  static constexpr int kQuaternion = 3;       ///< q_WB [4] w, x, y, z
  static constexpr int kVelocity = 7;         ///< v_W [3] m/s, W
  static constexpr int kAngularVelocity = 10; ///< w_B [3] rad/s, B
  static constexpr int kSize = 13;

  template <class Scalar>
  using Vector = Eigen::Matrix<Scalar, kSize, 1>;

  /// p_W of the state vector x.
  template <class V>
  static auto Position(V&& x) { return x.template segment<3>(kPosition); }
  /// q_WB's coefficients w, x, y, z.
  template <class V>
  static auto QuaternionCoeffs(V&& x) { return x.template segment<4>(kQuaternion); }
  /// v_W.
  template <class V>
  static auto Velocity(V&& x) { return x.template segment<3>(kVelocity); }
  /// w_B.
  template <class V>
  static auto AngularVelocity(V&& x) { return x.template segment<3>(kAngularVelocity); }

  /// q_WB as an Eigen quaternion, as stored (not normalized).
  template <class V>
  static auto Attitude(const V& x) {
    using Scalar = typename V::Scalar;
    return Eigen::Quaternion<Scalar>(x[kQuaternion], x[kQuaternion + 1], x[kQuaternion + 2],
                                     x[kQuaternion + 3]);
  }
  /// Writes q into x's quaternion (w first).
  template <class V, class Q>
  static void SetAttitude(V&& x, const Q& q) {
    x[kQuaternion] = q.w();
    x[kQuaternion + 1] = q.x();
    x[kQuaternion + 2] = q.y();
    x[kQuaternion + 3] = q.z();
  }

  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_B = Eigen::Vector3d::Zero();

  /// The state held by the vector x (kSize entries), the quaternion as stored.
  template <class V>
  static BodyState FromVector(const V& x) {
    BodyState s;
    s.p_W = Position(x);
    s.q_WB = Attitude(x);
    s.v_W = Velocity(x);
    s.w_B = AngularVelocity(x);
    return s;
  }
  /// The state as a vector of the layout above.
  Vector<double> ToVector() const {
    Vector<double> x;
    Position(x) = p_W;
    SetAttitude(x, q_WB);
    Velocity(x) = v_W;
    AngularVelocity(x) = w_B;
    return x;
  }
};

}  // namespace spinner::vehicle
