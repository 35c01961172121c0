// learner_core: the sequence ledger (counts of unique, duplicate and missing
// sequence numbers per actor, against a direct count of a random arrival
// order, kept across a save/load round trip), the intake built on it (step
// arithmetic, episode counting, content digests, its checkpoint bytes) and
// the checkpoint (framing, payload, when one is due, the pair with its
// manifest and the resume that reads it back). No DDS, no LibTorch.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <set>
#include <vector>

#include "airs/config/error.hpp"
#include "airs/learn/checkpoint.hpp"
#include "airs/learn/ledger.hpp"
#include "airs/state/files.hpp"
#include "airs/state/manifest.hpp"

namespace airs::learn {
namespace {

TEST(SeqLedger, CountsMatchADirectCountOfShuffledArrivalsWithDuplicatesAndGaps) {
  std::mt19937_64 rng(7);
  SeqLedger ledger;
  for (std::uint32_t actor = 0; actor < 3; ++actor) {
    std::vector<std::uint64_t> arrivals;
    for (std::uint64_t s = 1; s <= 5000; ++s) {
      if (rng() % 10 == 0) continue;                 // lost
      arrivals.push_back(s);
      if (rng() % 7 == 0) arrivals.push_back(s);     // delivered twice
    }
    std::shuffle(arrivals.begin(), arrivals.end(), rng);
    std::set<std::uint64_t> seen;
    std::uint64_t duplicates = 0;
    for (const std::uint64_t s : arrivals) {
      const bool fresh = seen.insert(s).second;
      duplicates += fresh ? 0 : 1;
      EXPECT_EQ(ledger.record(actor, s), fresh) << "seq " << s;
    }
    const SeqLedger::Counts c = ledger.counts(actor);
    EXPECT_EQ(c.received, arrivals.size());
    EXPECT_EQ(c.unique, seen.size());
    EXPECT_EQ(c.duplicates, duplicates);
    EXPECT_EQ(c.max_seq, *seen.rbegin());
    EXPECT_EQ(c.missing, *seen.rbegin() - seen.size());
  }
  EXPECT_EQ(ledger.counts(9).received, 0U);  // an actor never heard from

  std::vector<std::uint8_t> bytes;
  ledger.save(bytes);
  SeqLedger back;
  const std::uint8_t* p = bytes.data();
  back.load(p, bytes.data() + bytes.size());
  for (std::uint32_t actor = 0; actor < 3; ++actor) {
    const auto a = ledger.counts(actor), b = back.counts(actor);
    EXPECT_EQ(a.received, b.received);
    EXPECT_EQ(a.unique, b.unique);
    EXPECT_EQ(a.duplicates, b.duplicates);
    EXPECT_EQ(a.max_seq, b.max_seq);
    EXPECT_EQ(a.missing, b.missing);
  }
  EXPECT_FALSE(back.record(0, ledger.counts(0).max_seq));  // still known after the round trip
}

// ---- the intake ------------------------------------------------------------

constexpr int kJ = 2, kI = 3;  // short intervals per long, long per episode

// Step outcome e, i, j of one actor with a content that depends on all of it.
ShortStepIn step_in(int e, int i, int j, float salt = 0.0f) {
  ShortStepIn in;
  in.state = {static_cast<float>(e), static_cast<float>(i), static_cast<float>(j), salt};
  in.action = {0.5f, 0.25f * static_cast<float>(j)};
  in.reward = -0.1f * static_cast<float>(i + j);
  in.episode_end = i == kI - 1 && j == kJ - 1;
  return in;
}
SampleKey key(std::uint32_t actor, int e, int i, int j) {
  const std::uint64_t seq = static_cast<std::uint64_t>((e * kI + i) * kJ + j) + 1;
  return {actor, seq, e, i, j};
}
SampleKey long_key(std::uint32_t actor, int e, int i) { return {actor, static_cast<std::uint64_t>(e * kI + i) + 1, e, i, 0}; }
LongStepIn long_in(int e, int i) {
  LongStepIn in;
  in.action = 7 * e + i;
  in.reward = -0.5f * static_cast<float>(i);
  in.episode_end = i == kI - 1;
  return in;
}

// Feeds `episodes` whole episodes of `actor` (step and long outcomes) in order.
void feed(Intake& intake, std::uint32_t actor, int from, int episodes) {
  for (int e = from; e < from + episodes; ++e) {
    for (int i = 0; i < kI; ++i) {
      for (int j = 0; j < kJ; ++j) {
        ShortStepIn in = step_in(e, i, j);
        ASSERT_TRUE(intake.take(key(actor, e, i, j), in));
      }
      LongStepIn l = long_in(e, i);
      ASSERT_TRUE(intake.take(long_key(actor, e, i), l));
    }
  }
}

TEST(Intake, StepIndicesOfTheTrainersClock) {
  const Intake intake(kJ, kI, 1);
  for (int e = 0; e < 3; ++e) {
    for (int i = 0; i < kI; ++i) {
      for (int j = 0; j < kJ; ++j) {
        EXPECT_EQ(intake.short_step(key(0, e, i, j)), key(0, e, i, j).seq - 1);  // seq counts from 1 in that order
        EXPECT_EQ(intake.long_step(long_key(0, e, i)), static_cast<std::uint64_t>(e * kI + i));
      }
    }
  }
  // Beyond 32 bits: episode 10^6 of I = J = 10^4.
  const Intake big(10000, 10000, 1);
  EXPECT_EQ(big.short_step({0, 1, 1000000, 2, 3}), 1000000ULL * 10000 * 10000 + 2 * 10000 + 3);
}

TEST(Intake, TakesEachOutcomeOnceAndCountsWholeEpisodes) {
  Intake intake(kJ, kI, 2);
  ShortStepIn in = step_in(0, 0, 0);
  ASSERT_TRUE(intake.take(key(1, 0, 0, 0), in));
  EXPECT_EQ(in.actor, 1u);
  EXPECT_EQ(in.step, 0u);
  EXPECT_FALSE(intake.take(key(1, 0, 0, 0), in)) << "a duplicate must not be taken";
  EXPECT_FALSE(intake.take(key(2, 0, 0, 0), in)) << "actor 2 is not configured";
  EXPECT_FALSE(intake.at_episode_boundary());
  feed(intake, 0, 0, 2);
  EXPECT_EQ(intake.episodes_per_actor(), (std::vector<std::uint64_t>{2, 0}));
  EXPECT_FALSE(intake.at_episode_boundary());
  // Actor 1: the rest of episode 0 but its last long outcome.
  for (int i = 0; i < kI; ++i) {
    for (int j = 0; j < kJ; ++j) {
      if (i == 0 && j == 0) continue;
      ShortStepIn s = step_in(0, i, j);
      ASSERT_TRUE(intake.take(key(1, 0, i, j), s));
    }
    if (i == kI - 1) continue;
    LongStepIn l = long_in(0, i);
    ASSERT_TRUE(intake.take(long_key(1, 0, i), l));
  }
  EXPECT_EQ(intake.episodes_per_actor(), (std::vector<std::uint64_t>{2, 0})) << "a long outcome is missing";
  LongStepIn l = long_in(0, kI - 1);
  ASSERT_TRUE(intake.take(long_key(1, 0, kI - 1), l));
  EXPECT_EQ(l.step, static_cast<std::uint64_t>(kI - 1));
  EXPECT_EQ(intake.episodes_per_actor(), (std::vector<std::uint64_t>{2, 1}));
  EXPECT_EQ(intake.episodes_done(), 3u);
  EXPECT_TRUE(intake.at_episode_boundary());
  EXPECT_EQ(intake.total_steps(), 3u * kI * kJ);
  EXPECT_EQ(intake.step_counts(1).duplicates, 1u);
  EXPECT_EQ(intake.long_counts(1).unique, static_cast<std::uint64_t>(kI));
}

TEST(Intake, DigestsAreTheContentInAnyOrder) {
  // The same outcomes in another order (and with duplicates) give the same
  // digests; one changed value in one outcome changes them.
  std::vector<std::pair<SampleKey, ShortStepIn>> steps;
  for (int e = 0; e < 2; ++e) {
    for (int i = 0; i < kI; ++i) {
      for (int j = 0; j < kJ; ++j) steps.push_back({key(0, e, i, j), step_in(e, i, j)});
    }
  }
  Intake a(kJ, kI, 1), b(kJ, kI, 1), c(kJ, kI, 1), d(kJ, kI, 1);
  for (auto [k, in] : steps) a.take(k, in);
  auto shuffled = steps;
  std::shuffle(shuffled.begin(), shuffled.end(), std::mt19937_64(3));
  shuffled.push_back(steps[4]);
  for (auto [k, in] : shuffled) b.take(k, in);
  EXPECT_NE(a.step_digest(0), 0u);
  EXPECT_EQ(a.step_digest(0), b.step_digest(0));
  for (const auto& [what, change] : std::vector<std::pair<const char*, std::function<void(ShortStepIn&)>>>{
           {"state", [](ShortStepIn& in) { in.state[3] = 1e-6f; }},
           {"action", [](ShortStepIn& in) { in.action[0] = 0.5000001f; }},
           {"reward", [](ShortStepIn& in) { in.reward += 1e-6f; }},
           {"episode end", [](ShortStepIn& in) { in.episode_end = !in.episode_end; }}}) {
    Intake x(kJ, kI, 1);
    for (std::size_t n = 0; n < steps.size(); ++n) {
      auto [k, in] = steps[n];
      if (n == 5) change(in);
      x.take(k, in);
    }
    EXPECT_NE(x.step_digest(0), a.step_digest(0)) << what;
  }
  // Long outcomes: the chosen grid index counts.
  for (int i = 0; i < kI; ++i) {
    LongStepIn l = long_in(0, i), m = long_in(0, i);
    if (i == 1) m.action += 1;
    c.take(long_key(0, 0, i), l);
    d.take(long_key(0, 0, i), m);
  }
  EXPECT_NE(c.long_digest(0), d.long_digest(0));
}

TEST(Intake, CheckpointBytesRoundTrip) {
  Intake a(kJ, kI, 2);
  feed(a, 0, 0, 2);
  feed(a, 1, 0, 1);
  Intake b(kJ, kI, 2);
  b.load(a.save());
  EXPECT_EQ(b.episodes_per_actor(), a.episodes_per_actor());
  EXPECT_EQ(b.total_steps(), a.total_steps());
  EXPECT_EQ(b.summary_yaml(), a.summary_yaml());
  for (std::uint32_t actor : {0u, 1u}) {
    EXPECT_EQ(b.step_digest(actor), a.step_digest(actor));
    EXPECT_EQ(b.long_digest(actor), a.long_digest(actor));
  }
  ShortStepIn in = step_in(0, 1, 1);
  EXPECT_FALSE(b.take(key(0, 0, 1, 1), in)) << "still known after the round trip";
  // The same outcomes after the load as before it give the same digests.
  feed(a, 1, 1, 1);
  feed(b, 1, 1, 1);
  EXPECT_EQ(b.step_digest(1), a.step_digest(1));
  // A checkpoint of more actors than configured, and cut bytes, are refused.
  Intake one(kJ, kI, 1);
  EXPECT_THROW(one.load(a.save()), airs::state::StateError);
  std::vector<std::uint8_t> cut = a.save();
  cut.pop_back();
  EXPECT_THROW(b.load(cut), airs::state::StateError);
}

// ---- the checkpoint ---------------------------------------------------------

class CheckpointTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("airs_ckpt_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    config_ = YAML::Load("launcher: {actors: 1}\nenv_node: {mode: lockstep}\nlearning: {explore: true}\n");
    run_ = {airs::state::config_fingerprint(config_), 1, "lockstep"};
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
  YAML::Node config_;
  airs::state::RunIdentity run_;
};

TEST_F(CheckpointTest, FramingAndPayload) {
  const CheckpointPayload p{{1, 2, 3}, std::string("trainer\0state", 13)};
  const std::string path = (dir_ / "c.ckpt").string();
  {
    airs::state::AtomicFile out(path);
    write_checkpoint(out, p);
    out.commit();
  }
  const CheckpointPayload q = CheckpointPayload::from_bytes(read_checkpoint(path));
  // The pieces are written as one payload: its length, the intake, the trainer's state.
  const std::vector<std::uint8_t> joined = {3, 0, 0, 0, 0, 0, 0, 0, 1, 2, 3, 't', 'r', 'a', 'i', 'n', 'e', 'r', 0,
                                            's', 't', 'a', 't', 'e'};
  EXPECT_EQ(read_checkpoint(path), joined);
  write_checkpoint((dir_ / "joined.ckpt").string(), joined);
  EXPECT_EQ(airs::state::read_file(dir_ / "joined.ckpt"), airs::state::read_file(path));
  EXPECT_EQ(q.intake, p.intake);
  EXPECT_EQ(q.trainer, p.trainer);
  std::string file = airs::state::read_file(path);
  EXPECT_EQ(file.substr(0, 8), "AIRSCKP2");
  const auto rewrite = [&](const std::string& text) { std::ofstream(path, std::ios::binary) << text; };
  std::string flipped = file;
  flipped[20] ^= 1;
  rewrite(flipped);
  EXPECT_THROW(read_checkpoint(path), airs::state::StateError);
  rewrite(file.substr(0, file.size() - 1));
  EXPECT_THROW(read_checkpoint(path), airs::state::StateError);
  std::string old = file;
  old[7] = '1';
  rewrite(old);
  try {
    read_checkpoint(path);
    ADD_FAILURE() << "an AIRSCKP1 file was read";
  } catch (const airs::state::StateError& e) {
    EXPECT_NE(std::string(e.what()).find("older learner"), std::string::npos) << e.what();
  }
  EXPECT_THROW(CheckpointPayload::from_bytes({9, 0, 0, 0, 0, 0, 0, 0, 1}), airs::state::StateError);
}

TEST_F(CheckpointTest, DueAtEpisodeBoundariesEveryNAndNotTooOften) {
  LearnerConfig cfg;
  cfg.checkpoint_every_episodes = 2;
  cfg.checkpoint_min_interval_s = 0.0;
  Checkpointer c(dir_, cfg, run_);
  const auto t = std::chrono::steady_clock::now();
  std::vector<int> due;
  for (std::uint64_t e : {0, 1, 1, 2, 2, 2, 3, 4, 5, 7}) due.push_back(c.due(e, t) ? 1 : 0);
  EXPECT_EQ(due, (std::vector<int>{0, 0, 0, 1, 0, 0, 0, 1, 0, 1}));
  EXPECT_EQ(c.last_due_episodes(), 7u);
  // checkpoint_every_episodes 0: never due (only the final checkpoint).
  cfg.checkpoint_every_episodes = 0;
  Checkpointer never(dir_, cfg, run_);
  for (std::uint64_t e = 1; e < 5; ++e) EXPECT_FALSE(never.due(e, t));
  // A checkpoint younger than checkpoint_min_interval_s delays the next one to a later boundary.
  cfg.checkpoint_every_episodes = 1;
  cfg.checkpoint_min_interval_s = 60.0;
  Checkpointer slow(dir_, cfg, run_, /*episodes_done=*/3);
  Intake intake(kJ, kI, 1);
  EXPECT_FALSE(slow.due(3, t)) << "the resumed count is not a new boundary";
  EXPECT_TRUE(slow.due(4, t)) << "the first checkpoint is due at once";
  slow.write(intake, [] { return std::string(); }, [] { return std::nullopt; });
  const auto now = std::chrono::steady_clock::now();
  EXPECT_FALSE(slow.due(5, now));
  EXPECT_FALSE(slow.due(5, now + std::chrono::seconds(61))) << "only at a new boundary";
  EXPECT_TRUE(slow.due(6, now + std::chrono::seconds(61)));
}

TEST_F(CheckpointTest, WrittenPairResumesTheSameRunOnly) {
  LearnerConfig cfg;
  Checkpointer c(dir_, cfg, run_);
  Intake intake(kJ, kI, 1);
  feed(intake, 0, 0, 2);
  const std::string store(64, 's');
  { std::ofstream(dir_ / "store.f32", std::ios::binary) << store; }
  int synced = 0;
  c.write(intake, [] { return std::string("TRAINER"); }, [&]() -> std::optional<airs::state::FileCheck> {
    ++synced;
    return airs::state::FileCheck{"store.f32", store.size(), airs::state::crc32(store), true};
  });
  EXPECT_EQ(synced, 1);
  EXPECT_EQ(c.written(), 1u);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "checkpoints" / "learner.ckpt.tmp"));

  const ResumePoint p = read_resume_point(dir_, run_, config_);
  EXPECT_FALSE(p.renamed_manifest);
  EXPECT_EQ(p.manifest.episodes_done, 2u);
  EXPECT_EQ(p.manifest.steps, 2u * kI * kJ);
  EXPECT_EQ(p.payload.trainer, "TRAINER");
  Intake back(kJ, kI, 1);
  std::string loaded;
  restore(p, back, [&](const std::string& s) { loaded = s; });
  EXPECT_EQ(loaded, "TRAINER");
  EXPECT_EQ(back.step_digest(0), intake.step_digest(0));
  // No trainer to load the trainer's state into: refused, naming the file.
  Intake again(kJ, kI, 1);
  try {
    restore(p, again, nullptr);
    ADD_FAILURE() << "a trainer's state was ignored";
  } catch (const airs::state::StateError& e) {
    EXPECT_NE(std::string(e.what()).find("learner.ckpt: holds a trainer"), std::string::npos) << e.what();
  }
  // Another run: one line, a ConfigError (exit 2).
  airs::state::RunIdentity two = run_;
  two.actors = 2;
  try {
    read_resume_point(dir_, two, config_);
    ADD_FAILURE() << "another run was resumed";
  } catch (const airs::config::ConfigError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("--resume: the run has 1 actor, not 2", 0), 0u) << e.what();
  }
  EXPECT_THROW(read_resume_point("", run_, config_), airs::config::ConfigError);
  // A kill between the two renames leaves learner.yaml.tmp: it is put in place.
  std::filesystem::rename(dir_ / "checkpoints" / "learner.yaml", dir_ / "checkpoints" / "learner.yaml.tmp");
  const ResumePoint q = read_resume_point(dir_, run_, config_);
  EXPECT_TRUE(q.renamed_manifest);
  EXPECT_TRUE(std::filesystem::exists(dir_ / "checkpoints" / "learner.yaml"));
  // The store changed under the checkpoint: refused.
  { std::ofstream(dir_ / "store.f32", std::ios::binary) << std::string(64, 't'); }
  EXPECT_THROW(read_resume_point(dir_, run_, config_), airs::state::StateError);
}

}  // namespace
}  // namespace airs::learn
