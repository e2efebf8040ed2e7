// SPDX-License-Identifier: BSD-3-Clause
// The simulator's emulated bus nodes: the sensor node (an AHRS/INS publishing attitude, rates and body
// velocity at the control rate) and the five actuator nodes (each applies its last valid command and goes
// to neutral when no valid command or keepalive arrives within the timeout).
#pragma once

#include <array>
#include <cstdint>

#include "svfc/core/controller.hpp"
#include "svfc/hal/can/protocol.hpp"
#include "svsim/plant/actuators.hpp"
#include "svsim/plant/plant.hpp"

namespace svsim {

/// The three sensor messages of one sample (angles wrapped to (-pi, pi], as an AHRS reports them).
struct SensorSample {
  svfc::hal::can::SensorAttitude attitude;
  svfc::hal::can::SensorRates rates;
  svfc::hal::can::SensorPsiVelocity velocity;  ///< psi travels with v and w (protocol.hpp)
};

[[nodiscard]] SensorSample sample_of(const State& x, std::uint16_t seq);

/// The sensor classes of `sensor.preset` (docs/sensing.md cites the datasheet class of each).
enum class SensorPreset : std::uint8_t { ideal, tactical, mems };

/// The emulated sensor suite in the terms of the IMU noise model (IEEE Std 952 / the calibration tools'
/// names), sampled at sample_period_s:
///   gyro      white rate noise of density N (rad/s/sqrt(Hz): sigma per sample N / sqrt(dt)), a bias random
///             walk of density K (rad/s^2/sqrt(Hz) = rad/s/sqrt(s): b += K sqrt(dt) n per sample) from a turn-on
///             bias drawn once (1 sigma per axis);
///   attitude  an aided INS's error: a first-order Gauss-Markov process of standard deviation sigma and
///             correlation time tau (x = phi x + sigma sqrt(1 - phi^2) n, phi = exp(-dt / tau), started in
///             its stationary distribution), plus white noise;
///   velocity  a DVL: white noise and a turn-on bias drawn once (1 sigma, v and w);
///   output    quantisation to each channel's LSB (0: none), a latency of whole and fractional samples
///             (the truth interpolated linearly between the two samples around t - latency) and a jitter
///             of the sampling instant, uniform in +-jitter_s (the latency of each sample clamped to
///             [0, 62] periods).
/// The `model` fields hold NaN where the preset's value is used (preset_model() fills them). On top of the
/// model, the plain white-noise and bias keys of every channel (noise_*, bias_*): errors the firmware is not
/// told of (see declared_noise()).
struct SensorModel {
  std::array<double, 3> gyro_noise_density_rad_s_rthz{}, gyro_bias_random_walk_rad_s2_rthz{},
      gyro_turn_on_bias_rad_s{};
  std::array<double, 3> ins_attitude_gm_sigma_rad{}, ins_attitude_white_rad{};
  double ins_attitude_gm_tau_s = 0.0;
  std::array<double, 2> dvl_noise_m_s{}, dvl_turn_on_bias_m_s{};
  double lsb_attitude_rad = 0.0, lsb_rate_rad_s = 0.0, lsb_velocity_m_s = 0.0;
  double latency_s = 0.0, jitter_s = 0.0;
};

/// The numbers of a preset (all zero for ideal).
[[nodiscard]] SensorModel preset_model(SensorPreset p);

struct SensorConfig {
  SensorPreset preset = SensorPreset::ideal;
  /// The field-model values that override the preset's, NaN where the preset's value holds.
  SensorModel overrides = unset_model();
  std::array<double, 3> noise_attitude_rad{}, bias_attitude_rad{};
  std::array<double, 3> noise_rate_rad_s{}, bias_rate_rad_s{};
  std::array<double, 2> noise_velocity_m_s{}, bias_velocity_m_s{};
  std::uint64_t seed = 1;
  double sample_period_s = 1e-3;  ///< The sample period (the control period; set by finalize).
  /// The model in force: the preset's values where no override is set.
  [[nodiscard]] SensorModel model() const;
  [[nodiscard]] bool noisy() const;
  [[nodiscard]] static SensorModel unset_model();
};

/// What the firmware is told of this sensor (its sensing.* declaration): 1 sigma per sample of the white
/// part of each channel of the model (gyro N / sqrt(dt), the INS's white attitude noise, the DVL's noise,
/// each with its quantisation's LSB / sqrt(12) added in quadrature). The plain noise_* keys are not declared.
struct DeclaredNoise {
  std::array<double, 3> attitude_rad{}, rate_rad_s{};
  double velocity_m_s = 0.0;
};
[[nodiscard]] DeclaredNoise declared_noise(const SensorConfig& c);

/// The sensor's errors applied to the true samples, one call per sample period. Seeded SplitMix64 stream
/// (explicit Box-Muller, the same draws on every platform): a run is reproducible from its seed.
class SensorNoise {
 public:
  explicit SensorNoise(const SensorConfig& c);
  /// The sample the sensor reports now, from the true sample of this period (latency, jitter, errors,
  /// quantisation); nothing changes when the config is all zero.
  void apply(SensorSample& s);

 private:
  double gauss();
  double uniform();
  SensorConfig c_;
  SensorModel m_;
  bool noisy_;
  std::uint64_t state_;
  bool have_spare_ = false;
  double spare_ = 0.0;
  bool started_ = false;
  std::array<double, 3> gyro_bias_{}, gm_{};
  std::array<double, 2> dvl_bias_{};
  static constexpr std::size_t kHistory = 64;
  std::array<SensorSample, kHistory> history_{};
  std::size_t filled_ = 0, head_ = 0;
};

/// What the firmware sees of a sample after the codec (encode then decode): the quantised measurement.
template <typename T> [[nodiscard]] svfc::core::Measurement<T> measurement_of(const SensorSample& s) {
  svfc::core::Measurement<T> m;
  m.euler_rad = svfc::core::Vec3<T>(T(s.attitude.phi_rad), T(s.attitude.theta_rad), T(s.velocity.psi_rad));
  m.omega_body_rad_s = svfc::core::Vec3<T>(T(s.rates.p_rad_s), T(s.rates.q_rad_s), T(s.rates.r_rad_s));
  m.v_body_m_s = T(s.velocity.v_m_s);
  m.w_body_m_s = T(s.velocity.w_m_s);
  return m;
}

class SensorNode {
 public:
  SensorNode() = default;
  explicit SensorNode(const SensorConfig& c) : noise_(c), noisy_(c.noisy()) {}
  /// The frames of the sample of state x; all three carry the same alive counter.
  [[nodiscard]] std::array<svfc::hal::CanFrame, 3> frames(const State& x);
  /// The sample of state x as one SENS_SAMPLE_FD frame (CAN FD, BRS): the same values as frames() would
  /// carry, the same counter and sequence progression. A node sends one format for its whole life.
  [[nodiscard]] svfc::hal::CanFrame fd_frame(const State& x);
  /// The sample of state x in the bus's format: fd_frame() in out[0] on a CAN FD bus, else frames(). Returns
  /// the number of frames written (1 or 3).
  std::size_t sample_frames(const State& x, bool can_fd, std::array<svfc::hal::CanFrame, 3>& out);
  /// The decoded form of the last frames(): bit-identical to what a receiver decodes.
  [[nodiscard]] const SensorSample& last_decoded() const { return decoded_; }
  [[nodiscard]] std::uint16_t seq() const { return seq_; }
  /// A frame received from the bus: true (and counted as spoofed) when it is on one of the node's own IDs
  /// (SENS_ATTITUDE..SENS_AUTH), which only another transmitter can have sent. O(1).
  bool judge(const svfc::hal::CanFrame& f);
  [[nodiscard]] const svfc::RejectCounts& rejects() const { return rejects_; }

 private:
  svfc::RejectCounts rejects_{};
  std::uint8_t counter_ = 0;
  std::uint16_t seq_ = 0;
  SensorSample decoded_{};
  SensorNoise noise_{SensorConfig{}};
  bool noisy_ = false;
};

/// Round-trip a command through the actuator frame codec (what an actuator node applies).
[[nodiscard]] Vec5 quantized_command(const Vec5& u_rad);
/// Round-trip deflections through the position-report codec (what the firmware receives of them).
[[nodiscard]] Vec5 quantized_feedback(const Vec5& position_rad);

struct ActuatorNodeConfig {
  double timeout_s = 0.15;  ///< No valid command or keepalive for this long: go to neutral.
  /// When > 0, the runners set timeout_s to this many of the firmware's keepalive periods (for_firmware()):
  /// a node tolerates the loss of timeout_keepalives - 1 keepalives in a row. 0: timeout_s as given.
  double timeout_keepalives = 3.0;
  /// Per actuator (0 cavitator, 1-4 fins): commands beyond this are out of range and rejected. The runners
  /// set it to the configured travel (with_travel_limits), so a frame that would move a surface past its
  /// travel is refused, whoever sent it.
  std::array<double, 5> accept_limit_rad{32.0, 32.0, 32.0, 32.0, 32.0};
  /// The predicted hold's curves (ACT_CRV): the firmware's control period and the curve's span (the
  /// firmware's trigger.hold_span_s in whole periods), set by the runners (with_curves()). A curve is followed
  /// as u0 + b s + c s^2, s = min((age + periods since it arrived) x period, span), within accept_limit_rad.
  double curve_period_s = 1e-3;
  double curve_span_s = 0.0;
};

/// `c` with each accept limit lowered to that actuator's travel (limits.travel_rad, the travel the firmware
/// commands within) plus half a command LSB (a command clamped to the travel is quantised to the nearest
/// 1e-5 rad, so it may lie up to half an LSB beyond it). A genuine command is never refused by this.
[[nodiscard]] ActuatorNodeConfig with_travel_limits(ActuatorNodeConfig c, const std::array<double, 5>& travel_rad);

/// `c` with the curve timing of a firmware with control period dt_s and predicted-hold span hold_span_s (rounded
/// to whole periods, at least one, as the firmware's controller does).
[[nodiscard]] ActuatorNodeConfig with_curves(ActuatorNodeConfig c, double dt_s, double hold_span_s);

/// `c` as the runners use it with a firmware whose keepalive period is keepalive_ms and whose travel is
/// travel_rad: the timeout from timeout_keepalives (when > 0), then with_travel_limits().
[[nodiscard]] ActuatorNodeConfig for_firmware(ActuatorNodeConfig c, double keepalive_ms,
                                              const std::array<double, 5>& travel_rad);

/// The control steps between two position reports of each actuator node (actuator.feedback_ms rounded to
/// whole periods, at least 1); 0 when feedback_ms is 0 (no reports).
[[nodiscard]] long feedback_period_steps(double feedback_ms, double dt_s);

struct ActuatorNodeCounters {
  std::uint64_t accepted = 0, keepalives = 0, timeouts = 0;
  svfc::RejectCounts rejects{};
};

class ActuatorNodes {
 public:
  ActuatorNodes(const ActuatorNodeConfig& cfg, const Vec5& neutral_rad);
  enum class Outcome { not_for_us, accepted, keepalive, rejected };
  /// Validate one frame (ID, length, CRC, counter, range); a rejected frame changes nothing. A frame on the
  /// nodes' own position-report IDs (ACT_FB_*) is rejected as spoofed: no socket receives its own frames.
  Outcome handle(const svfc::hal::CanFrame& f, double t_s);
  /// Apply the timeout at time t, and move each actuator that follows a curve to the curve's value at t.
  void tick(double t_s);
  /// The position reports (ACT_FB) due at step k, every `period_steps` (0: none): each actuator's measured
  /// deflection and its at-travel flag, and whether it went to neutral on its timeout. Returns how many
  /// frames were written to `out` (at most 5); a node in `silent` (bit i: dead) reports nothing.
  std::size_t feedback(long k, long period_steps, const Vec5& position_rad, std::uint8_t at_travel,
                       std::array<svfc::hal::CanFrame, 5>& out, std::uint8_t silent = 0);
  [[nodiscard]] const Vec5& command_rad() const { return command_; }
  [[nodiscard]] const ActuatorNodeCounters& counters() const { return counters_; }
  [[nodiscard]] bool any_neutral() const;

 private:
  /// The checks every command frame passes after its decode (status s): within the accept limit, the +1 alive
  /// counter; a valid one is counted and keeps the node live. O(1).
  Outcome admit(svfc::Status s, std::uint8_t index, double deflection_rad, std::uint8_t ctr, bool keepalive,
                double t_s);
  [[nodiscard]] double curve_at(std::size_t i, double t_s) const;
  ActuatorNodeConfig cfg_;
  Vec5 neutral_;
  Vec5 command_;
  std::array<svfc::hal::can::SequenceCheck, 5> seq_{};
  std::array<double, 5> last_valid_t_{};
  std::array<bool, 5> live_{};
  std::array<std::uint8_t, 5> fb_ctr_{};
  /// Each actuator's curve (ACT_CRV): start, slope, curvature and the time it began; none after an ACT_CMD.
  struct Curve {
    bool on = false;
    double u0 = 0.0, b = 0.0, c = 0.0, t0_s = 0.0;
  };
  std::array<Curve, 5> curve_{};
  ActuatorNodeCounters counters_{};
};

}  // namespace svsim
