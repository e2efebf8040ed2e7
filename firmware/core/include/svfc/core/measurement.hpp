// SPDX-License-Identifier: BSD-3-Clause
// What the controller takes from its sensors at each step (SI units, angles in rad).
#pragma once

#include <cstdint>

#include "svfc/core/math.hpp"

namespace svfc::core {

template <typename T> struct Measurement {
  Vec3<T> euler_rad = Vec3<T>::Zero();         ///< phi, theta, psi.
  Vec3<T> omega_body_rad_s = Vec3<T>::Zero();  ///< p, q, r.
  T v_body_m_s = T(0);                         ///< Lateral body velocity (planing estimate, governors).
  T w_body_m_s = T(0);                         ///< Vertical body velocity (planing estimate, heave, governors).
  Vec5<T> deflection_rad = Vec5<T>::Zero();    ///< Measured deflections (actuator feedback), where valid.
  std::uint8_t deflection_valid = 0;           ///< Bit i: deflection_rad(i) is a fresh measurement.
};

}  // namespace svfc::core
