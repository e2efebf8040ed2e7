// SPDX-License-Identifier: BSD-3-Clause
// One control step as the runners record it, and what is made of a run's records: the trace CSV and the
// summary (tracking, observer, trigger statistics). Shared by the in-process and host-in-the-loop runners so
// their outputs can be compared field by field.
#pragma once

#include <iosfwd>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "svfc/histogram.hpp"

#include "svsim/plant/plant.hpp"

namespace svsim {

struct StepRecord {
  double t_s = 0.0;
  Vec3 euler_rad = Vec3::Zero();
  Vec3 reference_rad = Vec3::Zero();
  Vec3 omega_body_rad_s = Vec3::Zero();
  Vec3 tau = Vec3::Zero();
  Vec3 eta = Vec3::Zero();
  Vec5 u_cmd_rad = Vec5::Zero();      ///< The actuator command in force after this step.
  Vec5 u_demand_rad = Vec5::Zero();   ///< What the controller's law and allocation demanded (before limits).
  Vec5 u_applied_rad = Vec5::Zero();  ///< The simulated actuators' deflections at t.
  std::uint8_t at_travel = 0;         ///< Bit i: actuator i at its travel (servo model).
  std::uint8_t slew_limited = 0;      ///< Bit i: actuator i slew-limited in the period that ended at t.
  Eigen::Vector4d achieved = Eigen::Vector4d::Ones();  ///< Fraction of the roll/pitch/yaw/heave demand allocated.
  Vec3 flyable_reference_rad =
      Vec3::Constant(std::numeric_limits<double>::quiet_NaN());  ///< The governed X1r (NaN: unknown).
  Vec3 z2 = Vec3::Zero();
  Vec3 hmf = Vec3::Zero();  ///< The true H Mf.
  bool event = false;
};

/// Writes trace.csv: the header of the issue, one row per control step, every double as its shortest
/// round-trip text (std::to_chars into one buffer per row, one write per row). The rows are formatted and
/// written by a worker thread, so that the simulation does not wait for the text (about a fifth of a
/// paper-4.1 run's instructions): write() copies the record into a chunk of 256 and hands full chunks over
/// (at most 8 in flight, then it waits). The destructor writes every row still queued before it returns,
/// also while an exception unwinds (the rows before a divergence stay in the trace). The output stream
/// must not be used by anyone else while the writer exists.
class TraceWriter {
 public:
  explicit TraceWriter(std::ostream& out);
  ~TraceWriter();
  TraceWriter(const TraceWriter&) = delete;
  TraceWriter& operator=(const TraceWriter&) = delete;
  void write(const StepRecord& r);

 private:
  struct Worker;
  std::unique_ptr<Worker> worker_;
};

struct RunSummary {
  std::string scenario;
  double dt_s = 0.0;
  long steps = 0;
  long events = 0;
  double trigger_ratio = 0.0;
  double inter_event_min_s = 0.0, inter_event_median_s = 0.0, inter_event_max_s = 0.0;
  Vec3 rms_error_after_1s = Vec3::Zero();
  Vec3 max_error_after_1s = Vec3::Zero();
  Vec3 observer_rms_error_after_1s = Vec3::Zero();
  Vec3 rms_error_flyable_after_1s = Vec3::Zero();  ///< Against the governed (flyable) reference X1r.
  double final_window_s = 0.0;                     ///< The last part of the run the next figure covers.
  Vec3 max_error_final_window = Vec3::Zero();      ///< Largest |error| in the final window (convergence).
  bool observer_known = true;  ///< false when z2 was not observable (realtime host-in-the-loop): JSON null.
  Vec5 max_abs_actuator_rad = Vec5::Zero();
  // What a flight engineer needs to see of the actuators (the simulated ones, i.e. what really moved).
  Vec5 peak_applied_rad = Vec5::Zero();                     ///< Largest |deflection| reached.
  Vec5 travel_rad = Vec5::Zero();                           ///< The servo model's travel (0: ideal actuators).
  Vec5 time_at_travel = Vec5::Zero();                       ///< Fraction of steps at the travel limit.
  Vec5 time_slew_limited = Vec5::Zero();                    ///< Fraction of steps whose period was slew-limited.
  Eigen::Vector4d achieved_mean = Eigen::Vector4d::Ones();  ///< Mean allocated fraction, per axis.
  Eigen::Vector4d achieved_min = Eigen::Vector4d::Ones();   ///< Smallest allocated fraction, per axis.
  std::map<std::string, long> held_steps;                   ///< Non-ok controller statuses, by name.
  long coasting_steps = 0;  ///< Steps the firmware flew on its own prediction (no sample: node.coast_ms).
  nlohmann::json extra = nlohmann::json::object();          ///< Further members of summary.json, e.g. "can".
  std::string extra_text;                                   ///< Further lines for the table on stdout.
};

/// Accumulates StepRecords into a RunSummary in constant memory: O(1) per record (the inter-event gaps go
/// into an exact histogram of whole control steps, so min, median and max are exact for gaps below 16384
/// steps and min/max always).
class SummaryBuilder {
 public:
  SummaryBuilder(std::string scenario, double dt_s, double settle_s = 1.0);
  /// The final window (from t_s to the end) over which the convergence figure is taken.
  void set_final_window(double from_t_s, double length_s) {
    final_from_s_ = from_t_s;
    s_.final_window_s = length_s;
  }
  /// The simulated actuators' travel, reported with the peaks.
  void set_travel(const Vec5& travel_rad) { s_.travel_rad = travel_rad; }
  void add(const StepRecord& r);
  void count_status(const std::string& status);
  /// A step flown on the firmware's prediction (not a held step).
  void count_coasting() { ++s_.coasting_steps; }
  [[nodiscard]] RunSummary finish() const;

 private:
  RunSummary s_;
  double settle_s_;
  long settled_ = 0;
  Vec3 sq_err_ = Vec3::Zero(), sq_obs_ = Vec3::Zero();
  Vec5 travel_steps_ = Vec5::Zero(), slew_steps_ = Vec5::Zero();
  Eigen::Vector4d achieved_sum_ = Eigen::Vector4d::Zero();
  Vec3 sq_flyable_ = Vec3::Zero();
  double final_from_s_ = std::numeric_limits<double>::infinity();
  long last_event_step_ = -1;
  svfc::CountHistogram<16384> gaps_steps_;
};

/// summary.json as described in the README (every number round-trips: shortest exact decimal).
void write_summary_json(std::ostream& out, const RunSummary& s);
/// A table a person can read at a glance.
void print_summary_table(std::ostream& out, const RunSummary& s);

}  // namespace svsim
