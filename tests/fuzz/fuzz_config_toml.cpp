// SPDX-License-Identifier: BSD-3-Clause
// Fuzz target: configuration files (svfc --config, svsim --config, scenarios, profiles): the input is the
// file's text, read by the project's own reader, parse_toml() (which refuses non-ASCII and control bytes
// before toml++ parses), applied through Registry::apply_file() (firmware) from a private temporary file,
// and through the simulator's keys (svsim::apply_setting, what svsim::apply_file does after read_toml()).
// Built with assertions on (the fuzz preset): toml++'s TOML_ASSERTs reach config.cpp's handler, after which
// the parse must go on without a sanitizer report and parse_toml() must refuse the file. Invariants:
//   - no sanitizer report, no crash, no assertion; the simulator throws only ConfigError;
//   - parse_toml() either fails with an error that names the file and a line of it and gives a reason, or
//     gives assignments whose lines are lines of the file;
//   - apply_file() reads the file exactly as parse_toml() reads the text: it fails exactly when parsing or
//     applying the assignments (apply_all) fails, with the same message; every error names something (the
//     file and line, or the key);
//   - what follows the assignments (config_support.hpp): values pass on unchanged, check() names a key of
//     the registry, a valid configuration builds and steps the controller, finalize() throws only
//     ConfigError.
#include <algorithm>
#include <string>
#include <string_view>
#include <vector>

#include "config_support.hpp"

namespace {

namespace cfg = svfc::config;
using svfc::fuzz::quoted;

/// The line number of "NAME:LINE", or -1.
long line_of(const std::string& where, const std::string& name) {
  if (where.rfind(name + ":", 0) != 0) return -1;
  const std::string n = where.substr(name.size() + 1);
  if (n.empty() || n.size() > 9 || n.find_first_not_of("0123456789") != std::string::npos) return -1;
  return std::stol(n);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const svfc::fuzz::TempFile file(".toml");
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const long lines = static_cast<long>(std::count(text.begin(), text.end(), '\n')) + 1;
  const std::string name = "fuzz.toml";

  std::vector<cfg::Assignment> list;
  const std::optional<cfg::Error> parsed = cfg::parse_toml(text, name, list);
  if (parsed) {
    const long line = line_of(parsed->where, name);
    FUZZ_CHECK(line >= 1 && line <= lines && !parsed->reason.empty(),
               "a parse error that names no line of the file: " + quoted(parsed->message()));
    FUZZ_CHECK(list.empty(), "parse_toml() failed but returned assignments");
  } else {
    for (const cfg::Assignment& a : list) {
      FUZZ_CHECK(a.line >= 1 && a.line <= lines, "assignment " + quoted(a.key) + " at line " + std::to_string(a.line));
    }
  }

  const std::string& path = file.write(text);
  const cfg::Registry<cfg::FirmwareConfig>& keys = cfg::firmware_registry();
  cfg::FirmwareConfig fc{};
  const std::optional<cfg::Error> applied = keys.apply_file(fc, path);
  std::optional<cfg::Error> expected = parsed;
  if (!expected) {
    cfg::FirmwareConfig again{};
    expected = keys.apply_all(again, list, name);
  }
  FUZZ_CHECK(applied.has_value() == expected.has_value(), "apply_file() and parse_toml() + apply_all() disagree");
  if (applied) {
    FUZZ_CHECK(svfc::fuzz::names_something(*applied, text),
               "an error that names nothing: " + quoted(applied->message()));
    std::string m = applied->message();
    std::string e = expected->message();
    for (std::string* s : {&m, &e}) {  // the same message, the file's name aside
      for (const std::string& n : {path, name}) {
        if (s->rfind(n + ":", 0) == 0) s->replace(0, n.size(), "FILE");
      }
    }
    FUZZ_CHECK(m == e, "apply_file() says " + quoted(applied->message()) + ", parse_toml() + apply_all() " +
                           quoted(expected->message()));
  } else {
    svfc::fuzz::after_assignments(fc);
  }

  // The simulator's registry over the same assignments (svsim::apply_file is read_toml() and these, in order;
  // the file was parsed twice already).
  if (parsed) return 0;
  svsim::SimConfig sc{};
  for (const cfg::Assignment& a : list) {
    try {
      svsim::apply_setting(sc, a.key, a.value);
    } catch (const svsim::ConfigError& e) {
      FUZZ_CHECK(!a.key.empty() ? std::string(e.what()).find("key '") == 0 : !std::string(e.what()).empty(),
                 "svsim's error names nothing: " + quoted(e.what()));
      return 0;
    }
  }
  svfc::fuzz::sim_after_assignments(sc);
  return 0;
}
