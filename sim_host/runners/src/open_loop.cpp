// SPDX-License-Identifier: BSD-3-Clause
#include "svsim/runners/open_loop.hpp"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <ostream>
#include <sstream>

#include "svfc/app/config.hpp"
#include "svsim/output/csv.hpp"

namespace svsim {

std::vector<ScheduleRow> parse_schedule(std::istream& in, const std::string& name) {
  static const std::vector<std::string> kHeader{"t", "delta_c", "delta_f1", "delta_f2", "delta_f3", "delta_f4"};
  std::vector<ScheduleRow> rows;
  std::string line;
  long lineno = 0;
  bool header_seen = false;
  const auto err = [&](const std::string& why) {
    return ConfigError(name + ":" + std::to_string(lineno) + ": " + why);
  };
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    const std::vector<std::string> cells = split_csv_line(line);
    if (!header_seen) {
      if (cells != kHeader) throw err("expected the header t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4");
      header_seen = true;
      continue;
    }
    if (cells.size() != kHeader.size()) {
      throw err("expected 6 columns, got " + std::to_string(cells.size()));
    }
    double v[6];
    for (std::size_t i = 0; i < 6; ++i) {
      char* end = nullptr;
      v[i] = std::strtod(cells[i].c_str(), &end);
      if (cells[i].empty() || *end != '\0' || !std::isfinite(v[i])) {
        throw err("column " + kHeader[i] + ": '" + cells[i] + "' is not a finite number");
      }
    }
    if (rows.empty() && v[0] != 0.0) throw err("the first row must be at t = 0");
    if (!rows.empty() && !(v[0] > rows.back().t_s)) throw err("t must increase strictly");
    ScheduleRow r{v[0], Vec5::Zero()};
    for (Eigen::Index i = 0; i < 5; ++i) r.u_rad(i) = v[i + 1];
    rows.push_back(r);
  }
  if (!header_seen) throw ConfigError(name + ": empty schedule (no header)");
  if (rows.empty()) throw ConfigError(name + ": the schedule has a header but no rows");
  return rows;
}

std::vector<ScheduleRow> read_schedule(const std::string& path) {
  std::string text;
  if (const std::string why = svfc::config::read_text_file(path, text); !why.empty())
    throw ConfigError(path + ": the schedule file: " + why);
  std::istringstream in(text);
  return parse_schedule(in, path);
}

namespace {
void write_traj_row(std::ostream& out, double t, const State& x) {
  out << t;
  for (Eigen::Index i : {kX, kY, kZ, kPhi, kTheta, kPsi, kV, kW, kP, kQ, kR}) out << ',' << x(i);
  out << '\n';
}
}  // namespace

State run_open_loop(const SimConfig& cfg, const std::vector<ScheduleRow>& schedule, const OpenLoopOptions& opt,
                    std::ostream& out) {
  const Plant plant(cfg.plant);
  ActuatorBank actuators(cfg.actuators);
  State x = initial_state(cfg.plant, opt.initial_euler_rad);
  const double h = cfg.plant.substep_s;
  const auto steps = static_cast<long>(std::llround(opt.duration_s / h));
  out.precision(12);
  out << "t,x,y,z,phi,theta,psi,v,w,p,q,r\n";
  write_traj_row(out, 0.0, x);
  std::size_t row = 0;
  for (long k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * h;
    while (row + 1 < schedule.size() && schedule[row + 1].t_s <= t + 1e-12) ++row;
    actuators.command(schedule[row].u_rad);
    actuators.advance(h);
    plant.rk4_step(t, x, actuators.position_rad(), h);
    if ((k + 1) % opt.log_every == 0 || k + 1 == steps) write_traj_row(out, static_cast<double>(k + 1) * h, x);
  }
  return x;
}

}  // namespace svsim
