// SPDX-License-Identifier: BSD-3-Clause
// The SocketCAN backend's naming of OS errors (hal/socketcan/socketcan_bus.hpp), without a CAN interface:
// the errors vcan cannot produce (EPERM, ENOBUFS, a kernel without CAN) must still reach the caller as the
// status a receiver can act on, never as a generic io_error.
#include <gtest/gtest.h>

#include <cerrno>
#include <utility>

#include "svfc/hal/socketcan_bus.hpp"

namespace svfc::hal {
namespace {

TEST(SocketCanErrno, EachOsErrorHasTheStatusTheHeaderPromises) {
  // Expected values: the meaning of each errno for a CAN_RAW socket (socket(7), can(7), netdevice(7)),
  // mapped as the header documents: a full transmit queue is tx_queue_full, a missing or down interface
  // interface_down, a refused capability permission_denied, a kernel or interface without the feature
  // not_supported.
  const std::pair<int, Status> kCases[] = {
      {EAGAIN, Status::would_block},
      {ENOBUFS, Status::tx_queue_full},
      {ENETDOWN, Status::interface_down},
      {ENODEV, Status::interface_down},
      {ENXIO, Status::interface_down},
      {EPERM, Status::permission_denied},
      {EACCES, Status::permission_denied},
      {EAFNOSUPPORT, Status::not_supported},
      {EPROTONOSUPPORT, Status::not_supported},
      {ENOPROTOOPT, Status::not_supported},
      {EIO, Status::io_error},
      {EINVAL, Status::io_error},
      {0, Status::io_error},
  };
  for (const auto& [os_errno, status] : kCases) {
    EXPECT_EQ(status_of_errno(os_errno), status) << "errno " << os_errno;
  }
}

}  // namespace
}  // namespace svfc::hal
