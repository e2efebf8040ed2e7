// SPDX-License-Identifier: BSD-3-Clause
// Hosted Linux only (library svfc_secoc_keyfile): the pre-shared key and the persisted boot epoch from
// files whose ownership and permissions are checked. The board never uses this: it takes its key and its
// boot epoch from its own secure storage (a key slot / OTP, a monotonic counter) and hands them to
// Cmac::set_key() and FreshnessCounter::for_epoch().
//
// Keys never live in the repository; tests create temporary key files. Every check is made on the opened
// descriptor (fstat), not on the path, so the file checked is the file read. No heap, no exceptions; the
// report's message is written into its own fixed buffer. Blocking file I/O: call at start-up, not in a
// control loop.
#pragma once

#include <cstddef>
#include <cstdint>

#include "svfc/hal/secoc/aes128.hpp"
#include "svfc/status.hpp"

namespace svfc::hal::secoc {

/// Why a key or epoch file was refused.
enum class FileProblem : std::uint8_t {
  none = 0,
  cannot_open,     ///< open() failed (missing, no permission, ...): report.sys_errno says why.
  symlink,         ///< The path is a symbolic link (refused: the link's target could be swapped).
  not_regular,     ///< Not a regular file (directory, device, FIFO, socket).
  wrong_owner,     ///< Not owned by the effective user.
  too_permissive,  ///< Mode grants more than 0600 (any group/other bit, execute, setuid/setgid/sticky).
  bad_size,        ///< Key: not 16 raw bytes or 32 hex characters (+ one optional newline).
  bad_content,     ///< Key: a non-hex character; epoch: not a decimal number below 2^32 - 1.
  weak_key,        ///< An all-zero key (a placeholder, not a key).
  read_failed,     ///< read() failed or the file changed size while being read.
  write_failed,    ///< Epoch: writing, syncing or renaming the new value failed.
};

/// A stable short name ("too_permissive", ...). Never null.
[[nodiscard]] const char* to_string(FileProblem p) noexcept;

/// What a load found; `message` is a complete sentence naming the path, the reason and the remedy.
struct FileReport {
  FileProblem problem = FileProblem::none;
  int sys_errno = 0;       ///< errno of the failed call, 0 otherwise.
  std::uint32_t mode = 0;  ///< st_mode & 07777 of the file, when it was opened.
  std::uint32_t uid = 0;   ///< Owner of the file, when it was opened.
  std::uint64_t size = 0;  ///< Size in bytes, when it was opened.
  char message[256] = {};
};

/// Read the 128-bit pre-shared key from `path`: a regular file (not a symlink), owned by the effective
/// user, mode 0600 or stricter (no bit outside 0600), holding exactly 16 raw bytes, or 32 hex digits
/// (either case) optionally followed by one "\n"; an all-zero key is refused. On success `key` is set
/// (and the read buffer zeroed); on failure `key` is untouched.
/// ok; io_error (cannot_open, read_failed); permission_denied (wrong_owner, too_permissive, and open()
/// denied); invalid_argument (path null or empty, symlink, not_regular, weak_key); bad_length (bad_size);
/// bad_format (bad_content). `report` (optional) says which, with a message. Cost: open, fstat, one read.
[[nodiscard]] Status load_key_file(const char* path, Key& key, FileReport* report = nullptr) noexcept;

/// The persisted boot epoch for FreshnessCounter::for_epoch(): reads the decimal counter in `path` (same
/// ownership and permission rules as the key file; one line, "0".."4294967294"), writes counter + 1 to
/// `path` durably (a temporary file in the same folder, fsync, rename over, fsync of the folder) and only
/// then sets `epoch` = counter + 1. So an epoch is handed out once even across crashes: a crash before the
/// rename hands the old value out again only if it was never returned. The file must exist (provision
/// it with `printf 0 > F && chmod 600 F`): a missing file is refused, never silently restarted at 0, since
/// that would repeat freshness values under the same key. Errors as load_key_file(), plus io_error
/// (write_failed) and out_of_range (the counter is at 2^32 - 1: re-key). Cost: two opens, fsyncs, rename.
[[nodiscard]] Status next_boot_epoch(const char* path, std::uint32_t& epoch, FileReport* report = nullptr) noexcept;

/// The check of next_boot_epoch() without the increment: `path` passes the same ownership, permission and
/// content rules, opened for writing as next_boot_epoch() will (so a file its owner cannot write is refused
/// here too), and `counter` is set to the value it holds (the epoch next_boot_epoch() would hand out minus
/// one). For a program that hands the file to another one (svsim hil passes svfc.epoch to svfc) and must
/// refuse it before starting it. Nothing is written or locked. Errors as next_boot_epoch() but write_failed.
/// Cost: open, fstat, one read.
[[nodiscard]] Status read_boot_epoch(const char* path, std::uint32_t& counter, FileReport* report = nullptr) noexcept;

}  // namespace svfc::hal::secoc
