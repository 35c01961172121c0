// The `learner:` section of a launch file: how the learner node stores raw
// transitions and checkpoints. Parsed here, in learner_core, so that the
// launcher checks it before any node starts and the learner reads it the
// same way. No DDS, no LibTorch; plain value.
#pragma once

#include <cstddef>

namespace YAML {
class Node;
}

namespace airs::learn {

struct LearnerConfig {
  int replay_capacity = 10000;        // raw steps kept per actor (paper: 10 000)
  int checkpoint_every_episodes = 1;  // 0: only at the end
  // An episode's checkpoint is skipped while the last one is younger than
  // this, seconds: a fast run (the model-based policy finishes an episode in
  // tens of milliseconds) would otherwise spend a core copying the raw replay.
  double checkpoint_min_interval_s = 2.0;
  // With no learned policy the learner only stores transitions, off every
  // step's critical path: it lowers its priority by this much (0: not), so
  // that on shared cores the env and the agents run first when they wake.
  int nice_when_storing = 10;
};

// Reads the learner: mapping (null: the defaults) strictly. `state_floats`
// is the size of one raw state (learn::short_state_dim): the raw replay of
// one actor must fit config::limits::kMaxReplayBytes. Throws ConfigError
// naming learner.<key>.
LearnerConfig parse_learner_config(const YAML::Node& section, std::size_t state_floats);

}  // namespace airs::learn
