#pragma once
/// @file
/// The replay's manifest.json (docs/replay.md): what a replay folder holds -- the format and its
/// version, the study, the time range, the vehicle's geometry (the viewer draws the model from
/// it) and per layer its file, record count and byte size. The live stream's first message is
/// the same text with `"live": true` and record counts of 0.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "spinner/viewer/record_sink.h"

namespace spinner::viewer {

/// "spinner-replay" and the version this code writes.
constexpr const char* kReplayFormat = "spinner-replay";
constexpr int kReplayVersion = 1;

/// What the viewer draws the vehicle from.
struct VehicleGeometry {
  int rotors = 3;
  double arm_length_m = 0.0;    ///< hub distance from the body's z axis
  double rotor_radius_m = 0.0;
  std::vector<double> rotor_angles_rad;  ///< each hub's azimuth in B, from +x
  Eigen::Vector3d lidar_position_B = Eigen::Vector3d::Zero();
  Eigen::Vector4d lidar_quaternion_B{1.0, 0.0, 0.0, 0.0};  ///< (w, x, y, z), the sensor in B
};

/// One layer's entry: its file is "<LayerName>.bin".
struct LayerSummary {
  Layer layer = Layer::kPoses;
  std::uint64_t records = 0;
  std::uint64_t bytes = 0;    ///< the file's size: every record with its 4-byte length prefix
  int point_budget = 0;       ///< frames: replay.frame_points (0: not written)
};

struct ReplayManifest {
  std::string study;
  double t0 = 0.0, t1 = 0.0;  ///< the first and last record's time (0, 0 without records)
  VehicleGeometry vehicle;
  std::vector<LayerSummary> layers;  ///< the layers the flight has, in code order
  bool live = false;                 ///< written as "live": true (the live stream's first message)
};

/// The manifest as JSON text (docs/replay.md's keys).
std::string FormatManifest(const ReplayManifest& manifest);

/// A layer's file name, "<LayerName>.bin".
std::string LayerFileName(Layer layer);

}  // namespace spinner::viewer
