// SPDX-License-Identifier: BSD-3-Clause
// Fuzz target: the reference table CSV (reference.table; config::load_reference_table, which svfc and svsim
// call with the configured path): the input is the file's content, written to a private temporary file.
// Invariants:
//   - no sanitizer report, no crash, no assertion;
//   - a refusal names the key reference.table, gives a reason and names the file (with a line of it when
//     the problem is on one), and leaves no rows;
//   - accepted rows are one per non-blank line after the header, at least two and at most 1,000,000, t
//     from 0 and strictly increasing, every value finite;
//   - the reference generator follows an accepted table in double and float without a sanitizer report, and
//     holds the first and last rows exactly outside the table.
#include <cmath>
#include <string>
#include <string_view>

#include "csv_support.hpp"
#include "fuzz_support.hpp"
#include "svfc/app/config.hpp"
#include "svfc/core/reference_generator.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace cfg = svfc::config;
  static const svfc::fuzz::TempFile file(".csv");
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const svfc::fuzz::CsvLines n = svfc::fuzz::count_lines(text);
  cfg::FirmwareConfig c{};
  c.reference_table = file.write(text);
  c.table_rows.push_back({1.0, {2.0, 3.0, 4.0}});  // replaced or cleared
  const std::optional<cfg::Error> e = cfg::load_reference_table(c);
  if (e) {
    const long line = svfc::fuzz::line_of(e->where, c.reference_table);
    FUZZ_CHECK(e->key == "reference.table" && !e->reason.empty(), "error " + e->message());
    FUZZ_CHECK(
        (line >= 1 && line <= n.lines) || (e->where.empty() && e->reason.find(c.reference_table) != std::string::npos),
        "the error names no line and no file: " + e->message());
    FUZZ_CHECK(c.table_rows.empty(), "rows left after an error");
    return 0;
  }
  const auto& rows = c.table_rows;
  FUZZ_CHECK(static_cast<long>(rows.size()) == n.non_blank - 1, "rows are not the non-blank lines after the header");
  FUZZ_CHECK(rows.size() >= 2 && rows.size() <= 1000000, "row count " + std::to_string(rows.size()));
  FUZZ_CHECK(rows[0].t_s == 0.0, "the first row is not at t = 0");
  for (std::size_t i = 0; i < rows.size(); ++i) {
    FUZZ_CHECK(std::isfinite(rows[i].t_s) && std::isfinite(rows[i].x1d_rad[0]) && std::isfinite(rows[i].x1d_rad[1]) &&
                   std::isfinite(rows[i].x1d_rad[2]),
               "a non-finite value in row " + std::to_string(i));
    FUZZ_CHECK(i == 0 || rows[i].t_s > rows[i - 1].t_s, "t does not increase strictly at row " + std::to_string(i));
  }
  svfc::core::ReferenceGenerator<double> gd(svfc::core::ReferenceConfig{});
  svfc::core::ReferenceGenerator<float> gf(svfc::core::ReferenceConfig{});
  gd.set_table(rows.data(), rows.size());
  gf.set_table(rows.data(), rows.size());
  const svfc::core::ReferenceRow& first = rows.front();
  const svfc::core::ReferenceRow& last = rows.back();
  for (const auto& [t, end] : {std::pair{-1.0, &first}, std::pair{0.0, &first}, std::pair{last.t_s, &last},
                               std::pair{last.t_s + 1.0, &last}}) {
    const svfc::core::Reference<double> r = gd.at(t);
    for (Eigen::Index i = 0; i < 3; ++i) {
      FUZZ_CHECK(r.x1d_rad(i) == end->x1d_rad[i] && r.x1d_dot_rad_s(i) == 0.0 && r.x1d_ddot_rad_s2(i) == 0.0,
                 "the reference is not held at the table's ends (t = " + std::to_string(t) + ")");
    }
    (void)gf.at(t);
  }
  for (std::size_t i = 0; i + 1 < rows.size() && i < 4096; ++i) {
    const double mid = rows[i].t_s + 0.5 * (rows[i + 1].t_s - rows[i].t_s);
    (void)gd.at(mid);
    (void)gf.at(mid);
  }
  return 0;
}
