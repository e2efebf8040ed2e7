// SPDX-License-Identifier: BSD-3-Clause
// ARM semihosting (BKPT 0xAB on M-profile): console output and the exit status, for images run under
// qemu or a debugger. Blocking; only for test and bring-up images, never in the control loop.
#pragma once

#include <cstddef>
#include <cstdint>

namespace svfc::board {

/// Write a NUL-terminated string to the host console.
void semihost_write(const char* s) noexcept;
/// Append a signed integer / a fixed-point float with `decimals` digits (no printf, no heap).
void semihost_write_int(long v) noexcept;
void semihost_write_float(float v, int decimals = 6) noexcept;
/// Open a host file (SYS_OPEN; a path relative to the debugger's or qemu's working directory) for reading
/// (`write` false) or writing, binary; the handle, or -1.
[[nodiscard]] int semihost_open(const char* path, bool write) noexcept;
/// Read up to `n` bytes (SYS_READ; blocks until the host file has some); returns how many, 0 at its end.
[[nodiscard]] std::size_t semihost_read(int handle, void* dst, std::size_t n) noexcept;
/// Write `n` bytes (SYS_WRITE); returns how many the host took.
[[nodiscard]] std::size_t semihost_write_bytes(int handle, const void* src, std::size_t n) noexcept;
/// End the program: status 0 reports success to qemu (exit code 0), anything else failure (exit code 1).
[[noreturn]] void semihost_exit(int status) noexcept;

}  // namespace svfc::board
