// SPDX-License-Identifier: BSD-3-Clause
// Shared by the configuration fuzz targets (config_set, config_toml): what every configuration path does
// after its assignments, with its invariants.
#pragma once

#include <string>
#include <string_view>

#include "fuzz_support.hpp"
#include "svfc/app/config.hpp"
#include "svfc/core/controller.hpp"
#include "svsim/config/sim_config.hpp"

namespace svfc::fuzz {

namespace cfg = svfc::config;

/// Every firmware key's value, as text, one per line.
inline std::string dump(const cfg::FirmwareConfig& c) {
  std::string s;
  for (const cfg::Key<cfg::FirmwareConfig>& k : cfg::firmware_registry().keys()) s += k.name + "=" + k.get(c) + "\n";
  return s;
}

/// An error names something: its key, or the file and line, or (no key) the text it refuses, quoted.
inline bool names_something(const cfg::Error& e, std::string_view text) {
  if (e.reason.empty()) return false;
  if (!e.key.empty() || !e.where.empty()) return true;
  std::string in_quotes(1, '\'');  // built by appending: GCC 12 warns falsely on "'" + std::string&&
  in_quotes.append(text);
  in_quotes += '\'';
  return e.reason.find(in_quotes) != std::string::npos;
}

inline std::string quoted(std::string_view text) {
  std::string s = "'";
  for (char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c >= 0x20 && c < 0x7F) {
      s += ch;
    } else {
      static const char* const kHex = "0123456789abcdef";
      s += "\\x";
      s += kHex[c >> 4U];
      s += kHex[c & 0xFU];
    }
  }
  return s + "'";
}

/// One KEY=VALUE through the firmware's registry (svfc --set): a refusal names something and changes
/// nothing. True when applied.
inline bool firmware_set(cfg::FirmwareConfig& c, std::string_view line) {
  const cfg::FirmwareConfig before = c;
  const std::optional<cfg::Error> e = cfg::firmware_registry().apply_assignment(c, line);
  if (!e) return true;
  FUZZ_CHECK(names_something(*e, line), "the error for " + quoted(line) + " names nothing: " + quoted(e->message()));
  FUZZ_CHECK(dump(c) == dump(before), "a refused assignment changed the configuration: " + quoted(line));
  return false;
}

/// One KEY=VALUE through the simulator's registry (svsim --set): only ConfigError, naming something.
inline void sim_set(svsim::SimConfig& c, std::string_view line) {
  try {
    svsim::apply_assignment(c, line);
  } catch (const svsim::ConfigError& e) {
    const std::string m = e.what();
    std::string in_quotes(1, '\'');  // built by appending: GCC 12 warns falsely on "'" + std::string&&
    in_quotes.append(line);
    in_quotes += '\'';
    FUZZ_CHECK(m.find("key '") != std::string::npos || m.find(in_quotes) != std::string::npos ||
                   m.find(".toml:") != std::string::npos,
               "the error for " + quoted(line) + " names nothing: " + quoted(m));
  }
}

/// What follows the assignments: the values svsim hands to svfc read back to the same configuration; the
/// cross-key check names a key that exists; a configuration that passes it converts to node periods of at
/// least one step and builds the controller (double and float) without a sanitizer report.
inline void after_assignments(const cfg::FirmwareConfig& fc) {
  const cfg::Registry<cfg::FirmwareConfig>& keys = cfg::firmware_registry();
  cfg::FirmwareConfig copy{};
  for (const cfg::Key<cfg::FirmwareConfig>& k : keys.keys()) {
    if (k.name == "model.inertia") continue;  // travels as the vehicle.j* values (svsim's firmware_assignments)
    // KEY=VALUE as apply_assignment() splits it (no key name holds '=' or a blank), without its key search.
    const std::string v = k.get(fc);
    const std::string why = k.set(copy, v);
    FUZZ_CHECK(why.empty(),
               "a value the configuration holds is refused when passed on: " + quoted(k.name + "=" + v) + ": " + why);
  }
  FUZZ_CHECK(dump(copy) == dump(fc), "passing the configuration on changes it:\n" + dump(fc) + "->\n" + dump(copy));

  if (std::optional<cfg::Error> e = cfg::check(fc)) {
    FUZZ_CHECK(!e->reason.empty() && keys.find(e->key) != nullptr,
               "check() names no key of the registry: " + quoted(e->message()));
    return;
  }
  const svfc::app::NodeConfig n = cfg::node_config(fc);
  FUZZ_CHECK(n.keepalive_steps >= 1 && n.status_steps >= 1 && n.sensor_timeout_steps >= 1 && n.failsafe_steps >= 1,
             "node periods below one step");
  FUZZ_CHECK(n.failsafe_steps >= n.sensor_timeout_steps, "failsafe before the sensor timeout");
  svfc::core::Controller<double> cd(fc.controller);
  svfc::core::Controller<float> cf(fc.controller);
  const svfc::core::ReferenceGenerator<double> rd(fc.reference);
  const svfc::core::ReferenceGenerator<float> rf(fc.reference);
  (void)cd.step(svfc::core::Measurement<double>{}, rd.at(0.0));
  (void)cf.step(svfc::core::Measurement<float>{}, rf.at(0.0));
}

/// The simulator's side: what it passes to svfc is accepted by svfc's registry and gives svfc the same
/// firmware configuration; finalize() (without reading a reference table file) throws nothing but
/// ConfigError.
inline void sim_after_assignments(svsim::SimConfig& sc) {
  const cfg::Registry<cfg::FirmwareConfig>& keys = cfg::firmware_registry();
  cfg::FirmwareConfig passed{};
  for (const std::string& kv : svsim::firmware_assignments(sc)) {
    const std::optional<cfg::Error> e = keys.apply_assignment(passed, kv);
    FUZZ_CHECK(!e, "svfc refuses what svsim passes it: " + quoted(kv) + ": " + (e ? e->message() : std::string()));
  }
  FUZZ_CHECK(dump(passed) == dump(sc.firmware), "svfc's configuration differs from svsim's");
  sc.firmware.reference_table.clear();  // the path is the fuzzer's; the table's parser has its own target
  try {
    svsim::finalize(sc);
  } catch (const svsim::ConfigError& e) {
    FUZZ_CHECK(std::string(e.what()).find("key '") != std::string::npos, "finalize names no key: " + quoted(e.what()));
  }
}

}  // namespace svfc::fuzz
