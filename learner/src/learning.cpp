#include "airs/learn/learning.hpp"

#include <cmath>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "airs/config/limits.hpp"
#include "airs/config/yaml_reader.hpp"

namespace airs::learn {

namespace {

// Angle in [0, 2 pi).
double wrap_angle(double a) {
  constexpr double kTwoPi = 6.283185307179586476925286766559;
  double w = std::fmod(a, kTwoPi);
  if (w < 0.0) w += kTwoPi;
  if (w >= kTwoPi) w = 0.0;
  return w;
}

void read_widths(config::YamlReader& r, const std::string& key, std::vector<int>& out) {
  if (!r.has(key)) return;
  std::vector<double> v;
  r.read(key, v);
  if (v.empty()) r.fail(key, "expected at least one layer width");
  out.clear();
  for (double w : v) {
    if (!(w >= 1.0) || w != std::floor(w) || w > 65536.0) r.fail(key, "layer widths must be integers in [1, 65536]");
    out.push_back(static_cast<int>(w));
  }
}

void positive(config::YamlReader& r, const std::string& key, double v) {
  if (!(v > 0.0) || !std::isfinite(v)) r.fail(key, "must be > 0 (got " + std::to_string(v) + ")");
}
void at_least(config::YamlReader& r, const std::string& key, int v, int lo) {
  if (v < lo) r.fail(key, "must be >= " + std::to_string(lo) + " (got " + std::to_string(v) + ")");
}
void at_most(config::YamlReader& r, const std::string& key, int v, int hi) {
  if (v > hi) r.fail(key, "must be <= " + std::to_string(hi) + " (got " + std::to_string(v) + ")");
}
void unit_interval(config::YamlReader& r, const std::string& key, double v) {
  if (!(v >= 0.0 && v <= 1.0)) r.fail(key, "must be in [0, 1] (got " + std::to_string(v) + ")");
}

void parse_vae(config::YamlReader r, VaeConfig& c) {
  read_widths(r, "hidden", c.hidden);
  r.read("latent_dim", c.latent_dim);
  r.read("leaky_slope", c.leaky_slope);
  r.read("lr", c.lr);
  r.read("batch_size", c.batch_size);
  r.read("epochs", c.epochs);
  r.read("beta", c.beta);
  r.finish();
  at_least(r, "latent_dim", c.latent_dim, 1);
  positive(r, "lr", c.lr);
  at_least(r, "batch_size", c.batch_size, 1);
  at_least(r, "epochs", c.epochs, 0);
  if (!(c.beta >= 0.0)) r.fail("beta", "must be >= 0");
}

void parse_td3(config::YamlReader r, Td3Config& c) {
  read_widths(r, "actor_hidden", c.actor_hidden);
  read_widths(r, "critic_hidden", c.critic_hidden);
  r.read("actor_lr", c.actor_lr);
  r.read("critic_lr", c.critic_lr);
  r.read("batch_size", c.batch_size);
  r.read("replay_capacity", c.replay_capacity);
  r.read("gamma", c.gamma);
  r.read("tau", c.tau);
  r.read("policy_delay", c.policy_delay);
  r.read("target_noise", c.target_noise);
  r.read("target_noise_clip", c.target_noise_clip);
  r.read("explore_noise_ratio", c.explore_noise_ratio);
  r.read("explore_noise_phase", c.explore_noise_phase);
  r.read("phase_norm_penalty", c.phase_norm_penalty);
  r.read("phase_start_bias", c.phase_start_bias);
  r.read("phase_offset_penalty", c.phase_offset_penalty);
  r.read("max_grad_norm", c.max_grad_norm);
  r.finish();
  positive(r, "actor_lr", c.actor_lr);
  positive(r, "critic_lr", c.critic_lr);
  at_least(r, "batch_size", c.batch_size, 1);
  at_least(r, "replay_capacity", c.replay_capacity, 1);
  at_most(r, "replay_capacity", c.replay_capacity, config::limits::kMaxReplayCapacity);
  unit_interval(r, "gamma", c.gamma);
  unit_interval(r, "tau", c.tau);
  at_least(r, "policy_delay", c.policy_delay, 1);
  if (!(std::isfinite(c.phase_start_bias) && c.phase_start_bias >= 0.0)) r.fail("phase_start_bias", "must be finite and >= 0");
  if (!(std::isfinite(c.phase_offset_penalty) && c.phase_offset_penalty >= 0.0)) {
    r.fail("phase_offset_penalty", "must be finite and >= 0");
  }
}

void parse_dqn(config::YamlReader r, DqnConfig& c) {
  read_widths(r, "hidden", c.hidden);
  r.read("lr", c.lr);
  r.read("gamma", c.gamma);
  r.read("batch_size", c.batch_size);
  r.read("replay_capacity", c.replay_capacity);
  r.read("double_dqn", c.double_dqn);
  r.read_choice("action_space", c.action_space, {{"grid", DqnActionSpace::kGrid}, {"branching", DqnActionSpace::kBranching}});
  r.read_choice("loss", c.loss, {{"huber", DqnLoss::kHuber}, {"mse", DqnLoss::kMse}});
  r.read("huber_delta", c.huber_delta);
  r.read("target_period", c.target_period);
  r.read("max_grad_norm", c.max_grad_norm);
  if (r.has("epsilon")) {
    config::YamlReader e = r.child("epsilon");
    e.read_choice("kind", c.epsilon.kind,
                  {{"linear", EpsilonSchedule::Kind::kLinear}, {"exponential", EpsilonSchedule::Kind::kExponential}});
    e.read("start", c.epsilon.start);
    e.read("end", c.epsilon.end);
    e.read("steps", c.epsilon.steps);
    e.finish();
    unit_interval(e, "start", c.epsilon.start);
    unit_interval(e, "end", c.epsilon.end);
    positive(e, "steps", c.epsilon.steps);
  }
  r.finish();
  positive(r, "lr", c.lr);
  unit_interval(r, "gamma", c.gamma);
  at_least(r, "batch_size", c.batch_size, 1);
  at_least(r, "replay_capacity", c.replay_capacity, 1);
  at_most(r, "replay_capacity", c.replay_capacity, config::limits::kMaxReplayCapacity);
  at_least(r, "target_period", c.target_period, 1);
}

// Appends an AIRS position mapped to [-1, 1]^3 over the grid's box.
void push_grid_position(const env::AirsGrid& b, double x, double y, double z, std::vector<float>& out) {
  auto unit = [](double v, double lo, double hi) { return hi > lo ? (2.0 * (v - lo) / (hi - lo) - 1.0) : 0.0; };
  out.push_back(static_cast<float>(unit(x, b.x_min_m, b.x_max_m)));
  out.push_back(static_cast<float>(unit(y, b.y_min_m, b.y_max_m)));
  out.push_back(static_cast<float>(unit(z, b.z_min_m, b.z_max_m)));
}

}  // namespace

LearningConfig parse_learning_config(const YAML::Node& section, const env::Scenario& sc) {
  LearningConfig c;
  config::YamlReader r(section, "learning");
  r.read_choice("short_algorithm", c.short_algorithm, {"td3", "ddpg"});
  r.read("learn_phases", c.learn_phases);
  r.read_choice("phase_reference", c.phase_reference,
                {{"none", LearningConfig::PhaseReference::kNone}, {"coherent", LearningConfig::PhaseReference::kCoherent}});
  r.read("exploration_states", c.exploration_states);
  r.read("updates_per_transition", c.updates_per_transition);
  r.read("long_updates_per_transition", c.long_updates_per_transition);
  r.read("long_warmup_transitions", c.long_warmup_transitions);
  r.read("policy_lag", c.policy_lag);
  r.read("publish_every", c.publish_every);
  r.read("explore", c.explore);
  r.read("normalize_rewards", c.normalize_rewards);
  r.read("rate_scale_bps", c.rate_scale_bps);
  UpdateImpl impl = UpdateImpl::kFlat;
  r.read_choice("update_impl", impl,
                {{"flat", UpdateImpl::kFlat}, {"reference", UpdateImpl::kReference}, {"manual", UpdateImpl::kManual}});
  if (r.has("vae")) parse_vae(r.child("vae"), c.vae);
  if (r.has("td3")) parse_td3(r.child("td3"), c.td3);
  if (r.has("dqn")) parse_dqn(r.child("dqn"), c.dqn);
  r.finish();
  at_least(r, "exploration_states", c.exploration_states, 1);
  at_least(r, "updates_per_transition", c.updates_per_transition, 0);
  at_least(r, "long_updates_per_transition", c.long_updates_per_transition, 0);
  at_least(r, "long_warmup_transitions", c.long_warmup_transitions, 1);
  at_least(r, "policy_lag", c.policy_lag, 0);
  at_most(r, "policy_lag", c.policy_lag, kMaxPolicyLag);
  at_least(r, "publish_every", c.publish_every, 1);
  at_most(r, "publish_every", c.publish_every, kMaxPublishEvery);
  positive(r, "rate_scale_bps", c.rate_scale_bps);
  if (c.exploration_states < c.td3.batch_size) {
    r.fail("exploration_states", "must be >= td3.batch_size (" + std::to_string(c.td3.batch_size) + ")");
  }
  // The VAE pre-trains on every exploration state, stored as floats.
  if (static_cast<double>(c.exploration_states) * static_cast<double>(short_state_dim(sc)) * 4.0 >
      config::limits::kMaxReplayBytes) {
    r.fail("exploration_states", "the stored exploration states would take more than 4 GiB (" +
                                     std::to_string(short_state_dim(sc)) + " floats each)");
  }
  if (c.short_algorithm == "ddpg") c.td3 = ddpg(c.td3);
  if (c.phase_reference == LearningConfig::PhaseReference::kCoherent && !c.learn_phases) {
    r.fail("phase_reference", "coherent needs learn_phases: true (the actor picks no phases)");
  }
  c.vae.update_impl = c.td3.update_impl = c.dqn.update_impl = impl;
  if (impl == UpdateImpl::kManual && c.td3.phase_offset_penalty > 0.0) {
    r.fail("update_impl", "manual has no hand-written td3.phase_offset_penalty; use flat with it");
  }

  // Sizes from the scenario; seeds from its seed (one per network).
  const std::uint64_t seed = sc.config().seed;
  c.vae.input_dim = static_cast<int>(short_state_dim(sc));
  c.vae.seed = seed * 4 + 1;
  c.td3.obs_dim = static_cast<int>(short_obs_dim(c, sc));
  c.td3.num_ratios = sc.num_ues();
  c.td3.num_phases = c.learn_phases ? sc.airs_elements() : 0;
  c.td3.seed = seed * 4 + 2;
  c.dqn.obs_dim = static_cast<int>(long_obs_dim(sc));
  const env::AirsGrid& grid = sc.config().grid;
  c.dqn.num_actions = grid.size();
  c.dqn.axes = {grid.nx(), grid.ny(), grid.nz()};
  c.dqn.seed = seed * 4 + 3;
  return c;
}

std::size_t short_state_dim(const env::Scenario& sc) {
  const auto k = static_cast<std::size_t>(sc.num_ues());
  const auto m = static_cast<std::size_t>(sc.ap_antennas());
  const auto na = static_cast<std::size_t>(sc.airs_elements());
  return k + 2 * na * m + 2 * na * k + k + 3;
}

std::size_t short_obs_dim(const LearningConfig& cfg, const env::Scenario& sc) {
  return static_cast<std::size_t>(cfg.vae.latent_dim) + 2 * static_cast<std::size_t>(sc.num_ues()) + 3;
}

void short_obs(const LearningConfig& cfg, const env::Scenario& sc, const std::vector<float>& latent,
               const std::vector<float>& state, std::vector<float>& out) {
  const auto k = static_cast<std::size_t>(sc.num_ues());
  const double lo = sc.config().workload_min_bits, hi = sc.config().workload_max_bits;
  const double mid = 0.5 * (lo + hi), half = hi > lo ? 0.5 * (hi - lo) : 1.0;
  out.assign(latent.begin(), latent.end());
  for (std::size_t i = 0; i < k; ++i) out.push_back(static_cast<float>((state[i] - mid) / half));
  const std::size_t rate0 = state.size() - k - 3;
  for (std::size_t i = 0; i < k; ++i) out.push_back(static_cast<float>(state[rate0 + i] / cfg.rate_scale_bps));
  const std::size_t p0 = state.size() - 3;
  push_grid_position(sc.config().grid, state[p0], state[p0 + 1], state[p0 + 2], out);
}

void coherent_reference_phases(const env::Scenario& sc, const std::vector<float>& state, std::vector<double>& out) {
  const auto k = static_cast<std::size_t>(sc.num_ues());
  const auto m = static_cast<std::size_t>(sc.ap_antennas());
  const auto na = static_cast<std::size_t>(sc.airs_elements());
  if (state.size() != short_state_dim(sc)) throw std::invalid_argument("coherent_reference_phases: not a short state");
  const float* h_as = state.data() + k;       // N_A x M, column-major, (re, im) pairs
  const float* h_ua = h_as + 2 * na * m;      // N_A x K
  std::size_t best = 0;
  double best_norm = -1.0;
  for (std::size_t u = 0; u < k; ++u) {
    double s = 0.0;
    for (std::size_t n = 0; n < na; ++n) {
      const double re = h_ua[2 * (u * na + n)], im = h_ua[2 * (u * na + n) + 1];
      s += re * re + im * im;
    }
    if (s > best_norm) best_norm = s, best = u;
  }
  out.resize(na);
  for (std::size_t n = 0; n < na; ++n) {
    const double a = std::atan2(static_cast<double>(h_as[2 * n + 1]), static_cast<double>(h_as[2 * n]));
    const std::size_t i = 2 * (best * na + n);
    const double b = std::atan2(static_cast<double>(h_ua[i + 1]), static_cast<double>(h_ua[i]));
    out[n] = wrap_angle(a - b);
  }
}

namespace {

// phases += sign * reference (wrapped), for the two directions below.
template <typename T>
void shift_by_reference(const LearningConfig& cfg, const env::Scenario& sc, const std::vector<float>& state, T* phases,
                        std::size_t n, double sign, const char* what) {
  if (cfg.phase_reference == LearningConfig::PhaseReference::kNone || n == 0) return;
  thread_local std::vector<double> ref;
  coherent_reference_phases(sc, state, ref);
  if (ref.size() != n) {
    throw std::invalid_argument(std::string(what) + ": " + std::to_string(n) + " phases for N_A = " + std::to_string(ref.size()));
  }
  for (std::size_t i = 0; i < n; ++i) phases[i] = static_cast<T>(wrap_angle(static_cast<double>(phases[i]) + sign * ref[i]));
}

}  // namespace

void phases_to_actor(const LearningConfig& cfg, const env::Scenario& sc, const std::vector<float>& state, float* phases,
                     std::size_t n) {
  shift_by_reference(cfg, sc, state, phases, n, -1.0, "phases_to_actor");
}

void actor_to_phases(const LearningConfig& cfg, const env::Scenario& sc, const std::vector<float>& state, double* phases,
                     std::size_t n) {
  shift_by_reference(cfg, sc, state, phases, n, 1.0, "actor_to_phases");
}

std::size_t long_obs_dim(const env::Scenario& sc) {
  return 3 + 2 * static_cast<std::size_t>(sc.ap_antennas()) * static_cast<std::size_t>(sc.num_ues()) + 1;
}

void long_obs(const env::Scenario& sc, const std::array<double, 3>& p, const float* g, std::size_t g_len,
              std::vector<float>& out) {
  out.clear();
  push_grid_position(sc.config().grid, p[0], p[1], p[2], out);
  double ss = 0.0;
  for (std::size_t i = 0; i < g_len; ++i) ss += static_cast<double>(g[i]) * g[i];
  const double rms = g_len > 0 ? std::sqrt(ss / static_cast<double>(g_len)) : 0.0;
  for (std::size_t i = 0; i < g_len; ++i) out.push_back(rms > 0.0 ? static_cast<float>(g[i] / rms) : 0.0f);
  out.push_back(rms > 0.0 ? static_cast<float>((20.0 * std::log10(rms) + 100.0) / 20.0) : 0.0f);
}

}  // namespace airs::learn
