// Per-step and per-episode metrics files of a run (CSV), written the same way
// by env_node serve and by the in-process reference loop, so that the two
// can be compared byte for byte. Values are printed with 17 significant
// digits: equal doubles give equal text. Not thread-safe.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "airs/env/scenario.hpp"

namespace airs::env {

// Rows per episode of a steps file: J short intervals in each of I long ones.
struct EpisodeShape {
  int short_per_long = 0;    // J
  int long_per_episode = 0;  // I
};

// The text a metrics file of <dir> keeps when its run resumes at episode
// `first`: the header and the first rows, which must be complete and exactly
// the rows of episodes 0 .. first-1 in order (row k of a steps file is episode
// k / (I J), long interval k / J mod I, short interval k mod J; row k of an
// episodes file is episode k). Rows after them (the interrupted episode,
// perhaps a partial line) are dropped. Throws std::runtime_error naming the
// file and the first row missing or out of place.
std::string resumable_steps(const std::string& path, int first, EpisodeShape shape);
std::string resumable_episodes(const std::string& path, int first);
// Both files of `actor` in `dir` (what airs_launch --resume checks before it
// starts anything); the same error.
void check_resumable_metrics(const std::string& dir, std::uint32_t actor, int first, EpisodeShape shape);

class RunMetrics {
 public:
  RunMetrics() = default;
  ~RunMetrics();
  RunMetrics(const RunMetrics&) = delete;
  RunMetrics& operator=(const RunMetrics&) = delete;

  // Opens <dir>/steps_actor<a>.csv and <dir>/episodes_actor<a>.csv, new;
  // with first_episode > 0, continues existing files, keeping exactly their
  // rows of the episodes before first_episode (checked as
  // check_resumable_metrics does; the cut file replaces the old one whole).
  // Throws std::runtime_error (a full disk: state::StateError naming the file).
  void open(const std::string& dir, std::uint32_t actor, int first_episode = 0, EpisodeShape shape = {});
  bool is_open() const { return steps_ != nullptr; }

  void step(const Clock& clock, int grid_index, const ShortAction& action, const Outcome& out,
            std::uint64_t policy_version);
  // Writes the episode row of everything recorded since the last call and
  // flushes both files (throws state::StateError when they cannot be written).
  void end_episode(int episode);

  double episode_reward() const { return reward_; }
  double episode_mean_utility() const { return n_ > 0 ? utility_ / n_ : 0.0; }

 private:
  std::FILE* steps_ = nullptr;
  std::FILE* episodes_ = nullptr;
  std::string steps_path_, episodes_path_;
  double reward_ = 0.0, utility_ = 0.0, energy_ = 0.0, sinr_ = 0.0, met_ = 0.0;
  int n_ = 0;
};

}  // namespace airs::env
