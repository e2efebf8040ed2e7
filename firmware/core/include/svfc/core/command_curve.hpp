// SPDX-License-Identifier: BSD-3-Clause
// The predicted hold's command curve (trigger.hold = predicted, docs/model.md 4.12): between two events each
// actuator follows
//   u_j(t) = clamp(u0_j + b_j s + c_j s^2, -travel_j, travel_j),   s = min(t, span),
// t the time since the event, instead of holding u0_j. b and c are the least-squares quadratic through u0 of
// the commands the firmware's own closed loop would send over the span (Controller::forecast()); after the
// span the curve holds its end value. Pure math: no allocation, no state beyond the coefficients.
#pragma once

#include <algorithm>
#include <cstdint>

#include "svfc/core/math.hpp"

namespace svfc::core {

/// The curve an event sends. Cost: O(5) per at().
template <typename T> struct CommandCurve {
  Vec5<T> u0_rad = Vec5<T>::Zero();
  Vec5<T> slope_rad_s = Vec5<T>::Zero();       ///< b
  Vec5<T> curvature_rad_s2 = Vec5<T>::Zero();  ///< c (half the second derivative)
  T span_s = T(0);

  /// The command t_s seconds after the event, within travel (a command outside travel never leaves).
  void at(T t_s, const Vec5<T>& travel_rad, Vec5<T>& out) const noexcept {
    const T s = std::clamp(t_s, T(0), span_s);
    for (Eigen::Index i = 0; i < 5; ++i) {
      out(i) = std::clamp(u0_rad(i) + slope_rad_s(i) * s + curvature_rad_s2(i) * s * s, -travel_rad(i), travel_rad(i));
    }
  }
};

/// The least-squares fit of y_k - u0 = b t_k + c t_k^2 over the samples k = 1..n, t_k = k dt, accumulated one
/// sample at a time (no buffer). The normal equations
///   [S2 S3; S3 S4] [b; c] = [sum t y; sum t^2 y],   S_m = dt^m sum_{k=1..n} k^m,
/// have the closed-form sums S2 = n(n+1)(2n+1)/6, S3 = (n(n+1)/2)^2, S4 = n(n+1)(2n+1)(3n^2+3n-1)/30 (times
/// dt^m); their determinant is positive for n >= 2. n = 1 fits the line through the one sample (c = 0); n = 0
/// holds u0. The sums are formed in double whatever T is, so a float build fits like the double one to T's
/// rounding of the result. O(5) per add(), O(5) for finish().
template <typename T> class CurveFit {
 public:
  void start(const Vec5<T>& u0, T dt) noexcept {
    u0_ = u0;
    dt_ = double(dt);
    n_ = 0;
    ty_.setZero();
    t2y_.setZero();
  }
  /// The command of sample n + 1 (t = (n + 1) dt).
  void add(const Vec5<T>& u) noexcept {
    ++n_;
    const double t = dt_ * double(n_);
    for (Eigen::Index i = 0; i < 5; ++i) {
      const double y = double(u(i)) - double(u0_(i));
      ty_(i) += t * y;
      t2y_(i) += t * t * y;
    }
  }
  [[nodiscard]] std::uint32_t samples() const noexcept { return n_; }
  /// The curve over the samples added (span n dt).
  [[nodiscard]] CommandCurve<T> finish() const noexcept {
    CommandCurve<T> c;
    c.u0_rad = u0_;
    c.span_s = T(dt_ * double(n_));
    if (n_ == 0) return c;
    const double n = double(n_), dt2 = dt_ * dt_;
    const double s2 = dt2 * n * (n + 1.0) * (2.0 * n + 1.0) / 6.0;
    if (n_ == 1) {
      for (Eigen::Index i = 0; i < 5; ++i) c.slope_rad_s(i) = T(ty_(i) / s2);
      return c;
    }
    const double s3 = dt2 * dt_ * (n * (n + 1.0) / 2.0) * (n * (n + 1.0) / 2.0);
    const double s4 = dt2 * dt2 * n * (n + 1.0) * (2.0 * n + 1.0) * (3.0 * n * n + 3.0 * n - 1.0) / 30.0;
    const double det = s2 * s4 - s3 * s3;
    for (Eigen::Index i = 0; i < 5; ++i) {
      c.slope_rad_s(i) = T((ty_(i) * s4 - t2y_(i) * s3) / det);
      c.curvature_rad_s2(i) = T((s2 * t2y_(i) - s3 * ty_(i)) / det);
    }
    return c;
  }

 private:
  Vec5<T> u0_ = Vec5<T>::Zero();
  Eigen::Matrix<double, 5, 1> ty_ = Eigen::Matrix<double, 5, 1>::Zero(), t2y_ = Eigen::Matrix<double, 5, 1>::Zero();
  double dt_ = 0.0;
  std::uint32_t n_ = 0;
};

/// The curve through u0, u0 + mid at T/2 and u0 + end at T (T = the span, > 0): b = (4 mid - end) / T and
/// c = 2 (end - 2 mid) / T^2; u0 and the span are kept. What an actuator node computes from an ACT_CRV frame.
template <typename T> [[nodiscard]] CommandCurve<T> curve_through(const CommandCurve<T>& base, const Vec5<T>& mid,
                                                                  const Vec5<T>& end) noexcept {
  CommandCurve<T> c = base;
  const T span = base.span_s;
  for (Eigen::Index i = 0; i < 5; ++i) {
    c.slope_rad_s(i) = (T(4) * mid(i) - end(i)) / span;
    c.curvature_rad_s2(i) = T(2) * (end(i) - T(2) * mid(i)) / (span * span);
  }
  return c;
}

/// A grid of curve points as a frame carries them: the LSB and the largest raw magnitudes of the two fields.
struct CurveGrid {
  double lsb_rad = 0.0;
  std::int32_t mid_max = 0, end_max = 0;
};

/// A curve on a bus's grids of points (ACT_CRV): its changes at T/2 and T (mid = b T/2 + c T^2/4, end = b T + c
/// T^2) rounded to the `fine` grid when both round into its fields, else to the `coarse` one (clamped to its
/// fields), and such that the curve through them is still within the slew rate over the span: the rate b + 2 c s
/// is linear in s, so it is bounded by its ends, |4 mid - end| / T and |3 end - 4 mid| / T <= slew_step / dt. Of
/// the nine grid points next to the rounded pair the nearest that keeps both (or the flat curve, mid = end = 0,
/// which always does). A coarse pair that lands inside the fine fields is expressed on the fine grid, as the
/// frame then carries it (hal/can/protocol.hpp: the finest grid that fits), so the points returned are exactly
/// what a receiver decodes. Returns the curve through them (curve_through) and the points in `mid`, `end`.
/// O(5 x 9).
template <typename T> [[nodiscard]] CommandCurve<T> quantise_curve(const CommandCurve<T>& in, const CurveGrid& fine,
                                                                   const CurveGrid& coarse, const Vec5<T>& slew_step,
                                                                   T dt, Vec5<T>& mid, Vec5<T>& end) noexcept {
  using std::abs;
  using std::nearbyint;
  const double span = double(in.span_s);
  const auto inside = [](double raw, std::int32_t max) { return abs(raw) <= double(max); };
  for (Eigen::Index i = 0; i < 5; ++i) {
    const double b = double(in.slope_rad_s(i)), c = double(in.curvature_rad_s2(i));
    const double m = b * span / 2.0 + c * span * span / 4.0, e = b * span + c * span * span;
    const double reach = double(slew_step(i)) / double(dt) * span * (1.0 + 1e-12);
    const bool on_fine =
        inside(nearbyint(m / fine.lsb_rad), fine.mid_max) && inside(nearbyint(e / fine.lsb_rad), fine.end_max);
    const CurveGrid& g = on_fine ? fine : coarse;
    const double nm = double(g.mid_max), ne = double(g.end_max);
    const double rm = std::clamp(nearbyint(m / g.lsb_rad), -nm, nm), re = std::clamp(nearbyint(e / g.lsb_rad), -ne, ne);
    double best_m = 0.0, best_e = 0.0, best_d = -1.0;
    for (int dm = -1; dm <= 1; ++dm) {
      for (int de = -1; de <= 1; ++de) {
        const double qm = std::clamp(rm + dm, -nm, nm) * g.lsb_rad, qe = std::clamp(re + de, -ne, ne) * g.lsb_rad;
        if (abs(4.0 * qm - qe) > reach || abs(3.0 * qe - 4.0 * qm) > reach) continue;
        const double d = (qm - m) * (qm - m) + (qe - e) * (qe - e);
        if (best_d < 0.0 || d < best_d) {
          best_d = d;
          best_m = qm;
          best_e = qe;
        }
      }
    }
    const double fm = nearbyint(best_m / fine.lsb_rad), fe = nearbyint(best_e / fine.lsb_rad);
    if (!on_fine && inside(fm, fine.mid_max) && inside(fe, fine.end_max)) {
      best_m = fm * fine.lsb_rad;
      best_e = fe * fine.lsb_rad;
    }
    mid(i) = T(best_m);
    end(i) = T(best_e);
  }
  return curve_through(in, mid, end);
}

}  // namespace svfc::core
