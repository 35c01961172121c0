#include "airs/agent/learned_long_policy.hpp"

#include <stdexcept>

#include "airs/env/random.hpp"

namespace airs::agent {

LearnedLongPolicy::LearnedLongPolicy(const learn::LearningConfig& cfg, const env::Scenario& sc, std::uint64_t seed)
    : cfg_(cfg), sc_(sc), seed_(seed ^ learn::kLongExploreSalt) {}

int LearnedLongPolicy::act(const LongObservation& obs) {
  g_.clear();
  for (Eigen::Index i = 0; i < obs.g_last.size(); ++i) {
    g_.push_back(static_cast<float>(obs.g_last.data()[i].real()));
    g_.push_back(static_cast<float>(obs.g_last.data()[i].imag()));
  }
  learn::long_obs(sc_, {obs.airs_position.x(), obs.airs_position.y(), obs.airs_position.z()}, g_.data(), g_.size(), obs_);
  if (!loaded_) throw std::logic_error("long policy: no weights loaded");
  env::Rng rng = env::make_stream(seed_, env::Stream::kAction, obs.long_step);
  return learn::q_act(q_, obs_, cfg_.explore ? &cfg_.dqn.epsilon : nullptr, obs.long_step, [&rng] { return rng.uniform(); });
}

std::string LearnedLongPolicy::name() const {
  const char* net = cfg_.dqn.action_space == learn::DqnActionSpace::kBranching ? "dqn branching" : "dqn";
  return std::string("learned (") + net + (cfg_.explore ? ", epsilon-greedy)" : ", greedy)");
}

void LearnedLongPolicy::load(std::uint64_t version, const std::string& blob) {
  learn::DenseNet net = learn::parse_dense_net(blob);
  const bool branching = cfg_.dqn.action_space == learn::DqnActionSpace::kBranching;
  const learn::NetKind kind = branching ? learn::NetKind::kBranchingQ : learn::NetKind::kQ;
  if (net.kind != kind || net.in_dim() != cfg_.dqn.obs_dim || net.out_dim() != cfg_.dqn.outputs() ||
      (branching && (static_cast<int>(net.k) != cfg_.dqn.axes[0] || static_cast<int>(net.n) != cfg_.dqn.axes[1]))) {
    throw learn::ModelFormatError("long policy weights of other sizes or another learning.dqn.action_space");
  }
  q_ = std::move(net);
  loaded_ = true;
  version_ = version;
}

}  // namespace airs::agent
