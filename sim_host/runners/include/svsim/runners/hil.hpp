// SPDX-License-Identifier: BSD-3-Clause
// Host-in-the-loop: the plant and the emulated nodes here, the firmware (svfc) as a second process, and
// nothing between them but the CAN bus (SocketCAN, e.g. vcan0) and the fault injector. lockstep:
// deterministic, as fast as possible, synchronised through the side channel of svfc/app/lockstep.hpp
// (ticks and acknowledgements that name every frame; never through the bus); realtime: both on wall
// clocks at the control rate. Every frame is accounted: what a side sent is what the other received,
// rejected, or what the fault injector dropped or the bus lost, each counted.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "svsim/faults/faults.hpp"
#include "svsim/nodes/nodes.hpp"
#include "svsim/runners/closed_loop.hpp"

namespace svsim {

enum class Timing { lockstep, realtime };

struct HilOptions {
  std::string ifname = "vcan0";
  std::string firmware_path;  ///< svfc; default: next to the running svsim.
  /// Run svfc under this emulator (program and its arguments; empty: natively), e.g. a cross-built svfc under
  /// qemu-aarch64-static. svfc then gets --can-rx-options optional: qemu-user does not translate the CAN
  /// socket's receive-side options (svfc/hal/socketcan_bus.hpp).
  std::vector<std::string> firmware_emulator;
  /// The firmware is the Cortex-M7 processor-in-the-loop image (firmware_path, svfc_m7_pil.elf) under qemu
  /// (board_qemu, a path): its CAN path is SLCAN through Linux's slcan driver, whose interface replaces
  /// `ifname`; lockstep only (docs/pil.md).
  bool board_m7 = false;
  std::string board_qemu = "qemu-system-arm";
  std::string board_console_path;  ///< The image's semihosting console (its figures at the end).
  Timing timing = Timing::lockstep;
  double duration_s = 10.0;
  std::string scalar = "double";
  double bitrate_bit_s = 1e6;
  /// A CAN FD bus: both sockets with CAN FD frames (the interface needs the FD MTU), the sensor sample as one
  /// SENS_SAMPLE_FD frame, svfc started with --can-fd.
  bool can_fd = false;
  double data_bitrate_bit_s = 5e6;  ///< CAN FD data-phase bit rate for the bus load, bit/s.
  ActuatorNodeConfig actuator_nodes{};
  long inject_every_steps = 0;    ///< One malformed frame every N steps (0: none), kinds in turn.
  std::vector<FaultSpec> faults;  ///< Fault injection between the nodes and the bus.
  std::uint64_t fault_seed = 1;
  std::string candump_path;                ///< candump -l log of all traffic (empty: none).
  std::vector<std::string> firmware_args;  ///< Extra arguments for svfc.
  double peer_timeout_s = 10.0;            ///< A silent peer is dead after this long (DeadPeerError).
  double grace_s = 1.0;                    ///< Lockstep: how long a named frame may take to arrive.
  /// Authenticated frames: the simulator's nodes secure and verify; svfc gets --auth-key and its epoch file.
  AuthOptions auth{};
  /// Realtime: svfc runs with --rt-priority (SCHED_FIFO 50, mlockall); the caller puts svsim itself at nice -20
  /// with enter_realtime_priority() before it starts any thread (the trace writer's).
  bool rt_priority = false;
  /// Lockstep: both processes poll the side channel before blocking (svfc --spin; lockstep.hpp).
  bool spin = false;
};

/// Nice -20 and mlockall for the calling thread and every thread it starts afterwards: the simulator's share of
/// the CPU beside other load, below svfc's SCHED_FIFO and outside the kernel's RT budget (hil.cpp says why).
/// When the system does not permit it, a warning on stderr and the run continues at normal priority; returns
/// whether it took effect.
bool enter_realtime_priority();

/// The firmware process died or stopped answering (svsim exit code 5).
class DeadPeerError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The CAN interface cannot be opened (svsim exit code 4).
class BusError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Run the scenario over the bus. Throws ConfigError (bad options), DivergenceError, BusError (missing
/// interface, permission), DeadPeerError, and std::runtime_error for anything else.
RunSummary run_hil(const SimConfig& cfg, const Scenario& scenario, const HilOptions& opt, const StepSink& sink = {});

}  // namespace svsim
