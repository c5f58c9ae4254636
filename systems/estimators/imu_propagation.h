#pragma once
/// @file
/// IMU propagation: the nominal-state kinematics, the error-state transition
/// and the covariance propagation of a FAST-LIO2-style error-state Kalman
/// filter, and ImuIntegrator, which runs them over a stream of samples and
/// keeps the pose at every sample of a LiDAR frame for de-skew (deskew.h).
///
/// ## State and frames
/// W is the world (gravity g_W in it), I the IMU's frame. The nominal state is
/// @code
///   x = (p_W, v_W, R_WI, b_g, b_a, g_W)      position and velocity of I's origin in W,
///                                            attitude, gyro and accel biases (in I), gravity
/// @endcode
/// and a sample measures, in I, w_m = w_WI_I + b_g and f_m = R_WI^T (a_W - g_W) + b_a.
///
/// ## Discrete integration (third order; exact for a constant body rate)
/// A step goes from sample k (time t_k) to sample k+1 (t_k+1 = t_k + h), using
/// the samples k-1 (if there is one, at t_k - h_-), k and k+1: the bias-corrected
/// rates w_j = w_m,j - b_g and forces f_j = f_m,j - b_a are modelled as the
/// quadratic through the three samples (the line through k and k+1 on the first
/// step), and integrated:
/// @code
///   Omega   = h (c_-1 w_-1 + c_0 w_0 + c_1 w_1) + h^2 / 12 (w_0 x w_1)        (two Magnus terms)
///   R_k+1   = R_k Exp(Omega)
///   E_1     = Exp(Omega),  E_0 = I,  E_-1 = Exp(-h_- (w_-1 + w_0) / 2)        (R_j = R_k E_j)
///   a_j     = R_k E_j f_j + g_W                                              (world acceleration at t_j)
///   v_k+1   = v_k + h sum_j c_j a_j
///   p_k+1   = p_k + h v_k + h^2 sum_j d_j a_j
///   b_g, b_a, g_W unchanged
/// @endcode
/// c_j = int_0^1 L_j(s) ds and d_j = int_0^1 (1 - s) L_j(s) ds are the weights
/// of the Lagrange basis L_j on the nodes s = -r, 0, 1 (r = h_- / h):
/// @code
///   c = (-1 / (6 r (r+1)),  (1 + 3r) / (6r),  (2 + 3r) / (6 (1+r)))     r = 1: (-1, 8, 5) / 12
///   d = (-1 / (12 r (r+1)), (1 + 4r) / (12r), (1 + 2r) / (12 (1+r)))    r = 1: (-1, 10, 3) / 24
///   first step (no sample k-1): c = (0, 1/2, 1/2), d = (0, 1/3, 1/6)  (trapezoid: second order)
/// @endcode
/// The velocity and position integrals are exact for a world acceleration
/// quadratic in time (local error O(h^4), global O(h^3)). The rotation is
/// exact for a constant body rate (the spin), and otherwise has local error
/// O(h^4) (quadratic rate, plus the commutator term exact for a linear rate).
/// This is FAST-LIO2's "midpoint of consecutive samples" raised by one order:
/// at 200 Hz, 9.3 rad/s and a translation of 0.5 m at 0.5 Hz, the pose is
/// reproduced to 2.3e-7 m over 1 s; an IMU 0.11 m off the spin axis (the
/// Imu block on PrescribedSpin), whose acceleration turns at 9.3 rad/s, to
/// 4.9e-6 m over 1 s and 2.2e-7 m over a 0.1 s frame (tests/systems/estimators/).
///
/// ## Error state (18), right perturbation
/// @code
///   dx = (dp, dv, dtheta, db_g, db_a, dg)    indices 0, 3, 6, 9, 12, 15
///   p = p^ + dp,  v = v^ + dv,  R = R^ Exp(dtheta),  b = b^ + db,  g = g^ + dg
/// @endcode
/// (gravity as a free 3-vector; FAST-LIO2 keeps it on S2, 2 dof). Linearizing
/// the step, dx_k+1 = F_x dx_k + F_w w with w = (n_g, n_a, w_bg, w_ba) (12):
/// n_g, n_a the measurement noise of the step's samples (one value for the
/// step, shared by its samples: w_m = w + b_g + n_g, f_m = f + b_a + n_a, so
/// they enter as the biases do), w_bg, w_ba the bias increments over the step. With [u]x the skew matrix, Jr the right Jacobian
/// of SO(3), u_j = E_j f_j, A_j = dA_j / db_g:
/// @code
///   da_j/dtheta = -R_k [u_j]x,   da_j/db_a = -R_k E_j,   da_j/dg = I
///   da_1/db_g   = -R_k E_1 [f_1]x Jr(Omega) dOmega/db_g,   dOmega/db_g = -h I + h^2/12 ([w_1]x - [w_0]x)
///   da_-1/db_g  = -R_k E_-1 [f_-1]x Jr(psi) h_-,  psi = -h_- (w_-1 + w_0) / 2,   da_0/db_g = 0
///   F_x: dp' = dp + h dv + h^2 sum d_j da_j,   dv' = dv + h sum c_j da_j,
///        dtheta' = E_1^T dtheta + Jr(Omega) dOmega/db_g db_g,   db', dg' = db, dg
///   F_w = [F_x(:, b_g) F_x(:, b_a)] without their bias rows, and I in the bias rows for w_bg, w_ba
///   P  <- F_x P F_x^T + F_w Q F_w^T
/// @endcode
/// Q for densities N (white noise, q / sqrt(Hz)) and K (bias walk, q / s /
/// sqrt(Hz)) over a step h: N^2 / h (the variance of the step's mean) and K^2 h.

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace spinner::systems::estimators {

constexpr int kErrorStateSize = 18;
constexpr int kNoiseSize = 12;
/// Offsets of the error-state blocks.
constexpr int kP = 0, kV = 3, kTheta = 6, kBg = 9, kBa = 12, kG = 15;

using ErrorCovariance = Eigen::Matrix<double, kErrorStateSize, kErrorStateSize>;
using NoiseJacobian = Eigen::Matrix<double, kErrorStateSize, kNoiseSize>;
using NoiseCovariance = Eigen::Matrix<double, kNoiseSize, kNoiseSize>;
using ErrorVector = Eigen::Matrix<double, kErrorStateSize, 1>;

struct NominalState {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();    ///< m, origin of I in W
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();    ///< m/s, of I's origin in W
  Eigen::Quaterniond q_WI = Eigen::Quaterniond::Identity();
  Eigen::Vector3d b_g = Eigen::Vector3d::Zero();    ///< rad/s, in I
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();    ///< m/s^2, in I
  Eigen::Vector3d g_W = Eigen::Vector3d(0.0, 0.0, -9.81);
};

/// One IMU sample: measured rate and specific force in I, at time t.
struct ImuSample {
  double t = 0.0;                                   ///< s
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();   ///< rad/s
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  ///< m/s^2
};

struct PropagationJacobians {
  ErrorCovariance F_x;
  NoiseJacobian F_w;
};

/// White-noise densities and bias random walks (the Imu's ImuTriadNoise units).
struct ImuNoiseDensities {
  double gyro_noise = 0.0;       ///< rad/s/sqrt(Hz)
  double accel_noise = 0.0;      ///< m/s^2/sqrt(Hz)
  double gyro_bias_walk = 0.0;   ///< rad/s^2/sqrt(Hz)
  double accel_bias_walk = 0.0;  ///< m/s^3/sqrt(Hz)
};

// --- SO(3) helpers ---
Eigen::Matrix3d Skew(const Eigen::Vector3d& u);
Eigen::Quaterniond ExpQuaternion(const Eigen::Vector3d& phi);
Eigen::Matrix3d ExpMatrix(const Eigen::Vector3d& phi);
/// The rotation vector of q (angle in [0, pi]).
Eigen::Vector3d LogQuaternion(const Eigen::Quaterniond& q);
/// Jr(phi): Exp(phi + d) = Exp(phi) Exp(Jr(phi) d) to first order.
Eigen::Matrix3d RightJacobian(const Eigen::Vector3d& phi);

/// x [+] dx (the error-state convention above) and y [-] x (the dx with x [+] dx = y).
NominalState BoxPlus(const NominalState& x, const ErrorVector& dx);
ErrorVector BoxMinus(const NominalState& y, const NominalState& x);

/// One step from `current` (the time of `x`) to `next`; `previous` (may be
/// null) raises the order (file comment). Fills `jacobians` if not null.
/// Throws std::invalid_argument naming the field if a sample holds a NaN or
/// infinity ("gyro", "accel", "t"), if dt = next.t - current.t <= 0, or the
/// previous sample is not before the current one ("previous dt").
NominalState Propagate(const NominalState& x, const ImuSample* previous, const ImuSample& current,
                       const ImuSample& next, PropagationJacobians* jacobians = nullptr);

/// Q for a step of `dt` (file comment). Throws std::invalid_argument naming a negative density or dt <= 0.
NoiseCovariance DiscreteNoiseCovariance(const ImuNoiseDensities& densities, double dt);

/// P <- F_x P F_x^T + F_w Q F_w^T.
void PropagateCovariance(const PropagationJacobians& jacobians, const NoiseCovariance& Q, ErrorCovariance* P);

/// The nominal pose (and velocity) at one sample time.
struct ImuPose {
  double t = 0.0;
  Eigen::Quaterniond q_WI = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();
};

/// Interpolates between poses a and b (a.t <= t <= b.t): slerp in rotation,
/// linear in position and velocity.
ImuPose InterpolatePose(const ImuPose& a, const ImuPose& b, double t);

/// Runs Propagate and PropagateCovariance over a stream of samples, keeping the
/// pose at each sample since the last BeginFrame (the first one: the pose the
/// frame starts from). Allocation-free while the buffer stays within `reserve`.
class ImuIntegrator {
 public:
  explicit ImuIntegrator(int reserve_samples = 64, const ImuNoiseDensities& noise = {});

  /// Starts from state `x` at the time of `sample`; `previous` (optional, the
  /// sample before) lets the first step be third order too. Clears the poses.
  void Reset(const NominalState& x, const ErrorCovariance& P, const ImuSample& sample,
             const ImuSample* previous = nullptr);
  /// Propagates the state and covariance to the new sample's time and records its pose.
  /// Throws as Propagate does (nothing changes then).
  void Add(const ImuSample& sample);
  /// Keeps only the last pose: the start of the next frame.
  void BeginFrame();
  /// Drops the poses before t but the last one at or before it, so that the poses still span
  /// [t, time()] (a frame that started before the last update keeps what it needs).
  void DiscardPosesBefore(double t);

  const NominalState& state() const { return x_; }
  /// Replaces the state and covariance at the current time (after an update). The recorded
  /// poses follow it rigidly: each is moved by the correction X' X^-1 of the current pose (so
  /// the motion between any two of them, which de-skew uses, is unchanged), and velocities
  /// are rotated by it and shifted by the velocity correction.
  void SetState(const NominalState& x, const ErrorCovariance& P);
  const ErrorCovariance& covariance() const { return P_; }
  double time() const { return current_.t; }
  const std::vector<ImuPose>& poses() const { return poses_; }
  /// The pose at t, interpolated between the recorded ones; throws
  /// std::out_of_range if t is outside them.
  ImuPose PoseAt(double t) const;

 private:
  ImuNoiseDensities noise_;
  NominalState x_;
  ErrorCovariance P_ = ErrorCovariance::Zero();
  ImuSample previous_, current_;
  bool has_previous_ = false, started_ = false;
  std::vector<ImuPose> poses_;
};

}  // namespace spinner::systems::estimators
