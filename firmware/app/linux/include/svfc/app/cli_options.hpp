// SPDX-License-Identifier: BSD-3-Clause
// CLI11 validators for the numeric options of svfc and svsim, so that both programs read numbers by the same
// rules as their configuration keys (config.hpp): CLI11's own conversions take hexadecimal, blanks, NaN, inf,
// and wrap a negative whole number into an unsigned one. Header-only; the host programs only.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <string>

#include "svfc/app/config.hpp"

namespace svfc::config {

/// A number option: a finite decimal number inside r, without blanks.
inline CLI::Validator number_in(Range r) {
  return CLI::Validator(
      [r](std::string& text) -> std::string {
        if (text.find_first_of(" \t\n\r") != std::string::npos) return "a number without blanks, got '" + text + "'";
        double x = 0.0;
        return parse_number(text, r, x);
      },
      "NUMBER", "finite number");
}

/// A whole-number option: decimal digits only (no sign), at most max.
inline CLI::Validator whole_in(std::uint64_t max) {
  return CLI::Validator(
      [max](std::string& text) -> std::string {
        std::uint64_t x = 0;
        return parse_whole(text, max, x);
      },
      "UINT", "whole number");
}

}  // namespace svfc::config
