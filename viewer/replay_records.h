#pragma once
/// @file
/// The replay's records (docs/replay.md) as plain structs, their encoding into a payload and
/// their decoding from one.
///
/// Encode*(record, &buffer) replaces `buffer`'s contents with the record's payload: little-endian,
/// starting with its f64 time, arrays at the offsets docs/replay.md lists, zero-padded to a
/// multiple of 4. The buffer keeps its capacity, so a recorder that reuses one buffer allocates
/// only while its records grow. Decode*(payload, bytes) is the inverse (for tests and for C++
/// readers of a replay); it throws std::invalid_argument naming the record and what is wrong
/// when the payload's size does not match its counts.
///
/// Frames are quantized (EncodeFrame):
/// @code
///   scale = max(max_i |raw_i - origin|_inf, max_i |deskewed_i - origin|_inf) / 32767  (metres a unit;
///           kMinFrameScale if the points all lie at the origin)
///   q     = round((p - origin) / scale)  in [-32767, 32767]       p = origin + scale q  (error <= scale / 2)
///   dt    = round(65535 (t_i - t_start) / (t - t_start))  clamped to [0, 65535]  (0 if t == t_start)
/// @endcode
/// The number of points of a frame must be even (std::invalid_argument otherwise): then the
/// de-skewed and time arrays start 4-byte aligned and the record needs no padding.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace spinner::viewer {

/// A reusable payload buffer.
using Bytes = std::vector<std::uint8_t>;

/// poses (code 1): 112 bytes. Quaternions (w, x, y, z), body to W; NaN: not known.
struct PoseRecord {
  double t = 0.0;
  Eigen::Vector3f true_p = Eigen::Vector3f::Constant(NAN);
  Eigen::Vector4f true_q = Eigen::Vector4f::Constant(NAN);
  Eigen::Vector3f est_p = Eigen::Vector3f::Constant(NAN);
  Eigen::Vector4f est_q = Eigen::Vector4f::Constant(NAN);
  Eigen::Vector3f ref_p = Eigen::Vector3f::Constant(NAN);
  Eigen::Vector3f v_W = Eigen::Vector3f::Constant(NAN);       ///< true, else estimated
  Eigen::Vector3f omega_B = Eigen::Vector3f::Constant(NAN);   ///< true, else measured
  Eigen::Vector3f rotor_rad_s = Eigen::Vector3f::Constant(NAN);  ///< true, else commanded
};
constexpr std::size_t kPoseRecordBytes = 112;

/// horizon (code 2): 20 + 24 n bytes.
struct HorizonRecord {
  double t = 0.0;
  float solve_ms = 0.0f;
  std::uint32_t status = 0;        ///< 0 solved, else the NMPC's failure status
  std::vector<Eigen::Vector3f> p;    ///< the predicted positions, node 0 first
  std::vector<Eigen::Vector3f> ref;  ///< the reference positions of the same nodes (as many)
};

/// frames (code 3): 40 + 14 n bytes (n even). Points in W.
struct FrameRecord {
  double t = 0.0;        ///< the frame's end, the time it is de-skewed to
  double t_start = 0.0;  ///< its first point's time
  std::uint32_t frame_index = 0;
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();  ///< the sensor's origin in W at t
  std::vector<Eigen::Vector3f> raw;       ///< placed with the pose at t alone
  std::vector<Eigen::Vector3f> deskewed;  ///< each with the pose at its own time (as many)
  std::vector<double> point_t;            ///< each point's time, in [t_start, t] (as many)
  /// Decoded records only: the scale they were quantized with (EncodeFrame computes its own).
  float scale = 0.0f;
};
constexpr float kMinFrameScale = 1e-6f;

/// lio_map (code 4): 16 + 12 n bytes.
struct MapRecord {
  double t = 0.0;
  std::uint32_t total = 0;          ///< points in the map now
  std::vector<Eigen::Vector3f> added;  ///< added since the previous record
};

/// occupancy (code 5): 20 + 12 (n_added + n_removed) bytes.
struct OccupancyRecord {
  double t = 0.0;
  float voxel_m = 0.0f;
  std::vector<Eigen::Vector3f> added, removed;  ///< voxel centres in W
};

/// plans (code 6): 32 + 12 n bytes.
struct PlanRecord {
  double t = 0.0;  ///< when it was published
  double t_begin = 0.0, t_end = 0.0;
  std::vector<Eigen::Vector3f> p;  ///< evenly spaced in [t_begin, t_end]
};

void EncodePose(const PoseRecord& r, Bytes* out);
void EncodeHorizon(const HorizonRecord& r, Bytes* out);
void EncodeFrame(const FrameRecord& r, Bytes* out);
void EncodeMap(const MapRecord& r, Bytes* out);
void EncodeOccupancy(const OccupancyRecord& r, Bytes* out);
void EncodePlan(const PlanRecord& r, Bytes* out);

PoseRecord DecodePose(const std::uint8_t* payload, std::size_t bytes);
HorizonRecord DecodeHorizon(const std::uint8_t* payload, std::size_t bytes);
/// The points dequantized (origin + scale q), point_t from dt.
FrameRecord DecodeFrame(const std::uint8_t* payload, std::size_t bytes);
MapRecord DecodeMap(const std::uint8_t* payload, std::size_t bytes);
OccupancyRecord DecodeOccupancy(const std::uint8_t* payload, std::size_t bytes);
PlanRecord DecodePlan(const std::uint8_t* payload, std::size_t bytes);

/// The f64 time every payload starts with. @throws std::invalid_argument if bytes < 8.
double RecordTime(const std::uint8_t* payload, std::size_t bytes);

/// The payloads of a layer's .bin file, in order. @throws std::runtime_error naming the file
/// if it cannot be read or ends inside a record, or a length is not a multiple of 4.
std::vector<Bytes> ReadRecordFile(const std::string& path);

}  // namespace spinner::viewer
