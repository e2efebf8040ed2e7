// SPDX-License-Identifier: BSD-3-Clause
#include "svsim/runners/closed_loop.hpp"

#include <algorithm>
#include <iterator>
#include <memory>
#include <optional>
#include <cmath>
#include <sstream>

#include "plant_loop.hpp"
#include "svfc/app/control_node.hpp"
#include "svfc/core/controller.hpp"
#include "svfc/core/reference_generator.hpp"
#include "svfc/hal/can/secured.hpp"
#include "svfc/hal/inprocess_bus.hpp"
#include "svfc/model/kinematics.hpp"
#include "svsim/nodes/nodes.hpp"
#include "svsim/output/traffic.hpp"

namespace svsim {

Vec3 true_hmf(const Plant& plant, double t_s, const State& x) {
  return svfc::model::euler_rate_matrix(x(kPhi), x(kTheta)) * plant.disturbance_acceleration(t_s);
}

void set_final_window(SummaryBuilder& s, double duration_s) {
  const double w = std::min(10.0, duration_s / 3.0);
  s.set_final_window(duration_s - w, w);
}

namespace {

template <typename T> svfc::core::Measurement<T> measure(const State& x) {
  svfc::core::Measurement<T> m;
  m.euler_rad = x.segment<3>(kPhi).cast<T>();
  m.omega_body_rad_s = x.segment<3>(kP).cast<T>();
  m.v_body_m_s = T(x(kV));
  m.w_body_m_s = T(x(kW));
  return m;
}

template <typename T> void copy_controller_fields(const svfc::core::StepResult<T>& r, StepRecord& rec) {
  rec.tau = r.tau.template cast<double>();
  rec.eta = r.eta.template cast<double>();
  rec.z2 = r.z2.template cast<double>();
  rec.u_demand_rad = r.u_demand_rad.template cast<double>();
  rec.achieved = r.achieved.template cast<double>();
  rec.flyable_reference_rad = r.x1r_rad.template cast<double>();
}

/// What the command trigger used (command_trigger.hpp): the effect thresholds in force after the noise-floor
/// rule (with the flight-path governors in their exact zones, and saturated) and the minimum inter-event time,
/// in summary.json's "trigger".
template <typename T>
void record_trigger(const svfc::core::Controller<T>& c, const SimConfig& cfg, RunSummary& s) {
  const svfc::core::ControllerConfig& cc = cfg.firmware.controller;
  if (cc.trigger_space == svfc::core::TriggerSpace::tau) return;
  s.extra["trigger"] = {{"effect_thresholds_in_force", c.command_trigger().effect_thresholds()},
                        {"effect_thresholds_governed", c.command_trigger().governed_effect_thresholds()},
                        {"effect_threshold_units", {"rad/s^2", "rad/s^2", "rad/s^2", "m/s^2"}},
                        {"min_interval_s", static_cast<double>(c.command_trigger().min_interval_periods()) * cc.dt_s}};
}

/// The firmware core on the exact plant state, no bus.
template <typename T>
RunSummary run_direct(const SimConfig& cfg, const Scenario& sc, const ClosedLoopOptions& opt, const StepSink& sink) {
  PlantLoop loop(cfg, sc, opt.duration_s);
  svfc::core::Controller<T> controller(cfg.firmware.controller);
  if (controller.config_status() != svfc::Status::ok) {
    throw ConfigError(std::string("the controller rejected its configuration: ") +
                      svfc::to_string(controller.config_status()));
  }
  svfc::core::ReferenceGenerator<T> reference(cfg.firmware.reference);
  reference.set_table(cfg.firmware.table_rows.data(), cfg.firmware.table_rows.size());
  // The record holds the reference itself (double), whatever arithmetic the controller uses, as the
  // host-in-the-loop runner does.
  svfc::core::ReferenceGenerator<double> true_reference(cfg.firmware.reference);
  true_reference.set_table(cfg.firmware.table_rows.data(), cfg.firmware.table_rows.size());
  SummaryBuilder summary(sc.name, loop.dt());
  summary.set_travel(loop.travel_rad());
  set_final_window(summary, opt.duration_s);
  SensorNoise noise(cfg.sensor);
  const bool noisy = cfg.sensor.noisy();
  const bool use_feedback = loop.feedback_steps() > 0 && cfg.firmware.node.actuator_feedback;
  Vec5 u_cmd = Vec5::Zero();
  const bool moving_hold = cfg.firmware.controller.command_hold != svfc::core::CommandHold::zero;
  for (long k = 0; k < loop.steps(); ++k) {
    const double t = static_cast<double>(k) * loop.dt();
    svfc::core::Measurement<T> m = measure<T>(loop.state());
    if (noisy) {
      SensorSample sample = sample_of(loop.state(), 0);
      noise.apply(sample);
      m = measurement_of<T>(sample);
    }
    // The actuators' position reports, as ControlNode hands them to the controller: on their period, at the
    // codec's resolution, used only when the firmware is configured to use them.
    if (use_feedback && k % loop.feedback_steps() == 0) {
      m.deflection_rad = quantized_feedback(loop.position_rad()).template cast<T>();
      m.deflection_valid = 0x1F;
    }
    const svfc::core::StepResult<T>& r = controller.step(m, reference.at(t));
    if (r.status != svfc::Status::ok) summary.count_status(svfc::to_string(r.status));
    // The actuators' command: the one sent, or (first-order or predicted hold) what the actuators follow
    // between events, which u_rad carries.
    if (r.send || moving_hold) u_cmd = r.u_rad.template cast<double>();
    StepRecord rec = loop.record(t, true_reference.at(t).x1d_rad);
    copy_controller_fields(r, rec);
    rec.u_cmd_rad = u_cmd;
    rec.event = r.event;
    summary.add(rec);
    if (sink) sink(rec);
    loop.advance(t, u_cmd);
  }
  RunSummary s = summary.finish();
  record_trigger(controller, cfg, s);
  return s;
}

/// The firmware application (ControlNode) over an in-process bus with the simulator's sensor and actuator
/// nodes: the codec's quantisation, the node's send logic, keepalives and timeouts, exactly as svfc over
/// vcan in lockstep (the host-in-the-loop trace is byte-identical to this one).
template <typename T> RunSummary run_virtual_bus(const SimConfig& cfg, const Scenario& sc, const ClosedLoopOptions& opt,
                                                 const StepSink& sink) {
  PlantLoop loop(cfg, sc, opt.duration_s);
  svfc::hal::InProcessMedium medium;
  svfc::hal::InProcessBus* fw_bus = medium.attach();
  svfc::hal::InProcessBus* sim_bus = medium.attach();
  // Authentication (opt.auth): the firmware's node behind a SecuredBus, as svfc runs it; the nodes' end here.
  svfc::hal::secoc::HostCmac fw_cmac;
  std::optional<svfc::hal::can::SecureLink> fw_link;
  if (opt.auth.enabled) {
    if (fw_cmac.set_key(opt.auth.key) != svfc::Status::ok)
      throw std::runtime_error("the AES-CMAC engine refused the key");
    fw_link.emplace(fw_cmac, svfc::hal::can::SecureLinkConfig{svfc::hal::can::LinkRole::firmware, opt.can_fd,
                                                              opt.auth.firmware_epoch, 100000});
  }
  svfc::hal::can::SecuredBus fw_secured(*fw_bus, fw_link ? &*fw_link : nullptr);
  NodeAuth auth(opt.auth, opt.can_fd);
  svfc::app::ControlNode<T> node(cfg.firmware.controller, svfc::config::node_config(cfg.firmware), fw_secured,
                                 cfg.firmware.reference);
  if (fw_link) node.set_extra_rejects(&fw_link->counters().rejects);
  node.set_reference_table(cfg.firmware.table_rows.data(), cfg.firmware.table_rows.size());
  if (node.config_status() != svfc::Status::ok) {
    throw ConfigError(std::string("the controller rejected its configuration: ") +
                      svfc::to_string(node.config_status()));
  }
  svfc::core::ReferenceGenerator<double> true_reference(cfg.firmware.reference);
  true_reference.set_table(cfg.firmware.table_rows.data(), cfg.firmware.table_rows.size());
  SensorNode sensor(cfg.sensor);
  ActuatorNodes nodes(with_curves(for_firmware(opt.actuator_nodes, cfg.firmware.node.keepalive_ms,
                                               cfg.firmware.controller.limits.travel_rad),
                                  cfg.firmware.controller.dt_s, cfg.firmware.controller.hold_span_s),
                      cfg.actuators.neutral_rad);
  SummaryBuilder summary(sc.name, loop.dt());
  summary.set_travel(loop.travel_rad());
  set_final_window(summary, opt.duration_s);
  // The bus traffic, counted as the host-in-the-loop runner counts it (same frames, same wire bits).
  TrafficMeter meter;
  std::unique_ptr<CandumpLog> log;
  if (!opt.candump_path.empty()) {
    log = std::make_unique<CandumpLog>(opt.candump_path, "vcan0", 0.0);
    if (!log->ok()) throw std::runtime_error("cannot write " + opt.candump_path);
  }
  const auto logged = [&log](double t_s, const svfc::hal::CanFrame& f) {
    if (log) log->write(t_s, f);
  };
  std::uint8_t base_ctr[5]{};
  std::array<svfc::hal::CanFrame, 5> reports{};
  std::array<svfc::hal::CanFrame, 3> sample{};
  svfc::hal::CanFrame wire[2];
  // The nodes' sync frames to the firmware, and the firmware's (requests and answers) as the nodes see them.
  const auto exchange_sync = [&](std::uint64_t now_us) {
    svfc::hal::CanFrame out[2 * svfc::hal::can::SecureLink::kOutboxFrames];
    const std::size_t n = auth.sync_frames(now_us, out, std::size(out));
    for (std::size_t i = 0; i < n; ++i) {
      (void)sim_bus->send(out[i]);
      meter.record_sync(out[i]);
      logged(static_cast<double>(now_us) * 1e-6, out[i]);
    }
  };
  if (auth.on()) {
    // The start-up handshake (secured.hpp), before step 0 as over vcan: both ends request, both answer.
    for (int round = 0; round < 8 && !(auth.handshake_done() && fw_link->synchronised() && fw_link->answered_all());
         ++round) {
      (void)fw_secured.service();
      exchange_sync(0);
      for (svfc::hal::CanFrame f; sim_bus->receive(f) == svfc::Status::ok;) {
        meter.record_sync(f);
        logged(0.0, f);
        svfc::hal::can::SecureLink::Delivery d;
        (void)auth.accept(f, d);
      }
      exchange_sync(0);
      for (svfc::hal::CanFrame f; fw_secured.receive(f) == svfc::Status::ok;) {
      }
    }
    if (!(auth.handshake_done() && fw_link->synchronised() && fw_link->answered_all())) {
      throw std::runtime_error("the authentication handshake did not complete in-process");
    }
  }
  for (long k = 0; k < loop.steps(); ++k) {
    const double t = static_cast<double>(k) * loop.dt();
    // Position reports first: they leave before the sensor sample (protocol.hpp), so the node has them when
    // the sample completes.
    const std::size_t nr = nodes.feedback(k, loop.feedback_steps(), loop.position_rad(), loop.at_travel(), reports);
    for (std::size_t i = 0; i < nr; ++i) {
      for (std::size_t w = 0, nw = auth.secure(reports[i], wire); w < nw; ++w) {
        (void)sim_bus->send(wire[w]);
        meter.record(wire[w], FrameKind::feedback);
        logged(t, wire[w]);
      }
    }
    const std::size_t ns = sensor.sample_frames(loop.state(), opt.can_fd, sample);
    for (std::size_t i = 0; i < ns; ++i) {
      for (std::size_t w = 0, nw = auth.secure(sample[i], wire); w < nw; ++w) {
        (void)sim_bus->send(wire[w]);
        meter.record(wire[w], FrameKind::sensor);
        logged(t, wire[w]);
      }
    }
    if (node.poll_bus()) node.stamp_sample(static_cast<std::uint64_t>(k));
    (void)fw_secured.service();
    const svfc::app::StepOutcome out = node.step(static_cast<std::uint64_t>(k));
    for (svfc::hal::CanFrame f; sim_bus->receive(f) == svfc::Status::ok;) {
      logged(t, f);
      if (svfc::hal::can::is_sync_frame(f)) {
        meter.record_sync(f);
      } else {
        const bool keep = svfc::hal::can::is_command_id(f.id) && f.len > 1 &&
                          ((static_cast<unsigned>(f.data[1]) >> 4U) & svfc::hal::can::kFlagKeepalive) != 0;
        meter.record(f, f.id == svfc::hal::can::kFirmwareStatusId ? FrameKind::status
                        : keep                                    ? FrameKind::keepalive
                                                                  : FrameKind::actuator);
      }
      svfc::hal::can::SecureLink::Delivery d;
      if (auth.accept(f, d) != svfc::Status::ok) continue;  // rejected: counted by the link
      for (std::size_t i = 0; i < d.n; ++i) (void)nodes.handle(d.frames[i], t);
    }
    exchange_sync(static_cast<std::uint64_t>(k) * static_cast<std::uint64_t>(std::llround(loop.dt() * 1e6)));
    nodes.tick(t);
    if (out.mode == svfc::app::Mode::coasting) {
      summary.count_coasting();
    } else if (out.status != svfc::Status::ok) {
      summary.count_status(svfc::to_string(out.status));
    }
    StepRecord rec = loop.record(t, true_reference.at(t).x1d_rad);
    copy_controller_fields(node.last_result(), rec);
    rec.u_cmd_rad = nodes.command_rad();
    rec.event = out.event;
    summary.add(rec);
    if (sink) sink(rec);
    // The periodic baseline: the command in force sent to every actuator every step.
    for (std::uint8_t i = 0; i < 5; ++i) {
      svfc::hal::CanFrame f;
      if (svfc::hal::can::encode(svfc::hal::can::ActuatorCommand{i, rec.u_cmd_rad(i), false}, base_ctr[i], f) ==
          svfc::Status::ok)
        meter.record_baseline(auth.secure_baseline(f));
      base_ctr[i] = static_cast<std::uint8_t>((base_ctr[i] + 1U) & 0x0FU);
    }
    loop.advance(t, nodes.command_rad());
  }
  RunSummary s = summary.finish();
  record_trigger(node.controller(), cfg, s);
  const double duration = static_cast<double>(loop.steps()) * loop.dt();
  s.extra["can"] = meter.json(duration, opt.bitrate_bit_s, opt.data_bitrate_bit_s);
  s.extra["can"]["mode"] = "in-process bus (svsim run --codec)";
  const svfc::app::NodeCounters& nc = node.counters();
  s.extra["can"]["firmware"] = {{"events", nc.events},
                                {"command_frames_by_actuator", nc.command_frames_by_actuator},
                                {"keepalive_frames_by_actuator", nc.keepalive_frames_by_actuator},
                                {"deadband_skips", nc.deadband_skips},
                                {"tx_failures", nc.tx_failures}};
  if (loop.feedback_steps() > 0) {
    s.extra["can"]["firmware"]["feedback_frames_by_actuator"] = nc.feedback_frames_by_actuator;
    s.extra["can"]["firmware"]["feedback_used"] = nc.feedback_used;
    s.extra["can"]["firmware"]["feedback_resends"] = nc.feedback_resends;
  }
  if (cfg.firmware.node.actuator_fault_ms > 0.0) {
    const svfc::app::ActuatorFailures f = node.actuator_failures();
    s.extra["can"]["firmware"]["failed_actuators"] = {{"mask", f.failed}, {"silent", f.silent}, {"stuck", f.stuck}};
  }
  s.extra["can"]["actuator_nodes"] = {{"accepted", nodes.counters().accepted},
                                      {"keepalives", nodes.counters().keepalives},
                                      {"timeouts_to_neutral", nodes.counters().timeouts}};
  if (auth.on()) {
    s.extra["can"]["authentication"] = {{"nodes", auth.json()}, {"firmware", auth_counters_json(*fw_link)}};
  }
  std::ostringstream tx;
  tx << "  CAN traffic (in-process bus, " << opt.bitrate_bit_s / 1e3 << " kbit/s nominal"
     << (opt.can_fd ? ", CAN FD" : "") << (auth.on() ? ", authenticated frames" : "") << ")\n"
     << meter.table(duration, opt.bitrate_bit_s, opt.data_bitrate_bit_s);
  s.extra_text = tx.str();
  return s;
}

}  // namespace

void check_bus_carries(const SimConfig& cfg, bool authenticated) {
  if (std::optional<svfc::config::Error> e = svfc::config::check_bus_carries(cfg.firmware, authenticated))
    throw ConfigError(e->message());
}

RunSummary run_closed_loop(const SimConfig& cfg, const Scenario& scenario, const ClosedLoopOptions& opt,
                           const StepSink& sink) {
  if (opt.codec) {
    check_bus_carries(cfg, opt.auth.enabled);
    return opt.scalar == Scalar::single ? run_virtual_bus<float>(cfg, scenario, opt, sink)
                                        : run_virtual_bus<double>(cfg, scenario, opt, sink);
  }
  return opt.scalar == Scalar::single ? run_direct<float>(cfg, scenario, opt, sink)
                                      : run_direct<double>(cfg, scenario, opt, sink);
}

}  // namespace svsim
