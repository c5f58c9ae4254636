#include "spinner/systems/hardware/mavlink_crc.h"

namespace spinner::systems::hardware {

// The byte-wise form of the reflected CCITT CRC used by the MAVLink reference
// implementation (crc_accumulate in checksum.h); no table, no branches.
std::uint16_t MavlinkCrcAccumulate(std::uint8_t byte, std::uint16_t crc) {
  std::uint8_t tmp = static_cast<std::uint8_t>(byte ^ static_cast<std::uint8_t>(crc & 0xFF));
  tmp = static_cast<std::uint8_t>(tmp ^ static_cast<std::uint8_t>(tmp << 4));
  return static_cast<std::uint16_t>((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4));
}

std::uint16_t MavlinkCrc(const std::uint8_t* data, std::size_t size, std::uint16_t crc) {
  for (std::size_t i = 0; i < size; ++i) crc = MavlinkCrcAccumulate(data[i], crc);
  return crc;
}

}  // namespace spinner::systems::hardware
