#include "spinner/systems/hardware/livox_packets.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <stdexcept>
#include <string>

namespace spinner::systems::hardware {
namespace {

// The reflected CRC-32 table (poly 0x04C11DB7 reversed: 0xEDB88320), built at compile time.
constexpr std::array<std::uint32_t, 256> MakeCrcTable() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t n = 0; n < 256; ++n) {
    std::uint32_t c = n;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
    table[n] = c;
  }
  return table;
}
constexpr std::array<std::uint32_t, 256> kCrcTable = MakeCrcTable();

std::uint16_t Get16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
std::uint32_t Get32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
std::uint64_t Get64(const std::uint8_t* p) {
  return static_cast<std::uint64_t>(Get32(p)) | (static_cast<std::uint64_t>(Get32(p + 4)) << 32);
}
float GetFloat(const std::uint8_t* p) {
  const std::uint32_t bits = Get32(p);
  float f;
  std::memcpy(&f, &bits, sizeof(f));
  return f;
}
void Put16(std::uint16_t v, std::uint8_t* p) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void Put32(std::uint32_t v, std::uint8_t* p) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void Put64(std::uint64_t v, std::uint8_t* p) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void PutFloat(float f, std::uint8_t* p) {
  std::uint32_t bits;
  std::memcpy(&bits, &f, sizeof(bits));
  Put32(bits, p);
}

// Header fields except the crc, which covers bytes 28.. and is written last.
void WriteHeader(const LivoxHeader& h, std::uint16_t length, std::uint16_t dot_num, std::uint8_t data_type,
                 std::uint8_t* out) {
  out[0] = h.version;
  Put16(length, out + 1);
  Put16(h.time_interval, out + 3);
  Put16(dot_num, out + 5);
  Put16(h.udp_cnt, out + 7);
  out[9] = h.frame_cnt;
  out[10] = data_type;
  out[11] = h.time_type;
  std::memset(out + 12, 0, 12);
  Put64(h.timestamp_ns, out + kLivoxTimestampOffset);
}

void WriteCrc(std::uint8_t* out, std::size_t length) {
  Put32(LivoxCrc32(out + kLivoxTimestampOffset, length - kLivoxTimestampOffset), out + kLivoxCrcOffset);
}

// The checks every datagram gets: header present, version, length field vs size.
LivoxDecodeError CheckFrame(const std::uint8_t* data, std::size_t size, LivoxHeader* header) {
  if (data == nullptr || size < kLivoxHeaderSize) return LivoxDecodeError::kTooShort;
  *header = ReadLivoxHeader(data);
  if (header->version != kLivoxVersion) return LivoxDecodeError::kBadVersion;
  if (header->length > size) return LivoxDecodeError::kTruncated;
  if (header->length < size || header->length < kLivoxHeaderSize) return LivoxDecodeError::kLengthMismatch;
  return LivoxDecodeError::kNone;
}

bool CrcMatches(const std::uint8_t* data, const LivoxHeader& header) {
  return LivoxCrc32(data + kLivoxTimestampOffset, header.length - kLivoxTimestampOffset) == header.crc32;
}

}  // namespace

std::uint32_t LivoxCrc32(const std::uint8_t* data, std::size_t size) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < size; ++i) c = kCrcTable[(c ^ data[i]) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

const char* LivoxDecodeErrorName(LivoxDecodeError error) {
  switch (error) {
    case LivoxDecodeError::kNone: return "none";
    case LivoxDecodeError::kTooShort: return "too_short";
    case LivoxDecodeError::kBadVersion: return "bad_version";
    case LivoxDecodeError::kTruncated: return "truncated";
    case LivoxDecodeError::kLengthMismatch: return "length_mismatch";
    case LivoxDecodeError::kBadDataType: return "bad_data_type";
    case LivoxDecodeError::kBadDotNum: return "bad_dot_num";
    case LivoxDecodeError::kBadCrc: return "bad_crc";
  }
  return "unknown";
}

LivoxHeader ReadLivoxHeader(const std::uint8_t* data) {
  LivoxHeader h;
  h.version = data[0];
  h.length = Get16(data + 1);
  h.time_interval = Get16(data + 3);
  h.dot_num = Get16(data + 5);
  h.udp_cnt = Get16(data + 7);
  h.frame_cnt = data[9];
  h.data_type = data[10];
  h.time_type = data[11];
  h.crc32 = Get32(data + kLivoxCrcOffset);
  h.timestamp_ns = Get64(data + kLivoxTimestampOffset);
  return h;
}

LivoxRawPoint LivoxPointPacketView::point(int i) const {
  const std::uint8_t* p = data_ + static_cast<std::size_t>(i) * kLivoxCartesianHighPointSize;
  LivoxRawPoint r;
  r.x_mm = static_cast<std::int32_t>(Get32(p));
  r.y_mm = static_cast<std::int32_t>(Get32(p + 4));
  r.z_mm = static_cast<std::int32_t>(Get32(p + 8));
  r.reflectivity = p[12];
  r.tag = p[13];
  return r;
}

LivoxDecodeError DecodeLivoxPointPacket(const std::uint8_t* data, std::size_t size, bool verify_crc,
                                        LivoxPointPacketView* out) {
  LivoxHeader& h = out->header_;
  if (const LivoxDecodeError e = CheckFrame(data, size, &h); e != LivoxDecodeError::kNone) return e;
  if (h.data_type != kLivoxDataTypeCartesianHigh) return LivoxDecodeError::kBadDataType;
  if (h.dot_num == 0 || h.length != kLivoxHeaderSize + h.dot_num * kLivoxCartesianHighPointSize) {
    return LivoxDecodeError::kBadDotNum;
  }
  if (verify_crc && !CrcMatches(data, h)) return LivoxDecodeError::kBadCrc;
  out->data_ = data + kLivoxHeaderSize;
  return LivoxDecodeError::kNone;
}

LivoxDecodeError DecodeLivoxImuPacket(const std::uint8_t* data, std::size_t size, bool verify_crc,
                                      LivoxHeader* header, LivoxImuSample* sample) {
  if (const LivoxDecodeError e = CheckFrame(data, size, header); e != LivoxDecodeError::kNone) return e;
  if (header->data_type != kLivoxDataTypeImu) return LivoxDecodeError::kBadDataType;
  if (header->length != kLivoxImuPacketSize) return LivoxDecodeError::kLengthMismatch;
  if (verify_crc && !CrcMatches(data, *header)) return LivoxDecodeError::kBadCrc;
  const std::uint8_t* p = data + kLivoxHeaderSize;
  for (int k = 0; k < 3; ++k) {
    sample->gyro_rad_s[k] = GetFloat(p + 4 * k);
    sample->accel_g[k] = GetFloat(p + 12 + 4 * k);
  }
  return LivoxDecodeError::kNone;
}

std::size_t EncodeLivoxPointPacket(const LivoxHeader& header, const LivoxRawPoint* points, int count,
                                   std::uint8_t* out) {
  const std::size_t max_count = (65535 - kLivoxHeaderSize) / kLivoxCartesianHighPointSize;
  if (count < 1 || static_cast<std::size_t>(count) > max_count) {
    throw std::invalid_argument("EncodeLivoxPointPacket: count must be in 1.." + std::to_string(max_count) +
                                ", got " + std::to_string(count));
  }
  const std::size_t length = kLivoxHeaderSize + static_cast<std::size_t>(count) * kLivoxCartesianHighPointSize;
  WriteHeader(header, static_cast<std::uint16_t>(length), static_cast<std::uint16_t>(count),
              kLivoxDataTypeCartesianHigh, out);
  std::uint8_t* p = out + kLivoxHeaderSize;
  for (int i = 0; i < count; ++i, p += kLivoxCartesianHighPointSize) {
    const LivoxRawPoint& r = points[i];
    Put32(static_cast<std::uint32_t>(r.x_mm), p);
    Put32(static_cast<std::uint32_t>(r.y_mm), p + 4);
    Put32(static_cast<std::uint32_t>(r.z_mm), p + 8);
    p[12] = r.reflectivity;
    p[13] = r.tag;
  }
  WriteCrc(out, length);
  return length;
}

std::size_t EncodeLivoxImuPacket(const LivoxHeader& header, const LivoxImuSample& sample, std::uint8_t* out) {
  WriteHeader(header, static_cast<std::uint16_t>(kLivoxImuPacketSize), 1, kLivoxDataTypeImu, out);
  std::uint8_t* p = out + kLivoxHeaderSize;
  for (int k = 0; k < 3; ++k) {
    PutFloat(sample.gyro_rad_s[k], p + 4 * k);
    PutFloat(sample.accel_g[k], p + 12 + 4 * k);
  }
  WriteCrc(out, kLivoxImuPacketSize);
  return kLivoxImuPacketSize;
}

std::uint64_t LivoxUdpCounter::Observe(std::uint16_t udp_cnt, std::uint8_t frame_cnt) {
  std::uint64_t lost = 0;
  if (started_) {
    const std::uint16_t d = static_cast<std::uint16_t>(udp_cnt - static_cast<std::uint16_t>(last_udp_cnt_ + 1));
    if (d == 0) {
      // in sequence
    } else if (frame_cnt != last_frame_cnt_) {
      lost = std::min<std::uint64_t>(d, udp_cnt);
    } else if (d < 0x8000u) {
      lost = d;
    } else {
      ++out_of_order_;
    }
  }
  started_ = true;
  last_udp_cnt_ = udp_cnt;
  last_frame_cnt_ = frame_cnt;
  lost_ += lost;
  return lost;
}

}  // namespace spinner::systems::hardware
