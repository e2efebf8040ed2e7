// SPDX-License-Identifier: BSD-3-Clause
// Forward error bounds for results computed in a scalar type T, so that one test can hold the float path the
// board flies and the double path the host flies to the same derivation.
//
// The model (Higham, "Accuracy and Stability of Numerical Algorithms", 2nd ed., sections 2.2 and 3.1): each
// IEEE operation returns x (1 + d) with |d| <= u, u = eps / 2 the unit roundoff (2^-24 for float, 2^-53 for
// double). A result built from terms t_j along a path of at most n roundings then differs from the exact
// value by at most gamma_n sum_j |t_j|, gamma_n = n u / (1 - n u). An elementary kernel counts as as many
// roundings as its documented relative error is worth in units of u: svfc::model's float kernels
// (scalar_math.hpp) state tanh 3e-7 and pow_pos 4e-7, that is 5.03 u and 6.71 u, so 6 and 7; libm's double
// functions are within one ulp, 2 u.
#pragma once

#include <limits>
#include <type_traits>

namespace svfc::test {

/// u of T: half the distance from 1 to the next representable value.
template <typename T> constexpr double unit_roundoff() noexcept {
  return static_cast<double>(std::numeric_limits<T>::epsilon()) / 2.0;
}

/// gamma_n of T (n u / (1 - n u)).
template <typename T> constexpr double gamma(int n) noexcept {
  const double nu = n * unit_roundoff<T>();
  return nu / (1.0 - nu);
}

/// Roundings one tanh call costs in T (its relative error in units of u).
template <typename T> constexpr int tanh_roundings() noexcept { return std::is_same_v<T, float> ? 6 : 2; }
/// Roundings one pow call costs in T.
template <typename T> constexpr int pow_roundings() noexcept { return std::is_same_v<T, float> ? 7 : 2; }

/// The bound gamma_n * magnitude, where magnitude is the sum of the absolute values of every term the result
/// is built from (its condition: cancellation among the terms does not shrink it).
template <typename T> constexpr double rounding_bound(double magnitude, int roundings) noexcept {
  return gamma<T>(roundings) * magnitude;
}

}  // namespace svfc::test
