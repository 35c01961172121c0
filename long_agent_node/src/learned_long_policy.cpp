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

void LearnedLongPolicy::load(std::uint64_t version, const std::string& blob) {
  learn::DenseNet net = learn::parse_dense_net(blob);
  if (net.kind != learn::NetKind::kQ || net.in_dim() != cfg_.dqn.obs_dim || net.out_dim() != cfg_.dqn.num_actions) {
    throw learn::ModelFormatError("long policy weights of other sizes");
  }
  q_ = std::move(net);
  loaded_ = true;
  version_ = version;
}

}  // namespace airs::agent
