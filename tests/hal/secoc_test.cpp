// SPDX-License-Identifier: BSD-3-Clause
// hal/secoc: AES-128 and AES-128-CMAC against the published vectors (both backends), the two backends
// against each other, and the SecOC layer: round trips, replay, every flipped bit, the freshness window,
// resynchronisation, the sensor-sample authenticator and the byte budget.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "svfc/hal/secoc/aes128.hpp"
#include "svfc/hal/secoc/cmac.hpp"
#include "svfc/hal/secoc/secoc.hpp"

namespace svfc::hal::secoc {
namespace {

std::vector<std::uint8_t> hex(const std::string& h) {
  std::vector<std::uint8_t> out;
  std::string digits;
  for (char c : h) {
    if (c != ' ') digits += c;
  }
  for (std::size_t i = 0; i + 1 < digits.size(); i += 2)
    out.push_back(static_cast<std::uint8_t>(std::stoul(digits.substr(i, 2), nullptr, 16)));
  return out;
}
template <std::size_t N> std::array<std::uint8_t, N> arr(const std::string& h) {
  const auto v = hex(h);
  std::array<std::uint8_t, N> a{};
  EXPECT_EQ(v.size(), N);
  for (std::size_t i = 0; i < N && i < v.size(); ++i) a[i] = v[i];
  return a;
}

// RFC 4493 Sec. 4 ("Test Vectors"): the AES-128 key of NIST SP 800-38B, Appendix D.1.
const Key kRfcKey = arr<16>("2b7e1516 28aed2a6 abf71588 09cf4f3c");
// RFC 4493 Sec. 4 and 2.3: the 64-byte message whose prefixes of 0, 16, 40 and 64 bytes are Examples 1-4.
const std::vector<std::uint8_t> kRfcMessage =
    hex("6bc1bee2 2e409f96 e93d7e11 7393172a ae2d8a57 1e03ac9c 9eb76fac 45af8e51"
        "30c81c46 a35ce411 e5fbc119 1a0a52ef f69f2445 df4f9b17 ad2b417b e66c3710");
struct RfcExample {
  std::size_t len;
  const char* mac;
};
// RFC 4493 Sec. 4, Examples 1 (empty), 2 (16 bytes), 3 (40 bytes), 4 (64 bytes): "AES-CMAC" values.
const RfcExample kRfcExamples[] = {
    {0, "bb1d6929 e9593728 7fa37d12 9b756746"},
    {16, "070a16b4 6b4d4144 f79bdd9d d04a287c"},
    {40, "dfa66747 de9ae630 30ca3261 1497c827"},
    {64, "51f0bebf 7e3b9d92 fc497417 79363cfe"},
};

TEST(Aes128, Fips197AppendixBCipherExample) {
  // FIPS-197 Appendix B ("Cipher Example"): input, cipher key, output.
  const Aes128 aes(arr<16>("2b7e1516 28aed2a6 abf71588 09cf4f3c"));
  Block b = arr<16>("3243f6a8 885a308d 313198a2 e0370734");
  aes.encrypt(b);
  EXPECT_EQ(b, (arr<16>("3925841d 02dc09fb dc118597 196a0b32")));
}

TEST(Aes128, Fips197AppendixC1ExampleVector) {
  // FIPS-197 Appendix C.1 ("AES-128 (Nk=4, Nr=10)"): PLAINTEXT, KEY, OUTPUT.
  const Aes128 aes(arr<16>("00010203 04050607 08090a0b 0c0d0e0f"));
  const Block in = arr<16>("00112233 44556677 8899aabb ccddeeff");
  Block out{};
  aes.encrypt(in.data(), out.data());
  EXPECT_EQ(out, (arr<16>("69c4e0d8 6a7b0430 d8cdb780 70b4c55a")));
}

TEST(Aes128, RfcSubkeyInputIsTheCipherOfZero) {
  // RFC 4493 Sec. 4, "Subkey Generation": AES-128(key, 0) = 7df76b0c 1ab899b3 3e42f047 b91b546f.
  const Aes128 aes(kRfcKey);
  Block b{};
  aes.encrypt(b);
  EXPECT_EQ(b, (arr<16>("7df76b0c 1ab899b3 3e42f047 b91b546f")));
}

TEST(PortableCmac, RfcSubkeys) {
  // RFC 4493 Sec. 4, "Subkey Generation": K1 and K2 of the RFC key.
  PortableCmac cmac;
  Block k1{}, k2{};
  EXPECT_EQ(cmac.subkeys(k1, k2), Status::not_initialised);
  ASSERT_EQ(cmac.set_key(kRfcKey), Status::ok);
  ASSERT_EQ(cmac.subkeys(k1, k2), Status::ok);
  EXPECT_EQ(k1, (arr<16>("fbeed618 35713366 7c85e08f 7236a8de")));
  EXPECT_EQ(k2, (arr<16>("f7ddac30 6ae266cc f90bc11e e46d513b")));
}

// ---- Both backends --------------------------------------------------------------------------------

// Template helpers instead of typed tests: gtest's typed tests name the type through RTTI, which the
// library (built with -fno-rtti) does not emit for its polymorphic classes.
template <typename Engine> void rfc4493_examples() {
  Engine cmac;
  ASSERT_EQ(cmac.set_key(kRfcKey), Status::ok);
  for (const RfcExample& ex : kRfcExamples) {
    Mac mac{};
    ASSERT_EQ(cmac.compute(kRfcMessage.data(), ex.len, mac), Status::ok) << ex.len;
    EXPECT_EQ(mac, arr<16>(ex.mac)) << "RFC 4493 example with len " << ex.len;
  }
}

template <typename Engine> void incremental_equals_one_shot_at_every_split() {
  Engine cmac;
  ASSERT_EQ(cmac.set_key(kRfcKey), Status::ok);
  for (const RfcExample& ex : kRfcExamples) {
    for (std::size_t a = 0; a <= ex.len; ++a) {
      for (std::size_t b = a; b <= ex.len; b += 7) {
        Mac mac{};
        ASSERT_EQ(cmac.begin(), Status::ok);
        ASSERT_EQ(cmac.update(kRfcMessage.data(), a), Status::ok);
        ASSERT_EQ(cmac.update(kRfcMessage.data() + a, b - a), Status::ok);
        ASSERT_EQ(cmac.update(kRfcMessage.data() + b, ex.len - b), Status::ok);
        ASSERT_EQ(cmac.finish(mac), Status::ok);
        ASSERT_EQ(mac, arr<16>(ex.mac)) << "len " << ex.len << " split " << a << "/" << b;
      }
    }
  }
}

template <typename Engine> void misuse_is_reported() {
  Engine cmac;
  Mac mac{};
  EXPECT_FALSE(cmac.has_key());
  EXPECT_EQ(cmac.begin(), Status::not_initialised);
  EXPECT_EQ(cmac.update(kRfcMessage.data(), 4), Status::not_initialised);
  EXPECT_EQ(cmac.finish(mac), Status::not_initialised);
  ASSERT_EQ(cmac.set_key(kRfcKey), Status::ok);
  ASSERT_EQ(cmac.begin(), Status::ok);
  EXPECT_EQ(cmac.update(nullptr, 1), Status::invalid_argument);
  EXPECT_EQ(cmac.update(nullptr, 0), Status::ok);
  ASSERT_EQ(cmac.finish(mac), Status::ok);
  EXPECT_EQ(mac, arr<16>(kRfcExamples[0].mac));
  EXPECT_EQ(cmac.finish(mac), Status::not_initialised);  // a finished MAC needs begin() again
  cmac.clear();
  EXPECT_FALSE(cmac.has_key());
  EXPECT_EQ(cmac.begin(), Status::not_initialised);
  ASSERT_EQ(cmac.set_key(kRfcKey), Status::ok);  // re-keying works (and, for mbedTLS, does not leak)
  ASSERT_EQ(cmac.set_key(kRfcKey), Status::ok);
  ASSERT_EQ(cmac.compute(kRfcMessage.data(), 64, mac), Status::ok);
  EXPECT_EQ(mac, arr<16>(kRfcExamples[3].mac));
}

TEST(PortableCmac, Rfc4493Examples) { rfc4493_examples<PortableCmac>(); }
TEST(PortableCmac, IncrementalEqualsOneShotAtEverySplit) { incremental_equals_one_shot_at_every_split<PortableCmac>(); }
TEST(PortableCmac, MisuseIsReported) { misuse_is_reported<PortableCmac>(); }
#if defined(SVFC_SECOC_HAVE_MBEDTLS)
TEST(MbedtlsCmac, Rfc4493Examples) { rfc4493_examples<MbedtlsCmac>(); }
TEST(MbedtlsCmac, IncrementalEqualsOneShotAtEverySplit) { incremental_equals_one_shot_at_every_split<MbedtlsCmac>(); }
TEST(MbedtlsCmac, MisuseIsReported) { misuse_is_reported<MbedtlsCmac>(); }
#endif

#if defined(SVFC_SECOC_HAVE_MBEDTLS)
TEST(CmacCrossCheck, PortableEqualsMbedtlsOnRandomKeysAndMessages) {
  // 4000 pseudo-random keys and messages of 0..100 bytes (every length class: empty, partial, whole
  // blocks), fed whole and in two random pieces.
  std::mt19937_64 rng(20240601);
  PortableCmac portable;
  MbedtlsCmac mbed;
  std::vector<std::uint8_t> msg(100);
  for (int i = 0; i < 4000; ++i) {
    Key key{};
    for (auto& b : key) b = static_cast<std::uint8_t>(rng());
    const std::size_t len = static_cast<std::size_t>(rng() % 101);
    for (auto& b : msg) b = static_cast<std::uint8_t>(rng());
    ASSERT_EQ(portable.set_key(key), Status::ok);
    ASSERT_EQ(mbed.set_key(key), Status::ok);
    Mac a{}, b{};
    ASSERT_EQ(portable.compute(msg.data(), len, a), Status::ok);
    const std::size_t cut = len == 0 ? 0 : static_cast<std::size_t>(rng() % (len + 1));
    ASSERT_EQ(mbed.begin(), Status::ok);
    ASSERT_EQ(mbed.update(msg.data(), cut), Status::ok);
    ASSERT_EQ(mbed.update(msg.data() + cut, len - cut), Status::ok);
    ASSERT_EQ(mbed.finish(b), Status::ok);
    ASSERT_EQ(a, b) << "case " << i << " len " << len;
  }
}
#endif

// ---- SecOC layer ----------------------------------------------------------------------------------

constexpr std::uint32_t kCmdId = 0x0A1;  // ACT_CMD_FIN1
constexpr std::uint32_t kEpoch = 7;

CanFrame command_frame(std::uint8_t value) {
  CanFrame f;
  f.id = kCmdId;
  f.len = 4;
  f.data[0] = 0x5A;  // stands for the codec's CRC-8
  f.data[1] = 0x03;
  f.data[2] = value;
  f.data[3] = 0x00;
  return f;
}

struct Link {
  HostCmac tx_engine, rx_engine;
  Sender tx{tx_engine, kCmdId, kActuatorProfile, FreshnessCounter::for_epoch(kEpoch)};
  Receiver rx{rx_engine, kCmdId, kActuatorProfile};
  Link() {
    EXPECT_EQ(tx_engine.set_key(kRfcKey), Status::ok);
    EXPECT_EQ(rx_engine.set_key(kRfcKey), Status::ok);
    rx.restore(tx.freshness().last_used());  // as after a sync
  }
  CanFrame send(std::uint8_t value) {
    CanFrame f = command_frame(value);
    EXPECT_EQ(tx.protect(f), Status::ok);
    return f;
  }
};

TEST(SecOc, ProfilesAndBudget) {
  EXPECT_EQ(auth_bytes(kActuatorProfile), 4u);
  EXPECT_EQ(auth_bytes(kSensorSampleProfile), 8u);
  EXPECT_EQ(attempts(kActuatorProfile), 1u);
  EXPECT_EQ(attempts(Profile{1, 3, 256}), 1u);
  EXPECT_EQ(attempts(Profile{1, 3, 257}), 2u);
  EXPECT_TRUE(is_valid(Profile{1, 3, 1024}));
  EXPECT_FALSE(is_valid(Profile{1, 3, 1025}));  // more than kMaxVerifyAttempts MACs per frame
  EXPECT_FALSE(is_valid(Profile{1, 2, 10}));    // a MAC under 24 bits
  EXPECT_FALSE(is_valid(Profile{0, 3, 10}));
  EXPECT_FALSE(is_valid(Profile{9, 3, 10}));
  EXPECT_FALSE(is_valid(Profile{1, 17, 10}));
  EXPECT_FALSE(is_valid(Profile{1, 3, 0}));
  EXPECT_TRUE(is_valid_data_id(0x7FF));
  EXPECT_FALSE(is_valid_data_id(0x800));
  EXPECT_TRUE(is_valid_data_id(kExtendedDataId | 0x1FFFFFFF));
  EXPECT_FALSE(is_valid_data_id(0x123 | kSyncDataId));
}

TEST(SecOc, TrailerIsTheTruncatedCmacOfIdPayloadFreshness) {
  // The layout, recomputed by hand: CMAC(K, id BE32 || payload || freshness BE64), MAC's first 3 bytes,
  // after the freshness's last byte.
  PortableCmac cmac;
  ASSERT_EQ(cmac.set_key(kRfcKey), Status::ok);
  Sender tx(cmac, kCmdId, kActuatorProfile, FreshnessCounter(0x0000000700000041ULL, 0x00000007FFFFFFFFULL));
  CanFrame f = command_frame(0x11);
  ASSERT_EQ(tx.protect(f), Status::ok);
  ASSERT_EQ(f.len, 8);
  const std::vector<std::uint8_t> m = {0x00, 0x00, 0x00, 0xA1, 0x5A, 0x03, 0x11, 0x00,
                                       0x00, 0x00, 0x00, 0x07, 0x00, 0x00, 0x00, 0x42};
  Mac mac{};
  ASSERT_EQ(cmac.compute(m.data(), m.size(), mac), Status::ok);
  EXPECT_EQ(f.data[4], 0x42);
  EXPECT_EQ(f.data[5], mac[0]);
  EXPECT_EQ(f.data[6], mac[1]);
  EXPECT_EQ(f.data[7], mac[2]);
  EXPECT_EQ(tx.freshness().last_used(), 0x0000000700000042ULL);
}

#if defined(SVFC_SECOC_HAVE_MBEDTLS)
TEST(SecOc, BothBackendsProduceTheSameFrames) {
  PortableCmac p;
  MbedtlsCmac m;
  ASSERT_EQ(p.set_key(kRfcKey), Status::ok);
  ASSERT_EQ(m.set_key(kRfcKey), Status::ok);
  Sender a(p, kCmdId, kActuatorProfile, FreshnessCounter::for_epoch(3));
  Sender b(m, kCmdId, kActuatorProfile, FreshnessCounter::for_epoch(3));
  for (int i = 0; i < 300; ++i) {
    CanFrame fa = command_frame(static_cast<std::uint8_t>(i)), fb = fa;
    ASSERT_EQ(a.protect(fa), Status::ok);
    ASSERT_EQ(b.protect(fb), Status::ok);
    ASSERT_EQ(fa.data, fb.data);
  }
}
#endif

TEST(SecOc, RoundTripStripsTheTrailer) {
  Link l;
  for (int i = 0; i < 600; ++i) {  // past several wraps of the 8-bit truncated freshness
    CanFrame f = l.send(static_cast<std::uint8_t>(i));
    ASSERT_EQ(f.len, 8);
    ASSERT_EQ(l.rx.verify(f), Status::ok) << i;
    EXPECT_EQ(f.len, 4);
    EXPECT_EQ(f.data[2], static_cast<std::uint8_t>(i));
    EXPECT_EQ(f.data[4], 0);
  }
  EXPECT_EQ(l.rx.counters().accepted, 600u);
  EXPECT_EQ(l.rx.lost(), 0u);
  EXPECT_EQ(l.rx.last_freshness(), (std::uint64_t{kEpoch} << 32) + 600);
}

TEST(SecOc, ReplayIsRejected) {
  Link l;
  const CanFrame first = l.send(1);
  const CanFrame second = l.send(2);
  CanFrame f = first;
  ASSERT_EQ(l.rx.verify(f), Status::ok);
  f = first;
  EXPECT_EQ(l.rx.verify(f), Status::replayed);  // the same frame again
  f = second;
  ASSERT_EQ(l.rx.verify(f), Status::ok);
  f = first;
  EXPECT_EQ(l.rx.verify(f), Status::replayed);  // an older frame
  f = second;
  EXPECT_EQ(l.rx.verify(f), Status::replayed);
  // A frame recorded 200 frames ago is still recognised as a replay.
  const CanFrame old = l.send(3);
  for (int i = 0; i < 200; ++i) {
    CanFrame g = l.send(4);
    ASSERT_EQ(l.rx.verify(g), Status::ok);
  }
  f = old;
  EXPECT_EQ(l.rx.verify(f), Status::replayed);
  EXPECT_EQ(l.rx.counters().replayed, 4u);
  EXPECT_EQ(l.rx.counters().bad_mac, 0u);
  // A rejection changes no state: the next genuine frame is accepted.
  f = l.send(5);
  EXPECT_EQ(l.rx.verify(f), Status::ok);
}

TEST(SecOc, ReorderedFrameIsRejectedAsReplay) {
  Link l;
  const CanFrame a = l.send(1);
  const CanFrame b = l.send(2);
  CanFrame f = b;
  ASSERT_EQ(l.rx.verify(f), Status::ok);
  EXPECT_EQ(l.rx.lost(), 1u);
  f = a;
  EXPECT_EQ(l.rx.verify(f), Status::replayed);
}

TEST(SecOc, EveryFlippedBitIsRejected) {
  Link l;
  const CanFrame genuine = l.send(0x77);
  const std::uint64_t last = l.rx.last_freshness();
  // Payload, truncated freshness and MAC: all 64 bits of the secured frame.
  for (unsigned bit = 0; bit < 64; ++bit) {
    CanFrame f = genuine;
    f.data[bit / 8] = static_cast<std::uint8_t>(f.data[bit / 8] ^ (1U << (bit % 8)));
    const Status s = l.rx.verify(f);
    EXPECT_TRUE(s == Status::bad_mac || s == Status::replayed) << "bit " << bit << ": " << to_string(s);
    EXPECT_NE(s, Status::ok) << "bit " << bit;
    EXPECT_EQ(l.rx.last_freshness(), last);
  }
  // Every bit of the 11-bit ID: a receiver of that other data ID (equally synchronised) refuses the frame.
  for (unsigned bit = 0; bit < 11; ++bit) {
    const std::uint32_t other = kCmdId ^ (1U << bit);
    Receiver rx(l.rx_engine, other, kActuatorProfile);
    rx.restore(last);
    CanFrame f = genuine;
    f.id = other;
    EXPECT_EQ(rx.verify(f), Status::bad_mac) << "ID bit " << bit;
  }
  // The same number as an extended ID is another data ID.
  {
    Receiver rx(l.rx_engine, kCmdId | kExtendedDataId, kActuatorProfile);
    rx.restore(last);
    CanFrame f = genuine;
    f.extended = true;
    EXPECT_EQ(rx.verify(f), Status::bad_mac);
  }
  // A flipped bit of the full freshness (above the truncated byte) is caught by the MAC too.
  for (unsigned bit = 8; bit < 64; ++bit) {
    const Segment seg{genuine.data.data(), 4};
    EXPECT_EQ(check_mac(l.rx_engine, kActuatorProfile, kCmdId, &seg, 1, (last + 1) ^ (std::uint64_t{1} << bit),
                        genuine.data.data() + 5),
              Status::bad_mac)
        << "freshness bit " << bit;
  }
  // The untouched frame still verifies: the rejections changed nothing.
  CanFrame f = genuine;
  EXPECT_EQ(l.rx.verify(f), Status::ok);
  EXPECT_GE(l.rx.counters().bad_mac, 60u);
}

TEST(SecOc, WrongKeyIsBadMac) {
  Link l;
  HostCmac other;
  Key k = kRfcKey;
  k[15] ^= 1;
  ASSERT_EQ(other.set_key(k), Status::ok);
  Receiver rx(other, kCmdId, kActuatorProfile);
  rx.restore(l.rx.last_freshness());
  CanFrame f = l.send(1);
  EXPECT_EQ(rx.verify(f), Status::bad_mac);
}

TEST(SecOc, WindowEdgesWithOneAttempt) {
  // kActuatorProfile: 8-bit truncated freshness, window 255: up to 254 lost frames are absorbed.
  Link l;
  for (int i = 0; i < 254; ++i) (void)l.send(0);
  CanFrame f = l.send(1);  // freshness last + 255: the window's edge
  EXPECT_EQ(l.rx.verify(f), Status::ok);
  EXPECT_EQ(l.rx.lost(), 254u);
  for (int i = 0; i < 255; ++i) (void)l.send(0);
  f = l.send(2);  // last + 256: same low byte as last, outside the window
  EXPECT_EQ(l.rx.verify(f), Status::bad_mac);
  f = l.send(3);  // last + 257 looks like last + 1: the MAC refuses the wrong reconstruction
  EXPECT_EQ(l.rx.verify(f), Status::bad_mac);
  EXPECT_FALSE(l.rx.needs_sync());
  for (int i = 0; i < 2; ++i) {
    f = l.send(4);
    EXPECT_EQ(l.rx.verify(f), Status::bad_mac);
  }
  EXPECT_TRUE(l.rx.needs_sync());  // kResyncAfterRejections consecutive rejections
}

TEST(SecOc, WiderWindowTriesFurtherCandidates) {
  // 8-bit truncated freshness with a window of 1000: up to 4 candidates one modulus apart.
  const Profile p{1, 3, 1000};
  HostCmac te, re;
  ASSERT_EQ(te.set_key(kRfcKey), Status::ok);
  ASSERT_EQ(re.set_key(kRfcKey), Status::ok);
  Sender tx(te, kCmdId, p, FreshnessCounter::for_epoch(1));
  Receiver rx(re, kCmdId, p);
  rx.restore(tx.freshness().last_used());
  auto send = [&tx] {
    CanFrame f = command_frame(9);
    EXPECT_EQ(tx.protect(f), Status::ok);
    return f;
  };
  for (int i = 0; i < 700; ++i) (void)send();
  CanFrame f = send();  // last + 701: the third candidate
  EXPECT_EQ(rx.verify(f), Status::ok);
  EXPECT_EQ(rx.lost(), 700u);
  for (int i = 0; i < 999; ++i) (void)send();
  f = send();  // last + 1000: the edge
  EXPECT_EQ(rx.verify(f), Status::ok);
  for (int i = 0; i < 1000; ++i) (void)send();
  f = send();  // last + 1001: outside
  EXPECT_EQ(rx.verify(f), Status::bad_mac);
}

TEST(SecOc, ReconstructionCandidates) {
  FreshnessWindow w;
  w.accept(0x1234'5678'9ABC'DEF0ULL);
  auto c = w.reconstruct(kActuatorProfile, 0xF1);
  ASSERT_EQ(c.forward_count, 1);
  EXPECT_EQ(c.forward[0], 0x1234'5678'9ABC'DEF1ULL);
  ASSERT_TRUE(c.has_stale);
  EXPECT_EQ(c.stale, 0x1234'5678'9ABC'DDF1ULL);
  c = w.reconstruct(kActuatorProfile, 0xF0);  // the same low byte: only the last value itself is stale
  EXPECT_EQ(c.forward_count, 0);
  EXPECT_EQ(c.stale, 0x1234'5678'9ABC'DEF0ULL);
  c = w.reconstruct(kActuatorProfile, 0xEF);  // last + 255
  ASSERT_EQ(c.forward_count, 1);
  EXPECT_EQ(c.forward[0], 0x1234'5678'9ABC'DFEFULL);
  // Complete freshness: forward only within the window, never backwards.
  c = w.reconstruct(kSyncProfile, 0x1234'5678'9ABC'DEF0ULL);
  EXPECT_EQ(c.forward_count, 0);
  EXPECT_TRUE(c.has_stale);
  c = w.reconstruct(kSyncProfile, 0xFFFF'FFFF'FFFF'FFFFULL);
  EXPECT_EQ(c.forward_count, 1);
  // No candidate past 2^64 - 1.
  FreshnessWindow top;
  top.accept(0xFFFF'FFFF'FFFF'FFFEULL);
  c = top.reconstruct(kActuatorProfile, 0x00);
  EXPECT_EQ(c.forward_count, 0);
  c = top.reconstruct(kActuatorProfile, 0xFF);
  EXPECT_EQ(c.forward_count, 1);
  // Accepting never moves the window back.
  w.accept(5);
  EXPECT_EQ(w.last(), 0x1234'5678'9ABC'DEF0ULL);
}

TEST(SecOc, FreshnessNeverRepeatsAndStopsAtItsLimit) {
  FreshnessCounter c = FreshnessCounter::for_epoch(2);
  std::uint64_t a = 0, b = 0;
  ASSERT_EQ(c.next(a), Status::ok);
  ASSERT_EQ(c.next(b), Status::ok);
  EXPECT_EQ(a, (std::uint64_t{2} << 32) + 1);
  EXPECT_EQ(b, a + 1);
  EXPECT_EQ(c.remaining(), 0xFFFF'FFFFULL - 2);
  // Epoch ranges are disjoint: the last value of epoch 2 is below the first of epoch 3.
  EXPECT_LT((std::uint64_t{2} << 32) | 0xFFFF'FFFFULL, (std::uint64_t{3} << 32) + 1);

  PortableCmac cmac;
  ASSERT_EQ(cmac.set_key(kRfcKey), Status::ok);
  Sender tx(cmac, kCmdId, kActuatorProfile, FreshnessCounter(99, 100));
  CanFrame f = command_frame(1);
  ASSERT_EQ(tx.protect(f), Status::ok);
  f = command_frame(2);
  const CanFrame before = f;
  EXPECT_EQ(tx.protect(f), Status::out_of_range);
  EXPECT_EQ(f.len, before.len);
  EXPECT_EQ(f.data, before.data);
  std::uint8_t sync[kSyncMessageBytes];
  EXPECT_EQ(tx.sync_message(nullptr, 0, sync), Status::out_of_range);
}

TEST(SecOc, AChallengedSyncAtTheReceiversOwnFreshnessEndsARunOfRejections) {
  HostCmac te, re;
  ASSERT_EQ(te.set_key(kRfcKey), Status::ok);
  ASSERT_EQ(re.set_key(kRfcKey), Status::ok);
  Sender tx(te, kCmdId, kActuatorProfile, FreshnessCounter::for_epoch(2));
  Receiver rx(re, kCmdId, kActuatorProfile);
  rx.restore(std::uint64_t{2} << 32U);
  CanFrame f = command_frame(1);
  ASSERT_EQ(tx.protect(f), Status::ok);
  ASSERT_EQ(rx.verify(f), Status::ok);
  // Garbage from elsewhere: four rejections, the receiver asks for a sync though it is in step.
  for (std::uint8_t i = 0; i < Receiver::kResyncAfterRejections; ++i) {
    CanFrame g = f;
    g.data[2] = static_cast<std::uint8_t>(g.data[2] ^ (1U << i));
    EXPECT_NE(rx.verify(g), Status::ok);
  }
  ASSERT_TRUE(rx.needs_sync());
  // The sender's answer names its last used value, which is the receiver's: authentic by the challenge.
  const std::uint8_t nonce[8] = {9, 9, 9, 9, 0, 0, 0, 1};
  std::uint8_t msg[kSyncMessageBytes];
  ASSERT_EQ(authenticate(te, kSyncProfile, kCmdId | kSyncDataId, nonce, sizeof nonce, tx.freshness().last_used(), msg,
                         sizeof msg),
            Status::ok);
  EXPECT_EQ(rx.accept_sync(msg, sizeof msg, nonce, sizeof nonce), Status::ok);
  EXPECT_FALSE(rx.needs_sync());
  EXPECT_EQ(rx.last_freshness(), (std::uint64_t{2} << 32U) + 1U);
  EXPECT_EQ(rx.accept_sync(msg, sizeof msg, nonce, sizeof nonce), Status::replayed) << "not asking any more";
  // An unchallenged one at the same value never counts as a proof.
  for (std::uint8_t i = 0; i < Receiver::kResyncAfterRejections; ++i) {
    CanFrame g = f;
    g.data[3] = static_cast<std::uint8_t>(g.data[3] ^ (1U << i));
    EXPECT_NE(rx.verify(g), Status::ok);
  }
  ASSERT_EQ(authenticate(te, kSyncProfile, kCmdId | kSyncDataId, static_cast<const Segment*>(nullptr), 0,
                         tx.freshness().last_used(), msg, sizeof msg),
            Status::ok);
  EXPECT_EQ(rx.accept_sync(msg, sizeof msg, nullptr, 0), Status::replayed);
  EXPECT_TRUE(rx.needs_sync());
}

TEST(SecOc, UnsynchronisedReceiverAcceptsOnlyAChallengedSync) {
  HostCmac te, re;
  ASSERT_EQ(te.set_key(kRfcKey), Status::ok);
  ASSERT_EQ(re.set_key(kRfcKey), Status::ok);
  Sender tx(te, kCmdId, kActuatorProfile, FreshnessCounter::for_epoch(5));
  Receiver rx(re, kCmdId, kActuatorProfile);  // e.g. just rebooted
  EXPECT_TRUE(rx.needs_sync());
  CanFrame f = command_frame(1);
  ASSERT_EQ(tx.protect(f), Status::ok);
  EXPECT_EQ(rx.verify(f), Status::replayed);  // nothing can be shown fresh yet

  std::uint8_t msg[kSyncMessageBytes];
  ASSERT_EQ(tx.sync_message(nullptr, 0, msg), Status::ok);
  EXPECT_EQ(rx.accept_sync(msg, sizeof msg, nullptr, 0), Status::replayed);  // could be an old one

  const std::uint8_t challenge[8] = {0, 0, 0, 9, 0, 0, 0, 1};  // the receiver's nonce (its own counter)
  const std::uint8_t wrong[8] = {0, 0, 0, 9, 0, 0, 0, 2};
  ASSERT_EQ(tx.sync_message(challenge, sizeof challenge, msg), Status::ok);
  EXPECT_EQ(rx.accept_sync(msg, sizeof msg, wrong, sizeof wrong), Status::bad_mac);
  EXPECT_EQ(rx.accept_sync(msg, sizeof msg - 1, challenge, sizeof challenge), Status::bad_length);
  std::uint8_t tampered[kSyncMessageBytes];
  std::memcpy(tampered, msg, sizeof msg);
  tampered[7] ^= 0x40;  // a bit of the carried freshness
  EXPECT_EQ(rx.accept_sync(tampered, sizeof tampered, challenge, sizeof challenge), Status::bad_mac);
  ASSERT_EQ(rx.accept_sync(msg, sizeof msg, challenge, sizeof challenge), Status::ok);
  EXPECT_TRUE(rx.synchronised());
  EXPECT_FALSE(rx.needs_sync());
  EXPECT_EQ(rx.last_freshness(), tx.freshness().last_used());
  EXPECT_EQ(rx.accept_sync(msg, sizeof msg, challenge, sizeof challenge), Status::replayed);  // once only

  f = command_frame(2);
  ASSERT_EQ(tx.protect(f), Status::ok);
  EXPECT_EQ(rx.verify(f), Status::ok);
  EXPECT_EQ(rx.counters().syncs, 1u);
}

TEST(SecOc, SenderRebootResynchronisesThroughAPeriodicSync) {
  HostCmac te, re;
  ASSERT_EQ(te.set_key(kRfcKey), Status::ok);
  ASSERT_EQ(re.set_key(kRfcKey), Status::ok);
  Sender boot1(te, kCmdId, kActuatorProfile, FreshnessCounter::for_epoch(10));
  Receiver rx(re, kCmdId, kActuatorProfile);
  rx.restore(boot1.freshness().last_used());
  std::uint8_t old_sync[kSyncMessageBytes];
  ASSERT_EQ(boot1.sync_message(nullptr, 0, old_sync), Status::ok);
  ASSERT_EQ(rx.accept_sync(old_sync, sizeof old_sync, nullptr, 0), Status::ok);
  for (int i = 0; i < 10; ++i) {
    CanFrame f = command_frame(1);
    ASSERT_EQ(boot1.protect(f), Status::ok);
    ASSERT_EQ(rx.verify(f), Status::ok);
  }
  // The sender reboots into epoch 11: its frames are far ahead of the receiver's window.
  Sender boot2(te, kCmdId, kActuatorProfile, FreshnessCounter::for_epoch(11));
  for (int i = 0; i < 4; ++i) {
    CanFrame f = command_frame(2);
    ASSERT_EQ(boot2.protect(f), Status::ok);
    EXPECT_NE(rx.verify(f), Status::ok);
  }
  EXPECT_TRUE(rx.needs_sync());
  // A replayed sync of the previous boot does not help an attacker...
  EXPECT_EQ(rx.accept_sync(old_sync, sizeof old_sync, nullptr, 0), Status::replayed);
  // ...the new boot's periodic sync (full freshness, authenticated) moves the synchronised receiver on.
  std::uint8_t msg[kSyncMessageBytes];
  ASSERT_EQ(boot2.sync_message(nullptr, 0, msg), Status::ok);
  ASSERT_EQ(rx.accept_sync(msg, sizeof msg, nullptr, 0), Status::ok);
  EXPECT_FALSE(rx.needs_sync());
  CanFrame f = command_frame(3);
  ASSERT_EQ(boot2.protect(f), Status::ok);
  EXPECT_EQ(rx.verify(f), Status::ok);
}

TEST(SecOc, SensorSampleAuthenticatorOnClassicCan) {
  // Three full 8-byte sensor frames and one authenticator frame (0x113: 16-bit freshness + 48-bit MAC
  // over the three payloads).
  constexpr std::uint32_t kAuthId = 0x113;
  HostCmac te, re;
  ASSERT_EQ(te.set_key(kRfcKey), Status::ok);
  ASSERT_EQ(re.set_key(kRfcKey), Status::ok);
  Sender tx(te, kAuthId, kSensorSampleProfile, FreshnessCounter::for_epoch(4));
  Receiver rx(re, kAuthId, kSensorSampleProfile);
  rx.restore(tx.freshness().last_used());
  std::uint8_t att[8] = {1, 2, 3, 4, 5, 6, 7, 8}, rates[8] = {9, 10, 11, 12, 13, 14, 15, 16},
               vel[8] = {17, 18, 19, 20, 21, 22, 23, 24};
  const Segment sample[3] = {{att, 8}, {rates, 8}, {vel, 8}};
  std::uint8_t auth[8];
  ASSERT_EQ(tx.authenticate(sample, 3, auth, sizeof auth), Status::ok);
  EXPECT_EQ(rx.verify(sample, 3, auth, 7), Status::bad_length);
  // Any bit of any of the three frames.
  for (unsigned bit = 0; bit < 3 * 64; ++bit) {
    std::uint8_t* frame = bit < 64 ? att : bit < 128 ? rates : vel;
    frame[(bit % 64) / 8] ^= static_cast<std::uint8_t>(1U << (bit % 8));
    EXPECT_EQ(rx.verify(sample, 3, auth, sizeof auth), Status::bad_mac) << "bit " << bit;
    frame[(bit % 64) / 8] ^= static_cast<std::uint8_t>(1U << (bit % 8));
  }
  // Frames swapped between samples' positions are refused too.
  const Segment swapped[3] = {{rates, 8}, {att, 8}, {vel, 8}};
  EXPECT_EQ(rx.verify(swapped, 3, auth, sizeof auth), Status::bad_mac);
  EXPECT_EQ(rx.verify(sample, 3, auth, sizeof auth), Status::ok);
  EXPECT_EQ(rx.verify(sample, 3, auth, sizeof auth), Status::replayed);
}

TEST(SecOc, SensorSampleInOneCanFdFrame) {
  // CAN FD: the three 8-byte payloads and the 8-byte authenticator in one 32-byte frame.
  constexpr std::uint32_t kFdSampleId = 0x118;
  HostCmac te, re;
  ASSERT_EQ(te.set_key(kRfcKey), Status::ok);
  ASSERT_EQ(re.set_key(kRfcKey), Status::ok);
  Sender tx(te, kFdSampleId, kSensorSampleProfile, FreshnessCounter::for_epoch(4));
  Receiver rx(re, kFdSampleId, kSensorSampleProfile);
  rx.restore(tx.freshness().last_used());
  CanFrame f;
  f.id = kFdSampleId;
  f.fd = true;
  f.brs = true;
  f.len = 24;
  for (std::size_t i = 0; i < 24; ++i) f.data[i] = static_cast<std::uint8_t>(3 * i + 1);
  ASSERT_EQ(tx.protect(f), Status::ok);
  EXPECT_EQ(f.len, 32);
  EXPECT_TRUE(is_well_formed(f));
  CanFrame g = f;
  g.data[13] ^= 0x10;
  EXPECT_EQ(rx.verify(g), Status::bad_mac);
  ASSERT_EQ(rx.verify(f), Status::ok);
  EXPECT_EQ(f.len, 24);
  EXPECT_EQ(f.data[23], 70);
}

TEST(SecOc, FrameBudgetAndArgumentErrors) {
  PortableCmac cmac;
  ASSERT_EQ(cmac.set_key(kRfcKey), Status::ok);
  Sender tx(cmac, kCmdId, kActuatorProfile, FreshnessCounter::for_epoch(1));
  CanFrame f = command_frame(0);
  f.len = 5;  // 5 + 4 > 8
  EXPECT_EQ(tx.protect(f), Status::invalid_argument);
  f = command_frame(0);
  f.id = kCmdId + 1;
  EXPECT_EQ(tx.protect(f), Status::invalid_argument);  // not this sender's data ID
  f = command_frame(0);
  f.rtr = true;
  EXPECT_EQ(tx.protect(f), Status::invalid_argument);
  f = command_frame(0);
  f.fd = true;
  f.len = 21;  // 25 is no CAN FD length
  EXPECT_EQ(tx.protect(f), Status::invalid_argument);
  f.len = 20;
  EXPECT_EQ(tx.protect(f), Status::ok);
  EXPECT_EQ(f.len, 24);
  EXPECT_EQ(tx.freshness().last_used(), (std::uint64_t{1} << 32) + 1);  // failures consumed nothing

  std::uint8_t buf[8] = {};
  std::size_t out = 0;
  EXPECT_EQ(tx.protect(buf, 5, sizeof buf, out), Status::invalid_argument);
  EXPECT_EQ(tx.protect(nullptr, 0, 8, out), Status::invalid_argument);
  EXPECT_EQ(tx.protect(buf, 4, 3, out), Status::invalid_argument);
  ASSERT_EQ(tx.protect(buf, 4, sizeof buf, out), Status::ok);
  EXPECT_EQ(out, 8u);

  Sender bad(cmac, 0x800, kActuatorProfile, FreshnessCounter::for_epoch(1));  // not an 11-bit ID
  EXPECT_EQ(bad.protect(buf, 4, sizeof buf, out), Status::invalid_argument);
  Sender bad_profile(cmac, kCmdId, Profile{1, 2, 1}, FreshnessCounter::for_epoch(1));
  EXPECT_EQ(bad_profile.protect(buf, 4, sizeof buf, out), Status::invalid_argument);

  PortableCmac unkeyed;
  Sender no_key(unkeyed, kCmdId, kActuatorProfile, FreshnessCounter::for_epoch(1));
  EXPECT_EQ(no_key.protect(buf, 4, sizeof buf, out), Status::not_initialised);
  Receiver rx_no_key(unkeyed, kCmdId, kActuatorProfile);
  rx_no_key.restore(1);
  std::size_t payload = 0;
  EXPECT_EQ(rx_no_key.verify(buf, 8, payload), Status::not_initialised);

  Receiver rx(cmac, kCmdId, kActuatorProfile);
  rx.restore(0);
  EXPECT_EQ(rx.verify(buf, 3, payload), Status::bad_length);
  EXPECT_EQ(rx.verify(nullptr, 8, payload), Status::invalid_argument);
  CanFrame e = command_frame(0);
  e.error = true;
  EXPECT_EQ(rx.verify(e), Status::bad_format);
  e = command_frame(0);
  e.id = 0x0A2;
  EXPECT_EQ(rx.verify(e), Status::unknown_id);
  e = command_frame(0);
  e.len = 3;
  EXPECT_EQ(rx.verify(e), Status::bad_length);
  // Rejections are frame rejections of the project's vocabulary (RejectCounts counts them).
  EXPECT_TRUE(is_frame_rejection(Status::bad_mac));
  EXPECT_TRUE(is_frame_rejection(Status::replayed));
}

}  // namespace
}  // namespace svfc::hal::secoc
