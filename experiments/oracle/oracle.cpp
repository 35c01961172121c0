#include "oracle.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "../montecarlo.hpp"
#include "airs/env/optimizer.hpp"

namespace airs::experiments {

using airs::env::Outcome;
using airs::env::Scenario;
using airs::env::State;
using airs::env::Vec3;

double oracle_utility(const Scenario& sc, int r, const Vec3& position, airs::env::PhaseObjective objective) {
  State st = sc.initial_state();
  st.clock.episode = r;
  airs::env::begin_interval(sc, st);
  airs::env::set_airs_position(sc, st, position);
  airs::env::draw_airs_channels(sc, st);
  Outcome out;
  airs::env::model_based_action(sc, st, &out, objective);
  return out.utility.sum();
}

OracleResult oracle_search(const std::vector<Scenario>& scenarios, int realisations, std::vector<Vec3> positions,
                           int threads, airs::env::PhaseObjective objective) {
  if (scenarios.empty()) throw std::invalid_argument("oracle_search: no scenario");
  if (realisations < 1) throw std::invalid_argument("oracle_search: realisations must be >= 1");
  const airs::env::AirsGrid& grid = scenarios.front().config().grid;
  if (positions.empty()) {
    for (int i = 0; i < grid.size(); ++i) positions.push_back(grid.position(i));
  }
  const int n = static_cast<int>(positions.size());
  const int s = static_cast<int>(scenarios.size());
  // Row = (seed, realisation), column = position: the same draws at every position.
  Progress bar("oracle " + std::to_string(n) + " positions x " + std::to_string(s) + " seeds", static_cast<long>(s) * realisations);
  const Eigen::MatrixXd u = run_realisations(s * realisations, n, threads, bar, [&](int row, Eigen::VectorXd& out) {
    const Scenario& sc = scenarios[static_cast<std::size_t>(row / realisations)];
    for (int i = 0; i < n; ++i) out[i] = oracle_utility(sc, row % realisations, positions[static_cast<std::size_t>(i)], objective);
  });
  OracleResult res;
  res.realisations = realisations;
  res.objective = objective;
  for (const Scenario& sc : scenarios) res.seeds.push_back(sc.config().seed);
  for (int i = 0; i < n; ++i) {
    const Vec3& p = positions[static_cast<std::size_t>(i)];
    const Estimate e = estimate(u.col(i));
    res.positions.push_back({grid.contains(p) ? grid.nearest_index(p) : -1, p, e.mean, e.ci95});
    if (e.mean > res.positions[static_cast<std::size_t>(res.best)].mean) res.best = i;
    if (e.mean < res.positions[static_cast<std::size_t>(res.worst)].mean) res.worst = i;
  }
  const Estimate sp = ratio_of_means(u.col(res.best), u.col(res.worst));
  res.spread = sp.mean - 1.0;
  res.spread_ci95 = sp.ci95;
  return res;
}

OracleResult oracle_search_screened(const std::vector<Scenario>& scenarios, int realisations, int keep, int threads,
                                    airs::env::PhaseObjective objective) {
  if (keep < 1) throw std::invalid_argument("oracle_search_screened: keep must be >= 1");
  const OracleResult screen =
      oracle_search(scenarios, realisations, {}, threads, airs::env::PhaseObjective::kChannelPower);
  std::vector<int> order(screen.positions.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  // Largest mean first; ties by grid order, so the kept set is deterministic.
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return screen.positions[static_cast<std::size_t>(a)].mean > screen.positions[static_cast<std::size_t>(b)].mean;
  });
  std::vector<Vec3> kept;
  for (int i = 0; i < keep && i < static_cast<int>(order.size()); ++i) kept.push_back(screen.positions[static_cast<std::size_t>(order[static_cast<std::size_t>(i)])].position);
  if (keep < static_cast<int>(order.size())) kept.push_back(screen.positions[static_cast<std::size_t>(screen.worst)].position);
  OracleResult res = oracle_search(scenarios, realisations, kept, threads, objective);
  res.screened = static_cast<int>(screen.positions.size());
  res.screen = screen.positions;
  return res;
}

namespace {

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string point(const Vec3& p) { return "[" + num(p.x()) + ", " + num(p.y()) + ", " + num(p.z()) + "]"; }

std::string entry(const PositionValue& v) {
  return "{grid_index: " + std::to_string(v.grid_index) + ", position_m: " + point(v.position) +
         ", utility_mean: " + num(v.mean) + ", utility_ci95: " + num(v.ci95) + "}";
}

}  // namespace

void write_oracle_yaml(const OracleResult& res, const std::string& scenario_file, const std::string& yaml_path) {
  std::ofstream f(yaml_path);
  if (!f) throw std::runtime_error("cannot write " + yaml_path);
  const PositionValue& b = res.positions[static_cast<std::size_t>(res.best)];
  f << "# airs_oracle: every AIRS position evaluated with the model-based action (optimised phases, per-UE\n"
       "# optimal ratios given the realised rates: genie-aided), the same draws at every position, pooled over seeds.\n"
    << "scenario_file: " << scenario_file << "\n"
    << "phase_objective: " << airs::env::phase_objective_name(res.objective) << "\n"
    << "seeds: [";
  for (std::size_t i = 0; i < res.seeds.size(); ++i) f << (i ? ", " : "") << res.seeds[i];
  f << "]\n"
    << "realisations_per_seed: " << res.realisations << "\n"
    << "positions_evaluated: " << res.positions.size() << "\n";
  if (res.screened > 0) {
    f << "screen: {phase_objective: channel_power, positions: " << res.screened << ", kept: " << res.positions.size()
      << "}   # every position with MM phases, then the best kept and the worst with " << airs::env::phase_objective_name(res.objective)
      << "\n";
  }
  f << "best: " << entry(b) << "\n"
    << "worst: " << entry(res.positions[static_cast<std::size_t>(res.worst)]) << "\n"
    << "best_position_m: " << point(b.position) << "\n"
    << "genie_utility_mean: " << num(b.mean) << "          # bit/J, the upper reference line\n"
    << "genie_utility_ci95: " << num(b.ci95) << "\n"
    << "spread_best_over_worst: " << num(res.spread) << "      # mean(best)/mean(worst) - 1 on paired draws\n"
    << "spread_ci95: " << num(res.spread_ci95) << "\n";
}

void write_oracle_csv(const OracleResult& res, const std::string& csv_path) {
  std::ofstream f(csv_path);
  if (!f) throw std::runtime_error("cannot write " + csv_path);
  f << "grid_index,x_m,y_m,z_m,utility_mean,utility_ci95\n";
  // A screened search: every position's screen value (MM phases); the YAML has the kept ones'.
  for (const PositionValue& v : res.screened > 0 ? res.screen : res.positions) {
    f << v.grid_index << "," << num(v.position.x()) << "," << num(v.position.y()) << "," << num(v.position.z()) << ","
      << num(v.mean) << "," << num(v.ci95) << "\n";
  }
}

}  // namespace airs::experiments
