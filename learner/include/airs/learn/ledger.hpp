// What the learner has taken in, per actor: the sequence ledgers that prove
// every step and long outcome arrived exactly once, a digest of what they
// held, the episodes complete, and the bytes the checkpoint keeps of it. No
// DDS, no LibTorch.
//
// The learner keeps no raw states: the trainer holds the transitions it
// samples (Trainer's rings, of latent states) and the VAE's pre-training
// states go to a file (StateStore). For inspection the intake keeps, per
// actor and topic, a digest of every outcome taken: the sum of the CRC-32s
// of each one's content (its sequence number, clock indices, state, action,
// reward and episode end). A sum does not depend on the arrival order, so
// two learners that took the same outcomes, in any order, hold the same
// digests (tests/system/record: a recording replayed into a fresh learner).
//
// Not thread-safe: one ingesting thread.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "airs/learn/transition.hpp"

namespace airs::learn {

// Every sequence number received from each actor: duplicates and gaps.
class SeqLedger {
 public:
  // Returns false if seq was seen before from this actor.
  bool record(std::uint32_t actor, std::uint64_t seq);
  struct Counts {
    std::uint64_t received = 0, unique = 0, duplicates = 0, max_seq = 0, missing = 0;
  };
  Counts counts(std::uint32_t actor) const;
  std::vector<std::uint32_t> actors() const;
  void save(std::vector<std::uint8_t>& out) const;
  // Throws state::StateError ("checkpoint truncated").
  void load(const std::uint8_t*& p, const std::uint8_t* end);

 private:
  struct PerActor {
    std::vector<bool> seen;  // index = seq
    std::uint64_t received = 0, duplicates = 0;
    std::uint64_t unique = 0, max_seq = 0;  // kept with `seen`: counts() is O(1)
  };
  std::map<std::uint32_t, PerActor> per_actor_;
};

// The learner's intake of the outcome topics of `actors` actors (ids 0 ..
// actors - 1) on a clock of `short_per_long` (J) short intervals per long one
// and `long_per_episode` (I) long intervals per episode.
class Intake {
 public:
  Intake(int short_per_long, int long_per_episode, int actors);

  // The global step indices of a sample of its actor (the trainer's clock):
  // short e I J + i J + j, long e I + i.
  std::uint64_t short_step(const SampleKey& k) const;
  std::uint64_t long_step(const SampleKey& k) const;

  // Takes a step outcome: false (nothing recorded) for a duplicate or an
  // actor not configured; else counts it, adds its content to the digest and
  // sets in.actor and in.step from `k`.
  bool take(const SampleKey& k, ShortStepIn& in);
  bool take(const SampleKey& k, LongStepIn& in);

  // Episodes whose every short and long outcome has arrived, per actor (index
  // = actor id) and over all actors.
  std::vector<std::uint64_t> episodes_per_actor() const;
  std::uint64_t episodes_done() const;
  // Whether every actor's outcomes so far make whole episodes.
  bool at_episode_boundary() const;
  // Unique step outcomes over all actors.
  std::uint64_t total_steps() const;

  SeqLedger::Counts step_counts(std::uint32_t actor) const { return steps_.counts(actor); }
  SeqLedger::Counts long_counts(std::uint32_t actor) const { return longs_.counts(actor); }
  // The content digests of an actor's step and long outcomes (0 before any).
  std::uint64_t step_digest(std::uint32_t actor) const;
  std::uint64_t long_digest(std::uint32_t actor) const;

  // The checkpoint's bytes: both ledgers, then per actor the two digests.
  std::vector<std::uint8_t> save() const;
  // Throws state::StateError for truncated bytes or an actor not configured.
  void load(const std::vector<std::uint8_t>& bytes);

  // The per-actor YAML list of learner_summary.yaml (starting on a new line).
  std::string summary_yaml() const;

 private:
  struct Digests {
    std::uint64_t steps = 0, longs = 0;
  };
  bool configured(std::uint32_t actor) const { return actor < static_cast<std::uint32_t>(actors_); }

  std::uint64_t short_per_long_, long_per_episode_;
  int actors_;
  SeqLedger steps_, longs_;
  std::map<std::uint32_t, Digests> digests_;
  std::vector<std::uint8_t> scratch_;
};

}  // namespace airs::learn
