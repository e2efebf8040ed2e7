// SPDX-License-Identifier: BSD-3-Clause
// Host-in-the-loop over real SocketCAN: svfc as a second process, vcan0 between them. These tests need a
// kernel with vcan; scripts/test.sh runs them inside the qemu VM of scripts/vcan-vm.sh. Without vcan they
// skip loudly, and scripts/test.sh never counts that as a pass (it runs them in the VM).
#include <gtest/gtest.h>

#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sched.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <regex>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "svfc/hal/can/protocol.hpp"
#include "svfc/hal/socketcan_bus.hpp"
#include "svsim/app/commands.hpp"

namespace svsim {
namespace {

bool have_vcan() {
  svfc::hal::SocketCanBus b;
  return b.open("vcan0") == svfc::Status::ok;
}

#define REQUIRE_VCAN() \
  if (!have_vcan()) GTEST_SKIP() << "NOT RUN: no vcan0 on this kernel; run through scripts/vcan-vm.sh"

int cli(std::vector<std::string> args) {
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  return svsim_main(static_cast<int>(argv.size()), argv.data());
}

std::string slurp(const std::string& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

nlohmann::json load(const std::string& path) { return nlohmann::json::parse(slurp(path)); }

std::string dir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "svfc_hil_" + name;
  std::filesystem::remove_all(d);
  return d;
}

const std::string kFirmware = SVFC_BIN_PATH;

// The median over the steps from t = 1 s on of |euler - reference| per axis, read from a trace.csv (columns
// phi, theta, psi, phi_d, theta_d, psi_d by name); NaN for an axis when no row qualifies.
std::array<double, 3> median_abs_error_after_1s(const std::string& trace_path) {
  std::istringstream in(slurp(trace_path));
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  {
    std::istringstream h(line);
    for (std::string c; std::getline(h, c, ',');) names.push_back(c);
  }
  const auto col = [&](const std::string& n) {
    return static_cast<std::size_t>(std::find(names.begin(), names.end(), n) - names.begin());
  };
  const std::array<std::size_t, 3> ang{col("phi"), col("theta"), col("psi")};
  const std::array<std::size_t, 3> ref{col("phi_d"), col("theta_d"), col("psi_d")};
  const std::size_t t_col = col("t");
  std::array<std::vector<double>, 3> err;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::istringstream r(line);
    for (std::string c; std::getline(r, c, ',');) v.push_back(std::strtod(c.c_str(), nullptr));
    if (v.size() != names.size() || v[t_col] + 0.5e-3 < 1.0) continue;
    for (std::size_t i = 0; i < 3; ++i)
      err[i].push_back(std::abs(std::remainder(v[ang[i]] - v[ref[i]], 2.0 * std::numbers::pi)));
  }
  std::array<double, 3> m{};
  for (std::size_t i = 0; i < 3; ++i) {
    if (err[i].empty()) {
      m[i] = std::nan("");
      continue;
    }
    const auto mid = err[i].begin() + static_cast<std::ptrdiff_t>(err[i].size() / 2);
    std::nth_element(err[i].begin(), mid, err[i].end());
    m[i] = *mid;
  }
  return m;
}

TEST(Hil, LockstepMatchesTheInProcessRunExactly) {
  REQUIRE_VCAN();
  const std::string h = dir("lockstep"), c = dir("codec");
  ASSERT_EQ(cli({"svsim", "hil", "--scenario", "paper-4.1", "--duration", "3", "--firmware", kFirmware, "--out-dir", h,
                 "--quiet"}),
            0);
  ASSERT_EQ(cli({"svsim", "run", "--codec", "--scenario", "paper-4.1", "--duration", "3", "--out-dir", c, "--quiet"}),
            0);
  const std::string th = slurp(h + "/trace.csv"), tc = slurp(c + "/trace.csv");
  ASSERT_GT(th.size(), 1000u);
  EXPECT_TRUE(th == tc) << "the lockstep trace over vcan differs from the in-process codec run";
  const nlohmann::json sh = load(h + "/summary.json"), sc = load(c + "/summary.json");
  for (const char* k : {"events", "steps", "trigger_ratio", "inter_event_s"}) EXPECT_EQ(sh[k], sc[k]) << k;
  // Traffic: only triggered commands (and bounded keepalives) on the bus; at most 5 frames per event (only to
  // the actuators whose quantised command changed), per actuator exactly as the in-process codec run counts.
  const long events = sh["events"], steps = sh["steps"];
  const nlohmann::json& can = sh["can"];
  EXPECT_LE(can["actuator_frames"].get<long>(), 5 * events);
  EXPECT_EQ(can["by_actuator"], sc["can"]["by_actuator"]);
  EXPECT_EQ(can["actuator_frames"], sc["can"]["actuator_frames"]);
  EXPECT_EQ(can["keepalive_frames"], sc["can"]["keepalive_frames"]);
  EXPECT_EQ(can["sensor_frames"], 3 * steps);
  EXPECT_EQ(can["periodic_baseline"]["actuator_frames"], 5 * steps);
  EXPECT_GT(can["bus_load_percent"].get<double>(), 0.0);
  // Every frame accounted: what the firmware named arrived, nothing foreign or unknown on the bus.
  EXPECT_EQ(can["accounting"]["firmware_to_simulator"]["sent"], can["accounting"]["firmware_to_simulator"]["received"]);
  EXPECT_EQ(can["accounting"]["firmware_to_simulator"]["lost_on_bus"], 0);
  EXPECT_EQ(can["accounting"]["simulator_to_firmware"]["missing_at_firmware"], 0);
  EXPECT_EQ(can["accounting"]["unknown_received"], 0);
  const std::string log = slurp(h + "/candump.log");
  EXPECT_TRUE(std::regex_search(log, std::regex(R"(\(\d{10}\.\d{6}\) vcan0 0A0#[0-9A-F]{10}\n)")));
  EXPECT_TRUE(std::regex_search(log, std::regex(R"(\(\d{10}\.\d{6}\) vcan0 110#[0-9A-F]{16}\n)")));
}

TEST(Hil, LockstepWithARealSensorMatchesTheInProcessRunExactly) {
  REQUIRE_VCAN();
  // The mems sensor suite (noise, bias walk, INS error, quantisation, latency, jitter) on the simulator's
  // side, its declaration (sensing.*) and the minimum inter-event time on svfc's: the same trace as in-process,
  // and the same candump log (`svsim run --codec --candump`) but for its timestamps' epoch.
  const std::string h = dir("mems_lockstep"), c = dir("mems_codec");
  const std::vector<std::string> common{"--scenario", "pitch-sine", "--profile", "flyable", "--actuator", "servo",
                                        "--duration", "1", "--set", "sensor.preset=mems", "--set",
                                        "trigger.min_interval_s=0.01", "--quiet"};
  std::vector<std::string> hil{"svsim", "hil", "--firmware", kFirmware, "--out-dir", h};
  std::vector<std::string> run{"svsim", "run", "--codec", "--candump", "--out-dir", c};
  hil.insert(hil.end(), common.begin(), common.end());
  run.insert(run.end(), common.begin(), common.end());
  ASSERT_EQ(cli(hil), 0);
  ASSERT_EQ(cli(run), 0);
  const std::string th = slurp(h + "/trace.csv"), tc = slurp(c + "/trace.csv");
  ASSERT_GT(th.size(), 1000u);
  EXPECT_TRUE(th == tc) << "the lockstep trace over vcan differs from the in-process codec run";
  const nlohmann::json sh = load(h + "/summary.json"), sc = load(c + "/summary.json");
  for (const char* k : {"events", "steps", "trigger_ratio", "inter_event_s"}) EXPECT_EQ(sh[k], sc[k]) << k;
  EXPECT_GE(sh["inter_event_s"]["min"].get<double>(), 0.01 - 1e-9);
  // The logs: line for line the same frames in the same order; each timestamp (sec.usec) the in-process one
  // plus the lockstep run's start epoch, a whole second (both stamp the simulated time of the step).
  std::istringstream lh(slurp(h + "/candump.log")), lc(slurp(c + "/candump.log"));
  long lines = 0, epoch_s = -1;
  for (std::string a, b; std::getline(lh, a);) {
    ASSERT_TRUE(static_cast<bool>(std::getline(lc, b))) << "the in-process log ends at line " << lines;
    const std::size_t ca = a.find(')'), cb = b.find(')');
    ASSERT_TRUE(ca != std::string::npos && cb != std::string::npos && a.size() > 12 && b.size() > 12) << lines;
    EXPECT_EQ(a.substr(ca), b.substr(cb)) << "line " << lines;
    const long sa = std::stol(a.substr(1, a.find('.') - 1)), sb = std::stol(b.substr(1, b.find('.') - 1));
    EXPECT_EQ(a.substr(a.find('.'), 7), b.substr(b.find('.'), 7)) << "the microseconds of line " << lines;
    if (epoch_s < 0) epoch_s = sa - sb;
    EXPECT_EQ(sa - sb, epoch_s) << "line " << lines;
    ++lines;
  }
  std::string rest;
  EXPECT_FALSE(static_cast<bool>(std::getline(lc, rest))) << "the in-process log is longer";
  EXPECT_GT(lines, 3000) << "1 s: 3000 sensor frames at least";
}

TEST(Hil, ThePredictedHoldOverVcanIsTheInProcessRunExactly) {
  REQUIRE_VCAN();
  // The predicted hold's curves as ACT_CRV frames (hal/can/protocol.hpp) between svfc and the simulator's
  // actuator nodes, with the real-sensors configuration file (svsim hands its keys to svfc): the same trace as
  // in-process and a log of curves only, 0x0A8-0x0AC, no ACT_CMD, most of them on the fine grid (flag bit 5).
  const std::string h = dir("curve_lockstep"), c = dir("curve_codec");
  const std::vector<std::string> common{
      "--scenario", "pitch-sine",
      "--profile",  "flyable",
      "--actuator", "servo",
      "--duration", "1",
      "--config",   std::string(SVFC_SOURCE_DIR) + "/profiles/overlays/real-sensors.toml",
      "--set",      "sensor.preset=mems",
      "--quiet"};
  std::vector<std::string> hil{"svsim", "hil", "--firmware", kFirmware, "--out-dir", h};
  std::vector<std::string> run{"svsim", "run", "--codec", "--out-dir", c};
  hil.insert(hil.end(), common.begin(), common.end());
  run.insert(run.end(), common.begin(), common.end());
  ASSERT_EQ(cli(hil), 0);
  ASSERT_EQ(cli(run), 0);
  const std::string th = slurp(h + "/trace.csv");
  ASSERT_GT(th.size(), 1000u);
  EXPECT_TRUE(th == slurp(c + "/trace.csv")) << "the lockstep trace over vcan differs from the in-process codec run";
  std::istringstream log(slurp(h + "/candump.log"));
  long curves = 0, commands = 0, fine = 0;
  for (std::string line; std::getline(log, line);) {
    const std::size_t at = line.find(" vcan0 ");
    ASSERT_NE(at, std::string::npos) << line;
    const std::string id = line.substr(at + 7, 3);
    if (id >= "0A8" && id <= "0AC") {
      ++curves;
      // candump -l: "ID#DATA", byte 1 (the flags and counter) at hex digits 2-3 of the data
      const std::size_t hash = line.find('#', at);
      ASSERT_NE(hash, std::string::npos) << line;
      if ((std::stoul(line.substr(hash + 3, 2), nullptr, 16) & 0x20U) != 0U) ++fine;
    }
    if (id >= "0A0" && id <= "0A4") ++commands;
  }
  EXPECT_GT(curves, 50);
  EXPECT_GT(2 * fine, curves) << "the usual curve fits the fine grid";
  EXPECT_EQ(commands, 0) << "under the predicted hold every frame to an actuator is an ACT_CRV";
}

TEST(Hil, SpinningLockstepIsTheBlockingRunExactly) {
  // --spin changes only how each side waits for the other's side-channel message (polling before blocking):
  // every trace and every count must be those of the blocking run, also with frames lost on the bus. It needs
  // 2 CPUs (refused on one), so it runs in a 2-vCPU VM: ctest --preset hil-2cpu (scripts/test.sh).
  REQUIRE_VCAN();
  cpu_set_t set;
  CPU_ZERO(&set);
  ASSERT_EQ(sched_getaffinity(0, sizeof set, &set), 0);
  ASSERT_GE(CPU_COUNT(&set), 2) << "--spin needs 2 CPUs: run through scripts/vcan-vm.sh --cpus 2 (preset hil-2cpu)";
  const std::vector<std::vector<std::string>> cases = {
      {"--scenario", "paper-4.1", "--duration", "3"},
      {"--scenario", "pitch-sine", "--profile", "flyable", "--actuator", "servo", "--duration", "2", "--fault",
       "loss:dir=sensor,p=0.05", "--fault", "loss:dir=actuator,p=0.05"}};
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const std::string a = dir("blocking" + std::to_string(i)), b = dir("spinning" + std::to_string(i));
    std::vector<std::string> blocking = {"svsim", "hil", "--firmware", kFirmware, "--quiet", "--no-candump"};
    blocking.insert(blocking.end(), cases[i].begin(), cases[i].end());
    std::vector<std::string> spinning = blocking;
    blocking.insert(blocking.end(), {"--out-dir", a});
    spinning.insert(spinning.end(), {"--out-dir", b, "--spin"});
    ASSERT_EQ(cli(blocking), 0) << i;
    ASSERT_EQ(cli(spinning), 0) << i;
    const std::string ta = slurp(a + "/trace.csv");
    ASSERT_GT(ta.size(), 1000u);
    EXPECT_TRUE(ta == slurp(b + "/trace.csv")) << "case " << i << ": the spinning run's trace differs";
    const nlohmann::json sa = load(a + "/summary.json"), sb = load(b + "/summary.json");
    for (const char* k : {"events", "steps", "rms_error_after_1s"}) EXPECT_EQ(sa[k], sb[k]) << i << ' ' << k;
    for (const char* k : {"actuator_frames", "keepalive_frames", "sensor_frames", "by_actuator", "accounting"}) {
      EXPECT_EQ(sa["can"][k], sb["can"][k]) << i << ' ' << k;
    }
  }
}

TEST(Hil, LockstepInFloatMatchesTheInProcessFloatRun) {
  REQUIRE_VCAN();
  const std::string h = dir("lockstep_f"), c = dir("codec_f");
  ASSERT_EQ(
      cli({"svsim", "hil", "--scalar", "float", "--duration", "1", "--firmware", kFirmware, "--out-dir", h, "--quiet"}),
      0);
  ASSERT_EQ(cli({"svsim", "run", "--codec", "--scalar", "float", "--duration", "1", "--out-dir", c, "--quiet"}), 0);
  EXPECT_TRUE(slurp(h + "/trace.csv") == slurp(c + "/trace.csv")) << "the board arithmetic over the bus differs";
}

TEST(Hil, CustomVehicleParametersReachTheFirmware) {
  REQUIRE_VCAN();
  // A custom inertia (no named set) and a changed gain: both processes must run the same controller.
  const std::string h = dir("custom_h"), c = dir("custom_c");
  const std::vector<std::string> sets{"--set", "vehicle.jy_kg_m2=4.2", "--set", "controller.p=100,90,110"};
  std::vector<std::string> hil{"svsim", "hil", "--duration", "0.5", "--firmware", kFirmware, "--out-dir", h, "--quiet"};
  std::vector<std::string> run{"svsim", "run", "--codec", "--duration", "0.5", "--out-dir", c, "--quiet"};
  hil.insert(hil.end(), sets.begin(), sets.end());
  run.insert(run.end(), sets.begin(), sets.end());
  ASSERT_EQ(cli(hil), 0);
  ASSERT_EQ(cli(run), 0);
  EXPECT_TRUE(slurp(h + "/trace.csv") == slurp(c + "/trace.csv"));
}

TEST(Hil, ActuatorFeedbackOverTheBusMatchesTheInProcessRun) {
  REQUIRE_VCAN();
  // Position reports every 2 ms from each actuator node, used by the firmware, with servos slower than the
  // firmware's model (60 ms lag against 20 ms): the reports travel the bus and change the loop exactly as the
  // in-process codec run says.
  const std::string h = dir("fb_h"), c = dir("fb_c");
  const std::vector<std::string> sets{"--scenario", "pitch-sine",
                                      "--profile",  "flyable",
                                      "--actuator", "servo",
                                      "--duration", "0.5",
                                      "--set",      "actuator.feedback_ms=2",
                                      "--set",      "node.actuator_feedback=on",
                                      "--set",      "actuator.fin.lag_s=0.06"};
  std::vector<std::string> hil{"svsim", "hil", "--firmware", kFirmware, "--out-dir", h, "--quiet"};
  std::vector<std::string> run{"svsim", "run", "--codec", "--out-dir", c, "--quiet"};
  hil.insert(hil.end(), sets.begin(), sets.end());
  run.insert(run.end(), sets.begin(), sets.end());
  ASSERT_EQ(cli(hil), 0);
  ASSERT_EQ(cli(run), 0);
  EXPECT_TRUE(slurp(h + "/trace.csv") == slurp(c + "/trace.csv")) << "feedback over vcan differs from in-process";
  const nlohmann::json sh = load(h + "/summary.json");
  // 500 steps, a report from each of 5 nodes every 2nd step (k = 0, 2, ..., 498): 250 x 5.
  EXPECT_EQ(sh["can"]["feedback_frames"], 1250);
  EXPECT_EQ(sh["can"]["frames_by_id"]["0x0B3"]["frames"], 250);
  EXPECT_EQ(sh["can"]["accounting"]["simulator_to_firmware"]["missing_at_firmware"], 0);
  EXPECT_TRUE(std::regex_search(slurp(h + "/candump.log"), std::regex(R"(\) vcan0 0B[0-4]#[0-9A-F]{10}\n)")));
}

TEST(Hil, EveryTrafficOptionOverTheBusMatchesTheInProcessRun) {
  REQUIRE_VCAN();
  // The traffic options reach svfc as keys and change what goes on the bus; for each, the lockstep run over
  // vcan must be the in-process codec run, byte for byte: the actuator-space trigger with a 10 LSB deadband,
  // the effect-space trigger with a 30 LSB deadband on a CAN FD bus, and the paper's trigger with no deadband
  // (every actuator on every event). The flyable profile with the servo model, 0.3 s each.
  const std::vector<std::vector<std::string>> variants{
      {"--set", "trigger.space=actuator", "--set", "node.deadband_lsb=10"},
      {"--set", "trigger.space=effect", "--set", "node.deadband_lsb=30", "--can-fd"},
      {"--set", "trigger.space=tau", "--set", "node.deadband_lsb=0"}};
  int n = 0;
  for (const std::vector<std::string>& v : variants) {
    const std::string h = dir("opt_h" + std::to_string(n)), c = dir("opt_c" + std::to_string(n));
    ++n;
    std::vector<std::string> hil{"svsim",      "hil",   "--scenario", "pitch-sine", "--profile",  "flyable",
                                 "--actuator", "servo", "--duration", "0.3",        "--firmware", kFirmware,
                                 "--out-dir",  h,       "--quiet"};
    std::vector<std::string> run{"svsim",   "run",        "--codec", "--scenario", "pitch-sine", "--profile",
                                 "flyable", "--actuator", "servo",   "--duration", "0.3",        "--out-dir",
                                 c,         "--quiet"};
    hil.insert(hil.end(), v.begin(), v.end());
    run.insert(run.end(), v.begin(), v.end());
    ASSERT_EQ(cli(hil), 0) << n;
    ASSERT_EQ(cli(run), 0) << n;
    EXPECT_TRUE(slurp(h + "/trace.csv") == slurp(c + "/trace.csv")) << "variant " << n << " differs over vcan";
    const nlohmann::json sh = load(h + "/summary.json"), sc = load(c + "/summary.json");
    EXPECT_EQ(sh["can"]["by_actuator"], sc["can"]["by_actuator"]) << n;
  }
}

/// One line of a candump -l log, parsed here on its own terms (can-utils' format, not our writer's code):
/// `(sec.usec) IFACE ID#DATA` or, CAN FD, `ID##FDATA` with F the flags nibble (1 = BRS).
struct LoggedFrame {
  std::uint32_t id = 0;
  bool fd = false, brs = false;
  std::vector<std::uint8_t> data;
};
std::vector<LoggedFrame> parse_candump(const std::string& text) {
  std::vector<LoggedFrame> out;
  const std::regex line(R"(\(\d+\.\d{6}\) vcan0 ([0-9A-F]{3})#(#([0-9A-F]))?([0-9A-F]*))");
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) {
    std::smatch m;
    if (!std::regex_match(l, m, line)) {
      ADD_FAILURE() << "not a candump line: " << l;
      continue;
    }
    LoggedFrame f;
    f.id = static_cast<std::uint32_t>(std::stoul(m[1], nullptr, 16));
    f.fd = m[2].matched;
    f.brs = f.fd && (std::stoul(m[3], nullptr, 16) & 1U) != 0;
    const std::string hex = m[4];
    for (std::size_t i = 0; i + 1 < hex.size(); i += 2) {
      f.data.push_back(static_cast<std::uint8_t>(std::stoul(hex.substr(i, 2), nullptr, 16)));
    }
    out.push_back(f);
  }
  return out;
}

// A sensor outage shorter than the status period reaches the log: flyable pitch-sine, the samples of steps
// 1000-1049 silenced (--fault silence:at=1,for=0.05: t in [1, 1.05)). The last sample is step 999's, so with
// the profile's node.sensor_timeout_ms = 5 the firmware coasts from step 1005 (1005 - 999 > 5) and is normal
// again at step 1050, when samples return; both lie between the status grid's steps 1000 and 1100. FC_STATUS
// goes out on the grid (steps 0, 100, ..., 1900: 20 frames) and at each mode change (1005 coasting, 1050
// normal): 22 frames, whose modes in the log read normal, coasting (exactly one frame), normal.
TEST(Hil, AnOutageShorterThanTheStatusPeriodReachesTheLog) {
  REQUIRE_VCAN();
  const std::string h = dir("outage_log");
  ASSERT_EQ(cli({"svsim", "hil", "--scenario", "pitch-sine", "--profile", "flyable", "--duration", "2", "--fault",
                 "silence:at=1,for=0.05", "--firmware", kFirmware, "--out-dir", h, "--quiet"}),
            0);
  std::vector<unsigned> modes;
  for (const LoggedFrame& l : parse_candump(slurp(h + "/candump.log"))) {
    if (l.id != svfc::hal::can::kFirmwareStatusId) continue;
    svfc::hal::CanFrame f;
    f.id = l.id;
    f.len = static_cast<std::uint8_t>(l.data.size());
    std::copy(l.data.begin(), l.data.end(), f.data.begin());
    svfc::hal::can::FirmwareStatus st;
    std::uint8_t ctr = 0;
    ASSERT_EQ(svfc::hal::can::decode(f, st, ctr), svfc::Status::ok);
    modes.push_back((st.mode & svfc::hal::can::kModeNodeMask) >> svfc::hal::can::kModeNodeShift);
  }
  EXPECT_EQ(modes.size(), 22u);
  std::vector<unsigned> episodes;
  for (const unsigned m : modes) {
    if (episodes.empty() || episodes.back() != m) episodes.push_back(m);
  }
  constexpr unsigned kNormal = 0, kCoasting = 3;  // FC_STATUS.Mode bits 3-4 (protocol.hpp, the DBC's NodeMode)
  EXPECT_EQ(episodes, (std::vector<unsigned>{kNormal, kCoasting, kNormal}));
  EXPECT_EQ(std::count(modes.begin(), modes.end(), kCoasting), 1);
}

TEST(Hil, CanFdLockstepMatchesTheInProcessFdRunAndItsLogReplays) {
  REQUIRE_VCAN();
  // The sample as one SENS_SAMPLE_FD frame over vcan0 (FD MTU): the lockstep trace is the in-process FD codec
  // run's, which is the classic run's (same fields and resolution); one sensor frame per step.
  const std::string h = dir("fd_h"), c = dir("fd_c"), k = dir("fd_classic");
  ASSERT_EQ(cli({"svsim", "hil", "--can-fd", "--duration", "0.3", "--firmware", kFirmware, "--out-dir", h, "--quiet"}),
            0);
  ASSERT_EQ(cli({"svsim", "run", "--codec", "--can-fd", "--duration", "0.3", "--out-dir", c, "--quiet"}), 0);
  ASSERT_EQ(cli({"svsim", "run", "--codec", "--duration", "0.3", "--out-dir", k, "--quiet"}), 0);
  const std::string th = slurp(h + "/trace.csv");
  EXPECT_TRUE(th == slurp(c + "/trace.csv")) << "the FD lockstep trace differs from the in-process FD run";
  EXPECT_TRUE(th == slurp(k + "/trace.csv")) << "the FD sample changed what the firmware measured";
  const nlohmann::json sh = load(h + "/summary.json"), sc = load(c + "/summary.json");
  EXPECT_EQ(sh["can"]["sensor_frames"], 300);
  EXPECT_EQ(sh["can"]["fd_frames"], 300);
  EXPECT_EQ(sh["can"]["frames_by_id"]["0x113"]["frames"], 300);
  EXPECT_EQ(sh["can"]["bits"], sc["can"]["bits"]) << "the same frames, the same wire bits";
  EXPECT_EQ(sh["can"]["accounting"]["simulator_to_firmware"]["missing_at_firmware"], 0);

  // The log replays with can-utils' canplayer onto vcan0 (FD frames need the FD MTU, which canplayer checks):
  // a socket opened for FD frames receives exactly the logged frames, in order, FD flags and bytes included.
  const std::vector<LoggedFrame> logged = parse_candump(slurp(h + "/candump.log"));
  ASSERT_GT(logged.size(), 300u);
  // The receiver: a raw CAN socket of this test's own (not the HAL under test) with a receive buffer large
  // enough for the whole log (SO_RCVBUFFORCE: the VM runs as root), read after canplayer has finished, so
  // that a slow or loaded machine cannot drop a frame on the receiving side.
  const int sock = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  ASSERT_GE(sock, 0);
  const int on = 1, big = 64 << 20;
  ASSERT_EQ(::setsockopt(sock, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on), 0);
  ASSERT_EQ(::setsockopt(sock, SOL_SOCKET, SO_RCVBUFFORCE, &big, sizeof big), 0);
  ifreq ifr{};
  std::strcpy(ifr.ifr_name, "vcan0");
  ASSERT_EQ(::ioctl(sock, SIOCGIFINDEX, &ifr), 0);
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  ASSERT_EQ(::bind(sock, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  const int rc = std::system(("canplayer -t -I " + h + "/candump.log").c_str());
  std::vector<svfc::hal::CanFrame> got;
  for (canfd_frame raw{};; raw = canfd_frame{}) {
    const ssize_t n = ::recv(sock, &raw, sizeof raw, MSG_DONTWAIT);
    if (n <= 0) break;
    svfc::hal::CanFrame f;
    f.id = raw.can_id & CAN_SFF_MASK;
    f.len = raw.len;
    f.fd = n == static_cast<ssize_t>(CANFD_MTU);  // the read's size tells the format
    f.brs = f.fd && (raw.flags & CANFD_BRS) != 0;
    std::memcpy(f.data.data(), raw.data, raw.len);
    got.push_back(f);
  }
  ::close(sock);
  ASSERT_EQ(rc, 0) << "canplayer failed (can-utils installed? scripts/setup.sh vm)";
  ASSERT_EQ(got.size(), logged.size());
  std::size_t fd_seen = 0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(got[i].id, logged[i].id) << i;
    ASSERT_EQ(got[i].fd, logged[i].fd) << i;
    ASSERT_EQ(got[i].brs, logged[i].brs) << i;
    ASSERT_EQ(static_cast<std::size_t>(got[i].len), logged[i].data.size()) << i;
    for (std::size_t b = 0; b < logged[i].data.size(); ++b) ASSERT_EQ(got[i].data[b], logged[i].data[b]) << i;
    if (got[i].fd) ++fd_seen;
  }
  EXPECT_EQ(fd_seen, 300u);
}

TEST(Hil, MalformedFramesAreRejectedAndCountedAndChangeNothing) {
  REQUIRE_VCAN();
  const std::string clean = dir("clean"), dirty = dir("dirty");
  ASSERT_EQ(cli({"svsim", "hil", "--duration", "2", "--firmware", kFirmware, "--out-dir", clean, "--quiet"}), 0);
  ASSERT_EQ(cli({"svsim", "hil", "--duration", "2", "--firmware", kFirmware, "--inject-every", "7", "--out-dir", dirty,
                 "--quiet"}),
            0);
  const nlohmann::json can = load(dirty + "/summary.json")["can"];
  // 2 s at 1 kHz, one frame every 7 steps from step 7: 285 frames, the six kinds in turn.
  EXPECT_EQ(can["injected_malformed"], 285);
  // Each actuator-ID kind was rejected by the actuator nodes under its own reason (the kinds 0, 1, 2 and 4 of
  // the cycle of six: 48 each, the cycle starting at the first injection) ...
  const nlohmann::json& rej = can["actuator_nodes"]["rejected"];
  EXPECT_EQ(rej["bad_length"], 48);
  EXPECT_EQ(rej["bad_crc"], 48);
  EXPECT_EQ(rej["bad_counter"], 48);
  EXPECT_EQ(rej["value_not_available"], 47);
  EXPECT_EQ(can["actuator_nodes"]["rejected_total"], 48 + 48 + 48 + 47);
  // ... and the firmware rejected every one: the four actuator-ID kinds (48 + 48 + 48 + 47) as spoofed (frames
  // on its own command IDs), the unknown IDs and the corrupted sensor frames (47 + 47).
  EXPECT_EQ(can["accounting"]["simulator_to_firmware"]["firmware_rejected"], 191 + 47 + 47);
  // The corrupted sensor frames reach the simulator too, on the sensor node's own IDs: spoofed there.
  EXPECT_EQ(can["sensor_node"]["spoofed"], 47);
  // FC_STATUS: the periodic frames at steps 0, 100, ..., 1900 and one raised at the first intrusion (step 7,
  // kind 0); every period after the first has spoofed frames, so all but step 0's carry the flag: 1 + 19.
  EXPECT_EQ(can["firmware_intrusion_status_frames"], 20);
  EXPECT_EQ(can["accounting"]["foreign"]["sent"], 285);
  EXPECT_EQ(can["accounting"]["foreign"]["received"], 285);
  // The tracking is unaffected: the trace is identical to the clean run's.
  EXPECT_TRUE(slurp(clean + "/trace.csv") == slurp(dirty + "/trace.csv"));
}

// A flood at vcan's full rate (can-utils' cangen with no gap: random IDs, lengths and payloads, as fast as the
// kernel takes them) during a lockstep run and a realtime run. Both end on their own with exit 0: every
// drain has a budget and every wait its deadline, checked whatever the queues hold. The flood shows in the
// counters (frames lost to the receive queues' overflow, drains cut at their budget, the firmware's
// rejections and intrusion alarms) and every firmware frame is accounted as received or lost.
struct Flood {
  pid_t pid = -1;
  Flood() {
    pid = ::fork();
    if (pid == 0) {
      ::execlp("cangen", "cangen", "vcan0", "-g", "0", "-p", "10", static_cast<char*>(nullptr));
      ::_exit(127);
    }
    ::usleep(300000);  // let it reach full rate
  }
  ~Flood() {
    if (pid > 0) {
      ::kill(pid, SIGTERM);
      ::waitpid(pid, nullptr, 0);
    }
  }
  bool running() const { return pid > 0 && ::waitpid(pid, nullptr, WNOHANG) == 0; }
};

TEST(Hil, AFullRateFloodIsSurvivedWithinTheTimeoutsAndCounted) {
  REQUIRE_VCAN();
  const std::string lock = dir("flood_lockstep"), real = dir("flood_realtime");
  Flood flood;
  ASSERT_TRUE(flood.running()) << "cangen (can-utils) must be on the PATH: scripts/setup.sh installs it";
  ASSERT_EQ(cli({"svsim", "hil", "--duration", "0.2", "--grace", "0.05", "--firmware", kFirmware, "--out-dir", lock,
                 "--quiet"}),
            0);
  ASSERT_EQ(cli({"svsim", "hil", "--timing", "realtime", "--duration", "0.5", "--firmware", kFirmware, "--out-dir",
                 real, "--quiet"}),
            0);
  ASSERT_TRUE(flood.running()) << "the flood lasted both runs";
  for (const std::string& d : {lock, real}) {
    SCOPED_TRACE(d);
    const nlohmann::json can = load(d + "/summary.json")["can"];
    const long overflow = can["simulator_bus"]["rx_overflow"].get<long>();
    EXPECT_GT(overflow + can["drain_budget_hits"].get<long>(), 0) << "the flood must show in the counters";
    EXPECT_GT(can["accounting"]["unknown_received"].get<long>(), 1000) << "strangers' frames received";
  }
  const nlohmann::json acc = load(lock + "/summary.json")["can"]["accounting"]["firmware_to_simulator"];
  EXPECT_EQ(acc["sent"].get<long>(), acc["received"].get<long>() + acc["lost_on_bus"].get<long>() -
                                          acc["late"].get<long>());
  EXPECT_GT(load(lock + "/summary.json")["can"]["accounting"]["simulator_to_firmware"]["firmware_rejected"].get<long>(),
            1000);
}

// The paper's gains with real servos diverge on pitch-sine (docs/flight.md). Over vcan, in lockstep, the run
// exits 3 with a summary of how it ended, and svfc is told the run has ended (the end message): it does not
// report a simulator that died. svfc's stderr is this process's, captured here.
TEST(Hil, ADivergedLockstepRunEndsTheFirmwareCleanlyAndLeavesASummary) {
  REQUIRE_VCAN();
  const std::string d = dir("diverged");
  ::testing::internal::CaptureStderr();
  const int rc = cli({"svsim", "hil", "--scenario", "pitch-sine", "--actuator", "servo", "--duration", "3",
                      "--firmware", kFirmware, "--out-dir", d, "--quiet", "--no-candump"});
  const std::string err = ::testing::internal::GetCapturedStderr();
  ASSERT_EQ(rc, kExitDiverged) << err;
  EXPECT_EQ(err.find("the simulator died"), std::string::npos) << err;
  EXPECT_NE(err.find("simulation diverged at t = "), std::string::npos) << err;
  const nlohmann::json js = load(d + "/summary.json");
  EXPECT_EQ(js["outcome"], "diverged");
  EXPECT_GT(js["t_diverged_s"].get<double>(), 0.0);
}

// Half a second without the sensor node (its frames silenced for 1.5 <= t < 2.0 s: the samples of the 500 steps
// 1500..1999) is flown on the firmware's prediction. The first sample after the gap continues no alive counter
// (its counter is 501 mod 16 = 5 past the last one accepted), so the receiver refuses it and resynchronises on
// the next (SequenceCheck::kResyncFrames = 2): 500 + 1 = 501 steps without a new sample. The first 5 of them
// re-use the last sample (the flyable profile's node.sensor_timeout_ms, 5 ms at 1 kHz), the other 496 coast;
// none is held and none reaches failsafe, and the roll and pitch RMS against the flyable reference after 1 s stay
// below 0.1 deg (the bound docs/reliability.md 6 states for a flown-through outage). The same outage without coasting
// (node.coast_ms = 0: hold, then failsafe with neutral surfaces) loses the vehicle.
TEST(Hil, ASensorOutageOfHalfASecondIsFlownOnThePrediction) {
  REQUIRE_VCAN();
  const std::string a = dir("outage_coast"), b = dir("outage_hold");
  const std::vector<std::string> base{"svsim", "hil", "--scenario", "pitch-sine", "--profile", "flyable",
                                      "--actuator", "servo", "--duration", "3", "--fault", "silence:at=1.5,for=0.5",
                                      "--firmware", kFirmware, "--quiet", "--no-candump"};
  std::vector<std::string> coast = base, hold = base;
  coast.insert(coast.end(), {"--out-dir", a});
  hold.insert(hold.end(), {"--set", "node.coast_ms=0", "--out-dir", b});
  ASSERT_EQ(cli(coast), 0);
  const nlohmann::json js = load(a + "/summary.json");
  EXPECT_EQ(js["coasting_steps"], 500 + svfc::hal::can::SequenceCheck::kResyncFrames - 1 - 5);
  EXPECT_EQ(js["held_steps"].size(), 0u) << js["held_steps"].dump();
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_LT(js["rms_error_flyable_after_1s"][i].get<double>(), 0.1 * std::numbers::pi / 180.0) << i;
  }
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(cli(hold), kExitDiverged);
  (void)::testing::internal::GetCapturedStderr();
}

// A dead cavitator node (it reports nothing and its surface stays where it was) at 1 s: with the flyable
// profile's failure detection (reports every 10 ms, 30 ms of silence) the firmware flies on the fins around it
// and FC_STATUS says so; without it the vehicle diverges. A cavitator stuck at neutral (its node still reporting) is found by
// its reports against the servo model and flown around too.
TEST(Hil, AFailedCavitatorIsFoundAndFlownAround) {
  REQUIRE_VCAN();
  const std::string a = dir("cav_dead_found"), b = dir("cav_dead_unknown"), c = dir("cav_stuck_found");
  const std::vector<std::string> base{"svsim",      "hil",     "--scenario", "pitch-sine",
                                      "--profile",  "flyable", "--actuator", "servo",
                                      "--duration", "3",       "--set",      "actuator.feedback_ms=10",
                                      "--firmware", kFirmware, "--quiet",    "--no-candump"};
  std::vector<std::string> found = base, unknown = base, stuck = base;
  found.insert(found.end(), {"--fault", "death:node=0,at=1", "--out-dir", a});
  unknown.insert(unknown.end(), {"--set", "node.actuator_fault_ms=0", "--fault", "death:node=0,at=1", "--out-dir", b});
  stuck.insert(stuck.end(), {"--fault", "stuck:node=0,at=1,pos=neutral", "--out-dir", c});
  for (const auto& [cmd, d] : {std::pair{found, a}, std::pair{stuck, c}}) {
    ASSERT_EQ(cli(cmd), 0) << d;
    const nlohmann::json js = load(d + "/summary.json");
    EXPECT_EQ(js["can"]["firmware_failed_actuator"]["last_status"], "cavitator") << d;
    // Found within the fault time and two report periods; FC_STATUS goes out every 100 ms.
    const double first = js["can"]["firmware_failed_actuator"]["first_reported_s"].get<double>();
    EXPECT_GE(first, 1.0) << d;
    EXPECT_LE(first, 1.0 + 0.03 + 0.02 + 0.1 + 1e-9) << d;
    for (std::size_t i = 0; i < 2; ++i) {
      EXPECT_LT(js["rms_error_flyable_after_1s"][i].get<double>(), 0.1 * std::numbers::pi / 180.0) << d << " " << i;
    }
  }
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(cli(unknown), kExitDiverged);
  (void)::testing::internal::GetCapturedStderr();
}

TEST(Hil, KeepaliveBoundsSilenceAndNodesGoNeutralWithoutIt) {
  REQUIRE_VCAN();
  // A large trigger threshold makes the firmware silent after t = 0: the keepalive must carry the held
  // command (no timeout); with the keepalive slower than the nodes' timeout they go to neutral.
  const std::string a = dir("keepalive"), b = dir("timeout");
  ASSERT_EQ(
      cli({"svsim", "hil", "--duration", "1", "--set", "trigger.g_et=1e6", "--set", "controller.chi1=0.0111",
           "--firmware", kFirmware, "--keepalive-ms", "50", "--actuator-timeout-ms", "150", "--out-dir", a, "--quiet"}),
      0);
  const nlohmann::json sa = load(a + "/summary.json");
  EXPECT_EQ(sa["events"], 1);
  // One event at t = 0, then a keepalive of all five every 50 ms: at steps 50, 100, ..., 950 (19 of them).
  EXPECT_EQ(sa["can"]["keepalive_frames"], 5 * 19);
  EXPECT_EQ(sa["can"]["actuator_nodes"]["timeouts_to_neutral"], 0);
  ASSERT_EQ(cli({"svsim", "hil", "--duration", "1", "--set", "trigger.g_et=1e6", "--set", "controller.chi1=0.0111",
                 "--firmware", kFirmware, "--keepalive-ms", "400", "--actuator-timeout-ms", "150", "--out-dir", b,
                 "--quiet"}),
            0);
  EXPECT_GT(load(b + "/summary.json")["can"]["actuator_nodes"]["timeouts_to_neutral"].get<int>(), 0);
}

TEST(Hil, RealtimeRunsAndReportsJitter) {
  REQUIRE_VCAN();
  // From the scenario's own initial condition (roll 0.1 rad off the reference) with the flyable profile, the
  // servo model and the mems sensor suite (docs/sensing.md), on wall clocks, svfc at SCHED_FIFO and svsim at
  // nice -20 as on a realtime bench (--rt-priority):
  // the firmware paced by the samples (docs/model.md 5.6), the machinery reported (jitter, watchdog steps),
  // and the vehicle tracks. The bounds: lockstep tracks this case to about 0.01 deg RMS per axis; realtime in
  // the emulated VM is limited by the emulator and the host's load (the simulator's step misses its 1 ms
  // deadline on most steps, so commands reach the plant a period late): 0.003-0.2 deg RMS with the host
  // otherwise idle, about 1 run in 40 lost; beside a compiler on the host's other core up to 0.9 deg median,
  // 7 runs in 40 lost (docs/reliability.md 4). So this test needs a host that runs nothing else. The
  // pacing itself (each sample controlled at its own time: a 0.14 s clock offset gives 0.57 deg) is pinned by
  // tests/firmware/pacer_test.cpp; here the median of the per-step error is held to 1 deg and the RMS to
  // 3 deg, which separates a disturbed vehicle from a lost one (tens of degrees). The median because a host
  // stall that puts the firmware in failsafe for tens of steps spoils few of the 1000 settled steps.
  const std::string d = dir("realtime");
  ASSERT_EQ(
      cli({"svsim",      "hil",   "--timing",   "realtime",      "--scenario", "pitch-sine", "--profile",  "flyable",
           "--actuator", "servo", "--dynamics", "attitude-only", "--duration", "2",          "--firmware", kFirmware,
           "--out-dir",  d,       "--quiet",    "--rt-priority", "--set",     "sensor.preset=mems"}),
      0);
  const nlohmann::json s = load(d + "/summary.json");
  EXPECT_GT(s["events"].get<int>(), 5);
  EXPECT_EQ(s["steps"], 2000);
  constexpr double kMedianBoundRad = 1.0 * std::numbers::pi / 180.0;
  constexpr double kLostRad = 3.0 * std::numbers::pi / 180.0;
  const std::array<double, 3> median = median_abs_error_after_1s(d + "/trace.csv");
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_LT(median[i], kMedianBoundRad) << "axis " << i;
    EXPECT_LT(s["rms_error_after_1s"][i].get<double>(), kLostRad) << "axis " << i;
  }
  const nlohmann::json& fw = s["can"]["realtime"]["firmware"];
  ASSERT_TRUE(fw.is_object()) << s.dump(2);
  EXPECT_GE(fw["wakeup_lateness_us"]["p99"].get<double>(), fw["wakeup_lateness_us"]["median"].get<double>());
  EXPECT_GE(fw["wakeup_lateness_us"]["max"].get<double>(), fw["wakeup_lateness_us"]["p99"].get<double>());
  EXPECT_TRUE(fw.contains("deadline_misses"));
  EXPECT_GT(fw["sample_steps"].get<double>(), fw["watchdog_steps"].get<double>()) << "paced by the samples";
  EXPECT_EQ(fw["steps"].get<double>(), fw["sample_steps"].get<double>() + fw["watchdog_steps"].get<double>());
  EXPECT_TRUE(s["can"]["realtime"]["simulator_step_compute_us"].contains("median"));
  EXPECT_TRUE(s["observer_rms_error_after_1s"].is_null()) << "z2 is not observable in realtime";
}

TEST(Hil, TheWallClockLoopsAccountForEveryStep) {
  REQUIRE_VCAN();
  // The realtime loops' bookkeeping, which holds however fast the machine is (so this one also runs in the
  // coverage build, where the tracking of the test above cannot be held): every firmware step is a sample step
  // or a watchdog step, the periods cover the steps and the skipped ones, a sample step needs a sample, and the
  // simulator ran every one of its steps.
  const std::string d = dir("wallclock");
  ASSERT_EQ(cli({"svsim", "hil", "--timing", "realtime", "--scenario", "pitch-sine", "--dynamics", "attitude-only",
                 "--duration", "0.3", "--firmware", kFirmware, "--out-dir", d, "--quiet", "--no-candump"}),
            0);
  const nlohmann::json s = load(d + "/summary.json");
  EXPECT_EQ(s["steps"], 300);
  const nlohmann::json& fw = s["can"]["realtime"]["firmware"];
  ASSERT_TRUE(fw.is_object()) << s.dump(2);
  const auto n = [&fw](const char* key) { return fw[key].get<std::uint64_t>(); };
  EXPECT_EQ(n("steps"), n("sample_steps") + n("watchdog_steps"));
  EXPECT_EQ(n("periods"), n("steps") + n("periods_skipped"));
  EXPECT_GT(n("sample_steps"), 0u);
  EXPECT_LE(n("sample_steps") + n("old_samples"), n("samples")) << "a sample step needs a new sample";
  EXPECT_LE(n("deadline_misses"), n("steps"));
  EXPECT_GE(s["can"]["realtime"]["simulator_deadline_misses"].get<long>(), 0);
  EXPECT_LE(s["can"]["realtime"]["simulator_deadline_misses"].get<long>(), 300);
}

/// A key file and both epoch files in a fresh folder, as scripts/auth-provision.sh makes them.
std::string provision(const std::string& name, unsigned char first_byte) {
  const std::string d = dir(name);
  std::filesystem::create_directories(d);
  const auto write = [](const std::string& path, const std::string& content) {
    std::ofstream(path, std::ios::binary) << content;
    std::filesystem::permissions(path, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write,
                                 std::filesystem::perm_options::replace);
  };
  std::string key(16, '\0');
  for (int i = 0; i < 16; ++i) key[static_cast<std::size_t>(i)] = static_cast<char>(first_byte + 7 * i);
  write(d + "/bus.key", key);
  write(d + "/svsim.epoch", "0");
  write(d + "/svfc.epoch", "0");
  return d;
}

TEST(Hil, AuthenticatedLockstepMatchesTheInProcessAuthenticatedRunAndChangesOnlyTheBits) {
  REQUIRE_VCAN();
  const std::string keys = provision("auth_keys", 0x41);
  for (const bool fd : {false, true}) {
    const std::string h = dir(fd ? "auth_hil_fd" : "auth_hil"), c = dir(fd ? "auth_codec_fd" : "auth_codec"),
                      p = dir(fd ? "plain_codec_fd" : "plain_codec");
    std::vector<std::string> common{"--scenario", "pitch-sine", "--profile", "flyable", "--actuator",
                                    "servo",      "--duration", "1.5",       "--quiet"};
    if (fd) common.emplace_back("--can-fd");
    const auto with = [&common](std::vector<std::string> a) {
      a.insert(a.end(), common.begin(), common.end());
      return a;
    };
    ASSERT_EQ(cli(with({"svsim", "hil", "--firmware", kFirmware, "--out-dir", h, "--auth-key", keys + "/bus.key",
                        "--auth-epoch-dir", keys})),
              0);
    ASSERT_EQ(cli(with({"svsim", "run", "--codec", "--out-dir", c, "--auth-key", keys + "/bus.key", "--auth-epoch-dir",
                        keys})),
              0);
    ASSERT_EQ(cli(with({"svsim", "run", "--codec", "--out-dir", p})), 0);
    const std::string th = slurp(h + "/trace.csv");
    ASSERT_GT(th.size(), 1000u);
    EXPECT_TRUE(th == slurp(c + "/trace.csv")) << "authenticated lockstep differs from the in-process run";
    EXPECT_TRUE(th == slurp(p + "/trace.csv")) << "authentication changed the control";
    const nlohmann::json sh = load(h + "/summary.json"), sp = load(p + "/summary.json");
    const nlohmann::json& a = sh["can"]["authentication"]["nodes"];
    EXPECT_EQ(a["rejected_total"], 0) << a.dump();
    // svfc's own count (its node's and its link's rejections, in every acknowledgement): nothing refused.
    EXPECT_EQ(sh["can"]["accounting"]["simulator_to_firmware"]["firmware_rejected"], 0);
    // Every command and keepalive the nodes took came through verification; nothing was refused.
    const long taken =
        sh["can"]["actuator_nodes"]["accepted"].get<long>() + sh["can"]["actuator_nodes"]["keepalives"].get<long>();
    EXPECT_EQ(a["verified"].get<long>(), taken);
    EXPECT_EQ(sh["can"]["actuator_frames"], sp["can"]["actuator_frames"]);
    EXPECT_EQ(sh["can"]["sensor_frames"].get<long>(), (fd ? 1 : 4) * sh["steps"].get<long>())
        << "three frames and SENS_AUTH per sample (one 32-byte frame on CAN FD)";
    // Each command frame grows from 5 to 8 bytes: 24 more data bits, plus the stuff bits they bring.
    const double per_plain = sp["can"]["bits"]["actuator"].get<double>() / sp["can"]["actuator_frames"].get<double>();
    const double per_auth = sh["can"]["bits"]["actuator"].get<double>() / sh["can"]["actuator_frames"].get<double>();
    EXPECT_GT(per_auth - per_plain, 24.0);
    EXPECT_LT(per_auth - per_plain, 24.0 + 7.0);
  }
  // svfc under another key: the handshake cannot complete, and both ends say so (exit 5, the dead-peer class).
  const std::string other = provision("auth_other", 0x11);
  const std::string wrapper = dir("auth_wrapper") + ".sh";
  std::ofstream(wrapper) << "#!/bin/bash\na=(); while [ $# -gt 0 ]; do if [ \"$1\" = --auth-key ]; then a+=(--auth-key "
                         << other << "/bus.key); shift 2; else a+=(\"$1\"); shift; fi; done\nexec " << kFirmware
                         << " \"${a[@]}\"\n";
  std::filesystem::permissions(wrapper, std::filesystem::perms::owner_all, std::filesystem::perm_options::replace);
  EXPECT_EQ(cli({"svsim", "hil", "--duration", "0.5", "--firmware", wrapper, "--peer-timeout", "2", "--out-dir",
                 dir("auth_wrong"), "--auth-key", keys + "/bus.key", "--auth-epoch-dir", keys, "--quiet"}),
            kExitDeadPeer);
}

TEST(Hil, DeadPeerAndMissingInterfaceAreClearErrors) {
  REQUIRE_VCAN();
  EXPECT_EQ(
      cli({"svsim", "hil", "--duration", "0.1", "--can", "nosuchcan0", "--firmware", kFirmware, "--out-dir", dir("x")}),
      kExitBus);
  EXPECT_EQ(cli({"svsim", "hil", "--duration", "0.1", "--firmware", "/bin/false", "--peer-timeout", "2", "--out-dir",
                 dir("y")}),
            kExitDeadPeer);
}

}  // namespace
}  // namespace svsim
