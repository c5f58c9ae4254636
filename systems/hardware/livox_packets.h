#pragma once
/// @file
/// The Livox SDK2 (Mid-360) point-cloud and IMU datagrams: decode (validate, then view the
/// bytes in place) and encode.
///
/// @code
///   offset  size  field          (all little-endian)
///        0     1  version        0
///        1     2  length         the whole datagram, header included
///        3     2  time_interval  0.1 us: the time the packet's dot_num points span
///        5     2  dot_num        points (samples) in the packet
///        7     2  udp_cnt        packet counter (see "Counters" below)
///        9     1  frame_cnt      frame counter (invalid for non-repetitive scans)
///       10     1  data_type      0 IMU, 1 Cartesian high (int32 mm), 2 low, 3 spherical
///       11     1  time_type      0 no sync (time since power-on), 1 (g)PTP, 2 GPS
///       12    12  reserved       sent as 0, ignored
///       24     4  crc32          CRC-32 of bytes 28 .. length-1 (timestamp + data)
///       28     8  timestamp      ns, the time of the first point (sample)
///       36     -  data
///   data type 1, 14 bytes a point: int32 x, y, z (mm), uint8 reflectivity, uint8 tag;
///                96 points a packet (1380 bytes); a pulse without a return is (0, 0, 0)
///   data type 0, 24 bytes, one sample: float32 gyro x, y, z (rad/s), acc x, y, z (g)
/// @endcode
///
/// Verified against Livox's own sources (read, not copied):
///  - layout, sizes and data types: Livox-SDK/Livox-SDK2 include/livox_lidar_def.h
///    (LivoxLidarEthernetPacket: version, length, time_interval "unit: 0.1 us", dot_num,
///    udp_cnt, frame_cnt, data_type, time_type, rsvd[12], crc32, timestamp[8], data;
///    LivoxLidarCartesianHighRawPoint; LivoxLidarImuRawPoint; kLivoxLidarImuData = 0,
///    kLivoxLidarCartesianCoordinateHighData = 1). There is no crc16 in a data packet:
///    crc16 + crc32 belong to the *command* packet (LivoxLidarCmdPacket, sdk_protocol.cpp).
///  - what the crc32 covers and the units: Livox-SDK/livox_wiki_en,
///    source/tutorials/new_product/mid360/livox_eth_protocol_mid360.md ("crc32, offset 24:
///    timestamp + data segment check code, using CRC-32"; its CRC table: poly 0x04C11DB7,
///    init 0xFFFFFFFF, xorout 0xFFFFFFFF, reflected in and out; ports 56300 / 56400;
///    IMU gyro rad/s, acc g; 96 points for data types 1-3; version "currently 0").
///    The SDK's own CRC-32 (3rdparty/FastCRC FastCRC32::crc32) is that same CRC
///    (check value 0xCBF43926). The SDK does not check a data packet's crc32 at all
///    (sdk_core/data_handler/data_handler.cpp hands packets on by data_type), so a
///    decoder that cannot trust a sensor's crc may turn the check off (verify_crc).
///  - point times: the protocol page says the packet's N points are equally spaced and
///    "the total time interval is the value of time_interval" (and, in the field table,
///    "the time of the last point minus the time of the first point"); Livox's driver
///    (Livox-SDK/livox_ros_driver2 src/comm/pub_handler.cpp) computes
///    point_interval = time_interval * 100 / dot_num ns and t_i = timestamp + i *
///    point_interval. We follow the driver: t_i = timestamp + i * time_interval * 100 /
///    dot_num (ns, exact integer arithmetic), so a 96-point packet at 200 kHz carries
///    time_interval 4800. (Under the table's literal wording a sensor would send 4750;
///    our point times would then run 1 % fast within a packet, <= 5 us at its last point.)
///    The same driver gives a Mid-360 point the line i % 4.
///
/// Counters: the protocol page says udp_cnt "is incremented by 1 in turn, and cleared to 0
/// at the beginning of the point cloud frame", frame_cnt "plus 1 for each frame". Receivers
/// here accept both a free-running and a per-frame-reset udp_cnt (LivoxUdpCounter).
///
/// Decoding allocates nothing: LivoxPointPacketView points into the caller's buffer.

#include <cstddef>
#include <cstdint>

namespace spinner::systems::hardware {

inline constexpr std::size_t kLivoxHeaderSize = 36;
inline constexpr std::size_t kLivoxCrcOffset = 24;
inline constexpr std::size_t kLivoxTimestampOffset = 28;
inline constexpr std::size_t kLivoxCartesianHighPointSize = 14;
inline constexpr std::size_t kLivoxImuSampleSize = 24;
inline constexpr int kLivoxPointsPerPacket = 96;
inline constexpr std::size_t kLivoxMaxPointPacketSize =
    kLivoxHeaderSize + kLivoxPointsPerPacket * kLivoxCartesianHighPointSize;  // 1380
inline constexpr std::size_t kLivoxImuPacketSize = kLivoxHeaderSize + kLivoxImuSampleSize;  // 60
inline constexpr std::uint8_t kLivoxVersion = 0;
inline constexpr std::uint8_t kLivoxDataTypeImu = 0;
inline constexpr std::uint8_t kLivoxDataTypeCartesianHigh = 1;
inline constexpr int kLivoxPointCloudPort = 56300;
inline constexpr int kLivoxImuPort = 56400;

/// CRC-32 (ISO-HDLC: poly 0x04C11DB7 reflected, init and final XOR 0xFFFFFFFF) of `size`
/// bytes. Check value: LivoxCrc32("123456789") = 0xCBF43926.
std::uint32_t LivoxCrc32(const std::uint8_t* data, std::size_t size);

/// The 36-byte header (reserved bytes: 0 on the wire, not kept).
struct LivoxHeader {
  std::uint8_t version = kLivoxVersion;
  std::uint16_t length = 0;
  std::uint16_t time_interval = 0;  ///< 0.1 us
  std::uint16_t dot_num = 0;
  std::uint16_t udp_cnt = 0;
  std::uint8_t frame_cnt = 0;
  std::uint8_t data_type = 0;
  std::uint8_t time_type = 0;
  std::uint32_t crc32 = 0;
  std::uint64_t timestamp_ns = 0;
};

/// One data-type-1 point as on the wire.
struct LivoxRawPoint {
  std::int32_t x_mm = 0, y_mm = 0, z_mm = 0;
  std::uint8_t reflectivity = 0;
  std::uint8_t tag = 0;
  /// (0, 0, 0) is how the sensor sends a pulse without a return.
  bool is_return() const { return x_mm != 0 || y_mm != 0 || z_mm != 0; }
};

/// One IMU sample as on the wire.
struct LivoxImuSample {
  float gyro_rad_s[3] = {0.0f, 0.0f, 0.0f};
  float accel_g[3] = {0.0f, 0.0f, 0.0f};
};

/// Why a datagram was rejected, in the order the checks are made.
enum class LivoxDecodeError : int {
  kNone = 0,
  kTooShort,        ///< fewer than 36 bytes: no header
  kBadVersion,      ///< version != 0
  kTruncated,       ///< the length field claims more bytes than arrived
  kLengthMismatch,  ///< the length field claims fewer bytes than arrived (or < 36)
  kBadDataType,     ///< not the data type this decoder reads (1 for points, 0 for IMU)
  kBadDotNum,       ///< length != 36 + dot_num * point size, or dot_num 0 (points only)
  kBadCrc,          ///< crc32 does not match the timestamp and data
};
inline constexpr int kLivoxNumDecodeErrors = 8;  ///< including kNone
/// "too_short", "bad_version", ... ("none" for kNone).
const char* LivoxDecodeErrorName(LivoxDecodeError error);

/// Reads the header of a datagram of at least 36 bytes (no checks).
LivoxHeader ReadLivoxHeader(const std::uint8_t* data);

/// A validated data-type-1 packet, viewed in the caller's buffer (which must outlive it).
class LivoxPointPacketView {
 public:
  const LivoxHeader& header() const { return header_; }
  int size() const { return header_.dot_num; }
  LivoxRawPoint point(int i) const;
  /// Sensor time of point i: timestamp + i * time_interval * 100 / dot_num ns.
  std::uint64_t point_time_ns(int i) const {
    return header_.timestamp_ns +
           static_cast<std::uint64_t>(i) * header_.time_interval * 100u / header_.dot_num;
  }

 private:
  friend LivoxDecodeError DecodeLivoxPointPacket(const std::uint8_t*, std::size_t, bool,
                                                 LivoxPointPacketView*);
  LivoxHeader header_;
  const std::uint8_t* data_ = nullptr;  // the first point
};

/// Validates a point datagram (checks in LivoxDecodeError order; crc only if verify_crc) and
/// on success fills *out. On failure *out is unspecified.
LivoxDecodeError DecodeLivoxPointPacket(const std::uint8_t* data, std::size_t size, bool verify_crc,
                                        LivoxPointPacketView* out);

/// Validates an IMU datagram: exactly 60 bytes (length 60), data type 0, crc if verify_crc.
/// dot_num is not checked (the protocol page gives no value for it; we send 1).
LivoxDecodeError DecodeLivoxImuPacket(const std::uint8_t* data, std::size_t size, bool verify_crc,
                                      LivoxHeader* header, LivoxImuSample* sample);

/// Writes a data-type-1 packet of `count` points (1..65535; out has room for 36 + 14 count
/// bytes) and returns its length. From `header` it takes version, time_interval, udp_cnt,
/// frame_cnt, time_type and timestamp_ns; it sets length, dot_num = count, data_type = 1
/// and the crc. Throws std::invalid_argument if count is out of range.
std::size_t EncodeLivoxPointPacket(const LivoxHeader& header, const LivoxRawPoint* points, int count,
                                   std::uint8_t* out);

/// Writes a 60-byte IMU packet (data type 0, dot_num 1, time_interval 0 unless set) and
/// returns 60. Takes version, time_interval, udp_cnt, frame_cnt, time_type, timestamp_ns.
std::size_t EncodeLivoxImuPacket(const LivoxHeader& header, const LivoxImuSample& sample, std::uint8_t* out);

/// Lost-packet accounting from udp_cnt (and frame_cnt), for either counter convention:
/// with d = (udp_cnt - (last + 1)) mod 2^16,
///   d == 0                       in sequence;
///   frame_cnt changed            lost += min(d, udp_cnt)  (a counter reset at the frame
///                                start: udp_cnt packets of the new frame are missing; a
///                                free-running counter: d are);
///   otherwise, d < 2^15          lost += d;
///   otherwise                    a step back (duplicate, reordering, restart): counted in
///                                out_of_order, nothing lost; the sequence resumes from it.
/// Packets lost at the very end of a frame are invisible under the per-frame reset.
class LivoxUdpCounter {
 public:
  /// Accounts one accepted packet; returns how many packets this one shows lost.
  std::uint64_t Observe(std::uint16_t udp_cnt, std::uint8_t frame_cnt);
  std::uint64_t lost() const { return lost_; }
  std::uint64_t out_of_order() const { return out_of_order_; }

 private:
  bool started_ = false;
  std::uint16_t last_udp_cnt_ = 0;
  std::uint8_t last_frame_cnt_ = 0;
  std::uint64_t lost_ = 0, out_of_order_ = 0;
};

}  // namespace spinner::systems::hardware
