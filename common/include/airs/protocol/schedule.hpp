// The protocol of airs/policy_weights: the names of the policies published
// on it and the lockstep version schedule (DESIGN §2.2) that the environment,
// the learned agents and the learner derive from the launch file. It is the
// one statement of both that every side includes (env_node, the agents, the
// learner, the validator in common/src/validate.cpp): header-only, and
// needing only yaml-cpp, so that env_node needs neither LibTorch nor the
// learner's libraries and the learner none of the simulator's. Its names stay
// in airs::learn, the namespace by which every side already calls them
// (learn::required_short_version in env_node, learn::kShortActorPolicy in the
// agents and the learner).
//
// The learner counts the transitions it has completed (transition t is
// complete once the state that follows it has arrived, or at once if it ends
// an episode). It publishes the short actor after each completed short
// transition from the `exploration_states`-th on, the VAE encoder once (after
// pre-training on the first `exploration_states` states) and the DQN after
// each completed long transition, each stamped with that count. In lockstep
// the environment names in each state the exact version its action must use:
// with the policy lag L (learning.policy_lag) the state of step t asks for
// the weights of every transition up to t - 1 - L, version t - L. L = 0 asks
// for everything before the state (the learner's update of step t - 1 then
// lies on the path of step t); L = 1 lets that update run while the
// environment and the agents work on step t. Short states before the first
// short weights of that schedule (version t - L below exploration_states)
// ask for 0: the agent explores with uniform random actions (the VAE's
// exploratory rollouts), even when it holds weights already, so that L more
// states are explored than with L = 0. Long states before step L ask for the
// DQN's initial weights, version 0, which learner and agent build
// identically from the seed; it acts epsilon-greedily from its first step.
//
// With learning.publish_every N > 1 the learner publishes the short actor
// and the DQN only after every N-th completed transition of their timescale
// and after the last one of each episode (the short actor also once after
// pre-training, at exploration_states); a state then asks for the newest
// version of that schedule at or before t - L. The episode's publication keeps
// a checkpoint, taken between two episodes, at weights that were published
// (a restarted learner publishes its networks as they are). N = 1 is the
// schedule above.
//
// An agent may hold newer weights than a state names (the learner runs up to
// L versions ahead of the environment), so it keeps the last L + 1 versions
// (VersionCache) and the weights topic keeps as many per policy
// (weights_history_depth).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace airs::learn {

// The three policy instances on airs/policy_weights (PolicyWeights.policy);
// the validator drops a sample naming any other (kPolicies).
inline constexpr const char* kShortActorPolicy = "short_actor";
inline constexpr const char* kShortEncoderPolicy = "short_encoder";
inline constexpr const char* kLongPolicy = "long";
inline constexpr const char* kPolicies[] = {kShortActorPolicy, kShortEncoderPolicy, kLongPolicy};

inline constexpr int kDefaultExplorationStates = 2000;
// learning.policy_lag's upper bound: the weights topic keeps L + 1 versions
// of every policy (a DQN's is about 0.5 MB at the paper's sizes).
inline constexpr int kMaxPolicyLag = 16;

// learning.publish_every's upper bound.
inline constexpr int kMaxPublishEvery = 1000;

// Whether the learner publishes a policy after the `count`-th transition of
// its timescale with learning.publish_every `every`: after every `every`-th
// and after the last of each episode of `per_episode` transitions (0: no
// episode rule). Every count when `every` <= 1.
inline bool publishes_after(std::uint64_t count, std::uint64_t every, std::uint64_t per_episode) {
  return every <= 1 || count % every == 0 || (per_episode > 0 && count % per_episode == 0);
}

// The newest count at or before `count` after which publishes_after holds (0
// when none does).
inline std::uint64_t newest_published(std::uint64_t count, std::uint64_t every, std::uint64_t per_episode) {
  if (every <= 1) return count;
  const std::uint64_t by_every = count / every * every;
  const std::uint64_t by_episode = per_episode > 0 ? count / per_episode * per_episode : 0;
  return by_every > by_episode ? by_every : by_episode;
}

// The version a state's action must use in lockstep, given how many short
// (long) transitions of the run came before the state (its step index t),
// the policy lag L and learning.publish_every N with `per_episode`
// transitions per episode: the newest version published at or before t - L;
// for a short state 0 (explore, no weights) while t - L is below
// exploration_states (whose publication always counts), for a long state 0
// (the initial weights) while t < L.
inline std::uint64_t required_short_version(std::uint64_t exploration_states, std::uint64_t short_transitions_done,
                                            std::uint64_t policy_lag = 0, std::uint64_t publish_every = 1,
                                            std::uint64_t per_episode = 0) {
  if (short_transitions_done < policy_lag) return 0;
  const std::uint64_t v = short_transitions_done - policy_lag;
  if (v < exploration_states) return 0;
  const std::uint64_t p = newest_published(v, publish_every, per_episode);
  return p > exploration_states ? p : exploration_states;
}
inline std::uint64_t required_long_version(std::uint64_t long_transitions_done, std::uint64_t policy_lag = 0,
                                           std::uint64_t publish_every = 1, std::uint64_t per_episode = 0) {
  const std::uint64_t v = long_transitions_done >= policy_lag ? long_transitions_done - policy_lag : 0;
  return newest_published(v, publish_every, per_episode);
}

// Versions of each policy that the weights topic keeps (its KEEP_LAST depth
// at the learner's writer and the agents' readers, and the versions a
// restarted learner publishes again): the newest one and the L before it.
inline int weights_history_depth(int policy_lag) { return policy_lag + 1; }

// How an agent picks the weights for a state's min_policy_version.
//  kAtLeast (outside lockstep, where every state asks for 0): the newest
//  weights it holds, waiting while they are older than asked for.
//  kExact (lockstep): exactly that version; for the short agent 0 means
//  "explore" (uniform random actions), for the long agent the initial weights.
enum class VersionRule { kAtLeast, kExact };

// What to do with a state: act with `version` (kUse), explore without weights
// (kExplore), wait for weights still to come (kWait), or give up: the
// version asked for is older than every one held and no longer held (kGone;
// a cache smaller than the lag, a bug: never silently other weights).
struct VersionChoice {
  enum Kind { kUse, kExplore, kWait, kGone } kind = kWait;
  std::uint64_t version = 0;
};

// `newest`: the newest version held (meaningless when !any); `held`: whether
// `required` is held; `zero_explores`: 0 asks for exploration (the short
// agent) rather than for version 0 (the long agent's initial weights).
inline VersionChoice choose_version(VersionRule rule, std::uint64_t required, bool any, std::uint64_t newest, bool held,
                                    bool zero_explores) {
  if (rule == VersionRule::kAtLeast) {
    if (any && newest >= required) return {VersionChoice::kUse, newest};
    if (required == 0 && zero_explores) return {VersionChoice::kExplore, 0};
    return {VersionChoice::kWait, required};
  }
  if (required == 0 && zero_explores) return {VersionChoice::kExplore, 0};
  if (held) return {VersionChoice::kUse, required};
  if (!any || newest < required) return {VersionChoice::kWait, required};
  return {VersionChoice::kGone, required};
}

// The last `capacity` versions of a policy, by version (an agent's cache).
// Putting a version again replaces it; the oldest go first.
template <typename T>
class VersionCache {
 public:
  explicit VersionCache(std::size_t capacity) : capacity_(capacity < 1 ? 1 : capacity) {}
  void put(std::uint64_t version, T value) {
    for (auto& e : entries_) {
      if (e.first == version) {
        e.second = std::move(value);
        return;
      }
    }
    auto at = entries_.begin();
    while (at != entries_.end() && at->first < version) ++at;
    entries_.insert(at, {version, std::move(value)});
    while (entries_.size() > capacity_) entries_.erase(entries_.begin());
  }
  const T* find(std::uint64_t version) const {
    for (const auto& e : entries_) {
      if (e.first == version) return &e.second;
    }
    return nullptr;
  }
  bool empty() const { return entries_.empty(); }
  std::uint64_t newest() const { return entries_.empty() ? 0 : entries_.back().first; }
  std::size_t size() const { return entries_.size(); }
  std::size_t capacity() const { return capacity_; }
  // The choice for a state asking for `required` (choose_version).
  VersionChoice choose(VersionRule rule, std::uint64_t required, bool zero_explores) const {
    return choose_version(rule, required, !empty(), newest(), find(required) != nullptr, zero_explores);
  }

 private:
  std::size_t capacity_;
  std::vector<std::pair<std::uint64_t, T>> entries_;  // ascending versions
};

// Whether the launch file's agents use learned policies
// (short_agent_node.policy / long_agent_node.policy == "learned").
inline bool policy_learned(const YAML::Node& root, const char* section) {
  const YAML::Node s = root[section];
  return s && s.IsMap() && s["policy"] && s["policy"].IsScalar() && s["policy"].as<std::string>() == "learned";
}
inline bool short_learned(const YAML::Node& root) { return policy_learned(root, "short_agent_node"); }
inline bool long_learned(const YAML::Node& root) { return policy_learned(root, "long_agent_node"); }

}  // namespace airs::learn
