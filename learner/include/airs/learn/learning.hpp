// What the learner and the two learned agents share: the `learning:` section
// of the launch file (algorithms, network sizes, rates, schedules) and the
// features the networks see. The policy names and the lockstep version
// schedule, which the environment and the validator share too, are in
// common's airs/protocol/schedule.hpp.
//
// No LibTorch, no DDS. Plain functions and structs; thread-compatible.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "airs/env/scenario.hpp"
#include "airs/learn/rl.hpp"
#include "airs/protocol/schedule.hpp"

namespace YAML {
class Node;
}

namespace airs::learn {

struct LearningConfig {
  // Short timescale: td3 (DDADSO) or ddpg (DDPG-based DDADSO).
  std::string short_algorithm = "td3";
  // true: the actor picks ratios and AIRS phases; false: ratios only, and
  // the phases come from short_agent_node.phases (Fixed / Random AIRS).
  bool learn_phases = true;
  // What the actor's phase outputs are (with learn_phases): none, the AIRS
  // phases themselves (the paper's DDADSO); coherent, offsets from the
  // phases that align the cascaded channel of the UE with the strongest
  // UE-AIRS channel (coherent_reference_phases, computed from the state by
  // the agent and the learner alike). TD3 then corrects a model-based start
  // instead of finding N_A phases from nothing; the replay stores offsets.
  enum class PhaseReference { kNone, kCoherent } phase_reference = PhaseReference::kNone;
  // States explored with uniform random actions before the VAE is
  // pre-trained on them and TD3 starts (paper: about 80 000).
  int exploration_states = kDefaultExplorationStates;
  int updates_per_transition = 1;       // TD3 updates per completed short transition
  int long_updates_per_transition = 1;  // DQN updates per completed long transition
  int long_warmup_transitions = 32;     // DQN updates start with this many long transitions stored
  // The lockstep policy lag L (schedule.hpp): the state of step t is answered
  // with exactly the weights of every transition up to t - 1 - L, on both
  // timescales, so that the learner's update of one step overlaps the
  // environment's and the agents' work on the next. 0: every transition
  // before the state (the two never overlap). In [0, kMaxPolicyLag].
  int policy_lag = 0;
  // learning.publish_every N (schedule.hpp): the short actor and the DQN are
  // published after every N-th completed transition of their timescale and
  // after the last of each episode, and a lockstep state asks for the newest
  // of those versions at or before t - L. Between two publications an agent
  // acts without waiting for the learner. 1: after every transition. In
  // [1, kMaxPublishEvery].
  int publish_every = 1;
  // Training adds exploration noise (TD3) and epsilon-greedy moves (DQN);
  // false evaluates the deterministic / greedy policies.
  bool explore = true;
  // Standardise the rewards the critics learn from: (r - mean) / spread,
  // the short rewards' fitted on the exploration phase's, the long rewards'
  // on the first long_warmup_transitions' (the replays keep raw rewards).
  // The reward is a sum over the K UEs, and its penalty part (eq. 18) does
  // not depend on the ratios and grows with K (about -10 per interval at
  // K = 15). Left in, the critics spend their updates fitting that offset,
  // the fit tilts Q along the ratio inputs, and the actor follows the tilt
  // to ratios of 0 (negative mean: every deadline missed) or 1. A shift and
  // a positive scale change no optimal policy.
  bool normalize_rewards = true;
  // Scales of the scalar features next to the latent state: rates are
  // divided by rate_scale_bps; workloads map [min, max] to [-1, 1].
  double rate_scale_bps = 2.0e7;
  // learning.update_impl: flat (default) | reference | manual, the update
  // implementation of every network (UpdateImpl, rl.hpp: flat and reference
  // give bitwise-identical results, manual hand-written TD3 / DDPG passes
  // the same within float rounding), copied into vae, td3 and dqn below.
  VaeConfig vae;
  Td3Config td3;
  DqnConfig dqn;
};

// Reads `section` (the launch file's learning: mapping; null gives the
// defaults) strictly and fills the sizes that follow from the scenario
// (VAE input, TD3 observation and action widths, DQN observation and grid).
// Seeds derive from the scenario seed. Throws env::ConfigError naming the key.
LearningConfig parse_learning_config(const YAML::Node& section, const env::Scenario& sc);

// VAE input: s = [L (K), H_AS (2 N_A M), H_UA (2 N_A K), R_prev (K)] (paper
// eq. 21), the complex matrices as the interleaved floats of the topics,
// followed by the AIRS position (3, metres), which the AP knows.
std::size_t short_state_dim(const env::Scenario& sc);
template <typename SeqD, typename SeqF>
void short_state(const SeqD& workload, const SeqF& h_as, const SeqF& h_ua, const SeqD& prev_rate,
                 const std::array<double, 3>& airs_position, std::vector<float>& out) {
  out.clear();
  out.insert(out.end(), workload.begin(), workload.end());
  out.insert(out.end(), h_as.begin(), h_as.end());
  out.insert(out.end(), h_ua.begin(), h_ua.end());
  out.insert(out.end(), prev_rate.begin(), prev_rate.end());
  out.insert(out.end(), airs_position.begin(), airs_position.end());
}

// The actor's and critics' observation: the VAE latent mean followed by the
// normalised workloads, previous rates and AIRS position (2K + 3 scalars
// that the 4-dimensional latent of a ~4000-dimensional state cannot be
// relied on to keep).
std::size_t short_obs_dim(const LearningConfig& cfg, const env::Scenario& sc);
void short_obs(const LearningConfig& cfg, const env::Scenario& sc, const std::vector<float>& latent,
               const std::vector<float>& state, std::vector<float>& out);

// The coherent phases of a short state (short_state's layout):
// theta_n = arg H_AS(n, 0) - arg H_UA(n, k*), k* the UE with the largest
// ||H_UA(:, k)|| (the first on ties), each wrapped to [0, 2 pi).
void coherent_reference_phases(const env::Scenario& sc, const std::vector<float>& state, std::vector<double>& out);

// The executed AIRS phases of a transition as the actor's phase outputs:
// `phases` (N_A, rad) less the reference of `state` under
// cfg.phase_reference, wrapped; unchanged with none. And the inverse: the
// AIRS phases of actor outputs `phases`.
void phases_to_actor(const LearningConfig& cfg, const env::Scenario& sc, const std::vector<float>& state, float* phases,
                     std::size_t n);
void actor_to_phases(const LearningConfig& cfg, const env::Scenario& sc, const std::vector<float>& state, double* phases,
                     std::size_t n);

// The DQN's observation s_long = [AIRS position, G of the last interval]
// (paper): the position mapped to [-1, 1]^3 over the grid box, G divided by
// its RMS, and the RMS in dB (offset by +100, over 20).
std::size_t long_obs_dim(const env::Scenario& sc);
void long_obs(const env::Scenario& sc, const std::array<double, 3>& position, const float* g, std::size_t g_len,
              std::vector<float>& out);

// Exploration streams of the agents, apart from the random policies' ones.
inline constexpr std::uint64_t kShortExploreSalt = 0x5354'4558'504cULL;  // "STEXPL"
inline constexpr std::uint64_t kLongExploreSalt = 0x4c47'4558'504cULL;   // "LGEXPL"

}  // namespace airs::learn
