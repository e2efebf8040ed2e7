// SPDX-License-Identifier: BSD-3-Clause
// Configuration: keys, values, files and cross-checks report the key and the reason.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "svsim/config/sim_config.hpp"
#include "svsim/runners/open_loop.hpp"

namespace svsim {
namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Config, DefaultsAreThePaperAndTheSwappedInertia) {
  SimConfig c{};
  finalize(c);
  EXPECT_EQ(get_setting(c, "model.inertia"), "swapped");
  EXPECT_EQ(get_setting(c, "vehicle.mass_kg"), "22");
  EXPECT_EQ(get_setting(c, "trigger.test"), "comp");
  EXPECT_EQ(c.firmware.controller.vehicle.jy_kg_m2, 3.9561);
  EXPECT_EQ(c.plant.vehicle.jy_kg_m2, 3.9561) << "the plant's vehicle is the model's unless told otherwise";
}

TEST(Config, SettingsApplyAndSwitchesWork) {
  SimConfig c{};
  apply_setting(c, "model.inertia", "as-printed");
  EXPECT_EQ(c.firmware.controller.vehicle.jx_kg_m2, 3.9561);
  EXPECT_EQ(c.firmware.controller.vehicle.jy_kg_m2, 0.0176);
  apply_assignment(c, "controller.p=1,2,3");
  EXPECT_EQ(c.firmware.controller.p[2], 3.0);
  apply_assignment(c, "controller.chi3 = 0.25");
  EXPECT_EQ(c.firmware.controller.chi3[1], 0.25);
  apply_setting(c, "model.dynamics", "attitude-only");
  EXPECT_EQ(c.plant.dynamics, Dynamics::attitude_only);
}

TEST(Config, BadKeysAndValuesNameTheKeyAndTheReason) {
  SimConfig c{};
  EXPECT_EQ(error_of([&] { apply_setting(c, "vehicle.mas_kg", "1"); }),
            "key 'vehicle.mas_kg': unknown key (svsim keys lists them all)");
  EXPECT_EQ(error_of([&] { apply_setting(c, "vehicle.mass_kg", "heavy"); }),
            "key 'vehicle.mass_kg': expected a decimal number, got 'heavy'");
  EXPECT_EQ(error_of([&] { apply_setting(c, "vehicle.mass_kg", "0x10"); }),
            "key 'vehicle.mass_kg': expected a decimal number, got '0x10'");
  EXPECT_EQ(error_of([&] { apply_setting(c, "vehicle.mass_kg", "0"); }), "key 'vehicle.mass_kg': must be > 0, got 0");
  EXPECT_EQ(error_of([&] { apply_setting(c, "vehicle.mass_kg", "nan"); }),
            "key 'vehicle.mass_kg': must be finite, got 'nan'");
  EXPECT_EQ(error_of([&] { apply_setting(c, "model.inertia", "printed"); }),
            "key 'model.inertia': expected one of swapped|as-printed, got 'printed'");
  EXPECT_EQ(error_of([&] { apply_setting(c, "controller.p", "1,2"); }),
            "key 'controller.p': expected one or three comma-separated numbers, got '1,2'");
  EXPECT_EQ(error_of([&] { apply_assignment(c, "novalue"); }), "'novalue': expected KEY=VALUE");
  // A key of blanks (a TOML quoted key ' ') is named as written (found by fuzz_config_toml).
  EXPECT_EQ(error_of([&] { apply_setting(c, " ", "2"); }), "key ' ': unknown key (svsim keys lists them all)");
  EXPECT_EQ(c.firmware.controller.vehicle.mass_kg, 22.0) << "a rejected value must leave the configuration unchanged";
}

TEST(Config, OneElementOfAListKeyIsAddressedByItsIndex) {
  SimConfig c{};
  apply_setting(c, "controller.p", "30,40,40");
  apply_setting(c, "limits.travel_rad", "0.349,0.436,0.436,0.436,0.436");
  ASSERT_EQ(get_setting(c, "trigger.g_effect"), "0.5,0.05,0.05,0.05");
  apply_setting(c, "controller.p[1]", "55");
  EXPECT_EQ(c.firmware.controller.p, (std::array<double, 3>{30.0, 55.0, 40.0})) << "the others are kept";
  apply_setting(c, " trigger.g_effect[2] ", " 1.76");
  EXPECT_EQ(c.firmware.controller.g_effect, (std::array<double, 4>{0.5, 0.05, 1.76, 0.05}));
  EXPECT_EQ(get_setting(c, "trigger.g_effect[2]"), "1.76");
  apply_assignment(c, "limits.travel_rad[4]=0.3");
  EXPECT_EQ(c.firmware.controller.limits.travel_rad[4], 0.3);
  EXPECT_EQ(c.firmware.controller.limits.travel_rad[3], 0.436);
  // Errors name the key as written; the configuration is left as it was.
  EXPECT_EQ(error_of([&] { apply_setting(c, "controller.p[3]", "1"); }),
            "key 'controller.p[3]': index 3 is out of range: 'controller.p' has 3 elements (0 to 2)");
  EXPECT_EQ(error_of([&] { apply_setting(c, "controller.p[-1]", "1"); }),
            "key 'controller.p[-1]': an element is addressed as KEY[i], i a whole number from 0 without leading zeros");
  EXPECT_NE(error_of([&] { apply_setting(c, "controller.p[01]", "1"); }).find("without leading zeros"),
            std::string::npos)
      << "one spelling per element, so that a campaign sees two keys for one element as the same";
  EXPECT_EQ(error_of([&] { apply_setting(c, "controller.p[1]", "1,2"); }),
            "key 'controller.p[1]': an element takes one value");
  EXPECT_EQ(error_of([&] { apply_setting(c, "controller.p[0]", "-1"); }), "key 'controller.p[0]': must be > 0, got -1");
  EXPECT_EQ(error_of([&] { apply_setting(c, "vehicle.mass_kg[0]", "1"); }),
            "key 'vehicle.mass_kg[0]': 'vehicle.mass_kg' is not a list: set it without an index");
  EXPECT_EQ(error_of([&] { apply_setting(c, "controller.pp[0]", "1"); }),
            "key 'controller.pp[0]': unknown key (svsim keys lists them all)");
  EXPECT_EQ(c.firmware.controller.p, (std::array<double, 3>{30.0, 55.0, 40.0}));
}

TEST(Config, CrossChecksNameTheKey) {
  SimConfig c{};
  apply_setting(c, "plant.dt_s", "0.0003");
  EXPECT_NE(error_of([&] { finalize(c); }).find("key 'plant.dt_s': controller.dt_s"), std::string::npos);
  SimConfig d{};
  apply_setting(d, "vehicle.cavitation_number", "0.1");
  EXPECT_NE(error_of([&] { finalize(d); }).find("key 'vehicle.cavitation_number'"), std::string::npos);
  SimConfig e{};
  apply_setting(e, "controller.gamma1", "11");
  EXPECT_NE(error_of([&] { finalize(e); }).find("key 'controller.gamma1'"), std::string::npos);
  SimConfig f{};
  apply_setting(f, "observer.alpha", "0.5");
  EXPECT_NE(error_of([&] { finalize(f); }).find("key 'observer.alpha'"), std::string::npos);
}

TEST(Config, TomlFileErrorsNameFileLineAndKey) {
  const std::string path = ::testing::TempDir() + "svsim_cfg_test.toml";
  {
    std::ofstream f(path);
    f << "[vehicle]\nmass_kg = 30.0\n\n[controller]\np = [1, 2, 3]\n\n[trigger]\ntest = \"norm\"\nenabled = false\n";
  }
  SimConfig c{};
  apply_file(c, path);
  EXPECT_EQ(c.firmware.controller.vehicle.mass_kg, 30.0);
  EXPECT_EQ(c.firmware.controller.p[1], 2.0);
  EXPECT_EQ(c.firmware.controller.trigger, svfc::core::TriggerTest::norm);
  EXPECT_FALSE(c.firmware.controller.trigger_enabled);
  {
    std::ofstream f(path);
    f << "[vehicle]\nmass_kg = 30.0\nlength_m = -2\n";
  }
  EXPECT_EQ(error_of([&] { apply_file(c, path); }), path + ":3: key 'vehicle.length_m': must be > 0, got -2");
  {
    std::ofstream f(path);
    f << "[vehicle\nmass_kg = 30.0\n";
  }
  EXPECT_NE(error_of([&] { apply_file(c, path); }).find(path + ":1:"), std::string::npos);
  std::remove(path.c_str());
}

TEST(Config, AnAssignmentWithoutAKeyIsQuoted) {
  // Found by tests/fuzz (config_set): "--set =5" was refused as "unknown key", naming nothing.
  SimConfig c{};
  EXPECT_EQ(error_of([&] { apply_assignment(c, "=5"); }), "'=5': expected KEY=VALUE");
  EXPECT_EQ(error_of([&] { apply_assignment(c, " \t= 5"); }), "' \t= 5': expected KEY=VALUE");
  svfc::config::FirmwareConfig f{};
  const std::optional<svfc::config::Error> e = svfc::config::firmware_registry().apply_assignment(f, "=0.1");
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->message(), "'=0.1': expected KEY=VALUE");
  EXPECT_EQ(error_of([&] { apply_assignment(c, "vehicle.mass_kg="); }),
            "key 'vehicle.mass_kg': expected a number, got an empty value");
}

TEST(Config, TomlThatTripsTheParsersAssertionsIsRefusedNotAborted) {
  // Found by tests/fuzz (config_toml): toml++ 3.3.0's parse_key asserts on a table header that starts with
  // '=' (an abort in a debug build); parse_toml() reports the parser's error with its line instead.
  std::vector<svfc::config::Assignment> list;
  const std::optional<svfc::config::Error> e = svfc::config::parse_toml("[=vehicle]ss]_a\nmkg = 0\n", "f.toml", list);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->where, "f.toml:1");
  EXPECT_FALSE(e->reason.empty());
  EXPECT_TRUE(list.empty());
  for (const char* text : {"[=a]\n", "[ =a]\nx = 1\n", "[[=a]]\n", "a.=1\n"}) {
    EXPECT_TRUE(svfc::config::parse_toml(text, "f.toml", list).has_value()) << text;
  }
}

TEST(Config, ModelMismatchByKeyAndByFactor) {
  SimConfig c{};
  apply_setting(c, "plant.scale.mass_kg", "1.2");
  apply_setting(c, "plant.scale.inertia", "1.3");
  apply_setting(c, "plant.vehicle.cavitation_number", "0.024");
  apply_setting(c, "plant.scale.fin_effectiveness", "0.7");
  finalize(c);
  // The plant's values, by hand: 22 x 1.2, 3.9561 x 1.3, 0.5 x 0.7; the model keeps the defaults.
  EXPECT_DOUBLE_EQ(c.plant.vehicle.mass_kg, 26.4);
  EXPECT_DOUBLE_EQ(c.plant.vehicle.jy_kg_m2, 5.14293);
  EXPECT_DOUBLE_EQ(c.plant.vehicle.jx_kg_m2, 0.02288);
  EXPECT_DOUBLE_EQ(c.plant.vehicle.fin_effectiveness, 0.35);
  EXPECT_EQ(c.plant.vehicle.cavitation_number, 0.024);
  EXPECT_EQ(c.firmware.controller.vehicle.mass_kg, 22.0);
  EXPECT_EQ(c.firmware.controller.vehicle.cavitation_number, 0.03);
  // vehicle.* moves both unless the plant has its own value; a factor applies on top of either.
  SimConfig d{};
  apply_setting(d, "vehicle.mass_kg", "30");
  apply_setting(d, "plant.scale.mass_kg", "0.5");
  finalize(d);
  EXPECT_EQ(d.plant.vehicle.mass_kg, 15.0);
  EXPECT_EQ(d.firmware.controller.vehicle.mass_kg, 30.0);
  // A plant vehicle outside the cavity model's domain is named as the plant's.
  SimConfig e{};
  apply_setting(e, "plant.vehicle.cavitation_number", "0.1");
  EXPECT_NE(error_of([&] { finalize(e); }).find("the plant's vehicle"), std::string::npos);
  EXPECT_NE(error_of([&] { apply_setting(e, "plant.scale.mass_kg", "0"); }).find("key 'plant.scale.mass_kg'"),
            std::string::npos);
}

TEST(Config, OnlyFirmwareKeysGoToTheFirmware) {
  SimConfig c{};
  apply_setting(c, "controller.p", "1,2,3");
  apply_setting(c, "actuator.model", "servo");
  apply_setting(c, "plant.scale.mass_kg", "2");
  finalize(c);
  const std::vector<std::string> a = firmware_assignments(c);
  EXPECT_NE(std::find(a.begin(), a.end(), "controller.p=1,2,3"), a.end());
  for (const std::string& kv : a) {
    EXPECT_NE(kv.rfind("actuator.", 0), 0u) << kv;
    EXPECT_NE(kv.rfind("plant.", 0), 0u) << kv;
    EXPECT_NE(kv.rfind("disturbance.", 0), 0u) << kv;
    EXPECT_NE(kv.rfind("sensor.", 0), 0u) << kv;
  }
  for (const ConfigKey& k : list_keys()) {
    const bool plant_side = k.key.rfind("plant.", 0) == 0 || k.key.rfind("actuator.", 0) == 0 ||
                            k.key.rfind("disturbance.", 0) == 0 || k.key.rfind("sensor.", 0) == 0 ||
                            k.key == "model.dynamics";
    EXPECT_EQ(k.firmware, !plant_side) << k.key;
  }
}

TEST(Config, EveryListedKeyRoundTripsItsDefault) {
  for (const ConfigKey& k : list_keys()) {
    SimConfig c{};
    EXPECT_NO_THROW(apply_setting(c, k.key, k.default_value)) << k.key;
    EXPECT_EQ(get_setting(c, k.key), k.default_value) << k.key;
  }
}

TEST(Schedule, ParsesAndRejectsWithLineNumbers) {
  std::istringstream good("t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\n0,0.1,0,0,0,0\n0.5,0,0,0,0,0.2\n");
  const auto rows = parse_schedule(good, "s.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].u_rad(4), 0.2);
  const auto err = [](const std::string& text) {
    std::istringstream in(text);
    return error_of([&] { (void)parse_schedule(in, "s.csv"); });
  };
  EXPECT_EQ(err("t,delta_c\n0,0\n"), "s.csv:1: expected the header t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4");
  EXPECT_EQ(err("t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\n0.1,0,0,0,0,0\n"),
            "s.csv:2: the first row must be at t = 0");
  EXPECT_EQ(err("t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\n0,0,0,0,0,0\n0,0,0,0,0,0\n"),
            "s.csv:3: t must increase strictly");
  EXPECT_EQ(err("t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\n0,0,x,0,0,0\n"),
            "s.csv:2: column delta_f1: 'x' is not a finite number");
  EXPECT_EQ(err("t,delta_c,delta_f1,delta_f2,delta_f3,delta_f4\n0,0,0,0\n"), "s.csv:2: expected 6 columns, got 4");
}

TEST(OpenLoop, ZeroOrderHoldAndLogging) {
  SimConfig c{};
  apply_setting(c, "model.dynamics", "attitude-only");
  finalize(c);
  // Cavitator step at t = 0.01 s: q stays 0 before, then q_dot = C1 Lc sin(0.01) / Jy.
  const std::vector<ScheduleRow> s{{0.0, Vec5::Zero()}, {0.01, (Vec5() << 0.01, 0, 0, 0, 0).finished()}};
  OpenLoopOptions opt;
  opt.duration_s = 0.02;
  opt.log_every = 50;
  std::ostringstream out;
  const State x = run_open_loop(c, s, opt, out);
  EXPECT_NEAR(x(kQ), 2722.4518998 * 1.09 * std::sin(0.01) / 3.9561 * 0.01, 1e-6);
  const std::string text = out.str();
  EXPECT_EQ(text.substr(0, text.find('\n')), "t,x,y,z,phi,theta,psi,v,w,p,q,r");
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1 + 1 + 4);  // header, t = 0, every 5 ms
}

}  // namespace
}  // namespace svsim
