// SPDX-License-Identifier: BSD-3-Clause
// The attitude reference X1d(t) as configuration (reference.* keys), with its first two derivatives, per
// axis (roll, pitch, yaw):
//   sinusoid  offset + A cos(omega t + phase)               (the paper's Sec. 4 reference is of this form)
//   step      a step of `step_rad` at `step_time_s`, rate-limited: a cosine ramp whose peak rate is
//             `step_rate_rad_s` (duration pi |A| / (2 rate)), so the reference and its rate are continuous;
//             with `step_accel_rad_s2` > 0 also acceleration-limited: the ramp is stretched to at least
//             pi sqrt(|A| / (2 accel)), so its peak acceleration |A| pi^2 / (2 T^2) stays within the bound
//             (a rate limit alone lets a small step demand 2 rate^2 / |A|)
//   table     X1d(t) from a table of (t, phi, theta, psi) rows, cubic Hermite between rows with
//             Catmull-Rom slopes (continuous X1d and its rate), held at the ends; the table's storage
//             belongs to the caller (the core never allocates): set_table() takes a view of it
// The three add up (a table replaces the sinusoid and the step of every axis). Allocation-free; at() is
// O(1) plus a binary search of the table.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>

#include "svfc/core/math.hpp"
#include "svfc/core/reference.hpp"

namespace svfc::core {

struct ReferenceConfig {
  std::array<SinusoidAxis, 3> sinusoid = kPaperReference;  ///< The paper's [0, 0.1 cos t, 0.1 sin t] by default.
  std::array<double, 3> step_rad{0.0, 0.0, 0.0};
  std::array<double, 3> step_time_s{1.0, 1.0, 1.0};
  std::array<double, 3> step_rate_rad_s{1.0, 1.0, 1.0};
  std::array<double, 3> step_accel_rad_s2{0.0, 0.0, 0.0};  ///< Peak ramp acceleration; 0: no bound.
};

/// One row of a reference table: t (s) and X1d (rad).
struct ReferenceRow {
  double t_s;
  double x1d_rad[3];
};

template <typename T> class ReferenceGenerator {
 public:
  explicit ReferenceGenerator(const ReferenceConfig& c) noexcept : sinusoid_(c.sinusoid), cfg_(c) {
    for (std::size_t i = 0; i < 3; ++i) stepped_ = stepped_ || c.step_rad[i] != 0.0;
  }

  /// Use `rows` (t strictly increasing, n >= 2) instead of the sinusoid and the steps; the storage must
  /// outlive the generator. n < 2 or null: no table.
  void set_table(const ReferenceRow* rows, std::size_t n) noexcept {
    rows_ = n >= 2 ? rows : nullptr;
    n_ = n >= 2 ? n : 0;
  }

  /// The reference at time t (s since the start of the run).
  [[nodiscard]] Reference<T> at(double t_s) const noexcept {
    if (rows_ != nullptr) return from_table(t_s);
    Reference<T> r = sinusoid_.at(t_s);
    if (stepped_) add_steps(t_s, r);
    return r;
  }

 private:
  void add_steps(double t_s, Reference<T>& r) const noexcept {
    using std::cos;
    using std::sin;
    constexpr double kPi = 3.14159265358979323846;
    for (std::size_t i = 0; i < 3; ++i) {
      const double a = cfg_.step_rad[i];
      if (a == 0.0) continue;
      const auto k = static_cast<Eigen::Index>(i);
      double duration = kPi * std::abs(a) / (2.0 * cfg_.step_rate_rad_s[i]);
      if (const double acc = cfg_.step_accel_rad_s2[i]; acc > 0.0) {
        const double t_acc = kPi * std::sqrt(std::abs(a) / (2.0 * acc));
        if (t_acc > duration) duration = t_acc;
      }
      const double tt = t_s - cfg_.step_time_s[i];
      if (tt >= duration) {
        r.x1d_rad(k) += T(a);
      } else if (tt > 0.0) {
        const double w = kPi / duration;
        r.x1d_rad(k) += T(0.5 * a * (1.0 - cos(w * tt)));
        r.x1d_dot_rad_s(k) += T(0.5 * a * w * sin(w * tt));
        r.x1d_ddot_rad_s2(k) += T(0.5 * a * w * w * cos(w * tt));
      }
    }
  }

  [[nodiscard]] Reference<T> from_table(double t) const noexcept {
    Reference<T> r;
    if (t <= rows_[0].t_s || t >= rows_[n_ - 1].t_s) {
      const ReferenceRow& end = t <= rows_[0].t_s ? rows_[0] : rows_[n_ - 1];
      for (Eigen::Index i = 0; i < 3; ++i) r.x1d_rad(i) = T(end.x1d_rad[i]);
      return r;
    }
    std::size_t lo = 0, hi = n_ - 1;  // rows_[lo].t <= t < rows_[hi].t
    while (hi - lo > 1) {
      const std::size_t mid = (lo + hi) / 2;
      (rows_[mid].t_s <= t ? lo : hi) = mid;
    }
    const double t0 = rows_[lo].t_s, t1 = rows_[hi].t_s, h = t1 - t0, s = (t - t0) / h;
    const double s2 = s * s, s3 = s2 * s;
    // Hermite basis and its derivatives in s.
    const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
    const double d00 = 6 * s2 - 6 * s, d10 = 3 * s2 - 4 * s + 1, d01 = -6 * s2 + 6 * s, d11 = 3 * s2 - 2 * s;
    const double e00 = 12 * s - 6, e10 = 6 * s - 4, e01 = -12 * s + 6, e11 = 6 * s - 2;
    for (std::size_t i = 0; i < 3; ++i) {
      const double p0 = rows_[lo].x1d_rad[i], p1 = rows_[hi].x1d_rad[i];
      const double m0 = slope(lo, i), m1 = slope(hi, i);  // per second
      const auto k = static_cast<Eigen::Index>(i);
      r.x1d_rad(k) = T(h00 * p0 + h10 * h * m0 + h01 * p1 + h11 * h * m1);
      r.x1d_dot_rad_s(k) = T((d00 * p0 + d10 * h * m0 + d01 * p1 + d11 * h * m1) / h);
      r.x1d_ddot_rad_s2(k) = T((e00 * p0 + e10 * h * m0 + e01 * p1 + e11 * h * m1) / (h * h));
    }
    return r;
  }

  /// Catmull-Rom slope at row j (one-sided at the ends), rad/s.
  [[nodiscard]] double slope(std::size_t j, std::size_t i) const noexcept {
    const std::size_t a = j == 0 ? 0 : j - 1, b = j + 1 == n_ ? j : j + 1;
    return (rows_[b].x1d_rad[i] - rows_[a].x1d_rad[i]) / (rows_[b].t_s - rows_[a].t_s);
  }

  SinusoidReference<T> sinusoid_;
  ReferenceConfig cfg_;
  bool stepped_ = false;
  const ReferenceRow* rows_ = nullptr;
  std::size_t n_ = 0;
};

}  // namespace svfc::core
