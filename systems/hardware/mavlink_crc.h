#pragma once
/// @file
/// The MAVLink checksum: CRC-16/MCRF4XX (the X.25 polynomial 0x1021 reflected, i.e. 0x8408,
/// initial value 0xFFFF, no final XOR). Its check value, the CRC of the ASCII bytes
/// "123456789", is 0x6F91.
///
/// A MAVLink 2 frame's checksum runs over the frame from the length byte to the end of the
/// (truncated) payload, and then over the message's CRC_EXTRA byte, which is not sent:
/// @code
///   crc = MavlinkCrc(frame + 1, 9 + payload_length);   // len .. msgid, payload
///   crc = MavlinkCrcAccumulate(crc_extra, crc);
///   // sent little-endian after the payload: crc & 0xFF, crc >> 8
/// @endcode

#include <cstddef>
#include <cstdint>

namespace spinner::systems::hardware {

/// The initial value of the accumulator.
inline constexpr std::uint16_t kMavlinkCrcInit = 0xFFFF;

/// Folds one byte into the running checksum `crc` and returns the new value.
std::uint16_t MavlinkCrcAccumulate(std::uint8_t byte, std::uint16_t crc);

/// Folds `size` bytes into `crc` (by default starting a new checksum) and returns it.
std::uint16_t MavlinkCrc(const std::uint8_t* data, std::size_t size,
                         std::uint16_t crc = kMavlinkCrcInit);

}  // namespace spinner::systems::hardware
