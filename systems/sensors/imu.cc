#include "spinner/systems/sensors/imu.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "spinner/systems/framework/state.h"
#include "spinner/systems/sensors/noise.h"

namespace spinner::systems {
namespace {

// Discrete state: y (6, the held sample), b (6, the random-walk biases), t (1, the sample's
// stamp), n (1: 0 before the first sample, 1 after), theta (3, the rotors' angles), rpm (3, the
// rotor speeds at the last sample).
constexpr int kY = 0, kB = 6, kT = 12, kN = 13, kTheta = 14, kRpm = 17, kStateSize = 20;
constexpr double kTwoPi = 6.28318530717958647692;

void CheckFinite3(const Eigen::Vector3d& v, const std::string& name) {
  if (!v.allFinite()) {
    std::ostringstream os;
    os << "Imu: parameter " << name << " must be finite, got [" << v.transpose() << "]";
    throw std::invalid_argument(os.str());
  }
}

void CheckTriad(const ImuTriadNoise& n, const std::string& name) {
  auto check = [&](double v, const char* field, bool positive) {
    if (!std::isfinite(v) || v < 0.0 || (positive && v == 0.0)) {
      std::ostringstream os;
      os << "Imu: parameter " << name << "." << field << " must be " << (positive ? "positive" : ">= 0")
         << " and finite, got " << v;
      throw std::invalid_argument(os.str());
    }
  };
  check(n.white_noise_density, "white_noise_density", false);
  check(n.bias_random_walk, "bias_random_walk", false);
  check(n.turn_on_bias_sigma, "turn_on_bias_sigma", false);
  check(n.scale_error_sigma, "scale_error_sigma", false);
  check(n.saturation, "saturation", true);
  check(n.resolution, "resolution", false);
  CheckFinite3(n.bias, name + ".bias");
  CheckFinite3(n.scale_error, name + ".scale_error");
}

void CheckVibration(const ImuVibration& v) {
  auto fail = [](const std::string& what) { throw std::invalid_argument("Imu: parameter vibration." + what); };
  if (!(std::isfinite(v.accel_m_s2) && v.accel_m_s2 >= 0.0)) {
    fail("accel_m_s2 must be >= 0 and finite, got " + std::to_string(v.accel_m_s2));
  }
  if (!(std::isfinite(v.gyro_rad_s) && v.gyro_rad_s >= 0.0)) {
    fail("gyro_rad_s must be >= 0 and finite, got " + std::to_string(v.gyro_rad_s));
  }
  for (double h : v.harmonics) {
    if (!(std::isfinite(h) && h > 0.0)) fail("harmonics must be positive and finite, got " + std::to_string(h));
  }
  if (v.enabled() && v.harmonics.empty()) fail("harmonics must not be empty when an amplitude is > 0");
  if (!(std::isfinite(v.filter_cutoff_hz) && v.filter_cutoff_hz >= 0.0)) {
    fail("filter_cutoff_hz must be >= 0 and finite, got " + std::to_string(v.filter_cutoff_hz));
  }
  for (int i = 0; i < 3; ++i) {
    if (std::abs(v.spin[i]) != 1.0) fail("spin must be +1 or -1 per rotor, got " + std::to_string(v.spin[i]));
  }
}

}  // namespace

void SetMid360ImuMount(const Eigen::Vector3d& p_BS, const Eigen::Quaterniond& q_BS, ImuParams* params) {
  params->q_BI = q_BS.normalized();
  params->p_BI_m = p_BS + params->q_BI * Mid360ImuOffset();
}

void ButterworthResponse(double f_hz, double cutoff_hz, double* gain, double* phase) {
  if (cutoff_hz <= 0.0) {
    *gain = 1.0;
    *phase = 0.0;
    return;
  }
  const double r = f_hz / cutoff_hz;  // H(j w) = 1 / (1 - r^2 + j sqrt(2) r)
  *gain = 1.0 / std::sqrt(1.0 + r * r * r * r);
  *phase = -std::atan2(std::sqrt(2.0) * r, 1.0 - r * r);
}

Imu::Imu(const ImuParams& params) : params_(params) {
  const ImuParams& p = params_;
  if (!(std::isfinite(p.rate_hz) && p.rate_hz > 0.0)) {
    throw std::invalid_argument("Imu: parameter rate_hz must be positive, got " + std::to_string(p.rate_hz));
  }
  CheckTriad(p.gyro, "gyro");
  CheckTriad(p.accel, "accel");
  if (!p.p_BI_m.allFinite() || !p.gravity_W.allFinite()) {
    throw std::invalid_argument("Imu: parameters p_BI_m and gravity_W must be finite");
  }
  CheckFinite3(p.gyro_g_sensitivity_rad_s_per_m_s2, "gyro_g_sensitivity_rad_s_per_m_s2");
  CheckVibration(p.vibration);
  if (!(std::isfinite(p.time_offset_s) && std::abs(p.time_offset_s) <= 1.0)) {
    throw std::invalid_argument("Imu: parameter time_offset_s must be finite and at most 1 s in magnitude, got " +
                                std::to_string(p.time_offset_s));
  }
  if (!(std::abs(p.q_BI.norm() - 1.0) < 1e-6)) {
    throw std::invalid_argument("Imu: parameter q_BI must be a unit quaternion, has norm " +
                                std::to_string(p.q_BI.norm()));
  }
  params_.q_BI.normalize();
  const std::uint64_t key_once = StreamKey(p.seed, 0x494D550001ull);
  key_white_ = StreamKey(p.seed, 0x494D550002ull);
  key_walk_ = StreamKey(p.seed, 0x494D550003ull);
  for (int i = 0; i < 6; ++i) {
    const ImuTriadNoise& n = i < 3 ? p.gyro : p.accel;
    turn_on_bias_[i] = n.turn_on_bias_sigma * GaussianFromBits(RandomBits(key_once, static_cast<std::uint64_t>(i)));
    scale_error_[i] = n.scale_error_sigma * GaussianFromBits(RandomBits(key_once, static_cast<std::uint64_t>(6 + i)));
  }
  DeclareVectorInputPort("pose", 7);
  DeclareVectorInputPort("velocity", 6);
  DeclareVectorInputPort("acceleration", 6);
  if (p.vibration.enabled()) {
    DeclareVectorInputPort("rotor_speed", 3);
    const std::uint64_t key_phase = StreamKey(p.seed, 0x494D550004ull);
    for (int i = 0; i < 3; ++i) {
      rotor_phase_[i] = kTwoPi * UniformFromBits(RandomBits(key_phase, static_cast<std::uint64_t>(i)));
    }
  }
  DeclareVectorOutputPort("gyro", 3, &Imu::CalcGyro, OutputDependence::kStateOnly);
  DeclareVectorOutputPort("accel", 3, &Imu::CalcAccel, OutputDependence::kStateOnly);
  DeclareVectorOutputPort("imu", 6, &Imu::CalcImu, OutputDependence::kStateOnly);
  DeclareVectorOutputPort("imu_stamped", 7, &Imu::CalcImuStamped, OutputDependence::kStateOnly);
  DeclareDiscreteState(Eigen::VectorXd::Zero(kStateSize));
  DeclarePeriodicDiscreteUpdateEvent(1.0 / p.rate_hz, 0.0, &Imu::Sample);
}

const InputPort& Imu::get_rotor_speed_input_port() const {
  if (!has_rotor_speed_input_port()) {
    throw std::logic_error("Imu: the rotor_speed input port exists only with vibration (vibration.accel_m_s2 or "
                           "vibration.gyro_rad_s > 0)");
  }
  return get_input_port(3);
}

Eigen::Matrix<double, 6, 1> Imu::CalcTruth(const Eigen::Ref<const Eigen::VectorXd>& pose,
                                           const Eigen::Ref<const Eigen::VectorXd>& velocity,
                                           const Eigen::Ref<const Eigen::VectorXd>& acceleration) const {
  const Eigen::Quaterniond q_WB = Eigen::Quaterniond(pose[3], pose[4], pose[5], pose[6]).normalized();
  const Eigen::Matrix3d R_WI = (q_WB * params_.q_BI).toRotationMatrix();
  const Eigen::Vector3d w = velocity.head<3>(), alpha = acceleration.head<3>(), a_Bo = acceleration.tail<3>();
  const Eigen::Vector3d r = q_WB * params_.p_BI_m;
  const Eigen::Vector3d a_I = a_Bo + alpha.cross(r) + w.cross(w.cross(r));
  Eigen::Matrix<double, 6, 1> truth;
  truth.head<3>() = R_WI.transpose() * w;
  truth.tail<3>() = R_WI.transpose() * (a_I - params_.gravity_W);
  return truth;
}

void Imu::Sample(const Context& context, DiscreteValues* next) const {
  const ImuParams& p = params_;
  const double dt = 1.0 / p.rate_hz;
  const Eigen::VectorXd& pose = get_input_port(0).Eval(context);
  Eigen::Matrix<double, 6, 1> truth = CalcTruth(pose, get_input_port(1).Eval(context), get_input_port(2).Eval(context));
  const std::uint64_t k = static_cast<std::uint64_t>(std::max(0LL, std::llround(context.get_time() * p.rate_hz)));
  const Eigen::VectorXd& x = context.get_discrete_state(0);
  Eigen::VectorXd& out = next->get_mutable_vector(0);
  if (p.vibration.enabled()) {
    const ImuVibration& v = p.vibration;
    const Eigen::VectorXd& rpm = get_rotor_speed_input_port().Eval(context);
    Eigen::Vector3d v_B = Eigen::Vector3d::Zero();
    for (int i = 0; i < 3; ++i) {
      // The rotor's angle by the trapezoidal rule over the sample interval (phi_i at the first).
      const double theta = x[kN] > 0.0 ? x[kTheta + i] + kTwoPi * dt * (x[kRpm + i] + rpm[i]) / 120.0
                                       : rotor_phase_[i];
      out[kTheta + i] = theta;
      out[kRpm + i] = rpm[i];
      for (double h : v.harmonics) {
        double gain = 1.0, phase = 0.0;
        ButterworthResponse(h * std::abs(rpm[i]) / 60.0, v.filter_cutoff_hz, &gain, &phase);
        v_B.x() += gain * std::cos(h * theta + phase);
        v_B.y() += gain * v.spin[i] * std::sin(h * theta + phase);
      }
    }
    const Eigen::Vector3d v_I = p.q_BI.conjugate() * v_B;
    truth.head<3>() += v.gyro_rad_s * v_I;
    truth.tail<3>() += v.accel_m_s2 * v_I;
  }
  for (int i = 0; i < 6; ++i) {
    const ImuTriadNoise& n = i < 3 ? p.gyro : p.accel;
    const std::uint64_t counter = 6 * k + static_cast<std::uint64_t>(i);
    const double b = x[kB + i] + n.bias_random_walk * std::sqrt(dt) * GaussianFromBits(RandomBits(key_walk_, counter));
    const double s_c = n.scale_error[i % 3], b_c = n.bias[i % 3];
    double y = (s_c != 0.0 ? 1.0 + scale_error_[i] + s_c : 1.0 + scale_error_[i]) * truth[i] + turn_on_bias_[i] + b +
               n.white_noise_density / std::sqrt(dt) * GaussianFromBits(RandomBits(key_white_, counter));
    if (b_c != 0.0) y += b_c;
    if (i < 3 && p.gyro_g_sensitivity_rad_s_per_m_s2[i] != 0.0) {
      y += p.gyro_g_sensitivity_rad_s_per_m_s2[i] * truth[3 + i];
    }
    y = std::clamp(y, -n.saturation, n.saturation);
    if (n.resolution > 0.0) y = n.resolution * std::round(y / n.resolution);
    out[kY + i] = y;
    out[kB + i] = b;
  }
  out[kT] = static_cast<double>(k) / p.rate_hz;
  if (p.time_offset_s != 0.0) out[kT] += p.time_offset_s;
  out[kN] = 1.0;
}

void Imu::CalcGyro(const Context& context, Eigen::VectorXd* y) const {
  *y = context.get_discrete_state(0).segment<3>(kY);
}

void Imu::CalcAccel(const Context& context, Eigen::VectorXd* y) const {
  *y = context.get_discrete_state(0).segment<3>(kY + 3);
}

void Imu::CalcImu(const Context& context, Eigen::VectorXd* y) const {
  *y = context.get_discrete_state(0).segment<6>(kY);
}

void Imu::CalcImuStamped(const Context& context, Eigen::VectorXd* y) const {
  const Eigen::VectorXd& x = context.get_discrete_state(0);
  (*y)[0] = x[kN] > 0.0 ? x[kT] : -std::numeric_limits<double>::infinity();
  y->segment<6>(1) = x.segment<6>(kY);
}

}  // namespace spinner::systems
