#include "airs/agent/learned_short_policy.hpp"

#include <cmath>
#include <stdexcept>

#include "airs/env/random.hpp"

namespace airs::agent {

namespace {

void append_complex(const Eigen::MatrixXcd& m, std::vector<float>& out) {
  const std::complex<double>* p = m.data();
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    out.push_back(static_cast<float>(p[i].real()));
    out.push_back(static_cast<float>(p[i].imag()));
  }
}

void uniform_phases(env::Rng& rng, int na, Eigen::VectorXd& out) {
  out.resize(na);
  for (int n = 0; n < na; ++n) out[n] = rng.uniform(0.0, 2.0 * M_PI);
}

}  // namespace

void short_state_of(const ShortObservation& obs, std::vector<float>& out) {
  out.clear();
  for (Eigen::Index k = 0; k < obs.workload_bits.size(); ++k) out.push_back(static_cast<float>(obs.workload_bits[k]));
  append_complex(obs.h_as, out);
  append_complex(obs.h_ua, out);
  for (Eigen::Index k = 0; k < obs.prev_rate_bps.size(); ++k) out.push_back(static_cast<float>(obs.prev_rate_bps[k]));
  for (int i = 0; i < 3; ++i) out.push_back(static_cast<float>(obs.airs_position[i]));
}

LearnedShortPolicy::LearnedShortPolicy(const learn::LearningConfig& cfg, const env::Scenario& sc, std::string phases,
                                       std::uint64_t seed)
    : cfg_(cfg), sc_(sc), phases_(std::move(phases)), seed_(seed ^ learn::kShortExploreSalt),
      actors_(static_cast<std::size_t>(learn::weights_history_depth(cfg.policy_lag))) {
  if (phases_ != "random" && phases_ != "zero" && phases_ != "coherent") {
    throw env::ConfigError("short_agent_node.phases: expected random, zero or coherent (got '" + phases_ + "')");
  }
}

std::string LearnedShortPolicy::name() const {
  return "learned (" + cfg_.short_algorithm + "-vae" + (cfg_.learn_phases ? "" : ", phases " + phases_) + ")";
}

void LearnedShortPolicy::load(const std::string& policy, std::uint64_t version, const std::string& blob) {
  if (policy == learn::kShortActorPolicy) {
    learn::DenseNet net = learn::parse_dense_net(blob);
    if (net.kind != learn::NetKind::kActor || net.in_dim() != cfg_.td3.obs_dim ||
        static_cast<int>(net.k) != cfg_.td3.num_ratios || static_cast<int>(net.n) != cfg_.td3.num_phases) {
      throw learn::ModelFormatError("short actor weights of other sizes");
    }
    actors_.put(version, std::move(net));
  } else if (policy == learn::kShortEncoderPolicy) {
    learn::DenseNet net = learn::parse_dense_net(blob);
    if (net.kind != learn::NetKind::kEncoder || net.in_dim() != cfg_.vae.input_dim ||
        static_cast<int>(net.n) != cfg_.vae.latent_dim) {
      throw learn::ModelFormatError("short encoder weights of other sizes");
    }
    encoder_ = std::move(net);
    encoder_version_ = version;
  } else {
    throw std::invalid_argument("not a short policy: " + policy);
  }
}

learn::VersionChoice LearnedShortPolicy::choose(learn::VersionRule rule, std::uint64_t required) const {
  if (encoder_version_ == 0) return learn::choose_version(rule, required, false, 0, false, /*zero_explores=*/true);
  return actors_.choose(rule, required, /*zero_explores=*/true);
}

void LearnedShortPolicy::act(const ShortObservation& obs, ShortDecision& out) {
  act_with(choose(learn::VersionRule::kAtLeast, 0), obs, out);
}

void LearnedShortPolicy::act_with(const learn::VersionChoice& c, const ShortObservation& obs, ShortDecision& out) {
  const int k = sc_.num_ues(), na = sc_.airs_elements();
  env::Rng rng = env::make_stream(seed_, env::Stream::kAction, obs.step);
  const learn::DenseNet* actor = c.kind == learn::VersionChoice::kUse ? actors_.find(c.version) : nullptr;
  if (c.kind == learn::VersionChoice::kUse && (actor == nullptr || encoder_version_ == 0)) {
    throw std::logic_error("short policy: no actor of version " + std::to_string(c.version));
  }
  if (actor == nullptr) {
    out.offload_ratio.resize(k);
    for (int i = 0; i < k; ++i) out.offload_ratio[i] = rng.uniform();
    uniform_phases(rng, na, out.airs_phase);
    out.policy_version = 0;
    return;
  }
  short_state_of(obs, state_);
  latent_ = learn::encoder_mean(encoder_, state_);
  learn::short_obs(cfg_, sc_, latent_, state_, obs_);
  const learn::NormalSource normal = [&rng] { return rng.normal(); };
  const learn::ContinuousAction a = learn::actor_act(*actor, obs_, cfg_.td3.explore_noise_ratio, cfg_.td3.explore_noise_phase,
                                                     cfg_.explore ? &normal : nullptr);
  out.offload_ratio = Eigen::Map<const Eigen::VectorXd>(a.ratios.data(), k);
  if (cfg_.learn_phases) {
    out.airs_phase = Eigen::Map<const Eigen::VectorXd>(a.phases.data(), na);
    learn::actor_to_phases(cfg_, sc_, state_, out.airs_phase.data(), static_cast<std::size_t>(na));
  } else if (phases_ == "random") {
    uniform_phases(rng, na, out.airs_phase);
  } else if (phases_ == "zero") {
    out.airs_phase = Eigen::VectorXd::Zero(na);
  } else {
    out.airs_phase = coherent_phases(obs.h_as, obs.h_ua);
  }
  out.policy_version = c.version;
}

}  // namespace airs::agent
