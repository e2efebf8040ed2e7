// SPDX-License-Identifier: BSD-3-Clause
// Shared by the CSV fuzz targets (reference_table, schedule): line counting as std::getline sees the text.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace svfc::fuzz {

struct CsvLines {
  long lines = 0;      ///< Lines std::getline returns.
  long non_blank = 0;  ///< Of those, lines with something other than spaces, tabs and one final CR.
};

inline CsvLines count_lines(std::string_view text) {
  CsvLines n;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t nl = text.find('\n', at);
    std::string_view line = text.substr(at, nl == std::string_view::npos ? std::string_view::npos : nl - at);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    ++n.lines;
    if (line.find_first_not_of(" \t") != std::string_view::npos) ++n.non_blank;
    if (nl == std::string_view::npos) break;
    at = nl + 1;
  }
  return n;
}

/// The line number of "NAME:LINE[: ...]", or -1.
inline long line_of(const std::string& where, const std::string& name) {
  if (where.rfind(name + ":", 0) != 0) return -1;
  std::string n = where.substr(name.size() + 1);
  n = n.substr(0, n.find(':'));
  if (n.empty() || n.size() > 9 || n.find_first_not_of("0123456789") != std::string::npos) return -1;
  return std::stol(n);
}

}  // namespace svfc::fuzz
