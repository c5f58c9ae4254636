#pragma once
/// @file
/// ThrustToRpm: rotor thrusts to motor speed commands by the static thrust model alone,
/// rpm_i = clamp(sqrt(max(u_i, 0) / k_t), min_rpm, max_rpm) (Eq. 5, u = k_t w^2;
/// vehicle::VehicleModel::CalcRpmForThrusts). It takes INDI's place when the NMPC drives the
/// motors directly (the ablation "nmpc_only").
///
/// @code
///                          +-------------+
///   thrusts [3] N  ------->| ThrustToRpm |---> rpm_cmd [3] rev/min   (direct feedthrough)
///                          +-------------+
/// @endcode
/// A non-finite thrust gives min_rpm for that rotor (never NaN).

#include "spinner/systems/framework/leaf_system.h"
#include "spinner/vehicle/vehicle_model.h"

namespace spinner::systems {

class ThrustToRpm final : public LeafSystem {
 public:
  /// @throws std::invalid_argument as ValidateVehicleModel.
  explicit ThrustToRpm(const vehicle::VehicleModel& model);

  const vehicle::VehicleModel& model() const { return model_; }

  const InputPort& get_thrusts_input_port() const { return get_input_port(0); }
  const OutputPort& get_rpm_cmd_output_port() const { return get_output_port(0); }

 private:
  void CalcRpm(const Context& context, Eigen::VectorXd* y) const;
  vehicle::VehicleModel model_;
};

}  // namespace spinner::systems
