// SPDX-License-Identifier: BSD-3-Clause
// Campaigns: many in-process runs of one scenario over configuration keys, on all cores.
//   grid         --grid KEY=V1,V2,... or KEY=LO:HI:N (N values, ends included); the Cartesian product
//   Monte Carlo  --mc N with --dist KEY=uniform(LO,HI) | normal(MEAN,SD) | loguniform(LO,HI), drawn from a
//                per-run seed (SplitMix64 of the campaign seed and the run index: no std:: distribution, so the
//                same seed gives the same draws everywhere); a grid and --mc combine (every grid point x N)
// Any configuration key can be swept, plus the initial-attitude offsets init.dphi_rad, init.dtheta_rad,
// init.dpsi_rad (added to the scenario's X1(0)) and sensor.seed (set to the run's seed when sensor noise
// is configured). Each run is one row: its index, its seed, its status (ok, diverged, invalid), the values it
// ran with and its summary figures, and the command that reruns it alone (every key that differs from the
// defaults, so the row is its own full configuration). Rows are exact text (shortest round-trip numbers,
// no timing), so a campaign gives the same file whatever the number of workers, shards or interruptions:
// `--shard K/N` runs the runs whose index is K-1 modulo N; `--resume` skips the rows already in the file;
// the finished file is sorted by index. Not real-time code: it allocates, throws at its edges, uses threads.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "svsim/config/sim_config.hpp"
#include "svsim/runners/closed_loop.hpp"
#include "svsim/scenarios/scenario.hpp"

namespace svsim {

enum class DistKind { uniform, normal, loguniform };

struct Distribution {
  std::string key;
  DistKind kind = DistKind::uniform;
  double a = 0.0, b = 1.0;  ///< uniform/loguniform: bounds; normal: mean, standard deviation.
  std::string text;
};

struct GridAxis {
  std::string key;
  std::vector<std::string> values;
};

struct CampaignSpec {
  std::vector<GridAxis> grid;
  std::vector<Distribution> distributions;
  long mc_runs = 0;  ///< 0: no Monte Carlo (one run per grid point).
  std::uint64_t seed = 1;
  int shard = 1, shards = 1;   ///< This process runs the indices with index % shards == shard - 1.
  int jobs = 0;                ///< Worker threads; 0: all cores.
  double converged_deg = 0.1;  ///< Converged: ok, and roll and pitch within this over the final window.
  std::string out_path;
  bool resume = false;
  bool progress = true;  ///< A progress bar on a terminal, plain progress lines otherwise.
};

/// "KEY=V1,V2" or "KEY=LO:HI:N". Throws ConfigError naming the option.
[[nodiscard]] GridAxis parse_grid(const std::string& text);
/// "KEY=uniform(LO,HI)" etc. Throws ConfigError naming the option.
[[nodiscard]] Distribution parse_distribution(const std::string& text);
/// "K/N" with 1 <= K <= N. Throws ConfigError.
void parse_shard(const std::string& text, CampaignSpec& spec);

/// One run of the campaign: what it sets on top of the base configuration.
struct RunPoint {
  long index = 0;
  std::uint64_t seed = 0;
  std::vector<std::pair<std::string, std::string>> settings;
};

/// Every run of the campaign in index order (all shards).
[[nodiscard]] std::vector<RunPoint> enumerate_runs(const CampaignSpec& spec);
/// The seed of run `index` of a campaign seeded with `seed`.
[[nodiscard]] std::uint64_t run_seed(std::uint64_t seed, long index);

/// What the campaign runs each point with: the base configuration's inputs (scenario, and the command line
/// that reproduces the base, for the rerun column), and the run options.
struct CampaignBase {
  Scenario scenario;
  SimConfig config;           ///< Scenario, profile, --config, flags and --set applied; not finalized.
  ClosedLoopOptions options;  ///< duration, scalar, codec
};

struct CampaignResult {
  long total = 0, run = 0, skipped = 0, ok = 0, diverged = 0, invalid = 0, converged = 0;
  double wall_s = 0.0;
  bool interrupted = false;
};

/// The CSV header of a campaign's rows.
[[nodiscard]] std::string campaign_header(const CampaignSpec& spec);

/// Run the campaign (this shard), appending rows to spec.out_path; on completion the file is sorted by index.
/// Throws ConfigError for a bad specification or an out file that does not belong to this campaign.
CampaignResult run_campaign(const CampaignSpec& spec, const CampaignBase& base);

/// Merge shard files into one (same header; rows sorted by index; duplicates and gaps refused). Throws
/// ConfigError naming the file.
void merge_campaigns(const std::vector<std::string>& inputs, const std::string& out_path);

}  // namespace svsim
