// The lockstep version schedule with a policy lag (learner/include/airs/learn/
// schedule.hpp): which weights the state of step t names for L = 0, 1, 2
// (exploration phase, episode boundaries), how an agent picks among the
// versions it holds (VersionCache, choose_version), the learner's episode
// gate (episode_gate.hpp), learning.policy_lag's and learning.publish_every's
// checks, and the schedule with publish_every > 1. The expected
// versions are written out from the rule "the weights of every transition up
// to t - 1 - L", not computed by the code under test. No DDS, no LibTorch.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "airs/env/config.hpp"
#include "airs/env/scenario.hpp"
#include "airs/learn/episode_gate.hpp"
#include "airs/learn/learning.hpp"
#include "airs/protocol/schedule.hpp"

namespace airs::learn {
namespace {

// Exploration of E = 5 states; episodes of 4 steps (boundaries at t = 4, 8).
constexpr std::uint64_t kE = 5;

TEST(Schedule, ShortStatesNameTheWeightsOfEveryTransitionUpToLBeforeThem) {
  // required_short_version(E, t, L) for t = 0 .. 11.
  const std::vector<std::uint64_t> lag0 = {0, 0, 0, 0, 0, 5, 6, 7, 8, 9, 10, 11};
  const std::vector<std::uint64_t> lag1 = {0, 0, 0, 0, 0, 0, 5, 6, 7, 8, 9, 10};
  const std::vector<std::uint64_t> lag2 = {0, 0, 0, 0, 0, 0, 0, 5, 6, 7, 8, 9};
  for (std::uint64_t t = 0; t < lag0.size(); ++t) {
    EXPECT_EQ(required_short_version(kE, t, 0), lag0[t]) << "L = 0, t = " << t;
    EXPECT_EQ(required_short_version(kE, t, 1), lag1[t]) << "L = 1, t = " << t;
    EXPECT_EQ(required_short_version(kE, t, 2), lag2[t]) << "L = 2, t = " << t;
  }
  // L = 0 is the schedule before the lag existed (the default argument).
  for (std::uint64_t t = 0; t < 12; ++t) EXPECT_EQ(required_short_version(kE, t), lag0[t]);
  // The version count runs on across episodes: the first state of an
  // episode (t = 8, after the episode 4 .. 7) names the weights of
  // transition 7 (L = 0), 6 (L = 1) or 5 (L = 2), like any other state.
  EXPECT_EQ(required_short_version(kE, 8, 0), 8u);
  EXPECT_EQ(required_short_version(kE, 8, 1), 7u);
  EXPECT_EQ(required_short_version(kE, 8, 2), 6u);
  // A lag longer than the run so far: exploring.
  EXPECT_EQ(required_short_version(1, 2, 3), 0u);
}

TEST(Schedule, LongStatesNameTheInitialWeightsUntilStepL) {
  const std::vector<std::uint64_t> lag1 = {0, 0, 1, 2, 3};
  const std::vector<std::uint64_t> lag2 = {0, 0, 0, 1, 2};
  for (std::uint64_t i = 0; i < lag1.size(); ++i) {
    EXPECT_EQ(required_long_version(i, 0), i);
    EXPECT_EQ(required_long_version(i), i);
    EXPECT_EQ(required_long_version(i, 1), lag1[i]) << "L = 1, i = " << i;
    EXPECT_EQ(required_long_version(i, 2), lag2[i]) << "L = 2, i = " << i;
  }
  EXPECT_EQ(weights_history_depth(0), 1);
  EXPECT_EQ(weights_history_depth(2), 3);
}

// learning.publish_every N = 4 with episodes of S = 6 transitions (E = 5):
// the learner publishes the short actor at E and after every count above E
// that is a multiple of 4 or of 6; a state asks for the newest of those at or
// before t - L.
TEST(Schedule, PublishEveryNamesTheNewestVersionPublishedAtOrBeforeTMinusL) {
  const std::vector<std::uint64_t> lag0 = {0, 0, 0, 0, 0, 5, 6, 6, 8, 8, 8, 8, 12, 12, 12, 12, 16, 16, 18, 18, 20};
  const std::vector<std::uint64_t> lag1 = {0, 0, 0, 0, 0, 0, 5, 6, 6, 8, 8, 8, 8, 12, 12, 12, 12, 16, 16, 18, 18};
  for (std::uint64_t t = 0; t < lag0.size(); ++t) {
    EXPECT_EQ(required_short_version(kE, t, 0, 4, 6), lag0[t]) << "L = 0, t = " << t;
    EXPECT_EQ(required_short_version(kE, t, 1, 4, 6), lag1[t]) << "L = 1, t = " << t;
  }
  const std::vector<std::uint64_t> published = {4, 6, 8, 12, 16, 18, 20};
  for (std::uint64_t c = 1; c <= 20; ++c) {
    const bool want = std::find(published.begin(), published.end(), c) != published.end();
    EXPECT_EQ(publishes_after(c, 4, 6), want) << "count " << c;
    EXPECT_TRUE(publishes_after(c, 1, 6)) << "count " << c;
  }
  // Without the episode rule: multiples of N only.
  EXPECT_EQ(newest_published(7, 4, 0), 4u);
  EXPECT_EQ(newest_published(3, 4, 0), 0u);
  // N = 1 is the schedule without the key, for any episode length.
  for (std::uint64_t t = 0; t < 30; ++t) {
    for (std::uint64_t lag : {0, 1, 2}) {
      EXPECT_EQ(required_short_version(kE, t, lag, 1, 6), required_short_version(kE, t, lag)) << t << " " << lag;
      EXPECT_EQ(required_long_version(t, lag, 1, 6), required_long_version(t, lag)) << t << " " << lag;
    }
  }
}

// Against the learner's publications counted one by one: every version a
// state asks for is one the learner publishes (E, or a count where
// publishes_after holds), and none published later is older than t - L.
TEST(Schedule, PublishEveryAsksOnlyForVersionsTheLearnerPublishes) {
  for (std::uint64_t n : {2, 3, 4, 7}) {
    for (std::uint64_t per_episode : {6, 10}) {
      for (std::uint64_t lag : {0, 1, 3}) {
        std::vector<std::uint64_t> versions = {kE};  // the learner's short actor publications
        for (std::uint64_t c = kE + 1; c <= 60; ++c) {
          if (publishes_after(c, n, per_episode)) versions.push_back(c);
        }
        for (std::uint64_t t = 0; t <= 60; ++t) {
          std::uint64_t want = 0;
          for (std::uint64_t v : versions) {
            if (t >= lag && v <= t - lag) want = v;
          }
          EXPECT_EQ(required_short_version(kE, t, lag, n, per_episode), want)
              << "N " << n << " S " << per_episode << " L " << lag << " t " << t;
        }
      }
    }
  }
}

TEST(Schedule, PublishEveryLongStatesNameTheInitialWeightsUntilAPublication) {
  // N = 3, episodes of I = 4 long transitions: published after 3, 4, 6, 8, 9, 12.
  const std::vector<std::uint64_t> lag0 = {0, 0, 0, 3, 4, 4, 6, 6, 8, 9, 9, 9, 12};
  const std::vector<std::uint64_t> lag1 = {0, 0, 0, 0, 3, 4, 4, 6, 6, 8, 9, 9, 9};
  for (std::uint64_t i = 0; i < lag0.size(); ++i) {
    EXPECT_EQ(required_long_version(i, 0, 3, 4), lag0[i]) << "L = 0, i = " << i;
    EXPECT_EQ(required_long_version(i, 1, 3, 4), lag1[i]) << "L = 1, i = " << i;
  }
}

TEST(Schedule, ExactRuleUsesTheVersionNamedAndNeverANewerOne) {
  VersionCache<std::string> c(3);  // L = 2
  EXPECT_EQ(c.choose(VersionRule::kExact, 0, true).kind, VersionChoice::kExplore);
  EXPECT_EQ(c.choose(VersionRule::kExact, 5, true).kind, VersionChoice::kWait);
  EXPECT_EQ(c.choose(VersionRule::kExact, 0, false).kind, VersionChoice::kWait);  // the long agent's version 0
  for (std::uint64_t v : {5, 6, 7, 8}) c.put(v, "w" + std::to_string(v));
  EXPECT_EQ(c.size(), 3u);
  EXPECT_EQ(c.newest(), 8u);
  EXPECT_EQ(c.find(5), nullptr);  // the oldest went first
  ASSERT_NE(c.find(6), nullptr);
  EXPECT_EQ(*c.find(6), "w6");
  const VersionChoice six = c.choose(VersionRule::kExact, 6, true);
  EXPECT_EQ(six.kind, VersionChoice::kUse);
  EXPECT_EQ(six.version, 6u);
  EXPECT_EQ(c.choose(VersionRule::kExact, 9, true).kind, VersionChoice::kWait);
  EXPECT_EQ(c.choose(VersionRule::kExact, 5, true).kind, VersionChoice::kGone);
  // Exploring is asked for even while weights are held (the L states after
  // the exploration phase whose weights would predate the first ones).
  EXPECT_EQ(c.choose(VersionRule::kExact, 0, true).kind, VersionChoice::kExplore);
  // The same version again replaces it; out of order it is kept in order.
  c.put(7, "w7'");
  EXPECT_EQ(*c.find(7), "w7'");
  c.put(4, "w4");  // older than every one held: kept only if there is room
  EXPECT_EQ(c.find(4), nullptr);
  EXPECT_EQ(c.newest(), 8u);
}

TEST(Schedule, AtLeastRuleUsesTheNewest) {
  VersionCache<int> c(1);
  EXPECT_EQ(c.choose(VersionRule::kAtLeast, 0, true).kind, VersionChoice::kExplore);
  EXPECT_EQ(c.choose(VersionRule::kAtLeast, 0, false).kind, VersionChoice::kWait);
  c.put(0, 0);
  EXPECT_EQ(c.choose(VersionRule::kAtLeast, 0, false).kind, VersionChoice::kUse);
  c.put(7, 7);
  const VersionChoice any = c.choose(VersionRule::kAtLeast, 3, true);
  EXPECT_EQ(any.kind, VersionChoice::kUse);
  EXPECT_EQ(any.version, 7u);
  EXPECT_EQ(c.choose(VersionRule::kAtLeast, 8, true).kind, VersionChoice::kWait);
}

TEST(EpisodeGate, HoldsTheNextEpisodeUntilTheTrainerCompletesThisOne) {
  std::vector<std::uint64_t> complete = {0, 0};  // per actor
  EpisodeGate<int> gate([&](std::uint32_t a) { return complete[a]; });
  int ev = 10;
  EXPECT_TRUE(gate.admit(0, 0, ev));
  ev = 11;
  EXPECT_FALSE(gate.admit(0, 1, ev));  // episode 1 before episode 0 is complete
  ev = 12;
  EXPECT_FALSE(gate.admit(0, 1, ev));
  ev = 20;
  EXPECT_TRUE(gate.admit(1, 0, ev));  // another actor is not held by actor 0
  EXPECT_EQ(gate.held(), 2u);
  EXPECT_FALSE(gate.release().has_value());
  complete[0] = 1;
  auto a = gate.release();
  auto b = gate.release();
  ASSERT_TRUE(a && b);
  EXPECT_EQ(*a, 11);  // in arrival order
  EXPECT_EQ(*b, 12);
  EXPECT_FALSE(gate.release().has_value());
  EXPECT_EQ(gate.held(), 0u);
}

// parse_learning_config rejects `yaml`, naming learning.<key> and `why`.
void expect_rejected(const char* yaml, const char* key, const char* why) {
  const env::Scenario sc{env::ScenarioConfig{}};
  try {
    parse_learning_config(YAML::Load(yaml), sc);
    ADD_FAILURE() << yaml << " was accepted";
  } catch (const env::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(std::string("learning.") + key), std::string::npos) << what;
    EXPECT_NE(what.find(why), std::string::npos) << what;
  }
}

TEST(Schedule, PolicyLagIsANonNegativeIntegerUpToTheBound) {
  const env::Scenario sc{env::ScenarioConfig{}};
  expect_rejected("{policy_lag: -1}", "policy_lag", "must be >= 0");
  expect_rejected("{policy_lag: 1.5}", "policy_lag", "expected an integer");
  expect_rejected("{policy_lag: one}", "policy_lag", "expected an integer");
  expect_rejected("{policy_lag: 17}", "policy_lag", "must be <= 16");
  expect_rejected("{policy_lag: ~}", "policy_lag", "policy_lag");
  EXPECT_EQ(parse_learning_config(YAML::Load("{}"), sc).policy_lag, 0);
  EXPECT_EQ(parse_learning_config(YAML::Load("{policy_lag: 2}"), sc).policy_lag, 2);
  EXPECT_EQ(parse_learning_config(YAML::Load("{policy_lag: 16}"), sc).policy_lag, kMaxPolicyLag);
}

TEST(Schedule, PublishEveryIsAPositiveIntegerUpToTheBound) {
  const env::Scenario sc{env::ScenarioConfig{}};
  expect_rejected("{publish_every: 0}", "publish_every", "must be >= 1");
  expect_rejected("{publish_every: -2}", "publish_every", "must be >= 1");
  expect_rejected("{publish_every: 2.5}", "publish_every", "expected an integer");
  expect_rejected("{publish_every: 1001}", "publish_every", "must be <= 1000");
  EXPECT_EQ(parse_learning_config(YAML::Load("{}"), sc).publish_every, 1);
  EXPECT_EQ(parse_learning_config(YAML::Load("{publish_every: 4}"), sc).publish_every, 4);
  EXPECT_EQ(parse_learning_config(YAML::Load("{publish_every: 1000}"), sc).publish_every, kMaxPublishEvery);
}

}  // namespace
}  // namespace airs::learn
