#include "spinner/viewer/replay_manifest.h"

#include <nlohmann/json.hpp>

namespace spinner::viewer {

std::string LayerFileName(Layer layer) { return std::string(LayerName(layer)) + ".bin"; }

std::string FormatManifest(const ReplayManifest& m) {
  nlohmann::ordered_json j;
  j["format"] = kReplayFormat;
  j["version"] = kReplayVersion;
  j["study"] = m.study;
  if (m.live) j["live"] = true;
  j["t0"] = m.t0;
  j["t1"] = m.t1;
  j["frame"] = "W: world, z up, metres; quaternions (w, x, y, z) rotate body to W";
  const VehicleGeometry& v = m.vehicle;
  j["vehicle"] = {{"rotors", v.rotors},
                  {"arm_length_m", v.arm_length_m},
                  {"rotor_radius_m", v.rotor_radius_m},
                  {"rotor_angles_rad", v.rotor_angles_rad},
                  {"lidar_position_B", {v.lidar_position_B.x(), v.lidar_position_B.y(), v.lidar_position_B.z()}},
                  {"lidar_quaternion_B",
                   {v.lidar_quaternion_B[0], v.lidar_quaternion_B[1], v.lidar_quaternion_B[2], v.lidar_quaternion_B[3]}}};
  nlohmann::ordered_json layers = nlohmann::ordered_json::object();
  for (const LayerSummary& l : m.layers) {
    nlohmann::ordered_json e = {{"file", LayerFileName(l.layer)}, {"records", l.records}, {"bytes", l.bytes}};
    if (l.point_budget > 0) e["point_budget"] = l.point_budget;
    layers[LayerName(l.layer)] = e;
  }
  j["layers"] = layers;
  return j.dump(2) + "\n";
}

}  // namespace spinner::viewer
