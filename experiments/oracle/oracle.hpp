// The Oracle's placement search: every AIRS grid position evaluated with the
// model-based short action (optimised phases, per-UE optimal ratios given the
// realised rates) over the same realisations at every position (common random
// numbers), pooled over one Scenario per seed (the seed places the UEs).
//
// The per-position mean is genie-aided (the ratio knows this slot's DIRS
// configuration through the realised rate), so the best mean is an upper
// reference for any scheme on that scenario. Pure functions of the scenarios;
// thread-safe; results do not depend on the thread count.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "airs/env/optimizer.hpp"
#include "airs/env/scenario.hpp"

namespace airs::experiments {

// Sum utility sum_k U_k (bit/J) of realisation r at `position`: the state of
// episode r's first short interval (fading, DIRS slot, workloads), the AIRS
// moved to `position` and its channels drawn, then the model-based action with
// phases by `objective`.
double oracle_utility(const airs::env::Scenario& sc, int r, const airs::env::Vec3& position,
                      airs::env::PhaseObjective objective = airs::env::PhaseObjective::kZfSumRate);

struct PositionValue {
  int grid_index = 0;           // index into the scenario's AirsGrid
  airs::env::Vec3 position;     // metres
  double mean = 0.0;            // mean sum utility over seeds and realisations, bit/J
  double ci95 = 0.0;            // normal 95% half-width of that mean
};

struct OracleResult {
  std::vector<PositionValue> positions;  // in grid-index order (or the given order)
  int best = 0;                          // index into positions of the largest mean (first on ties)
  int worst = 0;                         // index into positions of the smallest mean
  double spread = 0.0;                   // mean(best)/mean(worst) - 1 over the paired samples
  double spread_ci95 = 0.0;
  int realisations = 0;                  // per seed
  std::vector<std::uint64_t> seeds;
  airs::env::PhaseObjective objective = airs::env::PhaseObjective::kZfSumRate;
  // A two-stage search (oracle_search_screened): how many grid positions the
  // channel-power screen evaluated (0: none, every position was evaluated
  // with `objective`), and its result over all of them.
  int screened = 0;
  std::vector<PositionValue> screen;
};

// Evaluates `positions` (every grid point when empty) for each scenario (one
// per seed) over realisations 0..realisations-1 on `threads` threads,
// printing progress to stderr.
OracleResult oracle_search(const std::vector<airs::env::Scenario>& scenarios, int realisations,
                           std::vector<airs::env::Vec3> positions = {}, int threads = 1,
                           airs::env::PhaseObjective objective = airs::env::PhaseObjective::kZfSumRate);

// Two stages: every grid position with the channel-power (MM) phases, then
// the `keep` best of them and the screen's worst again with `objective`
// (the same draws); best, worst and spread are those of the second stage.
// The MM screen costs about a sixth of the ZF-rate optimiser per action and
// ranks positions by the same path losses; `screen` keeps its values.
OracleResult oracle_search_screened(const std::vector<airs::env::Scenario>& scenarios, int realisations, int keep,
                                    int threads, airs::env::PhaseObjective objective);

// The result as YAML (best, worst, genie value, settings), and every
// position's mean and interval as CSV.
void write_oracle_yaml(const OracleResult& res, const std::string& scenario_file, const std::string& yaml_path);
void write_oracle_csv(const OracleResult& res, const std::string& csv_path);

}  // namespace airs::experiments
