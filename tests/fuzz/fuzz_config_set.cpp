// SPDX-License-Identifier: BSD-3-Clause
// Fuzz target: the configuration keys as the command lines give them (svfc --set and svsim --set
// KEY=VALUE): each line of the input (up to a newline or a NUL) is one assignment, applied in order through the
// firmware's registry (config::Registry::apply_assignment) and through the simulator's (svsim::apply_assignment).
// Invariants:
//   - no sanitizer report, no crash, no assertion; the simulator throws nothing but ConfigError;
//   - every refusal names something (the key, or the refused text quoted) and leaves the configuration
//     unchanged (a key parses its value completely before it assigns);
//   - every value a configuration holds is accepted again when passed on as KEY=VALUE (svsim passes the
//     firmware keys to svfc that way) and gives the same configuration; svfc accepts everything svsim
//     passes it and ends up with svsim's firmware configuration;
//   - check() names a key of the registry; a configuration that passes it converts to node periods of at
//     least one step and builds and steps the controller in double and float; svsim's finalize() throws
//     only ConfigError naming a key.
#include <string_view>

#include "config_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  svfc::config::FirmwareConfig fc{};
  svsim::SimConfig sc{};
  std::size_t at = 0;
  for (int lines = 0; at <= text.size() && lines < 64; ++lines) {
    // One line is one argument; a command-line argument ends at a NUL byte (C strings), so that ends one too.
    const std::size_t nl = text.find_first_of(std::string_view("\n\0", 2), at);
    const std::string_view line = text.substr(at, nl == std::string_view::npos ? std::string_view::npos : nl - at);
    (void)svfc::fuzz::firmware_set(fc, line);
    svfc::fuzz::sim_set(sc, line);
    if (nl == std::string_view::npos) break;
    at = nl + 1;
  }
  svfc::fuzz::after_assignments(fc);
  svfc::fuzz::sim_after_assignments(sc);
  return 0;
}
