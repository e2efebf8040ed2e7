// Euler-angle kinematics (ZYX: yaw psi, pitch theta, roll phi; body x fwd, y stbd, z down).
// H maps body rates to Euler rates; all functions are pure, allocation-free and O(1).
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace svfc::model {

template <typename T> using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T> using Mat3 = Eigen::Matrix<T, 3, 3>;

/// H(phi, theta): X1_dot = H X2. Singular at cos(theta) = 0; callers check before use.
template <typename T>
[[nodiscard]] Mat3<T> euler_rate_matrix(T phi, T theta) noexcept {
  using std::cos; using std::sin; using std::tan;
  const T sp = sin(phi), cp = cos(phi), tt = tan(theta), ct = cos(theta);
  Mat3<T> h;
  h << T(1), sp * tt, cp * tt,
       T(0), cp, -sp,
       T(0), sp / ct, cp / ct;
  return h;
}

/// H^-1 in closed form; defined for every attitude (it is H that blows up, not its inverse).
template <typename T>
[[nodiscard]] Mat3<T> euler_rate_matrix_inverse(T phi, T theta) noexcept {
  using std::cos; using std::sin;
  const T sp = sin(phi), cp = cos(phi), st = sin(theta), ct = cos(theta);
  Mat3<T> hi;
  hi << T(1), T(0), -st,
        T(0), cp, sp * ct,
        T(0), -sp, cp * ct;
  return hi;
}

/// Exact time derivative of H given the Euler rates (the paper's printed (1,3) entry is wrong).
template <typename T>
[[nodiscard]] Mat3<T> euler_rate_matrix_derivative(T phi, T theta, T phi_dot, T theta_dot) noexcept {
  using std::cos; using std::sin; using std::tan;
  const T sp = sin(phi), cp = cos(phi), st = sin(theta), ct = cos(theta), tt = tan(theta);
  const T sec = T(1) / ct;
  const T sec2 = sec * sec;
  Mat3<T> hd;
  hd << T(0), phi_dot * cp * tt + theta_dot * sp * sec2, -phi_dot * sp * tt + theta_dot * cp * sec2,
        T(0), -phi_dot * sp, -phi_dot * cp,
        T(0), phi_dot * cp * sec + theta_dot * sp * st * sec2, -phi_dot * sp * sec + theta_dot * cp * st * sec2;
  return hd;
}

/// Body-to-earth rotation R_be for ZYX Euler angles.
template <typename T>
[[nodiscard]] Mat3<T> body_to_earth(T phi, T theta, T psi) noexcept {
  using std::cos; using std::sin;
  const T sp = sin(phi), cp = cos(phi), st = sin(theta), ct = cos(theta), ss = sin(psi), cs = cos(psi);
  Mat3<T> r;
  r << ct * cs, sp * st * cs - cp * ss, cp * st * cs + sp * ss,
       ct * ss, sp * st * ss + cp * cs, cp * st * ss - sp * cs,
       -st, sp * ct, cp * ct;
  return r;
}

}  // namespace svfc::model
