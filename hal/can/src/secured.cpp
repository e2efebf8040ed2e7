// SPDX-License-Identifier: BSD-3-Clause
#include "svfc/hal/can/secured.hpp"

#include <cstring>
#include <utility>

namespace svfc::hal::can {
namespace {

using secoc::Segment;

/// Data IDs a node of `role` sends (tx) or verifies (rx); the sample's data ID by bus format.
struct Ids {
  std::array<std::uint32_t, SecureLink::kMaxChannels> id{};
  std::size_t n = 0;
};

Ids ids_for(const SecureLinkConfig& c, bool tx) {
  Ids r;
  const bool actuators = (c.role == LinkRole::firmware) == tx;  // commands: firmware -> nodes
  if (actuators) {
    for (std::uint32_t i = 0; i < kActuatorCount; ++i) r.id[r.n++] = kActuatorBaseId + i;
  } else {
    r.id[r.n++] = c.can_fd ? kSensorSampleFdId : kSensorAuthId;
    for (std::uint32_t i = 0; i < kActuatorCount; ++i) r.id[r.n++] = kFeedbackBaseId + i;
  }
  return r;
}

constexpr const secoc::Profile& profile_of(std::uint32_t id) noexcept {
  if (id == kSensorAuthId) return secoc::kSensorSampleProfile;
  if (id == kSensorSampleFdId) return kSensorSampleFdProfile;
  return kCommandProfile;
}

template <std::size_t... I> std::array<secoc::Sender, sizeof...(I)> make_senders(secoc::Cmac& cmac, const Ids& ids,
                                                                                 std::uint32_t epoch,
                                                                                 std::index_sequence<I...>) {
  return {secoc::Sender(cmac, ids.id[I], profile_of(ids.id[I]), secoc::FreshnessCounter::for_epoch(epoch))...};
}
template <std::size_t... I>
std::array<secoc::Receiver, sizeof...(I)> make_receivers(secoc::Cmac& cmac, const Ids& ids, std::index_sequence<I...>) {
  return {secoc::Receiver(cmac, ids.id[I], profile_of(ids.id[I]))...};
}

constexpr bool is_report_id(std::uint32_t id) noexcept { return is_actuator_id(id) || is_feedback_id(id); }

CanFrame sync_frame(SyncKind k, std::uint32_t data_id, const std::uint8_t* data) {
  CanFrame f;
  f.id = sync_id(k, data_id);
  f.extended = true;
  f.len = 8;
  std::memcpy(f.data.data(), data, 8);
  return f;
}

}  // namespace

SecureLink::SecureLink(secoc::Cmac& cmac, const SecureLinkConfig& cfg) noexcept
    : cmac_(cmac),
      cfg_(cfg),
      valid_(cfg.epoch != 0),
      tx_(make_senders(cmac, ids_for(cfg, true), cfg.epoch, std::make_index_sequence<kMaxChannels>{})),
      rx_(make_receivers(cmac, ids_for(cfg, false), std::make_index_sequence<kMaxChannels>{})),
      nonces_(secoc::FreshnessCounter::for_epoch(cfg.epoch)) {
  const Ids t = ids_for(cfg, true), r = ids_for(cfg, false);
  tx_ids_ = t.id;
  n_tx_ = t.n;
  rx_ids_ = r.id;
  n_rx_ = r.n;
}

int SecureLink::tx_index(std::uint32_t data_id) const noexcept {
  for (std::size_t i = 0; i < n_tx_; ++i) {
    if (tx_ids_[i] == data_id) return static_cast<int>(i);
  }
  return -1;
}
int SecureLink::rx_index(std::uint32_t data_id) const noexcept {
  for (std::size_t i = 0; i < n_rx_; ++i) {
    if (rx_ids_[i] == data_id) return static_cast<int>(i);
  }
  return -1;
}

Status SecureLink::reject(Status s) noexcept {
  (void)counters_.rejects.add(s);
  return s;
}

Status SecureLink::protect(CanFrame& f, CanFrame& authenticator, bool& has_authenticator) noexcept {
  has_authenticator = false;
  if (!valid_) return Status::invalid_argument;
  if (f.extended || f.error || f.rtr) return Status::ok;  // not a protocol frame: nothing to secure
  const int t = tx_index(f.id);
  if (t >= 0 && is_report_id(f.id)) {
    if (f.fd || f.len != kActuatorLen) return Status::bad_length;
    const Segment pdu{f.data.data() + 1, 4};
    std::uint8_t trailer[4];
    const Status s = tx_[static_cast<std::size_t>(t)].authenticate(&pdu, 1, trailer, sizeof trailer);
    if (s != Status::ok) return s;
    f.data[0] = trailer[0];
    f.data[5] = trailer[1];
    f.data[6] = trailer[2];
    f.data[7] = trailer[3];
    f.len = kSecuredActuatorLen;
    ++counters_.protected_frames;
    return Status::ok;
  }
  if (t >= 0 && f.id == kSensorSampleFdId) {
    if (!f.fd || f.len != kSensorSampleFdLen) return Status::bad_length;
    const Status s = tx_[static_cast<std::size_t>(t)].protect(f);
    if (s == Status::ok) ++counters_.protected_frames;
    return s;
  }
  const bool classic_sample = f.id >= kSensorAttitudeId && f.id <= kSensorPsiVelocityId;
  const int a = tx_index(kSensorAuthId);
  if (!classic_sample || a < 0) return Status::ok;  // FC_STATUS and the rest: plain
  if (f.fd || f.len != kSensorLen) return Status::bad_length;
  const std::size_t part = f.id - kSensorAttitudeId;
  sample_[part] = f;
  have_sample_[part] = true;
  if (part < 2) return Status::ok;
  const auto ctr = [this](std::size_t i) { return sample_[i].data[1] & 0x0FU; };
  const bool group = have_sample_[0] && have_sample_[1] && ctr(0) == ctr(2) && ctr(1) == ctr(2);
  have_sample_ = {};
  if (!group) return Status::bad_sequence;
  const Segment parts[3] = {
      {sample_[0].data.data(), kSensorLen}, {sample_[1].data.data(), kSensorLen}, {sample_[2].data.data(), kSensorLen}};
  CanFrame auth;
  auth.id = kSensorAuthId;
  auth.len = kSensorAuthLen;
  const Status s = tx_[static_cast<std::size_t>(a)].authenticate(parts, 3, auth.data.data(), kSensorAuthLen);
  if (s != Status::ok) return s;
  authenticator = auth;
  has_authenticator = true;
  ++counters_.protected_frames;
  return Status::ok;
}

Status SecureLink::accept_report(const CanFrame& f, std::size_t rx, Delivery& d) noexcept {
  if (f.fd) return reject(Status::bad_format);
  if (f.len != kSecuredActuatorLen) return reject(Status::bad_length);
  const Segment pdu{f.data.data() + 1, 4};
  const std::uint8_t trailer[4] = {f.data[0], f.data[5], f.data[6], f.data[7]};
  const Status s = rx_[rx].verify(&pdu, 1, trailer, sizeof trailer);
  if (s != Status::ok) return reject(s);
  CanFrame plain = f;
  plain.len = kActuatorLen;
  plain.data[5] = plain.data[6] = plain.data[7] = 0;
  plain.data[0] = frame_crc(plain);
  d.frames[0] = plain;
  d.n = 1;
  ++counters_.verified_frames;
  return Status::ok;
}

Status SecureLink::accept_authenticator(const CanFrame& f, std::size_t rx, Delivery& d) noexcept {
  if (f.fd) return reject(Status::bad_format);
  if (f.len != kSensorAuthLen) return reject(Status::bad_length);
  const bool complete = have_sample_[0] && have_sample_[1] && have_sample_[2];
  const std::array<CanFrame, 3> held = sample_;
  have_sample_ = {};
  if (!complete) return reject(Status::bad_sequence);
  const Segment parts[3] = {
      {held[0].data.data(), kSensorLen}, {held[1].data.data(), kSensorLen}, {held[2].data.data(), kSensorLen}};
  const Status s = rx_[rx].verify(parts, 3, f.data.data(), kSensorAuthLen);
  if (s != Status::ok) return reject(s);
  d.frames = held;
  d.n = 3;
  ++counters_.verified_frames;
  return Status::ok;
}

Status SecureLink::on_sync(const CanFrame& f) noexcept {
  const auto kind = static_cast<SyncKind>((f.id >> 12U) & 0x3U);
  const std::uint32_t data_id = f.id & kMaxStandardId;
  if (f.fd || f.rtr) return reject(Status::bad_format);
  if (f.len != 8) return reject(Status::bad_length);
  if (kind == SyncKind::request) {
    const int t = tx_index(data_id);
    if (t < 0) return Status::ok;  // another node's data ID
    if (outbox_n_ + 2 > outbox_.size()) {
      ++counters_.sync_answers_dropped;
      return Status::ok;  // the requester asks again
    }
    // The sync message of Sender::sync_message() for the last used value, consuming none (secured.hpp).
    const secoc::Sender& tx = tx_[static_cast<std::size_t>(t)];
    const secoc::Segment challenge{f.data.data(), 8};
    std::uint8_t msg[secoc::kSyncMessageBytes];
    if (secoc::authenticate(cmac_, secoc::kSyncProfile, data_id | secoc::kSyncDataId, &challenge, 1,
                            tx.freshness().last_used(), msg, sizeof msg) != Status::ok) {
      ++counters_.sync_answers_dropped;
      return Status::ok;
    }
    outbox_[outbox_n_++] = sync_frame(SyncKind::freshness, data_id, msg);
    outbox_[outbox_n_++] = sync_frame(SyncKind::mac, data_id, msg + 8);
    answered_[static_cast<std::size_t>(t)] = true;
    ++counters_.sync_answers;
    return Status::ok;
  }
  const int r = rx_index(data_id);
  if (r < 0) return Status::ok;  // a sync for another node's receiver
  Rx& st = rx_state_[static_cast<std::size_t>(r)];
  if (kind == SyncKind::freshness) {
    std::memcpy(st.freshness_part.data(), f.data.data(), 8);
    st.have_freshness_part = true;
    return Status::ok;
  }
  if (!st.have_freshness_part) return reject(Status::bad_sequence);  // SYNC_MAC without its SYNC_FV
  st.have_freshness_part = false;
  std::uint8_t msg[secoc::kSyncMessageBytes];
  std::memcpy(msg, st.freshness_part.data(), 8);
  std::memcpy(msg + 8, f.data.data(), 8);
  if (!st.has_nonce) return reject(Status::replayed);  // never asked: an unchallenged sync could be an old one
  // An answer to the last nonce, or to the one before (a retry may have crossed the answer on the bus).
  std::uint64_t fv = 0;
  for (std::size_t b = 0; b < 8; ++b) fv = (fv << 8U) | msg[b];
  const std::uint8_t* nonce = st.nonce.data();
  if (st.has_previous) {
    const secoc::Segment seg{st.nonce.data(), 8};
    if (secoc::check_mac(cmac_, secoc::kSyncProfile, data_id | secoc::kSyncDataId, &seg, 1, fv, msg + 8) !=
        Status::ok) {
      nonce = st.previous.data();
    }
  }
  const Status s = rx_[static_cast<std::size_t>(r)].accept_sync(msg, sizeof msg, nonce, 8);
  if (s != Status::ok) return reject(s);
  ++counters_.syncs_accepted;
  return Status::ok;
}

Status SecureLink::accept(const CanFrame& f, Delivery& d) noexcept {
  d.n = 0;
  if (!valid_) return Status::invalid_argument;
  if (is_sync_frame(f) && !f.error) return on_sync(f);
  if (cfg_.role == LinkRole::firmware && !f.extended && !f.error) {
    // Default-deny: the sample in the other bus format would reach ControlNode unverified (it accepts both).
    const bool classic_part = (f.id >= kSensorAttitudeId && f.id <= kSensorPsiVelocityId) || f.id == kSensorAuthId;
    if (cfg_.can_fd ? classic_part : f.id == kSensorSampleFdId) return reject(Status::bad_format);
  }
  const int r = f.extended || f.error ? -1 : rx_index(f.id);
  if (r >= 0 && is_report_id(f.id)) return accept_report(f, static_cast<std::size_t>(r), d);
  if (r >= 0 && f.id == kSensorSampleFdId) {
    if (!f.fd || f.rtr) return reject(Status::bad_format);
    if (f.len != kSecuredSampleFdLen) return reject(Status::bad_length);
    CanFrame plain = f;
    const Status s = rx_[static_cast<std::size_t>(r)].verify(plain);
    if (s != Status::ok) return reject(s);
    d.frames[0] = plain;
    d.n = 1;
    ++counters_.verified_frames;
    return Status::ok;
  }
  if (r >= 0 && f.id == kSensorAuthId) return accept_authenticator(f, static_cast<std::size_t>(r), d);
  const bool classic_sample = !f.extended && !f.error && f.id >= kSensorAttitudeId && f.id <= kSensorPsiVelocityId &&
                              rx_index(kSensorAuthId) >= 0;
  if (classic_sample) {
    if (f.fd || f.rtr) return reject(Status::bad_format);
    if (f.len != kSensorLen) return reject(Status::bad_length);
    const std::size_t part = f.id - kSensorAttitudeId;
    if (have_sample_[part]) ++counters_.unauthenticated_dropped;  // its authenticator never came
    sample_[part] = f;
    have_sample_[part] = true;
    return Status::ok;  // held until SENS_AUTH
  }
  d.frames[0] = f;  // not secured for this node: the node judges it
  d.n = 1;
  return Status::ok;
}

std::size_t SecureLink::sync_requests(std::uint64_t now_us, CanFrame* out, std::size_t capacity) noexcept {
  std::size_t n = 0;
  if (!valid_ || out == nullptr) return 0;
  for (std::size_t i = 0; i < n_rx_ && n < capacity; ++i) {
    Rx& st = rx_state_[i];
    if (!rx_[i].needs_sync()) continue;
    if (st.has_nonce && now_us - st.last_request_us < cfg_.sync_retry_us) continue;  // at most one per period
    std::uint64_t counter = 0;
    if (nonces_.next(counter) != Status::ok) break;  // exhausted: a new epoch is due
    secoc::Mac mac{};
    if (secoc::authenticator_mac(cmac_, kNonceDataId | rx_ids_[i], nullptr, 0, counter, mac) != Status::ok) break;
    st.previous = st.nonce;
    st.has_previous = st.has_nonce;
    for (std::size_t b = 0; b < 8; ++b) st.nonce[b] = mac[b];
    st.has_nonce = true;
    st.last_request_us = now_us;
    st.have_freshness_part = false;
    out[n++] = sync_frame(SyncKind::request, rx_ids_[i], st.nonce.data());
    ++counters_.sync_requests;
  }
  return n;
}

std::size_t SecureLink::take_outbox(CanFrame* out, std::size_t capacity) noexcept {
  const std::size_t n = outbox_n_ < capacity ? outbox_n_ : capacity;
  for (std::size_t i = 0; i < n; ++i) out[i] = outbox_[i];
  for (std::size_t i = n; i < outbox_n_; ++i) outbox_[i - n] = outbox_[i];
  outbox_n_ -= n;
  return n;
}

bool SecureLink::synchronised() const noexcept {
  for (std::size_t i = 0; i < n_rx_; ++i) {
    if (rx_[i].needs_sync()) return false;
  }
  return valid_;
}

bool SecureLink::answered_all() const noexcept {
  for (std::size_t i = 0; i < n_tx_; ++i) {
    if (!answered_[i]) return false;
  }
  return valid_;
}

// ---- SecuredBus ----------------------------------------------------------------------------------------

Status SecuredBus::send(const CanFrame& frame, std::uint64_t tx_deadline_us) noexcept {
  if (link_ == nullptr) {
    const Status s = lower_.send(frame, tx_deadline_us);
    if (s == Status::ok) log(frame);
    return s;
  }
  CanFrame f = frame, auth;
  bool has_auth = false;
  Status s = link_->protect(f, auth, has_auth);
  if (s != Status::ok) return s;
  s = lower_.send(f, tx_deadline_us);
  if (s != Status::ok) return s;
  log(f);
  if (has_auth) {
    s = lower_.send(auth, tx_deadline_us);
    if (s == Status::ok) log(auth);
  }
  return s;
}

void SecuredBus::flush_outbox() noexcept {
  CanFrame out[SecureLink::kOutboxFrames];
  const std::size_t n = link_->take_outbox(out, SecureLink::kOutboxFrames);
  for (std::size_t i = 0; i < n; ++i) (void)lower_.send(out[i], kNoDeadline);
}

std::size_t SecuredBus::service() noexcept {
  if (link_ == nullptr) return 0;
  CanFrame req[SecureLink::kMaxChannels];
  const std::size_t n = link_->sync_requests(lower_.now_us(), req, SecureLink::kMaxChannels);
  for (std::size_t i = 0; i < n; ++i) (void)lower_.send(req[i], kNoDeadline);
  flush_outbox();
  return n;
}

Status SecuredBus::receive(CanFrame& out) noexcept {
  while (true) {
    if (pending_next_ < pending_n_) {
      out = pending_[pending_next_++];
      return Status::ok;
    }
    pending_n_ = pending_next_ = 0;
    CanFrame f;
    const Status s = lower_.receive(f);
    if (s != Status::ok) return s;
    if (observer_ != nullptr) observer_(observer_context_, f);
    if (link_ == nullptr || f.error) {
      out = f;
      return Status::ok;
    }
    SecureLink::Delivery d;
    const Status a = link_->accept(f, d);
    flush_outbox();
    if (a != Status::ok) continue;  // rejected and counted by the link
    for (std::size_t i = 0; i < d.n; ++i) pending_[i] = d.frames[i];
    pending_n_ = d.n;
  }
}

}  // namespace svfc::hal::can
