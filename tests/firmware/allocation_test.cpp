// SPDX-License-Identifier: BSD-3-Clause
// The constrained allocation (control_allocation.hpp) against values derived from its inputs: the
// effectiveness matrix entry by entry from docs/model.md 2.1's C1, C2 (hand values below), a small crafted matrix whose
// prioritized allocation is worked out by hand, and properties any prioritized allocation must have
// (PX4-style): an unsaturated demand is met exactly with the minimum-norm input, a saturated one serves
// the axes in priority order, never leaves travel, and achieves E u = diag(achieved) demand.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <random>

#include "svfc/core/control_allocation.hpp"

namespace svfc::core {
namespace {

using E45 = Eigen::Matrix<double, 4, 5>;
using V4 = Vec4<double>;
using V5 = Vec5<double>;

constexpr std::array<Axis, 4> kPitchFirst{Axis::pitch, Axis::heave, Axis::roll, Axis::yaw};

// C1 = 0.5 rho V^2 pi Rn^2 Cx0 (1 + sigma) = 0.5 * 1000 * 75^2 * pi * 0.0191^2 * 0.82 * 1.03 = 2722.45189982770 N,
// C2 = 0.5 rho V^2 S Cx0 n = 1321.57859214937 N/rad (S = pi Rn^2, n = 0.5). Immersion ratios made distinct,
// I = (0.2, 0.4, 0.6, 0.8), so that an index slip shows; Rs = 0.1, Lc = 1.09, Lf = 0.71, Jx = 0.0176,
// Jy = Jz = 3.9561, m = 22 (30-digit evaluation):
//   roll  (0, C2 I1 Rs/Jx, C2 I2 Rs/Jx, C2 I3 Rs/Jx, C2 I4 Rs/Jx)
//         = (0, 1501.79385471519, 3003.58770943038, 4505.38156414558, 6007.17541886077)
//   pitch (C1 Lc/Jy, 0, C2 I2 Lf/Jy, 0, -C2 I4 Lf/Jy)
//         = (750.100495642727, 0, 94.8733146711208, 0, -189.746629342242)
//   yaw   (0, -C2 I1 Lf/Jz, 0, C2 I3 Lf/Jz, 0)
//         = (0, -47.4366573355604, 0, 142.309972006681, 0)
//   heave (-C1/m, 0, C2 I2/m, 0, -C2 I4/m)
//         = (-123.747813628532, 0, 24.0287016754431, 0, -48.0574033508862)
TEST(EffectivenessMatrix, EntriesFromTheSheetsCoefficients) {
  model::VehicleParams p{};
  p.immersion_ratio = {0.2, 0.4, 0.6, 0.8};
  const E45 e = effectiveness_matrix(p);
  E45 hand;
  hand << 0, 1501.79385471519, 3003.58770943038, 4505.38156414558, 6007.17541886077,  //
      750.100495642727, 0, 94.8733146711208, 0, -189.746629342242,                    //
      0, -47.4366573355604, 0, 142.309972006681, 0,                                   //
      -123.747813628532, 0, 24.0287016754431, 0, -48.0574033508862;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 5; ++j) {
      EXPECT_NEAR(e(i, j), hand(i, j), 1e-11 * (1 + std::abs(hand(i, j)))) << "row " << i << " col " << j;
    }
  }
}

/// A crafted matrix with orthogonal rows, so E E^T = diag(4, 3, 2, 6) and column j of E^+ is row j / |row j|^2:
///   roll  ( 0,  1, 1, 1,  1)  -> E^+ column (0, 1/4, 1/4, 1/4, 1/4)
///   pitch ( 1,  0, 1, 0, -1)  -> (1/3, 0, 1/3, 0, -1/3)
///   yaw   ( 0, -1, 0, 1,  0)  -> (0, -1/2, 0, 1/2, 0)
///   heave ( 2,  0,-1, 0,  1)  -> (1/3, 0, -1/6, 0, 1/6)
/// Travel: cavitator pi/6 (effective limit sin(pi/6) = 0.5), fins 1 rad.
E45 crafted() {
  E45 e;
  e << 0, 1, 1, 1, 1, 1, 0, 1, 0, -1, 0, -1, 0, 1, 0, 2, 0, -1, 0, 1;
  return e;
}
constexpr std::array<double, 5> kCraftedTravel{0.52359877559829887, 1.0, 1.0, 1.0, 1.0};

TEST(PrioritizedAllocationHand, PseudoInverseOfTheCraftedMatrix) {
  bool full = false;
  const Eigen::Matrix<double, 5, 4> inv = right_inverse(crafted(), 4, full);
  ASSERT_TRUE(full);
  Eigen::Matrix<double, 5, 4> hand;
  hand << 0, 1.0 / 3, 0, 1.0 / 3,  //
      0.25, 0, -0.5, 0,            //
      0.25, 1.0 / 3, 0, -1.0 / 6,  //
      0.25, 0, 0.5, 0,             //
      0.25, -1.0 / 3, 0, 1.0 / 6;
  EXPECT_LT((inv - hand).cwiseAbs().maxCoeff(), 1e-15);
  const PrioritizedAllocation<double> a(crafted(), true, kCraftedTravel, kPitchFirst);
  EXPECT_NEAR(a.limits()(0), 0.5, 1e-15);
  EXPECT_EQ(a.limits()(1), 1.0);
}

// Three rows, priority pitch, (heave skipped), roll, yaw; demand roll 3, pitch 1.2, yaw 1:
//   pitch: 1.2 * (1/3, 0, 1/3, 0, -1/3) = (0.4, 0, 0.4, 0, -0.4): inside travel, served in full;
//   roll:  3 * 1/4 = 0.75 on each fin: fin 2 would reach 0.4 + 0.75 = 1.15 > 1, so s = (1 - 0.4) / 0.75 = 0.8:
//          u = (0.4, 0.6, 1.0, 0.6, 0.2);
//   yaw:   (0, -0.5, 0, 0.5, 0): fin 3 would reach 0.6 + 0.5 = 1.1 > 1, s = (1 - 0.6) / 0.5 = 0.8:
//          u = (0.4, 0.2, 1.0, 1.0, 0.2), fins 2 and 3 at travel (saturated bits 2, 3 = 0b01100).
// Check: E u = (roll 2.4 = 0.8 * 3, pitch 1.2, yaw 0.8 = 0.8 * 1). The heave demand is ignored with 3 rows.
TEST(PrioritizedAllocationHand, ThreeRowsPitchFirst) {
  const PrioritizedAllocation<double> a(crafted(), false, kCraftedTravel, kPitchFirst, false);
  ASSERT_TRUE(a.full_rank());
  for (double heave : {0.0, 5.0}) {
    const Allocation<double> r = a.allocate(V4(3.0, 1.2, 1.0, heave));
    const V5 hand(0.4, 0.2, 1.0, 1.0, 0.2);
    EXPECT_LT((r.u - hand).cwiseAbs().maxCoeff(), 1e-15) << r.u.transpose();
    EXPECT_NEAR(r.achieved(0), 0.8, 1e-15);
    EXPECT_EQ(r.achieved(1), 1.0);
    EXPECT_NEAR(r.achieved(2), 0.8, 1e-15);
    EXPECT_EQ(r.achieved(3), 1.0) << "not an axis of a 3-row allocator: untouched";
    EXPECT_EQ(r.saturated, 0b01100);
  }
  // The mirror image: every demand negated, the lower travel limits bind the same way.
  const Allocation<double> m = a.allocate(V4(-3.0, -1.2, -1.0, 0.0));
  EXPECT_LT((m.u + V5(0.4, 0.2, 1.0, 1.0, 0.2)).cwiseAbs().maxCoeff(), 1e-15) << m.u.transpose();
  EXPECT_NEAR(m.achieved(0), 0.8, 1e-15);
  EXPECT_NEAR(m.achieved(2), 0.8, 1e-15);
}

// Four rows, priority pitch, heave, roll, yaw; demand roll 3, pitch 1.2, yaw 1, heave 0.6:
//   pitch: (0.4, 0, 0.4, 0, -0.4) in full;
//   heave: 0.6 * (1/3, 0, -1/6, 0, 1/6) = (0.2, 0, -0.1, 0, 0.1): the cavitator would reach 0.6 > 0.5,
//          s = (0.5 - 0.4) / 0.2 = 0.5: u = (0.5, 0, 0.35, 0, -0.35);
//   roll:  0.75 per fin: fin 2 would reach 1.1, s = (1 - 0.35) / 0.75 = 13/15: u = (0.5, 0.65, 1.0, 0.65, 0.3);
//   yaw:   fin 3 would reach 1.15, s = (1 - 0.65) / 0.5 = 0.7: u = (0.5, 0.3, 1.0, 1.0, 0.3);
//   saturated: cavitator, fins 2 and 3 (0b01101). E u = (2.6, 1.2, 0.7, 0.3) = achieved .* demand.
TEST(PrioritizedAllocationHand, FourRowsHeaveSecond) {
  const PrioritizedAllocation<double> a(crafted(), true, kCraftedTravel, kPitchFirst, false);
  ASSERT_TRUE(a.full_rank());
  const Allocation<double> r = a.allocate(V4(3.0, 1.2, 1.0, 0.6));
  EXPECT_LT((r.u - V5(0.5, 0.3, 1.0, 1.0, 0.3)).cwiseAbs().maxCoeff(), 1e-15) << r.u.transpose();
  EXPECT_NEAR(r.achieved(0), 13.0 / 15.0, 1e-15);
  EXPECT_EQ(r.achieved(1), 1.0);
  EXPECT_NEAR(r.achieved(2), 0.7, 1e-15);
  EXPECT_NEAR(r.achieved(3), 0.5, 1e-15);
  EXPECT_EQ(r.saturated, 0b01101);
  EXPECT_LT((crafted() * r.u - V4(2.6, 1.2, 0.7, 0.3)).cwiseAbs().maxCoeff(), 1e-15);
}

// When the first axis alone does not fit, it gets the largest fraction that does and nothing else moves the
// saturated actuator further: pitch 3 -> (1, 0, 1, 0, -1), the cavitator limit 0.5 gives s = 0.5.
TEST(PrioritizedAllocationHand, FirstAxisScaledWhenItAloneDoesNotFit) {
  const PrioritizedAllocation<double> a(crafted(), false, kCraftedTravel, kPitchFirst, false);
  const Allocation<double> r = a.allocate(V4(0.0, 3.0, 0.0, 0.0));
  EXPECT_NEAR(r.achieved(1), 0.5, 1e-15);
  EXPECT_LT((r.u - V5(0.5, 0.0, 0.5, 0.0, -0.5)).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(r.saturated, 0b00001);
  // Another priority changes who wins: roll first takes the fins' travel (4 fins x 0.25 x 4 = 1 each)...
  const PrioritizedAllocation<double> roll_first(crafted(), false, kCraftedTravel,
                                                 {Axis::roll, Axis::pitch, Axis::yaw, Axis::heave}, false);
  const Allocation<double> q = roll_first.allocate(V4(4.0, 1.2, 0.0, 0.0));
  EXPECT_EQ(q.achieved(0), 1.0);
  // ...so pitch (0.4, 0, 0.4, 0, -0.4) finds fin 2 at 1.0 already: s = 0, pitch gets nothing.
  EXPECT_EQ(q.achieved(1), 0.0);
  EXPECT_LT((q.u - V5(0.0, 1.0, 1.0, 1.0, 1.0)).cwiseAbs().maxCoeff(), 1e-15);
}

// The same three-row case as ThreeRowsPitchFirst with redistribution, demand roll 3, pitch 1.2, yaw 1:
//   pitch: (0.4, 0, 0.4, 0, -0.4) in full;
//   roll:  s = 0.8 as before, u = (0.4, 0.6, 1.0, 0.6, 0.2), fin 2 at travel, 0.6 of roll unmet. Freeze fin 2
//          (zero its column): rows roll (0,1,0,1,1), pitch (1,0,0,0,-1), yaw (0,-1,0,1,0), Gram
//          [[3,-1,0],[-1,2,0],[0,0,2]], whose inverse's first column is (2/5, 1/5, 0); the direction that
//          moves roll only is (2/5) roll + (1/5) pitch = (0.2, 0.4, 0, 0.4, 0.2). Times 0.6: (0.12, 0.24, 0,
//          0.24, 0.12); the cavitator would reach 0.52 > 0.5, s = 0.1 / 0.12 = 5/6: u = (0.5, 0.8, 1.0, 0.8,
//          0.3), 0.1 still unmet. Freeze the cavitator too: rows roll (0,1,0,1,1), pitch (0,0,0,0,-1), yaw
//          (0,-1,0,1,0), Gram [[3,-1,0],[-1,1,0],[0,0,2]], first column of the inverse (1/2, 1/2, 0):
//          direction (0, 0.5, 0, 0.5, 0); times 0.1 it fits: u = (0.5, 0.85, 1.0, 0.85, 0.3), roll in full;
//   yaw:   (0, -0.5, 0, 0.5, 0): fin 3 would reach 1.35, s = 0.15 / 0.5 = 0.3: u = (0.5, 0.7, 1.0, 1.0, 0.3);
//          cavitator, fins 2 and 3 at travel leave two columns for three rows: no redistribution, yaw 0.3.
// Check: E u = (3.0, 1.2, 0.3): roll and pitch in full, where the plain allocation served roll 0.8.
TEST(PrioritizedAllocationHand, RedistributionServesTheUnmetPartWithTheFreeActuators) {
  const PrioritizedAllocation<double> a(crafted(), false, kCraftedTravel, kPitchFirst, true);
  const Allocation<double> r = a.allocate(V4(3.0, 1.2, 0.0, 0.0));
  EXPECT_LT((r.u - V5(0.5, 0.85, 1.0, 0.85, 0.3)).cwiseAbs().maxCoeff(), 1e-12) << r.u.transpose();
  EXPECT_NEAR(r.achieved(0), 1.0, 1e-12);
  EXPECT_EQ(r.achieved(1), 1.0);
  EXPECT_EQ(r.saturated, 0b00101);
  const Allocation<double> y = a.allocate(V4(3.0, 1.2, 1.0, 0.0));
  EXPECT_LT((y.u - V5(0.5, 0.7, 1.0, 1.0, 0.3)).cwiseAbs().maxCoeff(), 1e-12) << y.u.transpose();
  EXPECT_NEAR(y.achieved(0), 1.0, 1e-12);
  EXPECT_NEAR(y.achieved(2), 0.3, 1e-12);
  EXPECT_EQ(y.saturated, 0b01101);
  EXPECT_LT((crafted().topRows<3>() * y.u - Eigen::Vector3d(3.0, 1.2, 0.3)).cwiseAbs().maxCoeff(), 1e-12);
}

// The vehicle's own matrix with generous travel (32 rad fins, cavitator sin(1.5)): an unsaturated demand is met
// exactly, with the minimum-norm input (u lies in the row space of E: (I - E^+ E) u = 0 with E^+ computed
// here by Eigen's LU), both with and without the heave row.
TEST(PrioritizedAllocationProperties, UnsaturatedDemandIsMetExactlyWithMinimumNorm) {
  const E45 e = effectiveness_matrix(model::VehicleParams{});
  const std::array<double, 5> travel{1.5, 32.0, 32.0, 32.0, 32.0};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> small(-50.0, 50.0);
  for (bool heave : {false, true}) {
    const PrioritizedAllocation<double> a(e, heave, travel, kPitchFirst);
    ASSERT_TRUE(a.full_rank());
    const int rows = heave ? 4 : 3;
    const Eigen::MatrixXd er = e.topRows(rows);
    const Eigen::MatrixXd pinv = er.transpose() * (er * er.transpose()).inverse();
    for (int n = 0; n < 200; ++n) {
      const V4 demand(small(rng), small(rng), small(rng), small(rng));
      const Allocation<double> r = a.allocate(demand);
      ASSERT_EQ(r.achieved, V4::Ones()) << "demands of 50 rad/s^2 fit easily: " << r.u.transpose();
      const Eigen::VectorXd achieved = er * r.u;
      for (int i = 0; i < rows; ++i) EXPECT_NEAR(achieved(i), demand(i), 1e-9 * (1 + std::abs(demand(i)))) << i;
      const Eigen::VectorXd off_row_space = r.u - pinv * (er * r.u);
      EXPECT_LT(off_row_space.norm(), 1e-12 * (1 + r.u.norm())) << "minimum norm";
      EXPECT_EQ(r.saturated, 0);
    }
  }
}

// The flyable travel (cavitator 0.349 rad, fins 0.436 rad) against demands up to 2000 rad/s^2 and 50 m/s^2, most
// of them saturating: every u inside travel; E u = diag(achieved) demand on every served row (each axis'
// contribution is E^+_j d_j scaled by achieved_j, and E E^+ = I; a redistributed part moves its own row only);
// the first axis served in full whenever its contribution alone fits (checked here from E^+ computed by LU);
// fractions in [0, 1].
TEST(PrioritizedAllocationProperties, SaturatedDemandsStayInTravelAndServeThePriorityFirst) {
  const E45 e = effectiveness_matrix(model::VehicleParams{});
  const std::array<double, 5> travel{0.349, 0.436, 0.436, 0.436, 0.436};
  const double limit[5] = {std::sin(0.349), 0.436, 0.436, 0.436, 0.436};
  const PrioritizedAllocation<double> a(e, true, travel, kPitchFirst, true), plain(e, true, travel, kPitchFirst);
  const Eigen::Matrix<double, 5, 4> pinv = e.transpose() * (e * e.transpose()).inverse();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> acc(-2000.0, 2000.0), heave(-50.0, 50.0);
  int saturated_cases = 0, pitch_fits = 0, redistributed = 0;
  for (int n = 0; n < 500; ++n) {
    const V4 demand(acc(rng), acc(rng), acc(rng), heave(rng));
    const Allocation<double> r = a.allocate(demand);
    // Redistribution never serves the first axis the plain allocation leaves short less than it does (the
    // axes before it are served in full by both, with the same input).
    const Allocation<double> p = plain.allocate(demand);
    for (Axis ax : kPitchFirst) {
      const auto j = static_cast<Eigen::Index>(ax);
      if (p.achieved(j) == 1.0) {
        EXPECT_NEAR(r.achieved(j), 1.0, 1e-12);
        continue;
      }
      EXPECT_GE(r.achieved(j), p.achieved(j) - 1e-12) << "axis " << j;
      if (r.achieved(j) > p.achieved(j) + 1e-6) ++redistributed;
      break;
    }
    for (int i = 0; i < 5; ++i) ASSERT_LE(std::abs(p.u(i)), limit[i] * (1 + 1e-12)) << "plain, actuator " << i;
    for (int i = 0; i < 5; ++i) ASSERT_LE(std::abs(r.u(i)), limit[i] * (1 + 1e-12)) << "actuator " << i;
    for (int j = 0; j < 4; ++j) {
      ASSERT_GE(r.achieved(j), 0.0);
      ASSERT_LE(r.achieved(j), 1.0);
      EXPECT_NEAR((e * r.u)(j), r.achieved(j) * demand(j), 1e-9 * (1 + std::abs(demand(j)))) << "row " << j;
    }
    const V5 pitch_alone = pinv.col(1) * demand(1);
    bool fits = true;
    for (int i = 0; i < 5; ++i) fits = fits && std::abs(pitch_alone(i)) <= limit[i];
    if (fits) {
      ++pitch_fits;
      EXPECT_EQ(r.achieved(1), 1.0) << "the first-priority axis fits alone: served in full";
    }
    if (r.achieved.minCoeff() < 1.0) ++saturated_cases;
  }
  // The sample exercises both branches (counts from this seed: most demands saturate some axis).
  EXPECT_GT(saturated_cases, 250);
  EXPECT_GT(pitch_fits, 50);
  EXPECT_GT(redistributed, 25) << "redistribution must really serve more in a good part of the sample";
}

}  // namespace
}  // namespace svfc::core
