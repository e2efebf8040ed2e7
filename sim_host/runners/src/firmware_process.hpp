// SPDX-License-Identifier: BSD-3-Clause
// The firmware (svfc) as a child process of a host-in-the-loop run: spawned with every firmware key of the
// configuration as --set, and (lockstep) the side channel of svfc/app/lockstep.hpp. Dead or hung firmware
// is reported with DeadPeerError, never waited for without a bound.
#pragma once

#include <sys/types.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "svfc/app/lockstep.hpp"
#include "svsim/runners/hil.hpp"

namespace svsim {

/// A Cortex-M7 image under qemu-system-arm -M mps2-an500 (svsim hil --target m7, docs/pil.md): its UART0 speaks
/// SLCAN on a pseudo-terminal that this process hands to Linux's slcan driver (a CAN interface, canN on Linux 6.1, as
/// slcand does: the open commands, then the N_SLCAN line discipline); the lockstep messages travel through semihosting,
/// as byte streams over two FIFOs in qemu's working directory.
struct BoardOptions {
  std::string image;                     ///< The .elf (svfc_m7_pil.elf).
  std::string qemu = "qemu-system-arm";  ///< A path (svsim resolved it on PATH).
  std::string console_path;              ///< Where the image's semihosting console goes (its figures at the end).
  double start_timeout_s = 60.0;         ///< qemu's start: its pseudo-terminal and the lockstep connection.
};

class FirmwareProcess {
 public:
  /// Start the board: qemu with the image, the lockstep connection accepted, the SLCAN line discipline on
  /// its UART0 and the interface up. Throws BusError (no slcan driver, no permission) or DeadPeerError
  /// (qemu ended or did not connect in time).
  static std::unique_ptr<FirmwareProcess> start_board(const BoardOptions& b);

  /// Start `args` (args[0] the binary), under `emulator` when it is not empty (its program and arguments go
  /// first: e.g. qemu-aarch64-static -L /usr/aarch64-linux-gnu); with `lockstep`, a socket pair is created and
  /// svfc gets --sync-fd.
  FirmwareProcess(std::vector<std::string> args, bool lockstep, const std::vector<std::string>& emulator = {});
  ~FirmwareProcess();
  FirmwareProcess(const FirmwareProcess&) = delete;
  FirmwareProcess& operator=(const FirmwareProcess&) = delete;

  /// The side channel's file descriptor (lockstep), for poll(); -1 in realtime.
  [[nodiscard]] int sync_fd() const { return sync_; }
  void send_tick(const svfc::app::LockstepTick& t);
  /// Non-blocking: true when an acknowledgement was read into `a`. Throws DeadPeerError when the channel
  /// closed (the firmware ended) or the message is malformed.
  bool try_ack(svfc::app::LockstepAck& a, long step);
  /// Blocking: wait in one recv(2) (the channel's receive timeout, kAckWaitSlice) for an acknowledgement; true
  /// when one was read into `a`, false when the slice passed without one. With `spin`, first poll for up to
  /// kLockstepSpin_ns (lockstep.hpp). Throws as try_ack.
  bool wait_ack(svfc::app::LockstepAck& a, long step, bool spin);
  static constexpr double kAckWaitSlice_s = 0.1;
  /// Lockstep end: send the end message, close the channel; then reap the process (bounded wait).
  std::string finish();
  [[nodiscard]] bool exited_ok() const { return exit_code_ == 0; }
  [[nodiscard]] int exit_code() const { return exit_code_; }
  /// Reap without blocking; false once the process has exited.
  [[nodiscard]] bool alive();
  [[nodiscard]] std::string describe() const { return how_; }
  [[nodiscard]] const std::string& path() const { return path_; }
  /// The board's CAN interface (its name from the slcan driver); empty for svfc.
  [[nodiscard]] const std::string& can_interface() const { return can_ifname_; }

 private:
  FirmwareProcess() = default;
  bool read_ack(svfc::app::LockstepAck& a, long step, int flags);
  void record(int status);
  std::string wait_exit(double timeout_s);
  pid_t pid_ = -1;
  int sync_ = -1;
  int exit_code_ = -1;
  std::string how_ = "still running";
  std::string path_;
  // The board (start_board): the side channel is a byte stream, an acknowledgement arrives in pieces.
  bool stream_ = false;
  svfc::app::LockstepAck ack_buf_{};
  std::size_t ack_have_ = 0;
  int pty_ = -1;      ///< The UART0 pseudo-terminal with the SLCAN line discipline (closing it removes the interface).
  int tick_fd_ = -1;  ///< The board's tick FIFO (written); sync_ is its acknowledgement FIFO (read).
  std::string can_ifname_;
  std::string tmp_dir_;
};

}  // namespace svsim
