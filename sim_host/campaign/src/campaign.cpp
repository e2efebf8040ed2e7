// SPDX-License-Identifier: BSD-3-Clause
#include "svsim/campaign/campaign.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <system_error>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <numbers>
#include <set>
#include <sstream>
#include <thread>

namespace svsim {
namespace {

using svfc::config::format_number;

std::atomic<bool> g_interrupted{false};
void on_sigint(int) { g_interrupted = true; }

[[noreturn]] void bad(const std::string& what) { throw ConfigError(what); }

double number(const std::string& option, const std::string& text) {
  double x = 0.0;
  const std::string why = svfc::config::parse_number(text, svfc::config::any_finite(), x);
  if (!why.empty()) bad(option + ": " + why);
  return x;
}

std::uint64_t splitmix(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31U);
}
double uniform01(std::uint64_t& state) { return static_cast<double>(splitmix(state) >> 11U) * 0x1.0p-53; }

double draw(const Distribution& d, std::uint64_t& state) {
  switch (d.kind) {
    case DistKind::uniform:
      return d.a + (d.b - d.a) * uniform01(state);
    case DistKind::loguniform:
      return std::exp(std::log(d.a) + (std::log(d.b) - std::log(d.a)) * uniform01(state));
    case DistKind::normal: {
      // Box-Muller with explicit arithmetic (u1 in (0, 1]).
      const double u1 = 1.0 - uniform01(state), u2 = uniform01(state);
      return d.a + d.b * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
    }
  }
  return d.a;
}

bool is_init_key(const std::string& k) {
  return k == "init.dphi_rad" || k == "init.dtheta_rad" || k == "init.dpsi_rad";
}

/// A key the campaign may sweep: a configuration key or an initial-attitude offset.
void check_key(const std::string& option, const std::string& key) {
  if (is_init_key(key)) return;
  // KEY or one element of a list key, KEY[i] (svfc::config::Registry::apply).
  const std::string base = key.substr(0, key.find('['));
  bool known = false;
  for (const ConfigKey& k : list_keys()) known = known || k.key == base;
  if (!known)
    bad(option + ": unknown key '" + key + "' (svsim keys; or init.dphi_rad, init.dtheta_rad, init.dpsi_rad)");
  if (base != key) {
    try {
      (void)get_setting(SimConfig{}, key);
    } catch (const ConfigError&) {
      std::string why = option;
      why.append(": '").append(key).append("' is not an element of '").append(base);
      why.append("' (KEY[i], i from 0 below its length)");
      bad(why);
    }
  }
}

/// The CSV column of a key: dots to underscores, an element's index after one (controller.p[1]: controller_p_1).
std::string column_name(const std::string& key) {
  std::string c = key;
  std::replace(c.begin(), c.end(), '.', '_');
  std::replace(c.begin(), c.end(), '[', '_');
  c.erase(std::remove(c.begin(), c.end(), ']'), c.end());
  return c;
}

/// Quote a value for a POSIX shell.
std::string shell_quote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_.,/:=+") ==
                        std::string::npos) {
    return s;
  }
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// CSV field: numbers and names as they are; anything with a comma or quote is quoted.
std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

struct Row {
  long index;
  std::string text;  ///< The whole line, without the newline.
};

/// The rows of a campaign file whose header matches; a last line without newline (an interrupted write) is
/// dropped.
std::vector<Row> read_rows(const std::string& path, const std::string& header, bool must_exist) {
  std::vector<Row> rows;
  std::error_code ec;
  // Never opened when it is no regular file: a FIFO would block the campaign, a directory read as empty.
  if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec))
    bad("'" + path + "' is not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    if (must_exist) bad("cannot read '" + path + "'");
    return rows;
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) bad("read error in '" + path + "'");
  const std::string all = buffer.str();
  std::size_t pos = 0;
  bool first = true;
  while (pos < all.size()) {
    const std::size_t nl = all.find('\n', pos);
    if (nl == std::string::npos) break;  // a partial last line
    const std::string line = all.substr(pos, nl - pos);
    pos = nl + 1;
    if (first) {
      if (line != header) bad("'" + path + "' is not a file of this campaign (its header differs)");
      first = false;
      continue;
    }
    if (line.empty()) continue;
    rows.push_back({std::stol(line.substr(0, line.find(','))), line});
  }
  return rows;
}

class Progress {
 public:
  Progress(long total, bool enabled) : total_(total), enabled_(enabled), tty_(::isatty(2) != 0) {
    start_ = std::chrono::steady_clock::now();
  }
  void update(long done, long ok, long diverged, long invalid) {
    if (!enabled_) return;
    const double el = seconds();
    const double rate = el > 0 ? static_cast<double>(done) / el : 0.0;
    const double left = rate > 0 ? static_cast<double>(total_ - done) / rate : 0.0;
    if (tty_) {
      const int width = 30;
      const int fill = total_ > 0 ? static_cast<int>(width * done / total_) : width;
      std::fprintf(stderr, "\r[%s%s] %ld/%ld  %.1f runs/s  %s left  (%ld ok, %ld diverged, %ld invalid) ",
                   std::string(static_cast<std::size_t>(fill), '=').c_str(),
                   std::string(static_cast<std::size_t>(width - fill), ' ').c_str(), done, total_, rate,
                   clock(left).c_str(), ok, diverged, invalid);
      if (done == total_) std::fputc('\n', stderr);
    } else if (done == total_ || el - last_line_ >= 10.0 || done * 10 / std::max(1L, total_) != last_decile_) {
      std::fprintf(stderr, "campaign: %ld/%ld runs, %.1f runs/s, %s left (%ld ok, %ld diverged, %ld invalid)\n", done,
                   total_, rate, clock(left).c_str(), ok, diverged, invalid);
      last_line_ = el;
      last_decile_ = done * 10 / std::max(1L, total_);
    }
  }
  double seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

 private:
  static std::string clock(double s) {
    char b[32];
    const long t = static_cast<long>(s + 0.5);
    std::snprintf(b, sizeof b, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
    return b;
  }
  long total_;
  bool enabled_, tty_;
  std::chrono::steady_clock::time_point start_;
  double last_line_ = 0.0;
  long last_decile_ = -1;
};

std::string deg(double rad) { return format_number(rad * 180.0 / std::numbers::pi); }

}  // namespace

GridAxis parse_grid(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) bad("--grid '" + text + "': expected KEY=V1,V2,... or KEY=LO:HI:N");
  GridAxis g;
  g.key = text.substr(0, eq);
  check_key("--grid", g.key);
  const std::string v = text.substr(eq + 1);
  if (std::count(v.begin(), v.end(), ':') == 2) {
    const auto c1 = v.find(':'), c2 = v.rfind(':');
    const double lo = number("--grid " + g.key, v.substr(0, c1)),
                 hi = number("--grid " + g.key, v.substr(c1 + 1, c2 - c1 - 1));
    const double n = number("--grid " + g.key, v.substr(c2 + 1));
    if (!(n >= 1 && n <= 100000 && n == std::floor(n)))
      bad("--grid " + g.key + ": N must be a whole number in [1, 100000]");
    for (long i = 0; i < static_cast<long>(n); ++i) {
      g.values.push_back(format_number(n == 1 ? lo : lo + (hi - lo) * static_cast<double>(i) / (n - 1)));
    }
  } else {
    std::string rest = v;
    while (true) {
      const auto c = rest.find(',');
      const std::string item = svfc::config::Registry<int>::trim(rest.substr(0, c));
      if (item.empty()) bad("--grid " + g.key + ": empty value in '" + v + "'");
      g.values.push_back(item);
      if (c == std::string::npos) break;
      rest = rest.substr(c + 1);
    }
  }
  return g;
}

Distribution parse_distribution(const std::string& text) {
  Distribution d;
  d.text = text;
  const auto eq = text.find('=');
  const auto open = text.find('(', eq == std::string::npos ? 0 : eq);
  const auto comma = text.find(',', open == std::string::npos ? 0 : open);
  if (eq == std::string::npos || open == std::string::npos || comma == std::string::npos || text.back() != ')') {
    bad("--dist '" + text + "': expected KEY=uniform(LO,HI), KEY=normal(MEAN,SD) or KEY=loguniform(LO,HI)");
  }
  d.key = text.substr(0, eq);
  check_key("--dist", d.key);
  const std::string kind = text.substr(eq + 1, open - eq - 1);
  d.a = number("--dist " + d.key, text.substr(open + 1, comma - open - 1));
  d.b = number("--dist " + d.key, text.substr(comma + 1, text.size() - comma - 2));
  if (kind == "uniform") {
    d.kind = DistKind::uniform;
    if (!(d.a <= d.b)) bad("--dist " + d.key + ": uniform needs LO <= HI");
  } else if (kind == "loguniform") {
    d.kind = DistKind::loguniform;
    if (!(d.a > 0 && d.a <= d.b)) bad("--dist " + d.key + ": loguniform needs 0 < LO <= HI");
  } else if (kind == "normal") {
    d.kind = DistKind::normal;
    if (!(d.b >= 0)) bad("--dist " + d.key + ": normal needs SD >= 0");
  } else {
    bad("--dist " + d.key + ": unknown distribution '" + kind + "' (uniform, normal, loguniform)");
  }
  return d;
}

void parse_shard(const std::string& text, CampaignSpec& spec) {
  const auto slash = text.find('/');
  if (slash == std::string::npos) bad("--shard '" + text + "': expected K/N");
  const double k = number("--shard", text.substr(0, slash)), n = number("--shard", text.substr(slash + 1));
  if (!(n >= 1 && k >= 1 && k <= n && k == std::floor(k) && n == std::floor(n) && n <= 1e6)) {
    bad("--shard '" + text + "': expected whole numbers 1 <= K <= N");
  }
  spec.shard = static_cast<int>(k);
  spec.shards = static_cast<int>(n);
}

std::uint64_t run_seed(std::uint64_t seed, long index) {
  std::uint64_t s = seed ^ (0xD1B54A32D192ED03ULL * static_cast<std::uint64_t>(index + 1));
  return splitmix(s);
}

std::vector<RunPoint> enumerate_runs(const CampaignSpec& spec) {
  // One value per key per run: a key twice (grid or distribution) would write two columns, one of them wrong.
  std::vector<std::string> keys;
  for (const GridAxis& g : spec.grid) keys.push_back(g.key);
  if (spec.mc_runs > 0) {
    for (const Distribution& d : spec.distributions) keys.push_back(d.key);
  }
  // A list key and one of its elements (controller.p and controller.p[1]) overlap as well: which one won
  // would depend on the order.
  const auto base = [](const std::string& k) { return k.substr(0, k.find('[')); };
  for (std::size_t i = 0; i < keys.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (keys[i] == keys[j]) bad("--grid/--dist: key '" + keys[i] + "' is given twice");
      if (base(keys[i]) == base(keys[j]) && (keys[i] == base(keys[i]) || keys[j] == base(keys[j]))) {
        bad("--grid/--dist: key '" + keys[i] + "' overlaps '" + keys[j] + "'");
      }
    }
  }
  long grid_points = 1;
  for (const GridAxis& g : spec.grid) grid_points *= static_cast<long>(g.values.size());
  const long per_point = spec.mc_runs > 0 ? spec.mc_runs : 1;
  if (grid_points * per_point > 100000000L) bad("the campaign has more than 10^8 runs");
  std::vector<RunPoint> runs;
  runs.reserve(static_cast<std::size_t>(grid_points * per_point));
  for (long gp = 0; gp < grid_points; ++gp) {
    for (long m = 0; m < per_point; ++m) {
      RunPoint r;
      r.index = gp * per_point + m;
      r.seed = run_seed(spec.seed, r.index);
      // Mixed-radix digits of gp, the last grid key varying fastest.
      r.settings.resize(spec.grid.size());
      long rest = gp;
      for (std::size_t k = spec.grid.size(); k-- > 0;) {
        const long n = static_cast<long>(spec.grid[k].values.size());
        r.settings[k].first = spec.grid[k].key;
        r.settings[k].second = spec.grid[k].values[static_cast<std::size_t>(rest % n)];
        rest /= n;
      }
      if (spec.mc_runs > 0) {
        std::uint64_t state = r.seed;
        for (const Distribution& d : spec.distributions) r.settings.emplace_back(d.key, format_number(draw(d, state)));
      }
      runs.push_back(std::move(r));
    }
  }
  return runs;
}

std::string campaign_header(const CampaignSpec& spec) {
  std::string h = "index,seed,status,t_diverged_s";
  for (const GridAxis& g : spec.grid) h.append(",").append(column_name(g.key));
  if (spec.mc_runs > 0) {
    for (const Distribution& d : spec.distributions) h.append(",").append(column_name(d.key));
  }
  h +=
      ",converged,trigger_ratio,rms_phi_deg,rms_theta_deg,rms_psi_deg,max_phi_deg,max_theta_deg,max_psi_deg,"
      "final_max_phi_deg,final_max_theta_deg,final_max_psi_deg,rms_flyable_psi_deg,peak_over_travel_max,"
      "time_at_travel_max,time_slew_limited_max,achieved_min,actuator_frames,keepalive_frames,periodic_actuator_frames,"
      "actuator_frames_percent,message,rerun";
  return h;
}

namespace {

/// Every key whose value differs from the defaults, as --set arguments (the row's full configuration).
std::string rerun_command(const CampaignBase& base, const SimConfig& cfg, const Vec3& initial) {
  std::ostringstream os;
  // A built-in scenario by its name (the row holds on another checkout), any other by its file.
  std::string scenario = base.scenario.path;
  try {
    if (find_scenario(base.scenario.name).path == base.scenario.path) scenario = base.scenario.name;
  } catch (const ConfigError&) {
  }
  os << "svsim run --scenario " << shell_quote(scenario) << " --duration " << format_number(base.options.duration_s)
     << " --initial-attitude " << format_number(initial.x()) << ',' << format_number(initial.y()) << ','
     << format_number(initial.z());
  if (base.options.scalar == Scalar::single) os << " --scalar float";
  if (base.options.codec) os << " --codec";
  for (const ConfigKey& k : list_keys()) {
    const std::string v = get_setting(cfg, k.key);
    if (v != k.default_value && k.key != "model.inertia") os << " --set " << shell_quote(k.key + "=" + v);
  }
  os << " --out-dir OUT";
  return os.str();
}

/// Run p's configuration and scenario: its settings on top of the base, finalized. Throws ConfigError.
void prepare(const CampaignBase& base, const RunPoint& p, SimConfig& cfg, Scenario& sc) {
  cfg = base.config;
  sc = base.scenario;
  for (const auto& [k, v] : p.settings) {
    if (is_init_key(k)) {
      const int axis = k == "init.dphi_rad" ? 0 : k == "init.dtheta_rad" ? 1 : 2;
      sc.initial_euler_rad(axis) += number(k, v);
    } else {
      apply_setting(cfg, k, v);
    }
  }
  if (cfg.sensor.noisy()) apply_setting(cfg, "sensor.seed", std::to_string(p.seed));
  finalize(cfg);
}

/// The rerun column run p gets: its whole configuration as a command ("" when it is invalid).
std::string rerun_of(const CampaignBase& base, const RunPoint& p) {
  SimConfig cfg;
  Scenario sc;
  try {
    prepare(base, p, cfg, sc);
  } catch (const ConfigError&) {
    return {};
  }
  return rerun_command(base, cfg, sc.initial_euler_rad);
}

/// --resume: each row kept must be the run this campaign would make at its index, with the same seed and
/// the same whole configuration (its rerun column), or the file belongs to another campaign specification.
void check_resumed_row(const Row& r, const std::vector<RunPoint>& all, const CampaignBase& base,
                       const std::string& path) {
  const std::string at = "--resume: row " + std::to_string(r.index) + " of '" + path + "' ";
  if (r.index < 0 || static_cast<std::size_t>(r.index) >= all.size()) bad(at + "is not a run of this campaign");
  const RunPoint& p = all[static_cast<std::size_t>(r.index)];
  const std::string prefix = std::to_string(p.index) + "," + std::to_string(p.seed) + ",";
  if (r.text.rfind(prefix, 0) != 0) bad(at + "has another seed (another --seed or campaign)");
  const std::string tail = "," + csv_field(rerun_of(base, p));
  if (r.text.size() < tail.size() || r.text.compare(r.text.size() - tail.size(), tail.size(), tail) != 0) {
    bad(at + "was run with another configuration than this campaign's run " + std::to_string(p.index) +
        " (scenario, duration, profile, keys or grid values differ; its rerun column holds the old one)");
  }
}

std::string run_one(const CampaignSpec& spec, const CampaignBase& base, const RunPoint& p, std::string& status) {
  SimConfig cfg;
  Scenario sc;
  std::ostringstream row;
  std::string message, rerun;
  RunSummary s;
  double t_div = std::nan("");
  status = "ok";
  try {
    prepare(base, p, cfg, sc);
    rerun = rerun_command(base, cfg, sc.initial_euler_rad);
    s = run_closed_loop(cfg, sc, base.options);
  } catch (const DivergenceError& e) {
    status = "diverged";
    t_div = e.t_s;
    message = e.what();
    message = message.substr(0, message.find('\n'));
  } catch (const ConfigError& e) {
    status = "invalid";
    message = e.what();
  }
  const bool ok = status == "ok";
  const auto num = [&](double x) { return ok ? format_number(x) : std::string(); };
  row << p.index << ',' << p.seed << ',' << status << ',' << (std::isnan(t_div) ? "" : format_number(t_div));
  for (const auto& kv : p.settings) row << ',' << csv_field(kv.second);
  const bool converged = ok && s.max_error_final_window(0) * 180.0 / std::numbers::pi < spec.converged_deg &&
                         s.max_error_final_window(1) * 180.0 / std::numbers::pi < spec.converged_deg;
  row << ',' << (converged ? 1 : 0) << ',' << num(s.trigger_ratio);
  for (int i = 0; i < 3; ++i) row << ',' << (ok ? deg(s.rms_error_after_1s(i)) : "");
  for (int i = 0; i < 3; ++i) row << ',' << (ok ? deg(s.max_error_after_1s(i)) : "");
  for (int i = 0; i < 3; ++i) row << ',' << (ok ? deg(s.max_error_final_window(i)) : "");
  row << ',' << (ok ? deg(s.rms_error_flyable_after_1s(2)) : "");
  double peak = 0.0;
  for (int i = 0; i < 5; ++i) {
    if (s.travel_rad(i) > 0) peak = std::max(peak, s.peak_applied_rad(i) / s.travel_rad(i));
  }
  row << ',' << num(peak) << ',' << num(s.time_at_travel.maxCoeff()) << ',' << num(s.time_slew_limited.maxCoeff())
      << ',' << num(s.achieved_min.minCoeff());
  // Bus traffic (codec runs only: the in-process run has no bus): triggered and keepalive actuator frames,
  // the periodic baseline's, and the first two against the last in percent.
  const auto can = s.extra.find("can");
  if (ok && can != s.extra.end()) {
    row << ',' << (*can)["actuator_frames"].get<std::uint64_t>() << ','
        << (*can)["keepalive_frames"].get<std::uint64_t>() << ','
        << (*can)["periodic_baseline"]["actuator_frames"].get<std::uint64_t>() << ','
        << format_number((*can)["actuator_frames_percent_of_periodic"].get<double>());
  } else {
    row << ",,,,";
  }
  row << ',' << csv_field(message) << ',' << csv_field(rerun);
  return row.str();
}

}  // namespace

CampaignResult run_campaign(const CampaignSpec& spec, const CampaignBase& base) {
  const std::string header = campaign_header(spec);
  std::vector<RunPoint> all = enumerate_runs(spec);
  CampaignResult res;
  std::vector<const RunPoint*> todo;
  std::set<long> done;
  if (spec.resume) {
    for (const Row& r : read_rows(spec.out_path, header, false)) {
      check_resumed_row(r, all, base, spec.out_path);
      done.insert(r.index);
    }
  } else if (std::filesystem::exists(spec.out_path)) {
    bad("'" + spec.out_path + "' exists: give --resume to continue that campaign, or another --out");
  }
  for (const RunPoint& p : all) {
    if (p.index % spec.shards != spec.shard - 1) continue;
    ++res.total;
    if (done.count(p.index) != 0) {
      ++res.skipped;
      continue;
    }
    todo.push_back(&p);
  }
  {
    // A fresh file gets the header; a resumed one loses a partial last line.
    std::vector<Row> keep = spec.resume ? read_rows(spec.out_path, header, false) : std::vector<Row>{};
    std::ofstream out(spec.out_path, std::ios::trunc);
    if (!out) bad("cannot write '" + spec.out_path + "'");
    out << header << '\n';
    for (const Row& r : keep) out << r.text << '\n';
  }
  std::FILE* out = std::fopen(spec.out_path.c_str(), "a");
  if (out == nullptr) bad("cannot append to '" + spec.out_path + "'");
  g_interrupted = false;
  const auto old_int = std::signal(SIGINT, on_sigint);
  const auto old_term = std::signal(SIGTERM, on_sigint);
  std::mutex mutex;
  std::atomic<std::size_t> next{0};
  long finished = res.skipped, ok = 0, diverged = 0, invalid = 0, converged = 0;
  Progress progress(res.total, spec.progress);
  progress.update(finished, ok, diverged, invalid);
  const int jobs = spec.jobs > 0 ? spec.jobs : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  std::vector<std::thread> workers;
  for (int w = 0; w < jobs; ++w) {
    // A thread the system cannot create (its limits): the campaign goes on with the workers it has, and
    // refuses to start only when it has none.
    try {
      workers.emplace_back([&] {
        for (;;) {
          if (g_interrupted) return;
          const std::size_t i = next++;
          if (i >= todo.size()) return;
          std::string status;
          const std::string line = run_one(spec, base, *todo[i], status);
          if (g_interrupted) return;  // an interrupted run is not written: --resume runs it again
          const std::lock_guard<std::mutex> lock(mutex);
          std::fputs(line.c_str(), out);
          std::fputc('\n', out);
          std::fflush(out);
          ++finished;
          ++res.run;
          if (status == "ok") ++ok;
          if (status == "diverged") ++diverged;
          if (status == "invalid") ++invalid;
          progress.update(finished, ok, diverged, invalid);
        }
      });
    } catch (const std::system_error& e) {
      if (workers.empty()) {
        std::fclose(out);
        std::signal(SIGINT, old_int);
        std::signal(SIGTERM, old_term);
        throw std::runtime_error(std::string("cannot start a worker thread: ") + e.what());
      }
      std::fprintf(stderr, "svsim: %zu of %d worker threads started (%s); the campaign runs on them\n", workers.size(),
                   jobs, e.what());
      break;
    }
  }
  for (std::thread& t : workers) t.join();
  std::fclose(out);
  std::signal(SIGINT, old_int);
  std::signal(SIGTERM, old_term);
  res.interrupted = g_interrupted;
  res.wall_s = progress.seconds();
  res.ok = ok;
  res.diverged = diverged;
  res.invalid = invalid;
  if (!res.interrupted) {
    // Complete: sort by index (the same file whatever the order the workers finished in).
    std::vector<Row> rows = read_rows(spec.out_path, header, true);
    std::sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) { return a.index < b.index; });
    const std::string tmp = spec.out_path + ".sorting";
    {
      std::ofstream o(tmp, std::ios::trunc);
      o << header << '\n';
      for (const Row& r : rows) o << r.text << '\n';
    }
    std::filesystem::rename(tmp, spec.out_path);
    for (const Row& r : rows) {
      // converged is the first column after the swept values; count it from the row's text.
      std::stringstream ss(r.text);
      std::string cell;
      std::vector<std::string> cells;
      while (std::getline(ss, cell, ',')) cells.push_back(cell);
      const std::size_t at = 4 + spec.grid.size() + (spec.mc_runs > 0 ? spec.distributions.size() : 0);
      if (cells.size() > at && cells[at] == "1") ++converged;
    }
    res.converged = converged;
  }
  return res;
}

void merge_campaigns(const std::vector<std::string>& inputs, const std::string& out_path) {
  if (inputs.empty()) bad("merge: no input files");
  std::string header;
  {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(inputs[0], ec)) bad("merge: '" + inputs[0] + "' is not a regular file");
    std::ifstream in(inputs[0]);
    if (!in || !std::getline(in, header)) bad("merge: cannot read '" + inputs[0] + "'");
  }
  std::vector<Row> rows;
  for (const std::string& p : inputs) {
    std::vector<Row> r = read_rows(p, header, true);
    rows.insert(rows.end(), r.begin(), r.end());
  }
  std::sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) { return a.index < b.index; });
  for (std::size_t i = 1; i < rows.size(); ++i) {
    if (rows[i].index == rows[i - 1].index) bad("merge: run " + std::to_string(rows[i].index) + " appears twice");
  }
  // Runs are numbered from 0 without holes: a hole is a shard not given, or one that has not finished.
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (rows[i].index != static_cast<long>(i)) {
      bad("merge: run " + std::to_string(i) + " is missing (a shard not given, or not finished)");
    }
  }
  std::ofstream out(out_path, std::ios::trunc);
  if (!out) bad("merge: cannot write '" + out_path + "'");
  out << header << '\n';
  for (const Row& r : rows) out << r.text << '\n';
}

}  // namespace svsim
