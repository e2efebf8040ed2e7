// SPDX-License-Identifier: BSD-3-Clause
// Forces on the supercavitating vehicle (docs/model.md 2.3 "The cavity at the tail" to 2.6 "Planing"):
// Logvinovich cavity at the tail, cavitator, four tail fins, planing. Shared by the simulator's
// plant and the controller's internal model. Construction does the transcendental set-up once;
// every per-step call is O(1), allocation-free and noexcept.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <type_traits>

#include "svfc/model/scalar_math.hpp"
#include "svfc/model/vehicle_params.hpp"

namespace svfc::model {

/// Cavity radius and contraction rate at the tail, for the given parameters (double, set-up time).
struct CavityAtTail {
  double radius_m;           ///< Rc
  double contraction_m_s;    ///< Rc_dot > 0: the cavity narrows towards the tail.
  double planing_onset_rad;  ///< alpha_thr = (Rc - R) / L
  bool valid;                ///< false when the formulas leave their domain (K1 <= 0 or K2 <= 0).
};

[[nodiscard]] inline CavityAtTail cavity_at_tail(const VehicleParams& p) noexcept {
#if defined(SVFC_CONSTRAINED_FLASH) && SVFC_CONSTRAINED_FLASH
  // The 64 KiB board images: double pow and its 4 KiB of tables are used nowhere else there (the law flies
  // powf), and exp(y log x) gives the same value to a few ulp (set-up time only; the self-test's reference
  // comparison holds). Every other build keeps std::pow, so the host's numbers stay bit for bit.
  const auto power = [](double x, double y) { return std::exp(y * std::log(x)); };
#else
  const auto power = [](double x, double y) { return std::pow(x, y); };
#endif
  const double sigma = p.cavitation_number;
  const double a = std::sqrt(0.82 * (1.0 + sigma) / sigma);
  const double s = 1.92 / sigma - 3.0;
  const double k1 = (p.length_m / p.cavitator_radius_m) / s - 1.0;
  const double c = 1.0 - 4.5 * sigma / (1.0 + sigma);
  CavityAtTail out{0.0, 0.0, 0.0, false};
  if (!(s > 0.0) || !(k1 > 0.0)) return out;
  const double k2 = 1.0 - c * power(k1, 40.0 / 17.0);
  if (!(k2 > 0.0)) return out;
  out.radius_m = p.cavitator_radius_m * a * std::sqrt(k2);
  out.contraction_m_s = (20.0 / 17.0) * a * p.speed_m_s * c * power(k1, 23.0 / 17.0) / (std::sqrt(k2) * s);
  out.planing_onset_rad = (out.radius_m - p.tail_radius_m) / p.length_m;
  out.valid = true;
  return out;
}

/// Planing force in body axes (N) and whether the tail touches the cavity wall.
template <typename T> struct PlaningForce {
  T fy_n;
  T fz_n;
  T immersion_depth_m;
  bool planing;
};

/// The loads of the deflections alone (cavitator and fins, N): constant while u is held, so the plant
/// computes them once per RK4 step, not once per derivative.
template <typename T> struct DeflectionLoads {
  T f_cav_z;  ///< -C1 sin(delta_c)
  T f_fin_y;  ///< f1 - f3
  T f_fin_z;  ///< f2 - f4
  T f_sum;    ///< f1 + f2 + f3 + f4 (roll)
};

/// Body forces and moments (N, N m) about the centre of mass, excluding gravity and thrust.
template <typename T> struct BodyLoads {
  Eigen::Matrix<T, 3, 1> force_n;  ///< x component is zero: cavitator drag is balanced by thrust.
  Eigen::Matrix<T, 3, 1> moment_n_m;
  PlaningForce<T> planing;
};

/// The vehicle's force model, pre-computed for scalar T.
template <typename T> class VehicleModel {
 public:
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  using Vec5 = Eigen::Matrix<T, 5, 1>;
  using Mat35 = Eigen::Matrix<T, 3, 5>;

  explicit VehicleModel(const VehicleParams& p) noexcept
      : cavity_(cavity_at_tail(p)),
        speed_(T(p.speed_m_s)),
        lc_(T(p.cavitator_arm_m)),
        lf_(T(p.tail_arm_m())),
        length_(T(p.length_m)),
        tail_radius_(T(p.tail_radius_m)),
        roll_arm_(T(p.roll_arm_m)),
        inertia_(T(p.jx_kg_m2), T(p.jy_kg_m2), T(p.jz_kg_m2)) {
    const double q = 0.5 * p.water_density_kg_m3 * p.speed_m_s * p.speed_m_s;
    const double sc = kPi * p.cavitator_radius_m * p.cavitator_radius_m;
    const double c1 = q * sc * p.cavitator_drag_coeff * (1.0 + p.cavitation_number);
    const double c2 = q * p.fin_area_m2 * p.cavitator_drag_coeff * p.fin_effectiveness;
    c1_ = T(c1);
    c2_ = T(c2);
    for (std::size_t i = 0; i < kFinCount; ++i) fin_gain_[i] = c2_ * T(p.immersion_ratio[i]);
    onset_ = T(cavity_.planing_onset_rad);
    gap_ = T(cavity_.radius_m - p.tail_radius_m);
    const double sign = p.immersion_sign == ImmersionSign::plus    ? 1.0
                        : p.immersion_sign == ImmersionSign::minus ? -1.0
                                                                   : 0.0;
    immersion_offset_ = T(sign * cavity_.contraction_m_s / p.speed_m_s);
    planing_scale_ = T(p.water_density_kg_m3 * p.speed_m_s * p.speed_m_s * kPi * p.tail_radius_m * p.tail_radius_m);

    const double jx = p.jx_kg_m2, jy = p.jy_kg_m2, jz = p.jz_kg_m2, rs = p.roll_arm_m, lf = p.tail_arm_m();
    const std::array<double, kFinCount>& im = p.immersion_ratio;
    Eigen::Matrix<double, 3, 5> b;
    b << 0.0, c2 * im[0] * rs / jx, c2 * im[1] * rs / jx, c2 * im[2] * rs / jx, c2 * im[3] * rs / jx,
        c1 * p.cavitator_arm_m / jy, 0.0, c2 * im[1] * lf / jy, 0.0, -c2 * im[3] * lf / jy, 0.0, -c2 * im[0] * lf / jz,
        0.0, c2 * im[2] * lf / jz, 0.0;
    b_ = b.cast<T>();
  }

  [[nodiscard]] const CavityAtTail& cavity() const noexcept { return cavity_; }
  /// C1 = 0.5 rho V^2 Sc Cx0 (1 + sigma), N.
  [[nodiscard]] T cavitator_coeff_n() const noexcept { return c1_; }
  /// C2 = 0.5 rho V^2 S Cx0 n, N/rad.
  [[nodiscard]] T fin_coeff_n_per_rad() const noexcept { return c2_; }
  [[nodiscard]] const Vec3& inertia_kg_m2() const noexcept { return inertia_; }
  [[nodiscard]] T tail_arm_m() const noexcept { return lf_; }
  [[nodiscard]] T cavitator_arm_m() const noexcept { return lc_; }
  /// B of X2_dot = B u + Mplane + D (sin(delta_c) linearised), rad/s^2 per rad.
  [[nodiscard]] const Mat35& control_matrix() const noexcept { return b_; }

  /// Logvinovich planing force from the body velocity (v, w) and rates (q, r). The force acts along the
  /// direction phi_im = atan2(beta_n, alpha_n) of the tail's deviation: double evaluates sin and cos of
  /// atan2 (the host's bits); float uses sin(phi_im) = beta_n / alpha_nt and cos(phi_im) = alpha_n / alpha_nt
  /// (no atan2) and one sin_cos kernel for alpha_im. Float cost: about 60 Cortex-M7 instructions.
  [[nodiscard]] PlaningForce<T> planing(T v_m_s, T w_m_s, T q_rad_s, T r_rad_s) const noexcept {
    using std::atan2;
    using std::cos;
    using std::sin;
    using std::sqrt;
    const T alpha_n = (w_m_s - lc_ * q_rad_s) / speed_;
    const T beta_n = (v_m_s + lc_ * r_rad_s) / speed_;
    const T alpha_nt = sqrt(alpha_n * alpha_n + beta_n * beta_n);
    if (!(alpha_nt > onset_)) return {T(0), T(0), T(0), false};
    const T h = length_ * alpha_nt - gap_;
    const T alpha_im = alpha_nt + immersion_offset_;
    const T ratio = gap_ / (h + gap_);
    if constexpr (std::is_same_v<T, float>) {
      const SinCos<T> im = sin_cos(alpha_im);
      const T f = planing_scale_ * im.sin * im.cos * (T(1) - ratio * ratio) * (tail_radius_ + h) /
                  (tail_radius_ + T(2) * h);
      if (!(alpha_nt > T(0))) return {T(0), -f, h, true};  // onset <= 0 and no deviation: atan2(0, 0) = 0
      const T f_over = f / alpha_nt;
      return {-f_over * beta_n, -f_over * alpha_n, h, true};
    } else {
      const T f = planing_scale_ * sin(alpha_im) * cos(alpha_im) * (T(1) - ratio * ratio) * (tail_radius_ + h) /
                  (tail_radius_ + T(2) * h);
      const T phi_im = atan2(beta_n, alpha_n);
      return {-f * sin(phi_im), -f * cos(phi_im), h, true};
    }
  }

  /// Mplane: angular acceleration of the planing moment, rad/s^2.
  [[nodiscard]] Vec3 planing_acceleration(const PlaningForce<T>& f) const noexcept {
    return Vec3(T(0), lf_ * f.fz_n / inertia_.y(), -lf_ * f.fy_n / inertia_.z());
  }

  /// D: gyroscopic coupling, rad/s^2.
  [[nodiscard]] Vec3 gyroscopic_acceleration(const Vec3& omega_body_rad_s) const noexcept {
    const T p = omega_body_rad_s.x(), q = omega_body_rad_s.y(), r = omega_body_rad_s.z();
    const Vec3& j = inertia_;
    return Vec3(q * r * (j.y() - j.z()) / j.x(), p * r * (j.z() - j.x()) / j.y(), p * q * (j.x() - j.y()) / j.z());
  }

  /// Cavitator and fin forces for deflections u = [delta_c, delta_f1..4] (rad, sin(delta_c) not linearised).
  [[nodiscard]] DeflectionLoads<T> deflection_loads(const Vec5& u_rad) const noexcept {
    using std::sin;
    std::array<T, kFinCount> f{};
    T f_sum = T(0);
    for (std::size_t i = 0; i < kFinCount; ++i) {
      f[i] = fin_gain_[i] * u_rad(static_cast<Eigen::Index>(i + 1));
      f_sum += f[i];
    }
    return {-c1_ * sin(u_rad(0)), f[0] - f[2], f[1] - f[3], f_sum};
  }

  /// Cavitator, fin and planing loads for the deflection loads d and the body velocity and rates.
  [[nodiscard]] BodyLoads<T> loads(const DeflectionLoads<T>& d, T v_m_s, T w_m_s, T q_rad_s,
                                   T r_rad_s) const noexcept {
    BodyLoads<T> out;
    out.planing = planing(v_m_s, w_m_s, q_rad_s, r_rad_s);
    const T fy = d.f_fin_y + out.planing.fy_n;
    const T fz = d.f_cav_z + d.f_fin_z + out.planing.fz_n;
    out.force_n = Vec3(T(0), fy, fz);
    // r x F with the cavitator at +Lc and the tail at -Lf on the body x axis.
    out.moment_n_m = Vec3(roll_arm_ * d.f_sum, -lc_ * d.f_cav_z + lf_ * (d.f_fin_z + out.planing.fz_n),
                          -lf_ * (d.f_fin_y + out.planing.fy_n));
    return out;
  }
  /// The same for deflections u.
  [[nodiscard]] BodyLoads<T> loads(const Vec5& u_rad, T v_m_s, T w_m_s, T q_rad_s, T r_rad_s) const noexcept {
    return loads(deflection_loads(u_rad), v_m_s, w_m_s, q_rad_s, r_rad_s);
  }

 private:
  CavityAtTail cavity_;
  T speed_, lc_, lf_, length_, tail_radius_, roll_arm_;
  Vec3 inertia_;
  T c1_{}, c2_{};
  std::array<T, kFinCount> fin_gain_{};
  T onset_{}, gap_{}, immersion_offset_{}, planing_scale_{};
  Mat35 b_;
};

}  // namespace svfc::model
