// SPDX-License-Identifier: BSD-3-Clause
// Campaigns: the grid and the draws follow from their definitions, shards partition the runs, merged shards
// and resumed campaigns give exactly the rows of one uninterrupted run.
#include "svsim/campaign/campaign.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace svsim {
namespace {

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

std::string temp_path(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "svsim_campaign_test";
  std::filesystem::create_directories(dir);
  const std::filesystem::path p = dir / name;
  std::filesystem::remove(p);
  return p.string();
}

TEST(Campaign, GridRangeIncludesBothEnds) {
  // 0:1:5 is five evenly spaced values, ends included: 0, 0.25, 0.5, 0.75, 1 (exact in binary).
  const GridAxis g = parse_grid("trigger.a_et=0:1:5");
  EXPECT_EQ(g.key, "trigger.a_et");
  EXPECT_EQ(g.values, (std::vector<std::string>{"0", "0.25", "0.5", "0.75", "1"}));
  EXPECT_EQ(parse_grid("trigger.a_et=0.1, 0.2").values, (std::vector<std::string>{"0.1", "0.2"}));
}

TEST(Campaign, BadSpecificationsAreRefusedNamingTheOption) {
  EXPECT_THROW((void)parse_grid("no.such.key=1,2"), ConfigError);
  EXPECT_THROW((void)parse_grid("trigger.a_et"), ConfigError);
  EXPECT_THROW((void)parse_grid("trigger.a_et=1,,2"), ConfigError);
  EXPECT_THROW((void)parse_grid("trigger.a_et=0:1:0"), ConfigError);
  EXPECT_THROW((void)parse_distribution("trigger.a_et=uniform(2,1)"), ConfigError);
  EXPECT_THROW((void)parse_distribution("trigger.a_et=loguniform(0,1)"), ConfigError);
  EXPECT_THROW((void)parse_distribution("trigger.a_et=cauchy(0,1)"), ConfigError);
  EXPECT_THROW((void)parse_distribution("trigger.a_et=normal(0,-1)"), ConfigError);
  CampaignSpec s;
  EXPECT_THROW(parse_shard("3/2", s), ConfigError);
  EXPECT_THROW(parse_shard("0/2", s), ConfigError);
  EXPECT_THROW(parse_shard("1.5/2", s), ConfigError);
  parse_shard("2/3", s);
  EXPECT_EQ(s.shard, 2);
  EXPECT_EQ(s.shards, 3);
}

TEST(Campaign, GridIsTheCartesianProductLastKeyFastest) {
  CampaignSpec s;
  s.grid.push_back(parse_grid("trigger.a_et=1,2"));
  s.grid.push_back(parse_grid("trigger.g_et=3,4,5"));
  const std::vector<RunPoint> runs = enumerate_runs(s);
  ASSERT_EQ(runs.size(), 6u);
  const char* expect[6][2] = {{"1", "3"}, {"1", "4"}, {"1", "5"}, {"2", "3"}, {"2", "4"}, {"2", "5"}};
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(runs[i].index, static_cast<long>(i));
    ASSERT_EQ(runs[i].settings.size(), 2u);
    EXPECT_EQ(runs[i].settings[0].second, expect[i][0]);
    EXPECT_EQ(runs[i].settings[1].second, expect[i][1]);
  }
}

TEST(Campaign, DrawsFollowTheirDistributionAndTheSeed) {
  CampaignSpec s;
  s.mc_runs = 4000;
  s.seed = 11;
  s.distributions.push_back(parse_distribution("plant.scale.mass_kg=uniform(0.8,1.2)"));
  s.distributions.push_back(parse_distribution("init.dtheta_rad=normal(0.1,0.2)"));
  s.distributions.push_back(parse_distribution("trigger.a_et=loguniform(0.01,1)"));
  const std::vector<RunPoint> runs = enumerate_runs(s);
  ASSERT_EQ(runs.size(), 4000u);
  double sum_u = 0, sum_n = 0, sum_n2 = 0, sum_log = 0;
  std::set<std::uint64_t> seeds;
  for (const RunPoint& r : runs) {
    seeds.insert(r.seed);
    EXPECT_EQ(r.seed, run_seed(11, r.index));
    const double u = std::stod(r.settings[0].second), n = std::stod(r.settings[1].second),
                 l = std::stod(r.settings[2].second);
    EXPECT_GE(u, 0.8);
    EXPECT_LE(u, 1.2);
    EXPECT_GE(l, 0.01);
    EXPECT_LE(l, 1.0);
    sum_u += u;
    sum_n += n;
    sum_n2 += (n - 0.1) * (n - 0.1);
    sum_log += std::log10(l);
  }
  EXPECT_EQ(seeds.size(), runs.size());  // every run its own seed
  const double N = 4000;
  // Means within 5 standard errors: uniform(0.8,1.2) has SD 0.4/sqrt(12); normal SD 0.2; log10 of
  // loguniform(0.01,1) is uniform(-2,0), mean -1, SD 2/sqrt(12).
  EXPECT_NEAR(sum_u / N, 1.0, 5 * 0.4 / std::sqrt(12.0) / std::sqrt(N));
  EXPECT_NEAR(sum_n / N, 0.1, 5 * 0.2 / std::sqrt(N));
  EXPECT_NEAR(std::sqrt(sum_n2 / N), 0.2, 0.2 * 5 / std::sqrt(2 * N));
  EXPECT_NEAR(sum_log / N, -1.0, 5 * 2 / std::sqrt(12.0) / std::sqrt(N));
  // The same seed gives the same campaign, another seed another one.
  EXPECT_EQ(enumerate_runs(s)[17].settings, runs[17].settings);
  s.seed = 12;
  EXPECT_NE(enumerate_runs(s)[17].settings, runs[17].settings);
}

CampaignBase small_base() {
  CampaignBase b;
  b.scenario = find_scenario("paper-4.1");
  b.config = SimConfig{};
  apply_scenario(b.config, b.scenario);
  finalize(b.config);
  b.options.duration_s = 0.3;
  return b;
}

CampaignSpec small_spec(const std::string& out) {
  CampaignSpec s;
  s.grid.push_back(parse_grid("trigger.a_et=0.01,0.05,0.2"));
  s.mc_runs = 3;
  s.seed = 5;
  s.distributions.push_back(parse_distribution("init.dphi_rad=uniform(-0.1,0.1)"));
  s.out_path = out;
  s.progress = false;
  s.jobs = 2;
  return s;
}

TEST(Campaign, MergedShardsEqualTheSingleMachineRunRowForRow) {
  const CampaignBase base = small_base();
  const std::string whole = temp_path("whole.csv");
  const CampaignResult r = run_campaign(small_spec(whole), base);
  EXPECT_EQ(r.total, 9);
  EXPECT_EQ(r.run, 9);
  EXPECT_EQ(r.ok, 9);
  std::vector<std::string> parts;
  for (int k = 1; k <= 4; ++k) {  // 4 shards of 9 runs: slices of 3, 2, 2, 2
    CampaignSpec s = small_spec(temp_path("shard" + std::to_string(k) + ".csv"));
    s.shard = k;
    s.shards = 4;
    s.jobs = 1;
    EXPECT_EQ(run_campaign(s, base).total, k == 1 ? 3 : 2);
    parts.push_back(s.out_path);
  }
  const std::string merged = temp_path("merged.csv");
  merge_campaigns(parts, merged);
  EXPECT_EQ(read_all(merged), read_all(whole));
  // A shard given twice is refused, not silently doubled.
  parts.push_back(parts[0]);
  EXPECT_THROW(merge_campaigns(parts, temp_path("bad.csv")), ConfigError);
  // A shard left out is refused too (its runs would be holes in the merged file), and nothing is written.
  parts.pop_back();
  parts.erase(parts.begin() + 2);
  const std::string holes = temp_path("holes.csv");
  EXPECT_THROW(merge_campaigns(parts, holes), ConfigError);
  EXPECT_FALSE(std::filesystem::exists(holes));
}

TEST(Campaign, AnInterruptedCampaignResumesToTheSameRows) {
  const CampaignBase base = small_base();
  const std::string whole = temp_path("uninterrupted.csv");
  (void)run_campaign(small_spec(whole), base);
  const std::string text = read_all(whole);
  // Emulate a kill mid-write: the header, four finished rows (out of order, as workers finish) and half a row.
  std::vector<std::string> lines;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) lines.push_back(l);
  ASSERT_EQ(lines.size(), 10u);
  const std::string cut = temp_path("resumed.csv");
  {
    std::ofstream o(cut, std::ios::binary);
    o << lines[0] << '\n' << lines[3] << '\n' << lines[1] << '\n' << lines[7] << '\n' << lines[5] << '\n';
    o << lines[2].substr(0, lines[2].size() / 2);  // no newline: a partial row
  }
  CampaignSpec s = small_spec(cut);
  EXPECT_THROW((void)run_campaign(s, base), ConfigError);  // exists: needs --resume
  s.resume = true;
  const CampaignResult r = run_campaign(s, base);
  EXPECT_EQ(r.skipped, 4);
  EXPECT_EQ(r.run, 5);
  EXPECT_EQ(read_all(cut), text);
  // A file of another campaign is not resumed.
  CampaignSpec other = small_spec(cut);
  other.resume = true;
  other.grid.clear();
  EXPECT_THROW((void)run_campaign(other, base), ConfigError);
}

TEST(Campaign, RowsCarryTheirSettingsAndStatus) {
  const CampaignBase base = small_base();
  CampaignSpec s;
  s.grid.push_back(parse_grid("trigger.a_et=0.05,-1"));  // -1 is outside the key's range: an invalid row
  s.out_path = temp_path("status.csv");
  s.progress = false;
  const CampaignResult r = run_campaign(s, base);
  EXPECT_EQ(r.ok, 1);
  EXPECT_EQ(r.invalid, 1);
  const std::string text = read_all(s.out_path);
  EXPECT_NE(text.find("\n0,"), std::string::npos);
  EXPECT_NE(text.find(",ok,,0.05,"), std::string::npos);
  EXPECT_NE(text.find(",invalid,,-1,"), std::string::npos);
  EXPECT_NE(text.find("--set trigger.a_et=0.05"), std::string::npos);  // the rerun names the swept key
}

TEST(Campaign, AGridOverOneElementOfAListKeySetsThatElementOnly) {
  const GridAxis g = parse_grid("controller.p[1]=30,40");
  EXPECT_EQ(g.key, "controller.p[1]");
  EXPECT_THROW((void)parse_grid("controller.p[3]=1,2"), ConfigError) << "controller.p has three elements";
  EXPECT_THROW((void)parse_grid("vehicle.mass_kg[0]=1,2"), ConfigError) << "not a list";
  CampaignSpec s;
  s.grid.push_back(g);
  s.grid.push_back(parse_grid("controller.p[2]=50"));
  EXPECT_EQ(enumerate_runs(s).size(), 2u) << "two elements of one key do not overlap";
  s.grid.push_back(parse_grid("controller.p=1,2"));
  EXPECT_THROW((void)enumerate_runs(s), ConfigError) << "the whole key overlaps its elements";
  const CampaignBase base = small_base();
  CampaignSpec run;
  run.grid.push_back(parse_grid("controller.chi2[0]=200,300"));
  run.out_path = temp_path("element.csv");
  run.progress = false;
  const CampaignResult r = run_campaign(run, base);
  EXPECT_EQ(r.ok, 2);
  const std::string text = read_all(run.out_path);
  EXPECT_NE(text.find(",controller_chi2_0,"), std::string::npos) << text.substr(0, 300);
  // The rerun column carries the whole key: element 0 changed, the paper's 180, 180 kept.
  EXPECT_NE(text.find("--set controller.chi2=300,180,180"), std::string::npos);
}

}  // namespace
}  // namespace svsim
