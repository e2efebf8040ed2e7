// SPDX-License-Identifier: BSD-3-Clause
// Running error analysis (Higham, "Accuracy and Stability of Numerical Algorithms", 2nd ed., section 3.3):
// a value carried with a first-order bound on the absolute error that evaluating it in a scalar T adds. Each
// operation propagates its operands' bounds through its derivative and adds its own rounding, u_T |result|
// times the roundings it is worth (rounding_bound.hpp: 1 for + - * /, a kernel its stated error in units of
// u). Formulas written with it give an error bound for T that depends on the formula and its inputs only,
// never on the code under test. First order: valid while every relative bound is small.
#pragma once

#include <cmath>

#include "rounding_bound.hpp"

namespace svfc::test {

template <typename T> struct Bounded {
  double v = 0.0;  ///< The value, evaluated in double.
  double e = 0.0;  ///< Bound on |value in T - value|.

  /// An input rounded to T: half an ulp of it (none for a value exact in T).
  static Bounded input(double x) {
    return {x, static_cast<double>(static_cast<T>(x)) == x ? 0.0 : unit_roundoff<T>() * std::abs(x)};
  }
  static Bounded exact(double x) { return {x, 0.0}; }
  /// The result of one operation: its propagated bound plus n roundings of the result.
  static Bounded op(double value, double propagated, int n = 1) {
    return {value, propagated + n * unit_roundoff<T>() * std::abs(value)};
  }
};

template <typename T> Bounded<T> operator+(Bounded<T> a, Bounded<T> b) { return Bounded<T>::op(a.v + b.v, a.e + b.e); }
template <typename T> Bounded<T> operator-(Bounded<T> a, Bounded<T> b) { return Bounded<T>::op(a.v - b.v, a.e + b.e); }
template <typename T> Bounded<T> operator-(Bounded<T> a) { return {-a.v, a.e}; }
template <typename T> Bounded<T> operator*(Bounded<T> a, Bounded<T> b) {
  return Bounded<T>::op(a.v * b.v, std::abs(a.v) * b.e + std::abs(b.v) * a.e);
}
template <typename T> Bounded<T> operator/(Bounded<T> a, Bounded<T> b) {
  return Bounded<T>::op(a.v / b.v, a.e / std::abs(b.v) + std::abs(a.v) * b.e / (b.v * b.v));
}
template <typename T> Bounded<T> operator*(double k, Bounded<T> a) { return Bounded<T>::input(k) * a; }

template <typename T> Bounded<T> sin(Bounded<T> a) {
  return Bounded<T>::op(std::sin(a.v), std::abs(std::cos(a.v)) * a.e, tanh_roundings<T>());
}
template <typename T> Bounded<T> cos(Bounded<T> a) {
  return Bounded<T>::op(std::cos(a.v), std::abs(std::sin(a.v)) * a.e, tanh_roundings<T>());
}
template <typename T> Bounded<T> tanh(Bounded<T> a) {
  const double t = std::tanh(a.v);
  return Bounded<T>::op(t, (1.0 - t * t) * a.e, tanh_roundings<T>());
}
template <typename T> Bounded<T> sqrt(Bounded<T> a) {
  const double r = std::sqrt(a.v);
  return Bounded<T>::op(r, a.e / (2.0 * r));
}
/// a^p for a > 0 and p exact.
template <typename T> Bounded<T> pow(Bounded<T> a, double p) {
  const double r = std::pow(a.v, p);
  return Bounded<T>::op(r, std::abs(p * r / a.v) * a.e, pow_roundings<T>());
}
template <typename T> Bounded<T> abs(Bounded<T> a) { return {std::abs(a.v), a.e}; }

}  // namespace svfc::test
