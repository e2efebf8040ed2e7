// SPDX-License-Identifier: BSD-3-Clause
// Per-frame authentication never allocates: every heap entry point is counted around protect() and
// verify() of 10,000 frames, for each CMAC backend (mbedTLS allocates its contexts in set_key() only).
// Replaces malloc: its own executable, not built under the sanitizers (they own malloc).
#include <gtest/gtest.h>

#include <cstdlib>

#include "counting_allocator.hpp"

#include "svfc/hal/secoc/secoc.hpp"

using svfc::test::g_allocations;
using svfc::test::g_armed;

namespace svfc::hal::secoc {
namespace {

template <typename Engine> void frames_without_allocation() {
  Engine te, re;
  const Key key = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16};
  // The counter works: an allocation while armed is seen.
  g_allocations = 0;
  g_armed = true;
  void* volatile probe = std::malloc(8);
  g_armed = false;
  std::free(probe);
  ASSERT_EQ(g_allocations.load(), 1);

  ASSERT_EQ(te.set_key(key), Status::ok);  // may allocate (mbedTLS)
  ASSERT_EQ(re.set_key(key), Status::ok);
  Sender tx(te, 0x0A0, kActuatorProfile, FreshnessCounter::for_epoch(1));
  Receiver rx(re, 0x0A0, kActuatorProfile);
  rx.restore(tx.freshness().last_used());
  g_allocations = 0;
  g_armed = true;
  int ok = 0;
  for (int i = 0; i < 10000; ++i) {
    CanFrame f;
    f.id = 0x0A0;
    f.len = 4;
    f.data[2] = static_cast<std::uint8_t>(i);
    if (tx.protect(f) == Status::ok && rx.verify(f) == Status::ok) ++ok;
    if (i % 100 == 0) {
      CanFrame g = f;
      g.len = 8;
      (void)rx.verify(g);  // a rejection path too
    }
  }
  g_armed = false;
  EXPECT_EQ(ok, 10000);
  EXPECT_EQ(g_allocations.load(), 0);
}

TEST(SecOcNoAlloc, PortableBackend) { frames_without_allocation<PortableCmac>(); }
#if defined(SVFC_SECOC_HAVE_MBEDTLS)
TEST(SecOcNoAlloc, MbedtlsBackend) { frames_without_allocation<MbedtlsCmac>(); }
#endif

}  // namespace
}  // namespace svfc::hal::secoc
