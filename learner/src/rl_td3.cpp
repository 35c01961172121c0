// TD3 / DDPG on LibTorch (rl.hpp's Td3): the autograd update and, with
// UpdateImpl::kManual, the hand-written one of td3_manual.hpp.
#include "rl_internal.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "param_set.hpp"
#include "td3_manual.hpp"

namespace airs::learn {

using namespace detail;

// -------------------------------------------------------------- TD3 / DDPG

namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;

// Angle in [0, 2 pi): the wrap is the construction of a phase, not a clip.
double wrap_phase(double a) {
  double w = std::fmod(a, kTwoPi);
  if (w < 0.0) w += kTwoPi;
  if (w >= kTwoPi) w = 0.0;  // w + 2 pi rounded up to 2 pi: the angle is ~0
  return w;
}

double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

void set_requires_grad(const Mlp& m, bool on) {
  for (auto& p : m->parameters()) p.set_requires_grad(on);
}

void validate(const Td3Config& c) {
  require(c.obs_dim >= 1, "td3.obs_dim", ">= 1", c.obs_dim);
  require(c.num_ratios >= 0, "td3.num_ratios", ">= 0", c.num_ratios);
  require(c.num_phases >= 0, "td3.num_phases", ">= 0", c.num_phases);
  require(c.num_ratios + c.num_phases >= 1, "td3.num_ratios + td3.num_phases", ">= 1",
          c.num_ratios + c.num_phases);
  check_widths(c.actor_hidden, "td3.actor_hidden");
  check_widths(c.critic_hidden, "td3.critic_hidden");
  require(finite_nonneg(c.leaky_slope), "td3.leaky_slope", ">= 0", c.leaky_slope);
  require(finite_pos(c.actor_lr), "td3.actor_lr", "> 0", c.actor_lr);
  require(finite_pos(c.critic_lr), "td3.critic_lr", "> 0", c.critic_lr);
  require(c.batch_size >= 1, "td3.batch_size", ">= 1", c.batch_size);
  require(c.replay_capacity >= 1, "td3.replay_capacity", ">= 1", c.replay_capacity);
  require(std::isfinite(c.gamma) && c.gamma >= 0.0 && c.gamma <= 1.0, "td3.gamma", "[0, 1]", c.gamma);
  require(std::isfinite(c.tau) && c.tau > 0.0 && c.tau <= 1.0, "td3.tau", "(0, 1]", c.tau);
  require(c.policy_delay >= 1, "td3.policy_delay", ">= 1", c.policy_delay);
  require(finite_nonneg(c.target_noise), "td3.target_noise", ">= 0", c.target_noise);
  require(finite_nonneg(c.target_noise_clip), "td3.target_noise_clip", ">= 0", c.target_noise_clip);
  require(finite_nonneg(c.explore_noise_ratio), "td3.explore_noise_ratio", ">= 0", c.explore_noise_ratio);
  require(finite_nonneg(c.explore_noise_phase), "td3.explore_noise_phase", ">= 0", c.explore_noise_phase);
  require(finite_nonneg(c.phase_norm_penalty), "td3.phase_norm_penalty", ">= 0", c.phase_norm_penalty);
  require(finite_nonneg(c.phase_start_bias), "td3.phase_start_bias", ">= 0", c.phase_start_bias);
  require(finite_nonneg(c.phase_offset_penalty), "td3.phase_offset_penalty", ">= 0", c.phase_offset_penalty);
  require(c.update_impl != UpdateImpl::kManual || c.phase_offset_penalty == 0.0, "td3.phase_offset_penalty",
          "0 with update_impl manual (not written by hand)", c.phase_offset_penalty);
  require(finite_nonneg(c.max_grad_norm), "td3.max_grad_norm", ">= 0", c.max_grad_norm);
}

std::vector<std::int64_t> td3_shape(const Td3Config& c) {
  auto s = widths_shape({c.obs_dim, c.num_ratios, c.num_phases, c.twin_critics ? 2 : 1, static_cast<int>(c.activation)},
                        c.actor_hidden);
  return widths_shape(s, c.critic_hidden);
}

}  // namespace

struct Td3::Impl {
  Td3Config cfg;
  std::int64_t K, N;
  Mlp actor{nullptr}, actor_target{nullptr};
  Mlp critic1{nullptr}, critic2{nullptr}, critic1_target{nullptr}, critic2_target{nullptr};
  ParamSet online, targets;  // [actor | critic1 | critic2] and their targets, in one layout
  std::unique_ptr<AdamStep> actor_opt, critic_opt;
  std::unique_ptr<manual::Td3Passes> passes;  // kManual
  Tensor noise;                               // kManual: smoothing draws
  at::Generator gen;
  std::uint64_t updates = 0, actor_updates = 0;

  explicit Impl(const Td3Config& c) : cfg(c), K(c.num_ratios), N(c.num_phases), gen(private_generator(c.seed)) {
    validate(c);
    const int act_out = static_cast<int>(K + 2 * N);  // [logits | sin | cos]
    const int critic_in = static_cast<int>(c.obs_dim + K + 2 * N);
    {
      SeededInit init(c.seed);
      actor = make_mlp(c.obs_dim, act_out, c.actor_hidden, c.activation, c.leaky_slope);
      if (c.phase_start_bias != 0.0 && N > 0) {
        torch::NoGradGuard ng;
        actor->layers().back()->bias.narrow(0, K + N, N).fill_(c.phase_start_bias);
      }
      critic1 = make_mlp(critic_in, 1, c.critic_hidden, c.activation, c.leaky_slope);
      if (c.twin_critics) critic2 = make_mlp(critic_in, 1, c.critic_hidden, c.activation, c.leaky_slope);
      actor_target = frozen_copy(actor);
      critic1_target = frozen_copy(critic1);
      if (c.twin_critics) critic2_target = frozen_copy(critic2);
    }
    std::vector<Tensor> target_params = concat(actor_target->parameters(), critic1_target->parameters());
    if (c.twin_critics) target_params = concat(target_params, critic2_target->parameters());
    online = ParamSet(concat(actor->parameters(), critic_params()), c.update_impl, true);
    targets = ParamSet(target_params, c.update_impl, false);
    const std::size_t n_actor = actor->parameters().size();
    actor_opt = std::make_unique<AdamStep>(online, 0, n_actor, c.actor_lr);
    critic_opt = std::make_unique<AdamStep>(online, n_actor, online.size(), c.critic_lr);
    if (c.update_impl == UpdateImpl::kManual) passes = std::make_unique<manual::Td3Passes>(manual_shape());
  }

  std::vector<Tensor> critic_params() const {
    return cfg.twin_critics ? concat(critic1->parameters(), critic2->parameters()) : critic1->parameters();
  }

  // Critic features [2 ratios - 1, cos, sin] from pre-squash logits and
  // angles: every action feature is centred on 0 over uniform actions, so
  // fitting a state value does not tilt Q along the ratios.
  static Tensor centred(const Tensor& ratio) { return 2.0 * ratio - 1.0; }
  static Tensor features(const Tensor& logits, const Tensor& angle) {
    return torch::cat({centred(torch::sigmoid(logits)), torch::cos(angle), torch::sin(angle)}, 1);
  }

  ContinuousAction act(const std::vector<float>& obs, const NormalSource* normal) {
    check_rows(obs, 1, static_cast<std::size_t>(cfg.obs_dim), "td3.act obs");
    torch::NoGradGuard ng;
    const Tensor out = actor->forward(rows_tensor(obs, 1, static_cast<std::size_t>(cfg.obs_dim))).contiguous();
    const float* o = out.data_ptr<float>();
    for (std::int64_t i = 0; i < out.numel(); ++i)
      if (!std::isfinite(o[i])) throw std::runtime_error("td3.act: actor output is not finite");
    ContinuousAction a;
    a.ratios.resize(static_cast<std::size_t>(K));
    a.phases.resize(static_cast<std::size_t>(N));
    for (std::int64_t k = 0; k < K; ++k) {
      double logit = o[k];
      if (normal) logit += cfg.explore_noise_ratio * next_draw(*normal, "td3.act");
      a.ratios[static_cast<std::size_t>(k)] = sigmoid(logit);
    }
    for (std::int64_t n = 0; n < N; ++n) {
      double angle = std::atan2(static_cast<double>(o[K + n]), static_cast<double>(o[K + N + n]));
      if (normal) angle += cfg.explore_noise_phase * next_draw(*normal, "td3.act");
      a.phases[static_cast<std::size_t>(n)] = wrap_phase(angle);
    }
    return a;
  }

  void check(const ContinuousBatch& b) const {
    const std::size_t B = b.size, D = static_cast<std::size_t>(cfg.obs_dim), A = static_cast<std::size_t>(K + N);
    if (B == 0) throw std::invalid_argument("td3.update: empty batch");
    check_rows(b.obs, B, D, "td3.update obs");
    check_rows(b.action, B, A, "td3.update action");
    check_rows(b.reward, B, 1, "td3.update reward");
    check_rows(b.next_obs, B, D, "td3.update next_obs");
    check_rows(b.done, B, 1, "td3.update done");
  }

  struct Inputs {
    Tensor s, a, r, s2, done;
  };
  Inputs inputs(const ContinuousBatch& b) const {
    const std::size_t B = b.size, D = static_cast<std::size_t>(cfg.obs_dim), A = static_cast<std::size_t>(K + N);
    return {rows_tensor(b.obs, B, D), rows_tensor(b.action, B, A), rows_tensor(b.reward, B, 1),
            rows_tensor(b.next_obs, B, D), rows_tensor(b.done, B, 1)};
  }

  // Autograd: the critic loss and its gradients (eq. 31).
  struct CriticTerms {
    Tensor loss, q1, y;
  };
  CriticTerms critic_backward(const Inputs& in) {
    const auto B = in.s.size(0);
    // Clipped double-Q target with target-policy smoothing (eq. 31).
    Tensor y;
    {
      torch::NoGradGuard ng;
      const Tensor out2 = actor_target->forward(in.s2);
      Tensor logits2 = out2.narrow(1, 0, K);
      Tensor angle2 = torch::atan2(out2.narrow(1, K, N), out2.narrow(1, K + N, N));
      if (cfg.target_noise > 0.0) {
        const Tensor eps = (torch::randn({B, K + N}, gen, torch::kFloat32) * cfg.target_noise)
                               .clamp(-cfg.target_noise_clip, cfg.target_noise_clip);
        logits2 = logits2 + eps.narrow(1, 0, K);
        angle2 = angle2 + eps.narrow(1, K, N);
      }
      const Tensor x2 = torch::cat({in.s2, features(logits2, angle2)}, 1);
      Tensor q2 = critic1_target->forward(x2);
      if (cfg.twin_critics) q2 = torch::min(q2, critic2_target->forward(x2));
      y = in.r + cfg.gamma * (1.0 - in.done) * q2;
    }

    const Tensor phases = in.a.narrow(1, K, N);
    const Tensor x = torch::cat({in.s, centred(in.a.narrow(1, 0, K)), torch::cos(phases), torch::sin(phases)}, 1);
    const Tensor q1 = critic1->forward(x);
    Tensor critic_loss = torch::mse_loss(q1, y);
    if (cfg.twin_critics) critic_loss = critic_loss + torch::mse_loss(critic2->forward(x), y);
    critic_opt->zero_grad();
    critic_loss.backward();
    return {critic_loss, q1, y};
  }

  // Autograd: the actor loss and its gradients, the deterministic policy
  // gradient through Q1 (eq. 32); the critic's weights take no gradient.
  Tensor actor_backward(const Tensor& s) {
    set_requires_grad(critic1, false);
    const Tensor out = actor->forward(s);
    const Tensor sn = out.narrow(1, K, N), cs = out.narrow(1, K + N, N);
    const Tensor norm2 = sn * sn + cs * cs;
    const Tensor inv = torch::rsqrt(norm2 + 1e-8);
    const Tensor f = torch::cat({centred(torch::sigmoid(out.narrow(1, 0, K))), cs * inv, sn * inv}, 1);
    Tensor actor_loss = -critic1->forward(torch::cat({s, f}, 1)).mean();
    if (cfg.phase_norm_penalty > 0.0 && N > 0)
      actor_loss = actor_loss + cfg.phase_norm_penalty * (norm2 - 1.0).pow(2).mean();
    if (cfg.phase_offset_penalty > 0.0 && N > 0)
      actor_loss = actor_loss + cfg.phase_offset_penalty * (1.0 - cs * inv).sum(1).mean();
    actor_opt->zero_grad();
    actor_loss.backward();
    set_requires_grad(critic1, true);
    return actor_loss;
  }

  Metrics update(const ContinuousBatch& b) {
    check(b);
    if (passes) return update_manual(b);
    const Inputs in = inputs(b);
    const CriticTerms c = critic_backward(in);
    critic_opt->clip(cfg.max_grad_norm);
    critic_opt->step();
    ++updates;

    Metrics m;
    m.push_back({"critic_loss", c.loss.item<double>() / (cfg.twin_critics ? 2.0 : 1.0)});
    m.push_back({"q_mean", c.q1.mean().item<double>()});
    m.push_back({"target_mean", c.y.mean().item<double>()});

    if (updates % static_cast<std::uint64_t>(cfg.policy_delay) == 0) {
      const Tensor actor_loss = actor_backward(in.s);
      actor_opt->clip(cfg.max_grad_norm);
      actor_opt->step();
      soft_update(online, targets, cfg.tau);
      ++actor_updates;
      m.push_back({"actor_loss", actor_loss.item<double>()});
    }
    return m;
  }

  // ------------------------------------------------------------- kManual

  manual::Net manual_net(const Mlp& m, std::size_t first) const {
    return airs::learn::manual_net(m->layers(), online, first, cfg.activation, cfg.leaky_slope);
  }

  manual::Td3Shape manual_shape() const {
    manual::Td3Shape sh;
    sh.obs_dim = cfg.obs_dim;
    sh.num_ratios = static_cast<int>(K);
    sh.num_phases = static_cast<int>(N);
    sh.actor = manual_net(actor, 0);
    const std::size_t n_actor = actor->parameters().size(), n_critic = critic1->parameters().size();
    sh.critics.push_back(manual_net(critic1, n_actor));
    if (cfg.twin_critics) sh.critics.push_back(manual_net(critic2, n_actor + n_critic));
    sh.gamma = cfg.gamma;
    sh.target_noise = cfg.target_noise;
    sh.target_noise_clip = cfg.target_noise_clip;
    sh.phase_norm_penalty = cfg.phase_norm_penalty;
    return sh;
  }

  // The standard normal draws of critic_backward's torch::randn (which is
  // empty() then normal_()), from the same generator; null without noise.
  const float* smoothing_noise(std::size_t rows) {
    if (cfg.target_noise <= 0.0) return nullptr;
    return standard_normal(noise, static_cast<std::int64_t>(rows), K + N, gen);
  }

  float* param_ptr() { return online.data().data_ptr<float>(); }
  float* grad_ptr() { return online.grad().data_ptr<float>(); }

  Metrics update_manual(const ContinuousBatch& b) {
    const manual::CriticStats c =
        passes->critic(param_ptr(), targets.data().data_ptr<float>(), b, smoothing_noise(b.size), grad_ptr());
    critic_opt->loop_step(cfg.max_grad_norm);
    ++updates;
    Metrics m;
    m.push_back({"critic_loss", c.loss / (cfg.twin_critics ? 2.0 : 1.0)});
    m.push_back({"q_mean", c.q_mean});
    m.push_back({"target_mean", c.target_mean});
    if (updates % static_cast<std::uint64_t>(cfg.policy_delay) == 0) {
      const double actor_loss = passes->actor(param_ptr(), b.obs.data(), static_cast<int>(b.size), grad_ptr());
      actor_opt->loop_step(cfg.max_grad_norm);
      manual::polyak(param_ptr(), targets.data().data_ptr<float>(), static_cast<std::size_t>(online.data().numel()),
                     cfg.tau);
      ++actor_updates;
      m.push_back({"actor_loss", actor_loss});
    }
    return m;
  }

  std::vector<float> gradients(const ContinuousBatch& b) {
    check(b);
    {
      const GeneratorRestore keep(gen);
      if (passes) {
        passes->critic(param_ptr(), targets.data().data_ptr<float>(), b, smoothing_noise(b.size), grad_ptr());
        passes->actor(param_ptr(), b.obs.data(), static_cast<int>(b.size), grad_ptr());
      } else {
        const Inputs in = inputs(b);
        critic_backward(in);
        actor_backward(in.s);
      }
    }
    return gradient_values(online);
  }

  std::string save(bool full) const {
    OutputArchive a;
    write_shape(a, td3_shape(cfg));
    write_net(a, "actor", *actor);
    if (full) {
      write_net(a, "actor_target", *actor_target);
      write_net(a, "critic1", *critic1);
      write_net(a, "critic1_target", *critic1_target);
      if (cfg.twin_critics) {
        write_net(a, "critic2", *critic2);
        write_net(a, "critic2_target", *critic2_target);
      }
      actor_opt->save(a, "actor_opt");
      critic_opt->save(a, "critic_opt");
      write_gen(a, "gen", gen);
      write_int(a, "updates", static_cast<std::int64_t>(updates));
      write_int(a, "actor_updates", static_cast<std::int64_t>(actor_updates));
    }
    return seal(full ? "td3" : "td3-policy", archive_bytes(a));
  }

  void load(const std::string& blob, bool full) {
    const std::string kind = full ? "td3" : "td3-policy";
    with_archive(unseal(blob, kind), kind, [&](InputArchive& a) {
      check_shape(a, td3_shape(cfg), kind);
      read_net(a, "actor", *actor, kind);
      if (!full) return;
      read_net(a, "actor_target", *actor_target, kind);
      read_net(a, "critic1", *critic1, kind);
      read_net(a, "critic1_target", *critic1_target, kind);
      if (cfg.twin_critics) {
        read_net(a, "critic2", *critic2, kind);
        read_net(a, "critic2_target", *critic2_target, kind);
      }
      actor_opt->load(a, "actor_opt");
      critic_opt->load(a, "critic_opt");
      read_gen(a, "gen", gen);
      updates = static_cast<std::uint64_t>(read_int(a, "updates"));
      actor_updates = static_cast<std::uint64_t>(read_int(a, "actor_updates"));
    });
  }
};

Td3::Td3(const Td3Config& cfg) : impl_(std::make_unique<Impl>(cfg)) {}
Td3::~Td3() = default;
Td3::Td3(Td3&&) noexcept = default;
Td3& Td3::operator=(Td3&&) noexcept = default;
const Td3Config& Td3::config() const { return impl_->cfg; }
int Td3::action_dim() const { return static_cast<int>(impl_->K + impl_->N); }
ContinuousAction Td3::act(const std::vector<float>& obs) const { return impl_->act(obs, nullptr); }
ContinuousAction Td3::act(const std::vector<float>& obs, bool explore, const NormalSource& normal) const {
  return impl_->act(obs, explore ? &normal : nullptr);
}
Metrics Td3::update(const ContinuousBatch& batch) { return impl_->update(batch); }
std::uint64_t Td3::updates() const { return impl_->updates; }
std::vector<float> Td3::gradients(const ContinuousBatch& batch) { return impl_->gradients(batch); }
std::vector<float> Td3::weights() const {
  const Impl& i = *impl_;
  return flatten({&i.actor, &i.critic1, &i.critic2, &i.actor_target, &i.critic1_target, &i.critic2_target});
}
std::string Td3::save() const { return impl_->save(true); }
std::string Td3::save_policy() const { return impl_->save(false); }
std::string Td3::export_actor() const {
  return serialise(to_dense(impl_->actor, NetKind::kActor, static_cast<std::uint32_t>(impl_->K), static_cast<std::uint32_t>(impl_->N)));
}
// Loads into a fresh copy and swaps, so a failed load leaves *this unchanged.
void Td3::load(const std::string& blob) {
  auto fresh = std::make_unique<Impl>(impl_->cfg);
  fresh->load(blob, true);
  impl_ = std::move(fresh);
}
// Parses into a fresh actor, then copies it in: the critics, targets,
// optimisers and counters are kept.
void Td3::load_policy(const std::string& blob) {
  Impl fresh(impl_->cfg);
  fresh.load(blob, false);
  copy_weights(fresh.actor, impl_->actor);
}

}  // namespace airs::learn
