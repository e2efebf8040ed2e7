// SPDX-License-Identifier: BSD-3-Clause
#include "semihosting.hpp"

namespace svfc::board {
namespace {
constexpr int kSysOpen = 0x01;
constexpr int kSysWrite = 0x05;
constexpr int kSysRead = 0x06;
constexpr int kSysWrite0 = 0x04;
constexpr int kSysExit = 0x18;
constexpr std::uint32_t kAdpStoppedApplicationExit = 0x20026;
constexpr std::uint32_t kAdpStoppedRunTimeErrorUnknown = 0x20023;

int call(int op, const void* arg) noexcept {
  register int r0 asm("r0") = op;
  register const void* r1 asm("r1") = arg;
  asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}
}  // namespace

void semihost_write(const char* s) noexcept { (void)call(kSysWrite0, s); }

int semihost_open(const char* path, bool write) noexcept {
  std::size_t len = 0;
  while (path[len] != '\0') ++len;
  // Modes (ARM semihosting): 1 "rb", 5 "wb".
  const std::uintptr_t args[3] = {reinterpret_cast<std::uintptr_t>(path), write ? 5U : 1U, len};
  return call(kSysOpen, args);
}

std::size_t semihost_read(int handle, void* dst, std::size_t n) noexcept {
  const std::uintptr_t args[3] = {static_cast<std::uintptr_t>(handle), reinterpret_cast<std::uintptr_t>(dst), n};
  const auto left = static_cast<std::size_t>(call(kSysRead, args));  // the bytes not read
  return left <= n ? n - left : 0;
}

std::size_t semihost_write_bytes(int handle, const void* src, std::size_t n) noexcept {
  const std::uintptr_t args[3] = {static_cast<std::uintptr_t>(handle), reinterpret_cast<std::uintptr_t>(src), n};
  const auto left = static_cast<std::size_t>(call(kSysWrite, args));  // the bytes not written
  return left <= n ? n - left : 0;
}

void semihost_write_int(long v) noexcept {
  char buf[24];
  int i = 23;
  buf[i] = '\0';
  const bool neg = v < 0;
  unsigned long u = neg ? 0UL - static_cast<unsigned long>(v) : static_cast<unsigned long>(v);
  do {
    buf[--i] = static_cast<char>('0' + static_cast<int>(u % 10U));
    u /= 10U;
  } while (u != 0U && i > 1);
  if (neg) buf[--i] = '-';
  semihost_write(buf + i);
}

void semihost_write_float(float v, int decimals) noexcept {
  if (v != v) {
    semihost_write("nan");
    return;
  }
  if (v < 0.0f) {
    semihost_write("-");
    v = -v;
  }
  long scale = 1;
  for (int i = 0; i < decimals; ++i) scale *= 10;
  const auto whole = static_cast<long>(v);
  auto frac = static_cast<long>((v - static_cast<float>(whole)) * static_cast<float>(scale) + 0.5f);
  long w = whole;
  if (frac >= scale) {
    frac -= scale;
    ++w;
  }
  semihost_write_int(w);
  semihost_write(".");
  char digits[16];
  for (int i = decimals - 1; i >= 0; --i) {
    digits[i] = static_cast<char>('0' + static_cast<int>(frac % 10));
    frac /= 10;
  }
  digits[decimals] = '\0';
  semihost_write(digits);
}

void semihost_exit(int status) noexcept {
  const std::uint32_t reason = status == 0 ? kAdpStoppedApplicationExit : kAdpStoppedRunTimeErrorUnknown;
  (void)call(kSysExit, reinterpret_cast<const void*>(reason));
  for (;;) {
  }
}

}  // namespace svfc::board
