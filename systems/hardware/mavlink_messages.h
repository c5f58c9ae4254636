#pragma once
/// @file
/// The MAVLink 2 messages Spinner speaks (common.xml), as plain structs, with their payload
/// packing. Every multi-byte field is little-endian on the wire; the wire order is the XML
/// field order stably sorted by type size, largest first, with the extension fields (marked
/// [ext]) after all others in XML order. Arrays sort by their element size.
///
/// Each struct names its message id, CRC_EXTRA, and its payload lengths:
///   kMaxLength: all fields including extensions (what PackPayload writes),
///   kMinLength: the fields before the extensions (MAVLink 1's length).
/// A sender trims trailing zero bytes of the payload (mavlink_frame.h); a receiver
/// zero-fills the payload to kMaxLength before UnpackPayload, so an absent extension or a
/// trimmed field reads as zero.
///
/// @code
///   message                          id   CRC_EXTRA  min  max
///   HEARTBEAT                         0      50        9    9
///   ATTITUDE                         30      39       28   28
///   HIGHRES_IMU                     105      93       62   63
///   SET_ACTUATOR_CONTROL_TARGET     139     168       43   43
///   ESC_STATUS                      291      10       57   57
///   ODOMETRY                        331      91      230  233
/// @endcode
/// (CRC_EXTRA values and offsets as in MAVLink's common.xml and the generated mavlink
/// c_library_v2 headers.)

#include <array>
#include <cstddef>
#include <cstdint>

namespace spinner::systems::hardware {

/// What a parser needs to know of a message to check a frame: its CRC_EXTRA and the
/// longest payload it may carry.
struct MavlinkMessageInfo {
  std::uint32_t id = 0;
  const char* name = "";
  std::uint8_t crc_extra = 0;
  std::uint8_t min_length = 0;
  std::uint8_t max_length = 0;
};

/// The messages of this file; nullptr for any other id.
const MavlinkMessageInfo* FindMavlinkMessageInfo(std::uint32_t message_id);
/// All messages of this file (kMavlinkMessageCount of them).
const MavlinkMessageInfo* MavlinkMessageInfos();
inline constexpr std::size_t kMavlinkMessageCount = 6;

/// HEARTBEAT (0): who is on the link and in what state.
/// @code
///   offset  type      field
///        0  uint32    custom_mode
///        4  uint8     type             (MAV_TYPE)
///        5  uint8     autopilot        (MAV_AUTOPILOT)
///        6  uint8     base_mode        (MAV_MODE_FLAG bits)
///        7  uint8     system_status    (MAV_STATE)
///        8  uint8     mavlink_version  (3 for MAVLink 2 senders)
///   length 9
/// @endcode
struct Heartbeat {
  static constexpr std::uint32_t kMessageId = 0;
  static constexpr std::uint8_t kCrcExtra = 50;
  static constexpr std::size_t kMinLength = 9;
  static constexpr std::size_t kMaxLength = 9;
  std::uint32_t custom_mode = 0;
  std::uint8_t type = 0;
  std::uint8_t autopilot = 0;
  std::uint8_t base_mode = 0;
  std::uint8_t system_status = 0;
  std::uint8_t mavlink_version = 3;
};

/// ATTITUDE (30): roll, pitch, yaw and their rates (rad, rad/s).
/// @code
///   offset  type      field
///        0  uint32    time_boot_ms  [ms]
///        4  float     roll          [rad]
///        8  float     pitch         [rad]
///       12  float     yaw           [rad]
///       16  float     rollspeed     [rad/s]
///       20  float     pitchspeed    [rad/s]
///       24  float     yawspeed      [rad/s]
///   length 28
/// @endcode
struct Attitude {
  static constexpr std::uint32_t kMessageId = 30;
  static constexpr std::uint8_t kCrcExtra = 39;
  static constexpr std::size_t kMinLength = 28;
  static constexpr std::size_t kMaxLength = 28;
  std::uint32_t time_boot_ms = 0;
  float roll = 0, pitch = 0, yaw = 0;
  float rollspeed = 0, pitchspeed = 0, yawspeed = 0;
};

/// HIGHRES_IMU (105): the IMU in SI units, NED body frame.
/// @code
///   offset  type      field
///        0  uint64    time_usec       [us]
///        8  float     xacc, yacc, zacc      [m/s^2]   (8, 12, 16)
///       20  float     xgyro, ygyro, zgyro   [rad/s]   (20, 24, 28)
///       32  float     xmag, ymag, zmag      [gauss]   (32, 36, 40)
///       44  float     abs_pressure    [hPa]
///       48  float     diff_pressure   [hPa]
///       52  float     pressure_alt
///       56  float     temperature     [degC]
///       60  uint16    fields_updated  (bit 0 xacc ... bit 12 temperature)
///       62  uint8     id              [ext]
///   length 63 (62 without the extension)
/// @endcode
struct HighresImu {
  static constexpr std::uint32_t kMessageId = 105;
  static constexpr std::uint8_t kCrcExtra = 93;
  static constexpr std::size_t kMinLength = 62;
  static constexpr std::size_t kMaxLength = 63;
  std::uint64_t time_usec = 0;
  float xacc = 0, yacc = 0, zacc = 0;
  float xgyro = 0, ygyro = 0, zgyro = 0;
  float xmag = 0, ymag = 0, zmag = 0;
  float abs_pressure = 0, diff_pressure = 0, pressure_alt = 0, temperature = 0;
  std::uint16_t fields_updated = 0;
  std::uint8_t id = 0;  ///< extension
};

/// SET_ACTUATOR_CONTROL_TARGET (139): direct actuator commands, normalized to -1..1
/// (single-direction throttles 0..1).
/// @code
///   offset  type      field
///        0  uint64    time_usec         [us]
///        8  float[8]  controls          (8, 12, ..., 36)
///       40  uint8     group_mlx
///       41  uint8     target_system
///       42  uint8     target_component
///   length 43
/// @endcode
struct SetActuatorControlTarget {
  static constexpr std::uint32_t kMessageId = 139;
  static constexpr std::uint8_t kCrcExtra = 168;
  static constexpr std::size_t kMinLength = 43;
  static constexpr std::size_t kMaxLength = 43;
  std::uint64_t time_usec = 0;
  std::array<float, 8> controls{};
  std::uint8_t group_mlx = 0;
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
};

/// ESC_STATUS (291): telemetry of four ESCs starting at `index`.
/// @code
///   offset  type      field
///        0  uint64    time_usec   [us]
///        8  int32[4]  rpm         [rev/min], negative in reverse  (8, 12, 16, 20)
///       24  float[4]  voltage     [V]                             (24 .. 36)
///       40  float[4]  current     [A]                             (40 .. 52)
///       56  uint8     index       of the first ESC (0, 4, ..., 60)
///   length 57
/// @endcode
struct EscStatus {
  static constexpr std::uint32_t kMessageId = 291;
  static constexpr std::uint8_t kCrcExtra = 10;
  static constexpr std::size_t kMinLength = 57;
  static constexpr std::size_t kMaxLength = 57;
  std::uint64_t time_usec = 0;
  std::array<std::int32_t, 4> rpm{};
  std::array<float, 4> voltage{};
  std::array<float, 4> current{};
  std::uint8_t index = 0;
};

/// ODOMETRY (331): a pose-and-twist estimate.
/// @code
///   offset  type       field
///        0  uint64     time_usec            [us]
///        8  float      x, y, z              [m]      (8, 12, 16)
///       20  float[4]   q (w, x, y, z)                (20 .. 32)
///       36  float      vx, vy, vz           [m/s]    (36, 40, 44)
///       48  float      rollspeed, pitchspeed, yawspeed [rad/s] (48, 52, 56)
///       60  float[21]  pose_covariance      (upper triangle of 6x6, row-major)
///      144  float[21]  velocity_covariance
///      228  uint8      frame_id             (MAV_FRAME)
///      229  uint8      child_frame_id       (MAV_FRAME)
///      230  uint8      reset_counter        [ext]
///      231  uint8      estimator_type       [ext] (MAV_ESTIMATOR_TYPE)
///      232  int8       quality              [ext] [%], -1 failed, 0 unknown
///   length 233 (230 without the extensions)
/// @endcode
struct Odometry {
  static constexpr std::uint32_t kMessageId = 331;
  static constexpr std::uint8_t kCrcExtra = 91;
  static constexpr std::size_t kMinLength = 230;
  static constexpr std::size_t kMaxLength = 233;
  std::uint64_t time_usec = 0;
  float x = 0, y = 0, z = 0;
  std::array<float, 4> q{};
  float vx = 0, vy = 0, vz = 0;
  float rollspeed = 0, pitchspeed = 0, yawspeed = 0;
  std::array<float, 21> pose_covariance{};
  std::array<float, 21> velocity_covariance{};
  std::uint8_t frame_id = 0;
  std::uint8_t child_frame_id = 0;
  std::uint8_t reset_counter = 0;   ///< extension
  std::uint8_t estimator_type = 0;  ///< extension
  std::int8_t quality = 0;          ///< extension
};

/// Writes the message's kMaxLength payload bytes (untrimmed) to `payload`.
void PackPayload(const Heartbeat& message, std::uint8_t* payload);
void PackPayload(const Attitude& message, std::uint8_t* payload);
void PackPayload(const HighresImu& message, std::uint8_t* payload);
void PackPayload(const SetActuatorControlTarget& message, std::uint8_t* payload);
void PackPayload(const EscStatus& message, std::uint8_t* payload);
void PackPayload(const Odometry& message, std::uint8_t* payload);

/// Reads the message from kMaxLength bytes at `payload` (zero-filled past what arrived).
void UnpackPayload(const std::uint8_t* payload, Heartbeat* message);
void UnpackPayload(const std::uint8_t* payload, Attitude* message);
void UnpackPayload(const std::uint8_t* payload, HighresImu* message);
void UnpackPayload(const std::uint8_t* payload, SetActuatorControlTarget* message);
void UnpackPayload(const std::uint8_t* payload, EscStatus* message);
void UnpackPayload(const std::uint8_t* payload, Odometry* message);

}  // namespace spinner::systems::hardware
