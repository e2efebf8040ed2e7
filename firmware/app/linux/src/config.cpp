// SPDX-License-Identifier: BSD-3-Clause
#include "svfc/app/config.hpp"

// toml++ 3.3.0 asserts on some malformed ASCII input too (found by fuzzing: a table header "[=x]" fails
// parse_key's TOML_ASSERT_ASSUME before the parser reports the error it then finds anyway). A configuration
// file must never abort the program, in debug builds neither: in this, the project's only toml++ translation
// unit, a failed assertion is recorded instead (execution continues, as in release builds, where toml++
// compiles its assertions out; the fuzz targets check under ASan that it is safe to), and parse_toml()
// refuses the file.
namespace svfc::config::detail {
void toml_assertion_failed(const char* expr) noexcept;
}
#define TOML_ASSERT(expr) ((expr) ? static_cast<void>(0) : ::svfc::config::detail::toml_assertion_failed(#expr))
#include <toml++/toml.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include "svfc/core/allocation.hpp"
#include "svfc/model/hydrodynamics.hpp"

namespace svfc::config {

std::string Error::message() const {
  std::string m = where.empty() ? std::string() : where + ": ";
  if (!key.empty()) m += "key '" + key + "': ";
  return m + reason;
}

std::string format_number(double x) {
  char buf[32];
  const std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}

Range positive() { return {0.0, kInf, false}; }
Range non_negative() { return {0.0, kInf, true}; }
Range any_finite() { return {-kInf, kInf, false}; }
Range fraction() { return {0.0, 1.0, true}; }

std::string Range::text() const {
  std::string t;
  if (std::isfinite(lo)) t = (lo_closed ? "must be >= " : "must be > ") + format_number(lo);
  if (std::isfinite(hi))
    t += (t.empty() ? "must be " : " and ") + std::string(hi_closed ? "<= " : "< ") + format_number(hi);
  return t.empty() ? "must be finite" : t;
}

bool Range::ok(double x) const { return (lo_closed ? x >= lo : x > lo) && (hi_closed ? x <= hi : x < hi); }

Range control_period_range() { return {1e-6, 1.0, true, true}; }
Range peer_timeout_range() { return {0.0, 3600.0, false, true}; }
Range grace_range() { return {0.0, 60.0, false, true}; }

bool decimal_syntax(std::string_view t) {
  std::size_t i = 0;
  const auto digits = [&] {
    const std::size_t from = i;
    while (i < t.size() && t[i] >= '0' && t[i] <= '9') ++i;
    return i - from;
  };
  if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
  std::size_t mantissa = digits();
  if (i < t.size() && t[i] == '.') {
    ++i;
    mantissa += digits();
  }
  if (mantissa == 0) return false;
  if (i < t.size() && (t[i] == 'e' || t[i] == 'E')) {
    ++i;
    if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
    if (digits() == 0) return false;
  }
  return i == t.size();
}

std::string parse_number(std::string_view text, Range r, double& out) {
  const std::string s = Registry<int>::trim(text);
  if (s.empty()) return "expected a number, got an empty value";
  if (!decimal_syntax(s)) {
    const double x = std::strtod(s.c_str(), nullptr);  // inf and nan are numbers to strtod, and refused
    return std::isfinite(x) || !std::isalpha(static_cast<unsigned char>(s.back()))
               ? "expected a decimal number, got '" + s + "'"
               : "must be finite, got '" + s + "'";
  }
  char* end = nullptr;
  errno = 0;
  const double x = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || errno == ERANGE) return "expected a number, got '" + s + "'";
  if (!std::isfinite(x)) return "must be finite, got '" + s + "'";
  if (!r.ok(x)) return r.text() + ", got " + format_number(x);
  out = x;
  return {};
}

std::string parse_whole(std::string_view text, std::uint64_t max, std::uint64_t& out) {
  if (text.empty()) return "expected a whole number, got an empty value";
  std::uint64_t x = 0;
  for (const char ch : text) {
    if (ch < '0' || ch > '9') return "expected a whole number (decimal digits), got '" + std::string(text) + "'";
    const auto d = static_cast<std::uint64_t>(ch - '0');
    if (d > max || x > (max - d) / 10) return "must be at most " + std::to_string(max) + ", got '" + std::string(text) + "'";
    x = x * 10 + d;
  }
  out = x;
  return {};
}

namespace {
std::string count_word(std::size_t n) {
  static const char* const kWords[] = {"zero", "one", "two", "three", "four", "five", "six"};
  return n < 7 ? kWords[n] : std::to_string(n);
}
}  // namespace

std::string parse_numbers(std::string_view text, Range r, std::size_t n, bool broadcast, double* out) {
  std::vector<double> v;
  std::string_view rest = text;
  while (true) {
    const auto comma = rest.find(',');
    if (v.size() == n) {
      return "expected " + count_word(n) + " comma-separated numbers, got more in '" + std::string(text) + "'";
    }
    double x = 0.0;
    std::string why = parse_number(rest.substr(0, comma), r, x);
    if (!why.empty()) return why;
    v.push_back(x);
    if (comma == std::string_view::npos) break;
    rest = rest.substr(comma + 1);
  }
  if (v.size() == 1 && broadcast) v.assign(n, v[0]);
  if (v.size() != n) {
    return "expected " + std::string(broadcast ? "one or " : "") + count_word(n) + " comma-separated numbers, got '" +
           std::string(text) + "'";
  }
  for (std::size_t i = 0; i < n; ++i) out[i] = v[i];
  return {};
}

// --- TOML -------------------------------------------------------------------------------------------------

namespace detail {
namespace {
thread_local const char* g_toml_assertion = nullptr;  // the first failed toml++ assertion of this parse
}
void toml_assertion_failed(const char* expr) noexcept {
  if (g_toml_assertion == nullptr) g_toml_assertion = expr;
}
}  // namespace detail

namespace {

/// Refuse what the configuration language never needs before the parser sees it: the file is ASCII text.
/// (toml++ 3.3 has known defects on some non-ASCII and malformed inputs; this keeps them out of reach.)
std::optional<Error> validate_ascii(std::string_view text, const std::string& name) {
  long line = 1;
  for (char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '\n') ++line;
    if (c >= 0x80 || (c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7F) {
      std::ostringstream os;
      os << "byte 0x" << std::hex << static_cast<unsigned>(c)
         << " is not allowed (configuration files are ASCII text without control characters)";
      return Error{{}, os.str(), name + ":" + std::to_string(line)};
    }
  }
  return std::nullopt;
}

std::optional<Error> flatten(const toml::table& t, const std::string& prefix, const std::string& name,
                             std::vector<Assignment>& out) {
  for (const auto& [k, node] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    const long line = static_cast<long>(node.source().begin.line);
    const std::string where = name + ":" + std::to_string(line);
    if (const toml::table* sub = node.as_table()) {
      if (std::optional<Error> e = flatten(*sub, key, name, out)) return e;
    } else if (const toml::array* arr = node.as_array()) {
      std::string joined;
      for (const toml::node& x : *arr) {
        const std::optional<double> v = x.value<double>();
        if (!v || x.is_boolean()) return Error{key, "array elements must be numbers", where};
        if (!joined.empty()) joined += ',';
        joined += format_number(*v);
      }
      out.push_back({key, joined, line});
    } else if (const std::optional<std::string> s = node.value_exact<std::string>()) {
      out.push_back({key, *s, line});
    } else if (const std::optional<bool> b = node.value_exact<bool>()) {
      out.push_back({key, *b ? "on" : "off", line});
    } else if (const std::optional<double> d = node.value<double>()) {
      out.push_back({key, format_number(*d), line});
    } else {
      return Error{key, "unsupported value type (numbers, strings, booleans and arrays of numbers only)", where};
    }
  }
  return std::nullopt;
}

}  // namespace

std::optional<Error> parse_toml(std::string_view text, const std::string& name, std::vector<Assignment>& out) {
  if (std::optional<Error> e = validate_ascii(text, name)) return e;
  detail::g_toml_assertion = nullptr;
  toml::parse_result r = toml::parse(text, name);
  if (!r) {
    const toml::parse_error& err = r.error();
    return Error{{}, std::string(err.description()), name + ":" + std::to_string(err.source().begin.line)};
  }
  if (detail::g_toml_assertion != nullptr) {  // parsed, but not as toml++ expects: not a file to trust
    return Error{
        {}, std::string("malformed TOML (the parser's check '") + detail::g_toml_assertion + "' failed)", name};
  }
  std::vector<Assignment> list;
  if (std::optional<Error> e = flatten(r.table(), "", name, list)) return e;
  out.insert(out.end(), list.begin(), list.end());
  return std::nullopt;
}

std::string read_text_file(const std::string& path, std::string& out) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return std::string("cannot open it: ") + std::strerror(errno);
  struct ::stat st{};
  std::string why;
  if (::fstat(fd, &st) != 0) {
    why = std::string("cannot stat it: ") + std::strerror(errno);
  } else if (!S_ISREG(st.st_mode)) {
    why = S_ISDIR(st.st_mode) ? "it is a directory, not a file" : "it is not a regular file (a FIFO or a device)";
  } else if (st.st_size > kMaxTextFileBytes) {
    why = "it is larger than " + std::to_string(kMaxTextFileBytes) + " bytes";
  } else {
    std::string text;
    char buf[65536];
    while (true) {
      const ssize_t n = ::read(fd, buf, sizeof buf);
      if (n == 0) break;
      if (n < 0) {
        if (errno == EINTR) continue;
        why = std::string("read error: ") + std::strerror(errno);
        break;
      }
      text.append(buf, static_cast<std::size_t>(n));
      if (text.size() > static_cast<std::size_t>(kMaxTextFileBytes)) {
        why = "it is larger than " + std::to_string(kMaxTextFileBytes) + " bytes";
        break;
      }
    }
    if (why.empty()) out = std::move(text);
  }
  ::close(fd);
  return why;
}

std::optional<Error> read_toml(const std::string& path, std::vector<Assignment>& out) {
  std::string text;
  if (std::string why = read_text_file(path, text); !why.empty()) return Error{{}, why, path};
  return parse_toml(text, path, out);
}

// --- Keys -------------------------------------------------------------------------------------------------

const std::vector<VehicleField>& vehicle_fields() {
  using P = model::VehicleParams;
  static const std::vector<VehicleField> f{
      {"mass_kg", "m, vehicle mass", &P::mass_kg, -1, positive()},
      {"cavitator_radius_m", "Rn, cavitator radius", &P::cavitator_radius_m, -1, positive()},
      {"tail_radius_m", "R, body radius at the tail", &P::tail_radius_m, -1, positive()},
      {"length_m", "L, vehicle length", &P::length_m, -1, positive()},
      {"cavitator_arm_m", "Lc, cavitator to centre of mass", &P::cavitator_arm_m, -1, positive()},
      {"speed_m_s", "V, forward speed (held)", &P::speed_m_s, -1, positive()},
      {"jx_kg_m2", "Jx (after model.inertia)", &P::jx_kg_m2, -1, positive()},
      {"jy_kg_m2", "Jy (after model.inertia)", &P::jy_kg_m2, -1, positive()},
      {"jz_kg_m2", "Jz (after model.inertia)", &P::jz_kg_m2, -1, positive()},
      {"water_density_kg_m3", "rho", &P::water_density_kg_m3, -1, positive()},
      {"cavitation_number", "sigma", &P::cavitation_number, -1, positive()},
      {"cavitator_drag_coeff", "Cx0", &P::cavitator_drag_coeff, -1, positive()},
      {"fin_effectiveness", "n", &P::fin_effectiveness, -1, positive()},
      {"fin_area_m2", "S, fin area (default pi Rn^2)", &P::fin_area_m2, -1, positive()},
      {"roll_arm_m", "Rs, fin roll arm", &P::roll_arm_m, -1, positive()},
      {"immersion_ratio_1", "I_1, fin immersion ratio in [0, 1]", nullptr, 0, {0.0, 1.0, true, true}},
      {"immersion_ratio_2", "I_2, fin immersion ratio in [0, 1]", nullptr, 1, {0.0, 1.0, true, true}},
      {"immersion_ratio_3", "I_3, fin immersion ratio in [0, 1]", nullptr, 2, {0.0, 1.0, true, true}},
      {"immersion_ratio_4", "I_4, fin immersion ratio in [0, 1]", nullptr, 3, {0.0, 1.0, true, true}},
      {"gravity_m_s2", "g", &P::gravity_m_s2, -1, non_negative()},
  };
  return f;
}

double& field_of(model::VehicleParams& p, const VehicleField& f) {
  return f.member != nullptr ? p.*(f.member) : p.immersion_ratio[static_cast<std::size_t>(f.immersion_index)];
}

namespace {

using C = FirmwareConfig;
// A member path cannot be parenthesised (c.(a.b) is not C++), so the macro's argument stays bare.
// NOLINTBEGIN(bugprone-macro-parentheses)
#define SVFC_REF(expr) \
  [](C & c) -> auto& { return c.expr; }
// NOLINTEND(bugprone-macro-parentheses)

Registry<C> build_firmware_registry() {
  using namespace svfc::core;
  using namespace svfc::model;
  Registry<C> r;
  // The controller's model of the vehicle (Table 1 and fills).
  for (const VehicleField& f : vehicle_fields()) {
    r.add(number_key<C>(
        std::string("vehicle.") + f.name, f.help, [&f](C& c) -> double& { return field_of(c.controller.vehicle, f); },
        f.range));
  }
  r.add({"model.inertia", "inertia set: swapped (default, Jx=0.0176, Jy=Jz=3.9561) or as-printed (Table 1)",
         [](C& c, std::string_view v) {
           const std::string s = Registry<C>::trim(v);
           VehicleParams ref{};
           if (s == "swapped") ref = make_vehicle_params(InertiaSet::swapped);
           else if (s == "as-printed") ref = make_vehicle_params(InertiaSet::as_printed);
           else return "expected one of swapped|as-printed, got '" + s + "'";
           c.controller.vehicle.jx_kg_m2 = ref.jx_kg_m2;
           c.controller.vehicle.jy_kg_m2 = ref.jy_kg_m2;
           c.controller.vehicle.jz_kg_m2 = ref.jz_kg_m2;
           return std::string();
         },
         [](const C& c) {
           const VehicleParams ap = make_vehicle_params(InertiaSet::as_printed);
           const VehicleParams sw = make_vehicle_params(InertiaSet::swapped);
           const VehicleParams& v = c.controller.vehicle;
           const auto same = [&v](const VehicleParams& p) {
             return v.jx_kg_m2 == p.jx_kg_m2 && v.jy_kg_m2 == p.jy_kg_m2 && v.jz_kg_m2 == p.jz_kg_m2;
           };
           return std::string(same(sw) ? "swapped" : same(ap) ? "as-printed" : "custom");
         }});
  r.add(choice_key<C, ImmersionSign>(
      "model.immersion_sign", "alpha_im = alpha_nt (+|-|0) Rc_dot/V", SVFC_REF(controller.vehicle.immersion_sign),
      {{"plus", ImmersionSign::plus}, {"minus", ImmersionSign::minus}, {"zero", ImmersionSign::zero}}));
  // The control law.
  r.add(number_key<C>("controller.dt_s", "control period", SVFC_REF(controller.dt_s), control_period_range()));
  r.add(array_key<C, 3>("controller.p", "sliding surface P (diag)", SVFC_REF(controller.p), positive()));
  r.add(array_key<C, 3>("controller.q", "sliding surface Q (diag)", SVFC_REF(controller.q), positive()));
  r.add(number_key<C>("controller.gamma1", "g = gamma1/gamma2 in (1, 2)", SVFC_REF(controller.gamma1), positive()));
  r.add(number_key<C>("controller.gamma2", "g = gamma1/gamma2 in (1, 2)", SVFC_REF(controller.gamma2), positive()));
  r.add(array_key<C, 3>("controller.chi2", "reaching law chi2 (diag)", SVFC_REF(controller.chi2), positive()));
  r.add(array_key<C, 3>("controller.chi3", "reaching law chi3 (diag)", SVFC_REF(controller.chi3), non_negative()));
  r.add(number_key<C>("controller.chi1", "reaching law chi1; negative = g_et/(1-a_et)", SVFC_REF(controller.chi1),
                      any_finite()));
  r.add(number_key<C>("controller.varsigma", "smoothing of the chi1 tanh term", SVFC_REF(controller.varsigma),
                      positive()));
  r.add(choice_key<C, NTerm>("controller.n_term", "N term of tau_eq", SVFC_REF(controller.n_term),
                             {{"exact", NTerm::exact}, {"as-printed", NTerm::as_printed}}));
  r.add(flag_key<C>("controller.event_gain", "multiply the law by (1 + a_et)", SVFC_REF(controller.event_gain)));
  r.add(choice_key<C, SwitchingTerm>(
      "controller.switching", "chi3 sgn(S) or chi3 tanh(S/boundary_layer)", SVFC_REF(controller.switching),
      {{"sign", SwitchingTerm::sign}, {"boundary-layer", SwitchingTerm::boundary_layer}}));
  r.add(number_key<C>("controller.boundary_layer", "width of the boundary layer", SVFC_REF(controller.boundary_layer),
                      positive()));
  r.add(
      flag_key<C>("trigger.enabled", "event trigger on; off = send every step", SVFC_REF(controller.trigger_enabled)));
  r.add(choice_key<C, TriggerTest>(
      "trigger.test", "event test", SVFC_REF(controller.trigger),
      {{"comp", TriggerTest::comp}, {"norm", TriggerTest::norm}, {"indep", TriggerTest::indep}}));
  r.add(number_key<C>("trigger.a_et", "relative threshold, [0, 1)", SVFC_REF(controller.a_et), fraction()));
  r.add(number_key<C>("trigger.g_et", "absolute threshold, rad/s^2", SVFC_REF(controller.g_et), non_negative()));
  r.add(choice_key<C, AllocationHold>(
      "allocation.hold", "hold u between events (paper) or re-allocate the held tau every step",
      SVFC_REF(controller.hold), {{"u", AllocationHold::hold_u}, {"tau", AllocationHold::hold_tau}}));
  r.add(array_key<C, 3>("observer.k", "observer gains k1,k2,k3", SVFC_REF(controller.observer_k), positive()));
  r.add(number_key<C>("observer.alpha", "observer exponent base a, in (2/3, 1]", SVFC_REF(controller.observer_alpha),
                      positive()));
  r.add(choice_key<C, PlaningEstimate>("controller.planing", "planing term of F", SVFC_REF(controller.planing),
                                       {{"measured", PlaningEstimate::measured},
                                        {"rates-only", PlaningEstimate::rates_only},
                                        {"off", PlaningEstimate::off}}));
  r.add(number_key<C>("controller.singular_cos_theta", "|cos theta| below this is singular",
                      SVFC_REF(controller.singular_cos_theta), fraction()));
  // Flight with real actuators (docs/flight.md); the defaults are the paper's (all of it off).
  r.add(choice_key<C, AllocationMode>(
      "allocation.mode", "exact: the paper's u = B^+ H^-1 eta; constrained: prioritized, inside travel",
      SVFC_REF(controller.allocation),
      {{"exact", AllocationMode::exact}, {"constrained", AllocationMode::constrained}}));
  r.add(flag_key<C>("allocation.redistribute",
                    "constrained allocation: re-allocate an axis' unmet part over the actuators not at travel",
                    SVFC_REF(controller.redistribute)));
  r.add({"allocation.priority", "order the constrained allocation serves the axes in (roll,pitch,yaw,heave)",
         [](C& c, std::string_view v) {
           static const std::pair<const char*, AllocAxis> kNames[] = {{"roll", AllocAxis::roll},
                                                                      {"pitch", AllocAxis::pitch},
                                                                      {"yaw", AllocAxis::yaw},
                                                                      {"heave", AllocAxis::heave}};
           std::array<AllocAxis, 4> out{};
           bool seen[4] = {false, false, false, false};
           std::size_t n = 0;
           std::string_view rest = v;
           while (true) {
             const auto comma = rest.find(',');
             const std::string name = Registry<C>::trim(rest.substr(0, comma));
             bool found = false;
             for (const auto& [text, axis] : kNames) {
               if (name == text && n < 4 && !seen[static_cast<std::size_t>(axis)]) {
                 out[n++] = axis;
                 seen[static_cast<std::size_t>(axis)] = found = true;
               }
             }
             if (!found)
               return "expected the four axes roll, pitch, yaw, heave once each, in priority order; got '" +
                      std::string(v) + "'";
             if (comma == std::string_view::npos) break;
             rest = rest.substr(comma + 1);
           }
           if (n != 4) return "expected the four axes roll, pitch, yaw, heave, got '" + std::string(v) + "'";
           c.controller.priority = out;
           return std::string();
         },
         [](const C& c) {
           static const char* const kNames[] = {"roll", "pitch", "yaw", "heave"};
           std::string s;
           for (AllocAxis a : c.controller.priority) {
             if (!s.empty()) s += ',';
             s += kNames[static_cast<std::size_t>(a)];
           }
           return s;
         }});
  r.add(array_key<C, 5>("limits.travel_rad", "actuator travel the firmware commands within: cavitator, fins 1-4",
                        SVFC_REF(controller.limits.travel_rad), {0.0, 32.0, false, true}));
  r.add(array_key<C, 5>("limits.slew_rad_s", "actuator slew-rate limit the firmware commands within",
                        SVFC_REF(controller.limits.slew_rad_s), positive()));
  r.add(array_key<C, 5>("servo_model.lag_s", "the firmware's servo model: first-order lag per actuator (0: ideal)",
                        SVFC_REF(controller.limits.lag_s), non_negative()));
  r.add(number_key<C>("controller.lag_target_s", "lag compensation: the effective servo lag sought (0: off)",
                      SVFC_REF(controller.lag_target_s), non_negative()));
  r.add(number_key<C>("controller.reentry_rad_s",
                      "after coasting, the revealed error leaves the reference at this natural frequency (0: a step; "
                      "at most 0.5 / controller.dt_s)",
                      SVFC_REF(controller.reentry_rad_s), non_negative()));
  r.add(flag_key<C>("controller.slew_guard", "keep |u_c - u_hat| <= slew x lag (the servo out of its slew limit)",
                    SVFC_REF(controller.slew_guard)));
  r.add(flag_key<C>("heave.enabled", "heave law: carry the weight and turn the path (constrained allocation)",
                    SVFC_REF(controller.heave.enabled)));
  r.add(number_key<C>("heave.k_w", "heave law gain on w - w_ref, 1/s", SVFC_REF(controller.heave.k_w), non_negative()));
  r.add(number_key<C>("heave.k_wi", "heave law integral gain, 1/s^2", SVFC_REF(controller.heave.k_wi), non_negative()));
  r.add(number_key<C>("heave.w_ref_lc", "w_ref = this x Lc q (1: zero cavitator incidence)",
                      SVFC_REF(controller.heave.w_ref_lc), any_finite()));
  r.add(flag_key<C>("heave.feedforward", "gravity and V q_ff feed-forward", SVFC_REF(controller.heave.feedforward)));
  r.add(flag_key<C>("governor.pitch", "keep the pitch reference within the limit of the flight path",
                    SVFC_REF(controller.governor.pitch)));
  r.add(flag_key<C>("governor.yaw", "keep the yaw reference within the limit of the flight path heading",
                    SVFC_REF(controller.governor.yaw)));
  r.add(number_key<C>("governor.fraction", "governor limit as a fraction of the planing onset, (0, 1]",
                      SVFC_REF(controller.governor.fraction), {0.0, 1.0, false, true}));
  r.add(number_key<C>("governor.linear", "governor exact up to this fraction of its limit, [0, 1)",
                      SVFC_REF(controller.governor.linear), fraction()));
  r.add(number_key<C>("governor.filter_s", "time constant of the path-angle rate estimate",
                      SVFC_REF(controller.governor.filter_s), positive()));
  r.add(flag_key<C>("guidance.bank_to_turn", "roll reference turns the flight path towards psi_d",
                    SVFC_REF(controller.bank_to_turn.enabled)));
  r.add(number_key<C>("guidance.k_chi", "bank-to-turn: heading error to heading rate, 1/s",
                      SVFC_REF(controller.bank_to_turn.k_chi), non_negative()));
  r.add(number_key<C>("guidance.chi_rate_max", "bank-to-turn: heading-rate limit, rad/s",
                      SVFC_REF(controller.bank_to_turn.chi_rate_max), positive()));
  r.add(number_key<C>("guidance.phi_max", "bank-to-turn: bank-angle limit, rad",
                      SVFC_REF(controller.bank_to_turn.phi_max), {0.0, 1.5, false}));
  r.add(number_key<C>("guidance.wn", "bank-to-turn: bank filter natural frequency, rad/s",
                      SVFC_REF(controller.bank_to_turn.wn), positive()));
  r.add(choice_key<C, TriggerSpace>(
      "trigger.space", "what the trigger compares: tau (paper), effect, actuator", SVFC_REF(controller.trigger_space),
      {{"tau", TriggerSpace::tau}, {"effect", TriggerSpace::effect}, {"actuator", TriggerSpace::actuator}}));
  r.add(array_key<C, 4>("trigger.g_effect", "effect-space thresholds: roll, pitch, yaw rad/s^2, heave m/s^2",
                        SVFC_REF(controller.g_effect), non_negative()));
  r.add(array_key<C, 5>("trigger.g_actuator_rad", "actuator-space thresholds per actuator, rad",
                        SVFC_REF(controller.g_actuator_rad), non_negative()));
  r.add(number_key<C>("trigger.min_interval_s",
                      "command trigger: no event within this long of the last (whole periods, rounded up; 0: none)",
                      SVFC_REF(controller.min_interval_s), {0.0, 10.0, true, true}));
  r.add(number_key<C>("trigger.residual_fraction",
                      "effect-space events refresh only the actuators needed to bring the rest within this fraction "
                      "of the thresholds (0: all five)",
                      SVFC_REF(controller.residual_fraction), {0.0, 1.0, true, true}));
  r.add(choice_key<C, CommandHold>(
      "trigger.hold",
      "between events the actuators hold the command (zero), extrapolate its slope "
      "(first) or follow the curve the firmware's own closed loop predicts (predicted); "
      "first and predicted: in-process only",
      SVFC_REF(controller.command_hold),
      {{"zero", CommandHold::zero}, {"first", CommandHold::first}, {"predicted", CommandHold::predicted}}));
  r.add(number_key<C>("trigger.slope_filter_s", "first-order hold: time constant of the command-slope estimate",
                      SVFC_REF(controller.slope_filter_s), non_negative()));
  r.add(number_key<C>("trigger.hold_span_s",
                      "predicted hold: how far the command curve of an event reaches, s (whole periods; then held)",
                      SVFC_REF(controller.hold_span_s), {0.0, 1.0, false, true}));
  // What the firmware knows of its sensors: the measurement conditioning and the trigger's noise floor.
  r.add(array_key<C, 3>("sensing.attitude_noise_rad",
                        "declared attitude noise, 1 sigma per sample (0: exact; conditioning on when any is > 0)",
                        SVFC_REF(controller.sensing.attitude_noise_rad), non_negative()));
  r.add(array_key<C, 3>("sensing.rate_noise_rad_s", "declared body-rate noise, 1 sigma per sample",
                        SVFC_REF(controller.sensing.rate_noise_rad_s), non_negative()));
  r.add(number_key<C>("sensing.velocity_noise_m_s", "declared body-velocity (v, w) noise, 1 sigma per sample",
                      SVFC_REF(controller.sensing.velocity_noise_m_s), non_negative()));
  r.add(array_key<C, 3>("sensing.model_accel_error_rad_s2",
                        "conditioning: body angular acceleration the model may miss, 1 sigma per period",
                        SVFC_REF(controller.sensing.model_accel_error_rad_s2), positive()));
  r.add(number_key<C>("sensing.model_velocity_error_m_s2",
                      "conditioning: body acceleration (v, w) the filter allows, 1 sigma per period",
                      SVFC_REF(controller.sensing.model_velocity_error_m_s2), positive()));
  r.add(number_key<C>("sensing.trigger_sigmas",
                      "effect thresholds at least this many sigma of the conditioned noise's command effect (0: off)",
                      SVFC_REF(controller.sensing.trigger_sigmas), {0.0, 100.0, true, true}));
  r.add(choice_key<C, ObserverInput>("observer.input", "observer's input: eta (paper) or applied (servo model)",
                                     SVFC_REF(controller.observer_input),
                                     {{"eta", ObserverInput::eta}, {"applied", ObserverInput::applied}}));
  // The attitude reference: sinusoid + rate-limited step per axis, or a table (reference_generator.hpp).
  const auto sinusoid_key = [&r](const char* name, const char* help, double core::SinusoidAxis::*field, Range range) {
    r.add({std::string("reference.") + name, help,
           [field, range](C& c, std::string_view v) {
             double x[3];
             std::string why = parse_numbers(v, range, 3, true, x);
             if (why.empty()) {
               for (std::size_t i = 0; i < 3; ++i) c.reference.sinusoid[i].*field = x[i];
             }
             return why;
           },
           [field](const C& c) {
             std::string s;
             for (std::size_t i = 0; i < 3; ++i) {
               if (i != 0) s += ',';
               s += format_number(c.reference.sinusoid[i].*field);
             }
             return s;
           }});
  };
  sinusoid_key("offset_rad", "X1d = offset + A cos(omega t + phase): offset per axis (roll, pitch, yaw)",
               &core::SinusoidAxis::offset_rad, any_finite());
  sinusoid_key("amplitude_rad", "sinusoid amplitude A per axis", &core::SinusoidAxis::amplitude_rad, any_finite());
  sinusoid_key("omega_rad_s", "sinusoid angular frequency per axis", &core::SinusoidAxis::omega_rad_s, any_finite());
  sinusoid_key("phase_rad", "sinusoid phase per axis", &core::SinusoidAxis::phase_rad, any_finite());
  r.add(array_key<C, 3>("reference.step_rad", "a step added per axis (0: none)", SVFC_REF(reference.step_rad),
                        any_finite()));
  r.add(array_key<C, 3>("reference.step_time_s", "when each step starts", SVFC_REF(reference.step_time_s),
                        non_negative()));
  r.add(array_key<C, 3>("reference.step_rate_rad_s", "peak rate of each step's cosine ramp",
                        SVFC_REF(reference.step_rate_rad_s), positive()));
  r.add(array_key<C, 3>("reference.step_accel_rad_s2",
                        "peak acceleration of each step's ramp (stretches it when the rate allows more; 0: no bound)",
                        SVFC_REF(reference.step_accel_rad_s2), non_negative()));
  r.add({"reference.table", "CSV file t,phi,theta,psi replacing the sinusoid and the steps (empty: none)",
         [](C& c, std::string_view v) {
           c.reference_table = Registry<C>::trim(v);
           return std::string();
         },
         [](const C& c) { return c.reference_table; }});
  // The application node: keepalive, status, sample freshness and the failsafe.
  r.add(number_key<C>("node.keepalive_ms", "longest actuator silence before the held command is repeated",
                      SVFC_REF(node.keepalive_ms), positive()));
  r.add(number_key<C>("node.status_ms", "FC_STATUS period", SVFC_REF(node.status_ms), positive()));
  r.add(number_key<C>("node.sensor_timeout_ms", "older sensor samples are not used (degraded mode)",
                      SVFC_REF(node.sensor_timeout_ms), positive()));
  r.add(number_key<C>("node.failsafe_ms", "degraded this long: failsafe (safe command once, then no commands)",
                      SVFC_REF(node.failsafe_ms), positive()));
  r.add(number_key<C>("node.coast_ms",
                      "longest flight on the controller's own prediction while samples are missing; 0: off",
                      SVFC_REF(node.coast_ms), non_negative()));
  r.add(array_key<C, 5>("node.safe_command_rad", "command sent on entering failsafe: cavitator, fins 1-4",
                        SVFC_REF(node.safe_command_rad), {-32.0, 32.0, true, true}));
  r.add({"node.deadband_lsb",
         "on an event, send only to actuators whose command moved by >= this many 1e-5 rad LSB (whole number, 0: "
         "all)",
         [](C& c, std::string_view v) {
           double x = 0.0;
           std::string why = parse_number(v, {0.0, 8388607.0, true, true}, x);
           if (why.empty() && x != std::floor(x)) why = "must be a whole number of LSB";
           if (why.empty()) c.node.deadband_lsb = x;
           return why;
         },
         [](const C& c) { return format_number(c.node.deadband_lsb); }});
  r.add(flag_key<C>("node.actuator_feedback",
                    "use the actuators' position reports (ACT_FB) as measured deflections (on/off)",
                    SVFC_REF(node.actuator_feedback)));
  r.add(number_key<C>(
      "node.actuator_fault_ms",
      "an actuator whose position reports stop, or stay still and more than node.actuator_fault_rad from where "
      "the controller's servo model expects it, this long is declared failed and flown around (needs "
      "allocation.mode = constrained and the reports, actuator.feedback_ms); 0: off",
      SVFC_REF(node.actuator_fault_ms), non_negative()));
  r.add(number_key<C>("node.actuator_fault_rad",
                      "how far a position report may be from where the controller expects the actuator without "
                      "counting against it (node.actuator_fault_ms)",
                      SVFC_REF(node.actuator_fault_rad), positive()));
  r.add(choice_key<C, app::SpoofResponse>(
      "node.spoof_response",
      "a frame on one of the firmware's own command IDs is counted as spoofed and flagged in FC_STATUS (alarm); "
      "reassert also repeats the command in force to that actuator at the next step",
      SVFC_REF(node.spoof_response), {{"alarm", app::SpoofResponse::alarm}, {"reassert", app::SpoofResponse::reassert}}));
  return r;
}
#undef SVFC_REF

}  // namespace

const Registry<FirmwareConfig>& firmware_registry() {
  static const Registry<FirmwareConfig> r = build_firmware_registry();
  return r;
}

std::optional<Error> load_reference_table(FirmwareConfig& c) {
  c.table_rows.clear();
  if (c.reference_table.empty()) return std::nullopt;
  const std::string& path = c.reference_table;
  std::string text;
  if (std::string why = read_text_file(path, text); !why.empty()) return Error{"reference.table", "'" + path + "': " + why, {}};
  std::istringstream in(text);
  std::string line;
  long lineno = 0;
  bool header = false;
  std::vector<core::ReferenceRow> rows;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    const std::string where = path + ":" + std::to_string(lineno);
    std::vector<std::string> cells;
    std::string cur;
    for (char ch : line) {
      if (ch == ',') {
        cells.push_back(Registry<C>::trim(cur));
        cur.clear();
      } else {
        cur += ch;
      }
    }
    cells.push_back(Registry<C>::trim(cur));
    if (!header) {
      if (cells != std::vector<std::string>{"t", "phi", "theta", "psi"}) {
        return Error{"reference.table", "expected the header t,phi,theta,psi", where};
      }
      header = true;
      continue;
    }
    if (cells.size() != 4)
      return Error{"reference.table", "expected 4 columns, got " + std::to_string(cells.size()), where};
    core::ReferenceRow row{};
    double v[4];
    for (std::size_t i = 0; i < 4; ++i) {
      std::string why = parse_number(cells[i], any_finite(), v[i]);
      if (!why.empty()) return Error{"reference.table", "column " + std::to_string(i + 1) + ": " + why, where};
    }
    row.t_s = v[0];
    for (std::size_t i = 0; i < 3; ++i) row.x1d_rad[i] = v[i + 1];
    if (rows.empty() && row.t_s != 0.0) return Error{"reference.table", "the first row must be at t = 0", where};
    if (!rows.empty() && !(row.t_s > rows.back().t_s))
      return Error{"reference.table", "t must increase strictly", where};
    if (rows.size() >= 1000000) return Error{"reference.table", "more than 1,000,000 rows", where};
    rows.push_back(row);
  }
  if (rows.size() < 2) return Error{"reference.table", "'" + path + "' needs a header and at least two rows", {}};
  c.table_rows = std::move(rows);
  return std::nullopt;
}

app::NodeConfig node_config(const FirmwareConfig& c) {
  const auto steps = [&c](double ms) {
    const double n = std::round(ms * 1e-3 / c.controller.dt_s);
    return static_cast<std::uint32_t>(n < 1.0 ? 1.0 : n);
  };
  app::NodeConfig n;
  n.keepalive_steps = steps(c.node.keepalive_ms);
  n.status_steps = steps(c.node.status_ms);
  n.sensor_timeout_steps = steps(c.node.sensor_timeout_ms);
  n.failsafe_steps = steps(c.node.failsafe_ms);
  n.coast_steps = c.node.coast_ms > 0.0 ? steps(c.node.coast_ms) : 0U;
  n.safe_command_rad = c.node.safe_command_rad;
  n.deadband_lsb = static_cast<std::uint32_t>(c.node.deadband_lsb);
  n.use_feedback = c.node.actuator_feedback;
  n.fault.steps = c.node.actuator_fault_ms > 0.0 ? steps(c.node.actuator_fault_ms) : 0U;
  n.fault.away_rad = c.node.actuator_fault_rad;
  n.spoof_response = c.node.spoof_response;
  return n;
}

std::optional<Error> check_bus_carries(const FirmwareConfig& c, bool authenticated) {
  const core::ControllerConfig& k = c.controller;
  if (k.command_hold == core::CommandHold::first) {
    return Error{"trigger.hold",
                 "first needs a slope in the actuator command frame, which no frame carries (svsim run without "
                 "--codec only)",
                 {}};
  }
  if (k.command_hold != core::CommandHold::predicted) return std::nullopt;
  if (authenticated) {
    return Error{"trigger.hold",
                 "predicted sends ACT_CRV, whose 8 bytes leave no room for a MAC: not with authenticated frames",
                 {}};
  }
  // (raw / 1e5: the decimal the field's range is, 0.65535, not the rounding of raw x 1e-5)
  static_assert(hal::can::kDeflectionLsbRad == 1e-5);
  const double max_deflection = static_cast<double>(hal::can::raw_max(hal::can::kCurveDeflectionBits)) / 1e5;
  for (double t : k.limits.travel_rad) {
    if (t > max_deflection) {
      return Error{"limits.travel_rad",
                   "with trigger.hold = predicted at most " + format_number(max_deflection) +
                       " rad (ACT_CRV's deflection field), got " + format_number(t),
                   {}};
    }
  }
  if (std::round(k.hold_span_s / k.dt_s) > hal::can::kCurveMaxAge) {
    return Error{"trigger.hold_span_s",
                 "at most " + std::to_string(hal::can::kCurveMaxAge) + " control periods (ACT_CRV's age field), got " +
                     format_number(k.hold_span_s) + " s at controller.dt_s = " + format_number(k.dt_s) + " s",
                 {}};
  }
  return std::nullopt;
}

std::optional<Error> check(const FirmwareConfig& c) {
  const model::VehicleParams& v = c.controller.vehicle;
  const model::CavityAtTail cav = model::cavity_at_tail(v);
  if (!cav.valid) {
    return Error{"vehicle.cavitation_number",
                 "the Logvinovich cavity formulas leave their domain (K1 <= 0 or K2 <= 0) for sigma = " +
                     format_number(v.cavitation_number) +
                     " and L/Rn = " + format_number(v.length_m / v.cavitator_radius_m),
                 {}};
  }
  if (cav.radius_m <= v.tail_radius_m) {
    return Error{"vehicle.tail_radius_m",
                 "the tail (R = " + format_number(v.tail_radius_m) +
                     " m) does not fit in the cavity (Rc = " + format_number(cav.radius_m) + " m)",
                 {}};
  }
  if (v.cavitator_arm_m >= v.length_m)
    return Error{"vehicle.cavitator_arm_m", "must be shorter than vehicle.length_m", {}};
  // Periods must be representable in control steps (at most 2^31 of them).
  for (const auto& [key, ms] :
       {std::pair{"node.keepalive_ms", c.node.keepalive_ms}, std::pair{"node.status_ms", c.node.status_ms},
        std::pair{"node.sensor_timeout_ms", c.node.sensor_timeout_ms},
        std::pair{"node.failsafe_ms", c.node.failsafe_ms}, std::pair{"node.coast_ms", c.node.coast_ms},
        std::pair{"node.actuator_fault_ms", c.node.actuator_fault_ms}}) {
    if (ms * 1e-3 / c.controller.dt_s > 2147483647.0) {
      return Error{key, "is more than 2^31 control periods", {}};
    }
  }
  if (c.node.failsafe_ms < c.node.sensor_timeout_ms) {
    return Error{"node.failsafe_ms", "must not be shorter than node.sensor_timeout_ms", {}};
  }
  if (c.node.actuator_fault_ms > 0.0 && c.controller.allocation != core::AllocationMode::constrained) {
    return Error{"node.actuator_fault_ms",
                 "needs allocation.mode = constrained (the exact allocation has no limits to fly around a failed "
                 "actuator)",
                 {}};
  }
  const char* bad = nullptr;
  if (core::check(c.controller, &bad) != Status::ok) {
    const std::string field = bad;
    const std::string key = field.find('.') != std::string::npos ? field
                            : field == "a_et" || field == "g_et" ? "trigger." + field
                            : field == "observer_k"              ? std::string("observer.k")
                            : field == "observer_alpha"          ? std::string("observer.alpha")
                                                                 : "controller." + field;
    return Error{key, "outside its valid range (the key list gives the ranges)", {}};
  }
  return std::nullopt;
}

}  // namespace svfc::config
