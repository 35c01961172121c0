// The `env_node:` section of a launch file: how env_node serves the
// simulator over DDS (mode, episodes, timeouts, resending). Parsed here, in
// the core, so that the launcher checks it before any node starts and
// env_node reads it the same way. No DDS; plain value.
#pragma once

#include <string>

namespace YAML {
class Node;
}

namespace airs::env {

struct EnvNodeConfig {
  std::string mode = "lockstep";  // lockstep | async
  int episodes = 2;               // per actor (the launcher writes its own value)
  double action_timeout_s = 30.0; // an agent's answer to a state within this, seconds
  // ... and to a state that waits for trained weights (lockstep learning):
  // the learner may be pre-training the encoder, which on a loaded host
  // takes minutes (8 s unloaded at N_A = 128).
  double training_timeout_s = 600.0;
  double start_timeout_s = 60.0;  // the agents (and learner) matched within this, seconds
  bool require_learner = true;    // wait for a learner reading the outcomes
  double spin_us = 0.0;           // polls for an action this long before sleeping on it, microseconds
  // A state unanswered this long is written again, then after twice as long,
  // up to once a second: the agents read states best-effort (docs/topics.md).
  double resend_ms = 20.0;
};

// Reads the env_node: mapping (null: the defaults) strictly; throws
// ConfigError naming env_node.<key>.
EnvNodeConfig parse_env_node_config(const YAML::Node& section);

}  // namespace airs::env
