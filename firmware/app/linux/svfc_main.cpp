// SPDX-License-Identifier: BSD-3-Clause
// svfc: the firmware application for Linux targets. A fixed-rate loop that reads sensor frames from
// SocketCAN, runs the controller core and sends actuator frames only when the event trigger fires (plus a
// bounded-silence keepalive and a status frame), with the ControlNode's failsafe. Modes:
//   lockstep  driven by svsim through the side channel of lockstep.hpp (ticks and acknowledgements that
//             name every frame, so lost and foreign frames never stall the loop);
//   realtime  paced by the sensor samples, watched by CLOCK_MONOTONIC (app/pacer.hpp): a step runs when a new
//             complete sample arrives, at the sample's time (its sequence), or on the clock when none has come
//             half a period after it was due; the mission clock starts at the first sample. Overrun policy: one
//             step on the newest sample, missed periods skipped (counted, never run in a burst).
// A dead peer is detected in both modes: lockstep, the side channel ends without an end message or no tick
// arrives within --peer-timeout; realtime, no complete sensor sample for --peer-timeout (the failsafe has
// long engaged by then). Exit codes: 0 ok, 2 bad usage or configuration, 4 bus error (missing interface,
// permission), 5 dead peer.
#include <CLI/CLI.hpp>

#include <nlohmann/json.hpp>

#include <sched.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cmath>
#include <csignal>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>
#include <vector>

#include "svfc/app/cli_options.hpp"
#include "svfc/app/config.hpp"
#include "svfc/build_info.hpp"
#include "svfc/app/control_node.hpp"
#include "svfc/app/lockstep.hpp"
#include "svfc/app/lockstep_step.hpp"
#include "svfc/app/pacer.hpp"
#include "svfc/hal/can/secured.hpp"
#include "svfc/hal/secoc/cmac.hpp"
#include "svfc/hal/secoc/key_file.hpp"
#include "svfc/hal/socketcan_bus.hpp"
#include "svfc/histogram.hpp"

namespace {

constexpr int kExitOk = 0, kExitUsage = 2, kExitBus = 4, kExitDeadPeer = 5;

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

std::uint64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ULL + static_cast<std::uint64_t>(ts.tv_nsec);
}

struct Options {
  std::string ifname = "vcan0";
  std::string mode = "lockstep";
  int sync_fd = -1;
  std::string scalar = "double";
  std::string config_file;
  std::vector<std::string> sets;
  std::optional<double> keepalive_ms, status_ms, sensor_timeout_ms;
  double peer_timeout_s = 10.0;
  double grace_s = 1.0;
  long max_steps = 0;
  std::string report;
  bool rt_priority = false;
  bool spin = false;
  bool can_fd = false;
  std::string can_rx_options = "required";  ///< required | optional | none (svfc/hal/socketcan_bus.hpp).
  std::string auth_key, auth_epoch;  ///< Authenticated frames (hal/can/secured.hpp): the key and the epoch file.
};

using svfc::app::rejected_total;
using svfc::app::TickMatch;

using svfc::config::number_in;
using svfc::config::whole_in;
const svfc::config::Range kMilliseconds{0.0, 1e9, false, true};

/// Give the side channel's blocking receive a timeout (SO_RCVTIMEO), so that one recv(2) per message waits
/// for it, instead of a poll(2) and a recv(2). false if the socket refuses.
bool set_receive_timeout(int fd, double timeout_s) {
  const double whole = std::floor(timeout_s);
  timeval tv{static_cast<time_t>(whole), static_cast<suseconds_t>((timeout_s - whole) * 1e6)};
  if (tv.tv_sec == 0 && tv.tv_usec == 0) tv.tv_usec = 1;  // (zero would mean: wait for ever)
  return ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv) == 0;
}

/// Receive one side-channel message, waiting at most the socket's receive timeout (set_receive_timeout):
/// 0 on timeout or a signal (the caller checks g_stop), -1 on end of channel or error, else its size. With
/// `spin`, first poll for up to kLockstepSpin_ns (lockstep.hpp).
ssize_t recv_message(int fd, void* buf, std::size_t size, bool spin) {
  const auto result = [](ssize_t n) -> ssize_t {
    if (n < 0) return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR ? 0 : -1;
    return n == 0 ? -1 : n;
  };
  if (spin) {
    const std::uint64_t until = now_ns() + svfc::app::kLockstepSpin_ns;
    do {
      const ssize_t n = ::recv(fd, buf, size, MSG_DONTWAIT);
      if (n >= 0 || (errno != EAGAIN && errno != EWOULDBLOCK)) return result(n);
    } while (now_ns() < until && !g_stop);
  }
  return result(::recv(fd, buf, size, 0));
}

/// Authenticated frames: before the first step, until this node's receivers have their freshness and its
/// senders have answered the peer's requests (the start-up handshake of secured.hpp), bounded by the peer
/// timeout. true when complete.
bool auth_handshake(svfc::hal::can::SecuredBus& bus, const Options& o) {
  svfc::hal::can::SecureLink* link = bus.link();
  if (link == nullptr) return true;
  const std::uint64_t give_up = now_ns() + static_cast<std::uint64_t>(o.peer_timeout_s * 1e9);
  while (!g_stop) {
    (void)bus.service();
    svfc::hal::CanFrame f;
    for (std::size_t n = 0; n < svfc::app::kPollBudget && bus.receive(f) == svfc::Status::ok; ++n) {
    }
    if (link->synchronised() && link->answered_all()) return true;
    if (now_ns() > give_up) break;
    (void)bus.wait_readable(20000);
  }
  std::cerr << "svfc: the authentication handshake did not complete within " << o.peer_timeout_s << " s ("
            << (link->synchronised() ? "this node's receivers are synchronised"
                                     : "no freshness for this node's receivers")
            << ", " << (link->answered_all() ? "every" : "not every") << " sender answered; "
            << link->counters().rejects.total() << " frames rejected, e.g. under another key)\n";
  return false;
}

template <typename T>
int run_lockstep(svfc::app::ControlNode<T>& node, svfc::hal::can::SecuredBus& bus, const Options& o) {
  if (!auth_handshake(bus, o)) return kExitDeadPeer;
  TickMatch match;
  bus.set_observer(&TickMatch::observe, &match);
  svfc::app::LockstepAck ready;
  ready.step = svfc::app::kLockstepReady;
  if (!set_receive_timeout(o.sync_fd, o.peer_timeout_s)) {
    std::cerr << "svfc: --sync-fd " << o.sync_fd << " is not a socket: " << std::strerror(errno) << '\n';
    return kExitUsage;
  }
  if (::send(o.sync_fd, &ready, sizeof ready, MSG_NOSIGNAL) != static_cast<ssize_t>(sizeof ready)) return kExitDeadPeer;
  // Each message: a tick (largest), an end, or nothing within the peer timeout.
  svfc::app::LockstepTick tick;
  for (std::uint64_t k = 0;; ++k) {
    const ssize_t n = recv_message(o.sync_fd, &tick, sizeof tick, o.spin);
    if (g_stop) return kExitOk;
    if (n == 0) {
      std::cerr << "svfc: no lockstep tick for " << o.peer_timeout_s << " s at step " << k
                << ": the simulator is dead or hung\n";
      return kExitDeadPeer;
    }
    if (n < 0) {
      std::cerr << "svfc: the lockstep channel closed without an end message at step " << k << ": the simulator died\n";
      return kExitDeadPeer;
    }
    if (tick.magic != svfc::app::kLockstepMagic) {
      std::cerr << "svfc: malformed lockstep message at step " << k << '\n';
      return kExitDeadPeer;
    }
    if (tick.kind == svfc::app::LockstepKind::end) return kExitOk;
    const bool complete = tick.frames <= svfc::app::kMaxTickFrames &&
                          static_cast<std::size_t>(n) >=
                              offsetof(svfc::app::LockstepTick, tag) + tick.frames * sizeof(svfc::app::FrameTag);
    if (tick.kind != svfc::app::LockstepKind::tick || tick.step != k || !complete) {
      std::cerr << "svfc: lockstep lost at step " << k << " (message for step " << tick.step << ")\n";
      return kExitDeadPeer;
    }
    const svfc::app::LockstepAck ack = svfc::app::lockstep_step(
        node, bus, tick, k, match, static_cast<std::uint64_t>(o.grace_s * 1e9), [] { return now_ns(); },
        [&bus] { (void)bus.wait_readable(20000); });
    if (::send(o.sync_fd, &ack, sizeof ack, MSG_NOSIGNAL) != static_cast<ssize_t>(sizeof ack)) {
      std::cerr << "svfc: the simulator went away at step " << k << '\n';
      return kExitDeadPeer;
    }
    if (o.max_steps > 0 && static_cast<long>(k + 1) >= o.max_steps) return kExitOk;
  }
}

/// The calling thread's scheduling policy and priority, for the realtime report (was the bench realtime?).
nlohmann::json scheduler_json() {
  const int policy = sched_getscheduler(0);
  sched_param sp{};
  (void)sched_getparam(0, &sp);
  const char* name = policy == SCHED_FIFO ? "fifo" : policy == SCHED_RR ? "rr" : "other";
  return {{"policy", name}, {"priority", sp.sched_priority}};
}

template <typename T>
int run_realtime(svfc::app::ControlNode<T>& node, svfc::hal::can::SecuredBus& bus, const Options& o, double dt_s) {
  // Paced by the sensor, watched by the clock: the rules are SamplePacer's (pacer.hpp). The reference follows the
  // samples' own time (the mission clock starts with the first complete sample).
  const auto period = static_cast<std::uint64_t>(std::llround(dt_s * 1e9));
  svfc::LogHistogram<> lateness_ns, compute_ns;
  std::uint64_t misses = 0, steps = 0;
  const std::uint64_t t_start = now_ns();
  svfc::app::SamplePacer pacer(period, t_start);
  std::uint64_t last_sample_ns = t_start;
  int rc = kExitOk;
  while (!g_stop && (o.max_steps <= 0 || static_cast<long>(steps) < o.max_steps)) {
    const std::uint64_t watchdog = pacer.watchdog_ns();
    bool sample = false;
    while (!g_stop) {
      (void)bus.service();  // authentication: sync requests while a receiver has no freshness
      if (node.poll_bus()) {
        sample = true;
        break;
      }
      const std::uint64_t t = now_ns();
      if (t >= watchdog) break;
      (void)bus.wait_readable(
          static_cast<std::uint32_t>(std::min<std::uint64_t>((watchdog - t) / 1000U + 1U, 100000U)));
    }
    if (g_stop) break;
    const std::uint64_t woke = now_ns();
    const std::uint64_t due_ns = watchdog - period / 2;  // when this step was due
    svfc::app::SamplePacer::Decision d;
    if (sample) {
      last_sample_ns = woke;
      d = pacer.on_sample(static_cast<std::uint8_t>(node.last_sample_seq()), woke);
      if (d.run) {
        node.stamp_sample(d.k);
        node.set_reference_origin(d.origin);  // this step controls the sample's own time
      }
    } else {
      d = pacer.on_watchdog(woke);
    }
    if (d.run) {
      lateness_ns.add(woke > (sample ? due_ns : watchdog) ? woke - (sample ? due_ns : watchdog) : 0);
      // Frames must leave before the end of this step's period; a command that cannot is dropped, never late.
      const std::uint64_t period_end = std::max(due_ns + period, woke + period / 2);
      (void)node.step(d.k, period_end / 1000U);
      ++steps;
      const std::uint64_t done = now_ns();
      compute_ns.add(done - woke);
      if (done > period_end) ++misses;
    }
    if (woke - last_sample_ns > static_cast<std::uint64_t>(o.peer_timeout_s * 1e9)) {
      std::cerr << "svfc: no complete sensor sample for " << o.peer_timeout_s << " s at step " << d.k
                << ": the sensor node (simulator) is dead; the node is in " << svfc::app::to_string(node.mode())
                << " mode\n";
      rc = kExitDeadPeer;
      break;
    }
  }
  const svfc::app::SamplePacer::Counters& pc = pacer.counters();
  const svfc::app::NodeCounters& c = node.counters();
  const auto us = [](std::uint64_t ns) { return static_cast<double>(ns) * 1e-3; };
  nlohmann::json js = {
      {"steps", steps},
      {"periods", pacer.periods()},
      {"sample_steps", pc.sample_steps},
      {"watchdog_steps", pc.watchdog_steps},
      {"old_samples", pc.old_samples},
      {"sequence_restarts", pc.sequence_restarts},
      {"deadline_misses", misses},
      {"periods_skipped", pc.periods_skipped},
      {"overrun_policy", "one step per new sample (the newest) or watchdog expiry; skip missed periods, never burst"},
      {"wakeup_lateness_us",
       {{"median", us(lateness_ns.quantile(0.5))},
        {"p99", us(lateness_ns.quantile(0.99))},
        {"max", us(lateness_ns.max())},
        {"resolution", "log bins, quantiles at most 4.4 % high; max exact"}}},
      {"step_compute_us", {{"median", us(compute_ns.quantile(0.5))}, {"max", us(compute_ns.max())}}},
      {"events", c.events},
      {"samples", c.samples},
      {"stale_steps", c.stale_steps},
      {"degraded_steps", c.degraded_steps},
      {"failsafe_steps", c.failsafe_steps},
      {"failsafe_entries", c.failsafe_entries},
      {"coast_steps", c.coast_steps},
      {"failed_actuators",
       {{"mask", node.actuator_failures().failed},
        {"silent", node.actuator_failures().silent},
        {"stuck", node.actuator_failures().stuck}}},
      {"rx_rejected", rejected_total(c, bus)},
      {"tx_deadline_missed", bus.counters().tx_deadline_missed},
      {"scheduler", scheduler_json()},
  };
  if (const svfc::hal::can::SecureLink* l = bus.link(); l != nullptr) {
    js["authentication"] = {{"verified", l->counters().verified_frames},
                            {"rejected", l->counters().rejects.total()},
                            {"syncs_accepted", l->counters().syncs_accepted},
                            {"sync_requests", l->counters().sync_requests}};
  }
  std::cout << "svfc realtime: " << js.dump() << '\n';
  if (!o.report.empty()) {
    std::ofstream rep(o.report);
    rep << js.dump() << '\n';
    if (!rep) std::cerr << "svfc: --report: writing '" << o.report << "' failed: " << std::strerror(errno) << '\n';
  }
  return rc;
}

template <typename T> int run(const Options& o, const svfc::config::FirmwareConfig& fc,
                              const svfc::hal::secoc::Key* key, std::uint32_t epoch) {
  svfc::hal::SocketCanBus bus;
  int err = 0;
  const svfc::hal::SocketCanOptions so{.fd = o.can_fd,
                                       .rx = o.can_rx_options == "none"       ? svfc::hal::RxOptions::none
                                             : o.can_rx_options == "optional" ? svfc::hal::RxOptions::if_granted
                                                                              : svfc::hal::RxOptions::required};
  const svfc::Status s = bus.open(o.ifname.c_str(), &err, so);
  if (s != svfc::Status::ok) {
    std::cerr << "svfc: cannot open CAN interface '" << o.ifname << "': " << svfc::to_string(s) << " ("
              << bus.failed_call() << ": " << std::strerror(err) << ")";
    if (s == svfc::Status::interface_down) {
      std::cerr << "; create it with: ip link add dev " << o.ifname << " type vcan && ip link set up " << o.ifname;
    }
    if (s == svfc::Status::not_supported) {
      if (err == ENOPROTOOPT) {
        std::cerr << "; the socket refused the option: under an emulator that does not translate it (qemu-user), "
                  << (o.can_fd ? "CAN FD is unavailable" : "run with --can-rx-options optional");
      } else if (o.can_fd) {
        std::cerr << "; --can-fd needs an interface with the CAN FD MTU (ip link set " << o.ifname << " mtu 72)";
      } else {
        std::cerr << "; this kernel has no SocketCAN: use scripts/vcan-vm.sh";
      }
    }
    std::cerr << '\n';
    return kExitBus;
  }
  if (!bus.rx_options() && o.can_rx_options == "optional") {
    std::cerr << "svfc: " << o.ifname << ": the socket refused its receive-side options (ENOPROTOOPT): filters "
              << "in user space, no error frames, overflows uncounted\n";
  }
  // Authentication (--auth-key): the node speaks plain frames; the SecuredBus secures and verifies them.
  svfc::hal::secoc::HostCmac cmac;
  std::optional<svfc::hal::can::SecureLink> link;
  if (key != nullptr) {
    if (cmac.set_key(*key) != svfc::Status::ok) {
      std::cerr << "svfc: the AES-CMAC engine refused the key\n";
      return kExitUsage;
    }
    link.emplace(cmac, svfc::hal::can::SecureLinkConfig{svfc::hal::can::LinkRole::firmware, o.can_fd, epoch, 100000});
  }
  svfc::hal::can::SecuredBus sbus(bus, link ? &*link : nullptr);
  svfc::app::ControlNode<T> node(fc.controller, svfc::config::node_config(fc), sbus, fc.reference);
  if (link) node.set_extra_rejects(&link->counters().rejects);
  node.set_reference_table(fc.table_rows.data(), fc.table_rows.size());
  if (node.config_status() != svfc::Status::ok) {
    std::cerr << "svfc: the controller rejected its configuration: " << svfc::to_string(node.config_status()) << '\n';
    return kExitUsage;
  }
  int rc = kExitOk;
  if (o.mode == "lockstep") {
    rc = run_lockstep(node, sbus, o);
  } else {
    if (o.rt_priority) {
      sched_param sp{};
      sp.sched_priority = 50;
      if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
        std::cerr << "svfc: SCHED_FIFO not permitted (" << std::strerror(errno) << "); running SCHED_OTHER\n";
      }
      if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
        std::cerr << "svfc: mlockall failed: " << std::strerror(errno) << '\n';
    }
    rc = run_realtime(node, sbus, o, fc.controller.dt_s);
  }
  const svfc::app::NodeCounters& c = node.counters();
  std::cerr << "svfc: " << c.steps << " steps, " << c.events << " events, " << c.actuator_frames << " actuator + "
            << c.keepalive_frames << " keepalive + " << c.status_frames << " status frames; " << c.degraded_steps
            << " degraded and " << c.failsafe_steps << " failsafe steps (" << c.failsafe_entries
            << " entries); rejected rx:";
  for (svfc::Status r : svfc::kFrameRejections) {
    if (c.rejects.of(r) != 0) std::cerr << ' ' << svfc::to_string(r) << ' ' << c.rejects.of(r);
  }
  std::cerr << " (" << c.rejects.total() << " in all)";
  if (c.rejects.of(svfc::Status::spoofed) != 0) {
    std::cerr << "; INTRUSION: frames on svfc's own IDs (spoofed) per actuator";
    for (const std::uint64_t n : c.spoofed_by_actuator) std::cerr << ' ' << n;
    std::cerr << ", commands reasserted " << c.spoof_reasserts;
  }
  if (const svfc::app::ActuatorFailures f = node.actuator_failures(); f.failed != 0) {
    static constexpr const char* kNames[5] = {"cavitator", "fin1", "fin2", "fin3", "fin4"};
    std::cerr << "; FAILED ACTUATORS, flown around:";
    for (int i = 0; i < 5; ++i) {
      if (((f.failed >> i) & 1U) != 0U) std::cerr << ' ' << kNames[i];
    }
    std::cerr << " (" << f.silent << " fell silent, " << f.stuck << " stuck)";
  }
  const svfc::hal::BusCounters b = bus.counters();
  std::cerr << ", tx failures " << c.tx_failures << " (a command frame retried at the next step); bus: " << b.tx_dropped
            << " tx dropped (queue full), " << b.tx_deadline_missed << " past their deadline, " << b.rx_overflow
            << " lost to receive-queue overflow, " << b.rx_error_frames << " error frames, " << b.bus_off_events
            << " bus-off";
  if (link) {
    const svfc::hal::can::SecureLinkCounters& a = link->counters();
    std::cerr << "; authentication: " << a.verified_frames << " verified, " << a.syncs_accepted << " syncs, rejected:";
    for (svfc::Status r : svfc::kFrameRejections) {
      if (a.rejects.of(r) != 0) std::cerr << ' ' << svfc::to_string(r) << ' ' << a.rejects.of(r);
    }
    std::cerr << " (" << a.rejects.total() << " in all)";
  }
  std::cerr << '\n';
  return rc;
}

}  // namespace

static int svfc_main(int argc, char** argv) {
  CLI::App app{"svfc: event-triggered sliding-mode attitude controller (firmware application for Linux)"};
  app.set_version_flag("--version", std::string("svfc ") + svfc::build_info::kVersion + " (commit " +
                                        svfc::build_info::kCommit + ")");
  Options o;
  bool list_keys = false;
  app.add_option("--can", o.ifname, "CAN interface")->capture_default_str();
  app.add_option("--mode", o.mode, "lockstep (driven by svsim) | realtime (own clock)")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  app.add_option("--sync-fd", o.sync_fd, "Lockstep side-channel socket (inherited from svsim)")
      ->check(whole_in(std::numeric_limits<int>::max()));
  app.add_option("--scalar", o.scalar, "Controller arithmetic: double | float")
      ->check(CLI::IsMember({"double", "float"}))
      ->capture_default_str();
  app.add_option("--config", o.config_file, "TOML file of firmware keys (svfc --list-keys)")->check(CLI::ExistingFile);
  app.add_option("--set", o.sets, "KEY=VALUE override of a firmware key (repeatable)");
  app.add_option("--keepalive-ms", o.keepalive_ms, "Same as --set node.keepalive_ms=...")->check(number_in(kMilliseconds));
  app.add_option("--status-ms", o.status_ms, "Same as --set node.status_ms=...")->check(number_in(kMilliseconds));
  app.add_option("--sensor-timeout-ms", o.sensor_timeout_ms, "Same as --set node.sensor_timeout_ms=...")
      ->check(number_in(kMilliseconds));
  app.add_option("--peer-timeout", o.peer_timeout_s,
                 "Seconds without a tick (lockstep) or a sensor sample (realtime) "
                 "before the peer is declared dead (exit 5)")
      ->check(number_in(svfc::config::peer_timeout_range()))
      ->capture_default_str();
  app.add_option("--grace", o.grace_s, "Lockstep: seconds to wait for a frame the tick names before counting it lost")
      ->check(number_in(svfc::config::grace_range()))
      ->capture_default_str();
  app.add_option("--steps", o.max_steps, "Stop after this many steps (0: until stopped)")
      ->check(whole_in(std::numeric_limits<long>::max()));
  app.add_option("--report", o.report, "Realtime: write the jitter report (JSON) here");
  app.add_flag("--rt-priority", o.rt_priority, "Realtime: SCHED_FIFO 50 and mlockall when permitted");
  app.add_flag("--spin", o.spin,
               "Lockstep: poll the side channel for up to 2 ms before blocking (no sleep, no wake-up: faster when "
               "both processes have a CPU)");
  app.add_flag("--can-fd", o.can_fd, "Open the interface for CAN FD frames");
  app.add_option("--can-rx-options", o.can_rx_options,
                 "required: the socket's receive-side options (error frames, kernel filters, the overflow count) "
                 "must all be granted | optional: go on without them when refused (ENOPROTOOPT: qemu-user does not "
                 "translate them) | none: do not ask; without them, filters run in user space, no error frames "
                 "arrive and overflows go uncounted")
      ->check(CLI::IsMember({"required", "optional", "none"}))
      ->capture_default_str();
  app.add_option("--auth-key", o.auth_key,
                 "Authenticated frames (AES-128-CMAC, hal/can/secured.hpp): the pre-shared key file (16 bytes "
                 "or 32 hex digits, owned by you, mode 0600)");
  app.add_option("--auth-epoch", o.auth_epoch,
                 "With --auth-key: this node's boot-epoch file (a decimal counter, mode 0600), advanced at start");
  app.add_flag("--list-keys", list_keys, "Print every configuration key this firmware accepts, with its default");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitUsage;  // usage errors are exit 2, as documented; --help is 0
  }
  if (list_keys) {
    const svfc::config::FirmwareConfig defaults{};
    for (const auto& k : svfc::config::firmware_registry().keys()) {
      std::cout << k.name << " = " << k.get(defaults) << "    # " << k.help << '\n';
    }
    return kExitOk;
  }

  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  svfc::config::FirmwareConfig cfg{};
  const svfc::config::Registry<svfc::config::FirmwareConfig>& keys = svfc::config::firmware_registry();
  const std::string unknown = "not a firmware key (svfc --list-keys lists them)";
  std::optional<svfc::config::Error> err;
  if (!o.config_file.empty()) err = keys.apply_file(cfg, o.config_file, unknown);
  const std::pair<const char*, const std::optional<double>*> flags[] = {
      {"node.keepalive_ms", &o.keepalive_ms},
      {"node.status_ms", &o.status_ms},
      {"node.sensor_timeout_ms", &o.sensor_timeout_ms}};
  for (const auto& [key, value] : flags) {
    if (!err && value->has_value()) err = keys.apply(cfg, key, svfc::config::format_number(**value), unknown);
  }
  for (const std::string& s : o.sets) {
    if (!err) err = keys.apply_assignment(cfg, s, unknown);
  }
  if (!err) err = svfc::config::check(cfg);
  if (!err) err = svfc::config::load_reference_table(cfg);
  if (err) {
    std::cerr << "svfc: configuration error: " << err->message() << '\n';
    return kExitUsage;
  }
  if (const std::optional<svfc::config::Error> e = svfc::config::check_bus_carries(cfg, !o.auth_key.empty())) {
    std::cerr << "svfc: configuration error: " << e->message() << '\n';
    return kExitUsage;
  }
  if (o.spin && o.mode != "lockstep") {
    std::cerr << "svfc: --spin: only in --mode lockstep (realtime steps are paced by the samples)\n";
    return kExitUsage;
  }
  if (o.spin && svfc::app::usable_cpus() < 2) {
    std::cerr << "svfc: --spin: needs 2 CPUs (this process may use " << svfc::app::usable_cpus()
              << "): a poller on the only CPU keeps the simulator from answering\n";
    return kExitUsage;
  }
  if (o.grace_s > o.peer_timeout_s) {
    std::cerr << "svfc: --grace: " << o.grace_s << " s is beyond --peer-timeout (" << o.peer_timeout_s << " s)\n";
    return kExitUsage;
  }
  if (!o.report.empty()) {
    // Made now, so that a report that cannot be written is refused before the run, not lost after it.
    std::ofstream probe(o.report);
    if (!probe) {
      std::cerr << "svfc: --report: cannot write '" << o.report << "': " << std::strerror(errno) << '\n';
      return kExitUsage;
    }
  }
  if (o.mode == "lockstep" && o.sync_fd < 0) {
    std::cerr << "svfc: --mode lockstep needs --sync-fd (svsim hil passes it)\n";
    return kExitUsage;
  }
  if (o.auth_key.empty() != o.auth_epoch.empty()) {
    std::cerr << "svfc: " << (o.auth_key.empty() ? "--auth-epoch needs --auth-key" : "--auth-key needs --auth-epoch")
              << " (authenticated frames need both the key and this node's boot epoch)\n";
    return kExitUsage;
  }
  svfc::hal::secoc::Key key{};
  std::uint32_t epoch = 0;
  if (!o.auth_key.empty()) {
    svfc::hal::secoc::FileReport rep;
    if (svfc::hal::secoc::load_key_file(o.auth_key.c_str(), key, &rep) != svfc::Status::ok) {
      std::cerr << "svfc: --auth-key: " << rep.message << '\n';
      return kExitUsage;
    }
    if (svfc::hal::secoc::next_boot_epoch(o.auth_epoch.c_str(), epoch, &rep) != svfc::Status::ok) {
      std::cerr << "svfc: --auth-epoch: " << rep.message << '\n';
      return kExitUsage;
    }
  }
  const svfc::hal::secoc::Key* k = o.auth_key.empty() ? nullptr : &key;
  return o.scalar == "float" ? run<float>(o, cfg, k, epoch) : run<double>(o, cfg, k, epoch);
}

int main(int argc, char** argv) {
  // Nothing the process does after start-up throws; what may (CLI11, iostreams, std::bad_alloc while the
  // configuration is read) ends here with a message and exit 1 instead of std::terminate.
  try {
    return svfc_main(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "svfc: error: " << e.what() << '\n';
  } catch (...) {
    std::cerr << "svfc: error: unknown exception\n";
  }
  return 1;
}
