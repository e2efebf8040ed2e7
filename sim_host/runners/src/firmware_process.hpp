// SPDX-License-Identifier: BSD-3-Clause
// The firmware (svfc) as a child process of a host-in-the-loop run: spawned with every firmware key of the
// configuration as --set, and (lockstep) the side channel of svfc/app/lockstep.hpp. Dead or hung firmware
// is reported with DeadPeerError, never waited for without a bound.
#pragma once

#include <sys/types.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "svfc/app/lockstep.hpp"
#include "svsim/runners/hil.hpp"

namespace svsim {

class FirmwareProcess {
 public:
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

 private:
  bool read_ack(svfc::app::LockstepAck& a, long step, int flags);
  void record(int status);
  std::string wait_exit(double timeout_s);
  pid_t pid_ = -1;
  int sync_ = -1;
  int exit_code_ = -1;
  std::string how_ = "still running";
  std::string path_;
};

}  // namespace svsim
