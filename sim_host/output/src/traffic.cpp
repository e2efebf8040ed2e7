// SPDX-License-Identifier: BSD-3-Clause
#include "svsim/output/traffic.hpp"

#include <cmath>
#include <sstream>

#include "svfc/hal/can/protocol.hpp"

#include "svsim/output/wire_bits.hpp"

namespace svsim {

void TrafficMeter::record(const svfc::hal::CanFrame& f, FrameKind kind) {
  const WireBits w = wire_bits(f);
  if (f.fd) ++fd_frames_;
  for (PerId* p : {&by_id_[f.id], &by_kind_[kind]}) {
    ++p->frames;
    p->payload_bytes += f.len;
    p->bits += w.total;
    p->data_phase_bits += w.data_phase;
  }
  if (!f.extended && svfc::hal::can::is_command_id(f.id)) {
    const std::size_t i = svfc::hal::can::command_index(f.id);
    if (kind == FrameKind::actuator) ++commands_[i];
    if (kind == FrameKind::keepalive) ++keepalives_[i];
  }
}

void TrafficMeter::record_baseline(const svfc::hal::CanFrame& f) {
  ++baseline_frames_;
  baseline_bits_ += classic_frame_bits(f);
  if (!f.extended && svfc::hal::can::is_actuator_id(f.id))
    ++baseline_by_actuator_[f.id - svfc::hal::can::kActuatorBaseId];
}

void TrafficMeter::record_sync(const svfc::hal::CanFrame& f) {
  ++sync_frames_;
  sync_bits_ += wire_bits(f).total;
}

double TrafficMeter::load_percent(std::uint64_t bits, std::uint64_t data_phase_bits, double duration_s, double bitrate,
                                  double data_bitrate) const {
  if (fd_frames_ == 0) {
    const double capacity = duration_s * bitrate;
    return capacity > 0 ? 100.0 * static_cast<double>(bits) / capacity : 0.0;
  }
  return duration_s > 0 ? 100.0 * seconds(bits, data_phase_bits, bitrate, data_bitrate) / duration_s : 0.0;
}

double TrafficMeter::seconds(std::uint64_t bits, std::uint64_t data_phase_bits, double bitrate, double data_bitrate) {
  return static_cast<double>(bits - data_phase_bits) / bitrate + static_cast<double>(data_phase_bits) / data_bitrate;
}

double TrafficMeter::wire_time_s(FrameKind k, double bitrate, double data_bitrate) const {
  return seconds(bits(k), data_phase_bits(k), bitrate, data_bitrate);
}

std::string TrafficMeter::table(double duration_s, double bitrate, double data_bitrate) const {
  static constexpr const char* kNames[kActuators] = {"cav", "fin1", "fin2", "fin3", "fin4"};
  const std::uint64_t act = frames(FrameKind::actuator), keep = frames(FrameKind::keepalive);
  const double act_bits = static_cast<double>(bits(FrameKind::actuator) + bits(FrameKind::keepalive));
  const double capacity = duration_s * bitrate;
  const auto load = [&](FrameKind k) {
    return load_percent(bits(k), data_phase_bits(k), duration_s, bitrate, data_bitrate);
  };
  const double base_frames = static_cast<double>(baseline_frames_ > 0 ? baseline_frames_ : 1);
  const double base_bits = static_cast<double>(baseline_bits_ > 0 ? baseline_bits_ : 1);
  std::ostringstream tx;
  tx.setf(std::ios::fixed);
  tx.precision(2);
  tx << "    actuator frames     " << act << " triggered + " << keep << " keepalive (periodic baseline "
     << baseline_frames_ << "): " << 100.0 * static_cast<double>(act + keep) / base_frames << " % of periodic, "
     << 100.0 * (1.0 - static_cast<double>(act + keep) / base_frames) << " % fewer frames, "
     << 100.0 * (1.0 - act_bits / base_bits) << " % fewer bits\n"
     << "    per actuator        ";
  for (std::size_t i = 0; i < kActuators; ++i) {
    tx << (i ? ", " : "") << kNames[i] << " " << commands_[i] << "+" << keepalives_[i];
  }
  tx << " (triggered+keepalive)\n"
     << "    actuator bus load   " << 100.0 * act_bits / capacity << " % (baseline "
     << 100.0 * static_cast<double>(baseline_bits_) / capacity << " %); total bus load "
     << load_percent(total_bits(), total_data_phase_bits(), duration_s, bitrate, data_bitrate) << " % incl. "
     << frames(FrameKind::sensor) << " sensor and " << frames(FrameKind::status) << " status frames\n";
  if (const std::uint64_t fb = frames(FrameKind::feedback); fb > 0) {
    tx << "    actuator feedback   " << fb << " position reports, bus load " << load(FrameKind::feedback) << " %\n";
  }
  if (fd_frames_ > 0) {
    tx << "    CAN FD              " << fd_frames_ << " FD frames (data phase " << data_bitrate / 1e3
       << " kbit/s); sensor bus load " << load(FrameKind::sensor) << " %\n";
  }
  return tx.str();
}

std::uint64_t TrafficMeter::frames(FrameKind k) const {
  const auto it = by_kind_.find(k);
  return it == by_kind_.end() ? 0 : it->second.frames;
}
std::uint64_t TrafficMeter::bits(FrameKind k) const {
  const auto it = by_kind_.find(k);
  return it == by_kind_.end() ? 0 : it->second.bits;
}
std::uint64_t TrafficMeter::data_phase_bits(FrameKind k) const {
  const auto it = by_kind_.find(k);
  return it == by_kind_.end() ? 0 : it->second.data_phase_bits;
}
std::uint64_t TrafficMeter::total_data_phase_bits() const {
  std::uint64_t n = 0;
  for (const auto& [k, v] : by_kind_) n += v.data_phase_bits;
  return n;
}
std::uint64_t TrafficMeter::total_bits() const {
  std::uint64_t n = 0;
  for (const auto& [k, v] : by_kind_) n += v.bits;
  return n;
}

nlohmann::json TrafficMeter::json(double duration_s, double bitrate, double data_bitrate) const {
  const auto pct = [](double a, double b) { return b > 0 ? 100.0 * a / b : 0.0; };
  const std::uint64_t act = frames(FrameKind::actuator), keep = frames(FrameKind::keepalive);
  const std::uint64_t act_bits = bits(FrameKind::actuator) + bits(FrameKind::keepalive);
  nlohmann::json by_id = nlohmann::json::object();
  for (const auto& [id, p] : by_id_) {
    char name[16];
    std::snprintf(name, sizeof name, id > 0x7FFU ? "0x%08X" : "0x%03X", static_cast<unsigned>(id));
    by_id[name] = {{"frames", p.frames}, {"payload_bytes", p.payload_bytes}, {"bits", p.bits}};
  }
  const double capacity = duration_s * bitrate;
  nlohmann::json per = nlohmann::json::array();
  for (std::size_t i = 0; i < kActuators; ++i) {
    const std::uint64_t n = commands_[i] + keepalives_[i];
    per.push_back(
        {{"actuator", i},
         {"frames", commands_[i]},
         {"keepalive_frames", keepalives_[i]},
         {"periodic_baseline_frames", baseline_by_actuator_[i]},
         {"percent_of_periodic", pct(static_cast<double>(n), static_cast<double>(baseline_by_actuator_[i]))}});
  }
  nlohmann::json out = {
      {"bitrate_bit_s", bitrate},
      {"duration_s", duration_s},
      {"frames_by_id", by_id},
      {"actuator_frames", act},
      {"keepalive_frames", keep},
      {"actuator_frames_percent_of_periodic",
       pct(static_cast<double>(act + keep), static_cast<double>(baseline_frames_))},
      {"by_actuator", per},
      {"sensor_frames", frames(FrameKind::sensor)},
      {"status_frames", frames(FrameKind::status)},
      {"injected_frames", frames(FrameKind::injected)},
      {"bits",
       {{"actuator", bits(FrameKind::actuator)},
        {"keepalive", bits(FrameKind::keepalive)},
        {"sensor", bits(FrameKind::sensor)},
        {"status", bits(FrameKind::status)},
        {"injected", bits(FrameKind::injected)},
        {"total", total_bits()}}},
      {"bus_load_percent", load_percent(total_bits(), 0, duration_s, bitrate, data_bitrate)},
      {"actuator_bus_load_percent", pct(static_cast<double>(act_bits), capacity)},
      {"periodic_baseline",
       {{"actuator_frames", baseline_frames_},
        {"actuator_bits", baseline_bits_},
        {"actuator_bus_load_percent", pct(static_cast<double>(baseline_bits_), capacity)}}},
      {"reduction_percent",
       {{"actuator_frames",
         baseline_frames_ ? 100.0 * (1.0 - static_cast<double>(act + keep) / static_cast<double>(baseline_frames_))
                          : 0.0},
        {"actuator_bits",
         baseline_bits_ ? 100.0 * (1.0 - static_cast<double>(act_bits) / static_cast<double>(baseline_bits_)) : 0.0},
        {"note", "triggered + keepalive frames against the same controller sending every step"}}},
  };
  // Position reports only when there are any (the paper's runs keep their summary to the byte).
  if (const std::uint64_t fb = frames(FrameKind::feedback); fb > 0) {
    out["feedback_frames"] = fb;
    out["bits"]["feedback"] = bits(FrameKind::feedback);
    out["feedback_bus_load_percent"] = pct(static_cast<double>(bits(FrameKind::feedback)), capacity);
  }
  if (sync_frames_ > 0) {
    out["sync_frames"] = sync_frames_;
    out["bits"]["sync"] = sync_bits_;
  }
  // CAN FD only when there are FD frames: the loads by time on the wire, the data phase at its own rate.
  if (fd_frames_ > 0) {
    const std::uint64_t all_data = total_data_phase_bits();
    out["data_bitrate_bit_s"] = data_bitrate;
    out["fd_frames"] = fd_frames_;
    out["bits"]["data_phase"] = all_data;
    out["bus_load_percent"] = load_percent(total_bits(), all_data, duration_s, bitrate, data_bitrate);
    out["sensor_bus_load_percent"] =
        load_percent(bits(FrameKind::sensor), data_phase_bits(FrameKind::sensor), duration_s, bitrate, data_bitrate);
    if (frames(FrameKind::feedback) > 0) {
      out["feedback_bus_load_percent"] = load_percent(bits(FrameKind::feedback), data_phase_bits(FrameKind::feedback),
                                                      duration_s, bitrate, data_bitrate);
    }
  }
  return out;
}

CandumpLog::CandumpLog(const std::string& path, std::string iface, double epoch_s)
    : file_(std::fopen(path.c_str(), "w")), iface_(std::move(iface)), epoch_s_(epoch_s) {}

CandumpLog::~CandumpLog() {
  if (file_ != nullptr) std::fclose(file_);
}

void CandumpLog::write(double t_s, const svfc::hal::CanFrame& f) {
  if (file_ == nullptr) return;
  const double t = epoch_s_ + t_s;
  auto sec = static_cast<long long>(std::floor(t));
  auto usec = static_cast<long long>(std::llround((t - static_cast<double>(sec)) * 1e6));
  if (usec >= 1000000) {
    ++sec;
    usec -= 1000000;
  }
  std::fprintf(file_, f.extended ? "(%010lld.%06lld) %s %08X#" : "(%010lld.%06lld) %s %03X#", sec, usec, iface_.c_str(),
               static_cast<unsigned>(f.id));
  if (f.rtr) {
    std::fputc('R', file_);
  } else {
    if (f.fd) std::fprintf(file_, "#%X", (f.brs ? 1U : 0U) | (f.esi ? 2U : 0U));
    for (std::size_t i = 0; i < f.len; ++i) std::fprintf(file_, "%02X", f.data[i]);
  }
  std::fputc('\n', file_);
}

}  // namespace svsim
