// SPDX-License-Identifier: BSD-3-Clause
// The firmware's own configuration keys, for hosted builds (the Linux process svfc, and the simulator, which
// composes them with its plant keys): defaults in the structs, overrides from TOML files (`[vehicle]
// mass_kg = 22`) and from `--set vehicle.mass_kg=22`. svfc accepts exactly these keys and refuses any other.
// Errors never throw: every call returns the key, the reason and, for files, file:line. Hosted only (uses
// std::string, std::function and the heap at configuration time); the board image never links it.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "svfc/app/control_node.hpp"
#include "svfc/core/controller_config.hpp"
#include "svfc/core/reference_generator.hpp"
#include "svfc/model/vehicle_params.hpp"

namespace svfc::config {

/// Why a key or a file was refused.
struct Error {
  std::string key;     ///< The key, or empty for a file-level error.
  std::string reason;  ///< What is wrong and what is expected.
  std::string where;   ///< "file:line" when the value came from a file, else empty.
  /// "[file:line: ]key 'K': reason" (or "[file:line: ]reason" without a key).
  [[nodiscard]] std::string message() const;
};

/// One configuration key over a configuration struct C. `set` parses the text completely before it assigns,
/// so a refused value leaves C unchanged; it returns "" on success, otherwise the reason.
template <typename C> struct Key {
  std::string name;
  std::string help;
  std::function<std::string(C&, std::string_view)> set;
  std::function<std::string(const C&)> get;
};

/// One `key = value` of a file, as text, with the line it came from.
struct Assignment {
  std::string key;
  std::string value;
  long line = 0;
};

/// Read a TOML configuration file into assignments: tables give the dotted prefix, arrays of numbers become
/// comma-separated values, booleans on/off. The file must be ASCII (bytes >= 0x80 and control characters
/// other than tab, CR and LF are refused before parsing). Returns an error naming file and line.
[[nodiscard]] std::optional<Error> read_toml(const std::string& path, std::vector<Assignment>& out);
/// The same from text; `name` is used in messages.
[[nodiscard]] std::optional<Error> parse_toml(std::string_view text, const std::string& name,
                                              std::vector<Assignment>& out);

/// A set of keys over C, in a stable order.
template <typename C> class Registry {
 public:
  void add(Key<C> k) { keys_.push_back(std::move(k)); }

  /// Every key of `inner`, reached in C through `part`.
  template <typename Inner, typename Part> void add_all(const Registry<Inner>& inner, Part part) {
    for (const Key<Inner>& k : inner.keys()) {
      keys_.push_back({k.name, k.help, [set = k.set, part](C& c, std::string_view v) { return set(part(c), v); },
                       [get = k.get, part](const C& c) { return get(part(const_cast<C&>(c))); }});
    }
  }

  [[nodiscard]] const std::vector<Key<C>>& keys() const { return keys_; }
  [[nodiscard]] const Key<C>* find(std::string_view name) const {
    for (const Key<C>& k : keys_) {
      if (k.name == name) return &k;
    }
    return nullptr;
  }

  /// Set one key from its text. `unknown` is the reason given for a key that is not in this registry.
  /// KEY[i]=VALUE sets element i (from 0) of a list key (controller.p[1]=30) and keeps the others; the
  /// whole list then goes through the key's own checks. Errors name the key as written.
  [[nodiscard]] std::optional<Error> apply(C& c, std::string_view key, std::string_view value,
                                           const std::string& unknown = "unknown key") const {
    const std::string name = trim(key);
    std::string base, why;
    std::size_t index = 0;
    if (std::optional<Error> e = element_of(name, base, index, unknown)) return e;
    const Key<C>* k = find(base);
    // A blank key (a TOML quoted key of spaces) is named as written, so that the error still names it.
    if (k == nullptr) return Error{name.empty() ? std::string(key) : name, unknown, {}};
    if (base.size() == name.size()) {
      why = k->set(c, value);
    } else {
      std::vector<std::string> parts = split_list(k->get(c));
      if (parts.size() < 2) return Error{name, "'" + base + "' is not a list: set it without an index", {}};
      if (index >= parts.size()) {
        return Error{name,
                     "index " + std::to_string(index) + " is out of range: '" + base + "' has " +
                         std::to_string(parts.size()) + " elements (0 to " + std::to_string(parts.size() - 1) + ")",
                     {}};
      }
      if (value.find(',') != std::string_view::npos) return Error{name, "an element takes one value", {}};
      parts[index] = trim(value);
      std::string joined;
      for (std::size_t i = 0; i < parts.size(); ++i) joined += (i == 0 ? "" : ",") + parts[i];
      why = k->set(c, joined);
    }
    if (!why.empty()) return Error{name, std::move(why), {}};
    return std::nullopt;
  }

  /// KEY or KEY[i] split into the key and the element's index (none: index 0 and base == name). An index is
  /// a decimal whole number of at most 3 digits without leading zeros (one spelling per element).
  [[nodiscard]] static std::optional<Error> element_of(const std::string& name, std::string& base, std::size_t& index,
                                                       const std::string& unknown) {
    base = name;
    index = 0;
    const std::size_t open = name.find('[');
    if (open == std::string::npos) {
      if (name.find(']') != std::string::npos) return Error{name, unknown, {}};
      return std::nullopt;
    }
    const std::string digits = name.substr(open + 1, name.size() - open - 2);
    if (name.back() != ']' || digits.empty() || digits.size() > 3 ||
        digits.find_first_not_of("0123456789") != std::string::npos || (digits.size() > 1 && digits[0] == '0')) {
      return Error{name, "an element is addressed as KEY[i], i a whole number from 0 without leading zeros", {}};
    }
    base = name.substr(0, open);
    index = static_cast<std::size_t>(std::stoul(digits));
    return std::nullopt;
  }

  /// Apply "KEY=VALUE" (a missing or blank KEY is refused with the text quoted).
  [[nodiscard]] std::optional<Error> apply_assignment(C& c, std::string_view text,
                                                      const std::string& unknown = "unknown key") const {
    const auto eq = text.find('=');
    if (eq == std::string_view::npos || trim(text.substr(0, eq)).empty())
      return Error{{}, std::string("'").append(text).append("': expected KEY=VALUE"), {}};
    return apply(c, text.substr(0, eq), text.substr(eq + 1), unknown);
  }

  /// Apply every assignment in order; the first error carries its file and line.
  [[nodiscard]] std::optional<Error> apply_all(C& c, const std::vector<Assignment>& list, const std::string& file,
                                               const std::string& unknown = "unknown key") const {
    for (const Assignment& a : list) {
      if (std::optional<Error> e = apply(c, a.key, a.value, unknown)) {
        e->where = file + ":" + std::to_string(a.line);
        return e;
      }
    }
    return std::nullopt;
  }

  /// Apply a TOML file (see read_toml).
  [[nodiscard]] std::optional<Error> apply_file(C& c, const std::string& path,
                                                const std::string& unknown = "unknown key") const {
    std::vector<Assignment> list;
    if (std::optional<Error> e = read_toml(path, list)) return e;
    return apply_all(c, list, path, unknown);
  }

  /// The value of a key as it would be written, or of one element of a list key (KEY[i]); an empty optional
  /// for an unknown key or an element it does not have.
  [[nodiscard]] std::optional<std::string> get(const C& c, std::string_view name) const {
    std::string base;
    std::size_t index = 0;
    if (element_of(std::string(name), base, index, {})) return std::nullopt;
    const Key<C>* k = find(base);
    if (k == nullptr) return std::nullopt;
    if (base.size() == name.size()) return k->get(c);
    const std::vector<std::string> parts = split_list(k->get(c));
    if (parts.size() < 2 || index >= parts.size()) return std::nullopt;
    return parts[index];
  }

  /// A value's comma-separated parts, each trimmed.
  static std::vector<std::string> split_list(std::string_view s) {
    std::vector<std::string> out;
    for (std::size_t b = 0;;) {
      const std::size_t e = s.find(',', b);
      out.push_back(trim(s.substr(b, e == std::string_view::npos ? std::string_view::npos : e - b)));
      if (e == std::string_view::npos) return out;
      b = e + 1;
    }
  }

  static std::string trim(std::string_view s) {
    const auto b = s.find_first_not_of(" \t");
    if (b == std::string_view::npos) return {};
    const auto e = s.find_last_not_of(" \t");
    return std::string(s.substr(b, e - b + 1));
  }

 private:
  std::vector<Key<C>> keys_;
};

// Value parsing, shared by every registry (the simulator's too). Each returns "" or the reason.

/// Shortest text that reads back to the same double: values passed on (to svfc, say) stay bit-exact.
[[nodiscard]] std::string format_number(double x);

/// Value constraints: lo < x (or lo <= x when lo_closed) and x < hi (or x <= hi when hi_closed).
struct Range {
  double lo;
  double hi;
  bool lo_closed;
  bool hi_closed = false;
  [[nodiscard]] std::string text() const;
  [[nodiscard]] bool ok(double x) const;
};
[[nodiscard]] Range positive();
[[nodiscard]] Range non_negative();
[[nodiscard]] Range any_finite();
[[nodiscard]] Range fraction();  ///< [0, 1)

/// The ranges of the options both programs take, one home for each (svfc and svsim check the same).
[[nodiscard]] Range control_period_range();  ///< controller.dt_s, svsim --dt: [1e-6, 1] s
[[nodiscard]] Range peer_timeout_range();    ///< --peer-timeout: (0, 3600] s
[[nodiscard]] Range grace_range();           ///< --grace: (0, 60] s, and not beyond the peer timeout

/// Files svfc and svsim read (configuration, scenarios, tables, schedules) are at most this large.
inline constexpr long kMaxTextFileBytes = 64L << 20;
/// The whole of a regular file into `out`: opened non-blocking (a FIFO or a device is refused, never waited
/// on), read to its end; returns "" or why not (not a regular file, too large, a read error), and `out` is
/// untouched on failure.
[[nodiscard]] std::string read_text_file(const std::string& path, std::string& out);

/// A decimal number as people write it: an optional sign, digits with an optional point, an optional
/// exponent; no hexadecimal, no inf or nan, nothing else.
[[nodiscard]] bool decimal_syntax(std::string_view text);
/// Parse a finite decimal number inside r into `out` (blanks around it are ignored: lists and files may
/// align their values); returns "" or the reason.
[[nodiscard]] std::string parse_number(std::string_view text, Range r, double& out);
/// Parse a whole number in [0, max] written in decimal digits only (no sign, no blanks) into `out`; returns
/// "" or the reason.
[[nodiscard]] std::string parse_whole(std::string_view text, std::uint64_t max, std::uint64_t& out);
/// Parse n comma-separated numbers inside r (or one, repeated n times when `broadcast`).
[[nodiscard]] std::string parse_numbers(std::string_view text, Range r, std::size_t n, bool broadcast, double* out);

template <typename C, typename Ref> Key<C> number_key(std::string name, std::string help, Ref ref, Range r) {
  return {std::move(name), std::move(help),
          [ref, r](C& c, std::string_view v) {
            double x = 0.0;
            std::string why = parse_number(v, r, x);
            if (why.empty()) ref(c) = x;
            return why;
          },
          [ref](const C& c) { return format_number(ref(const_cast<C&>(c))); }};
}

/// An std::array<double, N> key: "a,b,c" or one value for all N.
template <typename C, std::size_t N, typename Ref>
Key<C> array_key(std::string name, std::string help, Ref ref, Range r) {
  return {std::move(name), std::move(help),
          [ref, r](C& c, std::string_view v) {
            std::array<double, N> out{};
            std::string why = parse_numbers(v, r, N, true, out.data());
            if (why.empty()) ref(c) = out;
            return why;
          },
          [ref](const C& c) {
            const std::array<double, N>& a = ref(const_cast<C&>(c));
            std::string s;
            for (std::size_t i = 0; i < N; ++i) {
              if (i != 0) s += ',';
              s += format_number(a[i]);
            }
            return s;
          }};
}

template <typename C, typename E, typename Ref>
Key<C> choice_key(std::string name, std::string help, Ref ref, std::vector<std::pair<std::string, E>> names) {
  std::string all;
  for (const auto& [n, e] : names) {
    if (!all.empty()) all += '|';
    all += n;
  }
  help += " (" + all + ")";
  return {std::move(name), std::move(help),
          [ref, names, all](C& c, std::string_view v) {
            const std::string s = Registry<C>::trim(v);
            for (const auto& [n, e] : names) {
              if (s == n) {
                ref(c) = e;
                return std::string();
              }
            }
            return "expected one of " + all + ", got '" + s + "'";
          },
          [ref, names](const C& c) {
            for (const auto& [n, e] : names) {
              if (ref(const_cast<C&>(c)) == e) return n;
            }
            return std::string("?");
          }};
}

template <typename C, typename Ref> Key<C> flag_key(std::string name, std::string help, Ref ref) {
  return choice_key<C, bool>(std::move(name), std::move(help), ref, {{"on", true}, {"off", false}});
}

/// The numeric fields of the vehicle parameters, by key suffix (mass_kg, jx_kg_m2, immersion_ratio_1, ...):
/// the firmware's vehicle.* keys and the simulator's plant.vehicle.* / plant.scale.* keys share this table.
struct VehicleField {
  const char* name;
  const char* help;
  double model::VehicleParams::*member;  ///< null for the immersion ratios (then index is used)
  int immersion_index;                   ///< 0-3 for immersion_ratio_1..4, else -1
  Range range;
};
[[nodiscard]] const std::vector<VehicleField>& vehicle_fields();
[[nodiscard]] double& field_of(model::VehicleParams& p, const VehicleField& f);

/// The application node's timing, in milliseconds (converted to control steps by node_config()).
struct NodeSettings {
  double keepalive_ms = 50.0;                ///< Longest actuator silence before the held command is repeated.
  double status_ms = 100.0;                  ///< FC_STATUS period.
  double sensor_timeout_ms = 20.0;           ///< Older samples are not used (degraded).
  double failsafe_ms = 100.0;                ///< Degraded this long: failsafe (safe command, then silence).
  /// Longest flight on the controller's own prediction while samples are missing (coasting); 0: off.
  double coast_ms = 0.0;
  std::array<double, 5> safe_command_rad{};  ///< The command sent on entering failsafe (default neutral).
  /// On an event, only actuators whose quantised command moved by at least this many LSB (1e-5 rad) get a
  /// frame; a whole number 0..8388607, 0 = every actuator on every event.
  double deadband_lsb = 1.0;
  /// Use the actuators' position reports (ACT_FB) as measured deflections (the simulator sends them with
  /// actuator.feedback_ms > 0).
  bool actuator_feedback = false;
  /// Failure detection on the position reports (control_node.hpp "Failed actuators"): an actuator silent, or
  /// away from where the controller expects it by more than actuator_fault_rad, this long is flown around;
  /// 0: off.
  double actuator_fault_ms = 0.0;
  double actuator_fault_rad = 0.01;
  /// A frame on one of the firmware's own command IDs: alarm (count, FC_STATUS) or reassert (and repeat
  /// the command in force to that actuator).
  app::SpoofResponse spoof_response = app::SpoofResponse::alarm;
};

/// What the firmware process is configured with: the controller core, the application node and the
/// attitude reference (reference.* keys; a table file is read by load_reference_table()).
struct FirmwareConfig {
  core::ControllerConfig controller{};
  NodeSettings node{};
  core::ReferenceConfig reference{};
  std::string reference_table;                 ///< CSV path (reference.table), empty: none.
  std::vector<core::ReferenceRow> table_rows;  ///< Its rows, after load_reference_table().
};

/// Read reference.table (header t,phi,theta,psi; t strictly increasing from 0; at least 2 rows; finite
/// values; at most 1,000,000 rows) into table_rows; errors name the file, the line and the reason.
[[nodiscard]] std::optional<Error> load_reference_table(FirmwareConfig& c);

/// The node's configuration in control steps (each period rounded to the nearest whole step, at least 1).
[[nodiscard]] app::NodeConfig node_config(const FirmwareConfig& c);

/// The firmware's keys (vehicle model, controller, trigger, observer, allocation), in a stable order.
[[nodiscard]] const Registry<FirmwareConfig>& firmware_registry();

/// Cross-key checks of a complete firmware configuration (the cavity model's domain, the geometry, and
/// core::check() with its field mapped back to the key). Returns the first problem.
[[nodiscard]] std::optional<Error> check(const FirmwareConfig& c);

/// What the bus's frames can carry of a configuration that passed check(), for svfc and every svsim runner
/// over a bus: trigger.hold = first needs a slope that no frame carries; predicted needs ACT_CRV, whose
/// fields bound it (a travel within +-2.62143 rad, a span of at most 63 periods) and which has no
/// authenticated layout (the 8 bytes leave no room for a MAC). Returns the first problem, naming the key.
[[nodiscard]] std::optional<Error> check_bus_carries(const FirmwareConfig& c, bool authenticated);

}  // namespace svfc::config
