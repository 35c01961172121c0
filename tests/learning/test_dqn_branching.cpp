// The branching DQN (learning.dqn.action_space: branching, rl.hpp): its
// greedy action is the argmax over the whole grid of its Q, in LibTorch and
// in the agents' Eigen inference; a seeded update is deterministic and
// survives a save / load; it learns a separable utility map over the 847
// AIRS grid positions from a placement-sized budget that the flat head
// (one output per position, the paper's) does not; bad configurations and
// weights of the other action space are refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "airs/agent/learned_long_policy.hpp"
#include "airs/env/config.hpp"
#include "airs/env/scenario.hpp"
#include "airs/learn/inference.hpp"
#include "airs/learn/learning.hpp"
#include "airs/learn/rl.hpp"

namespace {

using namespace airs::learn;

constexpr int kNx = 11, kNy = 11, kNz = 7, kGrid = kNx * kNy * kNz;

DqnConfig branching_config(int obs_dim, std::uint64_t seed) {
  DqnConfig c;
  c.obs_dim = obs_dim;
  c.num_actions = kGrid;
  c.action_space = DqnActionSpace::kBranching;
  c.axes = {kNx, kNy, kNz};
  c.hidden = {32, 32};
  c.seed = seed;
  return c;
}

std::vector<float> random_vec(std::mt19937& g, std::size_t n) {
  std::normal_distribution<float> d(0.0f, 1.0f);
  std::vector<float> v(n);
  for (float& x : v) x = d(g);
  return v;
}

DiscreteBatch random_batch(std::mt19937& g, int obs_dim, std::size_t rows) {
  DiscreteBatch b;
  b.size = rows;
  std::uniform_int_distribution<int> action(0, kGrid - 1);
  std::normal_distribution<float> n01(0.0f, 1.0f);
  for (std::size_t i = 0; i < rows; ++i) {
    for (int d = 0; d < obs_dim; ++d) b.obs.push_back(n01(g));
    for (int d = 0; d < obs_dim; ++d) b.next_obs.push_back(n01(g));
    b.action.push_back(action(g));
    b.reward.push_back(n01(g));
    b.done.push_back(i % 5 == 0 ? 1.0f : 0.0f);
  }
  return b;
}

int brute_force_argmax(const std::vector<float>& q) {
  return static_cast<int>(std::max_element(q.begin(), q.end()) - q.begin());
}

// Greedy = the argmax over all 847 positions of the Q the network reports,
// before and after training, with plain and double DQN targets; the
// exported network acts the same on Eigen, epsilon-greedy included.
TEST(DqnBranching, GreedyIsTheArgmaxOverTheGridOfItsQ) {
  for (bool double_dqn : {false, true}) {
    DqnConfig c = branching_config(6, double_dqn ? 5 : 4);
    c.double_dqn = double_dqn;
    c.lr = 1e-2;  // weights that move far from the initialisation
    Dqn dqn(c);
    std::mt19937 g(double_dqn ? 12 : 11);
    for (int round = 0; round < 3; ++round) {
      const DenseNet net = parse_dense_net(dqn.export_q());
      EXPECT_EQ(net.kind, NetKind::kBranchingQ);
      EXPECT_EQ(q_actions(net), kGrid);
      for (int trial = 0; trial < 40; ++trial) {
        const auto obs = random_vec(g, 6);
        const auto q = dqn.q_values(obs);
        ASSERT_EQ(q.size(), static_cast<std::size_t>(kGrid));
        const int greedy = dqn.greedy(obs);
        EXPECT_EQ(greedy, brute_force_argmax(q)) << "round " << round << " trial " << trial;
        EXPECT_EQ(q_act(net, obs, nullptr, 0, [] { return 0.0; }), greedy);
        std::mt19937 g1(static_cast<unsigned>(trial)), g2(static_cast<unsigned>(trial));
        std::uniform_real_distribution<double> u1, u2;
        const std::uint64_t step = static_cast<std::uint64_t>(trial) * 300;
        EXPECT_EQ(dqn.act(obs, step, [&] { return u1(g1); }), q_act(net, obs, &c.epsilon, step, [&] { return u2(g2); }));
      }
      for (int u = 0; u < 50; ++u) dqn.update(random_batch(g, 6, 32));
    }
  }
}

// Exploration covers the grid: epsilon = 1 gives uniform grid indices.
TEST(DqnBranching, EpsilonExploresTheWholeGrid) {
  Dqn dqn(branching_config(3, 2));
  std::mt19937 g(3);
  std::uniform_real_distribution<double> u;
  std::vector<int> count(kGrid, 0);
  const std::vector<float> obs{0.1f, -0.2f, 0.3f};
  for (int i = 0; i < 20000; ++i) {
    const int a = dqn.act(obs, 0, [&] { return u(g); });
    ASSERT_GE(a, 0);
    ASSERT_LT(a, kGrid);
    ++count[static_cast<std::size_t>(a)];
  }
  EXPECT_GT(std::count_if(count.begin(), count.end(), [](int n) { return n > 0; }), 830);
}

TEST(DqnBranching, SeededUpdatesAreDeterministicAndSurviveSaveLoad) {
  DqnConfig c = branching_config(5, 9);
  c.target_period = 3;
  Dqn a(c), b(c);
  DqnConfig other_seed = c;
  other_seed.seed = 10;
  EXPECT_NE(Dqn(other_seed).weights(), a.weights());
  std::mt19937 g(4);
  std::vector<DiscreteBatch> batches;
  for (int i = 0; i < 8; ++i) batches.push_back(random_batch(g, 5, 16));
  for (int i = 0; i < 4; ++i) EXPECT_EQ(metric(a.update(batches[i]), "loss"), metric(b.update(batches[i]), "loss"));
  EXPECT_EQ(a.weights(), b.weights());
  Dqn resumed(other_seed);
  DqnConfig grid = c;
  grid.action_space = DqnActionSpace::kGrid;
  EXPECT_THROW(resumed.load(Dqn(grid).save()), ModelFormatError);  // the flat DQN's blob of the same grid
  resumed.load(a.save());
  for (int i = 4; i < 8; ++i) {  // crosses the target copy after update 6
    a.update(batches[static_cast<std::size_t>(i)]);
    resumed.update(batches[static_cast<std::size_t>(i)]);
  }
  EXPECT_EQ(a.weights(), resumed.weights());
  EXPECT_NE(a.weights(), Dqn(c).weights());
}

// A contextual bandit over the 847 positions: utility u(x, y, z) =
// f(x) + g(y) + h(z), each a bump peaked at one grid index, observed with
// N(0, 0.5^2) noise and centred; the observation is a random 8-vector that
// carries nothing (as G of the last interval carries little about where to
// go). Uniform exploration, one update on 64 replayed transitions per
// transition after 32, the paper's network and rate. Score of the greedy
// position after `transitions` (mean over 20 fresh observations):
// (u(greedy) - mean u) / (max u - mean u), 1 at the best, 0 on average.
double bandit_score(DqnActionSpace space, std::uint64_t seed, int transitions) {
  DqnConfig c = branching_config(8, seed);
  c.action_space = space;
  c.hidden = {128, 128};
  c.lr = 1e-4;
  auto bump = [](int i, int best, double width) { return std::exp(-0.5 * (i - best) * (i - best) / (width * width)); };
  std::vector<double> u(kGrid);
  for (int iz = 0; iz < kNz; ++iz)
    for (int iy = 0; iy < kNy; ++iy)
      for (int ix = 0; ix < kNx; ++ix)
        u[static_cast<std::size_t>((iz * kNy + iy) * kNx + ix)] = bump(ix, 6, 1.5) + bump(iy, 6, 1.5) + bump(iz, 0, 1.0);
  double mean = 0.0;
  for (double v : u) mean += v / kGrid;
  const double best = *std::max_element(u.begin(), u.end());
  Dqn dqn(c);
  std::mt19937 g(static_cast<unsigned>(seed * 31 + 7));
  std::normal_distribution<float> noise(0.0f, 0.5f), n01(0.0f, 1.0f);
  std::uniform_int_distribution<int> uniform(0, kGrid - 1);
  std::vector<std::vector<float>> obs;
  std::vector<int> act;
  std::vector<float> rew;
  for (int t = 0; t < transitions; ++t) {
    std::vector<float> o(8);
    for (float& x : o) x = n01(g);
    obs.push_back(o);
    act.push_back(uniform(g));
    rew.push_back(static_cast<float>(u[static_cast<std::size_t>(act.back())] - mean) + noise(g));
    if (obs.size() < 32) continue;
    DiscreteBatch b;
    b.size = 64;
    std::uniform_int_distribution<std::size_t> pick(0, obs.size() - 1);
    for (int r = 0; r < 64; ++r) {
      const std::size_t i = pick(g);
      b.obs.insert(b.obs.end(), obs[i].begin(), obs[i].end());
      b.next_obs.insert(b.next_obs.end(), obs[i].begin(), obs[i].end());
      b.action.push_back(act[i]);
      b.reward.push_back(rew[i]);
      b.done.push_back(1.0f);
    }
    dqn.update(b);
  }
  double score = 0.0;
  for (int probe = 0; probe < 20; ++probe) {
    std::vector<float> o(8);
    for (float& x : o) x = n01(g);
    score += (u[static_cast<std::size_t>(dqn.greedy(o))] - mean) / (best - mean) / 20.0;
  }
  return score;
}

// After 500 transitions (50 episodes of placements) the branching head's
// greedy position is near the best and the flat head's barely above a
// random one (measured: branching 0.90-0.99, flat 0.23-0.62 on seeds 1-3).
// With 2000 transitions the flat head closes part of the gap, and on a
// product-shaped map (f g h) it is not behind: the branching head's edge is
// the additive structure, which the calibrated placement map has roughly.
TEST(DqnBranching, LearnsASeparableGridMapFasterThanTheFlatHead) {
  double branching = 0.0, flat = 0.0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const double b = bandit_score(DqnActionSpace::kBranching, seed, 500);
    const double f = bandit_score(DqnActionSpace::kGrid, seed, 500);
    std::cout << "seed " << seed << ", 500 transitions: greedy-position score branching " << b << ", flat " << f << "\n";
    EXPECT_GT(b, f) << "seed " << seed;
    branching += b / 3.0;
    flat += f / 3.0;
  }
  ::testing::Test::RecordProperty("branching_score", std::to_string(branching));
  ::testing::Test::RecordProperty("flat_score", std::to_string(flat));
  EXPECT_GE(branching, 0.8);
  EXPECT_LE(flat, 0.6);
  EXPECT_GE(branching - flat, 0.3);
}

TEST(DqnBranching, BadConfigurationsAreRefused) {
  DqnConfig c = branching_config(4, 1);
  c.axes = {11, 11, 6};  // 726 != 847
  EXPECT_THROW(Dqn{c}, RlConfigError);
  c.axes = {847, 1, 0};
  EXPECT_THROW(Dqn{c}, RlConfigError);
  c.axes = {847, 1, 1};  // any factorisation of the action count is a valid shape
  EXPECT_EQ(Dqn(c).q_values(std::vector<float>(4, 0.0f)).size(), static_cast<std::size_t>(kGrid));

  airs::env::ScenarioConfig sc_cfg;
  sc_cfg.num_ues = 2;
  sc_cfg.ap_antennas = 4;
  sc_cfg.airs_elements = 4;
  sc_cfg.dirs_elements = 16;
  const airs::env::Scenario sc(sc_cfg);
  const YAML::Node base = YAML::Load("{exploration_states: 64}");
  const LearningConfig grid = parse_learning_config(base, sc);
  EXPECT_EQ(grid.dqn.action_space, DqnActionSpace::kGrid);  // the paper's flat DQN by default
  EXPECT_EQ(grid.dqn.outputs(), sc_cfg.grid.size());
  const LearningConfig br = parse_learning_config(YAML::Load("{exploration_states: 64, dqn: {action_space: branching}}"), sc);
  EXPECT_EQ(br.dqn.action_space, DqnActionSpace::kBranching);
  EXPECT_EQ(br.dqn.axes, (std::array<int, 3>{sc_cfg.grid.nx(), sc_cfg.grid.ny(), sc_cfg.grid.nz()}));
  EXPECT_EQ(br.dqn.outputs(), 1 + sc_cfg.grid.nx() + sc_cfg.grid.ny() + sc_cfg.grid.nz());
  for (const char* bad : {"{dqn: {action_space: moves}}", "{dqn: {action_space: Grid}}", "{dqn: {action_space: [grid]}}"}) {
    try {
      parse_learning_config(YAML::Load(bad), sc);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const airs::env::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("learning.dqn.action_space"), std::string::npos) << e.what();
    }
  }

  // The long agent takes only weights of its own action space.
  airs::agent::LearnedLongPolicy grid_agent(grid, sc, 1), br_agent(br, sc, 1);
  const std::string grid_blob = Dqn(grid.dqn).export_q(), br_blob = Dqn(br.dqn).export_q();
  EXPECT_THROW(grid_agent.load(1, br_blob), ModelFormatError);
  EXPECT_THROW(br_agent.load(1, grid_blob), ModelFormatError);
  br_agent.load(1, br_blob);
  grid_agent.load(1, grid_blob);
  EXPECT_TRUE(br_agent.has_weights() && grid_agent.has_weights());
  EXPECT_NE(br_agent.name(), grid_agent.name());
  // A branching blob whose advantages do not add up to three axes.
  DenseNet net = parse_dense_net(br_blob);
  net.k = static_cast<std::uint32_t>(br.dqn.outputs());
  EXPECT_THROW(parse_dense_net(serialise(net)), ModelFormatError);
}

}  // namespace
