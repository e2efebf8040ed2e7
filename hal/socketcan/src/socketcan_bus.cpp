// SPDX-License-Identifier: BSD-3-Clause
#include "svfc/hal/socketcan_bus.hpp"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <ctime>

namespace svfc::hal {

Status status_of_errno(int os_errno) noexcept {
  switch (os_errno) {
    case EAGAIN:
      return Status::would_block;
    case ENOBUFS:
      return Status::tx_queue_full;
    case ENETDOWN:
    case ENODEV:
    case ENXIO:
      return Status::interface_down;
    case EPERM:
    case EACCES:
      return Status::permission_denied;
    case EAFNOSUPPORT:
    case EPROTONOSUPPORT:
    case ENOPROTOOPT:
      return Status::not_supported;
    default:
      return Status::io_error;
  }
}

namespace {
canid_t raw_id(const CanFrame& f) noexcept {
  canid_t id = f.id;
  if (f.extended) id |= CAN_EFF_FLAG;
  if (f.rtr) id |= CAN_RTR_FLAG;
  return id;
}
}  // namespace

SocketCanBus::~SocketCanBus() { close(); }

void SocketCanBus::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  fd_frames_ = false;
  rx_options_ = true;
  filter_count_ = 0;
  rx_count_ = 0;
  rx_next_ = 0;
}

Status SocketCanBus::open(const char* ifname, int* os_errno, const SocketCanOptions& options) noexcept {
  close();
  const char* call = "";
  const auto fail = [&](int e) {
    if (os_errno != nullptr) *os_errno = e;
    close();
    failed_call_ = call;
    return status_of_errno(e);
  };
  call = "socket(PF_CAN, SOCK_RAW, CAN_RAW)";
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) return fail(errno);
  ifreq ifr{};
  call = "ioctl(SIOCGIFINDEX)";
  if (std::strlen(ifname) >= IFNAMSIZ) return fail(ENODEV);
  std::strncpy(ifr.ifr_name, ifname, IFNAMSIZ - 1);
  if (::ioctl(fd_, SIOCGIFINDEX, &ifr) < 0) return fail(errno);
  ifindex_ = ifr.ifr_ifindex;
  call = "ioctl(SIOCGIFFLAGS)";
  if (::ioctl(fd_, SIOCGIFFLAGS, &ifr) < 0) return fail(errno);
  if ((ifr.ifr_flags & IFF_UP) == 0) return fail(ENETDOWN);
  if (options.fd) {
    call = "ioctl(SIOCGIFMTU)";
    if (::ioctl(fd_, SIOCGIFMTU, &ifr) < 0) return fail(errno);
    if (ifr.ifr_mtu != static_cast<int>(CANFD_MTU)) return fail(EPROTONOSUPPORT);  // a classic-only interface
    const int on = 1;
    call = "setsockopt(SOL_CAN_RAW, CAN_RAW_FD_FRAMES)";
    if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) < 0) return fail(errno);
    fd_frames_ = true;
  }
  const int on = 1;
  call = "setsockopt(SOL_SOCKET, SO_TIMESTAMP)";
  if (::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on) < 0) return fail(errno);
  // The receive-side options (RxOptions): all of them, or (none, or if_granted and one refused) none of them.
  rx_options_ = options.rx != RxOptions::none;
  if (rx_options_) {
    const can_err_mask_t err_mask = CAN_ERR_MASK;
    call = "setsockopt(SOL_CAN_RAW, CAN_RAW_ERR_FILTER)";
    int r = ::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask);
    if (r == 0) {
      call = "setsockopt(SOL_SOCKET, SO_RXQ_OVFL)";
      r = ::setsockopt(fd_, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on);
    }
    if (r < 0) {
      if (!(options.rx == RxOptions::if_granted && errno == ENOPROTOOPT)) return fail(errno);
      rx_options_ = false;
      const can_err_mask_t no_errors = 0;  // (a granted error filter is taken back: none of them is in force)
      (void)::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &no_errors, sizeof no_errors);
    }
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex_;
  call = "bind(AF_CAN)";
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) return fail(errno);
  if (os_errno != nullptr) *os_errno = 0;
  failed_call_ = "";
  return Status::ok;
}

std::uint64_t SocketCanBus::now_us() const noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000U + static_cast<std::uint64_t>(ts.tv_nsec) / 1000U;
}

namespace {
/// The kernel's layout of `f` in `raw` (a canfd_frame is large enough for both); returns the bytes to write.
std::size_t to_raw(const CanFrame& f, canfd_frame& raw) noexcept {
  raw = canfd_frame{};
  raw.can_id = raw_id(f);
  raw.len = f.len;
  if (f.fd) {
    raw.flags = static_cast<std::uint8_t>((f.brs ? CANFD_BRS : 0) | (f.esi ? CANFD_ESI : 0));
    std::memcpy(raw.data, f.data.data(), f.len);
    return CANFD_MTU;
  }
  if (!f.rtr) std::memcpy(raw.data, f.data.data(), f.len);  // can_frame's can_dlc is canfd_frame's len
  return CAN_MTU;
}
}  // namespace

Status SocketCanBus::check_send(const CanFrame& f, std::uint64_t tx_deadline_us) noexcept {
  if (fd_ < 0) return Status::interface_down;
  if (!is_well_formed(f)) return Status::invalid_argument;
  if (f.fd && !fd_frames_) return Status::not_supported;
  if (tx_deadline_us != kNoDeadline && now_us() > tx_deadline_us) {
    ++counters_.tx_deadline_missed;
    return Status::tx_deadline_missed;
  }
  return Status::ok;
}

std::size_t SocketCanBus::send_batch(const CanFrame* frames, std::size_t n, Status* status,
                                     std::uint64_t tx_deadline_us) noexcept {
  // Frames refused before the kernel get their status at once; the others go in one sendmmsg(2), in order.
  std::array<canfd_frame, kMaxBatch> raw{};
  std::array<iovec, kMaxBatch> iov{};
  std::array<mmsghdr, kMaxBatch> msg{};
  std::array<std::size_t, kMaxBatch> index{};
  std::size_t m = 0, sent = 0;
  n = n > kMaxBatch ? kMaxBatch : n;
  for (std::size_t i = 0; i < n; ++i) {
    const Status s = check_send(frames[i], tx_deadline_us);
    if (status != nullptr) status[i] = s;
    if (s != Status::ok) continue;
    iov[m].iov_base = &raw[m];
    iov[m].iov_len = to_raw(frames[i], raw[m]);
    msg[m].msg_hdr.msg_iov = &iov[m];
    msg[m].msg_hdr.msg_iovlen = 1;
    index[m] = i;
    ++m;
  }
  std::size_t done = 0;
  while (done < m) {
    const int r = ::sendmmsg(fd_, &msg[done], static_cast<unsigned>(m - done), 0);
    if (r <= 0) {
      // The first frame not taken failed; the rest of the batch is not tried (the queue is full or the
      // interface went away: the same answer as send() would give each of them).
      const int e = r < 0 ? errno : EIO;
      const Status s = (e == EAGAIN || e == ENOBUFS) ? Status::tx_queue_full : status_of_errno(e);
      for (std::size_t j = done; j < m; ++j) {
        if (status != nullptr) status[index[j]] = s;
        if (s == Status::tx_queue_full) ++counters_.tx_dropped;
      }
      break;
    }
    for (int j = 0; j < r; ++j) {
      if (msg[done + static_cast<std::size_t>(j)].msg_len != iov[done + static_cast<std::size_t>(j)].iov_len) {
        if (status != nullptr) status[index[done + static_cast<std::size_t>(j)]] = Status::io_error;
        continue;
      }
      ++counters_.tx_frames;
      ++sent;
    }
    done += static_cast<std::size_t>(r);
  }
  return sent;
}

Status SocketCanBus::send(const CanFrame& f, std::uint64_t tx_deadline_us) noexcept {
  if (const Status s = check_send(f, tx_deadline_us); s != Status::ok) return s;
  canfd_frame raw{};
  const std::size_t want = to_raw(f, raw);
  const ssize_t n = ::write(fd_, &raw, want);
  if (n == static_cast<ssize_t>(want)) {
    ++counters_.tx_frames;
    return Status::ok;
  }
  const int e = n < 0 ? errno : EIO;
  if (e == EAGAIN || e == ENOBUFS) {
    ++counters_.tx_dropped;
    return Status::tx_queue_full;
  }
  return status_of_errno(e);
}

Status SocketCanBus::read_ahead() noexcept {
  static_assert(sizeof(canfd_frame) == kRawFrameBytes, "a slot holds one CAN FD frame");
  static_assert(CMSG_SPACE(sizeof(timeval)) + CMSG_SPACE(sizeof(std::uint32_t)) <= kRawControlBytes,
                "a slot holds the timestamp and the overflow count");
  static_assert(alignof(canfd_frame) <= 8 && alignof(cmsghdr) <= 8, "the slots' alignment");
  rx_count_ = 0;
  rx_next_ = 0;
  iovec iov[kMaxBatch];
  mmsghdr msgs[kMaxBatch]{};
  for (std::size_t i = 0; i < kMaxBatch; ++i) {
    iov[i] = iovec{rx_[i].frame, kRawFrameBytes};
    msgs[i].msg_hdr.msg_iov = &iov[i];
    msgs[i].msg_hdr.msg_iovlen = 1;
    msgs[i].msg_hdr.msg_control = rx_[i].control;
    msgs[i].msg_hdr.msg_controllen = kRawControlBytes;
  }
  const int n = ::recvmmsg(fd_, msgs, static_cast<unsigned>(kMaxBatch), MSG_DONTWAIT, nullptr);
  if (n < 0) return status_of_errno(errno);
  if (n == 0) return Status::would_block;
  for (int i = 0; i < n; ++i) {
    rx_[i].len = msgs[i].msg_len;
    rx_[i].control_len = msgs[i].msg_hdr.msg_controllen;
  }
  rx_count_ = static_cast<std::size_t>(n);
  return Status::ok;
}

Status SocketCanBus::receive(CanFrame& out) noexcept {
  if (fd_ < 0) return Status::interface_down;
  for (;;) {
    if (rx_next_ == rx_count_) {
      const Status s = read_ahead();
      if (s != Status::ok) return s;
    }
    const Status s = take(rx_[rx_next_++], out);
    if (s != Status::ok || out.error) return s;
    // Filters in user space (no CAN_RAW_FILTER): a frame they refuse is counted and the next one looked at.
    // The loop ends: each pass consumes one frame the kernel had queued, and read_ahead() stops at none.
    if (!rx_options_ && !passes_filters(out, filters_, filter_count_)) {
      ++counters_.rx_filtered;
      continue;
    }
    ++counters_.rx_frames;
    return s;
  }
}

Status SocketCanBus::take(const RxSlot& slot, CanFrame& out) noexcept {
  if (slot.len != CAN_MTU && slot.len != CANFD_MTU) return Status::io_error;
  canfd_frame raw{};  // (a classic frame fills its first CAN_MTU bytes; the rest stays zero)
  std::memcpy(&raw, slot.frame, slot.len);
  // The control messages through the CMSG macros, which walk a msghdr.
  msghdr msg{};
  msg.msg_control = const_cast<unsigned char*>(slot.control);
  msg.msg_controllen = slot.control_len;
  out = CanFrame{};
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_TIMESTAMP) {
      timeval tv{};
      std::memcpy(&tv, CMSG_DATA(c), sizeof tv);
      out.timestamp_us = static_cast<std::uint64_t>(tv.tv_sec) * 1000000U + static_cast<std::uint64_t>(tv.tv_usec);
    } else if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
      std::uint32_t drops = 0;
      std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
      counters_.rx_overflow += static_cast<std::uint32_t>(drops - kernel_drops_);  // wraps like the kernel's
      kernel_drops_ = drops;
    }
  }
  out.fd = slot.len == CANFD_MTU;
  const std::size_t max = out.fd ? kFdMaxData : kClassicMaxData;
  out.len = raw.len > max ? static_cast<std::uint8_t>(max) : raw.len;
  if (out.fd) {
    out.brs = (raw.flags & CANFD_BRS) != 0;
    out.esi = (raw.flags & CANFD_ESI) != 0;
  }
  std::memcpy(out.data.data(), raw.data, out.len);
  if ((raw.can_id & CAN_ERR_FLAG) != 0U) {
    out.error = true;
    out.id = raw.can_id & CAN_ERR_MASK;
    ++counters_.rx_error_frames;
    if ((raw.can_id & CAN_ERR_BUSOFF) != 0U) ++counters_.bus_off_events;
    return Status::ok;
  }
  out.extended = (raw.can_id & CAN_EFF_FLAG) != 0U;
  out.rtr = (raw.can_id & CAN_RTR_FLAG) != 0U;
  out.id = raw.can_id & (out.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  return Status::ok;
}

Status SocketCanBus::set_filters(const CanFilter* filters, std::size_t n) noexcept {
  if (fd_ < 0) return Status::interface_down;
  if (n > kMaxFilters || (n > 0 && filters == nullptr)) return Status::invalid_argument;
  can_filter kf[kMaxFilters]{};
  for (std::size_t i = 0; i < n; ++i) {
    // The format must match too: the EFF bit is part of both id and mask.
    kf[i].can_id = filters[i].id | (filters[i].extended ? CAN_EFF_FLAG : 0U);
    kf[i].can_mask = (filters[i].mask & (filters[i].extended ? CAN_EFF_MASK : CAN_SFF_MASK)) | CAN_EFF_FLAG;
  }
  if (!rx_options_) {
    for (std::size_t i = 0; i < n; ++i) filters_[i] = filters[i];
    filter_count_ = n;
    return Status::ok;
  }
  if (n == 0) {
    kf[0].can_id = 0;
    kf[0].can_mask = 0;  // accept everything
    n = 1;
  }
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, kf, static_cast<socklen_t>(n * sizeof(can_filter))) < 0) {
    return status_of_errno(errno);
  }
  return Status::ok;
}

Status SocketCanBus::wait_readable(std::uint32_t timeout_us) noexcept {
  if (fd_ < 0) return Status::interface_down;
  if (rx_next_ < rx_count_) return Status::ok;  // read-ahead frames are held
  pollfd p{fd_, POLLIN, 0};
  timespec ts{static_cast<time_t>(timeout_us / 1000000U), static_cast<long>((timeout_us % 1000000U) * 1000U)};
  const int r = ::ppoll(&p, 1, &ts, nullptr);
  if (r < 0) return errno == EINTR ? Status::timeout : Status::io_error;
  return r == 0 ? Status::timeout : Status::ok;
}

}  // namespace svfc::hal
