// SPDX-License-Identifier: BSD-3-Clause
// Fuzz target: the open-loop actuator schedule CSV (svsim open-loop --actuators; svsim::parse_schedule,
// the text entry point read_schedule uses). Invariants:
//   - no sanitizer report, no crash, no assertion; nothing thrown but ConfigError;
//   - a refusal names the file and, when the problem is on a line, a line of it;
//   - accepted rows are one per non-blank line after the header, at least one, t from 0 and strictly
//     increasing, every value finite.
#include <cmath>
#include <sstream>
#include <string>
#include <string_view>

#include "csv_support.hpp"
#include "fuzz_support.hpp"
#include "svsim/runners/open_loop.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const svfc::fuzz::CsvLines n = svfc::fuzz::count_lines(text);
  const std::string name = "fuzz.csv";
  std::istringstream in(text);
  std::vector<svsim::ScheduleRow> rows;
  try {
    rows = svsim::parse_schedule(in, name);
  } catch (const svsim::ConfigError& e) {
    const std::string m = e.what();
    const long line = svfc::fuzz::line_of(m, name);
    FUZZ_CHECK(m.rfind(name + ": ", 0) == 0 || (line >= 1 && line <= n.lines), "the error names no file or line: " + m);
    return 0;
  }
  FUZZ_CHECK(static_cast<long>(rows.size()) == n.non_blank - 1, "rows are not the non-blank lines after the header");
  FUZZ_CHECK(!rows.empty() && rows[0].t_s == 0.0, "the first row is not at t = 0");
  for (std::size_t i = 0; i < rows.size(); ++i) {
    FUZZ_CHECK(std::isfinite(rows[i].t_s) && rows[i].u_rad.allFinite(),
               "a non-finite value in row " + std::to_string(i));
    FUZZ_CHECK(i == 0 || rows[i].t_s > rows[i - 1].t_s, "t does not increase strictly at row " + std::to_string(i));
  }
  return 0;
}
