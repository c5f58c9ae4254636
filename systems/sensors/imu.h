#pragma once
/// @file
/// Imu: a MEMS gyroscope and accelerometer (the Mid-360's built-in ICM40609),
/// sampled at 200 Hz, with the usual error model.
///
/// @code
///                                                   +-----+
///   pose [7]          p_WB (m, W), q_WB (w,x,y,z) ->|     |--> gyro [3]  rad/s, I (measured w_WI)
///   velocity [6]      w_WB_W (rad/s), v_WB_W (m/s)->| Imu |--> accel [3] m/s^2, I (measured specific force)
///   acceleration [6]  alpha_WB_W (rad/s^2),       ->|     |--> imu [6]   [gyro; accel]
///                     a_WB_W (m/s^2) of Bo          +-----+--> imu_stamped [7] [t_k; gyro; accel]
/// @endcode
/// The inputs have SimbodyPlant's layout (and PrescribedSpin's). I is the
/// sensor's frame, mounted at X_BI (by default the Mid-360's IMU: 11.0,
/// 23.29, -44.12 mm from the point-cloud origin, axes aligned with it, on the
/// default Lidar mount). Outputs depend on state only: each holds the last
/// sample (a zero-order hold), zero before the first; imu_stamped carries the sample's time
/// t_k (-inf before the first), so that a consumer (the LIO) can tell a new sample from a held one.
///
/// At t_k = k / rate_hz (k >= 0), with dt = 1 / rate_hz:
/// @code
///   r_W   = R_WB p_BI                                   (mount lever arm)
///   a_I   = a_Bo + alpha x r_W + w x (w x r_W)          (rigid-body acceleration of the mount)
///   truth = (R_WI^T w_W,  R_WI^T (a_I - g_W))           (rate and specific force in I)
///   b_k   = b_k-1 + K sqrt(dt) n_k,  b_-1 = 0           (bias random walk, per axis)
///   y     = (1 + s) truth + b_on + b_k + N / sqrt(dt) w_k
///   y     <- clamp(y, -saturation, saturation), then rounded to `resolution`
/// @endcode
/// n_k, w_k ~ N(0, 1) independent per axis and sample; the turn-on bias b_on ~
/// N(0, turn_on_bias_sigma^2) and the scale error s ~ N(0, scale_error_sigma^2)
/// are drawn once per axis from the seed. So a white-noise density N gives an
/// Allan deviation N / sqrt(tau) (N at tau = 1 s), and K adds K sqrt(tau / 3).
/// Random numbers are counter-based (noise.h) on (seed, k): a seed is a
/// stream per sensor, the same on every run and platform.

#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {

/// One triad's error model (units of the measured quantity q: rad/s or m/s^2).
struct ImuTriadNoise {
  double white_noise_density = 0.0;  ///< N: q / sqrt(Hz)
  double bias_random_walk = 0.0;     ///< K: q / s / sqrt(Hz) (= q per sqrt(s) of drift)
  double turn_on_bias_sigma = 0.0;   ///< q, 1 sigma per axis
  double scale_error_sigma = 0.0;    ///< 1, 1 sigma per axis
  double saturation = 0.0;           ///< q; |y| <= saturation (must be > 0)
  double resolution = 0.0;           ///< q per LSB; 0: no quantization
};

/// The Mid-360's IMU offset in its point-cloud frame S (m).
inline Eigen::Vector3d Mid360ImuOffset() { return Eigen::Vector3d(0.011, 0.02329, -0.04412); }

struct ImuParams {
  double rate_hz = 200.0;
  /// Defaults of a consumer MEMS IMU of the ICM-4xxxx class (assumed typical
  /// values, not the ICM40609's datasheet): gyro 0.0038 deg/s/sqrt(Hz), turn-on
  /// 0.2 deg/s, 0.3 % scale; 2000 deg/s full scale, 16-bit.
  ImuTriadNoise gyro{6.6e-5, 2.0e-5, 3.5e-3, 3.0e-3, 2000.0 * 3.14159265358979323846 / 180.0,
                     2000.0 / 32768.0 * 3.14159265358979323846 / 180.0};
  /// Accelerometer 100 ug/sqrt(Hz), turn-on 7 mg, 0.3 % scale; 16 g, 16-bit.
  ImuTriadNoise accel{9.8e-4, 1.0e-4, 0.07, 3.0e-3, 16.0 * 9.80665, 16.0 * 9.80665 / 32768.0};
  /// X_BI: the default Lidar mount (0, 0, 0.08) m tilted 15 deg about y_B, plus the IMU's offset in S.
  Eigen::Quaterniond q_BI = Eigen::Quaterniond(Eigen::AngleAxisd(15.0 * 3.14159265358979323846 / 180.0,
                                                                 Eigen::Vector3d::UnitY()));
  Eigen::Vector3d p_BI_m = Eigen::Vector3d(0.0, 0.0, 0.08) + q_BI * Mid360ImuOffset();
  Eigen::Vector3d gravity_W = Eigen::Vector3d(0.0, 0.0, -9.81);
  std::uint64_t seed = 1;
};

/// Sets `params`' mount to a Mid-360's IMU for a Mid-360 mounted at (p_BS, q_BS).
void SetMid360ImuMount(const Eigen::Vector3d& p_BS_m, const Eigen::Quaterniond& q_BS, ImuParams* params);

class Imu final : public LeafSystem {
 public:
  /// Throws std::invalid_argument naming the parameter if one is negative,
  /// not finite, or (rate, saturation) not positive.
  explicit Imu(const ImuParams& params = {});

  const ImuParams& params() const { return params_; }
  /// The turn-on biases and scale errors this seed drew ([gyro; accel], per axis).
  const Eigen::Matrix<double, 6, 1>& turn_on_bias() const { return turn_on_bias_; }
  const Eigen::Matrix<double, 6, 1>& scale_error() const { return scale_error_; }
  /// The error-free measurement [w_I; f_I] for the given inputs.
  Eigen::Matrix<double, 6, 1> CalcTruth(const Eigen::Ref<const Eigen::VectorXd>& pose,
                                        const Eigen::Ref<const Eigen::VectorXd>& velocity,
                                        const Eigen::Ref<const Eigen::VectorXd>& acceleration) const;

  const InputPort& get_pose_input_port() const { return get_input_port(0); }
  const InputPort& get_velocity_input_port() const { return get_input_port(1); }
  const InputPort& get_acceleration_input_port() const { return get_input_port(2); }
  const OutputPort& get_gyro_output_port() const { return get_output_port(0); }
  const OutputPort& get_accel_output_port() const { return get_output_port(1); }
  const OutputPort& get_imu_output_port() const { return get_output_port(2); }
  const OutputPort& get_imu_stamped_output_port() const { return get_output_port(3); }

 private:
  void Sample(const Context& context, DiscreteValues* next) const;
  void CalcGyro(const Context& context, Eigen::VectorXd* y) const;
  void CalcAccel(const Context& context, Eigen::VectorXd* y) const;
  void CalcImu(const Context& context, Eigen::VectorXd* y) const;
  void CalcImuStamped(const Context& context, Eigen::VectorXd* y) const;

  ImuParams params_;
  std::uint64_t key_white_ = 0, key_walk_ = 0;
  Eigen::Matrix<double, 6, 1> turn_on_bias_, scale_error_;
};

}  // namespace spinner::systems
