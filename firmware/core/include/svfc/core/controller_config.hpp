// SPDX-License-Identifier: BSD-3-Clause
// Configuration of the controller core (docs/model.md 3 "The control model and the paper's controller" and 4
// "Beyond the paper"). Every reconstruction choice the controller makes is a switch here, default = the
// paper's reading (docs/model.md 7 "Reconstruction choices and switches").
// Plain double data, checked once by check() and converted to the run-time scalar at construction.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "svfc/model/vehicle_params.hpp"
#include "svfc/status.hpp"

namespace svfc::core {

/// N term of tau_eq: `exact` is d/dt of the surface; `as_printed` lacks the factor g = gamma1/gamma2.
enum class NTerm : std::uint8_t { exact, as_printed };
/// chi3 sgn(S) in the reaching law (`sign`, the paper) or chi3 tanh(S / boundary_layer).
enum class SwitchingTerm : std::uint8_t { sign, boundary_layer };
/// comp: any component over its threshold refreshes all; norm: vector norms; indep: per channel.
enum class TriggerTest : std::uint8_t { comp, norm, indep };
/// hold_u: u = B^+ H^-1 eta computed on events and held (the paper); hold_tau: re-allocate eta every step.
enum class AllocationHold : std::uint8_t { hold_u, hold_tau };
/// Planing term of F from measured (v, w, q, r), from rates only (v = w = 0), or left out.
enum class PlaningEstimate : std::uint8_t { measured, rates_only, off };
/// exact: the paper's u = B^+ H^-1 eta (no limits; the reproduction); constrained: the prioritized allocation
/// of the effectiveness matrix inside the actuators' travel (control_allocation.hpp).
enum class AllocationMode : std::uint8_t { exact, constrained };
/// What the event trigger compares: tau (the paper: |tau - eta| against a_et |eta| + g_et, then allocate on
/// events); effect (the acceleration effect of the command change, E (u - u_sent), per roll, pitch, yaw and
/// heave, against a_et |E u_sent| + g_effect); actuator (each actuator's command against the last one sent,
/// |u_i - u_sent_i| > a_et |u_sent_i| + g_actuator_i, the quantity the bus carries).
enum class TriggerSpace : std::uint8_t { tau, effect, actuator };
/// What the observer's model-reference input is: eta (the paper: the held demand) or applied (the
/// acceleration of the deflection the servo model says is really there: no windup under saturation or lag).
enum class ObserverInput : std::uint8_t { eta, applied };
/// What the actuators do with a command between events: hold it (zero, the paper) or extrapolate it along the
/// slope sent with it (first: u(t) = u_k + slope_k (t - t_k), within travel; in-process only so far, the
/// ACT_CMD frame carries no slope).
enum class CommandHold : std::uint8_t { zero, first, predicted };
/// Axes the constrained allocation serves, in priority order (control_allocation.hpp's Axis).
enum class AllocAxis : std::uint8_t { roll = 0, pitch = 1, yaw = 2, heave = 3 };

/// A constrained-flash build (SVFC_CONSTRAINED_FLASH: the bare-metal images, whose budget is 64 KiB) leaves
/// out the measurement conditioning (sensing.* noise), the first-order hold and the trigger's partial refresh;
/// check() refuses a configuration that asks for them. The minimum inter-event time stays.
#ifdef SVFC_CONSTRAINED_FLASH
inline constexpr bool kConstrainedFlash = true;
#else
inline constexpr bool kConstrainedFlash = false;
#endif

inline constexpr std::size_t kAxes = 3;
inline constexpr std::size_t kActuators = 5;

/// What the firmware knows of its actuators (cavitator, fins 1-4): travel and slew-rate limits, and the
/// first-order lag of its internal servo model (0: an ideal servo). The paper's idealised actuators have no
/// limits, which the defaults express as the command frame's range (+-32 rad) and 10^6 rad/s: every command
/// is clamped to these on every step, so none ever leaves the firmware outside them.
struct ActuatorLimits {
  std::array<double, kActuators> travel_rad{32.0, 32.0, 32.0, 32.0, 32.0};
  std::array<double, kActuators> slew_rad_s{1e6, 1e6, 1e6, 1e6, 1e6};
  std::array<double, kActuators> lag_s{0.0, 0.0, 0.0, 0.0, 0.0};
};

/// The heave law of flight_path.hpp (constrained allocation only).
struct HeaveConfig {
  bool enabled = false;
  double k_w = 15.0;        ///< 1/s: w error to heave acceleration.
  double k_wi = 0.0;        ///< 1/s^2: integral of the w error.
  double w_ref_lc = 1.0;    ///< w_ref = w_ref_lc Lc q (1: zero cavitator incidence).
  bool feedforward = true;  ///< gravity and V q_ff.
};

/// The flight-path governors of flight_path.hpp.
struct GovernorConfig {
  bool pitch = false;
  bool yaw = false;
  double fraction = 0.55;  ///< limit = fraction x the planing onset (Rc - R) / L of the controller's model.
  double linear = 0.5;     ///< exact (x_r = x_d) up to linear x limit.
  double filter_s = 0.02;  ///< time constant of the path-angle rate estimate.
};

/// Bank-to-turn guidance (flight_path.hpp): the roll reference turns the path towards psi_d.
struct BankToTurnConfig {
  bool enabled = false;
  double k_chi = 0.5;          ///< 1/s, heading error to heading rate.
  double chi_rate_max = 0.15;  ///< rad/s.
  double phi_max = 0.6;        ///< rad.
  double wn = 4.0;             ///< rad/s, the bank filter's natural frequency.
};

/// What the firmware knows of its sensors (their datasheet, as 1 sigma per sample at the control rate) and the
/// model error its conditioning allows (conditioning.hpp). All noise zero (the default): the measurements
/// are used as they arrive, and the trigger's thresholds are the configured ones.
struct SensingConfig {
  std::array<double, kAxes> attitude_noise_rad{};  ///< Euler angles, white part.
  std::array<double, kAxes> rate_noise_rad_s{};    ///< Body rates.
  double velocity_noise_m_s = 0.0;                 ///< Body v and w.
  /// The body angular acceleration the model may miss per period (1 sigma): the rate filter's process noise.
  std::array<double, kAxes> model_accel_error_rad_s2{0.5, 0.5, 0.5};
  double model_velocity_error_m_s2 = 2.0;  ///< The same for v and w.
  /// Noise-floor rule of the command trigger: each threshold is at least this many times the standard
  /// deviation of the command effect that the conditioned noise produces (command_trigger.hpp); 0: off.
  double trigger_sigmas = 0.0;
};

struct ControllerConfig {
  double dt_s = 1e-3;                               ///< Fixed control period, 1e-6 to 1 s.
  std::array<double, kAxes> p{120.0, 90.0, 120.0};  ///< Sliding surface, linear gain.
  std::array<double, kAxes> q{6.0, 6.0, 6.0};       ///< Sliding surface, terminal gain.
  double gamma1 = 7.0;                              ///< g = gamma1 / gamma2, 1 < g < 2.
  double gamma2 = 5.0;
  std::array<double, kAxes> chi2{250.0, 180.0, 180.0};
  std::array<double, kAxes> chi3{1.0, 0.5, 0.5};
  double chi1 = -1.0;      ///< Negative: derived as g_et / (1 - a_et) (the paper's choice).
  double varsigma = 0.01;  ///< Smoothing of chi1 tanh(chi1 S / varsigma); not given by the paper.
  NTerm n_term = NTerm::exact;
  bool event_gain = true;  ///< Multiply the law by (1 + a_et), also when the trigger is disabled.
  SwitchingTerm switching = SwitchingTerm::sign;
  double boundary_layer = 0.01;  ///< Width for SwitchingTerm::boundary_layer.

  bool trigger_enabled = true;  ///< false: every step is an event (the periodic baseline).
  TriggerTest trigger = TriggerTest::comp;
  double a_et = 0.1;   ///< Relative threshold.
  double g_et = 0.01;  ///< Absolute threshold, rad/s^2.
  AllocationHold hold = AllocationHold::hold_u;

  std::array<double, kAxes> observer_k{31.0, 311.0, 1001.0};
  double observer_alpha = 0.9;  ///< a_i = i alpha - (i - 1).

  PlaningEstimate planing = PlaningEstimate::measured;
  double singular_cos_theta = 0.01;  ///< |cos(theta)| below this is reported as singular_attitude.

  // Flight with real actuators (the paper's defaults leave all of it off; docs/flight.md).
  AllocationMode allocation = AllocationMode::exact;
  std::array<AllocAxis, 4> priority{AllocAxis::pitch, AllocAxis::heave, AllocAxis::roll, AllocAxis::yaw};
  /// Constrained allocation: re-allocate an axis' unmet part over the actuators not at travel (docs/flight.md
  /// 3.2; the flyable profile turns it on).
  bool redistribute = false;
  ActuatorLimits limits{};
  double lag_target_s = 0.0;  ///< Lag compensation u_c = u_hat + (lag / lag_target)(u_d - u_hat); 0: off.
  bool slew_guard = true;     ///< Constrained: |u_c - u_hat| <= slew x lag (the servo stays out of its slew limit).
  /// After coasting (Controller::coast), the error the first sample reveals is taken out of the law's
  /// reference and returned at this natural frequency (critically damped, rad/s); 0: not shaped (a step).
  /// Not read by a constrained-flash build, which does not coast.
  double reentry_rad_s = 0.0;
  HeaveConfig heave{};
  GovernorConfig governor{};
  BankToTurnConfig bank_to_turn{};
  TriggerSpace trigger_space = TriggerSpace::tau;
  std::array<double, 4> g_effect{0.5, 0.05, 0.05, 0.05};  ///< rad/s^2 (roll, pitch, yaw), m/s^2 (heave).
  std::array<double, kActuators> g_actuator_rad{1e-3, 1e-3, 1e-3, 1e-3, 1e-3};
  ObserverInput observer_input = ObserverInput::eta;
  /// Time regularisation of the command trigger (trigger.space effect or actuator): no event within this long
  /// of the last one (rounded up to whole periods); 0: none. The safe command, keepalives and the first
  /// command after start-up or a recovery are not events.
  double min_interval_s = 0.0;
  /// Effect-space events refresh only the actuators needed to bring the rest's effect within this fraction of
  /// each axis' threshold (command_trigger.hpp); 0: every event refreshes all five.
  double residual_fraction = 0.0;
  CommandHold command_hold = CommandHold::zero;
  double slope_filter_s = 0.005;  ///< First-order hold: time constant of the command-slope estimate.
  /// Predicted hold: how far the command curve an event sends reaches (whole periods, rounded; the curve holds
  /// its end value after it).
  double hold_span_s = 0.04;
  SensingConfig sensing{};

  model::VehicleParams vehicle{};  ///< The controller's model of the vehicle.

  [[nodiscard]] constexpr double effective_chi1() const noexcept { return chi1 < 0.0 ? g_et / (1.0 - a_et) : chi1; }
};

/// Ok, or Status::invalid_config when a value is outside its range. `bad_field`, when not null, receives
/// the name of the first offending field (a static string).
[[nodiscard]] inline Status check(const ControllerConfig& c, const char** bad_field = nullptr) noexcept {
  const auto fail = [bad_field](const char* name) {
    if (bad_field != nullptr) *bad_field = name;
    return Status::invalid_config;
  };
  const auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  if (!(c.dt_s >= 1e-6 && c.dt_s <= 1.0)) return fail("dt_s");  // 1 us to 1 s: a control period
  for (std::size_t i = 0; i < kAxes; ++i) {
    if (!positive(c.p[i])) return fail("p");
    if (!positive(c.q[i])) return fail("q");
    if (!positive(c.chi2[i])) return fail("chi2");
    if (!(std::isfinite(c.chi3[i]) && c.chi3[i] >= 0.0)) return fail("chi3");
    if (!positive(c.observer_k[i])) return fail("observer_k");
  }
  if (!positive(c.gamma1) || !positive(c.gamma2)) return fail("gamma1");
  const double g = c.gamma1 / c.gamma2;
  if (!(g > 1.0 && g < 2.0)) return fail("gamma1");
  if (!(std::isfinite(c.a_et) && c.a_et >= 0.0 && c.a_et < 1.0)) return fail("a_et");
  if (!(std::isfinite(c.g_et) && c.g_et >= 0.0)) return fail("g_et");
  if (!std::isfinite(c.chi1)) return fail("chi1");
  if (!positive(c.varsigma)) return fail("varsigma");
  if (!positive(c.boundary_layer)) return fail("boundary_layer");
  // a_3 = 3 alpha - 2 must stay positive for the observer's sig() exponents to be valid.
  if (!(c.observer_alpha > 2.0 / 3.0 && c.observer_alpha <= 1.0)) return fail("observer_alpha");
  if (!(c.singular_cos_theta > 0.0 && c.singular_cos_theta < 1.0)) return fail("singular_cos_theta");
  for (std::size_t i = 0; i < kActuators; ++i) {
    if (!(positive(c.limits.travel_rad[i]) && c.limits.travel_rad[i] <= 32.0)) return fail("limits.travel_rad");
    if (!positive(c.limits.slew_rad_s[i])) return fail("limits.slew_rad_s");
    if (!(std::isfinite(c.limits.lag_s[i]) && c.limits.lag_s[i] >= 0.0)) return fail("servo_model.lag_s");
    if (!(std::isfinite(c.g_actuator_rad[i]) && c.g_actuator_rad[i] >= 0.0)) return fail("trigger.g_actuator_rad");
  }
  for (double g4 : c.g_effect) {
    if (!(std::isfinite(g4) && g4 >= 0.0)) return fail("trigger.g_effect");
  }
  if (!(std::isfinite(c.min_interval_s) && c.min_interval_s >= 0.0 && c.min_interval_s <= 10.0))
    return fail("trigger.min_interval_s");
  if constexpr (kConstrainedFlash) {
    // Left out of this build: any use is refused (the values are never read).
    for (std::size_t i = 0; i < kAxes; ++i) {
      if (c.sensing.attitude_noise_rad[i] != 0.0) return fail("sensing.attitude_noise_rad");
      if (c.sensing.rate_noise_rad_s[i] != 0.0) return fail("sensing.rate_noise_rad_s");
    }
    if (c.sensing.velocity_noise_m_s != 0.0) return fail("sensing.velocity_noise_m_s");
    if (c.command_hold != CommandHold::zero) return fail("trigger.hold");
    if (c.residual_fraction != 0.0) return fail("trigger.residual_fraction");
  } else {
    const auto nonneg = [](double x) { return std::isfinite(x) && x >= 0.0; };
    for (std::size_t i = 0; i < kAxes; ++i) {
      if (!nonneg(c.sensing.attitude_noise_rad[i])) return fail("sensing.attitude_noise_rad");
      if (!nonneg(c.sensing.rate_noise_rad_s[i])) return fail("sensing.rate_noise_rad_s");
      if (!positive(c.sensing.model_accel_error_rad_s2[i])) return fail("sensing.model_accel_error_rad_s2");
    }
    if (!nonneg(c.sensing.velocity_noise_m_s)) return fail("sensing.velocity_noise_m_s");
    if (!positive(c.sensing.model_velocity_error_m_s2)) return fail("sensing.model_velocity_error_m_s2");
    if (!(nonneg(c.sensing.trigger_sigmas) && c.sensing.trigger_sigmas <= 100.0)) return fail("sensing.trigger_sigmas");
    if (!(std::isfinite(c.slope_filter_s) && c.slope_filter_s >= 0.0)) return fail("trigger.slope_filter_s");
    if (c.command_hold != CommandHold::zero && c.trigger_space == TriggerSpace::tau) return fail("trigger.hold");
    if (c.command_hold == CommandHold::predicted && !(c.hold_span_s >= c.dt_s && c.hold_span_s <= 1.0))
      return fail("trigger.hold_span_s");
    if (!(c.residual_fraction >= 0.0 && c.residual_fraction <= 1.0)) return fail("trigger.residual_fraction");
  }
  if (!(std::isfinite(c.lag_target_s) && c.lag_target_s >= 0.0)) return fail("controller.lag_target_s");
  // NaN fails the first comparison, infinity the second. A constrained-flash build has no re-entry shaping
  // (the field is not read there).
  if (!kConstrainedFlash && !(c.reentry_rad_s >= 0.0 && c.reentry_rad_s * c.dt_s <= 0.5))
    return fail("controller.reentry_rad_s");
  if (!(std::isfinite(c.heave.k_w) && c.heave.k_w >= 0.0)) return fail("heave.k_w");
  if (!(std::isfinite(c.heave.k_wi) && c.heave.k_wi >= 0.0)) return fail("heave.k_wi");
  if (!std::isfinite(c.heave.w_ref_lc)) return fail("heave.w_ref_lc");
  if (!(c.governor.fraction > 0.0 && c.governor.fraction <= 1.0)) return fail("governor.fraction");
  if (!(c.governor.linear >= 0.0 && c.governor.linear < 1.0)) return fail("governor.linear");
  if (!positive(c.governor.filter_s)) return fail("governor.filter_s");
  if (!(std::isfinite(c.bank_to_turn.k_chi) && c.bank_to_turn.k_chi >= 0.0)) return fail("guidance.k_chi");
  if (!positive(c.bank_to_turn.chi_rate_max)) return fail("guidance.chi_rate_max");
  if (!(c.bank_to_turn.phi_max > 0.0 && c.bank_to_turn.phi_max < 1.5)) return fail("guidance.phi_max");
  if (!positive(c.bank_to_turn.wn)) return fail("guidance.wn");
  // The heave law and the actuator-space triggers act through the constrained allocation (the governors
  // shape the reference and serve either allocation).
  const bool needs_constrained = c.heave.enabled || c.trigger_space != TriggerSpace::tau;
  if (needs_constrained && c.allocation != AllocationMode::constrained) return fail("allocation.mode");
  bool seen[4] = {false, false, false, false};
  for (AllocAxis a : c.priority) {
    const auto k = static_cast<std::size_t>(a);
    if (k > 3 || seen[k]) return fail("allocation.priority");
    seen[k] = true;
  }
  return Status::ok;
}

}  // namespace svfc::core
