// Learning tests of airs::rl. Every problem is defined here with a known
// optimum; each trained policy must beat a uniform random policy by a stated
// margin. Fixed seeds throughout; LibTorch runs on one thread so results are
// the same every run. The minimal replay below stands in for the trainer's
// transition rings (Trainer::Ring), which sample with the trainer's generator.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include "airs/learn/rl.hpp"

namespace airs::learn {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;

class OneThread : public ::testing::Environment {
 public:
  void SetUp() override { set_torch_threads(1, 1); }
};
[[maybe_unused]] auto* const kOneThread = ::testing::AddGlobalTestEnvironment(new OneThread);

// ------------------------------------------------------------ test helpers

struct Rand {
  explicit Rand(std::uint64_t seed) : gen(seed) {}
  double uniform() { return std::uniform_real_distribution<double>(0.0, 1.0)(gen); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  double normal() { return std::normal_distribution<double>(0.0, 1.0)(gen); }
  std::size_t below(std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(gen); }
  NormalSource normal_source() {
    return [this] { return normal(); };
  }
  UniformSource uniform_source() {
    return [this] { return uniform(); };
  }
  std::mt19937_64 gen;
};

// Ring buffer of transitions with float action rows; uniform sampling.
class MiniReplay {
 public:
  MiniReplay(std::size_t obs_dim, std::size_t act_dim, std::size_t capacity)
      : od_(obs_dim), ad_(act_dim), cap_(capacity) {}

  void push(const std::vector<float>& s, const std::vector<float>& a, float r, const std::vector<float>& s2,
            bool done) {
    if (size_ < cap_) {
      obs_.insert(obs_.end(), s.begin(), s.end());
      act_.insert(act_.end(), a.begin(), a.end());
      next_.insert(next_.end(), s2.begin(), s2.end());
      rew_.push_back(r);
      done_.push_back(done ? 1.0f : 0.0f);
      ++size_;
    } else {
      std::copy(s.begin(), s.end(), obs_.begin() + static_cast<std::ptrdiff_t>(head_ * od_));
      std::copy(a.begin(), a.end(), act_.begin() + static_cast<std::ptrdiff_t>(head_ * ad_));
      std::copy(s2.begin(), s2.end(), next_.begin() + static_cast<std::ptrdiff_t>(head_ * od_));
      rew_[head_] = r;
      done_[head_] = done ? 1.0f : 0.0f;
    }
    head_ = (head_ + 1) % cap_;
  }
  std::size_t size() const { return size_; }

  ContinuousBatch sample(std::size_t n, Rand& rng) const {
    ContinuousBatch b;
    b.size = n;
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t j = rng.below(size_);
      b.obs.insert(b.obs.end(), obs_.begin() + static_cast<std::ptrdiff_t>(j * od_),
                   obs_.begin() + static_cast<std::ptrdiff_t>((j + 1) * od_));
      b.action.insert(b.action.end(), act_.begin() + static_cast<std::ptrdiff_t>(j * ad_),
                      act_.begin() + static_cast<std::ptrdiff_t>((j + 1) * ad_));
      b.next_obs.insert(b.next_obs.end(), next_.begin() + static_cast<std::ptrdiff_t>(j * od_),
                        next_.begin() + static_cast<std::ptrdiff_t>((j + 1) * od_));
      b.reward.push_back(rew_[j]);
      b.done.push_back(done_[j]);
    }
    return b;
  }

  DiscreteBatch sample_discrete(std::size_t n, Rand& rng) const {
    const ContinuousBatch c = sample(n, rng);
    DiscreteBatch d;
    d.size = n;
    d.obs = c.obs;
    d.next_obs = c.next_obs;
    d.reward = c.reward;
    d.done = c.done;
    for (float a : c.action) d.action.push_back(static_cast<std::int64_t>(a));
    return d;
  }

 private:
  std::size_t od_, ad_, cap_, head_ = 0, size_ = 0;
  std::vector<float> obs_, act_, next_, rew_, done_;
};

std::vector<float> flatten(const ContinuousAction& a) {
  std::vector<float> v(a.ratios.begin(), a.ratios.end());
  v.insert(v.end(), a.phases.begin(), a.phases.end());
  return v;
}

void expect_in_range(const ContinuousAction& a) {
  for (double r : a.ratios) {
    ASSERT_TRUE(r >= 0.0 && r <= 1.0) << "ratio " << r;
  }
  for (double p : a.phases) {
    ASSERT_TRUE(p >= 0.0 && p < kTwoPi) << "phase " << p;
  }
}

void expect_same(const ContinuousAction& a, const ContinuousAction& b) {
  ASSERT_EQ(a.ratios.size(), b.ratios.size());
  ASSERT_EQ(a.phases.size(), b.phases.size());
  for (std::size_t i = 0; i < a.ratios.size(); ++i) ASSERT_EQ(a.ratios[i], b.ratios[i]) << "ratio " << i;
  for (std::size_t i = 0; i < a.phases.size(); ++i) ASSERT_EQ(a.phases[i], b.phases[i]) << "phase " << i;
}

void expect_same(const Metrics& a, const Metrics& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].name, b[i].name);
    EXPECT_EQ(a[i].value, b[i].value) << a[i].name;
  }
}

// Fixed noise stream for comparing two agents draw for draw.
NormalSource replayed_noise(std::vector<double>& draws, std::size_t& pos) {
  return [&draws, &pos] { return draws[pos++ % draws.size()]; };
}

ContinuousBatch random_batch(Rand& rng, std::size_t n, int obs, int K, int N) {
  ContinuousBatch b;
  b.size = n;
  for (std::size_t i = 0; i < n; ++i) {
    for (int d = 0; d < obs; ++d) b.obs.push_back(static_cast<float>(rng.normal()));
    for (int d = 0; d < obs; ++d) b.next_obs.push_back(static_cast<float>(rng.normal()));
    for (int k = 0; k < K; ++k) b.action.push_back(static_cast<float>(rng.uniform()));
    for (int k = 0; k < N; ++k) b.action.push_back(static_cast<float>(rng.uniform(0, kTwoPi)));
    b.reward.push_back(static_cast<float>(rng.normal()));
    b.done.push_back(rng.uniform() < 0.1 ? 1.0f : 0.0f);
  }
  return b;
}

// ------------------------------------------- the contextual control problem
//
// Observation s in [-1, 1]^2 (drawn afresh every step, so the action does not
// move the state). Two ratios with targets f_k(s) and two phases with
// targets phi_n(s), one of which sweeps the whole circle and one of which
// sits across the 0 / 2 pi wrap:
//   r = sum_k -4 (chi_k - f_k(s))^2 + sum_n cos(theta_n - phi_n(s)).
// The optimum is r = 2 in every state.
struct ContextualProblem {
  static constexpr int kObs = 2, kRatios = 2, kPhases = 2;
  static constexpr double kOptimum = 2.0;

  static std::vector<float> draw_obs(Rand& rng) {
    return {static_cast<float>(rng.uniform(-1, 1)), static_cast<float>(rng.uniform(-1, 1))};
  }
  static double reward(const std::vector<float>& s, const std::vector<double>& ratio,
                       const std::vector<double>& phase) {
    const double f[2] = {0.5 + 0.35 * s[0], 0.5 - 0.35 * s[1]};
    const double phi[2] = {kPi * (1.0 + s[0]), 0.6 * s[1]};
    double r = 0.0;
    for (int k = 0; k < 2; ++k) r -= 4.0 * (ratio[k] - f[k]) * (ratio[k] - f[k]);
    for (int n = 0; n < 2; ++n) r += std::cos(phase[n] - phi[n]);
    return r;
  }
  // Mean reward of a uniform random policy, by Monte Carlo.
  static double random_policy_return(std::uint64_t seed, int n) {
    Rand rng(seed);
    double sum = 0.0;
    for (int i = 0; i < n; ++i) {
      const auto s = draw_obs(rng);
      sum += reward(s, {rng.uniform(), rng.uniform()}, {rng.uniform(0, kTwoPi), rng.uniform(0, kTwoPi)});
    }
    return sum / n;
  }
};

Td3Config contextual_config() {
  Td3Config c;
  c.obs_dim = ContextualProblem::kObs;
  c.num_ratios = ContextualProblem::kRatios;
  c.num_phases = ContextualProblem::kPhases;
  c.actor_hidden = {64, 64};
  c.critic_hidden = {64, 64};
  // Faster than the paper's 1e-4 / 2e-5 so that the test takes seconds.
  c.actor_lr = 1e-3;
  c.critic_lr = 1e-3;
  c.gamma = 0.5;  // bootstrapping is exercised; the optimal policy does not depend on it
  c.seed = 7;
  return c;
}

struct SolveResult {
  double trained = 0.0, random = 0.0, score = 0.0;  // score: (trained - random) / (optimum - random)
};

// Trains an agent with act(obs, explore) / update(batch) on the problem; the
// agent's observation is make_obs(s) (identity, or a high-dimensional
// embedding for TD3-VAE). Returns the greedy policy's mean reward on 500
// held-out contexts.
template <typename Agent, typename MakeObs>
SolveResult solve_contextual(Agent& agent, MakeObs make_obs, int steps, std::size_t obs_dim) {
  Rand rng(11), sampler(12);
  MiniReplay replay(obs_dim, ContextualProblem::kRatios + ContextualProblem::kPhases, 10000);
  const int warmup = 256;
  auto s = ContextualProblem::draw_obs(rng);
  for (int t = 0; t < steps; ++t) {
    const auto o = make_obs(s);
    ContinuousAction a;
    if (t < warmup) {
      a.ratios = {rng.uniform(), rng.uniform()};
      a.phases = {rng.uniform(0, kTwoPi), rng.uniform(0, kTwoPi)};
    } else {
      a = agent.act(o, true, rng.normal_source());
    }
    const double r = ContextualProblem::reward(s, a.ratios, a.phases);
    const auto s2 = ContextualProblem::draw_obs(rng);
    replay.push(o, flatten(a), static_cast<float>(r), make_obs(s2), false);
    s = s2;
    if (t >= warmup) agent.update(replay.sample(64, sampler));
  }
  Rand eval(99);
  double sum = 0.0;
  const int n = 500;
  for (int i = 0; i < n; ++i) {
    const auto se = ContextualProblem::draw_obs(eval);
    const auto a = agent.act(make_obs(se));
    sum += ContextualProblem::reward(se, a.ratios, a.phases);
  }
  SolveResult res;
  res.trained = sum / n;
  res.random = ContextualProblem::random_policy_return(98, 20000);
  res.score = (res.trained - res.random) / (ContextualProblem::kOptimum - res.random);
  return res;
}

// ================================================================ TD3/DDPG

TEST(Td3, SolvesContextualRatiosAndPhases) {
  Td3 agent(contextual_config());
  const auto res = solve_contextual(agent, [](const std::vector<float>& s) { return s; }, 3000, 2);
  std::cout << "TD3: greedy mean reward " << res.trained << ", uniform random " << res.random << ", optimum "
            << ContextualProblem::kOptimum << ", normalised score " << res.score << "\n";
  RecordProperty("td3_return", std::to_string(res.trained));
  RecordProperty("random_return", std::to_string(res.random));
  // At least 85% of the way from random to optimal (i.e. within ~0.4 of the optimum 2).
  EXPECT_GE(res.score, 0.85);
}

TEST(Td3, DdpgPresetSolvesContextualRatiosAndPhases) {
  const Td3Config cfg = ddpg(contextual_config());
  EXPECT_FALSE(cfg.twin_critics);
  EXPECT_EQ(cfg.policy_delay, 1);
  EXPECT_EQ(cfg.target_noise, 0.0);
  Td3 agent(cfg);
  const auto res = solve_contextual(agent, [](const std::vector<float>& s) { return s; }, 3000, 2);
  std::cout << "DDPG: greedy mean reward " << res.trained << ", uniform random " << res.random << ", normalised score "
            << res.score << "\n";
  RecordProperty("ddpg_return", std::to_string(res.trained));
  EXPECT_GE(res.score, 0.85);
}

TEST(Td3, DelaysActorUpdatesAndDdpgDoesNot) {
  Td3Config cfg = contextual_config();
  cfg.policy_delay = 3;
  Td3 td3(cfg);
  Td3 dd(ddpg(contextual_config()));
  Rand rng(5), sampler(6);
  MiniReplay replay(2, 4, 1000);
  for (int i = 0; i < 100; ++i) {
    const auto s = ContextualProblem::draw_obs(rng);
    replay.push(s, {0.5f, 0.5f, 1.0f, 2.0f}, 0.3f, ContextualProblem::draw_obs(rng), i % 10 == 9);
  }
  int td3_actor_steps = 0, ddpg_actor_steps = 0;
  for (int i = 0; i < 9; ++i) {
    const auto b = replay.sample(16, sampler);
    const auto m1 = td3.update(b);
    const auto m2 = dd.update(b);
    for (const auto& x : m1) td3_actor_steps += x.name == "actor_loss";
    for (const auto& x : m2) ddpg_actor_steps += x.name == "actor_loss";
    EXPECT_TRUE(std::isfinite(metric(m1, "critic_loss")));
  }
  EXPECT_EQ(td3_actor_steps, 3);
  EXPECT_EQ(ddpg_actor_steps, 9);
  EXPECT_EQ(td3.updates(), 9u);
}

// Fixed / Random AIRS schemes learn ratios only; a phases-only agent is the
// other extreme. Both must act and train.
TEST(Td3, RatiosOnlyAndPhasesOnlyAgents) {
  for (const auto& [K, N] : {std::pair<int, int>{3, 0}, std::pair<int, int>{0, 4}}) {
    Td3Config cfg = contextual_config();
    cfg.num_ratios = K;
    cfg.num_phases = N;
    cfg.policy_delay = 1;
    Td3 agent(cfg);
    EXPECT_EQ(agent.action_dim(), K + N);
    Rand rng(9);
    const auto a = agent.act({0.1f, 0.2f}, true, rng.normal_source());
    EXPECT_EQ(a.ratios.size(), static_cast<std::size_t>(K));
    EXPECT_EQ(a.phases.size(), static_cast<std::size_t>(N));
    expect_in_range(a);
    const auto m = agent.update(random_batch(rng, 16, 2, K, N));
    EXPECT_TRUE(std::isfinite(metric(m, "critic_loss")));
    EXPECT_TRUE(std::isfinite(metric(m, "actor_loss")));
  }
}

TEST(Td3, ActionsStayInRangeByConstructionUnderHugeNoise) {
  Td3Config cfg;  // paper sizes: latent 4, K = 3, N_A = 128
  cfg.explore_noise_ratio = 50.0;
  cfg.explore_noise_phase = 50.0;
  Td3 agent(cfg);
  Rand rng(3);
  const NormalSource wild = [&rng] { return rng.normal() * 1e4; };
  for (int i = 0; i < 200; ++i) {
    std::vector<float> obs(4);
    // Observations far outside any training range drive the logits and the
    // (sin, cos) pairs to extremes.
    for (auto& x : obs) x = static_cast<float>(rng.normal() * (i < 100 ? 1.0 : 1e6));
    const auto a = agent.act(obs, true, wild);
    ASSERT_EQ(a.ratios.size(), 3u);
    ASSERT_EQ(a.phases.size(), 128u);
    expect_in_range(a);
    expect_in_range(agent.act(obs));
  }
  // Angles far from [0, 2 pi) still wrap into it.
  std::size_t pos = 0;
  std::vector<double> extreme{1e9, -1e9, 1e-300, -1e-300, 7.0, -7.0};
  const auto a = agent.act(std::vector<float>(4, 0.1f), true, replayed_noise(extreme, pos));
  expect_in_range(a);
}

TEST(Td3, RejectsBadObservationsAndConfigs) {
  Td3 agent(contextual_config());
  EXPECT_THROW(agent.act({1.0f}), std::invalid_argument);
  EXPECT_THROW(agent.act({1.0f, std::nanf("")}), std::invalid_argument);
  EXPECT_THROW(agent.act({1.0f, 0.0f}, true, NormalSource{}), std::invalid_argument);
  const NormalSource nan_noise = [] { return std::nan(""); };
  EXPECT_THROW(agent.act({1.0f, 0.0f}, true, nan_noise), std::invalid_argument);
  Td3Config bad = contextual_config();
  bad.tau = 2.0;
  try {
    Td3 t(bad);
    FAIL() << "tau = 2 accepted";
  } catch (const RlConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("td3.tau"), std::string::npos) << e.what();
  }
  ContinuousBatch b;
  b.size = 1;
  b.obs = {0, 0};
  b.next_obs = {0, 0};
  b.action = {0.5f, 0.5f, 1.0f};  // one value short
  b.reward = {0};
  b.done = {0};
  EXPECT_THROW(agent.update(b), std::invalid_argument);
}

TEST(Td3, SameSeedSameResultsOtherSeedOtherWeights) {
  Td3Config cfg = contextual_config();
  Td3 a(cfg), b(cfg);
  cfg.seed = 8;
  Td3 c(cfg);
  const std::vector<float> probe{0.3f, -0.2f};
  expect_same(a.act(probe), b.act(probe));
  EXPECT_NE(a.act(probe).ratios[0], c.act(probe).ratios[0]);
  Rand rng(1), s1(2), s2(2);
  MiniReplay replay(2, 4, 1000);
  for (int i = 0; i < 200; ++i)
    replay.push(ContextualProblem::draw_obs(rng), {0.2f, 0.7f, 3.0f, 6.0f}, static_cast<float>(rng.normal()),
                ContextualProblem::draw_obs(rng), false);
  for (int i = 0; i < 20; ++i) expect_same(a.update(replay.sample(32, s1)), b.update(replay.sample(32, s2)));
  expect_same(a.act(probe), b.act(probe));
}

// ===================================================================== DQN

// 5 x 5 grid, goal in the far corner (4, 4). Observation: one-hot cell.
// Reward +1 on reaching the goal (terminal), -0.05 per other step; episodes
// are cut after 30 steps. From a start at Manhattan distance d the optimal
// return is 1 - 0.05 (d - 1).
struct GridWorld {
  static constexpr int kSide = 5, kCells = 25, kGoal = 24, kMaxSteps = 30;
  static std::vector<float> obs(int cell) {
    std::vector<float> o(kCells, 0.0f);
    o[static_cast<std::size_t>(cell)] = 1.0f;
    return o;
  }
  static int step(int cell, int action) {  // 0 up, 1 down, 2 left, 3 right; walls stop
    int x = cell % kSide, y = cell / kSide;
    if (action == 0) y = std::max(0, y - 1);
    if (action == 1) y = std::min(kSide - 1, y + 1);
    if (action == 2) x = std::max(0, x - 1);
    if (action == 3) x = std::min(kSide - 1, x + 1);
    return y * kSide + x;
  }
  static double optimal_return(int cell) {
    const int d = (kSide - 1 - cell % kSide) + (kSide - 1 - cell / kSide);
    return 1.0 - 0.05 * (d - 1);
  }
  template <typename Policy>
  static double episode_return(int start, Policy&& policy, bool* reached = nullptr) {
    int c = start;
    double ret = 0.0;
    for (int t = 0; t < kMaxSteps; ++t) {
      c = step(c, policy(c));
      if (c == kGoal) {
        if (reached) *reached = true;
        return ret + 1.0;
      }
      ret -= 0.05;
    }
    if (reached) *reached = false;
    return ret;
  }
};

void solve_grid_world(bool double_dqn, DqnLoss loss, const char* label) {
  DqnConfig cfg;
  cfg.double_dqn = double_dqn;
  cfg.loss = loss;
  cfg.obs_dim = GridWorld::kCells;
  cfg.num_actions = 4;
  cfg.hidden = {64, 64};
  cfg.lr = 1e-3;  // faster than the paper's 1e-4 so that the test takes seconds; gamma stays 0.9
  cfg.target_period = 100;
  cfg.epsilon.steps = 3000;
  cfg.seed = 3;
  Dqn agent(cfg);
  Rand rng(21), sampler(22);
  MiniReplay replay(GridWorld::kCells, 1, 10000);
  int cell = static_cast<int>(rng.below(24)), t_ep = 0;
  for (std::uint64_t step = 0; step < 5000; ++step) {
    const auto o = GridWorld::obs(cell);
    const int a = agent.act(o, step, rng.uniform_source());
    const int next = GridWorld::step(cell, a);
    const bool goal = next == GridWorld::kGoal;
    replay.push(o, {static_cast<float>(a)}, goal ? 1.0f : -0.05f, GridWorld::obs(next), goal);
    cell = next;
    if (goal || ++t_ep == GridWorld::kMaxSteps) {  // a time cut is not terminal: no done flag
      cell = static_cast<int>(rng.below(24));
      t_ep = 0;
    }
    if (replay.size() >= 256) agent.update(replay.sample_discrete(64, sampler));
  }
  double greedy = 0.0, optimal = 0.0, random = 0.0;
  int reached_all = 0;
  Rand rr(23);
  for (int start = 0; start < 24; ++start) {
    bool reached = false;
    greedy += GridWorld::episode_return(start, [&](int c) { return agent.greedy(GridWorld::obs(c)); }, &reached);
    reached_all += reached;
    optimal += GridWorld::optimal_return(start);
    for (int k = 0; k < 20; ++k)
      random += GridWorld::episode_return(start, [&](int) { return static_cast<int>(rr.below(4)); }) / 20.0;
  }
  greedy /= 24;
  optimal /= 24;
  random /= 24;
  std::cout << label << " grid world: greedy mean return " << greedy << ", optimal " << optimal << ", uniform random "
            << random << ", goal reached from " << reached_all << "/24 starts\n";
  ::testing::Test::RecordProperty(double_dqn ? "double_dqn_return" : "dqn_return", std::to_string(greedy));
  EXPECT_EQ(reached_all, 24);
  // Within 0.05 (one extra step on average) of optimal; random is about 1.75 below it.
  EXPECT_GE(greedy, optimal - 0.05);
  EXPECT_GE(greedy - random, 1.0);
}

TEST(Dqn, SolvesGridWorldNearOptimally) { solve_grid_world(false, DqnLoss::kHuber, "DQN (Huber)"); }

TEST(Dqn, DoubleDqnWithSquaredLossSolvesGridWorldNearOptimally) {
  solve_grid_world(true, DqnLoss::kMse, "Double DQN (squared loss)");
}

TEST(Dqn, EpsilonSchedulesAndActionRange) {
  EpsilonSchedule lin;
  lin.start = 1.0;
  lin.end = 0.1;
  lin.steps = 100;
  EXPECT_DOUBLE_EQ(lin.at(0), 1.0);
  EXPECT_DOUBLE_EQ(lin.at(50), 0.55);
  EXPECT_DOUBLE_EQ(lin.at(100), 0.1);
  EXPECT_DOUBLE_EQ(lin.at(1000000), 0.1);
  EpsilonSchedule ex = lin;
  ex.kind = EpsilonSchedule::Kind::kExponential;
  EXPECT_NEAR(ex.at(100), 0.1 + 0.9 * std::exp(-1.0), 1e-12);

  DqnConfig cfg;  // 847 AIRS grid positions
  cfg.obs_dim = 6;
  Dqn agent(cfg);
  Rand rng(8);
  std::vector<int> counts(847, 0);
  const std::vector<float> obs(6, 0.5f);
  for (int i = 0; i < 5000; ++i) {
    const int a = agent.act(obs, 0, rng.uniform_source());  // epsilon = 1: uniform
    ASSERT_GE(a, 0);
    ASSERT_LT(a, 847);
    ++counts[static_cast<std::size_t>(a)];
  }
  EXPECT_GT(std::count_if(counts.begin(), counts.end(), [](int c) { return c > 0; }), 800);
  // Past the schedule, epsilon = 0.05: nearly always the greedy action.
  const int g = agent.greedy(obs);
  int same = 0;
  for (int i = 0; i < 1000; ++i) same += agent.act(obs, 1000000, rng.uniform_source()) == g;
  EXPECT_GT(same, 930);
  const auto q = agent.q_values(obs);
  EXPECT_EQ(q.size(), 847u);
  EXPECT_EQ(std::max_element(q.begin(), q.end()) - q.begin(), g);
}

// ===================================================================== VAE

// States generated from a 2-D latent through a fixed smooth map into 24
// dimensions, at the ~1e-5 magnitude of raw channel gains, plus small noise.
std::vector<float> structured_states(std::size_t rows, std::uint64_t seed, int dim = 24,
                                     std::vector<double>* contexts = nullptr) {
  Rand w(1234);  // the map is fixed; only the samples depend on `seed`
  std::vector<double> W1(static_cast<std::size_t>(dim) * 2), b1(static_cast<std::size_t>(dim)),
      W2(static_cast<std::size_t>(dim) * 2);
  for (auto& x : W1) x = w.normal();
  for (auto& x : b1) x = 0.5 * w.normal();
  for (auto& x : W2) x = w.normal();
  Rand rng(seed);
  std::vector<float> out;
  out.reserve(rows * static_cast<std::size_t>(dim));
  for (std::size_t i = 0; i < rows; ++i) {
    const double u[2] = {rng.uniform(-1, 1), rng.uniform(-1, 1)};
    if (contexts) contexts->insert(contexts->end(), u, u + 2);
    for (int d = 0; d < dim; ++d) {
      const auto j = static_cast<std::size_t>(d);
      const double h = std::tanh(W1[2 * j] * u[0] + W1[2 * j + 1] * u[1] + b1[j]);
      const double x = 3e-5 + 1e-5 * (h + 0.3 * (W2[2 * j] * u[0] + W2[2 * j + 1] * u[1])) + 2e-7 * rng.normal();
      out.push_back(static_cast<float>(x));
    }
  }
  return out;
}

TEST(Vae, ReconstructionLossHalvesOverPretrainingAtPaperSettings) {
  VaeConfig cfg;  // 16 - 8 - latent 4, LeakyReLU, Adam lr 1e-4, batch 64, 20 epochs (paper)
  cfg.input_dim = 24;
  cfg.seed = 5;
  Vae vae(cfg);
  const std::size_t n = 20000;
  const auto train = structured_states(n, 1);
  const auto held = structured_states(2000, 2);
  const auto epochs = vae.pretrain(train, n);
  ASSERT_EQ(epochs.size(), 20u);
  ASSERT_TRUE(vae.normaliser_fitted());
  const double before = epochs.front().recon_mse, after = epochs.back().recon_mse;
  const double held_after = vae.evaluate(held, 2000).recon_mse;
  std::cout << "VAE: training reconstruction MSE (normalised units) epoch 1 " << before << " -> epoch 20 " << after
            << " (" << 100.0 * (1.0 - after / before) << "% lower); held-out " << held_after << "; ELBO "
            << epochs.front().loss << " -> " << epochs.back().loss << "\n";
  RecordProperty("vae_recon_drop_pct", std::to_string(100.0 * (1.0 - after / before)));
  EXPECT_LE(after, 0.5 * before);
  EXPECT_LE(held_after, 0.5 * before);  // generalises: not memorised
  for (std::size_t i = 1; i < epochs.size(); ++i) EXPECT_LT(epochs[i].loss, epochs[0].loss);
  // Reconstructions come back in raw units.
  const std::vector<float> x(held.begin(), held.begin() + 24);
  const auto xr = vae.reconstruct(x);
  ASSERT_EQ(xr.size(), 24u);
  double err = 0.0, ref = 0.0;
  for (std::size_t d = 0; d < 24; ++d) {
    err += (xr[d] - x[d]) * (xr[d] - x[d]);
    ref += x[d] * x[d];
  }
  EXPECT_LT(std::sqrt(err / ref), 0.2);
  EXPECT_EQ(vae.encode_mean(x).size(), 4u);
}

// ================================================================= TD3-VAE

// The contextual problem seen through a 16-dimensional raw observation at
// channel-gain magnitudes: the VAE must compress it and TD3 act on the latent.
TEST(Td3Vae, SolvesContextualProblemFromHighDimensionalStatesWithFrozenEncoder) {
  Td3VaeConfig cfg;
  cfg.vae.input_dim = 16;
  cfg.vae.lr = 1e-3;  // a quicker pre-training than the paper's, for test time
  cfg.vae.epochs = 10;
  cfg.td3 = contextual_config();
  Td3Vae agent(cfg);
  EXPECT_EQ(agent.td3().config().obs_dim, 4);
  const std::size_t n = 8000;
  agent.pretrain(structured_states(n, 3, 16), n);
  // The raw state of context s (the generator's map, no noise so that the
  // same s always gives the same state).
  Rand w(1234);
  std::vector<double> W1(32), b1(16), W2(32);
  for (auto& x : W1) x = w.normal();
  for (auto& x : b1) x = 0.5 * w.normal();
  for (auto& x : W2) x = w.normal();
  const auto embed = [&](const std::vector<float>& s) {
    std::vector<float> o(16);
    for (std::size_t d = 0; d < 16; ++d) {
      const double h = std::tanh(W1[2 * d] * s[0] + W1[2 * d + 1] * s[1] + b1[d]);
      o[d] = static_cast<float>(3e-5 + 1e-5 * (h + 0.3 * (W2[2 * d] * s[0] + W2[2 * d + 1] * s[1])));
    }
    return o;
  };
  const auto probe = embed({0.4f, -0.6f});
  const auto z_before = agent.vae().encode_mean(probe);
  const auto res = solve_contextual(agent, embed, 3000, 16);
  std::cout << "TD3-VAE: greedy mean reward " << res.trained << ", uniform random " << res.random
            << ", normalised score " << res.score << "\n";
  RecordProperty("td3vae_return", std::to_string(res.trained));
  EXPECT_GE(res.score, 0.75);
  EXPECT_EQ(agent.vae().encode_mean(probe), z_before);  // frozen encoder
}

TEST(Td3Vae, UnfrozenEncoderKeepsTraining) {
  Td3VaeConfig cfg;
  cfg.vae.input_dim = 16;
  cfg.td3 = contextual_config();
  cfg.freeze_encoder = false;
  Td3Vae agent(cfg);
  const auto data = structured_states(512, 4, 16);
  agent.pretrain(data, 512, 1);
  const std::vector<float> probe(data.begin(), data.begin() + 16);
  const auto z0 = agent.vae().encode_mean(probe);
  ContinuousBatch b;
  b.size = 32;
  b.obs.assign(data.begin(), data.begin() + 32 * 16);
  b.next_obs.assign(data.begin() + 32 * 16, data.begin() + 64 * 16);
  for (int i = 0; i < 32; ++i) b.action.insert(b.action.end(), {0.5f, 0.5f, 1.0f, 5.0f});
  b.reward.assign(32, 0.1f);
  b.done.assign(32, 0.0f);
  const auto m = agent.update(b);
  EXPECT_TRUE(std::isfinite(metric(m, "vae_loss")));
  EXPECT_NE(agent.vae().encode_mean(probe), z0);
}

// =========================================================== serialisation

// Bitwise CRC-32 (zlib polynomial), to forge well-sealed but bad payloads.
std::uint32_t crc32_ref(const std::string& s) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (unsigned char ch : s) {
    c ^= ch;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return c ^ 0xFFFFFFFFu;
}

// A blob in the documented envelope (magic, kind, length, CRC-32, payload).
std::string forge(const std::string& kind, const std::string& payload) {
  std::string out = "AIRSRL01";
  const auto put = [&out](auto v) {  // little-endian, byte by byte
    for (std::size_t i = 0; i < sizeof(v); ++i) out.push_back(static_cast<char>((static_cast<std::uint64_t>(v) >> (8 * i)) & 0xFF));
  };
  put(static_cast<std::uint32_t>(kind.size()));
  out += kind;
  put(static_cast<std::uint64_t>(payload.size()));
  put(crc32_ref(payload));
  return out + payload;
}

std::string payload_of(const std::string& blob) {
  const std::size_t klen = static_cast<unsigned char>(blob[8]);  // little-endian, < 256
  return blob.substr(8 + 4 + klen + 8 + 4);
}

TEST(Serialisation, Td3RoundTripReproducesActionsAndUpdates) {
  Td3Config cfg;
  cfg.obs_dim = 4;
  cfg.num_ratios = 3;
  cfg.num_phases = 16;
  cfg.actor_hidden = {32, 32};
  cfg.critic_hidden = {32, 32};
  Td3 a(cfg);
  Rand rng(31);
  for (int i = 0; i < 7; ++i) a.update(random_batch(rng, 32, 4, 3, 16));  // odd: mid policy-delay cycle
  const std::string blob = a.save();
  Td3Config other = cfg;
  other.seed = 99;
  Td3 b(other);
  b.load(blob);
  EXPECT_EQ(b.updates(), 7u);
  const std::vector<float> probe{0.1f, -0.4f, 0.9f, 0.0f};
  expect_same(a.act(probe), b.act(probe));
  std::vector<double> draws;
  for (int i = 0; i < 19; ++i) draws.push_back(rng.normal());
  std::size_t pa = 0, pb = 0;
  expect_same(a.act(probe, true, replayed_noise(draws, pa)), b.act(probe, true, replayed_noise(draws, pb)));
  for (int i = 0; i < 4; ++i) {  // includes actor steps, soft updates and target noise
    const auto batch = random_batch(rng, 32, 4, 3, 16);
    expect_same(a.update(batch), b.update(batch));
  }
  expect_same(a.act(probe), b.act(probe));

  // Policy-only blob: a fresh agent acts like the learner.
  Td3 c(other);
  c.load_policy(a.save_policy());
  expect_same(a.act(probe), c.act(probe));
  EXPECT_LT(a.save_policy().size(), a.save().size());
}

TEST(Serialisation, DqnVaeAndTd3VaeRoundTrips) {
  Rand rng(41);
  {
    DqnConfig cfg;
    cfg.obs_dim = 5;
    cfg.num_actions = 847;
    cfg.hidden = {32, 32};
    cfg.target_period = 3;
    Dqn a(cfg);
    const auto batch = [&rng] {
      DiscreteBatch b;
      b.size = 16;
      for (int i = 0; i < 16; ++i) {
        for (int d = 0; d < 5; ++d) b.obs.push_back(static_cast<float>(rng.normal()));
        for (int d = 0; d < 5; ++d) b.next_obs.push_back(static_cast<float>(rng.normal()));
        b.action.push_back(static_cast<std::int64_t>(rng.below(847)));
        b.reward.push_back(static_cast<float>(rng.normal()));
        b.done.push_back(0.0f);
      }
      return b;
    };
    for (int i = 0; i < 5; ++i) a.update(batch());
    DqnConfig other = cfg;
    other.seed = 77;
    Dqn b(other);
    b.load(a.save());
    const std::vector<float> probe{0.1f, 0.2f, 0.3f, 0.4f, 0.5f};
    EXPECT_EQ(a.q_values(probe), b.q_values(probe));
    for (int i = 0; i < 3; ++i) {  // crosses a target copy
      const auto bt = batch();
      expect_same(a.update(bt), b.update(bt));
    }
    EXPECT_EQ(a.q_values(probe), b.q_values(probe));
    Dqn c(other);
    c.load_policy(a.save_policy());
    EXPECT_EQ(a.greedy(probe), c.greedy(probe));
  }
  {
    VaeConfig cfg;
    cfg.input_dim = 24;
    Vae a(cfg);
    const auto data = structured_states(640, 6);
    a.pretrain(data, 640, 2);
    VaeConfig other = cfg;
    other.seed = 55;
    Vae b(other);
    b.load(a.save());
    const std::vector<float> probe(data.begin(), data.begin() + 24);
    EXPECT_EQ(a.encode_mean(probe), b.encode_mean(probe));
    const std::vector<float> batch(data.begin(), data.begin() + 64 * 24);
    const auto sa = a.train_step(batch, 64), sb = b.train_step(batch, 64);  // draws reparameterisation noise
    EXPECT_EQ(sa.loss, sb.loss);
    EXPECT_EQ(a.encode_mean(probe), b.encode_mean(probe));
    Vae c(other);
    c.load_policy(a.save_policy());
    EXPECT_EQ(a.encode_mean(probe), c.encode_mean(probe));
  }
  {
    Td3VaeConfig cfg;
    cfg.vae.input_dim = 24;
    cfg.td3.num_ratios = 3;
    cfg.td3.num_phases = 8;
    cfg.td3.actor_hidden = {32};
    cfg.td3.critic_hidden = {32};
    Td3Vae a(cfg);
    const auto data = structured_states(640, 7);
    a.pretrain(data, 640, 1);
    auto make_batch = [&data, &rng] {
      ContinuousBatch b;
      b.size = 16;
      for (int i = 0; i < 16; ++i) {
        const std::size_t j = rng.below(639);
        b.obs.insert(b.obs.end(), data.begin() + static_cast<std::ptrdiff_t>(j * 24),
                     data.begin() + static_cast<std::ptrdiff_t>((j + 1) * 24));
        b.next_obs.insert(b.next_obs.end(), data.begin() + static_cast<std::ptrdiff_t>((j + 1) * 24),
                          data.begin() + static_cast<std::ptrdiff_t>((j + 2) * 24));
        for (int k = 0; k < 3; ++k) b.action.push_back(static_cast<float>(rng.uniform()));
        for (int k = 0; k < 8; ++k) b.action.push_back(static_cast<float>(rng.uniform(0, kTwoPi)));
        b.reward.push_back(static_cast<float>(rng.normal()));
        b.done.push_back(0.0f);
      }
      return b;
    };
    for (int i = 0; i < 3; ++i) a.update(make_batch());
    Td3VaeConfig other = cfg;
    other.vae.seed = 12;
    other.td3.seed = 13;
    Td3Vae b(other);
    b.load(a.save());
    const std::vector<float> probe(data.begin() + 240, data.begin() + 264);
    expect_same(a.act(probe), b.act(probe));
    for (int i = 0; i < 3; ++i) {
      const auto bt = make_batch();
      expect_same(a.update(bt), b.update(bt));
    }
    expect_same(a.act(probe), b.act(probe));
    Td3Vae c(other);
    c.load_policy(a.save_policy());
    expect_same(a.act(probe), c.act(probe));
  }
}

TEST(Serialisation, CorruptOrForeignBlobsAreRejectedAndLeaveTheAgentUnchanged) {
  Td3Config cfg;
  cfg.obs_dim = 4;
  cfg.num_ratios = 3;
  cfg.num_phases = 16;
  cfg.actor_hidden = {32};
  cfg.critic_hidden = {32};
  Td3 agent(cfg);
  const std::vector<float> probe{0.5f, 0.5f, -0.5f, 0.1f};
  const auto before = agent.act(probe);
  const std::string good = agent.save();

  std::string flipped = good;
  flipped[flipped.size() / 2] = static_cast<char>(flipped[flipped.size() / 2] ^ 0x5A);
  EXPECT_THROW(agent.load(flipped), ModelFormatError);
  EXPECT_THROW(agent.load(good.substr(0, good.size() / 2)), ModelFormatError);  // truncated
  EXPECT_THROW(agent.load(""), ModelFormatError);
  EXPECT_THROW(agent.load(std::string(5000, 'x')), ModelFormatError);
  EXPECT_THROW(agent.load(agent.save_policy()), ModelFormatError);  // a policy blob is not a checkpoint

  // Well-sealed envelopes around bad payloads reach LibTorch's parser.
  EXPECT_THROW(agent.load(forge("td3", std::string(3000, '\x07'))), ModelFormatError);
  std::string mangled = payload_of(good);
  for (std::size_t i = 100; i < mangled.size(); i += 97) mangled[i] = static_cast<char>(mangled[i] + 1);
  EXPECT_THROW(agent.load(forge("td3", mangled)), ModelFormatError);
  EXPECT_THROW(agent.load(forge("td3", payload_of(good).substr(0, 2000))), ModelFormatError);

  // Another kind of object, and the same kind with other sizes.
  DqnConfig dc;
  dc.obs_dim = 4;
  dc.num_actions = 5;
  dc.hidden = {8};
  EXPECT_THROW(agent.load(Dqn(dc).save()), ModelFormatError);
  EXPECT_THROW(agent.load(forge("td3", payload_of(Dqn(dc).save()))), ModelFormatError);
  Td3Config bigger = cfg;
  bigger.num_phases = 17;
  EXPECT_THROW(agent.load(Td3(bigger).save()), ModelFormatError);
  EXPECT_THROW(agent.load_policy(Td3(bigger).save_policy()), ModelFormatError);
  VaeConfig vc;
  vc.input_dim = 24;
  Vae vae(vc);
  VaeConfig vc2 = vc;
  vc2.input_dim = 25;
  EXPECT_THROW(vae.load(Vae(vc2).save()), ModelFormatError);
  Td3VaeConfig tv;
  tv.vae.input_dim = 24;
  Td3Vae tva(tv);
  std::string tvb = tva.save();
  tvb[tvb.size() - 10] = static_cast<char>(tvb[tvb.size() - 10] ^ 1);
  EXPECT_THROW(tva.load(tvb), ModelFormatError);

  expect_same(before, agent.act(probe));  // every failed load left it as it was
  agent.load(good);
  expect_same(before, agent.act(probe));
}

}  // namespace
}  // namespace airs::learn
