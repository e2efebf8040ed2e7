// SPDX-License-Identifier: BSD-3-Clause
// The closed loop of the paper's scenarios, in one process.
#include <gtest/gtest.h>

#include <sched.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "svsim/app/commands.hpp"
#include "svsim/runners/closed_loop.hpp"

namespace svsim {
namespace {

SimConfig config(const Scenario& sc, std::vector<std::pair<std::string, std::string>> sets = {}) {
  SimConfig c{};
  apply_scenario(c, sc);
  for (const auto& [k, v] : sets) apply_setting(c, k, v);
  finalize(c);
  return c;
}

// Bounds over the values measured on x86-64 (double, paper defaults), written next to each: per axis about 3x
// the measured tracking error (the full plant's event sequence is chaotic in the plant step, so statistics
// move between platforms, never by factors), and the trigger ratio within +-0.05 of the measured 0.391 (the
// paper's 17.39 % is not reproduced: docs/reproduction.md). Looser bounds (0.005 rad rms, 0.01 rad max, ratio
// < 0.6) would be 40-90x the roll and pitch errors and catch nothing.
TEST(ClosedLoop, Paper41ConvergesWithTheTriggerWellBelowOne) {
  const Scenario& sc = find_scenario("paper-4.1");
  long rows = 0;
  double min_gap = 1e9, last_event = -1.0;
  const RunSummary s = run_closed_loop(config(sc), sc, {}, [&](const StepRecord& r) {
    ++rows;
    if (r.event) {
      if (last_event >= 0.0) min_gap = std::min(min_gap, r.t_s - last_event);
      last_event = r.t_s;
    }
  });
  EXPECT_EQ(s.steps, 10000);
  EXPECT_EQ(rows, 10000);
  // Measured rms (5.50e-5, 1.30e-4, 2.05e-3), max (1.22e-4, 2.80e-4, 2.87e-3) rad. Bounds 3x, except the yaw
  // rms bound, 0.005 (2.4x: yaw is the axis the tail alone steers, docs/flight.md 6).
  const double rms_bound[3] = {3 * 5.50e-5, 3 * 1.30e-4, 0.005}, max_bound[3] = {3 * 1.22e-4, 3 * 2.80e-4, 3 * 2.87e-3};
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT(s.rms_error_after_1s(i), rms_bound[i]) << "axis " << i;
    EXPECT_LT(s.max_error_after_1s(i), max_bound[i]) << "axis " << i;
  }
  EXPECT_NEAR(s.trigger_ratio, 0.391, 0.05);  // measured 0.3912 (3912 events in 10000 steps)
  EXPECT_EQ(s.events, std::lround(s.trigger_ratio * static_cast<double>(s.steps)));
  EXPECT_NEAR(s.inter_event_min_s, min_gap, 1e-12) << "the summary's minimum gap is the records' own";
  EXPECT_TRUE(s.held_steps.empty());
}

TEST(ClosedLoop, DisabledTriggerSendsEveryStep) {
  const Scenario& sc = find_scenario("paper-4.1");
  ClosedLoopOptions opt;
  opt.duration_s = 3.0;
  const RunSummary s = run_closed_loop(config(sc, {{"trigger.enabled", "off"}}), sc, opt);
  EXPECT_EQ(s.events, s.steps);
  EXPECT_EQ(s.trigger_ratio, 1.0);
}

TEST(ClosedLoop, FloatTracksThePaperScenarioToo) {
  const Scenario& sc = find_scenario("paper-4.1");
  ClosedLoopOptions opt;
  opt.scalar = Scalar::single;
  const RunSummary f = run_closed_loop(config(sc), sc, opt);
  const RunSummary d = run_closed_loop(config(sc), sc, {});
  // Measured (x86-64): float rms (5.48e-5, 1.30e-4, 2.06e-3) rad, double (5.50e-5, 1.30e-4, 2.05e-3); trigger
  // ratio 0.3904 against 0.3912. Bounds: each float error within 1.5x of the double's (float rounding moves the
  // chaotic event sequence, not the accuracy), the ratios within 0.01 (12x the measured 0.0008).
  for (int i = 0; i < 3; ++i) EXPECT_LT(f.rms_error_after_1s(i), 1.5 * d.rms_error_after_1s(i)) << "axis " << i;
  EXPECT_NEAR(f.trigger_ratio, d.trigger_ratio, 0.01);
}

TEST(ClosedLoop, ObserverTracksTheDisturbanceInSection42) {
  // Attitude-only isolates the observer from the translational chaos; z2 must follow H Mf.
  const Scenario& sc = find_scenario("paper-4.2-case1");
  const RunSummary s = run_closed_loop(config(sc, {{"model.dynamics", "attitude-only"}}), sc, {});
  // Measured (x86-64, attitude-only is bit-stable): observer rms error |z2 - H Mf| = (6.94e-3, 3.21e-2,
  // 4.32e-3) rad/s^2 against disturbance amplitudes (2, 3, 5); tracking rms (3.45e-6, 2.76e-6, 2.78e-6) rad.
  // Bounds 3x over the measured values (formerly 0.5 and 0.005: up to 116x and 1800x).
  const double obs_measured[3] = {6.94e-3, 3.21e-2, 4.32e-3}, rms_measured[3] = {3.45e-6, 2.76e-6, 2.78e-6};
  for (int i = 0; i < 3; ++i) EXPECT_LT(s.observer_rms_error_after_1s(i), 3 * obs_measured[i]) << "axis " << i;
  for (int i = 0; i < 3; ++i) EXPECT_LT(s.rms_error_after_1s(i), 3 * rms_measured[i]) << "axis " << i;
}

TEST(ClosedLoop, AsPrintedInertiaDivergesLoudly) {
  const Scenario& sc = find_scenario("paper-4.1");
  try {
    (void)run_closed_loop(config(sc, {{"model.inertia", "as-printed"}}), sc, {});
    FAIL() << "the as-printed inertia set should diverge";
  } catch (const DivergenceError& e) {
    EXPECT_LT(e.t_s, 1.0);
    EXPECT_NE(std::string(e.what()).find("diverged at t ="), std::string::npos);
  }
}

int run_cli(std::vector<std::string> args) {
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  return svsim_main(static_cast<int>(argv.size()), argv.data());
}

TEST(Cli, RunWritesTraceAndSummary) {
  const std::string dir = ::testing::TempDir() + "svsim_cli_run";
  std::filesystem::remove_all(dir);
  ASSERT_EQ(run_cli({"svsim", "run", "--scenario", "paper-4.1", "--duration", "0.5", "--out-dir", dir, "--quiet"}), 0);
  std::ifstream trace(dir + "/trace.csv");
  std::string header;
  std::getline(trace, header);
  EXPECT_EQ(header,
            "t,phi,theta,psi,phi_d,theta_d,psi_d,p,q,r,tau_1,tau_2,tau_3,eta_1,eta_2,eta_3,delta_c,delta_f1,delta_f2,"
            "delta_f3,delta_f4,z2_1,z2_2,z2_3,hmf_1,hmf_2,hmf_3,event,dem_c,dem_f1,dem_f2,dem_f3,dem_f4,app_c,app_f1,"
            "app_f2,app_f3,app_f4");
  long rows = 0;
  for (std::string line; std::getline(trace, line);) ++rows;
  EXPECT_EQ(rows, 500);
  std::ifstream js(dir + "/summary.json");
  std::stringstream ss;
  ss << js.rdbuf();
  for (const char* key : {"\"scenario\": \"paper-4.1\"", "\"dt\": 0.001", "\"steps\": 500", "\"events\"",
                          "\"trigger_ratio\"", "\"inter_event_s\"", "\"rms_error_after_1s\"", "\"max_error_after_1s\"",
                          "\"observer_rms_error_after_1s\"", "\"max_abs_actuator_rad\""}) {
    EXPECT_NE(ss.str().find(key), std::string::npos) << key;
  }
}

std::string file_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// summary.json says where it came from: the program, version and commit, the command line as given, the
// scenario, profile and actuator model, and every key's value in force (a profile key, a --set key, a
// default); a run that diverges still writes one, with the time and the message of its end.
TEST(Cli, TheSummaryCarriesItsProvenanceAndADivergedRunLeavesOne) {
  const std::string dir = ::testing::TempDir() + "svsim_cli_provenance";
  std::filesystem::remove_all(dir);
  const std::vector<std::string> args{"svsim", "run",   "--duration", "0.1",   "--profile", "flyable", "--set",
                                      "controller.chi2=200", "--out-dir", dir, "--quiet", "--trace",   "none"};
  ASSERT_EQ(run_cli(args), 0);
  nlohmann::json js = nlohmann::json::parse(file_text(dir + "/summary.json"));
  EXPECT_EQ(js["outcome"], "completed");
  const nlohmann::json& p = js["provenance"];
  EXPECT_EQ(p["program"], "svsim");
  EXPECT_FALSE(p["version"].get<std::string>().empty());
  EXPECT_FALSE(p["commit"].get<std::string>().empty());
  EXPECT_EQ(p["command_line"].get<std::vector<std::string>>(), args);
  EXPECT_EQ(p["scenario"], "paper-4.1");
  EXPECT_EQ(p["profile"], "flyable");
  EXPECT_EQ(p["actuator"], "ideal");
  EXPECT_EQ(p["configuration"]["controller.chi2"], "200,200,200") << "the --set key, as svsim keys writes it";
  EXPECT_EQ(p["configuration"]["allocation.mode"], "constrained") << "a key of the flyable profile";
  EXPECT_EQ(p["configuration"]["controller.dt_s"], "0.001") << "a default";
  // The paper's gains with real servos diverge on pitch-sine (docs/flight.md): exit 3 and a summary.
  const std::string div = ::testing::TempDir() + "svsim_cli_diverged";
  std::filesystem::remove_all(div);
  ASSERT_EQ(run_cli({"svsim", "run", "--scenario", "pitch-sine", "--actuator", "servo", "--duration", "3", "--out-dir",
                     div, "--quiet", "--trace", "none"}),
            kExitDiverged);
  js = nlohmann::json::parse(file_text(div + "/summary.json"));
  EXPECT_EQ(js["outcome"], "diverged");
  EXPECT_GT(js["t_diverged_s"].get<double>(), 0.0);
  EXPECT_LE(js["t_diverged_s"].get<double>(), 3.0);
  EXPECT_NE(js["message"].get<std::string>().find("diverged at t = "), std::string::npos);
  EXPECT_EQ(js["provenance"]["actuator"], "servo");
}

TEST(Cli, TraceNoneWritesTheSameSummaryAndNoTrace) {
  // --trace none only drops the per-step text: the summary is computed from the same records, so it must be the
  // same file byte for byte (the in-process summary carries no wall-clock figure).
  const std::string with = ::testing::TempDir() + "svsim_cli_trace_csv";
  const std::string without = ::testing::TempDir() + "svsim_cli_trace_none";
  std::filesystem::remove_all(with);
  std::filesystem::remove_all(without);
  ASSERT_EQ(run_cli({"svsim", "run", "--duration", "2", "--out-dir", with, "--quiet"}), 0);
  ASSERT_EQ(run_cli({"svsim", "run", "--duration", "2", "--out-dir", without, "--quiet", "--trace", "none"}), 0);
  EXPECT_TRUE(std::filesystem::exists(with + "/trace.csv"));
  EXPECT_FALSE(std::filesystem::exists(without + "/trace.csv"));
  const std::string a = file_text(with + "/summary.json");
  EXPECT_NE(a.find("\"steps\": 2000"), std::string::npos);
  // Every member but the provenance (its command line differs by the --trace option).
  nlohmann::json ja = nlohmann::json::parse(a), jb = nlohmann::json::parse(file_text(without + "/summary.json"));
  EXPECT_EQ(ja["provenance"]["command_line"].size() + 2, jb["provenance"]["command_line"].size());
  ja.erase("provenance");
  jb.erase("provenance");
  EXPECT_EQ(ja, jb);
  // A value that is not a trace format is refused (exit 2) before the output folder exists.
  const std::string bad = ::testing::TempDir() + "svsim_cli_trace_bad";
  std::filesystem::remove_all(bad);
  EXPECT_EQ(run_cli({"svsim", "run", "--duration", "0.01", "--out-dir", bad, "--trace", "parquet"}), kExitUsage);
  EXPECT_FALSE(std::filesystem::exists(bad));
}

TEST(Cli, ErrorsGiveExitCodes) {
  const std::string dir = ::testing::TempDir() + "svsim_cli_err";
  EXPECT_EQ(run_cli({"svsim", "run", "--scenario", "nope", "--out-dir", dir}), kExitUsage);
  EXPECT_EQ(run_cli({"svsim", "run", "--set", "trigger.a_et=2", "--out-dir", dir}), kExitUsage);
  EXPECT_EQ(run_cli({"svsim", "run", "--inertia", "as-printed", "--out-dir", dir, "--quiet"}), kExitDiverged);
  EXPECT_EQ(run_cli({"svsim", "run", "--dt", "0.00015", "--out-dir", dir}), kExitUsage);
}

TEST(Cli, CanFdOptionsAreRefusedWhereTheyMeanNothing) {
  const std::string dir = ::testing::TempDir() + "svsim_cli_fd_refused";
  std::filesystem::remove_all(dir);
  EXPECT_EQ(run_cli({"svsim", "run", "--can-fd", "--duration", "0.01", "--out-dir", dir}), kExitUsage)
      << "no bus without --codec";
  EXPECT_EQ(run_cli({"svsim", "run", "--codec", "--data-bitrate", "2e6", "--duration", "0.01", "--out-dir", dir}),
            kExitUsage)
      << "no data phase without --can-fd";
  EXPECT_EQ(
      run_cli({"svsim", "run", "--codec", "--can-fd", "--data-bitrate", "0", "--duration", "0.01", "--out-dir", dir}),
      kExitUsage);
  EXPECT_FALSE(std::filesystem::exists(dir)) << "refused before any output exists";
}

TEST(Cli, RtPriorityIsRefusedOutsideRealtime) {
  // SCHED_FIFO for a lockstep run would only starve the machine: refused, before any output exists.
  const std::string dir = ::testing::TempDir() + "svsim_cli_rt_refused";
  std::filesystem::remove_all(dir);
  EXPECT_EQ(run_cli({"svsim", "hil", "--rt-priority", "--duration", "0.01", "--out-dir", dir}), kExitUsage);
  EXPECT_FALSE(std::filesystem::exists(dir));
}

TEST(Cli, SpinIsRefusedOutsideLockstepAndOnOneCpu) {
  // --spin polls the side channel: meaningless in realtime, and on a single CPU the poller would keep its peer
  // from answering. Both refused (exit 2) before any output exists; the CPU count is this thread's affinity.
  const std::string dir = ::testing::TempDir() + "svsim_cli_spin_refused";
  std::filesystem::remove_all(dir);
  EXPECT_EQ(run_cli({"svsim", "hil", "--spin", "--timing", "realtime", "--duration", "0.01", "--out-dir", dir}),
            kExitUsage);
  EXPECT_FALSE(std::filesystem::exists(dir));
  cpu_set_t all, one;
  ASSERT_EQ(sched_getaffinity(0, sizeof all, &all), 0);
  CPU_ZERO(&one);
  for (std::size_t c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &all)) {
      CPU_SET(c, &one);
      break;
    }
  }
  ASSERT_EQ(sched_setaffinity(0, sizeof one, &one), 0);
  const int code = run_cli({"svsim", "hil", "--spin", "--duration", "0.01", "--out-dir", dir});
  ASSERT_EQ(sched_setaffinity(0, sizeof all, &all), 0);
  EXPECT_EQ(code, kExitUsage);
  EXPECT_FALSE(std::filesystem::exists(dir));
}

TEST(ClosedLoop, CanFdCarriesTheSampleInOneFrameAndChangesNothingElse) {
  // The FD sample has the classic frames' fields and resolution (protocol.hpp): the run must be the classic
  // codec run step for step; only the sensor traffic differs, one frame per sample instead of three.
  const Scenario sc = find_scenario("paper-4.1");
  const SimConfig cfg = config(sc);
  ClosedLoopOptions opt;
  opt.duration_s = 1.0;
  opt.codec = true;
  std::vector<StepRecord> classic, fd;
  const RunSummary a = run_closed_loop(cfg, sc, opt, [&](const StepRecord& r) { classic.push_back(r); });
  opt.can_fd = true;
  const RunSummary b = run_closed_loop(cfg, sc, opt, [&](const StepRecord& r) { fd.push_back(r); });
  ASSERT_EQ(classic.size(), 1000u);
  ASSERT_EQ(fd.size(), classic.size());
  for (std::size_t k = 0; k < fd.size(); ++k) {
    ASSERT_EQ(fd[k].euler_rad, classic[k].euler_rad) << k;
    ASSERT_EQ(fd[k].omega_body_rad_s, classic[k].omega_body_rad_s) << k;
    ASSERT_EQ(fd[k].u_cmd_rad, classic[k].u_cmd_rad) << k;
    ASSERT_EQ(fd[k].event, classic[k].event) << k;
  }
  const nlohmann::json& ca = a.extra.at("can");
  const nlohmann::json& cb = b.extra.at("can");
  EXPECT_EQ(ca["sensor_frames"], 3000);
  EXPECT_EQ(cb["sensor_frames"], 1000);
  EXPECT_EQ(cb["fd_frames"], 1000);
  EXPECT_EQ(cb["actuator_frames"], ca["actuator_frames"]);
  EXPECT_EQ(cb["bits"]["actuator"], ca["bits"]["actuator"]);
  EXPECT_FALSE(ca.contains("fd_frames"));
  // A 20-byte FD frame with BRS, bounded by counting its fields: at the nominal rate SOF..BRS (17 bits) and
  // ACK slot, ACK delimiter, EOF, IFS (12 bits); at the data rate ESI, DLC, 160 data bits, the stuff count (4),
  // CRC-17, its 6 fixed stuff bits and the CRC delimiter (5 + 160 + 4 + 17 + 6 + 1 = 193 bits); and at most
  // 1 + (182 - 5) / 4 = 45 dynamic stuff bits over SOF..data (182 bits), in either phase. So between
  // 29 us + 193 / 5 us = 67.6 us and 29 + 45 us + 38.6 us = 112.6 us at 1 / 5 Mbit/s: 1000 samples in 1 s
  // load the bus 6.76-11.26 %. The three classic 8-byte frames take 3 x 111-135 bits (the Linux kernel's
  // classic lengths without / with worst-case stuffing): 33.3-40.5 %.
  const double fd_load = cb["sensor_bus_load_percent"].get<double>();
  EXPECT_GE(fd_load, 6.76);
  EXPECT_LE(fd_load, 11.26);
  const double classic_load = 100.0 * ca["bits"]["sensor"].get<double>() / 1e6;
  EXPECT_GE(classic_load, 33.3);
  EXPECT_LE(classic_load, 40.5);
}

/// A key file and both epoch files, as scripts/auth-provision.sh makes them, with `key_mode` for the key.
std::string provision(const std::string& name, std::filesystem::perms key_mode) {
  namespace fs = std::filesystem;
  const std::string d = ::testing::TempDir() + name;
  fs::remove_all(d);
  fs::create_directories(d);
  const auto write = [](const std::string& path, const std::string& content, fs::perms mode) {
    std::ofstream(path, std::ios::binary) << content;
    fs::permissions(path, mode, fs::perm_options::replace);
  };
  const fs::perms rw = fs::perms::owner_read | fs::perms::owner_write;
  write(d + "/bus.key", "000102030405060708090a0b0c0d0e0f\n", key_mode);
  write(d + "/svsim.epoch", "0", rw);
  write(d + "/svfc.epoch", "0", rw);
  return d;
}

TEST(Cli, AuthenticationOptionsAndFilesAreCheckedBeforeAnyOutput) {
  namespace fs = std::filesystem;
  const fs::perms rw = fs::perms::owner_read | fs::perms::owner_write;
  const std::string ok = provision("svsim_auth_ok", rw);
  const std::string open = provision("svsim_auth_open", rw | fs::perms::group_read | fs::perms::others_read);
  const std::string dir = ::testing::TempDir() + "svsim_cli_auth_refused";
  fs::remove_all(dir);
  const std::vector<std::string> base{"svsim", "run", "--duration", "0.01", "--out-dir", dir};
  const auto with = [&base](std::vector<std::string> a) {
    a.insert(a.begin(), base.begin(), base.end());
    return a;
  };
  EXPECT_EQ(run_cli(with({"--auth-key", ok + "/bus.key", "--auth-epoch-dir", ok})), kExitUsage) << "no --codec";
  EXPECT_EQ(run_cli(with({"--codec", "--auth-key", ok + "/bus.key"})), kExitUsage) << "no epoch folder";
  EXPECT_EQ(run_cli(with({"--codec", "--auth-epoch-dir", ok})), kExitUsage) << "no key";
  EXPECT_EQ(run_cli(with({"--codec", "--auth-key", open + "/bus.key", "--auth-epoch-dir", open})), kExitUsage)
      << "a key readable by others";
  fs::remove(ok + "/svsim.epoch");
  EXPECT_EQ(run_cli(with({"--codec", "--auth-key", ok + "/bus.key", "--auth-epoch-dir", ok})), kExitUsage)
      << "a missing epoch file is never restarted at 0";
  EXPECT_FALSE(fs::exists(dir)) << "refused before any output exists";
  EXPECT_FALSE(fs::exists(ok + "/svsim.epoch"));
}

TEST(ClosedLoop, AuthenticatedFramesChangeTheBitsNotTheRun) {
  // The secured layouts (secured.hpp): every command 8 bytes instead of 5, a fourth 8-byte sensor frame per
  // sample; the firmware's node and the nodes see the plain frames after verification, so the run is the
  // unauthenticated codec run step for step.
  const std::string keys =
      provision("svsim_auth_run", std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  const Scenario sc = find_scenario("paper-4.1");
  const SimConfig cfg = config(sc);
  ClosedLoopOptions opt;
  opt.duration_s = 1.0;
  opt.codec = true;
  std::vector<StepRecord> plain, secured;
  const RunSummary a = run_closed_loop(cfg, sc, opt, [&](const StepRecord& r) { plain.push_back(r); });
  opt.auth = load_auth(keys + "/bus.key", keys, true);
  EXPECT_EQ(opt.auth.nodes_epoch, 1U) << "the epoch files are advanced from 0";
  EXPECT_EQ(opt.auth.firmware_epoch, 1U);
  const RunSummary b = run_closed_loop(cfg, sc, opt, [&](const StepRecord& r) { secured.push_back(r); });
  ASSERT_EQ(secured.size(), plain.size());
  for (std::size_t k = 0; k < plain.size(); ++k) {
    ASSERT_EQ(secured[k].euler_rad, plain[k].euler_rad) << k;
    ASSERT_EQ(secured[k].u_cmd_rad, plain[k].u_cmd_rad) << k;
    ASSERT_EQ(secured[k].event, plain[k].event) << k;
  }
  const nlohmann::json& ca = a.extra.at("can");
  const nlohmann::json& cb = b.extra.at("can");
  EXPECT_EQ(cb["sensor_frames"], 4000) << "three sample frames and SENS_AUTH per step";
  EXPECT_EQ(cb["actuator_frames"], ca["actuator_frames"]);
  // 24 more data bits per command, plus their stuff bits (at most one per four bits after the first five).
  const double frames = ca["actuator_frames"].get<double>();
  const double extra = (cb["bits"]["actuator"].get<double>() - ca["bits"]["actuator"].get<double>()) / frames;
  EXPECT_GE(extra, 24.0 - 6.0);  // the replaced CRC byte can lose stuff bits, the new bytes gain at most 6
  EXPECT_LE(extra, 24.0 + 6.0);
  // The fourth frame: 8 bytes, 111-135 bits each (as the three others, section above).
  const double auth_bits = cb["bits"]["sensor"].get<double>() - ca["bits"]["sensor"].get<double>();
  EXPECT_GE(auth_bits, 1000 * 111.0);
  EXPECT_LE(auth_bits, 1000 * 135.0);
  const nlohmann::json& auth = cb["authentication"];
  EXPECT_EQ(auth["nodes"]["verified"], cb["actuator_frames"].get<long>() + cb["keepalive_frames"].get<long>());
  EXPECT_EQ(auth["firmware"]["verified"], 1000) << "every sample verified once";
  EXPECT_EQ(auth["nodes"]["rejected_total"], 0);
  EXPECT_EQ(auth["firmware"]["rejected_total"], 0);
  EXPECT_EQ(cb["sync_frames"], 5 + 6 + 2 * (5 + 6)) << "a request and a two-frame answer per data ID";
  EXPECT_FALSE(ca.contains("authentication"));
  EXPECT_FALSE(ca.contains("sync_frames"));
}

}  // namespace
}  // namespace svsim
