// SPDX-License-Identifier: BSD-3-Clause
// hal/can/svfc.dbc's value tables and FC_STATUS mode signals against the sources they describe: every
// svfc::Status has its number and name in VAL_ 496 Status (and nothing else is there), and the mode bit
// signals sit where protocol.hpp's kMode* constants put them.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>

#include "svfc/hal/can/protocol.hpp"
#include "svfc/status.hpp"

namespace {

std::string dbc_text() {
  std::ifstream in(SVFC_DBC_PATH);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::map<int, std::string> value_table(const std::string& text, const std::string& signal) {
  const std::regex line("VAL_ 496 " + signal + " ([^;]*);");
  std::smatch m;
  std::map<int, std::string> out;
  if (!std::regex_search(text, m, line)) return out;
  const std::string body = m[1];
  const std::regex pair(R"((\d+) \"([a-z_]+)\")");
  for (std::sregex_iterator it(body.begin(), body.end(), pair), end; it != end; ++it) {
    out[std::stoi((*it)[1])] = (*it)[2];
  }
  return out;
}

TEST(DbcValues, StatusTableIsTheStatusVocabulary) {
  const std::map<int, std::string> table = value_table(dbc_text(), "Status");
  ASSERT_EQ(table.size(), svfc::kAllStatuses.size());
  for (svfc::Status s : svfc::kAllStatuses) {
    const int n = static_cast<int>(s);
    ASSERT_EQ(table.count(n), 1u) << "no VAL_ entry for " << svfc::to_string(s) << " = " << n;
    EXPECT_EQ(table.at(n), svfc::to_string(s));
  }
}

TEST(DbcValues, ModeSignalsSitOnTheProtocolsBits) {
  const std::string text = dbc_text();
  struct Bit {
    const char* name;
    unsigned mask;
  };
  namespace can = svfc::hal::can;
  // Byte 3 of FC_STATUS starts at bit 24 of the little-endian payload; a mask's lowest set bit is the offset.
  const Bit bits[] = {{"TriggerEnabled", can::kModeTriggerEnabled},
                      {"SampleStale", can::kModeSampleStale},
                      {"CommandHeld", can::kModeHolding},
                      {"NodeMode", can::kModeNodeMask},
                      {"Intrusion", can::kModeIntrusion}};
  for (const Bit& b : bits) {
    const std::regex sg(std::string(" SG_ ") + b.name + R"( : (\d+)\|(\d+)@1\+)");
    std::smatch m;
    ASSERT_TRUE(std::regex_search(text, m, sg)) << b.name;
    const int offset = __builtin_ctz(b.mask), width = __builtin_popcount(b.mask);
    EXPECT_EQ(std::stoi(m[1]), 24 + offset) << b.name;
    EXPECT_EQ(std::stoi(m[2]), width) << b.name;
  }
  EXPECT_EQ(can::kModeNodeShift, static_cast<unsigned>(__builtin_ctz(can::kModeNodeMask)));
  const std::map<int, std::string> modes = value_table(text, "NodeMode");
  EXPECT_EQ(modes, (std::map<int, std::string>{{0, "normal"}, {1, "degraded"}, {2, "failsafe"}, {3, "coasting"}}));
}

}  // namespace
