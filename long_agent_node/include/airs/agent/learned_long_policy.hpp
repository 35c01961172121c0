// The learned AIRS placement controller (DDADSO's long timescale, paper
// §IV-A): a DQN over the grid positions (one output per position, or the
// branching head of learning.dqn.action_space), acting epsilon-greedily on
// s_long = [position, G of the last interval] while learning.explore is on
// and greedily otherwise, with the Q-network the learner publishes (version
// 0: its initial weights) evaluated on Eigen (inference.hpp). The epsilon
// draws come from a stream keyed by the long step. No DDS. Not thread-safe.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "airs/agent/long_policy.hpp"
#include "airs/learn/learning.hpp"
#include "airs/learn/inference.hpp"

namespace airs::agent {

class LearnedLongPolicy : public LongPolicy {
 public:
  LearnedLongPolicy(const learn::LearningConfig& cfg, const env::Scenario& sc, std::uint64_t seed);
  int act(const LongObservation& obs) override;
  std::string name() const override;
  std::uint64_t version() const override { return version_; }
  // Throws learn::ModelFormatError for a bad blob or one of other sizes; the
  // policy is unchanged then.
  void load(std::uint64_t version, const std::string& blob);
  bool has_weights() const { return loaded_; }

 private:
  learn::LearningConfig cfg_;
  const env::Scenario& sc_;
  std::uint64_t seed_;
  learn::DenseNet q_;
  bool loaded_ = false;
  std::uint64_t version_ = 0;
  std::vector<float> g_, obs_;
};

}  // namespace airs::agent
