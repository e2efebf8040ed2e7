// SPDX-License-Identifier: BSD-3-Clause
// The fixed-rate control pipeline. Knows nothing of CAN or clocks: the caller supplies the measurement, the
// reference and the fixed period (in the config). No heap, no exceptions; step() is O(1) (with the predicted
// hold: O(hold span) on event steps).
//
// The paper's pipeline (docs/model.md 3.6 "Step order"; allocation.mode = exact, trigger.space = tau):
//   errors and known dynamics F from the measurement, the sliding-mode law with the observer's z2, the event
//   test on tau, u = B^+ H^-1 eta on events, then the observer step with eta.
// The flyable pipeline (docs/model.md 4.9 "Flyable step order", docs/flight.md; allocation.mode = constrained),
// which adds, in this order:
//   1. the flight-path governors (the reference the vehicle can fly) and optional bank-to-turn;
//   2. the same sliding-mode law, and the heave law (the weight and the path's turn);
//   3. the prioritized allocation of [H^-1 tau; a_heave] inside travel;
//   4. lag compensation through the internal servo model, u_c = u_hat + (lag / lag_target)(u_d - u_hat),
//      clipped so that the servo stays out of its slew limit;
//   5. the event test on the command (trigger.space effect or actuator) or, with trigger.space tau, on tau;
//   6. the observer step with the acceleration of the deflection really there (observer.input = applied);
//   7. the servo model advanced with the command in force;
//   8. with trigger.hold = predicted, on an event, the curve the actuators follow until the next one
//      (forecast(): a copy of the controller, about 4 KB on the stack in double, flies the firmware's model for
//      the hold's span).
// In both, the command in force is clamped to travel and its change per period to slew x dt (x the periods
// since the last send; under the predicted hold, every period's change, the curve's included), so no command
// leaves the firmware outside the actuators' limits, by construction.
// With a declared sensor noise (cfg.sensing, docs/model.md 4.12) the measurements are first conditioned on
// the firmware's model (conditioning.hpp), and the command trigger's thresholds rise to the noise floor; its
// minimum inter-event time (cfg.min_interval_s) holds in either case.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "svfc/core/allocation.hpp"
#include "svfc/core/command_curve.hpp"
#include "svfc/core/command_trigger.hpp"
#include "svfc/core/conditioning.hpp"
#include "svfc/core/control_allocation.hpp"
#include "svfc/core/controller_config.hpp"
#include "svfc/core/flight_path.hpp"
#include "svfc/core/math.hpp"
#include "svfc/core/measurement.hpp"
#include "svfc/core/observer.hpp"
#include "svfc/core/reference.hpp"
#include "svfc/core/servo_model.hpp"
#include "svfc/core/sliding_mode.hpp"
#include "svfc/core/trigger.hpp"
#include "svfc/model/hydrodynamics.hpp"
#include "svfc/model/kinematics.hpp"
#include "svfc/model/rigid_body.hpp"
#include "svfc/status.hpp"

namespace svfc::core {

template <typename T> struct StepResult {
  Status status = Status::not_initialised;  ///< ok, or why the command was held.
  bool event = false;                       ///< The trigger refreshed the command (always at the first valid step).
  bool send = false;                        ///< u changed and must go to the actuators.
  Vec5<T> u_rad = Vec5<T>::Zero();          ///< The actuator command in force after this step.
  Vec5<T> u_demand_rad = Vec5<T>::Zero();   ///< What the law and the allocation asked for (before the limits).
  Vec5<T> u_applied_rad = Vec5<T>::Zero();  ///< The deflection the servo model says is there at t_k.
  Vec4<T> achieved = Vec4<T>::Ones();       ///< Fraction of the roll, pitch, yaw, heave demand allocated.
  std::uint8_t saturated = 0;               ///< Bit i: actuator i's demand reached its travel.
  Vec3<T> tau = Vec3<T>::Zero();            ///< This step's control signal, rad/s^2.
  Vec3<T> eta = Vec3<T>::Zero();            ///< The held control signal.
  Vec3<T> z2 = Vec3<T>::Zero();             ///< Disturbance estimate used by this step's law.
  Vec3<T> s = Vec3<T>::Zero();              ///< Sliding variable.
  Vec3<T> e1_rad = Vec3<T>::Zero();         ///< Attitude error X1 - X1r (wrapped to (-pi, pi]).
  Vec3<T> x1r_rad = Vec3<T>::Zero();        ///< The reference the law tracked (governed, when governors are on).
  T heave_m_s2 = T(0);                      ///< The heave demand (constrained allocation with heave).
};

/// What coast() and the re-entry keep (Controller::coast, Controller::reentered).
template <typename T> struct CoastState {
  T speed = T(0), mass_kg = T(0), gravity_m_s2 = T(0), reentry_w = T(0);
  Measurement<T> last_seen{};  ///< What the last accepted step's law saw (coast() predicts from it).
  bool seen = false, coasting = false, reentry_on = false, offsetting = false;
  bool coasted = false;  ///< The last accepted step was a coast() step.
  Vec3<T> offset = Vec3<T>::Zero(), offset_rate = Vec3<T>::Zero();
  Reference<T> ref{};
};
/// What a constrained-flash build keeps in its place: nothing.
struct NoCoastState {};
/// What the predicted hold keeps (trigger.hold = predicted): the curve in force and its span.
template <typename T> struct PredictedHold {
  CommandCurve<T> curve{};
  std::uint32_t span_periods = 0;
  bool active = false;
  bool forecasting = false;  ///< This controller is forecast()'s copy: it sends every period, curves nothing.
};
struct NoPredictedHold {};
/// What fail_actuators() keeps.
template <typename T> struct FailedActuators {
  std::uint8_t failed = 0;           ///< Bit i: actuator i out.
  Vec5<T> at_rad = Vec5<T>::Zero();  ///< Where they stay.
};
/// What a constrained-flash build keeps in its place: nothing.
struct NoFailedActuators {};

template <typename T> class Controller {
 public:
  /// Cost: B^+ and the effectiveness pseudo-inverse, the servo model's exponentials. If check(cfg) fails,
  /// config_status() says so and step() only holds.
  explicit Controller(const ControllerConfig& cfg) noexcept
      : cfg_status_(check(cfg)),
        dt_(T(cfg.dt_s)),
        singular_cos_(T(cfg.singular_cos_theta)),
        planing_(cfg.planing),
        hold_tau_(cfg.hold == AllocationHold::hold_tau),
        constrained_(cfg.allocation == AllocationMode::constrained),
        command_trigger_(cfg.trigger_space != TriggerSpace::tau),
        observe_applied_(cfg.observer_input == ObserverInput::applied),
        heave_enabled_(cfg.heave.enabled),
        slew_guard_(cfg.slew_guard),
        model_(cfg.vehicle),
        law_(cfg),
        trigger_(cfg),
        observer_(cfg),
        allocator_(cfg.vehicle),
        effectiveness_(effectiveness_matrix(cfg.vehicle)),
        constrained_allocator_(effectiveness_, cfg.heave.enabled, cfg.limits.travel_rad, axes(cfg.priority),
                               cfg.redistribute),
        commands_(cfg, effectiveness_),
        servo_(cfg.limits.travel_rad, cfg.limits.slew_rad_s, cfg.limits.lag_s, cfg.dt_s),
        governor_(cfg.governor, cfg.bank_to_turn, model_.cavity().planing_onset_rad, cfg.vehicle.speed_m_s,
                  cfg.vehicle.gravity_m_s2, cfg.dt_s),
        heave_(cfg.heave, cfg.vehicle.speed_m_s, cfg.vehicle.gravity_m_s2, cfg.vehicle.cavitator_arm_m, cfg.dt_s),
        conditioner_(cfg.sensing, cfg.dt_s),
        first_hold_(cfg) {
    if constexpr (!kConstrainedFlash) {
      ph_.active = cfg.command_hold == CommandHold::predicted;
      // (a refused configuration never steps; the guard keeps the cast defined for any input)
      const double periods = cfg.dt_s > 0.0 ? std::round(cfg.hold_span_s / cfg.dt_s) : 1.0;
      ph_.span_periods = static_cast<std::uint32_t>(std::clamp(std::isfinite(periods) ? periods : 1.0, 1.0, 1e6));
      cs_.speed = T(cfg.vehicle.speed_m_s);
      cs_.mass_kg = T(cfg.vehicle.mass_kg);
      cs_.gravity_m_s2 = T(cfg.vehicle.gravity_m_s2);
      cs_.reentry_on = cfg.reentry_rad_s > 0.0;
      cs_.reentry_w = T(cfg.reentry_rad_s);
    }
    if (cfg_status_ == Status::ok && !allocator_.full_rank()) cfg_status_ = Status::invalid_config;
    if (cfg_status_ == Status::ok && constrained_ && !constrained_allocator_.full_rank())
      cfg_status_ = Status::invalid_config;
    bool lagged = false;
    for (std::size_t i = 0; i < kActuators; ++i) {
      const auto k = static_cast<Eigen::Index>(i);
      travel_(k) = T(cfg.limits.travel_rad[i]);
      slew_step_(k) = T(cfg.limits.slew_rad_s[i] * cfg.dt_s);
      // The slew guard bounds |u_c - u_hat| by what the servo moves in one lag time; an ideal (lag 0) servo in
      // a mixed set has no such bound.
      guard_(k) = cfg.limits.lag_s[i] > 0.0 ? T(cfg.limits.slew_rad_s[i] * cfg.limits.lag_s[i])
                                            : std::numeric_limits<T>::infinity();
      lagged = lagged || cfg.limits.lag_s[i] > 0.0;
      lead_(k) = cfg.lag_target_s > 0.0 && cfg.lag_target_s < cfg.limits.lag_s[i]
                     ? T(cfg.limits.lag_s[i] / cfg.lag_target_s)
                     : T(1);
    }
    ideal_servos_ = !lagged;
    // When one period's slew allowance exceeds the widest possible move (2 x travel), the rate limit can
    // never bind: the test is skipped (the paper's idealised actuators), the guarantee stands.
    rate_unbounded_ = true;
    for (Eigen::Index i = 0; i < 5; ++i) rate_unbounded_ = rate_unbounded_ && slew_step_(i) >= T(2) * travel_(i);
  }

  [[nodiscard]] Status config_status() const noexcept { return cfg_status_; }

  /// One control step at t_k. On a non-ok status the previous command is held, nothing is sent and the
  /// internal state (observer, trigger, servo model) is left unchanged. The result lives in the controller
  /// until the next step() (no copy on the fixed-rate path; copy it to keep it longer).
  /// (flatten: the law, the observer and Eigen's small kernels are inlined into the fixed-rate path; the
  /// flyable pipeline's parts stay out of line, so the paper's step pays nothing for them.)
  /// With a declared sensor noise (cfg.sensing), every finite sample first goes through the measurement
  /// conditioning (conditioning.hpp) and the law sees its estimate; with none, the sample itself.
  [[nodiscard, gnu::flatten]] const StepResult<T>& step(const Measurement<T>& sample,
                                                        const Reference<T>& ref_in) noexcept {
    using std::abs;
    // The result is built in place in held_ (one copy, the return): a refused step changes only its status,
    // event and send flags, so the previous command stays in force.
    StepResult<T>& out = held_;
    out.event = false;
    out.send = false;
    if (cfg_status_ != Status::ok) return finish(cfg_status_);
    // One test for the 17 inputs: 0 x is NaN exactly when x is infinite or NaN, and a NaN survives the sum.
    const T zero = zero_if_finite(sample.euler_rad) + zero_if_finite(sample.omega_body_rad_s) +
                   T(0) * sample.v_body_m_s + T(0) * sample.w_body_m_s + zero_if_finite(ref_in.x1d_rad) +
                   zero_if_finite(ref_in.x1d_dot_rad_s) + zero_if_finite(ref_in.x1d_ddot_rad_s2);
    if (!(zero == T(0))) return finish(Status::non_finite_measurement);
    if constexpr (!kConstrainedFlash) {
      if (conditioner_.active()) {
        if (cs_.coasting) {
          conditioner_.coast(sample);
          conditioned_ = sample;
        } else {
          condition(sample);
        }
      }
    }
    const Measurement<T>& m = conditioner_.active() ? conditioned_ : sample;
    const model::EulerTrig<T> trig = model::EulerTrig<T>::of(m.euler_rad.x(), m.euler_rad.y());
    if (!(abs(trig.cos_theta) >= singular_cos_)) return finish(Status::singular_attitude);

    const Mat3<T> h = model::euler_rate_matrix(trig);
    const Vec3<T>& x2 = m.omega_body_rad_s;
    const Vec3<T> x1_dot = h * x2;
    const Mat3<T> h_dot = model::euler_rate_matrix_derivative(trig, x1_dot.x(), x1_dot.y());
    T pitch_share = T(1);
    if (governor_.active()) pitch_share = govern(ref_in, m);
    const Reference<T>& ref = reentry_active()     ? reentered(governor_.active() ? governed_ : ref_in, m)
                              : governor_.active() ? governed_
                                                   : ref_in;
    const Vec3<T> e1 = wrap(m.euler_rad - ref.x1d_rad);
    const Vec3<T> e2 = x1_dot - ref.x1d_dot_rad_s;
    const Vec3<T> f =
        h * (plane_acceleration(m) + model_.gyroscopic_acceleration(x2)) + h_dot * x2 - ref.x1d_ddot_rad_s2;

    if (!observer_ready_) observer_.reset(e2);
    if constexpr (!kConstrainedFlash) {
      // A coast() step, and the first sample after coasting: z1 takes e2 (Observer::hold), so that neither
      // the prediction nor its error at the return is an innovation of the observer's high-gain first stage
      // (its z2 kick would be a disturbance of its own); z2 and z3 are held while coasting (the observer is
      // not stepped, below) and learn again from the first sample on.
      if (cs_.coasted || cs_.coasting) observer_.hold(e2);
      cs_.coasted = cs_.coasting;
    }
    const SlidingModeOutput<T> law = law_.compute(e1, e2, f, observer_.z2());
    if (!all_finite(law.tau)) return finish(Status::non_finite_output);
    if (m.deflection_valid != 0) {
      for (Eigen::Index i = 0; i < 5; ++i) {
        if ((m.deflection_valid >> i) & 1U) servo_.measured(i, m.deflection_rad(i));
      }
    }
    if constexpr (!kConstrainedFlash) {
      if (fa_.failed != 0) hold_failed();
    }
    // The deflection there at t_k: the servo model's, or (ideal servos) the command in force until now.
    out.u_applied_rad = ideal_servos_ ? out.u_rad : servo_.deflection_rad();

    if (command_trigger_) {
      command_step(law.tau, h, trig, m, ref, ref_in, pitch_share, out);
    } else {
      const TriggerDecision<T> d = trigger_.update(law.tau);
      const Vec3<T>& eta = trigger_.eta();
      if (d.event || hold_tau_) {
        const Vec5<T> u = constrained_ ? constrained_command(eta, trig, m, ref, ref_in, pitch_share, out)
                                       : exact_command(eta, trig, out);
        out.send = d.event || u != out.u_rad;
        if (out.send) accept(u, out);
      }
      out.event = d.event;
      out.eta = eta;
    }
    out.tau = law.tau;
    out.z2 = observer_.z2();
    out.s = law.s;
    out.e1_rad = e1;
    out.x1r_rad = ref.x1d_rad;
    if (observe_applied_) observed_input_ = applied_acceleration(h, out);
    if (!coasting()) observer_.step(e2, observe_applied_ ? observed_input_ : out.eta, f, dt_);
    observer_ready_ = true;
    if (!ideal_servos_) servo_.advance(out.u_rad);
    if constexpr (!kConstrainedFlash) {
      if (conditioner_.active()) conditioner_.predict(predicted_acceleration(m, trig));
      cs_.last_seen = m;
      cs_.seen = true;
    }
    if (since_send_ < kMaxPeriods) ++since_send_;
    if (out.event && curving()) forecast(ref_in);
    return finish(Status::ok);
  }

  /// One control step without a sample (a sensor outage, docs/model.md 5.7 "Coasting"): the state the last
  /// step saw (the conditioned measurement, or the sample) is advanced by `periods` periods (the first call of
  /// an outage: the sample's age; then 1) on the firmware's own 6-DOF model (model/rigid_body.hpp, one RK4
  /// step per period) with the deflection in force (the servo model's, or the command) and the observer's
  /// disturbance estimate held as a body acceleration (H^-1 z2), and step() runs on that prediction as on a
  /// sample: the law, the allocation, the trigger and the servo model as usual, the observer holding its
  /// estimate (not stepped; Observer::hold), the conditioning bypassed (its state set to the prediction, so
  /// the first sample after the outage is its innovation). Repeated calls integrate from the previous
  /// prediction. Before any accepted step, or in a constrained-flash build, it only holds
  /// (Status::sample_stale). The prediction's error grows with the outage (the model's error, the
  /// disturbance's change): the caller bounds how long it coasts (NodeConfig::coast_steps). Cost: four 6-DOF
  /// derivatives (sin/cos, tan, planing) per period and one step().
  [[nodiscard]] const StepResult<T>& coast(const Reference<T>& ref, std::uint32_t periods = 1) noexcept {
    if constexpr (kConstrainedFlash) {
      held_.event = false;
      held_.send = false;
      return finish(Status::sample_stale);
    } else {
      if (!cs_.seen || cfg_status_ != Status::ok) {
        held_.event = false;
        held_.send = false;
        return finish(cfg_status_ != Status::ok ? cfg_status_ : Status::sample_stale);
      }
      Measurement<T> predicted = prediction();
      for (std::uint32_t i = 1; i < periods; ++i) {
        cs_.last_seen = predicted;
        predicted = prediction();
      }
      cs_.coasting = true;
      const StepResult<T>& r = step(predicted, ref);
      cs_.coasting = false;
      return r;
    }
  }

  /// Forget the observer, trigger, servo-model and held-command state: the next step() starts like the first
  /// one (an event, the observer re-initialised from that step's e2). The configuration is kept. O(1).
  void reset() noexcept {
    observer_ready_ = false;
    conditioner_.reset();
    first_hold_.reset();
    trigger_.reset();
    commands_.reset();
    servo_.reset();
    governor_.reset();
    heave_.reset();
    if constexpr (!kConstrainedFlash) {
      cs_.seen = false;
      cs_.coasted = false;
      cs_.offsetting = false;
    }
    sent_once_ = false;  // the next command slews from neutral (held_ is zero now)
    since_send_ = 0;
    held_ = StepResult<T>{};
  }

  /// Flies without the actuators of `failed` (bit i: actuator i; docs/model.md 5.8 "Failed actuators"), which
  /// stay at `at_rad` (deflections, rad: where they were last seen): the constrained allocation serves the axes
  /// the others can still move (PrioritizedAllocation::fail()), and the servo model of a failed actuator is
  /// held at its position, so that the observer sees the acceleration it really gives. `failed` = 0 restores
  /// the nominal allocation. Returns the axes served (bit j: Axis j), or 0 without a change when the
  /// allocation is the exact one (allocation.mode = exact has no limits to fly around) or in a
  /// constrained-flash build. Cost: PrioritizedAllocation::fail(), once.
  std::uint8_t fail_actuators(std::uint8_t failed, const Vec5<T>& at_rad) noexcept {
    if constexpr (kConstrainedFlash) {
      (void)failed;
      (void)at_rad;
      return 0;
    } else {
      using std::sin;
      if (!constrained_) return 0;
      fa_.failed = static_cast<std::uint8_t>(failed & 0x1FU);
      fa_.at_rad = at_rad;
      Vec5<T> effective = at_rad;
      effective(0) = sin(at_rad(0));  // the allocation's effective input of the cavitator
      return constrained_allocator_.fail(fa_.failed, effective);
    }
  }
  /// Where the controller expects the actuators to be at the next step (rad): its servo model's deflection, or
  /// (ideal servos) the command in force.
  [[nodiscard]] const Vec5<T>& expected_deflection_rad() const noexcept {
    return ideal_servos_ ? held_.u_rad : servo_.deflection_rad();
  }
  /// Whether fail_actuators() can fly around a failure: the constrained allocation, outside a constrained-flash
  /// build.
  [[nodiscard]] bool reconfigurable() const noexcept { return !kConstrainedFlash && constrained_; }
  /// The actuators fail_actuators() took out (bit i).
  [[nodiscard]] std::uint8_t failed_actuators() const noexcept {
    if constexpr (kConstrainedFlash) {
      return 0;
    } else {
      return fa_.failed;
    }
  }

  /// The result of the last step() (the command in force, the law's internals).
  [[nodiscard]] const StepResult<T>& last() const noexcept { return held_; }
  [[nodiscard]] const Observer<T>& observer() const noexcept { return observer_; }
  [[nodiscard]] const model::VehicleModel<T>& vehicle_model() const noexcept { return model_; }
  [[nodiscard]] const Allocator<T>& allocator() const noexcept { return allocator_; }
  [[nodiscard]] const PrioritizedAllocation<T>& constrained_allocator() const noexcept {
    return constrained_allocator_;
  }
  [[nodiscard]] const Conditioner<T>& conditioner() const noexcept { return conditioner_; }
  [[nodiscard]] const CommandTrigger<T>& command_trigger() const noexcept { return commands_; }

  /// Whether the predicted hold is on (trigger.hold = predicted; never in a constrained-flash build).
  [[nodiscard]] bool predicted_hold() const noexcept { return curving(); }
  /// The predicted hold's curve of the last event (zero without the hold). O(1).
  [[nodiscard]] CommandCurve<T> curve() const noexcept {
    if constexpr (kConstrainedFlash) {
      return {};
    } else {
      return ph_.curve;
    }
  }
  /// The curve as the bus carries it (ControlNode: quantise_curve() of curve() at the frame's resolution), so
  /// that the trigger compares with what the actuators follow. Takes the slope and curvature; u0 and the span
  /// stay the controller's. O(5).
  void set_curve(const CommandCurve<T>& c) noexcept {
    if constexpr (!kConstrainedFlash) {
      ph_.curve.slope_rad_s = c.slope_rad_s;
      ph_.curve.curvature_rad_s2 = c.curvature_rad_s2;
    } else {
      (void)c;
    }
  }
  /// The per-period slew limit (slew x dt) of each actuator, rad (what a curve's rate must stay within).
  [[nodiscard]] const Vec5<T>& slew_step_rad() const noexcept { return slew_step_; }

 private:
  static std::array<Axis, 4> axes(const std::array<AllocAxis, 4>& p) noexcept {
    return {static_cast<Axis>(p[0]), static_cast<Axis>(p[1]), static_cast<Axis>(p[2]), static_cast<Axis>(p[3])};
  }

  static Vec3<T> wrap(const Vec3<T>& a) noexcept {
    // remainder(x, 2 pi) is x itself for |x| <= pi (in T: 2 pi rounds to twice pi), so the call is skipped
    // there: the same bits, without libm on the usual path.
    using std::abs;
    using std::remainder;
    const T pi = T(3.14159265358979323846), two_pi = T(6.28318530717958647692);
    const auto w = [&](T x) { return abs(x) <= pi ? x : remainder(x, two_pi); };
    return Vec3<T>(w(a.x()), w(a.y()), w(a.z()));
  }

  /// The body angular acceleration of the deflection u alone (planing is in F already).
  [[gnu::noinline]] Vec3<T> deflection_acceleration(const Vec5<T>& u) const noexcept {
    const model::BodyLoads<T> loads = model_.loads(u, T(0), T(0), T(0), T(0));
    return loads.moment_n_m.cwiseQuotient(model_.inertia_kg_m2());
  }

  /// The Euler-axis acceleration the deflection really there produces.
  Vec3<T> applied_acceleration(const Mat3<T>& h, const StepResult<T>& out) const noexcept {
    return h * deflection_acceleration(ideal_servos_ ? out.u_rad : out.u_applied_rad);
  }

  /// A failed actuator's servo model stays where it stopped (fail_actuators()). O(5).
  [[gnu::noinline]] void hold_failed() noexcept {
    if constexpr (!kConstrainedFlash) {
      for (Eigen::Index i = 0; i < 5; ++i) {
        if (((static_cast<unsigned>(fa_.failed) >> i) & 1U) != 0U) servo_.measured(i, fa_.at_rad(i));
      }
    }
  }

  /// The conditioned measurement of a finite sample (out of line: the fixed-rate path pays a call only).
  [[gnu::noinline]] void condition(const Measurement<T>& sample) noexcept { conditioned_ = conditioner_.update(sample); }

  /// The body angular acceleration over the coming period for the conditioning's rate prediction: the known
  /// dynamics at the conditioned state, the deflection in force (the servo model's, or the command), and the
  /// observer's disturbance estimate z2 taken to the body frame (H^-1 z2).
  [[gnu::noinline]] Vec3<T> predicted_acceleration(const Measurement<T>& m,
                                                   const model::EulerTrig<T>& trig) const noexcept {
    return plane_acceleration(m) + model_.gyroscopic_acceleration(m.omega_body_rad_s) +
           deflection_acceleration(ideal_servos_ ? held_.u_rad : servo_.deflection_rad()) +
           model::euler_rate_matrix_inverse(trig) * observer_.z2();
  }

  /// cs_.last_seen advanced by one period (coast()): one RK4 step of the 6-DOF model with the deflection in
  /// force and the disturbance estimate held; the Euler angles wrapped, the deflections not measured.
  [[gnu::noinline]] Measurement<T> prediction() const noexcept {
    if constexpr (kConstrainedFlash) {
      return Measurement<T>{};
    } else {
      const Measurement<T>& m = cs_.last_seen;
      model::State12<T> x = model::State12<T>::Zero();
      x.template segment<3>(model::kPhi) = m.euler_rad;
      x(model::kU) = cs_.speed;
      x(model::kV) = m.v_body_m_s;
      x(model::kW) = m.w_body_m_s;
      x.template segment<3>(model::kP) = m.omega_body_rad_s;
      const model::EulerTrig<T> trig = model::EulerTrig<T>::of(m.euler_rad.x(), m.euler_rad.y());
      const Vec3<T> mf = model::euler_rate_matrix_inverse(trig) * observer_.z2();
      const model::DeflectionLoads<T> d =
          model_.deflection_loads(ideal_servos_ ? held_.u_rad : servo_.deflection_rad());
      const auto f = [&](const model::State12<T>& s) {
        return model::rigid_body_derivative(model_, cs_.mass_kg, cs_.gravity_m_s2, false, s, d, mf);
      };
      const model::State12<T> k1 = f(x);
      const model::State12<T> k2 = f(x + (dt_ / T(2)) * k1);
      const model::State12<T> k3 = f(x + (dt_ / T(2)) * k2);
      const model::State12<T> k4 = f(x + dt_ * k3);
      const model::State12<T> next = x + (dt_ / T(6)) * (k1 + T(2) * k2 + T(2) * k3 + k4);
      Measurement<T> p;
      p.euler_rad = wrap(Vec3<T>(next.template segment<3>(model::kPhi)));
      p.omega_body_rad_s = next.template segment<3>(model::kP);
      p.v_body_m_s = next(model::kV);
      p.w_body_m_s = next(model::kW);
      return p;
    }
  }

  /// The predicted hold is on and this is not forecast()'s copy (never, in a constrained-flash build).
  [[nodiscard]] bool curving() const noexcept {
    if constexpr (kConstrainedFlash) {
      return false;
    } else {
      return ph_.active && !ph_.forecasting;
    }
  }

  /// The predicted hold's curve for the event of this step (docs/model.md 4.12): a copy of this controller
  /// flies the firmware's own 6-DOF model (coast(): the law, the allocation, the lag compensation, the limits
  /// and the servo model as usual, sending every period) for the span from the state this step saw, with
  /// the reference extrapolated at constant acceleration and the disturbance estimate along its rate (z2 +
  /// t z3); the commands it sends are fitted by the quadratic of command_curve.hpp through this step's
  /// command, its rate within the slew limit over the span. A copy step that is refused ends the fit there.
  /// Cost: one copy of the controller (on the stack) and span_periods coast() steps, on event steps only; no
  /// heap.
  [[gnu::noinline]] void forecast(const Reference<T>& ref_in) noexcept {
    if constexpr (!kConstrainedFlash) {
      Controller copy = *this;
      copy.ph_.forecasting = true;
      copy.commands_.fire_every_update();
      CurveFit<T> fit;
      fit.start(held_.u_rad, dt_);
      Reference<T> r = ref_in;
      for (std::uint32_t k = 0; k < ph_.span_periods; ++k) {
        r.x1d_rad += dt_ * r.x1d_dot_rad_s + (dt_ * dt_ / T(2)) * r.x1d_ddot_rad_s2;
        r.x1d_dot_rad_s += dt_ * r.x1d_ddot_rad_s2;
        const StepResult<T>& s = copy.coast(r, 1);
        if (s.status != Status::ok) break;
        fit.add(s.u_rad);
        // z2 is the estimate for the period just flown (the observer stepped to t_k+1 with this step); the
        // next period's is one rate further.
        copy.observer_.extrapolate(dt_);
      }
      ph_.curve = fit.finish();
      ph_.curve.span_s = T(ph_.span_periods) * dt_;  // the span the actuators use, whatever the fit reached
      // Within slew by construction: the curve's rate b + 2 c s is linear in s, so |b| and |b + 2 c span| within
      // the slew rate keep it there over the whole span (and each period's change, its mean, with it).
      const T span = ph_.curve.span_s;
      for (Eigen::Index i = 0; i < 5; ++i) {
        if (rate_unbounded_ || !(span > T(0))) break;
        const T lim = slew_step_(i) / dt_;
        T& b = ph_.curve.slope_rad_s(i);
        T& c = ph_.curve.curvature_rad_s2(i);
        b = std::clamp(b, -lim, lim);
        c = std::clamp(c, (-lim - b) / (T(2) * span), (lim - b) / (T(2) * span));
      }
    } else {
      (void)ref_in;
    }
  }

  /// A coast() step in progress (never, in a constrained-flash build).
  [[nodiscard]] bool coasting() const noexcept {
    if constexpr (kConstrainedFlash) {
      return false;
    } else {
      return cs_.coasting;
    }
  }

  [[nodiscard]] bool reentry_active() const noexcept {
    if constexpr (kConstrainedFlash) {
      return false;
    } else {
      return cs_.reentry_on;
    }
  }

  /// The law's reference after coasting (cfg.reentry_rad_s > 0): at the first sample, what it reveals the
  /// prediction got wrong (the sample's attitude and Euler rates against the prediction for this step: o, o')
  /// becomes an offset of the reference, so the law starts from the error it would have had with a right
  /// prediction; the offset then returns to 0 as a critically damped second order of natural frequency w
  /// (o'' = -2 w o' - w^2 o, forward Euler), its acceleration fed forward. Bumpless: the law never sees the
  /// prediction's error as a step (which the tail-only yaw cannot follow), only as a reference it can fly.
  /// Ends once both fall below 1e-6 rad and 1e-6 rad/s. Returns base itself while no offset is active, else
  /// the offset reference in cs_.ref; O(1).
  [[gnu::noinline]] const Reference<T>& reentered(const Reference<T>& base, const Measurement<T>& m) noexcept {
    if constexpr (!kConstrainedFlash) {
      CoastState<T>& c = cs_;
      if (c.coasted && !c.coasting) {
        // What the prediction got wrong: the sample against the prediction for this step.
        const Measurement<T> p = prediction();
        const model::EulerTrig<T> tm = model::EulerTrig<T>::of(m.euler_rad.x(), m.euler_rad.y());
        const model::EulerTrig<T> tp = model::EulerTrig<T>::of(p.euler_rad.x(), p.euler_rad.y());
        c.offset = wrap(m.euler_rad - p.euler_rad);
        c.offset_rate =
            model::euler_rate_matrix(tm) * m.omega_body_rad_s - model::euler_rate_matrix(tp) * p.omega_body_rad_s;
        c.offsetting = true;
      }
      if (!c.offsetting) return base;
      c.ref = base;
      const Vec3<T> acc = -(T(2) * c.reentry_w) * c.offset_rate - (c.reentry_w * c.reentry_w) * c.offset;
      c.ref.x1d_rad += c.offset;
      c.ref.x1d_dot_rad_s += c.offset_rate;
      c.ref.x1d_ddot_rad_s2 += acc;
      c.offset += dt_ * c.offset_rate;
      c.offset_rate += dt_ * acc;
      c.offsetting = c.offset.cwiseAbs().maxCoeff() > T(1e-6) || c.offset_rate.cwiseAbs().maxCoeff() > T(1e-6);
      return c.ref;
    } else {
      (void)m;
      return base;
    }
  }

  /// The governed reference into governed_, the governors' slopes to the trigger (CommandTrigger::governed()); returns
  /// the pitch share (flight_path.hpp).
  [[gnu::noinline]] T govern(const Reference<T>& ref_in, const Measurement<T>& m) noexcept {
    const typename FlightPathGovernor<T>::Output g = governor_.apply(ref_in, m.euler_rad, m.v_body_m_s, m.w_body_m_s);
    governed_ = g.reference;
    commands_.governed(g.pitch_share, g.yaw_share);
    return g.pitch_share;
  }

  /// The paper's u = B^+ H^-1 eta, within the limits.
  Vec5<T> exact_command(const Vec3<T>& eta, const model::EulerTrig<T>& trig, StepResult<T>& out) const noexcept {
    out.u_demand_rad = allocator_.allocate(eta, trig);
    return limited(out.u_demand_rad, false);
  }

  /// The flyable pipeline's command for a demand: constrained allocation, lag compensation, the limits.
  [[gnu::noinline]] Vec5<T> constrained_command(const Vec3<T>& tau, const model::EulerTrig<T>& trig,
                                                const Measurement<T>& m, const Reference<T>& ref,
                                                const Reference<T>& ref_in, T pitch_share,
                                                StepResult<T>& out) noexcept {
    return limited(lag_compensated(demand(tau, trig, m, ref, ref_in, pitch_share, out)), true);
  }

  /// trigger.space effect or actuator: allocate every step, the trigger decides on the command itself.
  [[gnu::noinline]] void command_step(const Vec3<T>& tau, const Mat3<T>& h, const model::EulerTrig<T>& trig,
                                      const Measurement<T>& m, const Reference<T>& ref, const Reference<T>& ref_in,
                                      T pitch_share, StepResult<T>& out) noexcept {
    if (first_hold_.active() && sent_once_) {
      // The command in force now, as the actuators extrapolate the last one sent along its slope.
      first_hold_.in_force(T(since_send_) * dt_, travel_, out.u_rad);
      commands_.hold(out.u_rad);
    }
    // Limited from the command in force at the last step (under the predicted hold: where its curve was).
    const Vec5<T> u_c = constrained_command(tau, trig, m, ref, ref_in, pitch_share, out);
    if constexpr (!kConstrainedFlash) {
      if (curving() && sent_once_) {
        // The command in force now, as the actuators follow the curve of the last event.
        ph_.curve.at(T(since_send_) * dt_, travel_, out.u_rad);
        commands_.hold(out.u_rad);
      }
    }
    if (first_hold_.active()) first_hold_.observe(u_c, dt_);
    out.event = commands_.update(u_c, h);
    if (out.event) accept(commands_.sent(), out);  // u_c, or (residual_fraction) u_c where it was needed
    if (first_hold_.active() && out.event) first_hold_.sent(out.u_rad, slew_step_, dt_);
    out.eta = tau;
  }

  /// The constrained allocation of the Euler-axis demand (and the heave law's), as deflections in rad.
  Vec5<T> demand(const Vec3<T>& tau, const model::EulerTrig<T>& trig, const Measurement<T>& m, const Reference<T>& ref,
                 const Reference<T>& ref_in, T pitch_share, StepResult<T>& out) noexcept {
    using std::asin;
    Vec4<T> v;
    v.template head<3>() = model::euler_rate_matrix_inverse(trig) * tau;
    v(3) = heave_enabled_ ? heave_.demand(trig, m.omega_body_rad_s, m.v_body_m_s, m.w_body_m_s,
                                          pitch_share * ref_in.x1d_dot_rad_s.y(), ref.x1d_dot_rad_s.z())
                          : T(0);
    const Allocation<T> a = constrained_allocator_.allocate(v);
    Vec5<T> u = a.u;
    u(0) = asin(u(0));  // the cavitator's force is C1 sin(delta_c); |u(0)| <= sin(travel) < 1
    out.u_demand_rad = u;
    out.achieved = a.achieved;
    out.saturated = a.saturated;
    out.heave_m_s2 = v(3);
    return u;
  }

  /// u_c = u_hat + K (u_d - u_hat), with |u_c - u_hat| <= slew x lag when the slew guard is on.
  Vec5<T> lag_compensated(const Vec5<T>& u_d) const noexcept {
    if (ideal_servos_) return u_d;
    const Vec5<T>& u_hat = servo_.deflection_rad();
    Vec5<T> u_c;
    for (Eigen::Index i = 0; i < 5; ++i) {
      u_c(i) = u_hat(i) + lead_(i) * (u_d(i) - u_hat(i));
      if (slew_guard_) u_c(i) = std::clamp(u_c(i), u_hat(i) - guard_(i), u_hat(i) + guard_(i));
    }
    return u_c;
  }

  /// The limits every command obeys: its change since the last send within slew x dt per period elapsed,
  /// then travel. The first command after start-up or reset() moves from neutral (held_ is zero then) by one
  /// period's slew at most: the actuators start at neutral and return there when the firmware falls silent
  /// (their timeout), so neutral is where they are when the firmware (re)starts commanding.
  Vec5<T> limited(const Vec5<T>& u, bool rate) const noexcept {
    Vec5<T> out;
    // Under the predicted hold the actuators are where the curve took them (held_.u_rad): one period's slew
    // from there.
    const T periods = sent_once_ && !curving() ? T(since_send_) : T(1);
    for (Eigen::Index i = 0; i < 5; ++i) {
      T x = u(i);
      if (!rate_unbounded_) {
        const T lim = slew_step_(i) * periods;
        if (rate || x - held_.u_rad(i) > lim || held_.u_rad(i) - x > lim) {
          x = std::clamp(x, held_.u_rad(i) - lim, held_.u_rad(i) + lim);
        }
      }
      out(i) = std::clamp(x, -travel_(i), travel_(i));
    }
    return out;
  }

  void accept(const Vec5<T>& u, StepResult<T>& out) noexcept {
    out.u_rad = u;
    out.send = true;
    sent_once_ = true;
    since_send_ = 0;
  }

  [[nodiscard]] Vec3<T> plane_acceleration(const Measurement<T>& m) const noexcept {
    const T q = m.omega_body_rad_s.y(), r = m.omega_body_rad_s.z();
    switch (planing_) {
      case PlaningEstimate::measured:
        return model_.planing_acceleration(model_.planing(m.v_body_m_s, m.w_body_m_s, q, r));
      case PlaningEstimate::rates_only:
        return model_.planing_acceleration(model_.planing(T(0), T(0), q, r));
      case PlaningEstimate::off:
        break;
    }
    return Vec3<T>::Zero();
  }

  const StepResult<T>& finish(Status s) noexcept {
    held_.status = s;
    return held_;
  }

  Status cfg_status_;
  T dt_, singular_cos_;
  PlaningEstimate planing_;
  bool hold_tau_, constrained_, command_trigger_, observe_applied_, heave_enabled_, slew_guard_;
  bool ideal_servos_ = true;
  bool rate_unbounded_ = false;
  model::VehicleModel<T> model_;
  SlidingModeLaw<T> law_;
  EventTrigger<T> trigger_;
  Observer<T> observer_;
  Allocator<T> allocator_;
  Eigen::Matrix<double, 4, 5> effectiveness_;
  PrioritizedAllocation<T> constrained_allocator_;
  CommandTrigger<T> commands_;
  ServoModel<T> servo_;
  FlightPathGovernor<T> governor_;
  HeaveLaw<T> heave_;
  Conditioner<T> conditioner_;
  Measurement<T> conditioned_{};
  Hold<T> first_hold_;
  Vec5<T> travel_, slew_step_, guard_, lead_;
  bool observer_ready_ = false;
  bool sent_once_ = false;
  static constexpr std::uint32_t kMaxPeriods = 1U << 24;  ///< Exactly representable in float; slew x this is huge.
  std::uint32_t since_send_ = 0;
  Reference<T> governed_{};
  Vec3<T> observed_input_ = Vec3<T>::Zero();
  StepResult<T> held_{};
  [[no_unique_address]] std::conditional_t<kConstrainedFlash, NoCoastState, CoastState<T>> cs_{};
  [[no_unique_address]] std::conditional_t<kConstrainedFlash, NoFailedActuators, FailedActuators<T>> fa_{};
  [[no_unique_address]] std::conditional_t<kConstrainedFlash, NoPredictedHold, PredictedHold<T>> ph_{};
};

}  // namespace svfc::core
