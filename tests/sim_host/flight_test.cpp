// SPDX-License-Identifier: BSD-3-Clause
// Flight with real actuators (docs/flight.md): the firmware's commands stay inside the actuators' travel and
// slew on every step of every scenario, the observer sees the control that was really applied (no windup),
// and the paper's profile is exactly the defaults.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "svsim/runners/closed_loop.hpp"

namespace svsim {
namespace {

using Settings = std::vector<std::pair<std::string, std::string>>;

SimConfig flyable(const Scenario& sc, const Settings& sets = {}) {
  SimConfig c{};
  apply_scenario(c, sc);
  apply_profile(c, "flyable");
  apply_setting(c, "actuator.model", "servo");
  for (const auto& [k, v] : sets) apply_setting(c, k, v);
  finalize(c);
  return c;
}

TEST(Profiles, PaperIsExactlyTheDefaults) {
  // profiles/paper.toml writes the defaults out; selecting it must change no key at all.
  SimConfig defaults{}, paper{};
  apply_profile(paper, "paper");
  for (const ConfigKey& k : list_keys()) {
    EXPECT_EQ(get_setting(paper, k.key), get_setting(defaults, k.key)) << k.key;
  }
}

TEST(Profiles, TheFlyableFirmwareKnowsTheServoItCommands) {
  // The flyable profile's limits.* and servo_model.* are the simulator's servo model (actuator.*): the
  // firmware commands within the travel and slew the plant has, and models its lag.
  SimConfig c{};
  apply_profile(c, "flyable");
  const std::string cav = get_setting(c, "actuator.cavitator.travel_rad"),
                    fin = get_setting(c, "actuator.fin.travel_rad");
  EXPECT_EQ(get_setting(c, "limits.travel_rad"), cav + "," + fin + "," + fin + "," + fin + "," + fin);
  const std::string slew = get_setting(c, "actuator.fin.slew_rad_s");
  EXPECT_EQ(get_setting(c, "actuator.cavitator.slew_rad_s"), slew);
  EXPECT_EQ(get_setting(c, "limits.slew_rad_s"), slew + "," + slew + "," + slew + "," + slew + "," + slew);
  const std::string lag = get_setting(c, "actuator.fin.lag_s");
  EXPECT_EQ(get_setting(c, "servo_model.lag_s"), lag + "," + lag + "," + lag + "," + lag + "," + lag);
}

/// Every step: |u| <= travel for the command the firmware puts in force and for the simulated servo's
/// deflection; every send (an event): |u - u_last_sent| <= slew x dt x (periods since the last send), the
/// first send counted from neutral (where the actuators start) one period earlier. Between sends the command
/// is held, so the command's rate over any interval stays within the slew limit. Under a hold that moves the
/// command between sends (the predicted hold's curve), every step instead: |u_k - u_k-1| <= slew x dt. The 1e-9
/// relative slack is the rounding of the clamp itself (the bound is computed in double and the command clamped
/// exactly to it).
void expect_inside_limits(const SimConfig& cfg, const Scenario& sc, const ClosedLoopOptions& opt,
                          bool may_diverge = false) {
  const bool moving = cfg.firmware.controller.command_hold != svfc::core::CommandHold::zero;
  const Vec5 travel = Eigen::Map<const Vec5>(cfg.firmware.controller.limits.travel_rad.data());
  const Vec5 slew = Eigen::Map<const Vec5>(cfg.firmware.controller.limits.slew_rad_s.data());
  const double dt = cfg.firmware.controller.dt_s;
  Vec5 sent = Vec5::Zero(), held = Vec5::Zero();  // the actuators start at neutral
  long steps = 0, last_send = -1, over_travel = 0, over_slew = 0, held_changed = 0;
  double peak_ratio = 0.0;
  const auto check = [&](const StepRecord& r) {
    for (int i = 0; i < 5; ++i) {
      if (std::abs(r.u_cmd_rad(i)) > travel(i) * (1 + 1e-9)) ++over_travel;
      if (std::abs(r.u_applied_rad(i)) > travel(i) * (1 + 1e-9)) ++over_travel;
      peak_ratio = std::max(peak_ratio, std::abs(r.u_cmd_rad(i)) / travel(i));
      const double periods = moving ? 1.0 : static_cast<double>(steps - last_send);
      const double from = moving ? held(i) : sent(i);
      if ((r.event || moving) && std::abs(r.u_cmd_rad(i) - from) > slew(i) * dt * periods * (1 + 1e-9)) {
        if (over_slew == 0) {
          ADD_FAILURE() << "first slew violation at t = " << r.t_s << " s, actuator " << i << ": " << from << " -> "
                        << r.u_cmd_rad(i) << " after " << periods << " periods (bound " << slew(i) * dt * periods
                        << " rad)";
        }
        ++over_slew;
      }
    }
    if (!moving && !r.event && r.u_cmd_rad != held) ++held_changed;  // between sends the command is held
    if (r.event) {
      sent = r.u_cmd_rad;
      last_send = steps;
    }
    held = r.u_cmd_rad;
    ++steps;
  };
  try {
    (void)run_closed_loop(cfg, sc, opt, check);
  } catch (const DivergenceError&) {
    if (!may_diverge) throw;
  }
  EXPECT_GT(steps, 100);
  EXPECT_EQ(over_travel, 0) << sc.name;
  EXPECT_EQ(over_slew, 0) << sc.name;
  EXPECT_EQ(held_changed, 0) << sc.name;
  EXPECT_GT(peak_ratio, 0.0);
}

class FlyableScenario : public ::testing::TestWithParam<const char*> {};

TEST_P(FlyableScenario, EveryCommandInsideTravelAndSlewAndNoDivergence) {
  const Scenario& sc = find_scenario(GetParam());
  expect_inside_limits(flyable(sc), sc, ClosedLoopOptions{});  // a DivergenceError fails the test
}

INSTANTIATE_TEST_SUITE_P(AllScenarios, FlyableScenario,
                         ::testing::Values("paper-4.1", "paper-4.2-case1", "paper-4.2-case2", "pitch-sine",
                                           "pitch-sine-dist", "roll-step", "roll-step-dist"),
                         [](const ::testing::TestParamInfo<const char*>& p) {
                           std::string n = p.param;
                           for (char& ch : n) ch = std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
                           return n;
                         });

TEST_P(FlyableScenario, UnderTheMemsSensorTheTriggerSavesTheBusAndKeepsItsMinimumInterval) {
  // docs/sensing.md: the industrial MEMS suite, declared to the firmware (conditioning and the noise-floor rule
  // of the profile), with a 10 ms minimum inter-event time. Measured there (Tables G and H): 4.7-5.4 % of the
  // steps are events and roll/pitch RMS 0.003-0.023 deg; uninformed (sensor.declare off, no minimum interval),
  // 37-85 %.
  const Scenario& sc = find_scenario(GetParam());
  const Settings mems{{"sensor.preset", "mems"}, {"trigger.min_interval_s", "0.01"}};
  const SimConfig cfg = flyable(sc, mems);
  expect_inside_limits(cfg, sc, ClosedLoopOptions{});
  long k = 0, last = -1, min_gap = 1 << 30;
  const RunSummary s = run_closed_loop(cfg, sc, {}, [&](const StepRecord& r) {
    if (r.event) {
      if (last >= 0) min_gap = std::min(min_gap, k - last);
      last = k;
    }
    ++k;
  });
  EXPECT_EQ(min_gap, 10) << "the minimum inter-event time is 10 periods, and the trigger uses it";
  EXPECT_LT(s.trigger_ratio, 0.08);  // the 10 ms minimum alone allows 10 %
  EXPECT_LT(s.rms_error_flyable_after_1s.head<2>().maxCoeff(), 0.03 * M_PI / 180.0);
  const Settings uninformed{{"sensor.preset", "mems"}, {"sensor.declare", "off"}};
  const RunSummary u = run_closed_loop(flyable(sc, uninformed), sc, {});
  EXPECT_GT(u.trigger_ratio, 0.3);
}

TEST_P(FlyableScenario, UnderThePredictedHoldTheActuatorsFollowTheForecastAndTheTriggerFiresLess) {
  // docs/sensing.md Table H: the actuators follow the curve the firmware's own closed loop predicts between
  // events (in-process, svsim run without --codec). Measured under mems with the 10 ms minimum: 1.8-2.9 % of
  // the steps against 4.7-5.2 % under the zero-order hold, per scenario 0.38-0.57 times as many events; the
  // bound asks for 0.8. Inside travel and slew, the minimum interval kept, RMS as under the zero-order hold.
  const Scenario& sc = find_scenario(GetParam());
  const Settings zero{{"sensor.preset", "mems"}, {"trigger.min_interval_s", "0.01"}};
  Settings predicted = zero;
  predicted.emplace_back("trigger.hold", "predicted");
  const SimConfig cfg = flyable(sc, predicted);
  expect_inside_limits(cfg, sc, ClosedLoopOptions{});
  long k = 0, last = -1, min_gap = 1 << 30, moving = 0;
  svfc::core::Vec5<double> previous = svfc::core::Vec5<double>::Zero();
  const RunSummary p = run_closed_loop(cfg, sc, {}, [&](const StepRecord& r) {
    if (r.event) {
      if (last >= 0) min_gap = std::min(min_gap, k - last);
      last = k;
    } else if (k > 0 && r.u_cmd_rad != previous) {
      ++moving;
    }
    previous = r.u_cmd_rad;
    ++k;
  });
  const RunSummary z = run_closed_loop(flyable(sc, zero), sc, {});
  EXPECT_EQ(min_gap, 10);
  EXPECT_GT(moving, k / 2) << "between events the actuators' command moves along the curve";
  EXPECT_LT(p.trigger_ratio, 0.8 * z.trigger_ratio);
  EXPECT_LT(p.rms_error_flyable_after_1s.head<2>().maxCoeff(), 0.03 * M_PI / 180.0);
}

TEST_P(FlyableScenario, WithTheRealSensorsConfigurationTheBusCarriesAtMostThreePercent) {
  // The goal of docs/sensing.md 4, on the default sensor seed: profiles/overlays/real-sensors.toml on the
  // flyable profile under mems, over the in-process bus (ControlNode, ACT_CRV, the actuator nodes following
  // the curves): actuator frames, keepalives included, at most 3 % of the periodic baseline of five per step,
  // the 10 ms minimum between events, no divergence (run_closed_loop throws), roll and pitch RMS after 1 s
  // within 0.02 deg outside the roll steps (0.03 on them: the step's own transient, not met). Measured
  // (Table K's 100 ms column with the overlay's span and a_et; Table R over 100 seeds): 1.9-2.9 % of the frames.
  const Scenario& sc = find_scenario(GetParam());
  std::string flyable_path;
  (void)find_profile("flyable", flyable_path);
  const std::string overlay = flyable_path.substr(0, flyable_path.find_last_of('/')) + "/overlays/real-sensors.toml";
  SimConfig c{};
  apply_scenario(c, sc);
  apply_profile(c, "flyable");
  apply_setting(c, "actuator.model", "servo");
  apply_file(c, overlay);
  apply_setting(c, "sensor.preset", "mems");
  finalize(c);
  ASSERT_EQ(c.firmware.controller.command_hold, svfc::core::CommandHold::predicted);
  ClosedLoopOptions opt;
  opt.codec = true;
  long k = 0, last = -1, min_gap = 1 << 30;
  const RunSummary r = run_closed_loop(c, sc, opt, [&](const StepRecord& s) {
    if (s.event) {
      if (last >= 0) min_gap = std::min(min_gap, k - last);
      last = k;
    }
    ++k;
  });
  const double frames = double(r.extra["can"]["actuator_frames"]) + double(r.extra["can"]["keepalive_frames"]);
  EXPECT_LE(frames, 0.03 * 5.0 * double(r.steps)) << frames << " frames in " << r.steps << " steps";
  EXPECT_GE(min_gap, 10);
  const bool step = sc.name.rfind("roll-step", 0) == 0;
  EXPECT_LT(r.rms_error_flyable_after_1s.head<2>().maxCoeff(), (step ? 0.03 : 0.02) * M_PI / 180.0);
}

TEST(Flight, ThePapersGainsWithLimitsConfiguredStillNeverCommandOutsideThem) {
  // The paper's law demands hundreds of degrees with the servo (docs/flight.md 2); with limits.* set the firmware
  // clamps every command, even while the loop is lost (it diverges: the steps before are checked).
  const Scenario& sc = find_scenario("paper-4.1");
  SimConfig c{};
  apply_scenario(c, sc);
  apply_setting(c, "actuator.model", "servo");
  apply_setting(c, "limits.travel_rad", "0.349,0.436,0.436,0.436,0.436");
  apply_setting(c, "limits.slew_rad_s", "10.5,10.5,10.5,10.5,10.5");
  finalize(c);
  ClosedLoopOptions opt;
  opt.duration_s = 3.0;
  expect_inside_limits(c, sc, opt, /*may_diverge=*/true);
}

TEST(Flight, TheObserverSeesTheAppliedControlNotTheDemand) {
  // roll-step-dist, flyable, servo. With the servo's 20 ms lag the applied acceleration trails the demanded
  // eta; an observer fed with eta books the difference as disturbance. Measured observer RMS error after
  // 1 s (roll): 0.0081 (observer.input = applied) against 0.2150 (eta), 26x; the bound asks for 3x.
  const Scenario& sc = find_scenario("roll-step-dist");
  const RunSummary applied = run_closed_loop(flyable(sc), sc, {});
  const RunSummary eta = run_closed_loop(flyable(sc, {{"observer.input", "eta"}}), sc, {});
  EXPECT_LT(3 * applied.observer_rms_error_after_1s(0), eta.observer_rms_error_after_1s(0));
  EXPECT_LT(applied.observer_rms_error_after_1s(1), eta.observer_rms_error_after_1s(1));
}

TEST(Flight, UnderSaturationTheAppliedInputKeepsTheLoopWhereTheDemandWindsUp) {
  // Fins limited to 0.1 rad (plant and firmware), heave served before roll without redistribution (the
  // allocation under which roll saturates; the profile serves roll first, see the next test): the roll step
  // saturates fins 2 and 4 (measured at travel on 73 % and 66 % of the steps). Fed with the demand, the
  // observer winds up and the vehicle is lost (measured: diverges at 7.92 s); fed with the applied control it
  // stays bounded for the 10 s.
  const Scenario& sc = find_scenario("roll-step-dist");
  const Settings tight = {{"actuator.fin.travel_rad", "0.1"},
                          {"limits.travel_rad", "0.349,0.1,0.1,0.1,0.1"},
                          {"allocation.priority", "pitch,heave,roll,yaw"},
                          {"allocation.redistribute", "off"}};
  const RunSummary s = run_closed_loop(flyable(sc, tight), sc, {});
  EXPECT_GT(s.time_at_travel.maxCoeff(), 0.1) << "the case must really saturate";
  Settings wind = tight;
  wind.emplace_back("observer.input", "eta");
  EXPECT_THROW((void)run_closed_loop(flyable(sc, wind), sc, {}), DivergenceError);
}

TEST(Flight, RollBeforeHeaveWithRedistributionHoldsRollUnderHeavySaturation) {
  // The same fins cut to 0.1 rad with the profile's allocation (pitch, roll, heave, yaw, redistributed).
  // Measured RMS error after 1 s, roll / pitch: 0.0115 / 0.3483 deg (fins 2 and 4 at travel 91 % and 88 % of
  // the steps); without redistribution 0.0137 / 0.3890; heave before roll without redistribution
  // 68.4 / 20.7 deg; heave before roll with it, diverges. The bounds: roll under 0.05 deg, and at least as good
  // as without redistribution.
  const Scenario& sc = find_scenario("roll-step-dist");
  const Settings tight = {{"actuator.fin.travel_rad", "0.1"}, {"limits.travel_rad", "0.349,0.1,0.1,0.1,0.1"}};
  Settings plain = tight;
  plain.emplace_back("allocation.redistribute", "off");
  const RunSummary s = run_closed_loop(flyable(sc, tight), sc, {});
  const RunSummary p = run_closed_loop(flyable(sc, plain), sc, {});
  EXPECT_GT(s.time_at_travel.maxCoeff(), 0.5) << "the case must really saturate";
  EXPECT_LT(s.rms_error_after_1s(0), 0.05 / 57.2958);
  EXPECT_LE(s.rms_error_after_1s(0), p.rms_error_after_1s(0));
  EXPECT_LE(s.rms_error_after_1s(1), p.rms_error_after_1s(1));
}

TEST(Flight, ASmallFastYawStepFliesWithTheProfilesAccelerationBound) {
  // roll-step with a 0.05 rad yaw step at the scenarios' 1 rad/s: the cosine ramp asks 2 x 1^2 / 0.05 =
  // 40 rad/s^2 at its ends, and the tail-only yaw loses the vehicle (measured: diverges at 2.25 s). The flyable
  // profile's 4 rad/s^2 on yaw stretches the ramp to pi sqrt(0.05 / 8) = 0.25 s, and it flies.
  const Scenario& sc = find_scenario("roll-step");
  const Settings step = {{"reference.step_rad", "0,0,0.05"}};
  Settings unbounded = step;
  unbounded.emplace_back("reference.step_accel_rad_s2", "0,0,0");
  EXPECT_THROW((void)run_closed_loop(flyable(sc, unbounded), sc, {}), DivergenceError);
  const RunSummary s = run_closed_loop(flyable(sc, step), sc, {});
  EXPECT_LT(s.rms_error_after_1s(0), 0.001 / 57.3) << "roll undisturbed by the yaw step";
}

TEST(Flight, ActuatorFeedbackHoldsTrackingWhenTheServosAreSlowerThanTheModel) {
  // pitch-sine-dist over the in-process bus (codec, ControlNode, the actuator nodes' ACT_FB frames), servos
  // with 60 ms lag where the firmware models 20 ms. Measured RMS error after 1 s (roll, pitch): 0.0537 and
  // 0.0315 deg without reports, 0.0028 and 0.0052 deg with reports every millisecond used by the firmware
  // (19x and 6x); the bounds ask for 4x and 2x. Reports sent but not used change nothing at all.
  const Scenario& sc = find_scenario("pitch-sine-dist");
  const Settings slow = {{"actuator.fin.lag_s", "0.06"}, {"actuator.cavitator.lag_s", "0.06"}};
  Settings sent = slow, used = slow;
  sent.emplace_back("actuator.feedback_ms", "1");
  used.emplace_back("actuator.feedback_ms", "1");
  used.emplace_back("node.actuator_feedback", "on");
  ClosedLoopOptions opt;
  opt.codec = true;
  const RunSummary without = run_closed_loop(flyable(sc, slow), sc, opt);
  const RunSummary ignored = run_closed_loop(flyable(sc, sent), sc, opt);
  const RunSummary with = run_closed_loop(flyable(sc, used), sc, opt);
  EXPECT_EQ(ignored.rms_error_after_1s, without.rms_error_after_1s) << "unused reports must change nothing";
  EXPECT_EQ(ignored.events, without.events);
  EXPECT_LT(4 * with.rms_error_after_1s(0), without.rms_error_after_1s(0));
  EXPECT_LT(2 * with.rms_error_after_1s(1), without.rms_error_after_1s(1));
  EXPECT_EQ(with.extra["can"]["feedback_frames"], 5 * with.steps) << "five reports every step";
}

}  // namespace
}  // namespace svsim
