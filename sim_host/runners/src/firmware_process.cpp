// SPDX-License-Identifier: BSD-3-Clause
#include "firmware_process.hpp"

#include <signal.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <thread>

namespace svsim {

FirmwareProcess::FirmwareProcess(std::vector<std::string> args, bool lockstep, const std::vector<std::string>& emulator)
    : path_(emulator.empty() ? args.at(0) : args.at(0) + " under " + emulator.front()) {
  int sv[2] = {-1, -1};
  if (lockstep && ::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, sv) != 0) {
    throw std::runtime_error(std::string("socketpair: ") + std::strerror(errno));
  }
  if (sv[0] >= 0) {
    // wait_ack's slice: a blocking recv(2) returns after it, so that the caller can check its peer timeout.
    // (Before the fork: a failure leaves no child behind.)
    const timeval tv{0, static_cast<suseconds_t>(kAckWaitSlice_s * 1e6)};
    if (::setsockopt(sv[0], SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv) != 0) {
      const int e = errno;
      ::close(sv[0]);
      ::close(sv[1]);
      throw std::runtime_error(std::string("setsockopt(SO_RCVTIMEO): ") + std::strerror(e));
    }
  }
  pid_ = ::fork();
  if (pid_ < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid_ == 0) {
    if (sv[1] >= 0) {
      const int fd = ::dup(sv[1]);  // without CLOEXEC, so svfc inherits it
      args.insert(args.begin() + 1, {"--sync-fd", std::to_string(fd)});
    }
    args.insert(args.begin(), emulator.begin(), emulator.end());
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    std::fprintf(stderr, "svsim: cannot start the firmware %s: %s\n", argv[0], std::strerror(errno));
    ::_exit(127);
  }
  if (sv[1] >= 0) ::close(sv[1]);
  sync_ = sv[0];
}

FirmwareProcess::~FirmwareProcess() {
  // A session that ends early (the plant diverged, the bus failed) still ends the run for svfc (lockstep: the
  // end message), so that svfc reports an ended run, not a simulator that died.
  if (sync_ >= 0) {
    const svfc::app::LockstepEnd end;
    (void)::send(sync_, &end, sizeof end, MSG_NOSIGNAL | MSG_DONTWAIT);
    ::close(sync_);
  }
  if (pid_ > 0) {
    ::kill(pid_, SIGTERM);
    (void)wait_exit(5.0);
  }
}

void FirmwareProcess::send_tick(const svfc::app::LockstepTick& t) {
  // Only the named tags travel: the message is cut after the last valid one.
  const std::size_t size = offsetof(svfc::app::LockstepTick, tag) + t.frames * sizeof(svfc::app::FrameTag);
  if (::send(sync_, &t, size, MSG_NOSIGNAL) != static_cast<ssize_t>(size)) {
    throw DeadPeerError("the firmware (" + path_ + ") is gone at step " + std::to_string(t.step) + ": " +
                        wait_exit(2.0));
  }
}

bool FirmwareProcess::try_ack(svfc::app::LockstepAck& a, long step) { return read_ack(a, step, MSG_DONTWAIT); }

bool FirmwareProcess::wait_ack(svfc::app::LockstepAck& a, long step, bool spin) {
  if (spin) {
    const auto now = [] { return std::chrono::steady_clock::now(); };
    const auto until = now() + std::chrono::nanoseconds(svfc::app::kLockstepSpin_ns);
    do {
      if (read_ack(a, step, MSG_DONTWAIT)) return true;
    } while (now() < until);
  }
  return read_ack(a, step, 0);
}

bool FirmwareProcess::read_ack(svfc::app::LockstepAck& a, long step, int flags) {
  const ssize_t n = ::recv(sync_, &a, sizeof a, flags);
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return false;
  if (n == static_cast<ssize_t>(sizeof a) && a.magic == svfc::app::kLockstepMagic &&
      a.kind == svfc::app::LockstepKind::ack) {
    return true;
  }
  if (n > 0)
    throw DeadPeerError("the firmware sent a malformed lockstep acknowledgement at step " + std::to_string(step));
  throw DeadPeerError("the firmware (" + path_ + ") stopped " +
                      (step < 0 ? std::string("at start-up") : "at step " + std::to_string(step)) + ": " +
                      wait_exit(2.0));
}

std::string FirmwareProcess::finish() {
  if (sync_ >= 0) {
    const svfc::app::LockstepEnd end;
    (void)::send(sync_, &end, sizeof end, MSG_NOSIGNAL);
    ::close(sync_);
    sync_ = -1;
  } else if (pid_ > 0) {
    ::kill(pid_, SIGTERM);
  }
  return wait_exit(10.0);
}

bool FirmwareProcess::alive() {
  if (pid_ <= 0) return false;
  int st = 0;
  if (::waitpid(pid_, &st, WNOHANG) == pid_) {
    record(st);
    return false;
  }
  return true;
}

void FirmwareProcess::record(int st) {
  pid_ = -1;
  if (WIFEXITED(st)) {
    exit_code_ = WEXITSTATUS(st);
    how_ = "exit code " + std::to_string(exit_code_);
  } else if (WIFSIGNALED(st)) {
    exit_code_ = 128 + WTERMSIG(st);
    how_ = std::string("killed by signal ") + strsignal(WTERMSIG(st));
  }
}

std::string FirmwareProcess::wait_exit(double timeout_s) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (pid_ > 0) {
    int st = 0;
    const pid_t r = ::waitpid(pid_, &st, WNOHANG);
    if (r == pid_) {
      record(st);
      break;
    }
    if (std::chrono::steady_clock::now() > until) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, &st, 0);
      record(st);
      how_ += " (did not exit in time)";
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return how_;
}

}  // namespace svsim
