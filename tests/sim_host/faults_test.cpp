// SPDX-License-Identifier: BSD-3-Clause
// The actuator faults of `svsim hil --fault` (faults.hpp): death and stuck parsed and timed by step, and the
// actuator bank's two ways of stopping a surface, against values worked out from the options.
#include <gtest/gtest.h>

#include <string>

#include "svsim/config/sim_config.hpp"
#include "svsim/faults/faults.hpp"
#include "svsim/plant/actuators.hpp"

namespace svsim {
namespace {

// dt = 1 ms: "at=0.25" starts at step 250 (250 x 0.001 = 0.25 s), not at 249.
TEST(ActuatorFaults, StuckStartsAtItsStepForItsActuatorOnly) {
  const FaultInjector f({parse_fault("stuck:node=3,at=0.25"), parse_fault("stuck:node=1,at=0,pos=neutral")}, 1,
                        0.001);
  EXPECT_EQ(f.actuator_stuck(3, 249), 0);
  EXPECT_EQ(f.actuator_stuck(3, 250), 1);
  EXPECT_EQ(f.actuator_stuck(3, 100000), 1) << "for the rest of the run";
  EXPECT_EQ(f.actuator_stuck(1, 0), 2);
  EXPECT_EQ(f.actuator_stuck(0, 1000), 0);
  EXPECT_FALSE(f.actuator_dead(3, 1000)) << "a stuck surface's node is alive";
}

TEST(ActuatorFaults, BadStuckOptionsAreRefusedNamingThem) {
  for (const char* bad : {"stuck:node=5", "stuck:node=-1", "stuck:node=1.5", "stuck:pos=middle", "stuck:at=-1",
                          "stuck:speed=1"}) {
    try {
      (void)parse_fault(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
}

// A servo at 0.1 rad commanded to 0.3 rad: frozen where it is, it stays at 0.1; frozen at neutral it is at 0
// at once and stays there; the others move on (towards 0.3).
TEST(ActuatorFaults, AFrozenSurfaceStaysWhereItIsOrAtNeutral) {
  ActuatorConfig cfg;
  cfg.model = ActuatorModel::ideal;
  ActuatorBank bank(cfg);
  bank.command(Vec5::Constant(0.1));
  bank.advance(0.001);
  bank.freeze(1);
  bank.freeze_at_neutral(2);
  bank.command(Vec5::Constant(0.3));
  bank.advance(0.001);
  EXPECT_EQ(bank.position_rad()(1), 0.1);
  EXPECT_EQ(bank.position_rad()(2), 0.0);
  EXPECT_EQ(bank.position_rad()(0), 0.3);
  bank.freeze_at_neutral(1);  // already frozen: it stays where it stopped
  EXPECT_EQ(bank.position_rad()(1), 0.1);
}

}  // namespace
}  // namespace svsim
