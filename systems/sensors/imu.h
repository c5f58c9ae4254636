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
///                     a_WB_W (m/s^2) of Bo          |     |--> imu_stamped [7] [t_k + time_offset_s; gyro; accel]
///   rotor_speed [3]   rev/min (only with vibration)->|     |
///                                                   +-----+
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
///   theta_i,k = theta_i,k-1 + 2 pi dt (rpm_i,k-1 + rpm_i,k) / 120,  theta_i,0 = phi_i
///   v_B   = sum_i sum_h (cos(h theta_i,k), spin_i sin(h theta_i,k), 0)   (rotor vibration, B)
///   truth += (A_g R_BI^T v_B,  A_a R_BI^T v_B)          (only with vibration)
///   b_g   += G (.) f_I                                  (g-sensitivity, per axis, f_I the specific force)
///   b_k   = b_k-1 + K sqrt(dt) n_k,  b_-1 = 0           (bias random walk, per axis)
///   y     = (1 + s + s_c) truth + b_on + b_c + b_k + N / sqrt(dt) w_k
///   y     <- clamp(y, -saturation, saturation), then rounded to `resolution`
///   stamp = t_k + time_offset_s
/// @endcode
/// n_k, w_k ~ N(0, 1) independent per axis and sample; the turn-on bias b_on ~
/// N(0, turn_on_bias_sigma^2) and the scale error s ~ N(0, scale_error_sigma^2)
/// are drawn once per axis from the seed; b_c (`bias`) and s_c (`scale_error`) are
/// deterministic, for sweeps that put them at a datasheet's bounds. So a white-noise density
/// N gives an Allan deviation N / sqrt(tau) (N at tau = 1 s), and K adds K sqrt(tau / 3).
/// Random numbers are counter-based (noise.h) on (seed, k): a seed is a
/// stream per sensor, the same on every run and platform.
///
/// Vibration (ImuVibration): each rotor i (speed rpm_i from the `rotor_speed` input, angle
/// theta_i integrated sample by sample, so a changing speed is followed) shakes the sensor,
/// at each harmonic h of its rotation (1: imbalance; 3: blade pass of a 3-blade propeller),
/// with a vector of amplitude A rotating in the rotor plane (x_B, y_B) at h theta_i, in the
/// rotor's spin sense. phi_i is drawn from the seed. The model is sampled at t_k only, so a
/// vibration above rate_hz / 2 aliases: a rotor at f_r shows at |h f_r - round(h f_r / rate) rate|.
/// A real IMU low-passes its internal samples before it decimates them to the output rate;
/// with filter_cutoff_hz > 0 each rotor's harmonic at f = h rpm_i / 60 passes that filter, a
/// 2nd-order Butterworth H(s) = w_c^2 / (s^2 + sqrt(2) w_c s + w_c^2), in steady state: its
/// amplitude times |H(j 2 pi f)| and its phase shifted by arg H (the rotor speed changes slowly
/// against the filter). filter_cutoff_hz = 0: no filter (the worst case, every alias at full
/// amplitude).
/// The `rotor_speed` port exists only when an amplitude is > 0; a diagram that leaves it
/// unconnected fails to build (DiagramBuilder::Build names the port).
///
/// time_offset_s is a clock error: the sample measured at t_k carries the stamp t_k + offset
/// (imu_stamped only: gyro, accel and imu are the same values). A consumer that aligns this IMU
/// with another sensor by stamps (the LIO with the LiDAR) is misaligned by the offset.

#include <cstdint>
#include <vector>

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
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();         ///< b_c: q, a constant bias per axis
  Eigen::Vector3d scale_error = Eigen::Vector3d::Zero();  ///< s_c: 1, a constant scale error per axis
};

/// Rotor vibration at the IMU (the file comment). Off while both amplitudes are 0.
struct ImuVibration {
  double accel_m_s2 = 0.0;   ///< A_a: per rotor and harmonic
  double gyro_rad_s = 0.0;   ///< A_g: per rotor and harmonic
  std::vector<double> harmonics{1.0, 3.0};  ///< multiples of each rotor's rotation frequency, > 0
  Eigen::Vector3d spin{1.0, -1.0, -1.0};    ///< each rotor's spin sense about z_B (+1 or -1)
  double filter_cutoff_hz = 0.0;            ///< the IMU's own low-pass (the file comment); 0: none
  bool enabled() const { return accel_m_s2 > 0.0 || gyro_rad_s > 0.0; }
};

/// The gain and phase (rad) of ImuVibration's 2nd-order Butterworth low-pass at `f_hz` for a
/// cutoff `cutoff_hz` (gain 1, phase 0 for cutoff 0: no filter).
void ButterworthResponse(double f_hz, double cutoff_hz, double* gain, double* phase);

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
  /// G: the gyro's bias per unit specific force on the same axis, rad/s per m/s^2.
  Eigen::Vector3d gyro_g_sensitivity_rad_s_per_m_s2 = Eigen::Vector3d::Zero();
  ImuVibration vibration;
  double time_offset_s = 0.0;  ///< the stamps' error, s (|offset| <= 1 s)
  std::uint64_t seed = 1;
};

/// Sets `params`' mount to a Mid-360's IMU for a Mid-360 mounted at (p_BS, q_BS).
void SetMid360ImuMount(const Eigen::Vector3d& p_BS_m, const Eigen::Quaterniond& q_BS, ImuParams* params);

class Imu final : public LeafSystem {
 public:
  /// Throws std::invalid_argument naming the parameter if one is negative (but the
  /// constant biases, scale errors, g-sensitivities and the time offset, which may be),
  /// not finite, or (rate, saturation, harmonics) not positive.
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
  /// Only with vibration (ImuVibration::enabled()); throws std::logic_error otherwise.
  const InputPort& get_rotor_speed_input_port() const;
  bool has_rotor_speed_input_port() const { return num_input_ports() > 3; }
  /// The rotors' phase offsets phi_i this seed drew (rad).
  const Eigen::Vector3d& rotor_phase() const { return rotor_phase_; }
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
  Eigen::Vector3d rotor_phase_ = Eigen::Vector3d::Zero();
};

}  // namespace spinner::systems
