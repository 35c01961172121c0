// The learned fast agent (DDADSO's short timescale, paper §IV-B): the VAE
// encoder turns the state into a latent mean, the TD3 (or DDPG) actor maps
// it, with the normalised workloads and previous rates, to offloading ratios
// and AIRS phases. Weights come from the learner (airs/policy_weights); until
// the first ones arrive the agent explores with uniform random actions, the
// rollouts the VAE is pre-trained on. Exploration noise is added only when
// learning.explore is on, drawn from a stream keyed by the step so that a
// lockstep run is reproducible in any process. The agent keeps the last
// learning.policy_lag + 1 actor versions (schedule.hpp: in lockstep a state
// names the exact version its action uses, and the learner may be ahead).
// Inference runs on Eigen (inference.hpp), without LibTorch. No DDS. Not
// thread-safe.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "airs/agent/short_policy.hpp"
#include "airs/learn/learning.hpp"
#include "airs/learn/inference.hpp"
#include "airs/protocol/schedule.hpp"

namespace airs::agent {

class LearnedShortPolicy : public ShortPolicy {
 public:
  // `phases` applies when the actor picks ratios only (learning.learn_phases
  // false): random (uniform per step), zero or coherent. `seed` keys the
  // exploration streams.
  LearnedShortPolicy(const learn::LearningConfig& cfg, const env::Scenario& sc, std::string phases, std::uint64_t seed);

  // Acts with the newest weights held (exploring before any).
  void act(const ShortObservation& obs, ShortDecision& out) override;
  // Acts as `c` says: with the actor of c.version (kUse, a version held) or
  // exploring (kExplore); choose() gives `c`.
  void act_with(const learn::VersionChoice& c, const ShortObservation& obs, ShortDecision& out);
  // What a state asking for `required` gets under `rule` (0 explores).
  learn::VersionChoice choose(learn::VersionRule rule, std::uint64_t required) const;
  std::string name() const override;

  // Loads one policy instance (learn::kShortActorPolicy or
  // kShortEncoderPolicy, airs-policy/2). Throws learn::ModelFormatError for a
  // bad blob or one of other sizes and std::invalid_argument for another
  // policy name; the policy is unchanged then.
  void load(const std::string& policy, std::uint64_t version, const std::string& blob);
  // The newest actor's version, 0 before any weights (exploring).
  std::uint64_t version() const { return ready() ? actors_.newest() : 0; }
  bool ready() const { return !actors_.empty() && encoder_version_ > 0; }

 private:
  learn::LearningConfig cfg_;
  const env::Scenario& sc_;
  std::string phases_;
  std::uint64_t seed_;
  learn::DenseNet encoder_;
  learn::VersionCache<learn::DenseNet> actors_;
  std::uint64_t encoder_version_ = 0;
  std::vector<float> state_, latent_, obs_;
};

// The fast agent's raw state s from an observation, in the float layout of
// the topics (learn::short_state).
void short_state_of(const ShortObservation& obs, std::vector<float>& out);

}  // namespace airs::agent
