// SPDX-License-Identifier: BSD-3-Clause
// The closed loop in one process: the firmware core at the fixed rate 1/dt on the sampled plant state, the
// plant integrated between control steps with the held command.
#pragma once

#include <functional>

#include "svsim/config/sim_config.hpp"
#include "svsim/runners/auth.hpp"
#include "svsim/nodes/nodes.hpp"
#include "svsim/output/step_record.hpp"
#include "svsim/scenarios/scenario.hpp"

namespace svsim {

enum class Scalar { single, double_ };

struct ClosedLoopOptions {
  double duration_s = 10.0;
  Scalar scalar = Scalar::double_;  ///< float = the board's arithmetic.
  /// Run the firmware application (ControlNode) over an in-process bus with the simulator's nodes: the CAN
  /// codec's quantisation and the node's send logic, exactly as the host-in-the-loop run does, so the two
  /// can be compared frame for frame.
  bool codec = false;
  ActuatorNodeConfig actuator_nodes{};  ///< The emulated actuator nodes (codec runs).
  double bitrate_bit_s = 1e6;           ///< Nominal bitrate for the bus load of codec runs, bit/s.
  /// A CAN FD bus (codec runs): the sensor sample as one SENS_SAMPLE_FD frame with BRS (protocol.hpp).
  bool can_fd = false;
  double data_bitrate_bit_s = 5e6;  ///< CAN FD data-phase bit rate for the bus load, bit/s.
  /// Authenticated frames (codec runs; hal/can/secured.hpp): both ends keyed, the start-up handshake before
  /// step 0, then the same run with secured frames (the trace is unchanged; the bits are not).
  AuthOptions auth{};
  /// Codec runs: every frame of the in-process bus written here in candump -l format (`svsim run --codec
  /// --candump`), stamped with the simulated time from 0 on interface vcan0, so that the file differs from a
  /// lockstep host-in-the-loop run's candump.log in its timestamps only. Empty: none.
  std::string candump_path;
};

/// Called once per control step, in order.
using StepSink = std::function<void(const StepRecord&)>;

/// Run the scenario. Throws DivergenceError (time and state) when the plant leaves its envelope and
/// ConfigError when the controller rejects its configuration.
RunSummary run_closed_loop(const SimConfig& cfg, const Scenario& scenario, const ClosedLoopOptions& opt,
                           const StepSink& sink = {});

/// ConfigError when cfg asks for what the bus's frames cannot carry (svfc::config::check_bus_carries: the
/// first-order hold, and the predicted hold beyond ACT_CRV's fields or with authentication): the codec and
/// host-in-the-loop runners call it first.
void check_bus_carries(const SimConfig& cfg, bool authenticated);

/// The final window of the convergence figure: the last 10 s, or the last third of a shorter run.
void set_final_window(SummaryBuilder& s, double duration_s);

/// The true H Mf at the plant state (what the observer's z2 should converge to).
[[nodiscard]] Vec3 true_hmf(const Plant& plant, double t_s, const State& x);

}  // namespace svsim
