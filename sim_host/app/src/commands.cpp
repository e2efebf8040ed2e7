// SPDX-License-Identifier: BSD-3-Clause
#include "svsim/app/commands.hpp"

#include <CLI/CLI.hpp>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>

#include "svfc/app/cli_options.hpp"
#include "svfc/build_info.hpp"
#include "svfc/app/lockstep.hpp"
#include "svsim/campaign/campaign.hpp"
#include "svsim/config/sim_config.hpp"
#include "svsim/runners/closed_loop.hpp"
#include "svsim/runners/hil.hpp"
#include "svsim/runners/open_loop.hpp"

namespace svsim {
namespace {

using svfc::config::number_in;
using svfc::config::whole_in;
constexpr std::uint64_t kAnySeed = std::numeric_limits<std::uint64_t>::max();
/// Worker threads a campaign may ask for (0: one per core).
constexpr std::uint64_t kMaxJobs = 1024;
/// CAN bit rates: nominal up to ISO 11898's 1 Mbit/s, an FD data phase up to 20 Mbit/s, from 1 kbit/s.
const svfc::config::Range kNominalBitrate{1e3, 1e6, true, true};
const svfc::config::Range kDataBitrate{1e3, 2e7, true, true};
const svfc::config::Range kPositive{0.0, std::numeric_limits<double>::infinity(), false};

/// --out-dir made (or found) as a directory before any output, or a ConfigError (exit 2) that says why.
void make_out_dir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw ConfigError("--out-dir: cannot create '" + dir + "': " + ec.message());
  if (!std::filesystem::is_directory(dir, ec)) throw ConfigError("--out-dir: '" + dir + "' is not a directory");
  const std::string probe = dir + "/.svsim-write-test";
  if (!std::ofstream(probe)) throw ConfigError("--out-dir: '" + dir + "' is not writable");
  std::filesystem::remove(probe, ec);
}

/// Text of a double that reads back to the same bits.
std::string text_of(double x) { return svfc::config::format_number(x); }

/// Options every simulating subcommand shares: config file, --set, and the model switches as flags.
struct ModelOptions {
  std::string config_file;
  std::string profile;
  std::vector<std::string> sets;
  std::string inertia, immersion_sign, dynamics, disturbance, disturbance_units, actuator;
  std::optional<double> plant_dt;
};

void add_model_options(CLI::App& app, ModelOptions& m) {
  app.add_option("--profile", m.profile,
                 "Controller profile: paper (default), flyable, or a .toml file (svsim profiles)");
  app.add_option("--config", m.config_file, "TOML file of configuration keys (see `svsim keys`)")
      ->check(CLI::ExistingFile);
  app.add_option("--set", m.sets, "Override one key, KEY=VALUE (repeatable; applied after --config)");
  app.add_option("--inertia", m.inertia, "Inertia set: swapped (default) | as-printed");
  app.add_option("--immersion-sign", m.immersion_sign, "Immersion angle alpha_nt + (plus|minus|zero) Rc_dot/V");
  app.add_option("--dynamics", m.dynamics, "full (default) | attitude-only");
  app.add_option("--disturbance", m.disturbance, "Mf profile: none | reading-a | reading-b");
  app.add_option("--disturbance-units", m.disturbance_units, "acceleration (default) | torque");
  app.add_option("--actuator", m.actuator, "Actuator model: ideal (default) | servo");
  app.add_option("--plant-dt", m.plant_dt, "RK4 sub-step in s (default 1e-4)")->check(number_in(kPositive));
}

using Settings = std::vector<std::pair<std::string, std::string>>;

/// Build the configuration: defaults, then the scenario's keys, the profile, the file, the named flags and
/// --set, then the cross-checks.
SimConfig build_config(const ModelOptions& m, const Scenario* sc, const Settings& flags) {
  SimConfig cfg{};
  if (sc != nullptr) apply_scenario(cfg, *sc);
  if (!m.profile.empty()) apply_profile(cfg, m.profile);
  if (!m.config_file.empty()) apply_file(cfg, m.config_file);
  const std::pair<const char*, const std::string*> named[] = {{"model.inertia", &m.inertia},
                                                              {"model.immersion_sign", &m.immersion_sign},
                                                              {"model.dynamics", &m.dynamics},
                                                              {"disturbance.profile", &m.disturbance},
                                                              {"disturbance.units", &m.disturbance_units},
                                                              {"actuator.model", &m.actuator}};
  for (const auto& [key, value] : named) {
    if (!value->empty()) apply_setting(cfg, key, *value);
  }
  if (m.plant_dt) apply_setting(cfg, "plant.dt_s", text_of(*m.plant_dt));
  for (const auto& [key, value] : flags) apply_setting(cfg, key, value);
  for (const std::string& s : m.sets) apply_assignment(cfg, s);
  finalize(cfg);
  return cfg;
}

Vec3 parse_triple(const std::string& text, const char* what) {
  std::stringstream ss(text);
  Vec3 v;
  char c1 = 0, c2 = 0;
  if (!(ss >> v.x() >> c1 >> v.y() >> c2 >> v.z()) || c1 != ',' || c2 != ',' || !(ss >> std::ws).eof() ||
      !v.allFinite()) {
    throw ConfigError(std::string(what) + ": expected three comma-separated numbers (rad), got '" + text + "'");
  }
  return v;
}

/// Options of `run` (and of the host-in-the-loop runner, which shares them).
struct RunCommand {
  std::string scenario = "paper-4.1";
  bool no_trigger = false;
  std::string trigger;
  std::optional<double> dt_s;
  std::optional<double> duration_s;
  std::string scalar = "double";
  std::string out_dir;
  bool quiet = false;
  bool codec = false;
  bool candump = false;  ///< run: DIR/candump.log of the in-process bus (with --codec).
  bool can_fd = false;
  std::optional<double> data_bitrate_bit_s;
  std::string initial_attitude;
  std::string auth_key, auth_epoch_dir;
  std::string trace = "csv";
};

void add_run_options(CLI::App& app, RunCommand& rc) {
  app.add_option("--scenario", rc.scenario, "Scenario name (svsim scenarios) or a .toml file")->capture_default_str();
  app.add_flag("--no-trigger", rc.no_trigger, "Disable the event trigger (send every step: the periodic baseline)");
  app.add_option("--trigger", rc.trigger, "Event test: comp (default) | norm | indep");
  app.add_option("--dt", rc.dt_s, "Control period in s (default 0.001)")
      ->check(number_in(svfc::config::control_period_range()));
  app.add_option("--duration", rc.duration_s, "Simulated time in s (default: the scenario's, 10 s)")
      ->check(number_in(kPositive));
  app.add_option("--scalar", rc.scalar, "Controller arithmetic: double (host) | float (board)")->capture_default_str();
  app.add_option("--out-dir", rc.out_dir, "Write trace.csv and summary.json here")->required();
  app.add_option("--trace", rc.trace, "csv (default): DIR/trace.csv, one row per step | none: the summary only")
      ->check(CLI::IsMember({"csv", "none"}))
      ->capture_default_str();
  app.add_flag("--quiet", rc.quiet, "Do not print the summary table");
  app.add_option("--initial-attitude", rc.initial_attitude, "PHI,THETA,PSI in rad, instead of the scenario's X1(0)");
  app.add_flag("--can-fd", rc.can_fd,
               "A CAN FD bus: the sensor sample as one SENS_SAMPLE_FD frame (run: with --codec)");
  app.add_option("--data-bitrate", rc.data_bitrate_bit_s, "CAN FD data-phase bit rate for the bus load, bit/s (5e6)")
      ->check(number_in(kDataBitrate));
  app.add_option("--auth-key", rc.auth_key,
                 "Authenticated frames (AES-128-CMAC, hal/can/secured.hpp; run: with --codec): the pre-shared key "
                 "file (mode 0600; scripts/auth-provision.sh DIR makes one)");
  app.add_option("--auth-epoch-dir", rc.auth_epoch_dir,
                 "With --auth-key: the folder of the boot-epoch files svsim.epoch and svfc.epoch (advanced each run)");
}

/// --can-fd and --data-bitrate: refused where they mean nothing (before any output exists).
void check_bus_options(const RunCommand& rc, bool bus) {
  if (rc.can_fd && !bus) throw ConfigError("--can-fd: only a run over a bus has one (add --codec)");
  if (rc.candump && !bus) throw ConfigError("--candump: only a run over a bus has frames (add --codec)");
  if (rc.data_bitrate_bit_s && !rc.can_fd)
    throw ConfigError("--data-bitrate: only a CAN FD bus has a data phase (add --can-fd)");
  if (!rc.auth_key.empty() && !bus) throw ConfigError("--auth-key: only a run over a bus has frames (add --codec)");
  if (rc.auth_key.empty() != rc.auth_epoch_dir.empty()) {
    throw ConfigError(rc.auth_key.empty() ? "--auth-epoch-dir: give --auth-key as well"
                                          : "--auth-key: give --auth-epoch-dir as well (the boot-epoch files)");
  }
}

/// The named scenario, with the initial attitude overridden when asked.
Scenario scenario_of(const RunCommand& rc) {
  Scenario sc = find_scenario(rc.scenario);
  if (!rc.initial_attitude.empty()) sc.initial_euler_rad = parse_triple(rc.initial_attitude, "--initial-attitude");
  return sc;
}

/// Write the run's outputs; shared by run and hil. `trace_path` is empty under --trace none.
/// The command line svsim was started with (provenance of every summary.json).
std::vector<std::string> g_command_line;

/// Where a run's results came from: the program, its version and commit, the command line, the scenario,
/// profile and actuator model, and every configuration key's value in force (svsim keys).
nlohmann::json provenance(const RunCommand& rc, const ModelOptions& m, const SimConfig& cfg) {
  nlohmann::ordered_json keys = nlohmann::ordered_json::object();
  for (const ConfigKey& k : list_keys()) keys[k.key] = get_setting(cfg, k.key);
  nlohmann::ordered_json p;
  p["program"] = "svsim";
  p["version"] = svfc::build_info::kVersion;
  p["commit"] = svfc::build_info::kCommit;
  p["command_line"] = g_command_line;
  p["scenario"] = rc.scenario;
  p["profile"] = m.profile.empty() ? "paper" : m.profile;
  p["actuator"] = m.actuator.empty() ? "ideal" : m.actuator;
  p["configuration"] = keys;
  return nlohmann::json(p);
}

/// A run that diverged still leaves DIR/summary.json: how it ended, when, the state, and its provenance.
void write_diverged_summary(const RunCommand& rc, const DivergenceError& e, const nlohmann::json& prov) {
  nlohmann::ordered_json js;
  js["scenario"] = rc.scenario;
  js["outcome"] = "diverged";
  js["t_diverged_s"] = e.t_s;
  js["message"] = e.what();
  js["provenance"] = prov;
  std::ofstream out(rc.out_dir + "/summary.json");
  out << js.dump(2) << '\n';
}

void write_outputs(const RunCommand& rc, const RunSummary& s, const std::string& trace_path) {
  const std::string summary_path = rc.out_dir + "/summary.json";
  std::ofstream js(summary_path);
  write_summary_json(js, s);
  if (!js) throw std::runtime_error("cannot write " + summary_path);
  if (!rc.quiet) print_summary_table(std::cout, s);
  if (trace_path.empty()) std::cout << "wrote " << summary_path << '\n';
  else std::cout << "wrote " << trace_path << " and " << summary_path << '\n';
}

/// The run's trace: DIR/trace.csv written by a TraceWriter, or nothing under --trace none (sweeps and timing
/// runs: the summary is the same, the formatting and the writer's thread are not paid for).
class TraceOutput {
 public:
  explicit TraceOutput(const RunCommand& rc) {
    if (rc.trace == "none") return;
    path_ = rc.out_dir + "/trace.csv";
    file_.open(path_);
    if (!file_) throw std::runtime_error("cannot write " + path_);
    writer_.emplace(file_);
  }
  /// The sink for the runner: empty (no call per step) under --trace none.
  StepSink sink() {
    if (!writer_) return {};
    return [w = &*writer_](const StepRecord& r) { w->write(r); };
  }
  /// DIR/trace.csv, or empty under --trace none. The rows still queued are written when this object goes.
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::ofstream file_;
  std::optional<TraceWriter> writer_;
};

Settings run_flags(const RunCommand& rc) {
  Settings s;
  if (rc.no_trigger) s.emplace_back("trigger.enabled", "off");
  if (!rc.trigger.empty()) s.emplace_back("trigger.test", rc.trigger);
  if (rc.dt_s) s.emplace_back("controller.dt_s", text_of(*rc.dt_s));
  return s;
}

/// The run's length: the scenario's or --duration, a whole number (>= 1, <= 10^9) of control periods.
double run_length(const RunCommand& rc, const Scenario& sc, const SimConfig& cfg) {
  const double duration = rc.duration_s ? *rc.duration_s : sc.duration_s;
  const double dt = cfg.firmware.controller.dt_s;
  const double steps = duration / dt;
  if (!(steps >= 1.0 - 1e-9)) {
    throw ConfigError("--duration (" + text_of(duration) +
                      " s) is shorter than one control period (controller.dt_s = " + text_of(dt) + " s)");
  }
  if (steps > 1e9) throw ConfigError("--duration: more than 10^9 control periods");
  if (std::abs(steps - std::round(steps)) > 1e-9 * steps) {
    throw ConfigError("--duration (" + text_of(duration) +
                      " s) must be a whole number of control periods (controller.dt_s = " + text_of(dt) + " s)");
  }
  return duration;
}

int cmd_run(const RunCommand& rc, const ModelOptions& m) {
  const Scenario sc = scenario_of(rc);
  const SimConfig cfg = build_config(m, &sc, run_flags(rc));
  check_bus_options(rc, rc.codec);
  if (rc.codec) check_bus_carries(cfg, !rc.auth_key.empty());  // before the output directory: nothing created
  ClosedLoopOptions opt;
  opt.duration_s = run_length(rc, sc, cfg);
  opt.codec = rc.codec;
  opt.can_fd = rc.can_fd;
  if (rc.data_bitrate_bit_s) opt.data_bitrate_bit_s = *rc.data_bitrate_bit_s;
  if (rc.scalar == "float") opt.scalar = Scalar::single;
  else if (rc.scalar != "double") throw ConfigError("--scalar: expected double or float, got '" + rc.scalar + "'");
  if (!rc.auth_key.empty()) opt.auth = load_auth(rc.auth_key, rc.auth_epoch_dir, true);
  make_out_dir(rc.out_dir);
  if (rc.candump) opt.candump_path = rc.out_dir + "/candump.log";
  const nlohmann::json prov = provenance(rc, m, cfg);
  TraceOutput trace(rc);
  RunSummary s;
  try {
    s = run_closed_loop(cfg, sc, opt, trace.sink());
  } catch (const DivergenceError& e) {
    write_diverged_summary(rc, e, prov);
    throw;
  }
  s.extra["outcome"] = "completed";
  s.extra["provenance"] = prov;
  write_outputs(rc, s, trace.path());
  if (rc.candump) std::cout << "wrote " << opt.candump_path << '\n';
  return kExitOk;
}

struct HilCommand {
  HilOptions opt;
  std::string timing = "lockstep";
  std::optional<double> actuator_timeout_ms;
  std::optional<double> keepalive_ms, status_ms;
  std::vector<std::string> faults;
  std::string firmware_emulator;
  std::string target = "host";
  bool no_candump = false;
};

void add_hil_options(CLI::App& app, HilCommand& h) {
  app.add_option("--can", h.opt.ifname, "CAN interface")->capture_default_str();
  app.add_option("--timing", h.timing, "lockstep (deterministic, as fast as possible) | realtime (wall clock)")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  app.add_option("--firmware", h.opt.firmware_path, "svfc binary (default: the one built next to svsim)");
  app.add_option("--target", h.target,
                 "host: svfc as a process (the default) | m7: the Cortex-M7 image --firmware (svfc_m7_pil.elf) under "
                 "qemu-system-arm -M mps2-an500, its CAN path SLCAN through Linux's slcan driver (lockstep, float; "
                 "docs/pil.md)")
      ->check(CLI::IsMember({"host", "m7"}))
      ->capture_default_str();
  app.add_option("--firmware-emulator", h.firmware_emulator,
                 "Run the --firmware binary under this emulator, a command line split at spaces (e.g. "
                 "'qemu-aarch64-static -L /usr/aarch64-linux-gnu' for the aarch64 svfc); svfc then gets "
                 "--can-rx-options optional");
  app.add_option("--bitrate", h.opt.bitrate_bit_s, "Nominal bitrate for the bus load, bit/s")
      ->check(number_in(kNominalBitrate))
      ->capture_default_str();
  app.add_option("--keepalive-ms", h.keepalive_ms, "Firmware: longest actuator silence (= --set node.keepalive_ms=)")
      ->check(number_in(kPositive));
  app.add_option("--status-ms", h.status_ms, "Firmware: status frame period (= --set node.status_ms=)")
      ->check(number_in(kPositive));
  app.add_option("--actuator-timeout-ms", h.actuator_timeout_ms,
                 "Actuator nodes go neutral after this silence (default: three keepalive periods, 150 ms at 50)")
      ->check(number_in(kPositive));
  app.add_option("--inject-every", h.opt.inject_every_steps,
                 "Put one malformed frame on the bus every N steps (0: none)")
      ->check(whole_in(1000000000));
  app.add_option("--fault", h.faults,
                 "Inject a fault, KIND:key=value,... (repeatable): loss, burst, delay, dup, reorder, corrupt, babble, "
                 "silence, death, link, stuck (README)");
  app.add_option("--fault-seed", h.opt.fault_seed, "Seed of the fault injector")
      ->check(whole_in(kAnySeed))
      ->capture_default_str();
  app.add_flag("--no-candump", h.no_candump, "Do not write DIR/candump.log");
  app.add_flag("--rt-priority", h.opt.rt_priority,
               "Realtime: svfc at SCHED_FIFO 50, svsim at nice -20 (below svfc, outside the RT budget), mlockall, when "
               "permitted");
  app.add_flag("--spin", h.opt.spin,
               "Lockstep: both processes poll the side channel for up to 2 ms before blocking (no sleep, no wake-up: "
               "faster when each has a CPU of its own)");
  app.add_option("--peer-timeout", h.opt.peer_timeout_s, "Seconds before a silent peer is declared dead (exit 5)")
      ->check(number_in(svfc::config::peer_timeout_range()))
      ->capture_default_str();
  app.add_option("--grace", h.opt.grace_s, "Lockstep: seconds a frame the peer named may take to arrive")
      ->check(number_in(svfc::config::grace_range()))
      ->capture_default_str();
}

/// The program `name` would run as: itself when it names a path, else the first executable of that name on
/// PATH; "" when there is none.
bool is_executable_file(const std::string& path) {
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec) && ::access(path.c_str(), X_OK) == 0;
}

std::string find_program(const std::string& name) {
  if (name.find('/') != std::string::npos) return is_executable_file(name) ? name : std::string();
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path != nullptr ? path : "/usr/bin:/bin");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    const std::string c = (dir.empty() ? std::string(".") : dir) + "/" + name;
    if (is_executable_file(c)) return c;
  }
  return {};
}

/// The M7 image's closing line on its console ("svfc-m7: steps N, stack high-water B bytes; ..."), whole and
/// the stack figure alone.
nlohmann::json board_report(const std::string& console_path) {
  std::ifstream in(console_path);
  std::string line, last;
  while (std::getline(in, line)) {
    if (line.rfind("svfc-m7: steps ", 0) == 0) last = line;
  }
  nlohmann::json j{{"console", console_path}, {"report", last}};
  const std::size_t at = last.find("stack high-water ");
  if (at != std::string::npos) j["stack_high_water_bytes"] = std::stol(last.substr(at + 17));
  return j;
}

/// --target m7: what the board needs, and a configuration the image carries (before any output exists).
void check_board(HilCommand& h, const RunCommand& rc, const SimConfig& cfg) {
  h.opt.board_m7 = true;
  if (h.opt.firmware_path.empty()) {
    throw ConfigError(
        "--target m7: name the image with --firmware (build/cortex-m7/firmware/board/mps2_an500/"
        "svfc_m7_pil.elf)");
  }
  if (!h.firmware_emulator.empty())
    throw ConfigError("--firmware-emulator: not with --target m7 (qemu-system-arm runs it)");
  h.opt.board_qemu = find_program("qemu-system-arm");
  if (h.opt.board_qemu.empty()) {
    throw ConfigError(
        "--target m7: qemu-system-arm is not on PATH (Debian's qemu-system-arm; bash scripts/setup.sh all)");
  }
  if (h.timing != "lockstep") throw ConfigError("--timing: the M7 image flies in lockstep only (--target m7)");
  if (rc.scalar != "float")
    throw ConfigError("--scalar: the M7 image computes in float: add --scalar float (--target m7)");
  if (rc.can_fd) throw ConfigError("--can-fd: SLCAN carries classic frames only (--target m7)");
  if (!rc.auth_key.empty())
    throw ConfigError("--auth-key: the M7 processor-in-the-loop image speaks plain frames (--target m7)");
  if (h.opt.spin) throw ConfigError("--spin: not with --target m7 (the board paces its own UART)");
  // The image carries the firmware's default configuration (the paper's controller, node and reference):
  // a run whose firmware keys differ would compare the plant against another controller.
  const svfc::config::FirmwareConfig image{};
  for (const auto& k : svfc::config::firmware_registry().keys()) {
    if (k.name == "model.inertia") continue;  // (travels as the vehicle.j* values, which are compared)
    const std::string want = k.get(cfg.firmware), has = k.get(image);
    if (want != has) {
      throw ConfigError("--target m7: the image is built with the default firmware configuration, this run sets " +
                        k.name + " = " + want + " (the image has " + has +
                        "): the paper profile's scenarios only (docs/pil.md)");
    }
  }
}

/// --firmware and --firmware-emulator: what they name exists and can run (before any output exists).
void check_firmware(HilCommand& h) {
  if (h.target == "m7") {
    std::error_code ec;
    if (!h.opt.firmware_path.empty() && (!std::filesystem::is_regular_file(h.opt.firmware_path, ec) ||
                                         ::access(h.opt.firmware_path.c_str(), R_OK) != 0)) {
      throw ConfigError("--firmware: '" + h.opt.firmware_path + "' is not a readable image file (--target m7)");
    }
  } else if (!h.opt.firmware_path.empty() && !is_executable_file(h.opt.firmware_path)) {
    throw ConfigError("--firmware: '" + h.opt.firmware_path + "' is not an executable file");
  }
  std::istringstream words(h.firmware_emulator);
  for (std::string w; words >> w;) h.opt.firmware_emulator.push_back(w);
  if (h.opt.firmware_emulator.empty()) {
    if (!h.firmware_emulator.empty()) throw ConfigError("--firmware-emulator: an empty command line");
    return;
  }
  if (h.opt.firmware_path.empty()) {
    throw ConfigError(
        "--firmware-emulator: name the binary it runs with --firmware (the default svfc is this "
        "machine's own)");
  }
  const std::string program = find_program(h.opt.firmware_emulator.front());
  if (program.empty()) {
    throw ConfigError("--firmware-emulator: '" + h.opt.firmware_emulator.front() +
                      "' is not an executable file nor on PATH (the aarch64 svfc runs under qemu-aarch64-static: "
                      "Debian's qemu-user-static)");
  }
  h.opt.firmware_emulator.front() = program;  // (the child exec()s a path)
}

Settings hil_flags(const RunCommand& rc, const HilCommand& h) {
  Settings s = run_flags(rc);
  if (h.keepalive_ms) s.emplace_back("node.keepalive_ms", text_of(*h.keepalive_ms));
  if (h.status_ms) s.emplace_back("node.status_ms", text_of(*h.status_ms));
  return s;
}

int cmd_hil(const RunCommand& rc, HilCommand& h, const ModelOptions& m) {
  const Scenario sc = scenario_of(rc);
  const SimConfig cfg = build_config(m, &sc, hil_flags(rc, h));
  check_bus_options(rc, true);
  h.opt.duration_s = run_length(rc, sc, cfg);
  h.opt.can_fd = rc.can_fd;
  if (rc.data_bitrate_bit_s) h.opt.data_bitrate_bit_s = *rc.data_bitrate_bit_s;
  h.opt.timing = h.timing == "realtime" ? Timing::realtime : Timing::lockstep;
  if (rc.scalar != "float" && rc.scalar != "double") {
    throw ConfigError("--scalar: expected double or float, got '" + rc.scalar + "'");
  }
  h.opt.scalar = rc.scalar;
  if (h.actuator_timeout_ms) {
    h.opt.actuator_nodes.timeout_s = *h.actuator_timeout_ms * 1e-3;
    h.opt.actuator_nodes.timeout_keepalives = 0.0;
  }
  for (const std::string& f : h.faults) h.opt.faults.push_back(parse_fault(f));
  if (!rc.auth_key.empty()) h.opt.auth = load_auth(rc.auth_key, rc.auth_epoch_dir, false);
  if (h.opt.grace_s > h.opt.peer_timeout_s) {
    throw ConfigError("--grace: " + text_of(h.opt.grace_s) + " s is beyond --peer-timeout (" +
                      text_of(h.opt.peer_timeout_s) + " s)");
  }
  if (h.opt.rt_priority && h.opt.timing != Timing::realtime)
    throw ConfigError("--rt-priority: only with --timing realtime");
  if (h.opt.spin && h.opt.timing != Timing::lockstep)
    throw ConfigError("--spin: only with --timing lockstep (realtime is paced by the wall clock)");
  if (h.opt.spin && svfc::app::usable_cpus() < 2) {
    throw ConfigError("--spin: needs 2 CPUs, this process may use " + std::to_string(svfc::app::usable_cpus()) +
                      " (two pollers on one CPU keep each other from answering)");
  }
  check_firmware(h);
  if (h.target == "m7") check_board(h, rc, cfg);
  check_bus_carries(cfg, !rc.auth_key.empty());
  make_out_dir(rc.out_dir);
  if (!h.no_candump) h.opt.candump_path = rc.out_dir + "/candump.log";
  if (h.opt.board_m7) h.opt.board_console_path = rc.out_dir + "/board.log";
  // Before the trace writer's thread starts, so that it runs at the same priority.
  if (h.opt.rt_priority) (void)enter_realtime_priority();
  nlohmann::json prov = provenance(rc, m, cfg);
  prov["firmware"] = {{"path", h.opt.firmware_path.empty() ? "(next to svsim)" : h.opt.firmware_path},
                      {"emulator", h.opt.firmware_emulator},
                      {"target", h.target}};
  TraceOutput trace(rc);
  RunSummary s;
  try {
    s = run_hil(cfg, sc, h.opt, trace.sink());
  } catch (const DivergenceError& e) {
    write_diverged_summary(rc, e, prov);
    throw;
  }
  s.extra["outcome"] = "completed";
  s.extra["provenance"] = prov;
  if (h.opt.board_m7) s.extra["board"] = board_report(h.opt.board_console_path);
  write_outputs(rc, s, trace.path());
  return kExitOk;
}

/// Options of `sweep`: the base run (scenario, profile, keys) and the campaign over it.
struct SweepCommand {
  std::string scenario = "paper-4.1";
  std::optional<double> duration_s;
  std::string scalar = "double";
  bool codec = false;
  bool no_trigger = false;
  std::vector<std::string> grid, dists;
  std::string shard;
  bool quiet = false;
  std::string initial_attitude;
  CampaignSpec spec;
};

void add_sweep_options(CLI::App& app, SweepCommand& sw) {
  app.add_option("--scenario", sw.scenario, "Scenario name (svsim scenarios) or a .toml file")->capture_default_str();
  app.add_option("--duration", sw.duration_s, "Simulated time of every run in s (default: the scenario's)")
      ->check(number_in(kPositive));
  app.add_option("--scalar", sw.scalar, "Controller arithmetic: double | float")->capture_default_str();
  app.add_flag("--codec", sw.codec, "Every run through the CAN codec and the firmware application");
  app.add_flag("--no-trigger", sw.no_trigger, "Every run periodic (the baseline)");
  app.add_option("--initial-attitude", sw.initial_attitude, "PHI,THETA,PSI in rad, instead of the scenario's X1(0)");
  app.add_option("--grid", sw.grid, "KEY=V1,V2,... or KEY=LO:HI:N (repeatable; the Cartesian product)");
  app.add_option("--mc", sw.spec.mc_runs, "Monte Carlo: N runs (per grid point) drawn from the --dist keys")
      ->check(whole_in(1000000000));
  app.add_option("--dist", sw.dists, "KEY=uniform(LO,HI) | normal(MEAN,SD) | loguniform(LO,HI) (repeatable)");
  app.add_option("--seed", sw.spec.seed, "Campaign seed (every run's seed derives from it and its index)")
      ->check(whole_in(kAnySeed))
      ->capture_default_str();
  app.add_option("--shard", sw.shard, "K/N: run only the K-th of N disjoint slices (index % N == K-1)");
  app.add_option("--jobs,-j", sw.spec.jobs, "Worker threads, at most 1024 (default 0: one per core)")
      ->check(whole_in(kMaxJobs));
  app.add_option("--converged-deg", sw.spec.converged_deg,
                 "A run has converged when roll and pitch stay within this over the final window")
      ->check(number_in(kPositive))
      ->capture_default_str();
  app.add_option("--out", sw.spec.out_path, "Campaign CSV (one row per run)")->required();
  app.add_flag("--resume", sw.spec.resume, "Continue the campaign in --out, skipping the runs it already holds");
  app.add_flag("--quiet", sw.quiet, "No progress output");
}

int cmd_sweep(SweepCommand& sw, const ModelOptions& m) {
  for (const std::string& g : sw.grid) sw.spec.grid.push_back(parse_grid(g));
  for (const std::string& d : sw.dists) sw.spec.distributions.push_back(parse_distribution(d));
  if (!sw.shard.empty()) parse_shard(sw.shard, sw.spec);
  if (sw.spec.mc_runs > 0 && sw.spec.distributions.empty()) throw ConfigError("--mc: no --dist to draw from");
  if (sw.spec.mc_runs == 0 && !sw.spec.distributions.empty()) throw ConfigError("--dist: give --mc N as well");
  sw.spec.progress = !sw.quiet;
  CampaignBase base;
  RunCommand rc;
  rc.scenario = sw.scenario;
  rc.duration_s = sw.duration_s;
  rc.no_trigger = sw.no_trigger;
  rc.initial_attitude = sw.initial_attitude;
  base.scenario = scenario_of(rc);
  base.config = build_config(m, &base.scenario, run_flags(rc));
  base.options.duration_s = run_length(rc, base.scenario, base.config);
  base.options.codec = sw.codec;
  if (sw.codec) check_bus_carries(base.config, false);  // before the campaign file: every run would be refused
  if (sw.scalar == "float") base.options.scalar = Scalar::single;
  else if (sw.scalar != "double") throw ConfigError("--scalar: expected double or float, got '" + sw.scalar + "'");
  // Every grid value must parse for its key before the first row is written (a drawn value outside a key's
  // range is that run's "invalid" row instead).
  for (const GridAxis& g : sw.spec.grid) {
    if (g.key.rfind("init.", 0) == 0) continue;
    for (const std::string& v : g.values) {
      SimConfig probe = base.config;
      apply_setting(probe, g.key, v);
    }
  }
  const CampaignResult r = run_campaign(sw.spec, base);
  std::cout << "sweep: " << r.run << " runs in " << std::fixed << std::setprecision(1) << r.wall_s << " s";
  if (r.skipped > 0) std::cout << " (" << r.skipped << " already done)";
  std::cout << "; ok " << r.ok << ", diverged " << r.diverged << ", invalid " << r.invalid;
  if (!r.interrupted) std::cout << "; converged " << r.converged << " of " << r.total;
  std::cout << "\nwrote " << sw.spec.out_path << '\n';
  if (r.interrupted) {
    std::cerr << "svsim: sweep interrupted; --resume continues it\n";
    return kExitRuntime;
  }
  return kExitOk;
}

int cmd_keys() {
  for (const ConfigKey& k : list_keys()) {
    std::cout << std::left << std::setw(34) << k.key << (k.firmware ? " [fw] " : " [sim]") << " default "
              << std::setw(18) << k.default_value << ' ' << k.help << '\n';
  }
  std::cout << "\n[fw]: a firmware key (svfc accepts it; svsim hil passes it on); [sim]: the simulator's own.\n";
  return kExitOk;
}

int cmd_scenarios() {
  for (const Scenario& s : scenarios()) {
    std::cout << std::left << std::setw(18) << s.name << ' ' << s.description << '\n';
  }
  std::cout << "\n(" << data_dir() << "/scenarios/*.toml)\n";
  return kExitOk;
}

int cmd_profiles() {
  for (const std::string& p : profiles()) std::cout << p << '\n';
  std::cout << "\n(" << data_dir() << "/profiles/*.toml)\n";
  return kExitOk;
}

}  // namespace

int svsim_main(int argc, char** argv) {
  CLI::App app{"svsim: 6-DOF supercavitating vehicle simulator (Zhang et al. 2024, J. Mar. Sci. Eng. 12, 865)"};
  app.set_version_flag("--version", std::string("svsim ") + svfc::build_info::kVersion + " (commit " +
                                        svfc::build_info::kCommit + ")");
  app.require_subcommand(1);
  g_command_line.assign(argv, argv + argc);

  // open-loop
  CLI::App* ol = app.add_subcommand("open-loop", "Run the plant under a zero-order-hold actuator schedule");
  ModelOptions ol_model;
  std::string schedule_path, traj_path, initial_attitude;
  OpenLoopOptions ol_opt;
  ol->add_option("--actuators", schedule_path,
                 "CSV t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4 (s, rad); first row t = 0")
      ->required();
  ol->add_option("--duration", ol_opt.duration_s, "Simulated time, s")->required()->check(number_in(kPositive));
  ol->add_option("--out", traj_path, "Trajectory CSV t,x,y,z,phi,theta,psi,v,w,p,q,r (SI, rad)")->required();
  ol->add_option("--initial-attitude", initial_attitude, "PHI,THETA,PSI in rad (default 0,0,0)");
  ol->add_option("--log-every", ol_opt.log_every, "Write every N-th sub-step (default 1)")
      ->check(whole_in(1000000000))
      ->check(CLI::PositiveNumber);
  add_model_options(*ol, ol_model);

  // run
  CLI::App* run = app.add_subcommand("run", "Closed loop in one process: firmware core + plant, one scenario");
  ModelOptions run_model;
  RunCommand rc;
  add_run_options(*run, rc);
  add_model_options(*run, run_model);
  run->add_flag("--codec", rc.codec, "Quantise sensors and commands through the CAN codec (compare with hil)");
  run->add_flag("--candump", rc.candump,
                "With --codec: write DIR/candump.log, every frame of the in-process bus in candump -l format "
                "(simulated time from 0, interface vcan0; tools/candump_decode.py decodes it)");

  // hil
  CLI::App* hil = app.add_subcommand("hil", "Host-in-the-loop: svfc as a second process, talking only over SocketCAN");
  ModelOptions hil_model;
  RunCommand hil_rc;
  HilCommand hc;
  add_run_options(*hil, hil_rc);
  add_model_options(*hil, hil_model);
  add_hil_options(*hil, hc);

  // sweep, merge
  CLI::App* sweep = app.add_subcommand("sweep", "A campaign: grid and Monte Carlo over configuration keys, all cores");
  ModelOptions sweep_model;
  SweepCommand sw;
  add_sweep_options(*sweep, sw);
  add_model_options(*sweep, sweep_model);
  CLI::App* merge = app.add_subcommand("merge", "Merge the shard files of one campaign into one, sorted by run index");
  std::vector<std::string> merge_inputs;
  std::string merge_out;
  merge->add_option("inputs", merge_inputs, "Shard CSV files")->required()->check(CLI::ExistingFile);
  merge->add_option("--out", merge_out, "Merged CSV")->required();

  CLI::App* keys = app.add_subcommand("keys", "List every configuration key with its default and meaning");
  CLI::App* scen = app.add_subcommand("scenarios", "List the scenarios (scenarios/*.toml)");
  CLI::App* prof = app.add_subcommand("profiles", "List the controller profiles (profiles/*.toml)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitUsage;  // usage errors are exit 2; --help is 0
  }

  try {
    if (keys->parsed()) return cmd_keys();
    if (scen->parsed()) return cmd_scenarios();
    if (prof->parsed()) return cmd_profiles();
    if (run->parsed()) return cmd_run(rc, run_model);
    if (hil->parsed()) return cmd_hil(hil_rc, hc, hil_model);
    if (sweep->parsed()) return cmd_sweep(sw, sweep_model);
    if (merge->parsed()) {
      merge_campaigns(merge_inputs, merge_out);
      std::cout << "wrote " << merge_out << '\n';
      return kExitOk;
    }
    if (ol->parsed()) {
      const SimConfig cfg = build_config(ol_model, nullptr, {});
      if (!initial_attitude.empty()) ol_opt.initial_euler_rad = parse_triple(initial_attitude, "--initial-attitude");
      const std::vector<ScheduleRow> schedule = read_schedule(schedule_path);
      std::ofstream out(traj_path);
      if (!out) {
        std::cerr << "svsim: cannot write " << traj_path << '\n';
        return kExitRuntime;
      }
      const State x = run_open_loop(cfg, schedule, ol_opt, out);
      std::cout << "open-loop: " << ol_opt.duration_s << " s simulated, final " << describe_state(x) << "\nwrote "
                << traj_path << '\n';
      return kExitOk;
    }
  } catch (const ConfigError& e) {
    std::cerr << "svsim: configuration error: " << e.what() << '\n';
    return kExitUsage;
  } catch (const DivergenceError& e) {
    std::cerr << "svsim: " << e.what() << '\n';
    return kExitDiverged;
  } catch (const BusError& e) {
    std::cerr << "svsim: " << e.what() << '\n';
    return kExitBus;
  } catch (const DeadPeerError& e) {
    std::cerr << "svsim: dead peer: " << e.what() << '\n';
    return kExitDeadPeer;
  } catch (const std::exception& e) {
    std::cerr << "svsim: error: " << e.what() << '\n';
    return kExitRuntime;
  }
  return kExitUsage;
}

}  // namespace svsim
