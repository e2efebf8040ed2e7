// SPDX-License-Identifier: BSD-3-Clause
// SecOC-style authentication of CAN PDUs (after AUTOSAR SWS SecOC and its freshness value manager):
// a truncated AES-128-CMAC over the data ID, the payload and a 64-bit freshness value that never repeats,
// so that a forged, altered or replayed frame is refused. hal/secoc/README.md has the design, the frame
// layouts this project uses (actuator commands, sensor samples on classic CAN and CAN FD, freshness sync)
// and the measured costs.
//
// What is authenticated (DataToAuthenticator, AUTOSAR SWS_SecOC_00031 ordering):
//     data_id (4 bytes, big-endian) || payload segments, in order || freshness (8 bytes, big-endian)
// and what a secured PDU carries after its payload (the "trailer", auth_bytes(profile) bytes):
//     freshness, truncated to its least significant `freshness_bytes` (big-endian)
//     || MAC, truncated to its most significant `mac_bytes` (NIST SP 800-38B Sec. 5.5 truncation).
//
// Freshness (README.md "Freshness"): each Sender counts a 64-bit value per data ID that only increases;
// it starts at `epoch << 32`, where the epoch is a boot counter the node persists and increments before it
// sends anything (the board: its secure storage; Linux: svfc/hal/secoc/key_file.hpp next_boot_epoch()),
// so no (key, data ID, freshness) ever repeats. Each Receiver reconstructs the full value from the
// truncated one as the smallest value above its last accepted one with those low bits (plus further
// candidates one modulus apart, up to kMaxVerifyAttempts, while within the window), verifies the MAC,
// and only then advances. It resynchronises through authenticated freshness sync messages that carry the
// full value (sync_message() / accept_sync()).
//
// Rejections use svfc::Status: bad_mac (not authentic under any acceptable freshness) and replayed
// (authentic but not fresh: a replay, a duplicate, a value outside the window, or a receiver that has no
// freshness yet). Errors of use: invalid_argument, not_initialised (engine without key), out_of_range
// (the sender's freshness is exhausted).
//
// No heap, no exceptions, no RTTI; every object is caller-owned and keeps a reference to its Cmac engine
// (which must outlive it) and no pointer to any buffer passed in. Not reentrant: see svfc::hal::secoc::Cmac.
// Cost: one AES block per 16 bytes of DataToAuthenticator (an 8-byte actuator frame: 16 bytes, one block)
// per MAC computed; protect() computes one MAC, verify() one for a genuine frame (at most
// attempts(profile) + 1 for a rejected one). Stack (Cortex-M7, -fstack-usage): at most about 360 bytes,
// Receiver::verify() down to the AES block. Measured costs: README.md "Cost".
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>

#include "svfc/hal/can_frame.hpp"
#include "svfc/hal/secoc/cmac.hpp"
#include "svfc/status.hpp"

namespace svfc::hal::secoc {

// ---- Data IDs --------------------------------------------------------------------------------------

/// Data ID bit for a 29-bit (extended) CAN ID, so that base ID 0x123 and extended ID 0x123 differ.
inline constexpr std::uint32_t kExtendedDataId = 0x8000'0000U;
/// Data ID bit of a data ID's freshness sync messages (never a PDU's own data ID).
inline constexpr std::uint32_t kSyncDataId = 0x4000'0000U;

/// The data ID of a frame: its CAN ID, with kExtendedDataId for an extended ID. O(1).
[[nodiscard]] constexpr std::uint32_t data_id_of(const CanFrame& f) noexcept {
  return f.extended ? (f.id | kExtendedDataId) : f.id;
}
/// A data ID a Sender/Receiver accepts: a base or extended CAN ID, the sync bit clear.
[[nodiscard]] constexpr bool is_valid_data_id(std::uint32_t data_id) noexcept {
  return (data_id & kSyncDataId) == 0 &&
         (data_id & ~kExtendedDataId) <= ((data_id & kExtendedDataId) != 0 ? kMaxExtendedId : kMaxStandardId);
}

// ---- Profiles: the byte budget ---------------------------------------------------------------------

inline constexpr std::size_t kMinMacBytes = 3;          ///< 24 bits: the shortest MAC this module produces.
inline constexpr std::size_t kMaxFreshnessBytes = 8;    ///< The complete 64-bit freshness.
inline constexpr std::uint64_t kMaxVerifyAttempts = 4;  ///< Forward candidates verify() may try.
inline constexpr std::uint64_t kUnboundedWindow = std::numeric_limits<std::uint64_t>::max();

/// How a secured PDU of one data ID is laid out and accepted. Plain data.
struct Profile {
  std::uint8_t freshness_bytes = 1;  ///< Truncated freshness on the wire (least significant bytes): 1..8.
  std::uint8_t mac_bytes = 3;        ///< Truncated MAC on the wire (most significant bytes): 3..16.
  /// Acceptance window: a freshness F is accepted only when last < F <= last + window. With a truncated
  /// freshness of b bits, window <= kMaxVerifyAttempts * 2^b (each further 2^b costs one more MAC).
  std::uint64_t window = 255;
};

/// Bytes a profile appends to a payload: the truncated freshness and the truncated MAC. O(1).
[[nodiscard]] constexpr std::size_t auth_bytes(const Profile& p) noexcept {
  return static_cast<std::size_t>(p.freshness_bytes) + p.mac_bytes;
}
/// MACs a genuine frame may cost the receiver: ceil(window / 2^b), b = 8 * freshness_bytes (1 for b = 64).
[[nodiscard]] constexpr std::uint64_t attempts(const Profile& p) noexcept {
  if (p.freshness_bytes >= kMaxFreshnessBytes || p.freshness_bytes == 0) return 1;
  const unsigned bits = 8U * p.freshness_bytes;  // a power-of-two modulus: no 64-bit division on the board
  return (p.window >> bits) + ((p.window & ((std::uint64_t{1} << bits) - 1U)) != 0 ? 1 : 0);
}
/// The profile's fields are within their documented ranges. O(1).
[[nodiscard]] constexpr bool is_valid(const Profile& p) noexcept {
  return p.freshness_bytes >= 1 && p.freshness_bytes <= kMaxFreshnessBytes && p.mac_bytes >= kMinMacBytes &&
         p.mac_bytes <= kMacBytes && p.window >= 1 && attempts(p) <= kMaxVerifyAttempts;
}

/// A 4-byte payload + 1 byte freshness + 24-bit MAC = a full classic frame. Window 255: up to 255 consecutive
/// lost frames are absorbed with one MAC per frame. (The secured ACT_CMD is hal/can/secured.hpp's
/// kCommandProfile: its freshness byte takes the CRC's place.)
inline constexpr Profile kActuatorProfile{1, 3, 255};
/// A 3-byte payload + 1 byte freshness + 32-bit MAC = a full classic frame.
inline constexpr Profile kActuatorProfileWithoutCrc{1, 4, 255};
/// Sensor sample authenticator (README.md): 16-bit freshness + 48-bit MAC over the sample's three frames,
/// as an 8-byte classic frame of its own or as the tail of one 32-byte CAN FD frame. Window 1000 samples
/// (1 s at 1 kHz), one MAC per sample.
inline constexpr Profile kSensorSampleProfile{2, 6, 1000};
/// Freshness sync message: the complete freshness and a 64-bit MAC; any advance is accepted.
inline constexpr Profile kSyncProfile{8, 8, kUnboundedWindow};
inline constexpr std::size_t kSyncMessageBytes = 16;

static_assert(is_valid(kActuatorProfile) && is_valid(kActuatorProfileWithoutCrc) && is_valid(kSensorSampleProfile) &&
              is_valid(kSyncProfile));
static_assert(4 + auth_bytes(kActuatorProfile) == kClassicMaxData, "secured actuator command: one classic frame");
static_assert(3 + auth_bytes(kActuatorProfileWithoutCrc) == kClassicMaxData);
static_assert(auth_bytes(kSensorSampleProfile) == kClassicMaxData, "sample authenticator: one classic frame");
static_assert(3 * kClassicMaxData + auth_bytes(kSensorSampleProfile) == 32 && is_valid_fd_length(32),
              "CAN FD: the three sensor payloads and the authenticator in one 32-byte frame");
static_assert(auth_bytes(kSyncProfile) == kSyncMessageBytes && is_valid_fd_length(kSyncMessageBytes));

// ---- Stateless primitives --------------------------------------------------------------------------

/// A piece of the authenticated payload (e.g. one of the three frames of a sensor sample). Not owned.
struct Segment {
  const std::uint8_t* data = nullptr;
  std::size_t len = 0;
};

/// The complete 16-byte CMAC of DataToAuthenticator = data_id || segments[0..n) || freshness.
/// ok; invalid_argument (segments null with n > 0, or a segment null with len > 0); not_initialised (the
/// engine has no key); io_error (backend failure). Cost: ceil((12 + sum of lengths) / 16) AES blocks.
[[nodiscard]] Status authenticator_mac(Cmac& cmac, std::uint32_t data_id, const Segment* segments, std::size_t n,
                                       std::uint64_t freshness, Mac& mac) noexcept;

/// Write the trailer of a secured PDU for `freshness` into out[0 .. auth_bytes(p)): truncated freshness,
/// then truncated MAC. The caller owns the freshness (use a Sender to have it managed). ok;
/// invalid_argument (invalid profile, out null, out_capacity < auth_bytes(p), bad segments); the errors of
/// authenticator_mac(). Nothing is written on failure. Cost: authenticator_mac().
[[nodiscard]] Status authenticate(Cmac& cmac, const Profile& p, std::uint32_t data_id, const Segment* segments,
                                  std::size_t n, std::uint64_t freshness, std::uint8_t* out,
                                  std::size_t out_capacity) noexcept;
/// The same for one contiguous payload.
[[nodiscard]] Status authenticate(Cmac& cmac, const Profile& p, std::uint32_t data_id, const std::uint8_t* payload,
                                  std::size_t len, std::uint64_t freshness, std::uint8_t* out,
                                  std::size_t out_capacity) noexcept;

/// Check a truncated MAC (`mac`, p.mac_bytes bytes) for one complete freshness value, comparing in constant
/// time. ok; bad_mac; invalid_argument (invalid profile, mac null, bad segments); the errors of
/// authenticator_mac(). Cost: authenticator_mac(). Freshness policy is the caller's (use a Receiver).
[[nodiscard]] Status check_mac(Cmac& cmac, const Profile& p, std::uint32_t data_id, const Segment* segments,
                               std::size_t n, std::uint64_t freshness, const std::uint8_t* mac) noexcept;

// ---- Freshness value management --------------------------------------------------------------------

/// The sender's freshness for one data ID: strictly increasing, never past its limit. Plain data.
class FreshnessCounter {
 public:
  /// Values handed out: last_used + 1, ..., limit.
  constexpr FreshnessCounter(std::uint64_t last_used, std::uint64_t limit) noexcept
      : last_used_(last_used), limit_(limit) {}
  /// The range of one boot: (epoch << 32, (epoch << 32) | 0xFFFFFFFF]: 2^32 - 1 values (49 days at 1 kHz),
  /// disjoint from every other epoch's. The epoch must be a persisted boot counter incremented before
  /// use (README.md "Freshness"); 0 is the unprovisioned value and should not be used.
  [[nodiscard]] static constexpr FreshnessCounter for_epoch(std::uint32_t epoch) noexcept {
    const std::uint64_t base = static_cast<std::uint64_t>(epoch) << 32U;
    return FreshnessCounter(base, base | 0xFFFF'FFFFU);
  }
  /// Take the next value. ok; out_of_range (exhausted: nothing handed out; a new epoch or key is due). O(1).
  [[nodiscard]] Status next(std::uint64_t& freshness) noexcept {
    if (last_used_ >= limit_) return Status::out_of_range;
    freshness = ++last_used_;
    return Status::ok;
  }
  [[nodiscard]] constexpr std::uint64_t last_used() const noexcept { return last_used_; }
  [[nodiscard]] constexpr std::uint64_t remaining() const noexcept {
    return limit_ > last_used_ ? limit_ - last_used_ : 0;
  }

 private:
  std::uint64_t last_used_;
  std::uint64_t limit_;
};

/// The receiver's freshness for one data ID: the last accepted value and the reconstruction of a truncated
/// one. Plain data; Receiver uses it, and it is usable alone with check_mac().
class FreshnessWindow {
 public:
  /// Complete freshness values to try for a received truncated one.
  struct Candidates {
    std::uint64_t forward[kMaxVerifyAttempts] = {};  ///< In the window, ascending: accept the first that verifies.
    std::uint8_t forward_count = 0;
    /// The value to try when no forward one verifies, to tell a replay (authentic, not fresh) from a forgery:
    /// the newest value <= last with the received low bits, or (complete freshness) the value itself.
    bool has_stale = false;
    std::uint64_t stale = 0;
  };

  /// Not synchronised: last() = 0 until accept() (from a sync or restore()).
  constexpr FreshnessWindow() noexcept = default;

  /// Candidates for the truncated freshness `truncated` (its low 8 * p.freshness_bytes bits are used).
  /// O(kMaxVerifyAttempts). The profile must be valid.
  [[nodiscard]] Candidates reconstruct(const Profile& p, std::uint64_t truncated) const noexcept;
  /// Accept `freshness` (> last(), or any value while not synchronised): last() = freshness, and the values
  /// skipped since the previous one are added to lost(). A value <= last() of a synchronised window is ignored.
  void accept(std::uint64_t freshness) noexcept;
  [[nodiscard]] constexpr std::uint64_t last() const noexcept { return last_; }
  [[nodiscard]] constexpr bool synchronised() const noexcept { return synchronised_; }
  /// Freshness values skipped between accepted ones (lost or never sent frames), saturating.
  [[nodiscard]] constexpr std::uint64_t lost() const noexcept { return lost_; }

 private:
  std::uint64_t last_ = 0;
  std::uint64_t lost_ = 0;
  bool synchronised_ = false;
};

// ---- One direction of one data ID ------------------------------------------------------------------

/// Secures the PDUs of one data ID. Holds the freshness counter (by value) and a reference to the engine.
class Sender {
 public:
  /// The data ID and profile are checked here; an invalid one makes every call return invalid_argument.
  Sender(Cmac& cmac, std::uint32_t data_id, const Profile& profile, const FreshnessCounter& freshness) noexcept;

  /// Secure a PDU in place: buf[0, len) is the payload; the trailer is written at buf[len, len + auth_bytes)
  /// and secured_len = len + auth_bytes. One freshness value is consumed (also when the caller then fails
  /// to send the frame: a value is never used twice). ok; invalid_argument (invalid data ID or profile,
  /// buf null, len + auth_bytes > capacity); out_of_range (freshness exhausted); not_initialised (engine
  /// without key); io_error. On failure buf and secured_len are untouched and no freshness is consumed.
  /// Cost: one MAC.
  [[nodiscard]] Status protect(std::uint8_t* buf, std::size_t len, std::size_t capacity,
                               std::size_t& secured_len) noexcept;
  /// Secure a frame in place: the trailer is appended to f.data and f.len grows by auth_bytes. The frame's
  /// data ID must be this sender's and the result must fit: <= 8 bytes (classic) or a valid CAN FD length
  /// (pad the payload first). invalid_argument otherwise, also for an error or remote frame; else protect().
  [[nodiscard]] Status protect(CanFrame& f) noexcept;
  /// Detached trailer over several segments (the sensor sample authenticator): out[0, auth_bytes).
  /// Errors and cost as protect(); invalid_argument when out_capacity < auth_bytes or the segments are bad.
  [[nodiscard]] Status authenticate(const Segment* segments, std::size_t n, std::uint8_t* out,
                                    std::size_t out_capacity) noexcept;
  /// A freshness sync message (kSyncMessageBytes: complete freshness, big-endian, then a 64-bit MAC over
  /// data_id | kSyncDataId, the challenge and that freshness). It consumes one freshness value. `challenge`
  /// is the receiver's nonce from its sync request (challenge_len 0 for a periodic, unsolicited sync); it
  /// is authenticated, not copied into the message. Errors as protect(). Cost: one MAC.
  [[nodiscard]] Status sync_message(const std::uint8_t* challenge, std::size_t challenge_len,
                                    std::uint8_t (&out)[kSyncMessageBytes]) noexcept;

  [[nodiscard]] std::uint32_t data_id() const noexcept { return data_id_; }
  [[nodiscard]] const Profile& profile() const noexcept { return profile_; }
  [[nodiscard]] const FreshnessCounter& freshness() const noexcept { return freshness_; }

 private:
  [[nodiscard]] Status secure(const Segment* segments, std::size_t n, std::uint8_t* out) noexcept;

  Cmac& cmac_;
  std::uint32_t data_id_;
  Profile profile_;
  FreshnessCounter freshness_;
  bool valid_;
};

/// What a Receiver counts; monotonic, saturating.
struct ReceiverCounters {
  std::uint32_t accepted = 0;
  std::uint32_t bad_mac = 0;
  std::uint32_t replayed = 0;
  std::uint32_t syncs = 0;  ///< Sync messages accepted.
};

/// Verifies the secured PDUs of one data ID and keeps its freshness window.
class Receiver {
 public:
  /// Consecutive rejections after which needs_sync() asks the application for a sync.
  static constexpr std::uint32_t kResyncAfterRejections = 4;

  /// Starts not synchronised: every PDU is `replayed` until a challenged sync (or restore()).
  Receiver(Cmac& cmac, std::uint32_t data_id, const Profile& profile) noexcept;

  /// Verify a secured PDU buf[0, secured_len) (payload, then the trailer); on ok, payload_len =
  /// secured_len - auth_bytes and the freshness advances. ok; replayed (authentic but not fresh, or not
  /// synchronised); bad_mac (not authentic for any acceptable freshness); bad_length (secured_len <
  /// auth_bytes); invalid_argument (invalid data ID or profile, buf null); not_initialised; io_error.
  /// Nothing changes on failure but the counters. Cost: one MAC for a genuine frame; at most attempts(p) + 1
  /// for a rejected one (none when not synchronised).
  [[nodiscard]] Status verify(const std::uint8_t* buf, std::size_t secured_len, std::size_t& payload_len) noexcept;
  /// Verify a frame in place; on ok the trailer is removed (zeroed, f.len shrinks by auth_bytes).
  /// bad_format (error or remote frame); unknown_id (another data ID); then as verify() above.
  [[nodiscard]] Status verify(CanFrame& f) noexcept;
  /// Verify a detached trailer (auth_bytes) over several segments (the sensor sample authenticator).
  /// bad_length (trailer_len != auth_bytes); invalid_argument (bad segments); then as verify() above.
  [[nodiscard]] Status verify(const Segment* segments, std::size_t n, const std::uint8_t* trailer,
                              std::size_t trailer_len) noexcept;

  /// Accept a sync message (Sender::sync_message()) for `challenge` (the nonce of this receiver's pending
  /// request, or none: challenge_len 0). ok (last() = its freshness, synchronised); bad_mac; replayed (its
  /// freshness does not advance, or it carries no challenge while this receiver is not synchronised: an
  /// unchallenged sync can be an old one replayed); bad_length (len != kSyncMessageBytes);
  /// invalid_argument. The window does not limit a sync. A challenged sync naming exactly last() while
  /// needs_sync() is ok without advancing: the sender is where this receiver is, and the rejections that
  /// made it ask were not the sender's (it clears them). Cost: one MAC.
  [[nodiscard]] Status accept_sync(const std::uint8_t* msg, std::size_t len, const std::uint8_t* challenge,
                                   std::size_t challenge_len) noexcept;

  /// Trust a persisted last accepted freshness (a receiver that keeps its state across resets): synchronised.
  void restore(std::uint64_t last_accepted) noexcept { window_.accept(last_accepted); }

  [[nodiscard]] bool synchronised() const noexcept { return window_.synchronised(); }
  /// Not synchronised, or kResyncAfterRejections consecutive rejections: request a (challenged) sync.
  [[nodiscard]] bool needs_sync() const noexcept {
    return !window_.synchronised() || consecutive_rejections_ >= kResyncAfterRejections;
  }
  [[nodiscard]] std::uint64_t last_freshness() const noexcept { return window_.last(); }
  [[nodiscard]] std::uint64_t lost() const noexcept { return window_.lost(); }
  [[nodiscard]] std::uint32_t consecutive_rejections() const noexcept { return consecutive_rejections_; }
  [[nodiscard]] const ReceiverCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] std::uint32_t data_id() const noexcept { return data_id_; }
  [[nodiscard]] const Profile& profile() const noexcept { return profile_; }

 private:
  [[nodiscard]] Status check(const Segment* segments, std::size_t n, const std::uint8_t* trailer) noexcept;
  Status reject(Status s) noexcept;

  Cmac& cmac_;
  std::uint32_t data_id_;
  Profile profile_;
  FreshnessWindow window_;
  ReceiverCounters counters_;
  std::uint32_t consecutive_rejections_ = 0;
  bool valid_;
};

}  // namespace svfc::hal::secoc
