// SPDX-License-Identifier: BSD-3-Clause
// Control allocation from an effectiveness matrix (PX4's control-allocator idea: the allocator takes the
// matrix, not the vehicle). Two implementations of one small interface (the Allocates concept below):
//   Allocator         (allocation.hpp) the paper's u = B^+ v with B^+ = B^T (B B^T)^-1 over roll, pitch, yaw:
//                     no limits; the reproduction profile (allocation.mode = exact).
//   PrioritizedAllocation
//                     the (unweighted) minimum-norm inverse of the 3- or 4-row matrix (roll, pitch, yaw,
//                     heave), served axis by axis in a configurable priority: each axis' contribution B^+_j v_j is
//                     added whole if the running sum stays inside travel, or scaled by the largest factor in
//                     [0, 1] that keeps it inside (closed form, per actuator). With redistribution
//                     (allocation.redistribute), an axis' unmet part is then re-allocated over the actuators not yet at travel:
//                     the saturated columns are frozen (zeroed), the minimum-norm right inverse of the matrix
//                     that remains gives a direction that moves this axis only (every other row, the served
//                     axes' included, is unchanged), scaled again to stay inside travel; repeated while
//                     actuators saturate and the remaining columns still span every row (at most
//                     kMaxRedistributions times per axis). So when the demand cannot be met, the first axes are
//                     served in full, the next ones as far as the remaining travel allows, and the result never
//                     leaves travel. Like PX4's sequential desaturation in intent, not in method (no iteration
//                     over the whole demand, no null-space search beyond the frozen columns). Cost: 4 axes x 5
//                     actuators without saturation, no allocation; the full pseudo-inverse is computed once at
//                     construction (double); each redistribution computes one more (O(rows^2 x 5), double).
// Inputs are the "effective" inputs of the linear model: v_0 = sin(delta_c) for the cavitator (its force is
// C1 sin(delta_c)), v_i = delta_fi for the fins, so the cavitator's travel limit is sin(travel_c).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <type_traits>

#include "svfc/core/controller_config.hpp"
#include "svfc/core/math.hpp"
#include "svfc/model/hydrodynamics.hpp"

namespace svfc::core {

template <typename T> using Vec4 = Eigen::Matrix<T, 4, 1>;

/// The axes an allocator serves: body angular accelerations (rad/s^2) and the body-z (heave) acceleration
/// (m/s^2, positive down).
enum class Axis : std::uint8_t { roll = 0, pitch = 1, yaw = 2, heave = 3 };
inline constexpr std::size_t kAllocationAxes = 4;

template <typename T> struct Allocation {
  Vec5<T> u = Vec5<T>::Zero();         ///< Effective inputs: sin(delta_c), delta_f1..4.
  Vec4<T> achieved = Vec4<T>::Ones();  ///< Fraction of each axis' demand served.
  std::uint8_t saturated = 0;          ///< Bit i: actuator i at its travel.
};

/// Rows roll, pitch, yaw (B of docs/model.md 3.1 "Control model", rad/s^2 per unit input) and heave
/// (body-z force / m per unit input: [-C1, 0, C2 I2, 0, -C2 I4] / m; docs/model.md 4.2). Cost: one
/// VehicleModel set-up.
[[nodiscard]] inline Eigen::Matrix<double, 4, 5> effectiveness_matrix(const model::VehicleParams& p) noexcept {
  const model::VehicleModel<double> m(p);
  Eigen::Matrix<double, 4, 5> e;
  e.topRows<3>() = m.control_matrix();
  const double c1 = m.cavitator_coeff_n(), c2 = m.fin_coeff_n_per_rad();
  e.row(3) << -c1 / p.mass_kg, 0.0, c2 * p.immersion_ratio[1] / p.mass_kg, 0.0, -c2 * p.immersion_ratio[3] / p.mass_kg;
  return e;
}

/// What an allocator offers: allocate(demand) for the four axes (a 3-row allocator ignores heave).
template <typename A, typename T>
concept Allocates = requires(const A& a, const Vec4<T>& demand) {
  { a.allocate(demand) }
  noexcept->std::same_as<Allocation<T>>;
  { a.full_rank() }
  noexcept->std::same_as<bool>;
};

/// Minimum-norm right inverse E^T (E E^T)^-1 of the first `rows` rows (the others' columns are zero), in
/// double, through the Cholesky factor of the Gram matrix G = E E^T (small code, no general inverse);
/// `full_rank` is false when a pivot falls below 1e-12 of G's largest diagonal entry (an axis the actuators
/// cannot move independently). O(rows^2 x 5).
inline Eigen::Matrix<double, 5, 4> right_inverse(const Eigen::Matrix<double, 4, 5>& e, int rows,
                                                 bool& full_rank) noexcept {
  Eigen::Matrix<double, 5, 4> inv = Eigen::Matrix<double, 5, 4>::Zero();
  double l[4][4] = {};
  double scale = 0.0;
  for (int i = 0; i < rows; ++i) scale = std::max(scale, e.row(i).squaredNorm());
  full_rank = scale > 0.0;
  for (int j = 0; j < rows && full_rank; ++j) {
    for (int i = j; i < rows; ++i) {
      double g = e.row(i).dot(e.row(j));
      for (int k = 0; k < j; ++k) g -= l[i][k] * l[j][k];
      if (i == j) {
        full_rank = g > 1e-12 * scale;
        l[j][j] = full_rank ? std::sqrt(g) : 0.0;
      } else {
        l[i][j] = g / l[j][j];
      }
    }
  }
  if (!full_rank) return inv;
  for (int c = 0; c < 5; ++c) {
    double y[4];
    for (int i = 0; i < rows; ++i) {  // L y = E(:, c)
      double v = e(i, c);
      for (int k = 0; k < i; ++k) v -= l[i][k] * y[k];
      y[i] = v / l[i][i];
    }
    for (int i = rows - 1; i >= 0; --i) {  // L^T x = y
      double v = y[i];
      for (int k = i + 1; k < rows; ++k) v -= l[k][i] * y[k];
      y[i] = v / l[i][i];
    }
    for (int i = 0; i < rows; ++i) inv(c, i) = y[i];
  }
  return inv;
}

/// right_inverse() of the rows of `rows_mask` (bit j: row j) taken in ascending order: column j of the result
/// serves row j, the other rows' columns are zero; `full_rank` as right_inverse()'s. O(rows^2 x 5).
inline Eigen::Matrix<double, 5, 4> subset_inverse(const Eigen::Matrix<double, 4, 5>& e, std::uint8_t rows_mask,
                                                  bool& full_rank) noexcept {
  Eigen::Matrix<double, 4, 5> g = Eigen::Matrix<double, 4, 5>::Zero();
  int row_of[4] = {};
  int k = 0;
  for (int j = 0; j < 4; ++j) {
    if (((static_cast<unsigned>(rows_mask) >> j) & 1U) == 0U) continue;
    g.row(k) = e.row(j);
    row_of[k++] = j;
  }
  const Eigen::Matrix<double, 5, 4> gi = right_inverse(g, k, full_rank);
  Eigen::Matrix<double, 5, 4> inv = Eigen::Matrix<double, 5, 4>::Zero();
  for (int i = 0; i < k; ++i) inv.col(row_of[i]) = gi.col(i);
  return inv;
}

/// What PrioritizedAllocation::fail() keeps.
template <typename T> struct FailedColumns {
  std::uint8_t failed = 0;                 ///< Bit i: actuator i taken out.
  std::uint8_t served = 0x0F;              ///< Bit j: Axis j served (all, nominally).
  Vec5<T> fixed = Vec5<T>::Zero();         ///< Where the failed actuators stay (effective inputs).
  Vec4<T> fixed_effect = Vec4<T>::Zero();  ///< E fixed, taken off the demand.
};
/// What a constrained-flash build keeps in its place: nothing.
struct NoFailedColumns {};

template <typename T> class PrioritizedAllocation {
 public:
  /// Redistribution passes per axis at most (each one freezes at least one more actuator).
  static constexpr int kMaxRedistributions = 3;

  /// `with_heave`: serve the heave row (4 rows); otherwise roll, pitch and yaw only. `travel_rad` per actuator
  /// (the cavitator's is converted to sin(travel)); `priority` lists the axes in the order they are served;
  /// `redistribute`: re-allocate an axis' unmet part over the actuators not at travel.
  PrioritizedAllocation(const Eigen::Matrix<double, 4, 5>& effectiveness, bool with_heave,
                        const std::array<double, 5>& travel_rad, const std::array<Axis, 4>& priority,
                        bool redistribute = false) noexcept
      : priority_(priority), rows_(with_heave ? 4 : 3), redistribute_(redistribute), e_(effectiveness) {
    inverse_ = right_inverse(effectiveness, rows_, full_rank_).cast<T>();
    for (std::size_t i = 0; i < 5; ++i) {
      const double t = travel_rad[i];
      limit_(static_cast<Eigen::Index>(i)) = T(i == 0 ? std::sin(t < 1.5 ? t : 1.5) : t);
    }
  }

  /// Reconfiguration around failed actuators (docs/model.md 4.2 "Failed actuators"; not in a constrained-flash
  /// build, where it returns 0 and changes nothing). The actuators of `failed` (bit i: actuator i) stay at
  /// `fixed` (effective inputs, as allocate() returns them: sin(delta_c) for the cavitator): allocate() returns
  /// them there, takes their contribution E fixed off every demand, and serves the axes with the other columns
  /// only. The axes are admitted in priority order while the remaining columns move each of them independently
  /// of those admitted before (the Gram matrix of their rows stays positive definite); an axis that is not
  /// admitted is not served (achieved 0). Without the cavitator, pitch and heave are both the fins' vertical
  /// force, so the second of them in the priority goes. `failed` = 0 restores the nominal allocation. Returns
  /// the axes served (bit j: Axis j). Cost: one right inverse per axis (double, O(rows^2 x 5) each).
  std::uint8_t fail(std::uint8_t failed, const Vec5<T>& fixed) noexcept {
    if constexpr (kConstrainedFlash) {
      (void)failed;
      (void)fixed;
      return 0;
    } else {
      const auto all = static_cast<std::uint8_t>((1U << rows_) - 1U);
      f_.failed = static_cast<std::uint8_t>(failed & 0x1FU);
      Eigen::Matrix<double, 4, 5> free = e_;
      Eigen::Matrix<double, 5, 1> fixed_d = Eigen::Matrix<double, 5, 1>::Zero();
      for (Eigen::Index i = 0; i < 5; ++i) {
        if (((static_cast<unsigned>(f_.failed) >> i) & 1U) == 0U) continue;
        free.col(i).setZero();
        fixed_d(i) = static_cast<double>(fixed(i));
      }
      f_.fixed = fixed_d.cast<T>();
      f_.fixed_effect = (e_ * fixed_d).cast<T>();
      f_.served = f_.failed == 0 ? all : std::uint8_t{0};
      if (f_.failed != 0) {
        for (Axis axis : priority_) {
          const auto j = static_cast<unsigned>(axis);
          if (static_cast<int>(j) >= rows_) continue;
          bool spans = false;
          const auto trial = static_cast<std::uint8_t>(f_.served | (1U << j));
          (void)subset_inverse(free, trial, spans);
          if (spans) f_.served = trial;
        }
      }
      bool spans = false;
      inverse_ = (f_.failed == 0 ? right_inverse(e_, rows_, spans) : subset_inverse(free, f_.served, spans))
                     .template cast<T>();
      return f_.served;
    }
  }
  /// The actuators fail() took out (bit i), and the axes it serves (bit j: Axis j; 0x0F nominally).
  [[nodiscard]] std::uint8_t failed() const noexcept {
    if constexpr (kConstrainedFlash) {
      return 0;
    } else {
      return f_.failed;
    }
  }
  [[nodiscard]] std::uint8_t served() const noexcept {
    if constexpr (kConstrainedFlash) {
      return 0x0F;
    } else {
      return f_.served;
    }
  }

  [[nodiscard]] bool full_rank() const noexcept { return full_rank_; }
  [[nodiscard]] const Eigen::Matrix<T, 5, 4>& pseudo_inverse() const noexcept { return inverse_; }
  /// The travel limits of the effective inputs (sin(travel) for the cavitator).
  [[nodiscard]] const Vec5<T>& limits() const noexcept { return limit_; }

  [[nodiscard]] Allocation<T> allocate(const Vec4<T>& demand) const noexcept {
    Allocation<T> a;
    if constexpr (!kConstrainedFlash) {
      if (f_.failed != 0) {
        a.u = f_.fixed;
        serve(demand - f_.fixed_effect, a);
      } else {
        serve(demand, a);
      }
    } else {
      serve(demand, a);
    }
    for (Eigen::Index i = 0; i < 5; ++i) {
      if (at_travel(a.u, i)) a.saturated = static_cast<std::uint8_t>(a.saturated | (1U << i));
    }
    return a;
  }

 private:
  /// The axes in priority order, each added to a.u as far as travel allows (and redistributed).
  void serve(const Vec4<T>& demand, Allocation<T>& a) const noexcept {
    for (Axis axis : priority_) {
      const auto j = static_cast<Eigen::Index>(axis);
      if (j >= rows_) continue;  // the heave axis of a 3-row allocator
      if constexpr (!kConstrainedFlash) {
        if (((static_cast<unsigned>(f_.served) >> j) & 1U) == 0U) {  // an axis the actuators left cannot move on its own (fail())
          a.achieved(j) = T(0);
          continue;
        }
      }
      const T s = add_scaled(inverse_.col(j) * demand(j), a.u);
      a.achieved(j) = s;
      if (redistribute_ && s < T(1) && demand(j) != T(0)) redistribute(j, demand(j), a);
    }
  }

  [[nodiscard]] bool at_travel(const Vec5<T>& u, Eigen::Index i) const noexcept {
    using std::abs;
    return abs(u(i)) >= limit_(i) * T(0.9999);
  }

  /// u += s d with the largest s in [0, 1] that keeps every actuator inside travel (one that is already beyond
  /// is not pushed further). Returns s. O(5).
  T add_scaled(const Vec5<T>& d, Vec5<T>& u) const noexcept {
    T s = T(1);
    for (Eigen::Index i = 0; i < 5; ++i) {
      const T target = u(i) + d(i);
      if (target > limit_(i) && d(i) > T(0)) s = std::min(s, std::max(T(0), (limit_(i) - u(i)) / d(i)));
      if (target < -limit_(i) && d(i) < T(0)) s = std::min(s, std::max(T(0), (-limit_(i) - u(i)) / d(i)));
    }
    u += s * d;
    return s;
  }

  /// Serve what is left of axis j's demand with the actuators not at travel, moving no other row.
  void redistribute(Eigen::Index j, T demand_j, Allocation<T>& a) const noexcept {
    T unmet = T(1) - a.achieved(j);  // fraction of demand_j still to serve
    for (int pass = 0; pass < kMaxRedistributions && unmet > T(0); ++pass) {
      Eigen::Matrix<double, 4, 5> free = e_;
      std::uint8_t failed = 0;
      if constexpr (!kConstrainedFlash) failed = f_.failed;
      for (Eigen::Index i = 0; i < 5; ++i) {
        if (at_travel(a.u, i) || ((static_cast<unsigned>(failed) >> i) & 1U) != 0U) free.col(i).setZero();
      }
      bool spans = false;
      Eigen::Matrix<double, 5, 4> inv;
      if constexpr (!kConstrainedFlash) {
        inv = failed == 0 ? right_inverse(free, rows_, spans) : subset_inverse(free, f_.served, spans);
      } else {
        inv = right_inverse(free, rows_, spans);
      }
      if (!spans) return;  // the free actuators cannot move this axis alone
      const Vec5<T> d = inv.col(j).cast<T>() * (unmet * demand_j);
      const T s = add_scaled(d, a.u);
      unmet *= T(1) - s;
      a.achieved(j) = T(1) - unmet;
      if (s <= T(0)) return;  // nothing moved: no new actuator reached travel either
    }
  }

  std::array<Axis, 4> priority_;
  int rows_;
  bool redistribute_;
  Eigen::Matrix<double, 4, 5> e_;
  bool full_rank_ = false;
  Eigen::Matrix<T, 5, 4> inverse_;
  Vec5<T> limit_;
  [[no_unique_address]] std::conditional_t<kConstrainedFlash, NoFailedColumns, FailedColumns<T>> f_{};
};

}  // namespace svfc::core
