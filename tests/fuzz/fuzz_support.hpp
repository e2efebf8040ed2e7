// SPDX-License-Identifier: BSD-3-Clause
// Shared by the fuzz targets: a reader over the fuzzer's bytes (never fails: past the end it yields zeros),
// the invariant check (prints what broke and aborts, which libFuzzer reports as a finding and saves the
// input), a CAN frame builder biased towards the protocol's IDs and lengths, and a private temporary file
// for the entry points that read files.
#pragma once

#include <unistd.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <string_view>

#include "svfc/hal/can/protocol.hpp"
#include "svfc/hal/can_frame.hpp"

// The one fuzzer entry point each target defines (libFuzzer's main, or tests/fuzz/replay_main.cpp, calls it).
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace svfc::fuzz {

[[noreturn]] inline void fail(const char* file, int line, const char* expr, const std::string& detail) {
  std::fprintf(stderr, "\n*** fuzz invariant broken at %s:%d: %s\n*** %s\n", file, line, expr, detail.c_str());
  std::fflush(stderr);
  std::abort();
}

}  // namespace svfc::fuzz

/// An invariant: when `cond` is false, report `detail` (a std::string expression) and abort.
#define FUZZ_CHECK(cond, detail)                                          \
  do {                                                                    \
    if (!(cond)) ::svfc::fuzz::fail(__FILE__, __LINE__, #cond, (detail)); \
  } while (false)

namespace svfc::fuzz {

/// Consumes the fuzzer's bytes front to back.
class Input {
 public:
  Input(const std::uint8_t* data, std::size_t size) noexcept : data_(data), size_(size) {}
  [[nodiscard]] bool empty() const noexcept { return pos_ >= size_; }
  [[nodiscard]] std::size_t remaining() const noexcept { return pos_ < size_ ? size_ - pos_ : 0; }

  std::uint8_t u8() noexcept { return pos_ < size_ ? data_[pos_++] : std::uint8_t{0}; }
  // Little-endian; each byte read in its own statement (the order of reads inside one expression is unspecified).
  std::uint16_t u16() noexcept {
    const unsigned lo = u8();
    const unsigned hi = u8();
    return static_cast<std::uint16_t>(lo | (hi << 8U));
  }
  std::uint32_t u32() noexcept {
    const std::uint32_t lo = u16();
    const std::uint32_t hi = u16();
    return lo | (hi << 16U);
  }
  std::uint64_t u64() noexcept {
    const std::uint64_t lo = u32();
    const std::uint64_t hi = u32();
    return lo | (hi << 32U);
  }
  std::int16_t i16() noexcept { return static_cast<std::int16_t>(u16()); }
  bool flag() noexcept { return (u8() & 1U) != 0; }
  /// Any double, NaN and infinities included (the raw bit pattern).
  double bits_f64() noexcept {
    const std::uint64_t b = u64();
    double d = 0.0;
    std::memcpy(&d, &b, sizeof d);
    return d;
  }
  /// A double for a physical value: mostly moderate (raw int16 at the given scale plus a fine part), sometimes
  /// an edge (0, +-huge, +-inf, NaN, the raw bit pattern).
  double value(double scale) noexcept {
    const std::uint8_t sel = u8();
    if (sel < 200) {
      const double coarse = static_cast<double>(i16()) * scale;
      const double fine = static_cast<double>(static_cast<std::int8_t>(u8())) * scale / 256.0;
      return coarse + fine;
    }
    switch (sel % 8) {
      case 0:
        return 0.0;
      case 1:
        return 1e300;
      case 2:
        return -1e300;
      case 3:
        return std::numeric_limits<double>::infinity();
      case 4:
        return -std::numeric_limits<double>::infinity();
      case 5:
        return std::numeric_limits<double>::quiet_NaN();
      case 6:
        return static_cast<double>(i16()) * scale * 1e3;
      default:
        return bits_f64();
    }
  }
  /// Up to n bytes (fewer at the end of the input).
  std::string_view bytes(std::size_t n) noexcept {
    const std::size_t k = n < remaining() ? n : remaining();
    const std::string_view v(reinterpret_cast<const char*>(data_ + pos_), k);
    pos_ += k;
    return v;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

/// Every ID this protocol defines.
/// (The classic IDs the first seeds were written against first, so that their indices keep their meaning.)
inline constexpr std::array<std::uint32_t, 20> kProtocolIds{
    hal::can::kActuatorBaseId,     hal::can::kActuatorBaseId + 1,  hal::can::kActuatorBaseId + 2,
    hal::can::kActuatorBaseId + 3, hal::can::kActuatorBaseId + 4,  hal::can::kSensorAttitudeId,
    hal::can::kSensorRatesId,      hal::can::kSensorPsiVelocityId, hal::can::kFirmwareStatusId,
    hal::can::kFeedbackBaseId,     hal::can::kFeedbackBaseId + 1,  hal::can::kFeedbackBaseId + 2,
    hal::can::kFeedbackBaseId + 3, hal::can::kFeedbackBaseId + 4,  hal::can::kSensorSampleFdId,
    hal::can::kCurveBaseId,        hal::can::kCurveBaseId + 1,     hal::can::kCurveBaseId + 2,
    hal::can::kCurveBaseId + 3,    hal::can::kCurveBaseId + 4};

/// A frame from the input: an ID (a protocol ID, a neighbour of one, or any 11/29-bit value), flags (mostly a
/// classic base data frame), a length (mostly a protocol or classic length, sometimes any byte, CAN FD or not,
/// so 9..255 too when `any_length`), up to 64 payload bytes, and on request a correct CRC byte (the codec's own
/// frame_crc) so that the checks after the CRC are reached. The result may be malformed on purpose.
inline hal::CanFrame frame_from(Input& in, bool any_length) {
  hal::CanFrame f;
  const std::uint8_t sel = in.u8();
  switch (sel & 0x3U) {
    case 0:
    case 1:
      f.id = kProtocolIds[in.u8() % kProtocolIds.size()];
      break;
    case 2: {
      const std::uint32_t base = kProtocolIds[in.u8() % kProtocolIds.size()];
      f.id = base + (in.u8() % 3U) - 1U;  // a neighbour of a protocol ID
      break;
    }
    default:
      f.id = in.u32();
      break;
  }
  const std::uint8_t flags = (sel & 0x4U) != 0 ? in.u8() : std::uint8_t{0};
  f.extended = (flags & 0x01U) != 0;
  f.rtr = (flags & 0x02U) != 0;
  f.fd = (flags & 0x04U) != 0;
  f.brs = (flags & 0x08U) != 0;
  f.esi = (flags & 0x10U) != 0;
  f.error = (flags & 0x20U) != 0;
  f.id &= f.extended ? hal::kMaxExtendedId : hal::kMaxStandardId;
  if ((flags & 0x40U) != 0) f.id = in.u32();  // out of its format's range too
  const std::uint8_t len_sel = in.u8();
  if ((len_sel & 0x80U) != 0 && any_length) {
    f.len = in.u8();
  } else if ((len_sel & 0x40U) != 0) {
    static constexpr std::uint8_t kFd[] = {12, 16, 20, 24, 32, 48, 64};
    f.len = kFd[len_sel % sizeof kFd];
  } else if ((len_sel & 0x20U) != 0) {
    f.len = static_cast<std::uint8_t>(len_sel % 9U);
  } else {
    f.len = (len_sel & 0x1U) != 0 ? hal::can::kActuatorLen : hal::can::kSensorLen;
  }
  const std::size_t n = f.len < hal::kFdMaxData ? f.len : hal::kFdMaxData;
  const std::string_view payload = in.bytes(n);
  std::memcpy(f.data.data(), payload.data(), payload.size());
  if ((sel & 0x8U) != 0) f.data[0] = hal::can::frame_crc(f);
  return f;
}

/// A private file for entry points that read a file (one per process, removed at exit).
class TempFile {
 public:
  explicit TempFile(const char* suffix) {
    const char* dir = std::getenv("TMPDIR");
    path_ =
        std::string(dir != nullptr && *dir != '\0' ? dir : "/tmp") + "/svfc-fuzz-" + std::to_string(getpid()) + suffix;
  }
  ~TempFile() { (void)std::remove(path_.c_str()); }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;

  /// Replace the file's content; aborts when the file cannot be written (not a finding of the target).
  const std::string& write(std::string_view content) const {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.close();
    if (!out) fail(__FILE__, __LINE__, "write", "cannot write " + path_);
    return path_;
  }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

 private:
  std::string path_;
};

}  // namespace svfc::fuzz
