// SPDX-License-Identifier: BSD-3-Clause
// hal/can/secured.hpp: the authenticated frame layouts (every byte derived here from the CMAC primitive,
// independently of the link), the start-up sync handshake, forgeries, replays, losses, the classic sample's
// authenticator and the CAN FD sample, and the SecuredBus decorator over the in-process bus.
#include <gtest/gtest.h>

#include <cstdint>
#include <algorithm>
#include <cstring>
#include <vector>

#include "svfc/hal/can/protocol.hpp"
#include "svfc/hal/can/secured.hpp"
#include "svfc/hal/inprocess_bus.hpp"
#include "svfc/hal/secoc/cmac.hpp"

namespace svfc::hal::can {
namespace {

// Any 16 non-zero bytes: the tests never depend on the key's value, only on both ends sharing it.
const secoc::Key kKey = {0x2b, 0x7e, 0x15, 0x16, 0x28, 0xae, 0xd2, 0xa6,
                         0xab, 0xf7, 0x15, 0x88, 0x09, 0xcf, 0x4f, 0x3c};
const secoc::Key kOtherKey = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16};

/// The full CMAC of data_id (4 bytes BE) || pdu || freshness (8 bytes BE), computed with the primitive
/// alone: hal/secoc/README.md "What is authenticated".
secoc::Mac expected_mac(std::uint32_t data_id, const std::vector<std::uint8_t>& pdu, std::uint64_t freshness) {
  secoc::PortableCmac c;
  EXPECT_EQ(c.set_key(kKey), Status::ok);
  std::vector<std::uint8_t> m;
  for (int i = 3; i >= 0; --i) m.push_back(static_cast<std::uint8_t>(data_id >> (8 * i)));
  m.insert(m.end(), pdu.begin(), pdu.end());
  for (int i = 7; i >= 0; --i) m.push_back(static_cast<std::uint8_t>(freshness >> (8 * i)));
  secoc::Mac mac{};
  EXPECT_EQ(c.compute(m.data(), m.size(), mac), Status::ok);
  return mac;
}

struct Pair {
  secoc::PortableCmac fw_cmac, node_cmac;
  SecureLink fw, nodes;
  Pair(bool can_fd, std::uint32_t fw_epoch, std::uint32_t node_epoch, const secoc::Key& node_key = kKey)
      : fw(fw_cmac, {LinkRole::firmware, can_fd, fw_epoch, 100000}),
        nodes(node_cmac, {LinkRole::nodes, can_fd, node_epoch, 100000}) {
    EXPECT_EQ(fw_cmac.set_key(kKey), Status::ok);
    EXPECT_EQ(node_cmac.set_key(node_key), Status::ok);
  }
};

/// Deliver every frame of `frames` to `to`, collecting what `to` answers (its outbox).
std::vector<CanFrame> deliver(SecureLink& to, const std::vector<CanFrame>& frames) {
  std::vector<CanFrame> answers;
  for (const CanFrame& f : frames) {
    SecureLink::Delivery d;
    (void)to.accept(f, d);
    CanFrame out[SecureLink::kOutboxFrames];
    const std::size_t n = to.take_outbox(out, SecureLink::kOutboxFrames);
    answers.insert(answers.end(), out, out + n);
  }
  return answers;
}

std::vector<CanFrame> requests(SecureLink& l, std::uint64_t now_us) {
  CanFrame out[SecureLink::kMaxChannels];
  const std::size_t n = l.sync_requests(now_us, out, SecureLink::kMaxChannels);
  return {out, out + n};
}

/// The start-up handshake: both ends request, both answer, both are synchronised.
void handshake(Pair& p) {
  const std::vector<CanFrame> from_fw = requests(p.fw, 0), from_nodes = requests(p.nodes, 0);
  EXPECT_EQ(from_fw.size(), 6U);     // the sample + five position reports
  EXPECT_EQ(from_nodes.size(), 5U);  // five commands
  (void)deliver(p.fw, deliver(p.nodes, from_fw));
  (void)deliver(p.nodes, deliver(p.fw, from_nodes));
}

CanFrame command(std::uint8_t index, double rad, std::uint8_t ctr) {
  CanFrame f;
  EXPECT_EQ(encode(ActuatorCommand{index, rad, false}, ctr, f), Status::ok);
  return f;
}

std::array<CanFrame, 3> sample_frames(double phi, std::uint8_t ctr) {
  std::array<CanFrame, 3> f{};
  EXPECT_EQ(encode(SensorAttitude{phi, -0.02, 7, false}, ctr, f[0]), Status::ok);
  EXPECT_EQ(encode(SensorRates{0.1, 0.2, -0.3, false}, ctr, f[1]), Status::ok);
  EXPECT_EQ(encode(SensorPsiVelocity{0.5, 1.0, -2.0, false}, ctr, f[2]), Status::ok);
  return f;
}

TEST(SecureLink, ASecuredCommandIsTheCodecFrameWithItsCrcByteReplacedByFreshnessAndAMacBehind) {
  Pair p(false, 7, 9);
  handshake(p);
  const CanFrame plain = command(2, 0.1234, 5);
  CanFrame f = plain, auth;
  bool has_auth = true;
  ASSERT_EQ(p.fw.protect(f, auth, has_auth), Status::ok);
  EXPECT_FALSE(has_auth);
  ASSERT_EQ(f.len, 8);
  // Freshness: epoch 7 starts at 7 << 32; the sync answer consumed none, so this frame has the first value.
  const std::uint64_t fv = (std::uint64_t{7} << 32U) + 1U;
  EXPECT_EQ(f.data[0], fv & 0xFFU);
  for (int i = 1; i <= 4; ++i) EXPECT_EQ(f.data[static_cast<std::size_t>(i)], plain.data[static_cast<std::size_t>(i)]);
  const secoc::Mac mac = expected_mac(0x0A2, {plain.data[1], plain.data[2], plain.data[3], plain.data[4]}, fv);
  EXPECT_EQ(f.data[5], mac[0]);
  EXPECT_EQ(f.data[6], mac[1]);
  EXPECT_EQ(f.data[7], mac[2]);
  // The receiver hands back exactly the codec's frame (CRC recomputed), which the codec decodes.
  SecureLink::Delivery d;
  ASSERT_EQ(p.nodes.accept(f, d), Status::ok);
  ASSERT_EQ(d.n, 1U);
  EXPECT_EQ(d.frames[0].len, plain.len);
  EXPECT_EQ(d.frames[0].data, plain.data);
  ActuatorCommand m;
  std::uint8_t ctr = 0;
  EXPECT_EQ(decode(d.frames[0], m, ctr), Status::ok);
  EXPECT_NEAR(m.deflection_rad, 0.1234, 0.5e-5);
}

TEST(SecureLink, BeforeTheHandshakeEverySecuredFrameIsRefusedAsNotFresh) {
  Pair p(false, 1, 1);
  CanFrame f = command(0, 0.0, 0), auth;
  bool has_auth = false;
  ASSERT_EQ(p.fw.protect(f, auth, has_auth), Status::ok);
  SecureLink::Delivery d;
  EXPECT_EQ(p.nodes.accept(f, d), Status::replayed);
  EXPECT_EQ(d.n, 0U);
  EXPECT_FALSE(p.nodes.synchronised());
  EXPECT_FALSE(p.fw.synchronised());
  handshake(p);
  EXPECT_TRUE(p.nodes.synchronised());
  EXPECT_TRUE(p.fw.synchronised());
  EXPECT_TRUE(p.fw.answered_all());
  EXPECT_TRUE(p.nodes.answered_all());
  EXPECT_EQ(p.nodes.counters().syncs_accepted, 5U);
  EXPECT_EQ(p.fw.counters().syncs_accepted, 6U);
}

TEST(SecureLink, EveryFlippedBitReplayAndPlainFrameIsRefusedAndTheNextGenuineFrameStillPasses) {
  Pair p(false, 3, 4);
  handshake(p);
  for (std::size_t bit = 0; bit < 64; ++bit) {
    CanFrame f = command(1, -0.05, static_cast<std::uint8_t>(bit & 0xF)), auth;
    bool has_auth = false;
    ASSERT_EQ(p.fw.protect(f, auth, has_auth), Status::ok);
    CanFrame bad = f;
    bad.data[bit / 8] = static_cast<std::uint8_t>(bad.data[bit / 8] ^ (1U << (bit % 8)));
    SecureLink::Delivery d;
    EXPECT_EQ(p.nodes.accept(bad, d), Status::bad_mac) << "bit " << bit;
    EXPECT_EQ(d.n, 0U);
    ASSERT_EQ(p.nodes.accept(f, d), Status::ok) << "bit " << bit;
    EXPECT_EQ(p.nodes.accept(f, d), Status::replayed) << "bit " << bit;  // the same frame again
  }
  // The codec's own 5-byte frame is not a secured frame.
  SecureLink::Delivery d;
  EXPECT_EQ(p.nodes.accept(command(1, 0.0, 0), d), Status::bad_length);
  EXPECT_EQ(p.nodes.counters().rejects.of(Status::bad_length), 1U);
  EXPECT_EQ(p.nodes.counters().rejects.of(Status::replayed), 64U);
}

TEST(SecureLink, LostFramesWithinTheWindowAreAbsorbedBeyondItTheReceiverAsksForASync) {
  Pair p(false, 2, 2);
  handshake(p);
  const auto sent = [&p](std::uint8_t ctr) {
    CanFrame f = command(3, 0.01, ctr), auth;
    bool has_auth = false;
    EXPECT_EQ(p.fw.protect(f, auth, has_auth), Status::ok);
    return f;
  };
  for (int i = 0; i < 31; ++i) (void)sent(0);  // 31 frames lost: the next is 32 ahead, inside the window
  SecureLink::Delivery d;
  EXPECT_EQ(p.nodes.accept(sent(1), d), Status::ok);
  // kCommandProfile's window is 32 values: 32 lost frames put the next one 33 ahead, beyond it.
  for (int i = 0; i < 32; ++i) (void)sent(0);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(p.nodes.accept(sent(2), d), Status::bad_mac);
  EXPECT_FALSE(p.nodes.synchronised());
  EXPECT_TRUE(requests(p.nodes, 50000).empty()) << "at most one request per sync_retry_us (the handshake's at 0)";
  const std::vector<CanFrame> req = requests(p.nodes, 100000);
  ASSERT_EQ(req.size(), 1U);
  EXPECT_EQ(req[0].id, sync_id(SyncKind::request, 0x0A3));
  EXPECT_TRUE(req[0].extended);
  EXPECT_TRUE(requests(p.nodes, 150000).empty());  // not repeated before sync_retry_us
  (void)deliver(p.nodes, deliver(p.fw, req));
  EXPECT_TRUE(p.nodes.synchronised());
  EXPECT_EQ(p.nodes.accept(sent(3), d), Status::ok);
}

TEST(SecureLink, ASyncAnswerCannotBeReplayedAndAnUnchallengedOneDoesNotSynchroniseAFreshReceiver) {
  Pair p(false, 5, 6);
  const std::vector<CanFrame> req = requests(p.nodes, 0);
  const std::vector<CanFrame> answer = deliver(p.fw, req);
  ASSERT_EQ(answer.size(), 10U);  // two frames for each of the five commands
  // A second receiver that never asked: the answer names another nonce.
  secoc::PortableCmac c2;
  ASSERT_EQ(c2.set_key(kKey), Status::ok);
  SecureLink other(c2, {LinkRole::nodes, false, 60, 100000});  // another epoch: other nonces
  (void)requests(other, 0);                                    // its own nonces
  (void)deliver(other, answer);
  EXPECT_FALSE(other.synchronised());
  EXPECT_EQ(other.counters().rejects.of(Status::bad_mac), 5U);
  (void)deliver(p.nodes, answer);
  EXPECT_TRUE(p.nodes.synchronised());
  (void)deliver(p.nodes, answer);  // the same answers again: not fresh
  EXPECT_EQ(p.nodes.counters().rejects.of(Status::replayed), 5U);
}

TEST(SecureLink, ForgedSyncRequestsCostTheSenderNoFreshness) {
  Pair p(false, 8, 9);
  handshake(p);
  const auto sent = [&p]() {
    CanFrame f = command(1, 0.02, 0), auth;
    bool has_auth = false;
    EXPECT_EQ(p.fw.protect(f, auth, has_auth), Status::ok);
    return f;
  };
  SecureLink::Delivery d;
  ASSERT_EQ(p.nodes.accept(sent(), d), Status::ok);
  // 1000 forged requests for the command (unauthenticated: anyone may send one). Each is answered, with the
  // sender's last used value; none is used up, so the next command is the very next value.
  CanFrame req;
  req.id = sync_id(SyncKind::request, 0x0A1);
  req.extended = true;
  req.len = 8;
  for (int i = 0; i < 1000; ++i) {
    req.data[0] = static_cast<std::uint8_t>(i);
    ASSERT_EQ(p.fw.accept(req, d), Status::ok);
    CanFrame out[SecureLink::kOutboxFrames];
    ASSERT_EQ(p.fw.take_outbox(out, SecureLink::kOutboxFrames), 2U);
    // SYNC_FV carries the complete freshness: epoch 8, one command sent.
    std::uint64_t fv = 0;
    for (std::size_t b = 0; b < 8; ++b) fv = (fv << 8U) | out[0].data[b];
    ASSERT_EQ(fv, (std::uint64_t{8} << 32U) + 1U);
    ASSERT_EQ(out[0].id, sync_id(SyncKind::freshness, 0x0A1));
  }
  const CanFrame next = sent();
  EXPECT_EQ(next.data[0], 2U) << "freshness 8 << 32 | 2: nothing consumed by the answers";
  EXPECT_EQ(p.nodes.accept(next, d), Status::ok);
}

TEST(SecureLink, NoncesAreUnpredictableAndAnOldAnswerDoesNotSynchroniseARebootedReceiver) {
  // Same epoch, different keys: different nonces (they are MACs, not the counter).
  Pair a(false, 5, 5), b(false, 5, 5, kOtherKey);
  const std::vector<CanFrame> ra = requests(a.nodes, 0), rb = requests(b.nodes, 0);
  ASSERT_EQ(ra.size(), 5U);
  ASSERT_EQ(rb.size(), 5U);
  std::array<std::uint8_t, 8> counter_nonce{};  // what a counter nonce would be: 5 << 32 | 1, big-endian
  counter_nonce[3] = 5;
  counter_nonce[7] = 1;
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_NE(ra[i].data, rb[i].data) << i;
    EXPECT_FALSE(std::equal(counter_nonce.begin(), counter_nonce.end(), ra[i].data.begin())) << i;
  }
  // The nonce is the first 8 bytes of CMAC(K, kNonceDataId | data ID || counter): derived with the primitive.
  const secoc::Mac m = expected_mac(kNonceDataId | 0x0A0, {}, (std::uint64_t{5} << 32U) + 1U);
  EXPECT_TRUE(std::equal(m.begin(), m.begin() + 8, ra[0].data.begin()));
  // An eavesdropper keeps an answer; the receiver reboots (a new link, a new epoch) and asks again: the
  // old answer names the old nonce and is refused; the genuine answer to the new request is accepted.
  const std::vector<CanFrame> old_answer = deliver(a.fw, ra);
  secoc::PortableCmac c;
  ASSERT_EQ(c.set_key(kKey), Status::ok);
  SecureLink rebooted(c, {LinkRole::nodes, false, 6, 100000});
  const std::vector<CanFrame> fresh = requests(rebooted, 0);
  (void)deliver(rebooted, old_answer);
  EXPECT_FALSE(rebooted.synchronised());
  EXPECT_EQ(rebooted.counters().rejects.of(Status::bad_mac), 5U);
  (void)deliver(rebooted, deliver(a.fw, fresh));
  EXPECT_TRUE(rebooted.synchronised());
}

TEST(SecureLink, AnAnswerToTheRequestBeforeARetryIsStillAccepted) {
  Pair p(false, 2, 3);
  const std::vector<CanFrame> first = requests(p.nodes, 0);
  const std::vector<CanFrame> answer = deliver(p.fw, first);  // in flight while the receiver retries
  const std::vector<CanFrame> retry = requests(p.nodes, 100000);
  ASSERT_EQ(retry.size(), 5U);
  EXPECT_NE(retry[0].data, first[0].data);
  (void)deliver(p.nodes, answer);
  EXPECT_TRUE(p.nodes.synchronised());
  EXPECT_EQ(p.nodes.counters().rejects.total(), 0U);
}

TEST(SecureLink, TheFirmwareRefusesTheOtherBusFormatsSampleFrames) {
  // ControlNode assembles a sample from either format; the link must not let the unverified one through.
  Pair fd(true, 1, 2), classic(false, 1, 2);
  handshake(fd);
  handshake(classic);
  const std::array<CanFrame, 3> s = sample_frames(0.1, 3);
  SecureLink::Delivery d;
  for (const CanFrame& f : s) EXPECT_EQ(fd.fw.accept(f, d), Status::bad_format) << f.id;
  CanFrame auth;
  auth.id = kSensorAuthId;
  auth.len = 8;
  EXPECT_EQ(fd.fw.accept(auth, d), Status::bad_format);
  SensorSampleFd m{};
  CanFrame plain;
  ASSERT_EQ(encode(m, 0, plain), Status::ok);
  EXPECT_EQ(classic.fw.accept(plain, d), Status::bad_format);
  EXPECT_EQ(d.n, 0U);
}

TEST(SecureLink, AnotherKeyNeverSynchronises) {
  Pair p(false, 1, 1, kOtherKey);
  handshake(p);
  EXPECT_FALSE(p.nodes.synchronised());
  EXPECT_FALSE(p.fw.synchronised());
  EXPECT_EQ(p.nodes.counters().rejects.of(Status::bad_mac), 5U);
  EXPECT_EQ(p.fw.counters().rejects.of(Status::bad_mac), 6U);
}

TEST(SecureLink, TheClassicSampleIsHeldUntilItsAuthenticatorVerifiesThenDeliveredInOrder) {
  Pair p(false, 11, 12);
  handshake(p);
  std::array<CanFrame, 3> s = sample_frames(0.25, 4);
  CanFrame auth;
  bool has_auth = false;
  for (std::size_t i = 0; i < 3; ++i) {
    CanFrame f = s[i];
    ASSERT_EQ(p.nodes.protect(f, auth, has_auth), Status::ok);
    EXPECT_EQ(f.data, s[i].data);  // the sample frames themselves are unchanged
    EXPECT_EQ(has_auth, i == 2);
  }
  ASSERT_EQ(auth.id, kSensorAuthId);
  ASSERT_EQ(auth.len, 8);
  // SENS_AUTH = [freshness (2, big-endian) | MAC (6)] over data ID 0x114, the three payloads, the freshness.
  const std::uint64_t fv = (std::uint64_t{12} << 32U) + 1U;  // the first value (the sync answer used none)
  EXPECT_EQ(auth.data[0], (fv >> 8U) & 0xFFU);
  EXPECT_EQ(auth.data[1], fv & 0xFFU);
  std::vector<std::uint8_t> pdu;
  for (const CanFrame& f : s) pdu.insert(pdu.end(), f.data.begin(), f.data.begin() + 8);
  const secoc::Mac mac = expected_mac(kSensorAuthId, pdu, fv);
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(auth.data[2 + i], mac[i]) << i;

  SecureLink::Delivery d;
  for (const CanFrame& f : s) {
    ASSERT_EQ(p.fw.accept(f, d), Status::ok);
    EXPECT_EQ(d.n, 0U);  // held
  }
  ASSERT_EQ(p.fw.accept(auth, d), Status::ok);
  ASSERT_EQ(d.n, 3U);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(d.frames[i].data, s[i].data);

  // A frame swapped in from another sample: the authenticator does not verify and nothing is delivered.
  std::array<CanFrame, 3> s2 = sample_frames(0.26, 5);
  for (std::size_t i = 0; i < 3; ++i) {
    CanFrame f = s2[i];
    ASSERT_EQ(p.nodes.protect(f, auth, has_auth), Status::ok);
  }
  (void)p.fw.accept(s2[0], d);
  (void)p.fw.accept(s[1], d);  // the rates of the previous sample
  (void)p.fw.accept(s2[2], d);
  EXPECT_EQ(p.fw.accept(auth, d), Status::bad_mac);
  EXPECT_EQ(d.n, 0U);
  // An authenticator without its frames.
  EXPECT_EQ(p.fw.accept(auth, d), Status::bad_sequence);
  // The sender refuses to authenticate a group with mismatched alive counters.
  CanFrame a0 = s2[0], a1 = sample_frames(0.1, 9)[1], a2 = s2[2];
  (void)p.nodes.protect(a0, auth, has_auth);
  (void)p.nodes.protect(a1, auth, has_auth);
  EXPECT_EQ(p.nodes.protect(a2, auth, has_auth), Status::bad_sequence);
  EXPECT_FALSE(has_auth);
}

TEST(SecureLink, TheCanFdSampleCarriesItsOwnEightyBitMacIn32Bytes) {
  Pair p(true, 21, 22);
  handshake(p);
  SensorSampleFd m{};
  m.attitude = {0.1, 0.2, 3, false};
  m.rates = {0.01, 0.02, 0.03, false};
  m.velocity = {0.3, 0.5, -0.5, false};
  CanFrame plain;
  ASSERT_EQ(encode(m, 6, plain), Status::ok);
  CanFrame f = plain, auth;
  bool has_auth = false;
  ASSERT_EQ(p.nodes.protect(f, auth, has_auth), Status::ok);
  EXPECT_FALSE(has_auth);
  ASSERT_EQ(f.len, 32);
  EXPECT_TRUE(f.fd);
  const std::uint64_t fv = (std::uint64_t{22} << 32U) + 1U;
  EXPECT_EQ(f.data[20], (fv >> 8U) & 0xFFU);
  EXPECT_EQ(f.data[21], fv & 0xFFU);
  const secoc::Mac mac = expected_mac(kSensorSampleFdId, {plain.data.begin(), plain.data.begin() + 20}, fv);
  for (std::size_t i = 0; i < 10; ++i) EXPECT_EQ(f.data[22 + i], mac[i]) << i;
  SecureLink::Delivery d;
  ASSERT_EQ(p.fw.accept(f, d), Status::ok);
  ASSERT_EQ(d.n, 1U);
  EXPECT_EQ(d.frames[0].len, 20);
  EXPECT_EQ(d.frames[0].data, plain.data);
  CanFrame classic = f;
  classic.fd = false;
  EXPECT_EQ(p.fw.accept(classic, d), Status::bad_format);
}

TEST(SecuredBus, ANodeSpeaksPlainFramesWhileTheWireCarriesSecuredOnes) {
  InProcessMedium medium;
  InProcessBus* a = medium.attach();
  InProcessBus* b = medium.attach();
  InProcessBus* tap = medium.attach();  // what a bus monitor sees
  Pair p(false, 31, 32);
  SecuredBus fw(*a, &p.fw), nodes(*b, &p.nodes);
  // Handshake through the buses: each side's service() requests; receive() answers and accepts.
  for (int round = 0; round < 4; ++round) {
    (void)fw.service();
    (void)nodes.service();
    CanFrame f;
    while (fw.receive(f) == Status::ok) {
    }
    while (nodes.receive(f) == Status::ok) {
    }
  }
  ASSERT_TRUE(p.fw.synchronised());
  ASSERT_TRUE(p.nodes.synchronised());
  for (CanFrame f; tap->receive(f) == Status::ok;) EXPECT_TRUE(is_sync_frame(f));
  const CanFrame plain = command(4, 0.2, 1);
  fw.clear_wire_log();
  ASSERT_EQ(fw.send(plain), Status::ok);
  ASSERT_EQ(fw.wire_log_count(), 1U);
  CanFrame wire;
  ASSERT_EQ(tap->receive(wire), Status::ok);
  EXPECT_EQ(wire.len, 8);
  EXPECT_EQ(wire.data, fw.wire_log()[0].data);
  CanFrame got;
  ASSERT_EQ(nodes.receive(got), Status::ok);
  EXPECT_EQ(got.data, plain.data);
  EXPECT_EQ(got.len, plain.len);
  EXPECT_EQ(nodes.receive(got), Status::would_block);
  // A forged frame never reaches the node.
  CanFrame forged = wire;
  forged.data[3] = static_cast<std::uint8_t>(forged.data[3] ^ 0x10);
  ASSERT_EQ(a->send(forged), Status::ok);
  ASSERT_EQ(tap->receive(wire), Status::ok);  // the monitor sees it go by
  EXPECT_EQ(nodes.receive(got), Status::would_block);
  EXPECT_EQ(p.nodes.counters().rejects.of(Status::bad_mac), 1U);
  // Without a link the decorator is transparent.
  SecuredBus plain_bus(*a, nullptr);
  ASSERT_EQ(plain_bus.send(plain), Status::ok);
  ASSERT_EQ(tap->receive(wire), Status::ok);
  EXPECT_EQ(wire.len, plain.len);
  EXPECT_EQ(wire.data, plain.data);
}

}  // namespace
}  // namespace svfc::hal::can
