// SPDX-License-Identifier: BSD-3-Clause
#include "firmware_process.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <net/if.h>
#include <poll.h>
#include <signal.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <linux/tty.h>  // N_SLCAN
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <regex>
#include <sstream>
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
  if (pty_ >= 0) ::close(pty_);
  if (tick_fd_ >= 0) ::close(tick_fd_);
  if (!tmp_dir_.empty()) {
    for (const char* f : {"/svfc-tick", "/svfc-ack", "/qmp.sock", "/console.log"}) {
      (void)::unlink((tmp_dir_ + f).c_str());
    }
    (void)::rmdir(tmp_dir_.c_str());
  }
}

void FirmwareProcess::send_tick(const svfc::app::LockstepTick& t) {
  // Only the named tags travel: the message is cut after the last valid one.
  const std::size_t size = offsetof(svfc::app::LockstepTick, tag) + t.frames * sizeof(svfc::app::FrameTag);
  if (stream_) {
    // A byte stream (the board's FIFO): the whole message, however many writes it takes.
    const auto* p = reinterpret_cast<const char*>(&t);
    std::size_t sent = 0;
    while (sent < size) {
      const ssize_t n = ::write(tick_fd_, p + sent, size - sent);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
        if (!alive()) {
          throw DeadPeerError("the firmware (" + path_ + ") is gone at step " + std::to_string(t.step) + ": " + how_);
        }
        pollfd w{tick_fd_, POLLOUT, 0};
        (void)::poll(&w, 1, 100);
        continue;
      }
      if (n <= 0) {
        throw DeadPeerError("the firmware (" + path_ + ") is gone at step " + std::to_string(t.step) + ": " +
                            wait_exit(2.0));
      }
      sent += static_cast<std::size_t>(n);
    }
    return;
  }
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
  if (stream_) {
    // A byte stream (the board's FIFO): collect the acknowledgement's bytes across calls; a blocking call
    // waits one slice (kAckWaitSlice_s) for them, and a board that has ended is reported, not waited for.
    auto* buf = reinterpret_cast<char*>(&ack_buf_);
    for (;;) {
      const ssize_t n = ::read(sync_, buf + ack_have_, sizeof ack_buf_ - ack_have_);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
        if (!alive()) {
          throw DeadPeerError("the firmware (" + path_ + ") stopped " +
                              (step < 0 ? std::string("at start-up") : "at step " + std::to_string(step)) + ": " +
                              how_);
        }
        if ((flags & MSG_DONTWAIT) != 0) return false;
        pollfd r{sync_, POLLIN, 0};
        if (::poll(&r, 1, static_cast<int>(kAckWaitSlice_s * 1000)) <= 0) return false;
        continue;
      }
      if (n <= 0) throw DeadPeerError("the firmware's lockstep channel failed: " + std::string(std::strerror(errno)));
      ack_have_ += static_cast<std::size_t>(n);
      if (ack_have_ < sizeof ack_buf_) continue;
      ack_have_ = 0;
      if (ack_buf_.magic != svfc::app::kLockstepMagic || ack_buf_.kind != svfc::app::LockstepKind::ack) {
        throw DeadPeerError("the firmware sent a malformed lockstep acknowledgement at step " + std::to_string(step));
      }
      a = ack_buf_;
      return true;
    }
  }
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
  if (sync_ >= 0 && stream_) {
    // The board: the end message, then qemu's own end (the image exits through semihosting).
    const svfc::app::LockstepEnd end;
    (void)::write(tick_fd_, &end, sizeof end);
    const std::string how = wait_exit(30.0);
    ::close(sync_);
    sync_ = -1;
    return how;
  }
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

namespace {

[[noreturn]] void board_fail(const std::string& what) { throw DeadPeerError("the M7 board: " + what); }

/// Seconds since `t0`.
double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// One line of QMP (JSON per line) from `fd`, "" when the peer closed or nothing came within 5 s.
std::string qmp_line(int fd, std::string& pending) {
  for (;;) {
    const std::size_t nl = pending.find('\n');
    if (nl != std::string::npos) {
      std::string line = pending.substr(0, nl);
      pending.erase(0, nl + 1);
      return line;
    }
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 5000) <= 0) return {};
    char buf[4096];
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) return {};
    pending.append(buf, static_cast<std::size_t>(n));
  }
}

/// The pseudo-terminal qemu opened for the character device `label`, asked over its QMP socket `path`
/// (qmp_capabilities, then query-chardev); "" if it names none, or qemu ends (`alive`) before it answers.
std::string qmp_pty(const std::string& path, const std::string& label, double timeout_s,
                    const std::function<bool()>& alive) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return {};
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path.c_str());
  const auto t0 = std::chrono::steady_clock::now();
  while (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    if (since(t0) > timeout_s || !alive()) {
      ::close(fd);
      return {};
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::string pending, found;
  const auto send_line = [fd](const std::string& s) { (void)::send(fd, s.data(), s.size(), MSG_NOSIGNAL); };
  (void)qmp_line(fd, pending);  // the greeting
  send_line("{\"execute\": \"qmp_capabilities\"}\n");
  for (std::string l = qmp_line(fd, pending); !l.empty() && l.find("\"return\"") == std::string::npos;) {
    l = qmp_line(fd, pending);
  }
  send_line("{\"execute\": \"query-chardev\"}\n");
  for (std::string l = qmp_line(fd, pending); !l.empty(); l = qmp_line(fd, pending)) {
    if (l.find("\"return\"") == std::string::npos) continue;  // (events)
    // [{"frontend-open": true, "filename": "pty:/dev/pts/0", "label": "can"}, ...]: the entry of `label`.
    const std::regex entry("\\{[^}]*\\}");
    for (std::sregex_iterator it(l.begin(), l.end(), entry), end; it != end; ++it) {
      const std::string e = it->str();
      std::smatch m;
      if (e.find("\"label\": \"" + label + "\"") != std::string::npos &&
          std::regex_search(e, m, std::regex("\"filename\": \"pty:([^\"]+)\""))) {
        found = m[1];
      }
    }
    break;
  }
  ::close(fd);
  return found;
}

}  // namespace

std::unique_ptr<FirmwareProcess> FirmwareProcess::start_board(const BoardOptions& b) {
  std::unique_ptr<FirmwareProcess> fp(new FirmwareProcess());
  FirmwareProcess& f = *fp;
  f.stream_ = true;
  f.path_ = b.image + " under " + b.qemu;
  char dir[] = "/tmp/svsim-m7.XXXXXX";
  if (::mkdtemp(dir) == nullptr) throw std::runtime_error(std::string("mkdtemp: ") + std::strerror(errno));
  f.tmp_dir_ = dir;
  // (Absolute paths: qemu runs in the temporary directory.)
  const std::string console =
      b.console_path.empty() ? f.tmp_dir_ + "/console.log" : std::filesystem::absolute(b.console_path).string();
  const std::string image = std::filesystem::absolute(b.image).string();
  const std::string qmp_path = f.tmp_dir_ + "/qmp.sock";
  // The lockstep channel: two FIFOs in qemu's working directory, which the image opens through semihosting
  // (svfc-tick to read, svfc-ack to write). Opened here read-write, so that neither end's open blocks.
  for (const char* name : {"/svfc-tick", "/svfc-ack"}) {
    if (::mkfifo((f.tmp_dir_ + name).c_str(), 0600) != 0) {
      throw std::runtime_error("mkfifo " + f.tmp_dir_ + name + ": " + std::strerror(errno));
    }
  }
  f.tick_fd_ = ::open((f.tmp_dir_ + "/svfc-tick").c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  f.sync_ = ::open((f.tmp_dir_ + "/svfc-ack").c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (f.tick_fd_ < 0 || f.sync_ < 0)
    throw std::runtime_error(std::string("the lockstep FIFOs: ") + std::strerror(errno));
  std::vector<std::string> args{b.qemu,
                                "-M",
                                "mps2-an500",
                                "-nographic",
                                "-monitor",
                                "none",
                                "-semihosting-config",
                                "enable=on,target=native",
                                "-kernel",
                                image,
                                "-chardev",
                                "pty,id=can",
                                "-serial",
                                "chardev:can",
                                "-qmp",
                                "unix:" + qmp_path + ",server=on,wait=off"};
  f.pid_ = ::fork();
  if (f.pid_ < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (f.pid_ == 0) {
    if (::chdir(f.tmp_dir_.c_str()) != 0) ::_exit(127);  // (semihosting's relative paths: the FIFOs)
    // qemu's console (the image's semihosting output) and its messages, each to its file.
    // (qemu prints the image's semihosting output on stderr and its own notices on stdout: both to the console.)
    const int out = ::open(console.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int in = ::open("/dev/null", O_RDONLY);
    if (out < 0 || in < 0) ::_exit(127);
    ::dup2(in, 0);
    ::dup2(out, 1);
    ::dup2(out, 2);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    std::fprintf(stderr, "svsim: cannot start %s: %s\n", argv[0], std::strerror(errno));
    ::_exit(127);
  }
  // What qemu has said so far on its console.
  const auto qemu_said = [&] {
    std::stringstream ss;
    std::ifstream in(console);
    ss << in.rdbuf();
    return ss.str();
  };
  // UART0's pseudo-terminal, as qemu's machine protocol names it (query-chardev: "pty:/dev/pts/N" for label
  // can); qemu's QMP socket answers once its character devices exist.
  const std::string pty = qmp_pty(qmp_path, "can", b.start_timeout_s, [&f] { return f.alive(); });
  if (pty.empty()) {
    board_fail(
        (f.alive() ? "qemu named no pseudo-terminal for UART0" : "qemu ended at start-up (" + f.describe() + ")") +
        std::string(": ") + qemu_said());
  }
  // As slcand does: raw mode, the open commands (close, 1 Mbit/s, open; a CR first ends any partial line),
  // then the SLCAN line discipline, which makes the terminal a CAN interface (canN on Linux 6.1); then the interface
  // up.
  f.pty_ = ::open(pty.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (f.pty_ < 0) board_fail("cannot open " + pty + ": " + std::strerror(errno));
  termios tio{};
  if (::tcgetattr(f.pty_, &tio) == 0) {
    ::cfmakeraw(&tio);
    (void)::tcsetattr(f.pty_, TCSANOW, &tio);
  }
  const char open_cmds[] = "\rC\rS8\rO\r";
  if (::write(f.pty_, open_cmds, sizeof open_cmds - 1) != static_cast<ssize_t>(sizeof open_cmds - 1)) {
    board_fail("cannot write the SLCAN open commands to " + pty + ": " + std::strerror(errno));
  }
  int ldisc = N_SLCAN;
  if (::ioctl(f.pty_, TIOCSETD, &ldisc) != 0) {
    const int e = errno;
    throw BusError("cannot attach Linux's slcan line discipline to " + pty + ": " + std::strerror(e) +
                   (e == EINVAL  ? " (no slcan driver: modprobe slcan; scripts/vcan-vm.sh loads it)"
                    : e == EPERM ? " (needs CAP_NET_ADMIN)"
                                 : ""));
  }
  char name[IFNAMSIZ] = {};
  if (::ioctl(f.pty_, SIOCGIFNAME, name) != 0) board_fail(std::string("SIOCGIFNAME: ") + std::strerror(errno));
  f.can_ifname_ = name;
  const int s = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  ifreq ifr{};
  std::snprintf(ifr.ifr_name, sizeof ifr.ifr_name, "%s", name);
  const bool up = s >= 0 && ::ioctl(s, SIOCGIFFLAGS, &ifr) == 0 && ((ifr.ifr_flags |= IFF_UP), true) &&
                  ::ioctl(s, SIOCSIFFLAGS, &ifr) == 0;
  const int e = errno;
  if (s >= 0) ::close(s);
  if (!up) throw BusError("cannot bring " + f.can_ifname_ + " up: " + std::strerror(e));
  return fp;
}

}  // namespace svsim
