// SPDX-License-Identifier: BSD-3-Clause
// Hosted Linux: the pre-shared key file and the persisted boot epoch (POSIX open/fstat/read, flock).
#include "svfc/hal/secoc/key_file.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace svfc::hal::secoc {
namespace {

constexpr std::size_t kPathMax = 4096;

/// Closes a descriptor at scope exit.
class Fd {
 public:
  explicit Fd(int fd) noexcept : fd_(fd) {}
  ~Fd() noexcept {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  [[nodiscard]] int get() const noexcept { return fd_; }
  void reset(int fd) noexcept {
    if (fd_ >= 0) ::close(fd_);
    fd_ = fd;
  }

 private:
  int fd_;
};

Status fail(FileReport* r, FileProblem p, Status s, int err, const char* what, const char* path,
            const char* detail) noexcept {
  if (r != nullptr) {
    r->problem = p;
    r->sys_errno = err;
    std::snprintf(r->message, sizeof r->message, "%s %s: %s", what, path != nullptr ? path : "(null)", detail);
  }
  return s;
}

/// Open `path` read-only (or read-write) and check it: a regular file, not a symlink, owned by the effective
/// user, no mode bit outside 0600. On ok, fd holds it and st its status.
Status open_checked(const char* path, const char* what, bool write, Fd& fd, struct stat& st, FileReport* r) noexcept {
  if (path == nullptr || path[0] == '\0')
    return fail(r, FileProblem::cannot_open, Status::invalid_argument, 0, what, path, "no path given");
  // O_NONBLOCK: opening a FIFO must not hang; O_NOFOLLOW: a symlink as the last component fails with ELOOP.
  fd.reset(::open(path, (write ? O_RDWR : O_RDONLY) | O_NOFOLLOW | O_CLOEXEC | O_NOCTTY | O_NONBLOCK));
  if (fd.get() < 0) {
    const int err = errno;
    char detail[160];
    if (err == ELOOP) {
      return fail(r, FileProblem::symlink, Status::invalid_argument, err, what, path,
                  "is a symbolic link; refused (point to the file itself)");
    }
    std::snprintf(detail, sizeof detail, "cannot open: %s", std::strerror(err));
    return fail(r, FileProblem::cannot_open,
                err == EACCES || err == EPERM ? Status::permission_denied : Status::io_error, err, what, path, detail);
  }
  if (::fstat(fd.get(), &st) != 0) {
    const int err = errno;
    return fail(r, FileProblem::read_failed, Status::io_error, err, what, path, "fstat failed");
  }
  if (r != nullptr) {
    r->mode = static_cast<std::uint32_t>(st.st_mode & 07777);
    r->uid = static_cast<std::uint32_t>(st.st_uid);
    r->size = static_cast<std::uint64_t>(st.st_size);
  }
  if (!S_ISREG(st.st_mode)) {
    return fail(r, FileProblem::not_regular, Status::invalid_argument, 0, what, path,
                "is not a regular file (directory, device, FIFO or socket)");
  }
  char detail[200];
  if (st.st_uid != ::geteuid()) {
    std::snprintf(detail, sizeof detail, "is owned by uid %u, not by the current user (uid %u); refused",
                  static_cast<unsigned>(st.st_uid), static_cast<unsigned>(::geteuid()));
    return fail(r, FileProblem::wrong_owner, Status::permission_denied, 0, what, path, detail);
  }
  const auto mode = static_cast<unsigned>(st.st_mode & 07777);
  if ((mode & ~0600U) != 0) {
    std::snprintf(detail, sizeof detail, "has mode %04o, which grants more than 0600; refused (chmod 600 it)", mode);
    return fail(r, FileProblem::too_permissive, Status::permission_denied, 0, what, path, detail);
  }
  return Status::ok;
}

/// Read the whole (small) file; ok when exactly st_size bytes (<= cap) came before end of file.
Status read_all(int fd, std::uint8_t* buf, std::size_t cap, std::size_t& n, const char* what, const char* path,
                FileReport* r) noexcept {
  n = 0;
  for (;;) {
    if (n == cap) {  // one byte more than any valid content: the file is too large
      std::uint8_t extra = 0;
      const ssize_t k = ::read(fd, &extra, 1);
      if (k == 0) return Status::ok;
      return fail(r, FileProblem::bad_size, Status::bad_length, 0, what, path, "is too large");
    }
    const ssize_t k = ::read(fd, buf + n, cap - n);
    if (k < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      return fail(r, FileProblem::read_failed, Status::io_error, err, what, path, "read failed");
    }
    if (k == 0) return Status::ok;
    n += static_cast<std::size_t>(k);
  }
}

int hex_value(std::uint8_t c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

const char* to_string(FileProblem p) noexcept {
  switch (p) {
    case FileProblem::none:
      return "none";
    case FileProblem::cannot_open:
      return "cannot_open";
    case FileProblem::symlink:
      return "symlink";
    case FileProblem::not_regular:
      return "not_regular";
    case FileProblem::wrong_owner:
      return "wrong_owner";
    case FileProblem::too_permissive:
      return "too_permissive";
    case FileProblem::bad_size:
      return "bad_size";
    case FileProblem::bad_content:
      return "bad_content";
    case FileProblem::weak_key:
      return "weak_key";
    case FileProblem::read_failed:
      return "read_failed";
    case FileProblem::write_failed:
      return "write_failed";
  }
  return "unknown";
}

Status load_key_file(const char* path, Key& key, FileReport* report) noexcept {
  static constexpr const char* kWhat = "key file";
  if (report != nullptr) *report = FileReport{};
  Fd fd(-1);
  struct stat st {};
  Status s = open_checked(path, kWhat, false, fd, st, report);
  if (s != Status::ok) return s;
  std::uint8_t buf[33];  // 32 hex digits and a newline at most
  std::size_t n = 0;
  s = read_all(fd.get(), buf, sizeof buf, n, kWhat, path, report);
  if (s == Status::ok && static_cast<std::uint64_t>(n) != static_cast<std::uint64_t>(st.st_size))
    s = fail(report, FileProblem::read_failed, Status::io_error, 0, kWhat, path, "changed size while being read");
  Key k{};
  if (s == Status::ok) {
    if (n == kKeyBytes) {
      for (std::size_t i = 0; i < kKeyBytes; ++i) k[i] = buf[i];
    } else if (n == 2 * kKeyBytes || (n == 2 * kKeyBytes + 1 && buf[n - 1] == '\n')) {
      for (std::size_t i = 0; i < kKeyBytes && s == Status::ok; ++i) {
        const int hi = hex_value(buf[2 * i]), lo = hex_value(buf[2 * i + 1]);
        if (hi < 0 || lo < 0) {
          s = fail(report, FileProblem::bad_content, Status::bad_format, 0, kWhat, path,
                   "holds 32 characters that are not all hexadecimal digits");
        } else {
          k[i] = static_cast<std::uint8_t>((hi << 4) | lo);
        }
      }
    } else {
      char detail[160];
      std::snprintf(detail, sizeof detail,
                    "holds %zu bytes; a key is exactly 16 raw bytes or 32 hex digits (and one optional newline)", n);
      s = fail(report, FileProblem::bad_size, Status::bad_length, 0, kWhat, path, detail);
    }
  }
  if (s == Status::ok) {
    unsigned any = 0;
    for (std::uint8_t b : k) any |= b;
    if (any == 0)
      s = fail(report, FileProblem::weak_key, Status::invalid_argument, 0, kWhat, path, "is an all-zero key");
  }
  if (s == Status::ok) key = k;
  secure_zero(buf, sizeof buf);
  secure_zero(k.data(), k.size());
  return s;
}

namespace {

constexpr const char* kEpochWhat = "epoch file";

/// The counter an epoch file holds (its first read, from fd at offset 0): one decimal line 0..4294967294.
Status parse_epoch(int fd, const char* path, std::uint32_t& counter, FileReport* report) noexcept {
  std::uint8_t buf[12];  // "4294967294\n" at most
  std::size_t n = 0;
  const Status s = read_all(fd, buf, sizeof buf, n, kEpochWhat, path, report);
  if (s != Status::ok) return s;
  if (n > 0 && buf[n - 1] == '\n') --n;
  std::uint64_t value = 0;
  bool ok = n >= 1 && n <= 10;
  for (std::size_t i = 0; i < n && ok; ++i) {
    ok = buf[i] >= '0' && buf[i] <= '9';
    value = value * 10U + static_cast<std::uint64_t>(buf[i] - '0');
  }
  if (!ok || value > 0xFFFF'FFFFULL)
    return fail(report, FileProblem::bad_content, Status::bad_format, 0, kEpochWhat, path,
                "does not hold one decimal number 0..4294967294 (provision it with: printf 0 > FILE; chmod 600 FILE)");
  if (value == 0xFFFF'FFFFULL)
    return fail(report, FileProblem::bad_content, Status::out_of_range, 0, kEpochWhat, path,
                "is exhausted (4294967295): provision a new key and reset the epoch");
  counter = static_cast<std::uint32_t>(value);
  return Status::ok;
}

}  // namespace

Status read_boot_epoch(const char* path, std::uint32_t& counter, FileReport* report) noexcept {
  if (report != nullptr) *report = FileReport{};
  Fd fd(-1);
  struct stat st {};
  const Status s = open_checked(path, kEpochWhat, true, fd, st, report);
  if (s != Status::ok) return s;
  return parse_epoch(fd.get(), path, counter, report);
}

Status next_boot_epoch(const char* path, std::uint32_t& epoch, FileReport* report) noexcept {
  static constexpr const char* kWhat = kEpochWhat;
  if (report != nullptr) *report = FileReport{};
  if (path != nullptr && std::strlen(path) + 5 > kPathMax)
    return fail(report, FileProblem::cannot_open, Status::invalid_argument, 0, kWhat, path, "path too long");
  Fd fd(-1);
  struct stat st {};
  // Lock the file, then make sure the path still names the locked file: a concurrent bump renames a new
  // file over it, and a waiter must not read the old one.
  for (int attempt = 0;; ++attempt) {
    const Status s = open_checked(path, kWhat, true, fd, st, report);
    if (s != Status::ok) return s;
    if (::flock(fd.get(), LOCK_EX) != 0) {
      const int err = errno;
      return fail(report, FileProblem::read_failed, Status::io_error, err, kWhat, path, "flock failed");
    }
    struct stat now {};
    if (::lstat(path, &now) == 0 && now.st_dev == st.st_dev && now.st_ino == st.st_ino) break;
    if (attempt == 8) return fail(report, FileProblem::read_failed, Status::io_error, 0, kWhat, path, "keeps changing");
  }
  std::uint32_t counter = 0;
  const Status s = parse_epoch(fd.get(), path, counter, report);
  if (s != Status::ok) return s;
  const auto next = static_cast<std::uint32_t>(counter + 1U);

  char tmp[kPathMax];
  std::snprintf(tmp, sizeof tmp, "%s.tmp", path);
  char dir[kPathMax];
  std::snprintf(dir, sizeof dir, "%s", path);
  char* slash = std::strrchr(dir, '/');
  if (slash == nullptr) {
    std::snprintf(dir, sizeof dir, ".");
  } else if (slash == dir) {
    dir[1] = '\0';
  } else {
    *slash = '\0';
  }
  char text[16];
  const int len = std::snprintf(text, sizeof text, "%u\n", static_cast<unsigned>(next));
  Fd out(::open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_NOFOLLOW | O_CLOEXEC, 0600));
  bool written = out.get() >= 0 && ::fchmod(out.get(), 0600) == 0 &&
                 ::write(out.get(), text, static_cast<std::size_t>(len)) == len && ::fsync(out.get()) == 0;
  const int err = errno;
  out.reset(-1);
  if (written) written = ::rename(tmp, path) == 0;
  if (!written) {
    ::unlink(tmp);
    return fail(report, FileProblem::write_failed, Status::io_error, err, kWhat, path,
                "could not write the incremented epoch (write, fsync or rename failed)");
  }
  Fd d(::open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (d.get() < 0 || ::fsync(d.get()) != 0)
    return fail(report, FileProblem::write_failed, Status::io_error, errno, kWhat, path,
                "could not sync its folder after the rename");
  epoch = next;
  return Status::ok;
}

}  // namespace svfc::hal::secoc
