// The lockstep version schedule (DESIGN §2.2) that the environment, the
// learned agents and the learner derive from the launch file, header-only so
// that env_node needs neither LibTorch nor the learner's libraries.
//
// The learner counts the transitions it has completed (transition t is
// complete once the state that follows it has arrived, or at once if it ends
// an episode). It publishes the short actor after each completed short
// transition from the `exploration_states`-th on, the VAE encoder once (after
// pre-training on the first `exploration_states` states) and the DQN after
// each completed long transition, each stamped with that count. In lockstep
// the environment asks for exactly the count it has produced, so every
// action is taken with the weights that include every update up to the
// previous transition. Before the first short weights the short agent
// explores with uniform random actions (the VAE's exploratory rollouts); the
// DQN acts epsilon-greedily from its first step, with initial weights that
// learner and agent build identically from the seed.
#pragma once

#include <cstdint>
#include <string>

#include <yaml-cpp/yaml.h>

namespace airs::learn {

// The three policy instances on airs/policy_weights.
inline constexpr const char* kShortActorPolicy = "short_actor";
inline constexpr const char* kShortEncoderPolicy = "short_encoder";
inline constexpr const char* kLongPolicy = "long";

inline constexpr int kDefaultExplorationStates = 2000;

// The version an agent must act with in lockstep, given how many short
// (long) transitions of the run are complete; 0 = any (no weights yet).
inline std::uint64_t required_short_version(std::uint64_t exploration_states, std::uint64_t short_transitions_done) {
  return short_transitions_done >= exploration_states ? short_transitions_done : 0;
}
inline std::uint64_t required_long_version(std::uint64_t long_transitions_done) { return long_transitions_done; }

// Whether the launch file's agents use learned policies
// (short_agent_node.policy / long_agent_node.policy == "learned").
inline bool policy_learned(const YAML::Node& root, const char* section) {
  const YAML::Node s = root[section];
  return s && s.IsMap() && s["policy"] && s["policy"].IsScalar() && s["policy"].as<std::string>() == "learned";
}
inline bool short_learned(const YAML::Node& root) { return policy_learned(root, "short_agent_node"); }
inline bool long_learned(const YAML::Node& root) { return policy_learned(root, "long_agent_node"); }

}  // namespace airs::learn
