// SPDX-License-Identifier: BSD-3-Clause
#include "svsim/output/step_record.hpp"

#include <array>
#include <charconv>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <thread>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <iomanip>
#include <ostream>

namespace svsim {

namespace {

constexpr std::size_t kTraceColumns = 37;  // the doubles of a row (t and 36 values; event is separate)
constexpr std::size_t kChunkRows = 256;
constexpr std::size_t kMaxChunks = 8;

/// A column's last value and its text, reused while the value's bits do not change (held eta and u,
/// constant references, zero disturbance repeat from row to row).
struct Column {
  std::uint64_t bits = 0;
  unsigned char len = 0;
  char text[32] = {};

  void put(char*& p, double x) {
    std::uint64_t b;
    std::memcpy(&b, &x, sizeof b);
    if (len == 0 || b != bits) {
      const std::to_chars_result r = std::to_chars(text, text + sizeof text, x);
      len = static_cast<unsigned char>(r.ptr - text);
      bits = b;
    }
    std::memcpy(p, text, len);
    p += len;
  }
};

struct Chunk {
  std::array<StepRecord, kChunkRows> rows;
  std::size_t n = 0;
};

}  // namespace

struct TraceWriter::Worker {
  explicit Worker(std::ostream& o) : out(o), filling(std::make_unique<Chunk>()), thread([this] { run(); }) {}

  ~Worker() {
    {
      const std::lock_guard<std::mutex> lock(mutex);
      if (filling->n != 0) full.push_back(std::move(filling));
      done = true;
    }
    to_worker.notify_one();
    thread.join();
  }

  Worker(const Worker&) = delete;
  Worker& operator=(const Worker&) = delete;

  void write(const StepRecord& r) {
    filling->rows[filling->n++] = r;
    if (filling->n < kChunkRows) return;
    std::unique_lock<std::mutex> lock(mutex);
    full.push_back(std::move(filling));
    if (empty.empty() && chunks < kMaxChunks) {
      ++chunks;
      filling = std::make_unique<Chunk>();
    } else {
      to_writer.wait(lock, [this] { return !empty.empty(); });
      filling = std::move(empty.back());
      empty.pop_back();
    }
    lock.unlock();
    to_worker.notify_one();
  }

  void run() {
    for (;;) {
      std::unique_ptr<Chunk> c;
      {
        std::unique_lock<std::mutex> lock(mutex);
        to_worker.wait(lock, [this] { return !full.empty() || done; });
        if (full.empty()) return;  // done and nothing left
        c = std::move(full.front());
        full.pop_front();
      }
      for (std::size_t i = 0; i < c->n; ++i) format(c->rows[i]);
      c->n = 0;
      {
        const std::lock_guard<std::mutex> lock(mutex);
        empty.push_back(std::move(c));
      }
      to_writer.notify_one();
    }
  }

  void format(const StepRecord& r) {
    char row[kTraceColumns * (sizeof(Column::text) + 1) + 4];  // every value at its longest, commas, event, newline
    char* p = row;
    std::size_t c = 0;
    columns[c++].put(p, r.t_s);
    const auto put = [&](const auto& v) {
      for (Eigen::Index i = 0; i < v.size(); ++i) {
        *p++ = ',';
        columns[c++].put(p, v(i));
      }
    };
    put(r.euler_rad);
    put(r.reference_rad);
    put(r.omega_body_rad_s);
    put(r.tau);
    put(r.eta);
    put(r.u_cmd_rad);
    put(r.z2);
    put(r.hmf);
    *p++ = ',';
    *p++ = r.event ? '1' : '0';
    put(r.u_demand_rad);
    put(r.u_applied_rad);
    *p++ = '\n';
    out.write(row, p - row);
  }

  std::ostream& out;
  Column columns[kTraceColumns];  // the worker's only
  std::unique_ptr<Chunk> filling;  // the writer's only
  std::mutex mutex;
  std::condition_variable to_worker, to_writer;
  std::deque<std::unique_ptr<Chunk>> full, empty;
  std::size_t chunks = 1;
  bool done = false;
  std::thread thread;  // last: starts after everything above exists
};

TraceWriter::TraceWriter(std::ostream& out) {
  out << "t,phi,theta,psi,phi_d,theta_d,psi_d,p,q,r,tau_1,tau_2,tau_3,eta_1,eta_2,eta_3,"
         "delta_c,delta_f1,delta_f2,delta_f3,delta_f4,z2_1,z2_2,z2_3,hmf_1,hmf_2,hmf_3,event,"
         "dem_c,dem_f1,dem_f2,dem_f3,dem_f4,app_c,app_f1,app_f2,app_f3,app_f4\n";
  worker_ = std::make_unique<Worker>(out);
}

TraceWriter::~TraceWriter() = default;

void TraceWriter::write(const StepRecord& r) { worker_->write(r); }

SummaryBuilder::SummaryBuilder(std::string scenario, double dt_s, double settle_s) : settle_s_(settle_s) {
  s_.scenario = std::move(scenario);
  s_.dt_s = dt_s;
}

void SummaryBuilder::add(const StepRecord& r) {
  const long step = s_.steps;
  ++s_.steps;
  if (r.event) {
    ++s_.events;
    if (last_event_step_ >= 0) gaps_steps_.add(static_cast<std::uint64_t>(step - last_event_step_));
    last_event_step_ = step;
  }
  s_.max_abs_actuator_rad = s_.max_abs_actuator_rad.cwiseMax(r.u_cmd_rad.cwiseAbs());
  s_.peak_applied_rad = s_.peak_applied_rad.cwiseMax(r.u_applied_rad.cwiseAbs());
  for (Eigen::Index i = 0; i < 5; ++i) {
    if ((r.at_travel >> i) & 1U) travel_steps_(i) += 1.0;
    if ((r.slew_limited >> i) & 1U) slew_steps_(i) += 1.0;
  }
  achieved_sum_ += r.achieved;
  s_.achieved_min = s_.achieved_min.cwiseMin(r.achieved);
  // Counted by step index, not by float time, so t = 1 s itself is included exactly once.
  if (r.t_s + 0.5 * s_.dt_s >= settle_s_) {
    Vec3 e;
    for (Eigen::Index i = 0; i < 3; ++i) e(i) = std::remainder(r.euler_rad(i) - r.reference_rad(i), 2.0 * M_PI);
    sq_err_ += e.cwiseAbs2();
    s_.max_error_after_1s = s_.max_error_after_1s.cwiseMax(e.cwiseAbs());
    sq_obs_ += (r.z2 - r.hmf).cwiseAbs2();
    ++settled_;
    if (r.t_s + 0.5 * s_.dt_s >= final_from_s_)
      s_.max_error_final_window = s_.max_error_final_window.cwiseMax(e.cwiseAbs());
    Vec3 ef;
    for (Eigen::Index i = 0; i < 3; ++i) {
      const double x1r = std::isnan(r.flyable_reference_rad(i)) ? r.reference_rad(i) : r.flyable_reference_rad(i);
      ef(i) = std::remainder(r.euler_rad(i) - x1r, 2.0 * M_PI);
    }
    sq_flyable_ += ef.cwiseAbs2();
  }
}

void SummaryBuilder::count_status(const std::string& status) { ++s_.held_steps[status]; }

RunSummary SummaryBuilder::finish() const {
  RunSummary s = s_;
  s.trigger_ratio = s.steps ? static_cast<double>(s.events) / static_cast<double>(s.steps) : 0.0;
  if (s.steps > 0) {
    const double n = static_cast<double>(s.steps);
    s.time_at_travel = travel_steps_ / n;
    s.time_slew_limited = slew_steps_ / n;
    s.achieved_mean = achieved_sum_ / n;
  }
  if (settled_ > 0) {
    s.rms_error_after_1s = (sq_err_ / static_cast<double>(settled_)).cwiseSqrt();
    s.observer_rms_error_after_1s = (sq_obs_ / static_cast<double>(settled_)).cwiseSqrt();
    s.rms_error_flyable_after_1s = (sq_flyable_ / static_cast<double>(settled_)).cwiseSqrt();
  }
  if (gaps_steps_.count() > 0) {
    s.inter_event_min_s = static_cast<double>(gaps_steps_.min()) * s.dt_s;
    s.inter_event_max_s = static_cast<double>(gaps_steps_.max()) * s.dt_s;
    s.inter_event_median_s = gaps_steps_.median() * s.dt_s;
  }
  return s;
}

namespace {
template <typename V> nlohmann::json json_array(const V& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}
}  // namespace

void write_summary_json(std::ostream& out, const RunSummary& s) {
  nlohmann::ordered_json js;
  js["scenario"] = s.scenario;
  js["dt"] = s.dt_s;
  js["steps"] = s.steps;
  js["events"] = s.events;
  js["trigger_ratio"] = s.trigger_ratio;
  js["inter_event_s"] = {
      {"min", s.inter_event_min_s}, {"median", s.inter_event_median_s}, {"max", s.inter_event_max_s}};
  js["rms_error_after_1s"] = json_array(s.rms_error_after_1s);
  js["max_error_after_1s"] = json_array(s.max_error_after_1s);
  js["observer_rms_error_after_1s"] = s.observer_known ? json_array(s.observer_rms_error_after_1s) : nlohmann::json();
  js["max_abs_actuator_rad"] = json_array(s.max_abs_actuator_rad);
  js["held_steps"] = s.held_steps;
  js["coasting_steps"] = s.coasting_steps;
  js["rms_error_flyable_after_1s"] = json_array(s.rms_error_flyable_after_1s);
  js["final_window_s"] = s.final_window_s;
  js["max_error_final_window"] = json_array(s.max_error_final_window);
  js["actuators"] = {
      {"names", {"cavitator", "fin1", "fin2", "fin3", "fin4"}},
      {"peak_applied_rad", json_array(s.peak_applied_rad)},
      {"travel_rad", json_array(s.travel_rad)},
      {"time_at_travel", json_array(s.time_at_travel)},
      {"time_slew_limited", json_array(s.time_slew_limited)},
      {"achieved_fraction_mean", json_array(s.achieved_mean)},
      {"achieved_fraction_min", json_array(s.achieved_min)},
      {"note", "applied: the simulated actuators; achieved: allocated share of the roll, pitch, yaw, heave demand"}};
  for (const auto& [k, v] : s.extra.items()) js[k] = v;
  out << js.dump(2) << '\n';
}

void print_summary_table(std::ostream& out, const RunSummary& s) {
  constexpr double kDeg = 180.0 / M_PI;
  const auto flags = out.flags();
  out << std::fixed;
  out << "scenario " << s.scenario << ", dt " << std::setprecision(4) << s.dt_s * 1e3 << " ms, " << s.steps
      << " steps\n";
  out << "  events            " << s.events << " (execution frequency " << std::setprecision(2)
      << 100.0 * s.trigger_ratio << " %)\n";
  out << "  inter-event       min " << std::setprecision(1) << s.inter_event_min_s * 1e3 << " ms, median "
      << s.inter_event_median_s * 1e3 << " ms, max " << s.inter_event_max_s * 1e3 << " ms\n";
  out << "  after t = 1 s           phi        theta      psi\n";
  const auto row = [&](const char* name, const Vec3& v, double scale, const char* unit) {
    out << "  " << std::left << std::setw(22) << name << std::right;
    for (Eigen::Index i = 0; i < 3; ++i) out << std::setw(11) << std::setprecision(4) << v(i) * scale;
    out << "  " << unit << '\n';
  };
  row("rms tracking error", s.rms_error_after_1s, kDeg, "deg");
  row("max tracking error", s.max_error_after_1s, kDeg, "deg");
  if (s.observer_known) row("rms observer error", s.observer_rms_error_after_1s, 1.0, "rad/s^2");
  else out << "  rms observer error      (not observable: z2 does not travel on the bus in realtime mode)\n";
  out << "  max |actuator|    ";
  const char* names[5] = {"cav", "f1", "f2", "f3", "f4"};
  for (Eigen::Index i = 0; i < 5; ++i)
    out << ' ' << names[i] << ' ' << std::setprecision(1) << s.max_abs_actuator_rad(i) * kDeg;
  out << " deg (commanded)\n";
  if (s.travel_rad.maxCoeff() > 0.0) {
    out << "  peak / travel     ";
    for (Eigen::Index i = 0; i < 5; ++i) {
      out << ' ' << names[i] << ' ' << std::setprecision(2) << s.peak_applied_rad(i) / s.travel_rad(i);
    }
    out << " (applied)\n  at travel / slew  ";
    for (Eigen::Index i = 0; i < 5; ++i) {
      out << ' ' << names[i] << ' ' << std::setprecision(1) << 100.0 * s.time_at_travel(i) << '/'
          << 100.0 * s.time_slew_limited(i) << '%';
    }
    out << " of steps\n";
  }
  for (const auto& [k, v] : s.held_steps) out << "  held steps (" << k << ")  " << v << '\n';
  if (s.coasting_steps != 0) out << "  steps flown on the prediction (coasting)  " << s.coasting_steps << '\n';
  out.flags(flags);
  out << s.extra_text;
}

}  // namespace svsim
