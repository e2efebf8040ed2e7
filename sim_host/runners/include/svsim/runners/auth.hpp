// SPDX-License-Identifier: BSD-3-Clause
// Authenticated frames for the simulator's runs (hal/can/secured.hpp): the key and the boot epochs, loaded
// and checked before a run starts, and the simulator's end of the secured frame path (the sensor node and the
// actuator nodes as one SecureLink in the `nodes` role).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "svfc/hal/can/secured.hpp"
#include "svfc/hal/secoc/cmac.hpp"

namespace svsim {

/// Authentication of a bus run: off unless `enabled`.
struct AuthOptions {
  bool enabled = false;
  svfc::hal::secoc::Key key{};
  std::string key_path;              ///< Passed to svfc (--auth-key) by hil.
  std::string firmware_epoch_path;   ///< DIR/svfc.epoch: hil passes it to svfc, which advances it.
  std::uint32_t nodes_epoch = 0;     ///< The simulator's nodes' boot epoch (DIR/svsim.epoch, advanced).
  std::uint32_t firmware_epoch = 0;  ///< In-process runs only: the firmware's (DIR/svfc.epoch, advanced).
};

/// Load the key file and advance the epoch file(s) in `epoch_dir` (svsim.epoch; with `firmware_in_process`
/// also svfc.epoch, which hil leaves to svfc). Throws ConfigError naming the file, the reason and the
/// remedy (permissions, owner, size, content, a missing epoch file: `scripts/auth-provision.sh DIR`).
[[nodiscard]] AuthOptions load_auth(const std::string& key_path, const std::string& epoch_dir,
                                    bool firmware_in_process);

/// The simulator's end: secures what the sensor and actuator nodes send, verifies what they receive, answers
/// and makes sync requests. Also secures the periodic baseline's frames (as the firmware would send them),
/// so the baseline is compared like for like. Inactive (everything passes through) when auth is off.
class NodeAuth {
 public:
  NodeAuth(const AuthOptions& a, bool can_fd);
  NodeAuth(const NodeAuth&) = delete;
  NodeAuth& operator=(const NodeAuth&) = delete;
  [[nodiscard]] bool on() const { return link_.has_value(); }
  /// The wire frames for one frame a node sends (1, or 2 for SENS_PSI_VELOCITY with its SENS_AUTH), in order.
  /// Throws std::logic_error if the link refuses (a bug: the nodes only send codec frames).
  std::size_t secure(const svfc::hal::CanFrame& f, svfc::hal::CanFrame (&out)[2]);
  /// The periodic baseline's command frame as it would travel secured (unchanged when off).
  [[nodiscard]] svfc::hal::CanFrame secure_baseline(const svfc::hal::CanFrame& f);
  /// A frame from the bus: the plain frames for the nodes (0-3) in d; sync answers are then in outbox().
  svfc::Status accept(const svfc::hal::CanFrame& f, svfc::hal::can::SecureLink::Delivery& d);
  /// Sync requests due now, then the pending answers: frames to send, in order.
  std::size_t sync_frames(std::uint64_t now_us, svfc::hal::CanFrame* out, std::size_t capacity);
  [[nodiscard]] bool handshake_done() const { return link_ && link_->synchronised(); }
  [[nodiscard]] const svfc::hal::can::SecureLink* link() const { return link_ ? &*link_ : nullptr; }
  /// summary.json's can.authentication (null when off).
  [[nodiscard]] nlohmann::json json() const;

 private:
  svfc::hal::secoc::HostCmac cmac_, baseline_cmac_;
  std::optional<svfc::hal::can::SecureLink> link_, baseline_link_;
};

/// Counters of a SecureLink as JSON (rejections by reason).
[[nodiscard]] nlohmann::json auth_counters_json(const svfc::hal::can::SecureLink& l);

}  // namespace svsim
