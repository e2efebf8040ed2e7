// SPDX-License-Identifier: BSD-3-Clause
// SocketCanBus over a real vcan0 (label hil: inside scripts/vcan-vm.sh, skipped where the kernel has no CAN):
// the acceptance filters (the kernel's, and in user space without the SOL_CAN_RAW options), the transmit
// deadline, error frames and bus-off, frames lost to a full receive queue (SO_RXQ_OVFL), and the refusals of a
// closed bus and of frames it cannot carry. The IDs are this
// file's own (0x3A0-0x3AF, 0x1ABCD000-), with filters wherever another test's traffic could interfere.
#include <gtest/gtest.h>

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <vector>

#include "svfc/hal/socketcan_bus.hpp"

namespace svfc::hal {
namespace {

bool have_vcan() {
  SocketCanBus b;
  return b.open("vcan0") == Status::ok;
}

#define REQUIRE_VCAN() \
  if (!have_vcan()) GTEST_SKIP() << "NOT RUN: no vcan0 on this kernel; run through scripts/vcan-vm.sh"

CanFrame frame(std::uint32_t id, bool extended = false, std::uint8_t len = 2) {
  CanFrame f;
  f.id = id;
  f.extended = extended;
  f.len = len;
  for (std::uint8_t i = 0; i < len; ++i) f.data[i] = static_cast<std::uint8_t>(0xA0 + i);
  return f;
}

/// Everything `b` has received within about 50 ms, in order.
std::vector<CanFrame> drain(SocketCanBus& b) {
  std::vector<CanFrame> got;
  while (b.wait_readable(50000) == Status::ok) {
    for (CanFrame f; b.receive(f) == Status::ok;) got.push_back(f);
  }
  return got;
}

/// How many frames in `got` have this ID and format.
int count(const std::vector<CanFrame>& got, std::uint32_t id, bool extended) {
  int n = 0;
  for (const CanFrame& f : got) n += (!f.error && f.id == id && f.extended == extended) ? 1 : 0;
  return n;
}

/// A raw socket puts an error frame (bus-off) on vcan0, as a controller's driver reports one.
void put_bus_off_error_frame() {
  const int s = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  ASSERT_GE(s, 0);
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, "vcan0", IFNAMSIZ - 1);
  ASSERT_EQ(::ioctl(s, SIOCGIFINDEX, &ifr), 0);
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  ASSERT_EQ(::bind(s, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  can_frame err{};
  err.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  err.len = CAN_ERR_DLC;
  ASSERT_EQ(::write(s, &err, sizeof err), static_cast<ssize_t>(sizeof err));
  ::close(s);
}

/// A sender and a receiver on vcan0, the receiver filtered to `filter` (other tests' traffic kept out).
void open_pair(SocketCanBus& tx, SocketCanBus& rx, const CanFilter& filter, RxOptions raw = RxOptions::required) {
  ASSERT_EQ(tx.open("vcan0"), Status::ok);
  ASSERT_EQ(rx.open("vcan0", nullptr, SocketCanOptions{.rx = raw}), Status::ok);
  ASSERT_EQ(rx.rx_options(), raw != RxOptions::none) << "a real kernel grants every receive-side option";
  ASSERT_EQ(rx.set_filters(&filter, 1), Status::ok);
}

/// The filters' semantics (can_bus.hpp), the same from the kernel (raw options) and in user space (none).
void filters_pass_their_ids_in_their_format_only(RxOptions raw) {
  SocketCanBus tx, rx;
  // Base frames 0x3A0-0x3A3 only (mask 0x7FC): 0x3A4 and the extended 0x3A0 must not pass.
  open_pair(tx, rx, CanFilter{0x3A0, 0x7FC, false}, raw);
  if (::testing::Test::HasFatalFailure()) return;
  for (const CanFrame& f : {frame(0x3A0), frame(0x3A3), frame(0x3A4), frame(0x3A0, true)}) {
    ASSERT_EQ(tx.send(f), Status::ok);
  }
  std::vector<CanFrame> got = drain(rx);
  EXPECT_EQ(count(got, 0x3A0, false), 1);
  EXPECT_EQ(count(got, 0x3A3, false), 1);
  EXPECT_EQ(count(got, 0x3A4, false), 0);
  EXPECT_EQ(count(got, 0x3A0, true), 0) << "the format is part of the filter";
  EXPECT_EQ(got.size(), 2u) << "nothing else passes the filter";
  // An extended filter: 0x1ABCD000-0x1ABCDFFF, extended only.
  const CanFilter ext{0x1ABCD000, 0x1FFFF000, true};
  ASSERT_EQ(rx.set_filters(&ext, 1), Status::ok);
  ASSERT_EQ(tx.send(frame(0x1ABCD123, true)), Status::ok);
  ASSERT_EQ(tx.send(frame(0x1ABCE000, true)), Status::ok);
  ASSERT_EQ(tx.send(frame(0x3A1)), Status::ok);
  got = drain(rx);
  EXPECT_EQ(count(got, 0x1ABCD123, true), 1);
  EXPECT_EQ(got.size(), 1u);
  // No filter: everything again.
  ASSERT_EQ(rx.set_filters(nullptr, 0), Status::ok);
  ASSERT_EQ(tx.send(frame(0x3A5)), Status::ok);
  ASSERT_EQ(tx.send(frame(0x1ABCE001, true)), Status::ok);
  got = drain(rx);
  EXPECT_EQ(count(got, 0x3A5, false), 1);
  EXPECT_EQ(count(got, 0x1ABCE001, true), 1);
  // Refused: more filters than kMaxFilters, or none given for n > 0.
  CanFilter many[kMaxFilters + 1]{};
  EXPECT_EQ(rx.set_filters(many, kMaxFilters + 1), Status::invalid_argument);
  EXPECT_EQ(rx.set_filters(nullptr, 1), Status::invalid_argument);
  EXPECT_EQ(rx.set_filters(many, kMaxFilters), Status::ok);
  // In user space the refused frames are counted: at least the three this test sent past the filters (other
  // tests' frames on vcan0 add to it); the kernel's filter counts none.
  if (raw == RxOptions::none) {
    EXPECT_GE(rx.counters().rx_filtered, 3u);
  } else {
    EXPECT_EQ(rx.counters().rx_filtered, 0u);
  }
}

TEST(SocketCan, FiltersPassTheirIdsInTheirFormatOnly) {
  REQUIRE_VCAN();
  filters_pass_their_ids_in_their_format_only(RxOptions::required);
}

TEST(SocketCan, FiltersInUserSpaceWithoutTheRxOptionsPassTheSameFrames) {
  REQUIRE_VCAN();
  filters_pass_their_ids_in_their_format_only(RxOptions::none);
}

TEST(SocketCan, WithoutTheRxOptionsNoErrorFrameArrives) {
  REQUIRE_VCAN();
  SocketCanBus rx, marker;
  ASSERT_EQ(rx.open("vcan0", nullptr, SocketCanOptions{.rx = RxOptions::none}), Status::ok);
  const CanFilter only{0x3AA, 0x7FF, false};
  ASSERT_EQ(rx.set_filters(&only, 1), Status::ok);
  // An error frame, then a data frame that passes: the data frame arrives, the error frame does not (the
  // socket's default error mask is empty).
  put_bus_off_error_frame();
  if (::testing::Test::HasFatalFailure()) return;
  ASSERT_EQ(marker.open("vcan0"), Status::ok);
  ASSERT_EQ(marker.send(frame(0x3AA)), Status::ok);
  const std::vector<CanFrame> got = drain(rx);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_FALSE(got[0].error);
  EXPECT_EQ(got[0].id, 0x3AAu);
  EXPECT_EQ(rx.counters().rx_error_frames, 0u);
  EXPECT_EQ(rx.counters().rx_frames, 1u);
}

TEST(SocketCan, AFrameWhoseDeadlineHasPassedIsNotSentAndIsCounted) {
  REQUIRE_VCAN();
  SocketCanBus tx, rx;
  open_pair(tx, rx, CanFilter{0x3A6, 0x7FF, false});
  if (HasFatalFailure()) return;
  const std::uint64_t now = tx.now_us();
  ASSERT_GT(now, 1u);
  EXPECT_EQ(tx.send(frame(0x3A6), now - 1), Status::tx_deadline_missed);
  EXPECT_EQ(tx.counters().tx_deadline_missed, 1u);
  EXPECT_EQ(tx.counters().tx_frames, 0u);
  EXPECT_EQ(tx.send(frame(0x3A6), tx.now_us() + 1000000), Status::ok) << "a deadline a second away is met";
  EXPECT_EQ(count(drain(rx), 0x3A6, false), 1) << "only the frame that met its deadline went out";
}

TEST(SocketCan, ErrorFramesComeBackFlaggedAndBusOffIsCounted) {
  REQUIRE_VCAN();
  SocketCanBus rx;
  ASSERT_EQ(rx.open("vcan0"), Status::ok);
  const CanFilter only{0x3A7, 0x7FF, false};  // data frames filtered out; error frames are not data frames
  ASSERT_EQ(rx.set_filters(&only, 1), Status::ok);
  put_bus_off_error_frame();
  if (::testing::Test::HasFatalFailure()) return;
  const std::vector<CanFrame> got = drain(rx);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_TRUE(got[0].error);
  EXPECT_EQ(got[0].id, static_cast<std::uint32_t>(CAN_ERR_BUSOFF));
  EXPECT_EQ(rx.counters().rx_error_frames, 1u);
  EXPECT_EQ(rx.counters().bus_off_events, 1u);
  EXPECT_EQ(rx.counters().rx_frames, 0u) << "an error frame is not a data frame";
}

TEST(SocketCan, FramesLostToAFullReceiveQueueAreCountedExactly) {
  REQUIRE_VCAN();
  SocketCanBus tx, rx;
  open_pair(tx, rx, CanFilter{0x3A8, 0x7FF, false});
  if (HasFatalFailure()) return;
  // The receiver does not read while 5 000 frames arrive: its socket buffer (a few hundred frames) overflows.
  std::uint64_t sent = 0;
  for (int i = 0; i < 5000; ++i) sent += tx.send(frame(0x3A8)) == Status::ok ? 1U : 0U;
  ASSERT_GT(sent, 1000u);
  std::vector<CanFrame> got = drain(rx);
  // The kernel reports its drop count with the next frame it queues (SO_RXQ_OVFL): the frames already in the
  // queue were queued before the drops. One more frame after the drain carries the count.
  EXPECT_EQ(rx.counters().rx_overflow, 0u);
  ASSERT_EQ(tx.send(frame(0x3A8)), Status::ok);
  ++sent;
  const std::vector<CanFrame> last = drain(rx);
  got.insert(got.end(), last.begin(), last.end());
  const BusCounters c = rx.counters();
  EXPECT_GT(c.rx_overflow, 0u) << "the queue must have overflowed";
  EXPECT_EQ(static_cast<std::uint64_t>(got.size()), c.rx_frames);
  EXPECT_EQ(c.rx_frames + c.rx_overflow, sent) << "every frame sent was received or counted as lost";
}

TEST(SocketCan, AClosedBusAndFramesItCannotCarryAreRefused) {
  SocketCanBus closed;
  CanFrame f = frame(0x3A9);
  EXPECT_EQ(closed.send(f), Status::interface_down);
  EXPECT_EQ(closed.receive(f), Status::interface_down);
  EXPECT_EQ(closed.set_filters(nullptr, 0), Status::interface_down);
  REQUIRE_VCAN();
  SocketCanBus b;
  int err = 0;
  EXPECT_EQ(b.open("nosuchcan9", &err), Status::interface_down);
  EXPECT_NE(err, 0);
  EXPECT_STREQ(b.failed_call(), "ioctl(SIOCGIFINDEX)") << "the interface's index is where an unknown name fails";
  ASSERT_EQ(b.open("vcan0"), Status::ok);
  EXPECT_STREQ(b.failed_call(), "");
  CanFrame bad = frame(0x3A9);
  bad.len = 9;  // a classic frame carries at most 8 bytes
  EXPECT_EQ(b.send(bad), Status::invalid_argument);
  CanFrame fd = frame(0x3A9, false, 12);
  fd.fd = true;
  EXPECT_EQ(b.send(fd), Status::not_supported) << "an FD frame on a bus opened for classic frames";
  EXPECT_EQ(b.counters().tx_frames, 0u);
}

TEST(SocketCan, ABatchGoesOutInOrderAndAFrameItCannotCarryIsRefusedAlone) {
  REQUIRE_VCAN();
  SocketCanBus tx, rx;
  open_pair(tx, rx, CanFilter{0x3B0, 0x7F0, false});  // 0x3B0-0x3BF
  if (HasFatalFailure()) return;
  CanFrame batch[5] = {frame(0x3B1), frame(0x3B2), frame(0x3B3), frame(0x3B4), frame(0x3B5)};
  batch[2].len = 9;  // malformed: refused before the kernel, the others still go
  Status status[5]{};
  EXPECT_EQ(tx.send_batch(batch, 5, status), 4u);
  EXPECT_EQ(status[0], Status::ok);
  EXPECT_EQ(status[2], Status::invalid_argument);
  EXPECT_EQ(status[4], Status::ok);
  EXPECT_EQ(tx.counters().tx_frames, 4u);
  const std::vector<CanFrame> got = drain(rx);
  ASSERT_EQ(got.size(), 4u);
  const std::uint32_t order[4] = {0x3B1, 0x3B2, 0x3B4, 0x3B5};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(got[i].id, order[i]) << i;
    EXPECT_EQ(got[i].len, 2u);
    EXPECT_EQ(got[i].data[1], 0xA1u);
  }
  // A past deadline refuses the whole batch, each frame counted; more than kMaxBatch: the rest not looked at.
  EXPECT_EQ(tx.send_batch(batch, 2, status, tx.now_us() - 1), 0u);
  EXPECT_EQ(status[0], Status::tx_deadline_missed);
  EXPECT_EQ(status[1], Status::tx_deadline_missed);
  EXPECT_EQ(tx.counters().tx_deadline_missed, 2u);
  std::vector<CanFrame> many(SocketCanBus::kMaxBatch + 3, frame(0x3B6));
  EXPECT_EQ(tx.send_batch(many.data(), many.size(), nullptr), SocketCanBus::kMaxBatch);
  EXPECT_EQ(count(drain(rx), 0x3B6, false), static_cast<int>(SocketCanBus::kMaxBatch));
}

TEST(SocketCan, FramesReadAheadComeOutInOrderOneByOneAndKeepTheBusReadable) {
  // receive() takes up to kMaxBatch waiting frames in one recvmmsg and hands them out one per call: 2 batches
  // and 3 frames more (35 frames) must come out exactly in the order sent, each counted once, with
  // wait_readable() ok while frames are held though the kernel's queue may be empty.
  REQUIRE_VCAN();
  SocketCanBus tx, rx;
  open_pair(tx, rx, CanFilter{0x3C0, 0x7F0, false});  // 0x3C0-0x3CF
  if (HasFatalFailure()) return;
  constexpr std::size_t kSent = 2 * SocketCanBus::kMaxBatch + 3;
  for (std::size_t i = 0; i < kSent; ++i) {
    CanFrame f = frame(0x3C0 + static_cast<std::uint32_t>(i % 16), false, 8);
    f.data[7] = static_cast<std::uint8_t>(i);  // the sending order
    ASSERT_EQ(tx.send(f), Status::ok) << i;
  }
  ASSERT_EQ(rx.wait_readable(500000), Status::ok);
  CanFrame first;
  ASSERT_EQ(rx.receive(first), Status::ok);
  EXPECT_EQ(first.data[7], 0u);
  EXPECT_EQ(rx.counters().rx_frames, 1u);  // counted when handed out, not when read ahead
  std::vector<CanFrame> rest = drain(rx);
  ASSERT_EQ(rest.size(), kSent - 1);
  for (std::size_t i = 1; i < kSent; ++i) {
    const CanFrame& f = rest[i - 1];
    EXPECT_EQ(f.id, 0x3C0 + i % 16) << i;
    EXPECT_EQ(f.len, 8u) << i;
    EXPECT_EQ(f.data[7], static_cast<std::uint8_t>(i)) << i;
    EXPECT_GT(f.timestamp_us, 0u) << i;
  }
  EXPECT_EQ(rx.counters().rx_frames, kSent);
  CanFrame none;
  EXPECT_EQ(rx.receive(none), Status::would_block);
  EXPECT_EQ(rx.wait_readable(1000), Status::timeout);
  // Fewer frames than a batch: the first receive() takes them all from the kernel, whose queue is then empty;
  // the bus must still be readable until the last one is handed out (a poll of the socket would say no).
  for (std::uint32_t id : {0x3C1U, 0x3C2U, 0x3C3U}) ASSERT_EQ(tx.send(frame(id)), Status::ok);
  ASSERT_EQ(rx.wait_readable(500000), Status::ok);
  ASSERT_EQ(rx.receive(first), Status::ok);
  EXPECT_EQ(first.id, 0x3C1u);
  EXPECT_EQ(rx.wait_readable(0), Status::ok);
  ASSERT_EQ(rx.receive(first), Status::ok);
  EXPECT_EQ(first.id, 0x3C2u);
  EXPECT_EQ(rx.wait_readable(0), Status::ok);
  ASSERT_EQ(rx.receive(first), Status::ok);
  EXPECT_EQ(first.id, 0x3C3u);
  EXPECT_EQ(rx.receive(none), Status::would_block);
  // Closing drops what was read ahead.
  ASSERT_EQ(tx.send(frame(0x3C4)), Status::ok);
  ASSERT_EQ(tx.send(frame(0x3C5)), Status::ok);
  ASSERT_EQ(rx.wait_readable(500000), Status::ok);
  ASSERT_EQ(rx.receive(first), Status::ok);
  rx.close();
  EXPECT_EQ(rx.wait_readable(0), Status::interface_down);
  EXPECT_EQ(rx.receive(none), Status::interface_down);
}

}  // namespace
}  // namespace svfc::hal
