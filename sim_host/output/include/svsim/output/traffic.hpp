// SPDX-License-Identifier: BSD-3-Clause
// Bus traffic accounting for host-in-the-loop runs: frames, payload bytes and wire bits (exact bit
// stuffing) per ID and per kind, the bus load, the periodic baseline and the reduction; and a candump
// `-l` log that can-utils' canplayer replays.
#pragma once

#include <cstdint>
#include <cstdio>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "svfc/hal/can_frame.hpp"

namespace svsim {

/// injected: frames of a foreign node (the fault injector's babbler, malformed-frame injection); feedback:
/// the actuator nodes' position reports (ACT_FB, only with actuator.feedback_ms > 0).
enum class FrameKind { sensor, actuator, keepalive, status, injected, feedback };

/// Frames are counted as they are sent, classic or CAN FD (by `f.fd`), with exact wire bits (wire_bits.hpp).
/// The bus load is the time on the wire over the run's duration: bits at the nominal bit rate, and an FD
/// frame's data phase (with BRS) at the data bit rate. A run without FD frames reports exactly what it always
/// has (no FD keys, the same figures to the last digit).
class TrafficMeter {
 public:
  void record(const svfc::hal::CanFrame& f, FrameKind kind);
  /// The periodic baseline: the held command sent every step as actuator frames (exact bits).
  void record_baseline(const svfc::hal::CanFrame& f);
  /// A freshness-sync frame of authenticated runs (hal/can/secured.hpp: the start-up handshake, resyncs):
  /// reported apart (`sync_frames`, `bits.sync`, only when there are any), not in the load figures, which
  /// describe the steady state (a start-up handshake is 33 frames once: 11 requests, 11 two-frame answers).
  void record_sync(const svfc::hal::CanFrame& f);
  [[nodiscard]] std::uint64_t sync_frames() const { return sync_frames_; }
  /// The `can` member of summary.json: frames, payload bytes and bits per ID and per kind, bus load at the
  /// nominal bitrate, the periodic baseline and the reduction against it.
  /// With FD frames also `data_bitrate_bit_s`, `fd_frames`, `bits.data_phase` and `sensor_bus_load_percent`.
  [[nodiscard]] nlohmann::json json(double duration_s, double bitrate_bit_s, double data_bitrate_bit_s = 5e6) const;
  /// Lines for the printed table: actuator frames (triggered, keepalive, per actuator, against the periodic
  /// baseline), the actuator and the total bus load.
  [[nodiscard]] std::string table(double duration_s, double bitrate_bit_s, double data_bitrate_bit_s = 5e6) const;
  [[nodiscard]] std::uint64_t frames(FrameKind k) const;
  [[nodiscard]] std::uint64_t bits(FrameKind k) const;
  [[nodiscard]] std::uint64_t total_bits() const;
  /// CAN FD frames recorded (every kind); 0 on a classic bus.
  [[nodiscard]] std::uint64_t fd_frames() const { return fd_frames_; }
  /// Seconds the frames of kind k took on the wire.
  [[nodiscard]] double wire_time_s(FrameKind k, double bitrate_bit_s, double data_bitrate_bit_s) const;
  [[nodiscard]] std::uint64_t baseline_frames() const { return baseline_frames_; }
  [[nodiscard]] std::uint64_t baseline_bits() const { return baseline_bits_; }

 private:
  struct PerId {
    std::uint64_t frames = 0, payload_bytes = 0, bits = 0;
    std::uint64_t data_phase_bits = 0;  ///< Of `bits`, those at the data bit rate (CAN FD with BRS).
  };
  /// Percent of the duration the given bits occupy (the classic formula when there are no FD frames).
  [[nodiscard]] double load_percent(std::uint64_t bits, std::uint64_t data_phase_bits, double duration_s,
                                    double bitrate_bit_s, double data_bitrate_bit_s) const;
  [[nodiscard]] std::uint64_t data_phase_bits(FrameKind k) const;
  [[nodiscard]] std::uint64_t total_data_phase_bits() const;
  /// Seconds on the wire of `bits`, of which `data_phase_bits` at the data bit rate.
  [[nodiscard]] static double seconds(std::uint64_t bits, std::uint64_t data_phase_bits, double bitrate_bit_s,
                                      double data_bitrate_bit_s);
  std::uint64_t fd_frames_ = 0;
  std::map<std::uint32_t, PerId> by_id_;
  std::map<FrameKind, PerId> by_kind_;
  std::uint64_t baseline_frames_ = 0, baseline_bits_ = 0;
  std::uint64_t sync_frames_ = 0, sync_bits_ = 0;
  static constexpr std::size_t kActuators = 5;
  /// Per actuator (0 cavitator, 1-4 fins): triggered command frames, keepalive frames, periodic baseline.
  std::uint64_t commands_[kActuators]{}, keepalives_[kActuators]{}, baseline_by_actuator_[kActuators]{};
};

/// Writes candump -l lines: `(sec.usec) IFACE ID#DATA` (classic), `ID#R` (remote), `ID##FDATA` (CAN FD, F
/// the flags nibble: 1 BRS, 2 ESI), with 3 hex digits for base IDs and 8 for extended; flushed on close.
class CandumpLog {
 public:
  CandumpLog(const std::string& path, std::string iface, double epoch_s);
  ~CandumpLog();
  CandumpLog(const CandumpLog&) = delete;
  CandumpLog& operator=(const CandumpLog&) = delete;
  void write(double t_s, const svfc::hal::CanFrame& f);
  [[nodiscard]] bool ok() const { return file_ != nullptr; }

 private:
  std::FILE* file_ = nullptr;
  std::string iface_;
  double epoch_s_;
};

}  // namespace svsim
