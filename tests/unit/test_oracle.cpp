// The Oracle's placement search (experiments/oracle): on a 27-point grid the
// reported best position's mean is >= every evaluated position's, and three
// positions' means agree with a brute-force recomputation that grid-searches
// every UE's ratio (step 1e-4, refined to 1e-8) on rates from an explicit
// evaluate(), to 1e-5 relative (and never exceed the search's exact optimum
// by more than 1e-9).
#include <algorithm>
#include <functional>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "airs/env/offload.hpp"
#include "airs/env/optimizer.hpp"
#include "oracle.hpp"

namespace airs::experiments {
namespace {

using airs::env::Scenario;
using airs::env::ScenarioConfig;
using airs::env::Vec3;

ScenarioConfig tiny_config(std::uint64_t seed) {
  ScenarioConfig c;
  c.seed = seed;
  c.num_ues = 3;
  c.ap_antennas = 8;
  c.airs_elements = 16;
  c.dirs_elements = 64;
  // 3 x 3 x 3 grid around the UE area; the initial position is a grid point.
  c.grid.x_min_m = -50.0;
  c.grid.x_max_m = 50.0;
  c.grid.y_min_m = 140.0;
  c.grid.y_max_m = 240.0;
  c.grid.z_min_m = 100.0;
  c.grid.z_max_m = 200.0;
  c.grid.step_m = 50.0;
  c.airs_initial_position = {0.0, 190.0, 100.0};
  // No extra blockage: with blocked direct links some slots admit only a ratio
  // interval narrower than the brute-force grid's step.
  return c;
}

std::vector<Scenario> tiny_scenarios() { return {Scenario(tiny_config(1)), Scenario(tiny_config(2))}; }

constexpr int kRealisations = 12;

// Mean over seeds and realisations of sum_k max over a ratio grid of U_k.
double brute_force_mean(const std::vector<Scenario>& scs, const Vec3& p) {
  double sum = 0.0;
  int n = 0;
  for (const Scenario& sc : scs) {
    for (int r = 0; r < kRealisations; ++r) {
      airs::env::State st = sc.initial_state();
      st.clock.episode = r;
      airs::env::begin_interval(sc, st);
      airs::env::set_airs_position(sc, st, p);
      airs::env::draw_airs_channels(sc, st);
      airs::env::ShortAction a;
      a.airs_phase = airs::env::optimize_airs_phases(sc, st, airs::env::PhaseObjective::kZfSumRate);
      a.offload_ratio = Eigen::VectorXd::Zero(sc.num_ues());
      airs::env::Outcome out;
      airs::env::evaluate(sc, st, a, out);
      for (int k = 0; k < sc.num_ues(); ++k) {
        // A grid of step 1e-4, then one of step 1e-8 within 2e-4 of its best point.
        const auto u = [&](double ratio) {
          return airs::env::offload_cost(sc.task(k), st.workload_bits[k], out.rate_bps[k], ratio).utility;
        };
        double best = 0.0, at = 0.0;
        for (int i = 0; i <= 10000; ++i) {
          if (u(i * 1e-4) > best) best = u(i * 1e-4), at = i * 1e-4;
        }
        for (int i = -20000; i <= 20000; ++i) {
          const double ratio = at + i * 1e-8;
          if (ratio >= 0.0 && ratio <= 1.0) best = std::max(best, u(ratio));
        }
        sum += best;
      }
      ++n;
    }
  }
  return sum / n;
}

TEST(Oracle, BestIsTheLargestOfEveryEvaluatedPosition) {
  const std::vector<Scenario> scs = tiny_scenarios();
  const OracleResult res = oracle_search(scs, kRealisations, {}, 2);
  ASSERT_EQ(res.positions.size(), 27u);
  ASSERT_EQ(res.seeds, (std::vector<std::uint64_t>{1, 2}));
  const double best = res.positions[static_cast<std::size_t>(res.best)].mean;
  const double worst = res.positions[static_cast<std::size_t>(res.worst)].mean;
  for (std::size_t i = 0; i < res.positions.size(); ++i) {
    EXPECT_EQ(res.positions[i].grid_index, static_cast<int>(i));
    EXPECT_TRUE((res.positions[i].position - scs[0].config().grid.position(static_cast<int>(i))).norm() < 1e-9);
    EXPECT_GE(best, res.positions[i].mean) << "position " << i;
    EXPECT_LE(worst, res.positions[i].mean) << "position " << i;
  }
  EXPECT_GT(worst, 0.0) << "some UE must meet its deadline everywhere";
  EXPECT_GT(best, worst * (1.0 + 1e-4)) << "a blocked scenario must rank positions";
  EXPECT_NEAR(res.spread, best / worst - 1.0, 1e-9 * best / worst);
}

TEST(Oracle, MeansAgreeWithBruteForceRatioSearch) {
  const std::vector<Scenario> scs = tiny_scenarios();
  const OracleResult res = oracle_search(scs, kRealisations, {}, 1);
  for (int i : {res.best, res.worst, 13}) {
    const PositionValue& v = res.positions[static_cast<std::size_t>(i)];
    ASSERT_GT(v.mean, 0.0) << "position " << i << ": some UE must meet its deadline";
    const double brute = brute_force_mean(scs, v.position);
    EXPECT_LE(brute, v.mean * (1.0 + 1e-9)) << "position " << i;
    EXPECT_NEAR(brute, v.mean, 1e-5 * v.mean) << "position " << i;
  }
}

TEST(Oracle, ResultDoesNotDependOnThreadsOrPositionOrder) {
  const std::vector<Scenario> scs = tiny_scenarios();
  const OracleResult one = oracle_search(scs, kRealisations, {}, 1);
  const OracleResult two = oracle_search(scs, kRealisations, {}, 2);
  for (std::size_t i = 0; i < one.positions.size(); ++i) EXPECT_EQ(one.positions[i].mean, two.positions[i].mean);
  const std::vector<Vec3> picked{one.positions[5].position, one.positions[static_cast<std::size_t>(one.best)].position};
  const OracleResult sub = oracle_search(scs, kRealisations, picked, 2);
  EXPECT_EQ(sub.positions[0].mean, one.positions[5].mean);
  EXPECT_EQ(sub.positions[1].mean, one.positions[static_cast<std::size_t>(one.best)].mean);
  EXPECT_EQ(sub.positions[1].grid_index, one.best);
}

// The two-stage search: its second stage is exactly the full search's values
// at the kept positions (the same draws), the kept ones are the screen's best
// and its worst, and with every position kept its best is the full search's.
TEST(Oracle, ScreenedSearchKeepsTheScreensBestAndAgreesWithTheFullSearch) {
  const std::vector<Scenario> scs = tiny_scenarios();
  const OracleResult full = oracle_search(scs, kRealisations, {}, 2, airs::env::PhaseObjective::kZfSumRate);
  const OracleResult mm = oracle_search(scs, kRealisations, {}, 2, airs::env::PhaseObjective::kChannelPower);
  const OracleResult two = oracle_search_screened(scs, kRealisations, 5, 2, airs::env::PhaseObjective::kZfSumRate);
  ASSERT_EQ(two.screened, 27);
  ASSERT_EQ(two.screen.size(), 27u);
  ASSERT_EQ(two.positions.size(), 6u);  // five best and the worst of the screen
  std::vector<double> mm_means;
  for (const PositionValue& v : mm.positions) mm_means.push_back(v.mean);
  std::vector<double> sorted = mm_means;
  std::sort(sorted.begin(), sorted.end(), std::greater<double>());
  for (std::size_t i = 0; i < two.positions.size(); ++i) {
    const PositionValue& v = two.positions[i];
    ASSERT_GE(v.grid_index, 0);
    EXPECT_EQ(v.mean, full.positions[static_cast<std::size_t>(v.grid_index)].mean) << "kept position " << i;
    EXPECT_EQ(two.screen[static_cast<std::size_t>(v.grid_index)].mean, mm_means[static_cast<std::size_t>(v.grid_index)]);
    if (i < 5) EXPECT_GE(mm_means[static_cast<std::size_t>(v.grid_index)], sorted[4]) << "kept position " << i;
  }
  EXPECT_EQ(two.positions.back().grid_index, mm.worst);
  const OracleResult all = oracle_search_screened(scs, kRealisations, 27, 2, airs::env::PhaseObjective::kZfSumRate);
  EXPECT_EQ(all.positions[static_cast<std::size_t>(all.best)].grid_index, full.best);
  EXPECT_EQ(all.positions[static_cast<std::size_t>(all.best)].mean, full.positions[static_cast<std::size_t>(full.best)].mean);
  EXPECT_THROW(oracle_search_screened(scs, kRealisations, 0, 1, airs::env::PhaseObjective::kZfSumRate), std::invalid_argument);
}

TEST(Oracle, YamlNamesTheBestPositionAndItsGenieValue) {
  const std::vector<Scenario> scs = tiny_scenarios();
  const OracleResult res = oracle_search(scs, 4, {}, 2);
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("airs_oracle_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  write_oracle_yaml(res, "tiny", (dir / "oracle.yaml").string());
  write_oracle_csv(res, (dir / "oracle_positions.csv").string());
  const YAML::Node y = YAML::LoadFile((dir / "oracle.yaml").string());
  const PositionValue& b = res.positions[static_cast<std::size_t>(res.best)];
  const auto p = y["best_position_m"].as<std::vector<double>>();
  ASSERT_EQ(p.size(), 3u);
  EXPECT_NEAR(p[0], b.position.x(), 1e-9);
  EXPECT_NEAR(p[1], b.position.y(), 1e-9);
  EXPECT_NEAR(p[2], b.position.z(), 1e-9);
  EXPECT_NEAR(y["genie_utility_mean"].as<double>(), b.mean, 1e-8 * b.mean);
  EXPECT_EQ(y["positions_evaluated"].as<int>(), 27);
  EXPECT_EQ(y["best"]["grid_index"].as<int>(), res.best);
  int lines = 0;
  std::FILE* f = std::fopen((dir / "oracle_positions.csv").string().c_str(), "r");
  ASSERT_NE(f, nullptr);
  for (int c = std::fgetc(f); c != EOF; c = std::fgetc(f)) lines += c == '\n';
  std::fclose(f);
  EXPECT_EQ(lines, 28);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace airs::experiments
