// Experience storage of the learner: per-actor replay buffers of short- and
// long-timescale transitions, the ledger that proves every transition arrived
// exactly once, and checkpoints of both. No DDS, no LibTorch.
//
// A short transition is (s_t, a_t, r_t, s_{t+1}, done_t). Observations are
// stored once per step in a ring; the next observation of step t is the
// observation of step t+1 of the same actor, so a transition becomes
// sampleable when its successor arrives (or at once when it ends an episode).
// Not thread-safe: one ingesting thread.
#pragma once

#include <cstdint>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "airs/state/files.hpp"

namespace airs::learn {

struct StepRecord {
  std::uint64_t seq = 0;
  int episode = 0, long_index = 0, short_index = 0;
  std::vector<float> obs;     // observation s_t
  std::vector<float> action;  // a_t
  float reward = 0.0f;
  bool episode_end = false;
};

// Ring of the newest `capacity` steps of one actor.
class ActorReplay {
 public:
  ActorReplay(std::size_t obs_dim, std::size_t act_dim, std::size_t capacity);

  void push(const StepRecord& r);
  std::size_t steps() const { return size_; }
  // Transitions whose successor is known (or that end an episode).
  std::size_t transitions() const;
  std::size_t capacity() const { return capacity_; }
  std::size_t obs_dim() const { return obs_dim_; }
  std::size_t act_dim() const { return act_dim_; }

  // i-th stored step, 0 = oldest.
  const float* obs(std::size_t i) const { return &obs_[slot(i) * obs_dim_]; }
  const float* action(std::size_t i) const { return &act_[slot(i) * act_dim_]; }
  float reward(std::size_t i) const { return reward_[slot(i)]; }
  bool done(std::size_t i) const { return done_[slot(i)] != 0; }
  std::uint64_t seq(std::size_t i) const { return seq_[slot(i)]; }
  // Whether step i has a usable successor (or is terminal).
  bool complete(std::size_t i) const;

  // Raw state for checkpoints.
  void save(std::vector<std::uint8_t>& out) const;
  void load(const std::uint8_t*& p, const std::uint8_t* end);

 private:
  std::size_t slot(std::size_t i) const { return (head_ + capacity_ - size_ + i) % capacity_; }
  std::size_t obs_dim_, act_dim_, capacity_;
  std::size_t head_ = 0, size_ = 0;  // next write slot, number stored
  std::vector<float> obs_, act_, reward_;
  std::vector<std::uint8_t> done_;
  std::vector<std::uint64_t> seq_;
};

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
  void load(const std::uint8_t*& p, const std::uint8_t* end);

 private:
  struct PerActor {
    std::vector<bool> seen;  // index = seq
    std::uint64_t received = 0, duplicates = 0;
    std::uint64_t unique = 0, max_seq = 0;  // kept with `seen`: counts() is O(1)
  };
  std::map<std::uint32_t, PerActor> per_actor_;
};

// The checkpoint file: a magic with the format version, the payload's length,
// the payload and its CRC-32, written to `out` (committed by the caller, e.g.
// together with the manifest, airs/state/manifest.hpp).
void write_checkpoint(state::AtomicFile& out, const std::vector<std::uint8_t>& payload);
// The same to `path`, atomically (PATH.tmp, fsync, rename; no PATH.tmp left
// on failure). Throws state::StateError naming the file and the errno.
void write_checkpoint(const std::string& path, const std::vector<std::uint8_t>& payload);
// Reads and verifies a checkpoint; throws std::runtime_error naming the problem.
std::vector<std::uint8_t> read_checkpoint(const std::string& path);

}  // namespace airs::learn
