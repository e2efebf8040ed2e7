// SPDX-License-Identifier: BSD-3-Clause
#include "svfc/hal/secoc/secoc.hpp"

namespace svfc::hal::secoc {
namespace {

/// The low `bytes` bytes of v, big-endian (32-bit halves: no 64-bit shifts on a 32-bit core).
void put_be(std::uint8_t* out, std::uint64_t v, std::size_t bytes) noexcept {
  auto lo = static_cast<std::uint32_t>(v);
  auto hi = static_cast<std::uint32_t>(v >> 32U);
  for (std::size_t i = bytes; i > 0; --i) {
    out[i - 1] = static_cast<std::uint8_t>(lo);
    lo = (lo >> 8U) | (hi << 24U);
    hi >>= 8U;
  }
}
std::uint64_t get_be(const std::uint8_t* in, std::size_t bytes) noexcept {
  std::uint32_t lo = 0, hi = 0;
  for (std::size_t i = 0; i < bytes; ++i) {
    hi = (hi << 8U) | (lo >> 24U);
    lo = (lo << 8U) | in[i];
  }
  return (static_cast<std::uint64_t>(hi) << 32U) | lo;
}

bool segments_ok(const Segment* segments, std::size_t n) noexcept {
  if (n > 0 && segments == nullptr) return false;
  for (std::size_t i = 0; i < n; ++i) {
    if (segments[i].data == nullptr && segments[i].len > 0) return false;
  }
  return true;
}

/// Constant-time equality of n bytes (no early exit on the first difference).
bool equal_ct(const std::uint8_t* a, const std::uint8_t* b, std::size_t n) noexcept {
  unsigned diff = 0;
  for (std::size_t i = 0; i < n; ++i) diff |= static_cast<unsigned>(a[i] ^ b[i]);
  return diff == 0;
}

std::uint32_t saturating_inc(std::uint32_t v) noexcept { return v == 0xFFFF'FFFFU ? v : v + 1U; }

/// The trailer for a valid profile (no argument checks: the callers made them).
Status write_trailer(Cmac& cmac, const Profile& p, std::uint32_t data_id, const Segment* segments, std::size_t n,
                     std::uint64_t freshness, std::uint8_t* out) noexcept;
/// The MAC check for a valid profile (no argument checks).
Status compare_mac(Cmac& cmac, const Profile& p, std::uint32_t data_id, const Segment* segments, std::size_t n,
                   std::uint64_t freshness, const std::uint8_t* mac) noexcept;

}  // namespace

Status authenticator_mac(Cmac& cmac, std::uint32_t data_id, const Segment* segments, std::size_t n,
                         std::uint64_t freshness, Mac& mac) noexcept {
  if (!segments_ok(segments, n)) return Status::invalid_argument;
  std::uint8_t id_bytes[4];
  std::uint8_t fv_bytes[8];
  put_be(id_bytes, data_id, sizeof id_bytes);
  put_be(fv_bytes, freshness, sizeof fv_bytes);
  Status s = cmac.begin();
  if (s == Status::ok) s = cmac.update(id_bytes, sizeof id_bytes);
  for (std::size_t i = 0; i < n && s == Status::ok; ++i) s = cmac.update(segments[i].data, segments[i].len);
  if (s == Status::ok) s = cmac.update(fv_bytes, sizeof fv_bytes);
  if (s == Status::ok) s = cmac.finish(mac);
  return s;
}

namespace {

Status write_trailer(Cmac& cmac, const Profile& p, std::uint32_t data_id, const Segment* segments, std::size_t n,
                     std::uint64_t freshness, std::uint8_t* out) noexcept {
  Mac mac{};
  const Status s = authenticator_mac(cmac, data_id, segments, n, freshness, mac);
  if (s == Status::ok) {
    put_be(out, freshness, p.freshness_bytes);  // the low bytes of the value, big-endian
    for (std::size_t i = 0; i < p.mac_bytes; ++i) out[p.freshness_bytes + i] = mac[i];
  }
  return s;  // (the tag is no secret: it goes on the bus, truncated; nothing to zero)
}

Status compare_mac(Cmac& cmac, const Profile& p, std::uint32_t data_id, const Segment* segments, std::size_t n,
                   std::uint64_t freshness, const std::uint8_t* mac) noexcept {
  Mac expected{};
  const Status s = authenticator_mac(cmac, data_id, segments, n, freshness, expected);
  if (s != Status::ok) return s;
  return equal_ct(expected.data(), mac, p.mac_bytes) ? Status::ok : Status::bad_mac;
}

}  // namespace

Status authenticate(Cmac& cmac, const Profile& p, std::uint32_t data_id, const Segment* segments, std::size_t n,
                    std::uint64_t freshness, std::uint8_t* out, std::size_t out_capacity) noexcept {
  if (!is_valid(p) || out == nullptr || out_capacity < auth_bytes(p)) return Status::invalid_argument;
  return write_trailer(cmac, p, data_id, segments, n, freshness, out);
}

Status authenticate(Cmac& cmac, const Profile& p, std::uint32_t data_id, const std::uint8_t* payload, std::size_t len,
                    std::uint64_t freshness, std::uint8_t* out, std::size_t out_capacity) noexcept {
  const Segment seg{payload, len};
  return authenticate(cmac, p, data_id, &seg, 1, freshness, out, out_capacity);
}

Status check_mac(Cmac& cmac, const Profile& p, std::uint32_t data_id, const Segment* segments, std::size_t n,
                 std::uint64_t freshness, const std::uint8_t* mac) noexcept {
  if (!is_valid(p) || mac == nullptr) return Status::invalid_argument;
  return compare_mac(cmac, p, data_id, segments, n, freshness, mac);
}

// ---- FreshnessWindow -------------------------------------------------------------------------------

FreshnessWindow::Candidates FreshnessWindow::reconstruct(const Profile& p, std::uint64_t truncated) const noexcept {
  Candidates c;
  if (p.freshness_bytes >= kMaxFreshnessBytes) {  // the complete value travels: no reconstruction
    if (truncated > last_ && truncated - last_ <= p.window) {
      c.forward[0] = truncated;
      c.forward_count = 1;
    } else {
      c.has_stale = true;
      c.stale = truncated;
    }
    return c;
  }
  const unsigned bits = 8U * p.freshness_bytes;
  const std::uint64_t modulus = std::uint64_t{1} << bits;
  // The smallest value above last with these low bits: last + d, d in [1, modulus].
  std::uint64_t d = (truncated - last_) & (modulus - 1U);
  if (d == 0) d = modulus;
  for (std::uint64_t k = 0; k < kMaxVerifyAttempts; ++k) {
    const std::uint64_t ahead = d + k * modulus;  // no overflow: modulus <= 2^56
    if (ahead > p.window || ahead > std::numeric_limits<std::uint64_t>::max() - last_) break;
    c.forward[c.forward_count++] = last_ + ahead;
  }
  // The newest value <= last with these low bits (last + d - modulus), when it exists.
  if (last_ >= modulus - d) {
    c.has_stale = true;
    c.stale = last_ - (modulus - d);
  }
  return c;
}

void FreshnessWindow::accept(std::uint64_t freshness) noexcept {
  if (synchronised_) {
    if (freshness <= last_) return;
    const std::uint64_t skipped = freshness - last_ - 1U;
    lost_ = skipped > std::numeric_limits<std::uint64_t>::max() - lost_ ? std::numeric_limits<std::uint64_t>::max()
                                                                        : lost_ + skipped;
  }
  last_ = freshness;
  synchronised_ = true;
}

// ---- Sender ----------------------------------------------------------------------------------------

Sender::Sender(Cmac& cmac, std::uint32_t data_id, const Profile& profile, const FreshnessCounter& freshness) noexcept
    : cmac_(cmac),
      data_id_(data_id),
      profile_(profile),
      freshness_(freshness),
      valid_(is_valid_data_id(data_id) && is_valid(profile)) {}

Status Sender::secure(const Segment* segments, std::size_t n, std::uint8_t* out) noexcept {
  if (!cmac_.has_key()) return Status::not_initialised;
  FreshnessCounter next = freshness_;
  std::uint64_t fv = 0;
  Status s = next.next(fv);
  if (s != Status::ok) return s;
  std::uint8_t trailer[kMacBytes + kMaxFreshnessBytes];
  s = write_trailer(cmac_, profile_, data_id_, segments, n, fv, trailer);
  if (s == Status::ok) {
    for (std::size_t i = 0; i < auth_bytes(profile_); ++i) out[i] = trailer[i];
    freshness_ = next;
  }
  return s;
}

Status Sender::protect(std::uint8_t* buf, std::size_t len, std::size_t capacity, std::size_t& secured_len) noexcept {
  if (!valid_ || buf == nullptr || capacity < auth_bytes(profile_) || len > capacity - auth_bytes(profile_))
    return Status::invalid_argument;
  const Segment seg{buf, len};
  const Status s = secure(&seg, 1, buf + len);
  if (s == Status::ok) secured_len = len + auth_bytes(profile_);
  return s;
}

Status Sender::protect(CanFrame& f) noexcept {
  if (f.error || f.rtr || data_id_of(f) != data_id_) return Status::invalid_argument;
  const std::size_t secured = static_cast<std::size_t>(f.len) + auth_bytes(profile_);
  if (f.fd ? !is_valid_fd_length(secured) || secured > kFdMaxData : secured > kClassicMaxData)
    return Status::invalid_argument;
  std::size_t out_len = 0;
  const Status s = protect(f.data.data(), f.len, f.data.size(), out_len);
  if (s == Status::ok) f.len = static_cast<std::uint8_t>(out_len);
  return s;
}

Status Sender::authenticate(const Segment* segments, std::size_t n, std::uint8_t* out,
                            std::size_t out_capacity) noexcept {
  if (!valid_ || out == nullptr || out_capacity < auth_bytes(profile_) || !segments_ok(segments, n))
    return Status::invalid_argument;
  return secure(segments, n, out);
}

Status Sender::sync_message(const std::uint8_t* challenge, std::size_t challenge_len,
                            std::uint8_t (&out)[kSyncMessageBytes]) noexcept {
  if (!valid_ || (challenge == nullptr && challenge_len > 0)) return Status::invalid_argument;
  if (!cmac_.has_key()) return Status::not_initialised;
  FreshnessCounter next = freshness_;
  std::uint64_t fv = 0;
  Status s = next.next(fv);
  if (s != Status::ok) return s;
  const Segment seg{challenge, challenge_len};
  s = write_trailer(cmac_, kSyncProfile, data_id_ | kSyncDataId, &seg, 1, fv, out);
  if (s == Status::ok) freshness_ = next;
  return s;
}

// ---- Receiver --------------------------------------------------------------------------------------

Receiver::Receiver(Cmac& cmac, std::uint32_t data_id, const Profile& profile) noexcept
    : cmac_(cmac), data_id_(data_id), profile_(profile), valid_(is_valid_data_id(data_id) && is_valid(profile)) {}

Status Receiver::reject(Status s) noexcept {
  if (s == Status::bad_mac) counters_.bad_mac = saturating_inc(counters_.bad_mac);
  if (s == Status::replayed) counters_.replayed = saturating_inc(counters_.replayed);
  if (s == Status::bad_mac || s == Status::replayed) consecutive_rejections_ = saturating_inc(consecutive_rejections_);
  return s;
}

Status Receiver::check(const Segment* segments, std::size_t n, const std::uint8_t* trailer) noexcept {
  if (!cmac_.has_key()) return Status::not_initialised;
  if (!window_.synchronised()) return reject(Status::replayed);  // nothing can be shown fresh yet
  const std::uint64_t truncated = get_be(trailer, profile_.freshness_bytes);
  const std::uint8_t* mac = trailer + profile_.freshness_bytes;
  const FreshnessWindow::Candidates c = window_.reconstruct(profile_, truncated);
  for (std::uint8_t i = 0; i < c.forward_count; ++i) {
    const Status s = compare_mac(cmac_, profile_, data_id_, segments, n, c.forward[i], mac);
    if (s == Status::ok) {
      window_.accept(c.forward[i]);  // only a verified value advances the window
      counters_.accepted = saturating_inc(counters_.accepted);
      consecutive_rejections_ = 0;
      return Status::ok;
    }
    if (s != Status::bad_mac) return s;
  }
  if (c.has_stale) {
    const Status s = compare_mac(cmac_, profile_, data_id_, segments, n, c.stale, mac);
    if (s == Status::ok) return reject(Status::replayed);
    if (s != Status::bad_mac) return s;
  }
  return reject(Status::bad_mac);
}

Status Receiver::verify(const std::uint8_t* buf, std::size_t secured_len, std::size_t& payload_len) noexcept {
  if (!valid_ || buf == nullptr) return Status::invalid_argument;
  if (secured_len < auth_bytes(profile_)) return Status::bad_length;
  const std::size_t len = secured_len - auth_bytes(profile_);
  const Segment seg{buf, len};
  const Status s = check(&seg, 1, buf + len);
  if (s == Status::ok) payload_len = len;
  return s;
}

Status Receiver::verify(CanFrame& f) noexcept {
  if (f.error || f.rtr) return Status::bad_format;
  if (data_id_of(f) != data_id_) return Status::unknown_id;
  const std::size_t len = f.len > kFdMaxData ? kFdMaxData : f.len;
  std::size_t payload_len = 0;
  const Status s = verify(f.data.data(), len, payload_len);
  if (s == Status::ok) {
    for (std::size_t i = payload_len; i < len; ++i) f.data[i] = 0;
    f.len = static_cast<std::uint8_t>(payload_len);
  }
  return s;
}

Status Receiver::verify(const Segment* segments, std::size_t n, const std::uint8_t* trailer,
                        std::size_t trailer_len) noexcept {
  if (!valid_ || trailer == nullptr || !segments_ok(segments, n)) return Status::invalid_argument;
  if (trailer_len != auth_bytes(profile_)) return Status::bad_length;
  return check(segments, n, trailer);
}

Status Receiver::accept_sync(const std::uint8_t* msg, std::size_t len, const std::uint8_t* challenge,
                             std::size_t challenge_len) noexcept {
  if (!valid_ || msg == nullptr || (challenge == nullptr && challenge_len > 0)) return Status::invalid_argument;
  if (len != kSyncMessageBytes) return Status::bad_length;
  if (!cmac_.has_key()) return Status::not_initialised;
  const std::uint64_t fv = get_be(msg, kSyncProfile.freshness_bytes);
  const Segment seg{challenge, challenge_len};
  const Status s = compare_mac(cmac_, kSyncProfile, data_id_ | kSyncDataId, &seg, 1, fv, msg + kMaxFreshnessBytes);
  if (s == Status::bad_mac) return reject(s);
  if (s != Status::ok) return s;
  // Authentic. A challenged sync that names exactly this receiver's freshness while it asks for a sync says
  // "you are where I am": nothing advances, the run of rejections (garbage, not the sender) ends.
  if (window_.synchronised() && fv == window_.last() && challenge_len > 0 && needs_sync()) {
    consecutive_rejections_ = 0;
    counters_.syncs = saturating_inc(counters_.syncs);
    return Status::ok;
  }
  // Fresh only when it advances; a receiver with no freshness trusts only a challenged sync.
  if (window_.synchronised() ? fv <= window_.last() : challenge_len == 0) return reject(Status::replayed);
  window_.accept(fv);
  counters_.syncs = saturating_inc(counters_.syncs);
  consecutive_rejections_ = 0;
  return Status::ok;
}

}  // namespace svfc::hal::secoc
