// SPDX-License-Identifier: BSD-3-Clause
// Authenticated svfc frames (AUTOSAR SecOC style, hal/secoc): which frames carry a MAC, where it sits, the
// freshness synchronisation over the bus, and a CanBus decorator that applies all of it to a node that speaks
// plain frames (the firmware's ControlNode). Off by default; on with a pre-shared key (svfc --auth-key,
// svsim --auth-key). hal/secoc/README.md explains the cryptography, the freshness and the threat model;
// docs/model.md section 5 and the DBC describe the secured layouts.
//
// Secured frames (everything the vehicle acts on; FC_STATUS, informational, stays plain):
//
// | frame                     | plain           | secured                                                 |
// | ACT_CMD_* 0x0A0-0x0A4     | 5 bytes         | 8 bytes: [FV | ctr/flags | deflection (3) | MAC (3)]       |
// | ACT_FB_*  0x0B0-0x0B4     | 5 bytes         | 8 bytes, the same layout                                |
// | SENS_* 0x110-0x112        | 3 x 8 bytes     | unchanged, followed by SENS_AUTH 0x114 (8 bytes):        |
// |                           |                 | [FV (2, big-endian) | MAC (6)] over the three payloads    |
// | SENS_SAMPLE_FD 0x113      | 20 bytes (FD)   | 32 bytes: [the 20 bytes | FV (2) | MAC (10)]             |
//
// The actuator and feedback frames keep every signal where it was: the CRC-8 byte becomes the freshness
// byte (the MAC subsumes the CRC: 2^-24 against 2^-8 for a random error) and the MAC fills bytes 5-7. The
// MAC covers the data ID (the CAN ID), bytes 1-4 and the complete 64-bit freshness (kCommandProfile: 8-bit
// truncated freshness, 24-bit MAC, window 32). After verification the receiver gets the plain 5-byte frame
// back (its CRC recomputed), so the codec and every check behind it are unchanged. The sensor sample's
// authenticator covers the three frames' complete payloads in ID order (kSensorSampleProfile: 16-bit FV,
// 48-bit MAC, window 1000 samples); the receiver holds the three frames until their authenticator
// verifies, then delivers them in order. On CAN FD the one sample frame carries its own 80-bit MAC.
//
// Freshness synchronisation (29-bit IDs, so they never collide with the protocol's 11-bit ones; ID =
// kSyncBaseId | kind << 12 | data ID): a receiver without freshness (start-up) or after
// Receiver::kResyncAfterRejections rejections in a row sends SYNC_REQ (kind 1, 8 bytes: a nonce), at most
// once per sync_retry_us; the owner of that data ID answers with the 16-byte sync message as two classic
// frames, SYNC_FV (kind 2, the complete freshness) and SYNC_MAC (kind 3, a 64-bit MAC over the data ID with
// secoc's sync bit, the nonce and that freshness). The receiver accepts an answer to its last two nonces
// only. A receiver's freshness only ever moves forward (a sync that does not advance it is `replayed`).
//   - The nonce is unpredictable and never repeats: the first 8 bytes of CMAC(K, kNonceDataId | data ID ||
//     n) for this node's counter n from its boot epoch. With a counter alone an eavesdropper could request
//     a receiver's future nonce, keep the genuine answer and, after the receiver's next reboot, feed it that
//     old freshness and then replay the frames recorded after it.
//   - The answer carries the sender's last used freshness and consumes none: requests are not
//     authenticated, so if each answer used up a value, forged requests could push the sender beyond its
//     receiver's window at will (32 requests for a command).
//
// Why the commands' window is 32 values (kCommandProfile), not secoc's 255: a forged frame that verifies by
// chance (2^-24 per attempt) moves its receiver up to `window` values ahead of the genuine sender, whose
// frames are then refused as replayed until it passes that value; with 32 that is at most 32 frames of that
// actuator (tens of ms during manoeuvres, 1.6 s at the 20 Hz keepalive floor, while its node holds or goes
// to neutral after its own timeout), and 31 consecutive lost frames are still absorbed without a sync.
// Letting the sender jump ahead on request would cure that, but SYNC_REQ is not authenticated, so any node
// could then push a sender beyond its receiver's window at will; an authenticated request is the proper
// remedy (not built: docs/reliability.md).
//
// No heap, no exceptions; fixed-size state. Costs: one MAC per secured frame sent, one per frame received
// (at most attempts + 1 for a rejected one: secoc.hpp), none for plain frames.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "svfc/hal/can/protocol.hpp"
#include "svfc/hal/can_bus.hpp"
#include "svfc/hal/secoc/secoc.hpp"

namespace svfc::hal::can {

inline constexpr std::uint32_t kSensorAuthId = 0x114;   ///< SENS_AUTH: the classic sample's authenticator.
inline constexpr std::uint8_t kSecuredActuatorLen = 8;  ///< ACT_CMD and ACT_FB with authentication.
inline constexpr std::uint8_t kSensorAuthLen = 8;
inline constexpr std::uint8_t kSecuredSampleFdLen = 32;
/// Commands and position reports: 8-bit truncated freshness, 24-bit MAC, a window of 32 values (see above).
inline constexpr secoc::Profile kCommandProfile{1, 3, 32};
static_assert(secoc::is_valid(kCommandProfile) && secoc::auth_bytes(kCommandProfile) == 4);
/// The CAN FD sample's trailer: 16-bit freshness, 80-bit MAC (20 + 12 = 32, a CAN FD length).
inline constexpr secoc::Profile kSensorSampleFdProfile{2, 10, 1000};
static_assert(secoc::is_valid(kSensorSampleFdProfile));
static_assert(kSensorSampleFdLen + secoc::auth_bytes(kSensorSampleFdProfile) == kSecuredSampleFdLen &&
              is_valid_fd_length(kSecuredSampleFdLen));
static_assert(kActuatorLen - 1 + secoc::auth_bytes(kCommandProfile) == kSecuredActuatorLen,
              "secured command: the CRC byte becomes the freshness byte, the MAC fills the frame");
static_assert(secoc::auth_bytes(secoc::kSensorSampleProfile) == kSensorAuthLen);
static_assert(kSensorAuthId > kSensorSampleFdId && kSensorAuthId < kFirmwareStatusId,
              "the authenticator follows the frames it covers and leaves before FC_STATUS");

/// Freshness synchronisation frames (29-bit IDs).
inline constexpr std::uint32_t kSyncBaseId = 0x18D00000;
/// The CMAC domain of the sync nonces (a data ID no frame uses: bit 29, beside secoc's sync bit 30).
inline constexpr std::uint32_t kNonceDataId = 0x2000'0000U;
enum class SyncKind : std::uint8_t { request = 1, freshness = 2, mac = 3 };
[[nodiscard]] constexpr std::uint32_t sync_id(SyncKind k, std::uint32_t data_id) noexcept {
  return kSyncBaseId | (static_cast<std::uint32_t>(k) << 12U) | (data_id & kMaxStandardId);
}
/// True for a frame in the sync ID range (any kind 1-3, 8 bytes or not: the length is checked on use).
[[nodiscard]] constexpr bool is_sync_frame(const CanFrame& f) noexcept {
  const std::uint32_t kind = (f.id >> 12U) & 0x3U;
  return f.extended && (f.id & ~0x37FFU) == kSyncBaseId && kind >= 1 && kind <= 3;
}
static_assert(sync_id(SyncKind::mac, kMaxStandardId) <= kMaxExtendedId);

/// Which end of the bus a link serves: the firmware (sends commands; receives the sample and the position
/// reports), or the vehicle's nodes (the sensor node and the actuator nodes: the reverse).
enum class LinkRole : std::uint8_t { firmware, nodes };

struct SecureLinkConfig {
  LinkRole role = LinkRole::firmware;
  bool can_fd = false;                   ///< The sample as one SENS_SAMPLE_FD frame (else three frames + SENS_AUTH).
  std::uint32_t epoch = 0;               ///< This node's persisted boot epoch (secoc::next_boot_epoch on Linux); > 0.
  std::uint64_t sync_retry_us = 100000;  ///< Repeat an unanswered SYNC_REQ after this long.
};

/// What a link counts; monotonic, saturating where 32-bit.
struct SecureLinkCounters {
  std::uint64_t protected_frames = 0;         ///< Frames secured on send (SENS_AUTH frames included).
  std::uint64_t verified_frames = 0;          ///< Secured frames (or samples) that verified.
  std::uint64_t sync_requests = 0;            ///< SYNC_REQ sent.
  std::uint64_t sync_answers = 0;             ///< Sync messages sent (each two frames).
  std::uint64_t syncs_accepted = 0;           ///< Sync messages that (re)synchronised a receiver.
  std::uint64_t unauthenticated_dropped = 0;  ///< Sample frames replaced before their authenticator came.
  std::uint64_t sync_answers_dropped = 0;     ///< Requests not answered (the outbox full): they are asked again.
  RejectCounts rejects{};                     ///< Rejected frames (bad_mac, replayed, bad_length, ...).
};

/// The secured frame path of one node: senders for the data IDs it owns, receivers for those it consumes,
/// the sample authenticator's assembly and the sync protocol. Plain data but for the engine reference (which
/// must outlive it and hold the key). Not thread-safe.
class SecureLink {
 public:
  static constexpr std::size_t kMaxChannels = 6;
  static constexpr std::size_t kOutboxFrames = 2 * kMaxChannels;

  /// Invalid configuration (epoch 0) makes every protect()/accept() return invalid_argument.
  SecureLink(secoc::Cmac& cmac, const SecureLinkConfig& cfg) noexcept;

  /// Secure an outgoing frame in place. ACT_CMD (firmware) / ACT_FB (nodes): 5 -> 8 bytes. SENS_SAMPLE_FD
  /// (nodes, CAN FD): 20 -> 32 bytes. SENS_* 0x110-0x112 (nodes, classic): unchanged; the link keeps a copy,
  /// and on 0x112 writes SENS_AUTH over the three into `authenticator` and returns true in `has_authenticator`
  /// (send it right after 0x112). Any other frame: unchanged, ok. ok; bad_length (a secured ID with another
  /// length than the codec's); bad_sequence (0x112 without 0x110 and 0x111 of the same alive counter);
  /// invalid_argument (invalid link); out_of_range (freshness exhausted: nothing to send); not_initialised
  /// (engine without key). On failure the frame must not be sent. Cost: one MAC (three AES blocks for
  /// SENS_AUTH) for a secured frame.
  [[nodiscard]] Status protect(CanFrame& f, CanFrame& authenticator, bool& has_authenticator) noexcept;

  /// Frames delivered by accept(): plain frames, in the order the receiver must see them.
  struct Delivery {
    std::array<CanFrame, 3> frames{};
    std::size_t n = 0;
  };
  /// Take one frame from the bus. ok with d.n frames to hand to the node (0: held for its authenticator,
  /// or a sync frame handled here: send what take_outbox() then returns). Secured frames come back plain
  /// (ACT_* 5 bytes with their CRC, the FD sample 20 bytes); every frame on an ID this node consumes is
  /// verified or refused (the firmware refuses the other bus format's sample frames: the classic ones on
  /// CAN FD, SENS_SAMPLE_FD on classic CAN); the rest (its own IDs, FC_STATUS, unknown IDs, error frames)
  /// passes through unchanged for the node to judge. Rejections (counted, nothing changes): bad_format,
  /// bad_length, bad_mac, replayed, bad_sequence (SENS_AUTH without its three frames). O(1) plus the MACs.
  [[nodiscard]] Status accept(const CanFrame& f, Delivery& d) noexcept;

  /// SYNC_REQ frames due at `now_us` (receivers without freshness or after repeated rejections, each at most
  /// once per sync_retry_us) written to out[0..return). O(channels).
  std::size_t sync_requests(std::uint64_t now_us, CanFrame* out, std::size_t capacity) noexcept;
  /// Move the pending sync answers to out[0..return) (in order). O(frames).
  std::size_t take_outbox(CanFrame* out, std::size_t capacity) noexcept;

  /// Every receiver of this node has a freshness value (and does not ask for a sync).
  [[nodiscard]] bool synchronised() const noexcept;
  /// Every sender of this node has answered at least one sync request (the peer's receivers have been offered
  /// their freshness): with synchronised(), the start-up handshake is complete on this side.
  [[nodiscard]] bool answered_all() const noexcept;
  [[nodiscard]] const SecureLinkCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] bool valid() const noexcept { return valid_; }
  /// The data ID of the sample's authenticated frame: 0x113 (CAN FD) or SENS_AUTH 0x114.
  [[nodiscard]] std::uint32_t sample_data_id() const noexcept {
    return cfg_.can_fd ? kSensorSampleFdId : kSensorAuthId;
  }

 private:
  struct Rx {
    bool has_nonce = false;  ///< `nonce` was sent (an answer to it that comes again is a replay).
    bool has_previous = false;
    std::uint64_t last_request_us = 0;
    std::array<std::uint8_t, 8> nonce{}, previous{};  ///< The last two nonces sent.
    bool have_freshness_part = false;                 ///< SYNC_FV received, waiting for SYNC_MAC.
    std::array<std::uint8_t, 8> freshness_part{};
  };
  [[nodiscard]] int tx_index(std::uint32_t data_id) const noexcept;
  [[nodiscard]] int rx_index(std::uint32_t data_id) const noexcept;
  Status reject(Status s) noexcept;
  Status on_sync(const CanFrame& f) noexcept;
  Status accept_report(const CanFrame& f, std::size_t rx, Delivery& d) noexcept;
  Status accept_authenticator(const CanFrame& f, std::size_t rx, Delivery& d) noexcept;

  secoc::Cmac& cmac_;
  SecureLinkConfig cfg_;
  bool valid_;
  std::array<std::uint32_t, kMaxChannels> tx_ids_{}, rx_ids_{};
  std::size_t n_tx_ = 0, n_rx_ = 0;
  std::array<secoc::Sender, kMaxChannels> tx_;
  std::array<secoc::Receiver, kMaxChannels> rx_;
  std::array<bool, kMaxChannels> answered_{};
  std::array<Rx, kMaxChannels> rx_state_{};
  secoc::FreshnessCounter nonces_;
  /// The classic sample: the three frames as sent (nodes) or as received and held (firmware).
  std::array<CanFrame, 3> sample_{};
  std::array<bool, 3> have_sample_{};
  std::array<CanFrame, kOutboxFrames> outbox_{};
  std::size_t outbox_n_ = 0;
  SecureLinkCounters counters_{};
};

/// A CanBus that secures what a plain node sends and verifies what it receives, through a SecureLink (or
/// passes everything through unchanged when the link is null: authentication off). Sync requests and
/// answers are sent by service() and receive(). It logs the frames it put on the wire for the node (up to
/// kWireLog since clear_wire_log()), which is what a lockstep acknowledgement names. An observer, when set,
/// sees every frame taken from the lower bus, before any verification. Costs as SecureLink; no heap.
class SecuredBus final : public CanBus {
 public:
  static constexpr std::size_t kWireLog = 16;
  using Observer = void (*)(void* context, const CanFrame& wire);

  SecuredBus(CanBus& lower, SecureLink* link) noexcept : lower_(lower), link_(link) {}

  /// Secure and send (the SENS_AUTH frame right after its 0x112, with the same deadline). Errors of
  /// SecureLink::protect() (nothing sent) and of the lower bus.
  [[nodiscard]] Status send(const CanFrame& frame, std::uint64_t tx_deadline_us) noexcept override;
  using CanBus::send;
  /// The next plain frame for the node; frames rejected by the link, held, or used for the sync protocol are
  /// consumed here (sync answers are sent at once). Errors of the lower bus; would_block when nothing is left.
  [[nodiscard]] Status receive(CanFrame& out) noexcept override;
  [[nodiscard]] Status set_filters(const CanFilter* filters, std::size_t n) noexcept override {
    return lower_.set_filters(filters, n);
  }
  [[nodiscard]] Status wait_readable(std::uint32_t timeout_us) noexcept override {
    return pending_n_ > 0 ? Status::ok : lower_.wait_readable(timeout_us);
  }
  [[nodiscard]] std::uint64_t now_us() const noexcept override { return lower_.now_us(); }
  [[nodiscard]] BusCounters counters() const noexcept override { return lower_.counters(); }

  /// Send the sync requests due now and any pending answers. Returns the frames sent. O(channels).
  std::size_t service() noexcept;
  void set_observer(Observer o, void* context) noexcept {
    observer_ = o;
    observer_context_ = context;
  }
  void clear_wire_log() noexcept { wire_n_ = 0; }
  [[nodiscard]] const CanFrame* wire_log() const noexcept { return wire_.data(); }
  [[nodiscard]] std::size_t wire_log_count() const noexcept { return wire_n_; }
  [[nodiscard]] SecureLink* link() const noexcept { return link_; }

 private:
  void flush_outbox() noexcept;
  void log(const CanFrame& f) noexcept {
    if (wire_n_ < wire_.size()) wire_[wire_n_++] = f;
  }

  CanBus& lower_;
  SecureLink* link_;
  Observer observer_ = nullptr;
  void* observer_context_ = nullptr;
  std::array<CanFrame, 3> pending_{};
  std::size_t pending_n_ = 0, pending_next_ = 0;
  std::array<CanFrame, kWireLog> wire_{};
  std::size_t wire_n_ = 0;
};

}  // namespace svfc::hal::can
