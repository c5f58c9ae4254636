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
// time), n (1: 0 before the first sample, 1 after).
constexpr int kY = 0, kB = 6, kT = 12, kN = 13, kStateSize = 14;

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
}

}  // namespace

void SetMid360ImuMount(const Eigen::Vector3d& p_BS, const Eigen::Quaterniond& q_BS, ImuParams* params) {
  params->q_BI = q_BS.normalized();
  params->p_BI_m = p_BS + params->q_BI * Mid360ImuOffset();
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
  DeclareVectorOutputPort("gyro", 3, &Imu::CalcGyro, OutputDependence::kStateOnly);
  DeclareVectorOutputPort("accel", 3, &Imu::CalcAccel, OutputDependence::kStateOnly);
  DeclareVectorOutputPort("imu", 6, &Imu::CalcImu, OutputDependence::kStateOnly);
  DeclareVectorOutputPort("imu_stamped", 7, &Imu::CalcImuStamped, OutputDependence::kStateOnly);
  DeclareDiscreteState(Eigen::VectorXd::Zero(kStateSize));
  DeclarePeriodicDiscreteUpdateEvent(1.0 / p.rate_hz, 0.0, &Imu::Sample);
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
  const Eigen::Matrix<double, 6, 1> truth =
      CalcTruth(get_input_port(0).Eval(context), get_input_port(1).Eval(context), get_input_port(2).Eval(context));
  const std::uint64_t k = static_cast<std::uint64_t>(std::max(0LL, std::llround(context.get_time() * p.rate_hz)));
  const Eigen::VectorXd& x = context.get_discrete_state(0);
  Eigen::VectorXd& out = next->get_mutable_vector(0);
  for (int i = 0; i < 6; ++i) {
    const ImuTriadNoise& n = i < 3 ? p.gyro : p.accel;
    const std::uint64_t counter = 6 * k + static_cast<std::uint64_t>(i);
    const double b = x[kB + i] + n.bias_random_walk * std::sqrt(dt) * GaussianFromBits(RandomBits(key_walk_, counter));
    double y = (1.0 + scale_error_[i]) * truth[i] + turn_on_bias_[i] + b +
               n.white_noise_density / std::sqrt(dt) * GaussianFromBits(RandomBits(key_white_, counter));
    y = std::clamp(y, -n.saturation, n.saturation);
    if (n.resolution > 0.0) y = n.resolution * std::round(y / n.resolution);
    out[kY + i] = y;
    out[kB + i] = b;
  }
  out[kT] = static_cast<double>(k) / p.rate_hz;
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
