// What the learner takes from each outcome topic, as plain values: the inputs
// of the sequence ledger (ledger.hpp) and of the trainer (trainer.hpp). The
// node fills them from the DDS samples; no DDS, no LibTorch here.
#pragma once

#include <cstdint>
#include <vector>

namespace airs::learn {

// Where a sample sits in its actor's run (the header every sample carries).
struct SampleKey {
  std::uint32_t actor = 0;
  std::uint64_t seq = 0;  // per actor and topic, from 1
  int episode = 0, long_index = 0, short_index = 0;
};

struct ShortStepIn {
  std::uint32_t actor = 0;
  std::uint64_t step = 0;     // global short-interval index of the actor
  std::vector<float> state;   // s_t (short_state layout)
  std::vector<float> action;  // K ratios, then N_A phases (rad)
  float reward = 0.0f;
  bool episode_end = false;
};

struct LongStepIn {
  std::uint32_t actor = 0;
  std::uint64_t step = 0;  // global long-interval index of the actor
  int action = 0;          // grid index chosen
  float reward = 0.0f;
  bool episode_end = false;
};

}  // namespace airs::learn
