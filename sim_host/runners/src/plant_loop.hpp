// SPDX-License-Identifier: BSD-3-Clause
// What the in-process and the host-in-the-loop runners share: the plant and its actuators advanced one
// control step at a time with the held command, and the plant's side of a step record.
#pragma once

#include <cmath>

#include "svsim/config/sim_config.hpp"
#include "svsim/nodes/nodes.hpp"
#include "svsim/output/step_record.hpp"
#include "svsim/runners/closed_loop.hpp"
#include "svsim/scenarios/scenario.hpp"

namespace svsim {

class PlantLoop {
 public:
  PlantLoop(const SimConfig& cfg, const Scenario& sc, double duration_s)
      : plant_(cfg.plant),
        actuators_(cfg.actuators),
        dt_(cfg.firmware.controller.dt_s),
        h_(cfg.plant.substep_s),
        substeps_(std::llround(dt_ / h_)),
        steps_(std::llround(duration_s / dt_)),
        x_(initial_state(cfg.plant, sc.initial_euler_rad)),
        feedback_steps_(feedback_period_steps(cfg.actuators.feedback_ms, dt_)) {}

  /// Apply the command in force and integrate one control step from t (RK4 sub-steps, actuator model).
  void advance(double t_s, const Vec5& u_cmd_rad) {
    actuators_.command(u_cmd_rad);
    actuators_.clear_slew_flags();
    for (long j = 0; j < substeps_; ++j) {
      actuators_.advance(h_);
      plant_.rk4_step(t_s + static_cast<double>(j) * h_, x_, actuators_.position_rad(), h_);
    }
  }

  /// Actuator i stops where it is (fault injection: a dead actuator node).
  void freeze_actuator(int i) { actuators_.freeze(i); }
  void freeze_actuator_at_neutral(int i) { actuators_.freeze_at_neutral(i); }

  /// The plant's fields of the record of step t: attitude, rates, the reference, the true H Mf and the
  /// actuators' deflections at t with their limit flags (slew: over the period that ended at t).
  [[nodiscard]] StepRecord record(double t_s, const Vec3& reference_rad) const {
    StepRecord r;
    r.t_s = t_s;
    r.euler_rad = x_.segment<3>(kPhi);
    r.reference_rad = reference_rad;
    r.omega_body_rad_s = x_.segment<3>(kP);
    r.hmf = true_hmf(plant_, t_s, x_);
    r.u_applied_rad = actuators_.position_rad();
    r.at_travel = actuators_.at_travel();
    r.slew_limited = actuators_.slew_limited();
    return r;
  }

  /// The simulated actuators' travel (0 for ideal actuators).
  [[nodiscard]] Vec5 travel_rad() const {
    Vec5 t;
    for (Eigen::Index i = 0; i < 5; ++i) t(i) = actuators_.travel_rad(i);
    return t;
  }

  /// The actuators' deflections now and their at-travel flags (what a position report measures).
  [[nodiscard]] const Vec5& position_rad() const { return actuators_.position_rad(); }
  [[nodiscard]] std::uint8_t at_travel() const { return actuators_.at_travel(); }
  /// Control steps between two position reports (actuator.feedback_ms), 0: none.
  [[nodiscard]] long feedback_steps() const { return feedback_steps_; }

  [[nodiscard]] const State& state() const { return x_; }
  [[nodiscard]] double dt() const { return dt_; }
  [[nodiscard]] long steps() const { return steps_; }
  [[nodiscard]] const Plant& plant() const { return plant_; }

 private:
  Plant plant_;
  ActuatorBank actuators_;
  double dt_, h_;
  long substeps_, steps_;
  State x_;
  long feedback_steps_;
};

}  // namespace svsim
