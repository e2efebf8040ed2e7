// SPDX-License-Identifier: BSD-3-Clause
// The lockstep side channel between svsim and svfc: a SOCK_SEQPACKET socket pair outside the CAN bus, so
// that synchronisation adds no frame to the bus and nothing to the traffic figures. Each control step k:
//   1. svsim puts this step's frames on the bus (sensor frames, and whatever its fault injector adds) and
//      sends a LockstepTick naming every one of them (FrameTag);
//   2. svfc receives from the bus until it has seen every named frame (or the grace time passes: the rest
//      is lost on the bus and counted), handles them, runs step k, puts its frames on the bus and sends a
//      LockstepAck naming every frame it sent;
//   3. svsim receives from the bus until it has seen every named frame (same grace), so it can tell its
//      peer's frames from foreign ones and from losses, and only then advances the plant.
// svfc drains the bus after each tick, svsim after each acknowledgement (frames that a queue could not hold
// are counted from SO_RXQ_OVFL, never lost silently). A missing frame costs at most the grace time, never a
// deadlock. Each side waits for the other's message in one blocking recv(2) (the socket's receive timeout
// bounds it); with --spin, first by polling for up to kLockstepSpin_ns: no sleep and no wake-up, for when each
// process has a CPU of its own (refused with fewer than 2; docs/performance.md). Start: svfc sends a ready
// acknowledgement (step = kLockstepReady) once its bus socket is open. End: svsim sends LockstepEnd; an end of the
// channel without it means the peer died (svfc exits 5). The acknowledgement also carries the controller's internals
// for the trace (telemetry the bus never sees). Plain structs, fixed size, little-endian, their layout pinned
// below: the same bytes on x86-64, aarch64 and the Cortex-M7, whose processor-in-the-loop image speaks them
// over a UART (a byte stream: a message is read as its first 8 bytes, magic and kind, then the rest of its kind).
#pragma once

#if defined(__linux__)
#include <sched.h>
#endif

#include <cstddef>
#include <cstdint>

#include "svfc/hal/can_frame.hpp"

namespace svfc::app {

inline constexpr std::uint32_t kLockstepMagic = 0x53564643;  // "SVFC"
/// Step value of the one acknowledgement svfc sends before the first step: its bus socket is open, so
/// frames sent from now on reach it.
inline constexpr std::uint32_t kLockstepReady = 0xFFFFFFFFU;
/// --spin: how long a side polls the channel (recv MSG_DONTWAIT in a loop) before it blocks.
inline constexpr std::uint64_t kLockstepSpin_ns = 2'000'000;
#if defined(__linux__)
/// The CPUs the calling thread may run on (sched_getaffinity); --spin needs 2: a poller that shares its only CPU
/// with its peer keeps the peer from answering.
[[nodiscard]] inline int usable_cpus() noexcept {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) != 0) return 1;
  return CPU_COUNT(&set);
}
#endif
inline constexpr std::size_t kMaxTickFrames = 64;  ///< Frames the simulator may put on the bus in one step.
inline constexpr std::size_t kMaxAckFrames = 16;   ///< Frames the firmware may put on the bus in one step.

enum class LockstepKind : std::uint32_t { tick = 1, ack = 2, end = 3 };

/// Names one frame on the bus: its identifier and format, its length and an FNV-1a hash of its payload.
struct FrameTag {
  std::uint32_t id = 0;
  std::uint8_t len = 0;
  std::uint8_t flags = 0;  ///< bit 0 extended, 1 rtr, 2 fd, 3 brs
  std::uint16_t reserved = 0;
  std::uint32_t hash = 0;
  friend constexpr bool operator==(const FrameTag&, const FrameTag&) = default;
};

[[nodiscard]] constexpr FrameTag tag_of(const hal::CanFrame& f) noexcept {
  std::uint32_t h = 2166136261U;
  for (std::size_t i = 0; i < f.len && i < hal::kFdMaxData; ++i) h = (h ^ f.data[i]) * 16777619U;
  FrameTag t;
  t.id = f.id;
  t.len = f.len;
  t.flags =
      static_cast<std::uint8_t>((f.extended ? 1U : 0U) | (f.rtr ? 2U : 0U) | (f.fd ? 4U : 0U) | (f.brs ? 8U : 0U));
  t.hash = h;
  return t;
}

struct LockstepTick {
  std::uint32_t magic = kLockstepMagic;
  LockstepKind kind = LockstepKind::tick;
  std::uint32_t step = 0;
  std::uint32_t frames = 0;  ///< Valid entries of `tag`.
  FrameTag tag[kMaxTickFrames]{};
};

struct LockstepAck {
  std::uint32_t magic = kLockstepMagic;
  LockstepKind kind = LockstepKind::ack;
  std::uint32_t step = 0;
  std::uint8_t status = 0;  ///< svfc::Status of the step.
  std::uint8_t event = 0;
  std::uint8_t mode = 0;  ///< app::Mode of the node after the step.
  std::uint8_t tx_failures = 0;
  std::uint16_t sample_seq = 0;  ///< The sensor sample the step used.
  std::uint16_t missing = 0;     ///< Frames named by the tick that never arrived (lost on the bus).
  std::uint32_t frames = 0;      ///< Valid entries of `tag`: every frame svfc put on the bus this step.
  FrameTag tag[kMaxAckFrames]{};
  std::uint32_t rx_rejected = 0;  ///< Frames the firmware has rejected so far (all reasons).
  double tau[3] = {0, 0, 0};
  double eta[3] = {0, 0, 0};
  double z2[3] = {0, 0, 0};
  double u_demand[5] = {0, 0, 0, 0, 0};
  double achieved[4] = {1, 1, 1, 1};
  double x1r[3] = {0, 0, 0};  ///< The reference the law tracked (governed).
};

struct LockstepEnd {
  std::uint32_t magic = kLockstepMagic;
  LockstepKind kind = LockstepKind::end;
};

// The wire layout, the same on every target (a byte stream carries these structs as they are).
static_assert(sizeof(FrameTag) == 12 && alignof(FrameTag) == 4);
static_assert(sizeof(LockstepTick) == 16 + kMaxTickFrames * 12 && offsetof(LockstepTick, tag) == 16);
static_assert(offsetof(LockstepAck, tag) == 24 && offsetof(LockstepAck, rx_rejected) == 216);
static_assert(offsetof(LockstepAck, tau) == 224 && offsetof(LockstepAck, x1r) == 368 && sizeof(LockstepAck) == 392);
static_assert(sizeof(LockstepEnd) == 8);
/// Bytes that open every message: magic and kind.
inline constexpr std::size_t kLockstepHeaderBytes = 8;

}  // namespace svfc::app
