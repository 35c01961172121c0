// The learner's repair of lost weights (learner/src/weights_repair.cpp): a
// state seen a second time gets the weights it waits for written again, and
// nothing else does.
#include <gtest/gtest.h>

#include "airs/protocol/schedule.hpp"
#include "airs/learn/weights_repair.hpp"

namespace {

using airs::learn::WeightsRepair;
using Kind = WeightsRepair::StateKind;
using namespace std::chrono_literals;

std::vector<std::pair<std::string, std::uint64_t>> what(const std::vector<const WeightsRepair::Held*>& v) {
  std::vector<std::pair<std::string, std::uint64_t>> out;
  for (const auto* h : v) out.emplace_back(h->policy, h->version);
  return out;
}

TEST(WeightsRepair, AFirstStateGetsNothingAndARepeatGetsTheVersionItNeeds) {
  WeightsRepair r(4, 200ms);
  const auto t0 = WeightsRepair::Clock::time_point{} + 1h;
  r.published(airs::learn::kLongPolicy, 28, "q28");
  r.published(airs::learn::kLongPolicy, 29, "q29");
  r.published(airs::learn::kLongPolicy, 30, "q30");
  EXPECT_TRUE(r.on_state(Kind::kLong, 0, 30, 29, t0).empty());  // first sight of state 30
  const auto again = r.on_state(Kind::kLong, 0, 30, 29, t0 + 1s);
  ASSERT_EQ(what(again), (std::vector<std::pair<std::string, std::uint64_t>>{{"long", 29}}));
  EXPECT_EQ(again[0]->blob, "q29");
  EXPECT_EQ(r.rewritten(), 1u);
  // A version no longer (or not yet) held: the newest.
  EXPECT_EQ(what(r.on_state(Kind::kLong, 0, 30, 7, t0 + 2s)),
            (std::vector<std::pair<std::string, std::uint64_t>>{{"long", 30}}));
}

TEST(WeightsRepair, ShortStatesGetTheEncoderAndTheActorButNotInExploration) {
  WeightsRepair r;
  const auto t0 = WeightsRepair::Clock::time_point{} + 1h;
  r.published(airs::learn::kShortEncoderPolicy, 40, "enc");
  r.published(airs::learn::kShortActorPolicy, 41, "a41");
  r.published(airs::learn::kShortActorPolicy, 42, "a42");
  r.published(airs::learn::kLongPolicy, 3, "q3");
  EXPECT_TRUE(r.on_state(Kind::kShort, 0, 5, 0, t0).empty());
  EXPECT_TRUE(r.on_state(Kind::kShort, 0, 5, 0, t0 + 1s).empty());  // exploration: needs no weights
  EXPECT_TRUE(r.on_state(Kind::kShort, 0, 42, 41, t0 + 2s).empty());
  EXPECT_EQ(what(r.on_state(Kind::kShort, 0, 42, 41, t0 + 3s)),
            (std::vector<std::pair<std::string, std::uint64_t>>{{"short_encoder", 40}, {"short_actor", 41}}));
  // Another actor's states are its own: its first state 42 is a first sight.
  EXPECT_TRUE(r.on_state(Kind::kShort, 1, 42, 41, t0 + 3s).empty());
  // And a long state with the same seq is not a repeat of a short one.
  EXPECT_TRUE(r.on_state(Kind::kLong, 0, 42, 3, t0 + 3s).empty());
}

TEST(WeightsRepair, RewritesAreSpacedAndOnlyTheLastFewVersionsAreHeld) {
  WeightsRepair r(2, 500ms);
  const auto t0 = WeightsRepair::Clock::time_point{} + 1h;
  for (std::uint64_t v = 1; v <= 5; ++v) r.published(airs::learn::kLongPolicy, v, "q" + std::to_string(v));
  EXPECT_TRUE(r.on_state(Kind::kLong, 0, 9, 4, t0).empty());
  EXPECT_EQ(r.on_state(Kind::kLong, 0, 9, 4, t0 + 100ms).size(), 1u);
  EXPECT_TRUE(r.on_state(Kind::kLong, 0, 9, 4, t0 + 400ms).empty());  // within 500 ms of the last rewrite
  EXPECT_EQ(r.on_state(Kind::kLong, 0, 9, 4, t0 + 700ms).size(), 1u);
  // Versions 1-3 are gone (2 held): asking for 2 gets the newest, 5.
  EXPECT_EQ(r.on_state(Kind::kLong, 0, 9, 2, t0 + 2s)[0]->version, 5u);
  // The same version published again replaces its blob rather than taking a slot.
  r.published(airs::learn::kLongPolicy, 5, "q5'");
  EXPECT_EQ(r.on_state(Kind::kLong, 0, 9, 4, t0 + 3s)[0]->version, 4u);
  EXPECT_EQ(r.on_state(Kind::kLong, 0, 9, 5, t0 + 4s)[0]->blob, "q5'");
  EXPECT_THROW(WeightsRepair(0), std::invalid_argument);
}

TEST(WeightsRepair, NothingHeldNothingWritten) {
  WeightsRepair r;
  const auto t0 = WeightsRepair::Clock::time_point{} + 1h;
  EXPECT_TRUE(r.on_state(Kind::kLong, 0, 1, 0, t0).empty());
  EXPECT_TRUE(r.on_state(Kind::kLong, 0, 1, 0, t0 + 1s).empty());
  EXPECT_EQ(r.rewritten(), 0u);
}

}  // namespace
