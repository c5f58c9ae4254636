#include "examples/support/flight_config.h"

#include <gtest/gtest.h>

#include <string>

#include "tests/test_utilities/expect_message.h"

namespace spinner::examples {
namespace {

using ::spinner::testing::MessageOf;

study::Config Defaults() {
  return study::Config::FromDefaults(std::string(physics::DefaultSpinnerYaml()) +
                              std::string(FlightConfigYaml()));
}

TEST(FlightConfigTest, DefaultsAreThePapersAndTheVehiclesFieldsAreFilledIn) {
  const study::Config c = Defaults();
  const physics::SpinnerParams vehicle = physics::DefaultSpinnerParams();
  const diagrams::FlightStackParams p = LoadFlightStackParams(c, vehicle);
  EXPECT_EQ(p.nmpc.horizon_stages, 20);
  EXPECT_DOUBLE_EQ(p.nmpc.stage_dt_s, 0.05);
  EXPECT_EQ(p.nmpc.q_position, Eigen::Vector3d(100, 100, 800));  // Table III
  EXPECT_EQ(p.nmpc.q_tilt, Eigen::Vector2d(60, 60));
  EXPECT_DOUBLE_EQ(p.nmpc.model.mass_kg, vehicle.mass_kg);
  EXPECT_DOUBLE_EQ(p.nmpc.thrust_coeff_n_per_rpm2, vehicle.thrust_coeff_n_per_rpm2);
  EXPECT_GT(p.nmpc.model.yaw_damping_n_m_s, 0.0);
  EXPECT_TRUE(p.use_indi);
  EXPECT_TRUE(p.use_disturbance_observer);
  // The NMPC's first solve is one state sample after t = 0; the observer runs at that rate.
  const systems::StateSensorParams s = LoadStateSensorParams(c);
  EXPECT_DOUBLE_EQ(p.nmpc.start_offset_s, 1.0 / s.rate_hz);
  EXPECT_DOUBLE_EQ(p.disturbance.rate_hz, s.rate_hz);
}

TEST(FlightConfigTest, RejectedValuesNameTheirKeys) {
  study::Config c = Defaults();
  c.Set("controller.nmpc.rate_hz", "-5");
  EXPECT_NE(MessageOf([&] { LoadFlightStackParams(c, physics::DefaultSpinnerParams()); })
                .find("controller.nmpc.rate_hz"),
            std::string::npos);
  c = Defaults();
  c.Set("controller.indi.filter_cutoff_hz", "400");
  EXPECT_NE(MessageOf([&] { LoadFlightStackParams(c, physics::DefaultSpinnerParams()); })
                .find("controller.indi.filter_cutoff_hz"),
            std::string::npos);
  c = Defaults();
  c.Set("controller.nmpc.q_tilt", "[1, 2, 3]");
  EXPECT_NE(MessageOf([&] { LoadFlightStackParams(c, physics::DefaultSpinnerParams()); })
                .find("controller.nmpc.q_tilt"),
            std::string::npos);
  c = Defaults();
  c.Set("sensors.state.sigma_position_m", "-1");
  EXPECT_NE(MessageOf([&] { LoadStateSensorParams(c); }).find("sensors.state.sigma_position_m"),
            std::string::npos);
}

}  // namespace
}  // namespace spinner::examples
