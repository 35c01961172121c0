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

class RunMetrics {
 public:
  RunMetrics() = default;
  ~RunMetrics();
  RunMetrics(const RunMetrics&) = delete;
  RunMetrics& operator=(const RunMetrics&) = delete;

  // Opens <dir>/steps_actor<a>.csv and <dir>/episodes_actor<a>.csv, new;
  // with first_episode > 0, continues existing files, dropping their rows of
  // episodes from first_episode on. Throws std::runtime_error.
  void open(const std::string& dir, std::uint32_t actor, int first_episode = 0);
  bool is_open() const { return steps_ != nullptr; }

  void step(const Clock& clock, int grid_index, const ShortAction& action, const Outcome& out,
            std::uint64_t policy_version);
  // Writes the episode row of everything recorded since the last call.
  void end_episode(int episode);

  double episode_reward() const { return reward_; }
  double episode_mean_utility() const { return n_ > 0 ? utility_ / n_ : 0.0; }

 private:
  std::FILE* steps_ = nullptr;
  std::FILE* episodes_ = nullptr;
  double reward_ = 0.0, utility_ = 0.0, energy_ = 0.0, sinr_ = 0.0, met_ = 0.0;
  int n_ = 0;
};

}  // namespace airs::env
