// SPDX-License-Identifier: BSD-3-Clause
// Actuator models between a commanded and an applied deflection, for the cavitator and four fins.
// `ideal` is the paper's (applied at once, no limits); `servo` adds travel and slew-rate limits and a
// first-order lag, per actuator.
#pragma once

#include <array>
#include <cstdint>

#include "svsim/plant/plant.hpp"

namespace svsim {

enum class ActuatorModel { ideal, servo };

struct ServoParams {
  double travel_rad;  ///< |deflection| limit.
  double slew_rad_s;  ///< |rate| limit.
  double lag_s;       ///< First-order time constant.
};

struct ActuatorConfig {
  ActuatorModel model = ActuatorModel::ideal;
  /// Defaults typical of small high-speed underwater servos: the cavitator +-20 deg, the fins +-25 deg,
  /// 0.1 s per 60 deg (10.5 rad/s), 20 ms lag.
  ServoParams cavitator{0.349, 10.5, 0.02};
  ServoParams fin{0.436, 10.5, 0.02};
  /// Where every actuator goes when the command times out (host-in-the-loop).
  Vec5 neutral_rad = Vec5::Zero();
  /// Each actuator node's position report (ACT_FB) period; 0: the nodes report nothing (the default).
  double feedback_ms = 0.0;
};

/// The five actuators' state. Not thread-safe; O(1) per call.
class ActuatorBank {
 public:
  explicit ActuatorBank(const ActuatorConfig& cfg);

  void command(const Vec5& cmd_rad) { command_ = cmd_rad; }
  /// Advance the servo states by h (exact first-order response towards the clamped command, then the slew
  /// limit). Ideal actuators follow the command at once.
  void advance(double h_s);
  /// Actuator i stops moving where it is (a dead actuator node), for the rest of the run.
  void freeze(Eigen::Index i) { frozen_[static_cast<std::size_t>(i)] = true; }
  /// Actuator i's surface jumps to neutral and stays there (a surface stuck at neutral), for the rest of the run.
  void freeze_at_neutral(Eigen::Index i) {
    if (!frozen_[static_cast<std::size_t>(i)]) position_(i) = 0.0;
    frozen_[static_cast<std::size_t>(i)] = true;
  }
  [[nodiscard]] const Vec5& position_rad() const { return position_; }
  [[nodiscard]] const Vec5& command_rad() const { return command_; }
  /// Bit i: actuator i is at its travel limit (servo model; an ideal actuator has none).
  [[nodiscard]] std::uint8_t at_travel() const;
  /// Bit i: actuator i's motion was cut by its slew limit in some sub-step since clear_slew_flags().
  [[nodiscard]] std::uint8_t slew_limited() const { return slew_limited_; }
  void clear_slew_flags() { slew_limited_ = 0; }
  [[nodiscard]] double travel_rad(Eigen::Index i) const {
    return cfg_.model == ActuatorModel::servo ? servo(i).travel_rad : 0.0;
  }

 private:
  [[nodiscard]] const ServoParams& servo(Eigen::Index i) const { return i == 0 ? cfg_.cavitator : cfg_.fin; }
  ActuatorConfig cfg_;
  Vec5 command_ = Vec5::Zero();
  Vec5 position_ = Vec5::Zero();
  std::array<bool, 5> frozen_{};
  std::uint8_t slew_limited_ = 0;
};

}  // namespace svsim
