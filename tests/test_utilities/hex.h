#pragma once
/// @file
/// Bytes as lowercase hexadecimal and back, for the tests' known-answer vectors (MAVLink
/// signing, Livox SDK2 frames, WebSocket frames, the node peers' messages).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace spinner::testing {

inline std::string Hex(const std::vector<std::uint8_t>& bytes) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (std::uint8_t b : bytes) {
    out.push_back(digits[b >> 4]);
    out.push_back(digits[b & 15]);
  }
  return out;
}

/// Two digits a byte (an odd last digit is ignored); std::stoi throws on a non-hex digit.
inline std::vector<std::uint8_t> FromHex(const std::string& hex) {
  std::vector<std::uint8_t> out;
  for (std::size_t i = 0; i + 1 < hex.size(); i += 2) {
    out.push_back(static_cast<std::uint8_t>(std::stoi(hex.substr(i, 2), nullptr, 16)));
  }
  return out;
}

}  // namespace spinner::testing
