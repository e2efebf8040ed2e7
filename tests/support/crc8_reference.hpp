// SPDX-License-Identifier: BSD-3-Clause
// CRC-8 SAE J1850 as the textbook bit-serial shift register (poly x^8 + x^4 + x^3 + x^2 + 1 = 0x1D, init 0xFF,
// message bits MSB first, final XOR 0xFF), written independently of hal/crc8.hpp so that the codec's CRC is
// checked against something it does not share code with. Its published check values are asserted in
// tests/firmware/control_node_modes_test.cpp (Crc8Bitwise). Header-only.
#pragma once

#include <cstdint>
#include <vector>

namespace svfc::test {

inline std::uint8_t crc8_bitwise(const std::vector<std::uint8_t>& bytes) {
  unsigned reg = 0xFF;
  for (std::uint8_t byte : bytes) {
    for (int bit = 7; bit >= 0; --bit) {
      const unsigned in = (static_cast<unsigned>(byte) >> bit) & 1U;
      const unsigned feedback = ((reg >> 7) & 1U) ^ in;
      reg = (reg << 1) & 0xFFU;
      if (feedback != 0) reg ^= 0x1DU;
    }
  }
  return static_cast<std::uint8_t>(reg ^ 0xFFU);
}

}  // namespace svfc::test
