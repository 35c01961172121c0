// DQN, VAE and TD3-VAE on LibTorch (rl.hpp's Dqn, Vae and Td3Vae).
#include "rl_internal.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>
#include <utility>

#include "airs/state/archive.hpp"
#include "dqn_manual.hpp"
#include "param_set.hpp"
#include "vae_manual.hpp"

namespace airs::learn {

using namespace detail;

// -------------------------------------------------------------------- DQN

namespace {

void validate(const DqnConfig& c) {
  require(c.obs_dim >= 1, "dqn.obs_dim", ">= 1", c.obs_dim);
  require(c.num_actions >= 1, "dqn.num_actions", ">= 1", c.num_actions);
  check_widths(c.hidden, "dqn.hidden");
  require(finite_nonneg(c.leaky_slope), "dqn.leaky_slope", ">= 0", c.leaky_slope);
  require(finite_pos(c.lr), "dqn.lr", "> 0", c.lr);
  require(std::isfinite(c.gamma) && c.gamma >= 0.0 && c.gamma <= 1.0, "dqn.gamma", "[0, 1]", c.gamma);
  require(c.batch_size >= 1, "dqn.batch_size", ">= 1", c.batch_size);
  require(c.replay_capacity >= 1, "dqn.replay_capacity", ">= 1", c.replay_capacity);
  require(finite_pos(c.huber_delta), "dqn.huber_delta", "> 0", c.huber_delta);
  require(c.target_period >= 1, "dqn.target_period", ">= 1", c.target_period);
  require(finite_nonneg(c.max_grad_norm), "dqn.max_grad_norm", ">= 0", c.max_grad_norm);
  if (c.action_space == DqnActionSpace::kBranching) {
    long product = 1;
    for (std::size_t d = 0; d < c.axes.size(); ++d) {
      require(c.axes[d] >= 1, "dqn.axes[" + std::to_string(d) + "]", ">= 1", c.axes[d]);
      product *= c.axes[d];
    }
    require(product == c.num_actions, "dqn.axes", "a product of num_actions (" + std::to_string(c.num_actions) + ")",
            static_cast<double>(product));
  }
  const auto& e = c.epsilon;
  require(std::isfinite(e.start) && e.start >= 0.0 && e.start <= 1.0, "dqn.epsilon.start", "[0, 1]", e.start);
  require(std::isfinite(e.end) && e.end >= 0.0 && e.end <= 1.0, "dqn.epsilon.end", "[0, 1]", e.end);
  require(finite_pos(e.steps), "dqn.epsilon.steps", "> 0", e.steps);
}

std::vector<std::int64_t> dqn_shape(const DqnConfig& c) {
  auto s = widths_shape({c.obs_dim, c.num_actions, static_cast<int>(c.activation)}, c.hidden);
  if (c.action_space == DqnActionSpace::kBranching) s.insert(s.end(), {1, c.axes[0], c.axes[1], c.axes[2]});
  return s;
}

// The branching head's outputs [V, A_x, A_y, A_z] of a batch (B rows) as the
// value and the centred advantages A_d - mean A_d (DqnActionSpace::kBranching).
struct BranchHeads {
  Tensor v;
  std::array<Tensor, 3> adv;
  BranchHeads(const Tensor& out, const std::array<int, 3>& axes) : v(out.narrow(1, 0, 1)) {
    std::int64_t off = 1;
    for (std::size_t d = 0; d < 3; ++d) {
      const Tensor a = out.narrow(1, off, axes[d]);
      adv[d] = a - a.mean(1, /*keepdim=*/true);
      off += axes[d];
    }
  }
  // Q(s, a) of per-axis indices (three B x 1 int64 tensors).
  Tensor q(const std::array<Tensor, 3>& idx) const {
    return v + adv[0].gather(1, idx[0]) + adv[1].gather(1, idx[1]) + adv[2].gather(1, idx[2]);
  }
  // max over the grid of Q: the per-axis maxima.
  Tensor q_max() const {
    Tensor m = v;
    for (const Tensor& a : adv) m = m + std::get<0>(a.max(1, /*keepdim=*/true));
    return m;
  }
  std::array<Tensor, 3> argmax() const {
    return {adv[0].argmax(1, true), adv[1].argmax(1, true), adv[2].argmax(1, true)};
  }
};

}  // namespace

struct Dqn::Impl {
  DqnConfig cfg;
  Mlp q{nullptr}, q_target{nullptr};
  ParamSet online, target;
  std::unique_ptr<AdamStep> opt;
  std::unique_ptr<manual::DqnPasses> passes;  // kManual
  std::uint64_t updates = 0;

  explicit Impl(const DqnConfig& c) : cfg(c) {
    validate(c);
    {
      SeededInit init(c.seed);
      q = make_mlp(c.obs_dim, c.outputs(), c.hidden, c.activation, c.leaky_slope);
      q_target = frozen_copy(q);
    }
    online = ParamSet(q->parameters(), c.update_impl, true);
    target = ParamSet(q_target->parameters(), c.update_impl, false);
    opt = std::make_unique<AdamStep>(online, 0, online.size(), c.lr);
    if (c.update_impl == UpdateImpl::kManual) {
      manual::DqnShape sh;
      sh.obs_dim = c.obs_dim;
      sh.q = manual_net(q->layers(), online, 0, c.activation, c.leaky_slope);
      sh.branching = branching();
      sh.axes = c.axes;
      sh.gamma = c.gamma;
      sh.double_dqn = c.double_dqn;
      sh.huber = c.loss == DqnLoss::kHuber;
      sh.huber_delta = c.huber_delta;
      passes = std::make_unique<manual::DqnPasses>(std::move(sh));
    }
  }

  bool branching() const { return cfg.action_space == DqnActionSpace::kBranching; }

  // The network's outputs for one observation (Q-values with kGrid, the heads with kBranching).
  std::vector<float> outputs(const std::vector<float>& obs) {
    check_rows(obs, 1, static_cast<std::size_t>(cfg.obs_dim), "dqn obs");
    torch::NoGradGuard ng;
    auto v = to_vector(q->forward(rows_tensor(obs, 1, static_cast<std::size_t>(cfg.obs_dim))));
    for (float x : v)
      if (!std::isfinite(x)) throw std::runtime_error("dqn: Q-values are not finite");
    return v;
  }

  std::vector<float> q_values(const std::vector<float>& obs) {
    auto v = outputs(obs);
    if (!branching()) return v;
    std::vector<float> q;
    branching_q_values(v.data(), cfg.axes, q);
    return q;
  }

  int greedy(const std::vector<float>& obs) {
    const auto v = outputs(obs);
    if (branching()) return branching_greedy(v.data(), cfg.axes);
    return static_cast<int>(std::max_element(v.begin(), v.end()) - v.begin());  // first maximum
  }

  // Q(s, a) of the batch's actions `a` (B x 1) and eq. 30's target y.
  std::pair<Tensor, Tensor> q_and_target(const DiscreteBatch& b, const Tensor& s, const Tensor& s2, const Tensor& a,
                                         const Tensor& r, const Tensor& done) {
    if (!branching()) {
      Tensor y;
      {
        torch::NoGradGuard ng;
        const Tensor qt = q_target->forward(s2);
        Tensor next;
        if (cfg.double_dqn)
          next = qt.gather(1, q->forward(s2).argmax(1, /*keepdim=*/true));
        else
          next = std::get<0>(qt.max(1, /*keepdim=*/true));
        y = r + cfg.gamma * (1.0 - done) * next;  // eq. 30
      }
      return {q->forward(s).gather(1, a), y};
    }
    const auto Bi = static_cast<std::int64_t>(b.size);
    std::array<std::vector<std::int64_t>, 3> axis_index;
    for (std::int64_t g : b.action) {
      axis_index[0].push_back(g % cfg.axes[0]);
      axis_index[1].push_back((g / cfg.axes[0]) % cfg.axes[1]);
      axis_index[2].push_back(g / (static_cast<std::int64_t>(cfg.axes[0]) * cfg.axes[1]));
    }
    std::array<Tensor, 3> idx;
    for (std::size_t d = 0; d < 3; ++d) idx[d] = torch::tensor(axis_index[d], torch::kInt64).view({Bi, 1});
    Tensor y;
    {
      torch::NoGradGuard ng;
      const BranchHeads t(q_target->forward(s2), cfg.axes);
      const Tensor next = cfg.double_dqn ? t.q(BranchHeads(q->forward(s2), cfg.axes).argmax()) : t.q_max();
      y = r + cfg.gamma * (1.0 - done) * next;  // eq. 30, the max over the grid of the branching Q
    }
    return {BranchHeads(q->forward(s), cfg.axes).q(idx), y};
  }

  void check(const DiscreteBatch& b) const {
    const std::size_t B = b.size, D = static_cast<std::size_t>(cfg.obs_dim);
    if (B == 0) throw std::invalid_argument("dqn.update: empty batch");
    check_rows(b.obs, B, D, "dqn.update obs");
    check_rows(b.reward, B, 1, "dqn.update reward");
    check_rows(b.next_obs, B, D, "dqn.update next_obs");
    check_rows(b.done, B, 1, "dqn.update done");
    if (b.action.size() != B) throw std::invalid_argument("dqn.update action: expected one per transition");
    for (auto x : b.action)
      if (x < 0 || x >= cfg.num_actions) throw std::invalid_argument("dqn.update action: out of range");
  }

  // The loss of eq. 30 on a batch with its gradients in the parameters'
  // .grad (zeroed first); the Q(s, a) and targets for the metrics.
  std::tuple<Tensor, Tensor, Tensor> backward(const DiscreteBatch& b) {
    const std::size_t B = b.size, D = static_cast<std::size_t>(cfg.obs_dim);
    const auto Bi = static_cast<std::int64_t>(B);
    const Tensor s = rows_tensor(b.obs, B, D), r = rows_tensor(b.reward, B, 1);
    const Tensor s2 = rows_tensor(b.next_obs, B, D), done = rows_tensor(b.done, B, 1);
    const Tensor a = torch::from_blob(const_cast<std::int64_t*>(b.action.data()), {Bi, 1}, torch::kInt64).clone();

    const auto [qa, y] = q_and_target(b, s, s2, a, r, done);
    const Tensor diff = qa - y;
    Tensor loss;
    if (cfg.loss == DqnLoss::kMse) {
      loss = diff.pow(2).mean();
    } else {
      const double d = cfg.huber_delta;
      const Tensor ad = diff.abs();
      loss = torch::where(ad <= d, 0.5 * diff.pow(2), d * (ad - 0.5 * d)).mean();
    }
    opt->zero_grad();
    loss.backward();
    return {loss, qa, y};
  }

  Metrics update(const DiscreteBatch& b) {
    check(b);
    if (passes) {
      const manual::DqnStats st = passes->gradients(param_ptr(), target.data().data_ptr<float>(), b, grad_ptr());
      opt->loop_step(cfg.max_grad_norm);
      after_step();
      return {{"loss", st.loss}, {"q_mean", st.q_mean}, {"target_mean", st.target_mean}};
    }
    const auto [loss, qa, y] = backward(b);
    opt->clip(cfg.max_grad_norm);
    opt->step();
    after_step();
    return {{"loss", loss.item<double>()}, {"q_mean", qa.mean().item<double>()}, {"target_mean", y.mean().item<double>()}};
  }

  void after_step() {
    ++updates;
    if (updates % static_cast<std::uint64_t>(cfg.target_period) == 0) hard_copy(online, target);
  }

  float* param_ptr() { return online.data().data_ptr<float>(); }
  float* grad_ptr() { return online.grad().data_ptr<float>(); }

  std::vector<float> gradients(const DiscreteBatch& b) {
    check(b);
    if (passes) {
      passes->gradients(param_ptr(), target.data().data_ptr<float>(), b, grad_ptr());
    } else {
      backward(b);
    }
    return gradient_values(online);
  }

  std::string save(bool full) const {
    OutputArchive a;
    write_shape(a, dqn_shape(cfg));
    write_net(a, "q", *q);
    if (full) {
      write_net(a, "q_target", *q_target);
      opt->save(a, "opt");
      write_int(a, "updates", static_cast<std::int64_t>(updates));
    }
    return seal(full ? "dqn" : "dqn-policy", archive_bytes(a));
  }

  void load(const std::string& blob, bool full) {
    const std::string kind = full ? "dqn" : "dqn-policy";
    with_archive(unseal(blob, kind), kind, [&](InputArchive& a) {
      check_shape(a, dqn_shape(cfg), kind);
      read_net(a, "q", *q, kind);
      if (!full) return;
      read_net(a, "q_target", *q_target, kind);
      opt->load(a, "opt");
      updates = static_cast<std::uint64_t>(read_int(a, "updates"));
    });
  }
};

Dqn::Dqn(const DqnConfig& cfg) : impl_(std::make_unique<Impl>(cfg)) {}
Dqn::~Dqn() = default;
Dqn::Dqn(Dqn&&) noexcept = default;
Dqn& Dqn::operator=(Dqn&&) noexcept = default;
const DqnConfig& Dqn::config() const { return impl_->cfg; }

int Dqn::act(const std::vector<float>& obs, std::uint64_t step, const UniformSource& uniform) const {
  const double u = next_draw(uniform, "dqn.act");
  if (u < impl_->cfg.epsilon.at(step)) {
    check_rows(obs, 1, static_cast<std::size_t>(impl_->cfg.obs_dim), "dqn obs");
    const double v = next_draw(uniform, "dqn.act");
    const int n = impl_->cfg.num_actions;
    return std::clamp(static_cast<int>(v * n), 0, n - 1);
  }
  return impl_->greedy(obs);
}
int Dqn::greedy(const std::vector<float>& obs) const { return impl_->greedy(obs); }
std::vector<float> Dqn::q_values(const std::vector<float>& obs) const { return impl_->q_values(obs); }
Metrics Dqn::update(const DiscreteBatch& batch) { return impl_->update(batch); }
std::vector<float> Dqn::gradients(const DiscreteBatch& batch) { return impl_->gradients(batch); }
std::uint64_t Dqn::updates() const { return impl_->updates; }
std::vector<float> Dqn::weights() const { return flatten({&impl_->q, &impl_->q_target}); }
std::string Dqn::save() const { return impl_->save(true); }
std::string Dqn::save_policy() const { return impl_->save(false); }
std::string Dqn::export_q() const {
  const DqnConfig& c = impl_->cfg;
  if (c.action_space == DqnActionSpace::kBranching) {
    return serialise(to_dense(impl_->q, NetKind::kBranchingQ, static_cast<std::uint32_t>(c.axes[0]),
                              static_cast<std::uint32_t>(c.axes[1])));
  }
  return serialise(to_dense(impl_->q, NetKind::kQ, 0, 0));
}
void Dqn::load(const std::string& blob) {
  auto fresh = std::make_unique<Impl>(impl_->cfg);
  fresh->load(blob, true);
  impl_ = std::move(fresh);
}
void Dqn::load_policy(const std::string& blob) {
  Impl fresh(impl_->cfg);
  fresh.load(blob, false);
  copy_weights(fresh.q, impl_->q);
}

// -------------------------------------------------------------------- VAE

namespace {

void validate(const VaeConfig& c) {
  require(c.input_dim >= 1, "vae.input_dim", ">= 1", c.input_dim);
  check_widths(c.hidden, "vae.hidden");
  require(c.latent_dim >= 1, "vae.latent_dim", ">= 1", c.latent_dim);
  require(finite_nonneg(c.leaky_slope), "vae.leaky_slope", ">= 0", c.leaky_slope);
  require(finite_pos(c.lr), "vae.lr", "> 0", c.lr);
  require(c.batch_size >= 1, "vae.batch_size", ">= 1", c.batch_size);
  require(c.epochs >= 0, "vae.epochs", ">= 0", c.epochs);
  require(finite_nonneg(c.beta), "vae.beta", ">= 0", c.beta);
}

std::vector<std::int64_t> vae_shape(const VaeConfig& c) {
  return widths_shape({c.input_dim, c.latent_dim}, c.hidden);
}

}  // namespace

struct Vae::Impl {
  VaeConfig cfg;
  std::int64_t D, L;
  Mlp encoder{nullptr};  // S_in -> hidden... -> [mu | logvar]
  Mlp decoder{nullptr};  // latent -> reversed hidden... -> S_in
  ParamSet params;
  std::unique_ptr<AdamStep> opt;
  std::unique_ptr<manual::VaePasses> passes;  // kManual
  Tensor noise;                               // kManual: the reparameterisation draws
  std::vector<float> batch;                   // kManual: a normalised batch
  at::Generator gen;
  Tensor mean, scale;  // 1 x S_in normaliser (contiguous)
  bool fitted = false;

  explicit Impl(const VaeConfig& c) : cfg(c), D(c.input_dim), L(c.latent_dim), gen(private_generator(c.seed)) {
    validate(c);
    std::vector<int> rev(c.hidden.rbegin(), c.hidden.rend());
    {
      SeededInit init(c.seed);
      encoder = make_mlp(c.input_dim, 2 * c.latent_dim, c.hidden, Activation::kLeakyReLU, c.leaky_slope);
      decoder = make_mlp(c.latent_dim, c.input_dim, rev, Activation::kLeakyReLU, c.leaky_slope);
    }
    params = ParamSet(concat(encoder->parameters(), decoder->parameters()), c.update_impl, true);
    opt = std::make_unique<AdamStep>(params, 0, params.size(), c.lr);
    if (c.update_impl == UpdateImpl::kManual) {
      manual::VaeShape sh;
      sh.input_dim = c.input_dim;
      sh.latent_dim = c.latent_dim;
      sh.encoder = manual_net(encoder->layers(), params, 0, Activation::kLeakyReLU, c.leaky_slope);
      sh.decoder =
          manual_net(decoder->layers(), params, encoder->parameters().size(), Activation::kLeakyReLU, c.leaky_slope);
      sh.beta = c.beta;
      passes = std::make_unique<manual::VaePasses>(std::move(sh));
    }
    mean = torch::zeros({1, D});
    scale = torch::ones({1, D});
  }

  // Per-dimension mean and std over `rows` states, in double. A dimension
  // whose spread is below 1e-6 of its magnitude counts as constant (scale
  // 1e-6 of the magnitude, or 1 for an all-zero column).
  void fit(const std::vector<float>& data, std::size_t rows) {
    std::vector<double> m(static_cast<std::size_t>(D), 0.0), sq(static_cast<std::size_t>(D), 0.0);
    for (std::size_t i = 0; i < rows; ++i)
      for (std::int64_t d = 0; d < D; ++d) {
        const double x = data[i * static_cast<std::size_t>(D) + static_cast<std::size_t>(d)];
        m[static_cast<std::size_t>(d)] += x;
        sq[static_cast<std::size_t>(d)] += x * x;
      }
    std::vector<float> mv(static_cast<std::size_t>(D)), sv(static_cast<std::size_t>(D));
    for (std::int64_t d = 0; d < D; ++d) {
      const auto j = static_cast<std::size_t>(d);
      const double mu = m[j] / static_cast<double>(rows);
      const double rms = std::sqrt(sq[j] / static_cast<double>(rows));
      const double var = std::max(0.0, sq[j] / static_cast<double>(rows) - mu * mu);
      double sd = std::sqrt(var);
      if (rms == 0.0) sd = 1.0;
      sd = std::max(sd, 1e-6 * rms);
      mv[j] = static_cast<float>(mu);
      sv[j] = static_cast<float>(sd);
    }
    mean = rows_tensor(mv, 1, static_cast<std::size_t>(D));
    scale = rows_tensor(sv, 1, static_cast<std::size_t>(D));
    fitted = true;
  }

  Tensor normalise(const Tensor& x) const { return cfg.normalize_input ? (x - mean) / scale : x; }
  Tensor denormalise(const Tensor& x) const { return cfg.normalize_input ? x * scale + mean : x; }

  std::pair<Tensor, Tensor> posterior(const Tensor& xn) {
    const Tensor h = encoder->forward(xn);
    return {h.narrow(1, 0, L), h.narrow(1, L, L).clamp(-20.0, 20.0)};
  }

  // Negative ELBO terms on a normalised batch (eq. 33), z sampled or at mu.
  struct Terms {
    Tensor loss, recon_sum, kl;
  };
  Terms terms(const Tensor& xn, bool sample) {
    auto [mu, logvar] = posterior(xn);
    Tensor z = mu;
    if (sample) z = mu + torch::exp(0.5 * logvar) * torch::randn(mu.sizes(), gen, torch::kFloat32);
    const Tensor xh = decoder->forward(z);
    const Tensor recon_sum = (xh - xn).pow(2).sum(1).mean();
    const Tensor kl = (-0.5 * (1.0 + logvar - mu.pow(2) - logvar.exp()).sum(1)).mean();
    return {0.5 * recon_sum + cfg.beta * kl, recon_sum, kl};
  }

  VaeStats stats(const Terms& t) const {
    return {t.loss.item<double>(), t.recon_sum.item<double>() / static_cast<double>(D), t.kl.item<double>()};
  }

  // Autograd: the loss of a normalised batch with its gradients in the
  // parameters' .grad (zeroed first).
  Terms backward(const Tensor& xn) {
    Terms t = terms(xn, true);
    opt->zero_grad();
    t.loss.backward();
    return t;
  }

  VaeStats step(const Tensor& xn) {
    const Terms t = backward(xn);
    opt->step();
    return stats(t);
  }

  // kManual: the gradients of `rows` normalised states (`batch`), the
  // reparameterisation draws taken as terms() takes them.
  manual::VaeTerms manual_gradients(std::size_t rows) {
    const float* eps = standard_normal(noise, static_cast<std::int64_t>(rows), L, gen);
    return passes->gradients(params.data().data_ptr<float>(), batch.data(), static_cast<int>(rows), eps,
                             params.grad().data_ptr<float>());
  }

  VaeStats manual_step(std::size_t rows) {
    const manual::VaeTerms t = manual_gradients(rows);
    opt->loop_step(0.0);
    return {t.loss, t.recon_sum / static_cast<double>(D), t.kl};
  }

  void check_input(const std::vector<float>& data, std::size_t rows, const char* what) const {
    if (rows == 0) throw std::invalid_argument(std::string(what) + ": no rows");
    check_rows(data, rows, static_cast<std::size_t>(D), what);
  }

  Tensor input(const std::vector<float>& data, std::size_t rows, const char* what) const {
    check_input(data, rows, what);
    return normalise(rows_tensor(data, rows, static_cast<std::size_t>(D)));
  }

  // kManual: `data` normalised into `batch`, as normalise() computes it.
  void manual_input(const std::vector<float>& data, std::size_t rows, const char* what) {
    check_input(data, rows, what);
    const auto n = rows * static_cast<std::size_t>(D);
    batch.resize(n);
    if (!cfg.normalize_input) {
      std::copy_n(data.begin(), n, batch.begin());
      return;
    }
    const float* m = mean.data_ptr<float>();
    const float* sd = scale.data_ptr<float>();
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t d = i % static_cast<std::size_t>(D);
      batch[i] = (data[i] - m[d]) / sd[d];
    }
  }

  VaeStats train_step(const std::vector<float>& data, std::size_t rows) {
    if (!passes) return step(input(data, rows, "vae.train_step"));
    manual_input(data, rows, "vae.train_step");
    return manual_step(rows);
  }

  // The gradients train_step() would start from; the generator is left as it was.
  std::vector<float> gradients(const std::vector<float>& data, std::size_t rows) {
    {
      const GeneratorRestore keep(gen);
      if (passes) {
        manual_input(data, rows, "vae.gradients");
        manual_gradients(rows);
      } else {
        backward(input(data, rows, "vae.gradients"));
      }
    }
    return gradient_values(params);
  }

  std::vector<VaeStats> pretrain(const std::vector<float>& data, std::size_t rows, int epochs) {
    if (epochs < 0) epochs = cfg.epochs;
    if (rows == 0) throw std::invalid_argument("vae.pretrain: no rows");
    check_rows(data, rows, static_cast<std::size_t>(D), "vae.pretrain");
    if (cfg.normalize_input && !fitted) fit(data, rows);
    const Tensor x = input(data, rows, "vae.pretrain");
    const auto n = static_cast<std::int64_t>(rows), bs = static_cast<std::int64_t>(cfg.batch_size);
    std::vector<VaeStats> out;
    for (int e = 0; e < epochs; ++e) {
      const Tensor perm = torch::randperm(n, gen, torch::kInt64);
      VaeStats sum;
      for (std::int64_t i = 0; i < n; i += bs) {
        const std::int64_t m = std::min(bs, n - i);
        const VaeStats s = passes ? manual_step(gather(x, perm, i, m)) : step(x.index_select(0, perm.narrow(0, i, m)));
        const double w = static_cast<double>(m) / static_cast<double>(n);
        sum.loss += w * s.loss;
        sum.recon_mse += w * s.recon_mse;
        sum.kl += w * s.kl;
      }
      out.push_back(sum);
    }
    return out;
  }

  // kManual: rows perm[first, first + m) of x (rows x S_in, contiguous) into
  // `batch`, as index_select() picks them; returns m.
  std::size_t gather(const Tensor& x, const Tensor& perm, std::int64_t first, std::int64_t m) {
    const auto cols = static_cast<std::size_t>(D);
    const float* src = x.data_ptr<float>();
    const std::int64_t* idx = perm.data_ptr<std::int64_t>() + first;
    batch.resize(static_cast<std::size_t>(m) * cols);
    for (std::int64_t r = 0; r < m; ++r)
      std::copy_n(src + static_cast<std::size_t>(idx[r]) * cols, cols, batch.data() + static_cast<std::size_t>(r) * cols);
    return static_cast<std::size_t>(m);
  }

  std::vector<float> encode(const std::vector<float>& data, std::size_t rows) {
    const Tensor x = input(data, rows, "vae.encode_mean");
    torch::NoGradGuard ng;
    return to_vector(posterior(x).first);
  }

  std::string save(bool full) const {
    OutputArchive a;
    write_shape(a, vae_shape(cfg));
    write_int(a, "fitted", fitted ? 1 : 0);
    a.write("norm_mean", mean);
    a.write("norm_scale", scale);
    write_net(a, "encoder", *encoder);
    if (full) {
      write_net(a, "decoder", *decoder);
      opt->save(a, "opt");
      write_gen(a, "gen", gen);
    }
    return seal(full ? "vae" : "vae-policy", archive_bytes(a));
  }

  void load(const std::string& blob, bool full) {
    const std::string kind = full ? "vae" : "vae-policy";
    with_archive(unseal(blob, kind), kind, [&](InputArchive& a) {
      check_shape(a, vae_shape(cfg), kind);
      fitted = read_int(a, "fitted") != 0;
      Tensor m, s;
      a.read("norm_mean", m);
      a.read("norm_scale", s);
      if (m.scalar_type() != torch::kFloat32 || s.scalar_type() != torch::kFloat32 || m.sizes() != mean.sizes() ||
          s.sizes() != scale.sizes())
        throw ModelFormatError(kind + " blob: normaliser has another shape or type");
      mean = m.contiguous().clone();
      scale = s.contiguous().clone();
      read_net(a, "encoder", *encoder, kind);
      if (!full) return;
      read_net(a, "decoder", *decoder, kind);
      opt->load(a, "opt");
      read_gen(a, "gen", gen);
    });
  }
};

Vae::Vae(const VaeConfig& cfg) : impl_(std::make_unique<Impl>(cfg)) {}
Vae::~Vae() = default;
Vae::Vae(Vae&&) noexcept = default;
Vae& Vae::operator=(Vae&&) noexcept = default;
const VaeConfig& Vae::config() const { return impl_->cfg; }
std::vector<VaeStats> Vae::pretrain(const std::vector<float>& data, std::size_t rows, int epochs) {
  return impl_->pretrain(data, rows, epochs);
}
VaeStats Vae::train_step(const std::vector<float>& data, std::size_t rows) { return impl_->train_step(data, rows); }
std::vector<float> Vae::gradients(const std::vector<float>& data, std::size_t rows) {
  return impl_->gradients(data, rows);
}
VaeStats Vae::evaluate(const std::vector<float>& data, std::size_t rows) const {
  const Tensor x = impl_->input(data, rows, "vae.evaluate");
  torch::NoGradGuard ng;
  return impl_->stats(impl_->terms(x, false));
}
std::vector<float> Vae::encode_mean(const std::vector<float>& obs) const { return impl_->encode(obs, 1); }
std::vector<float> Vae::encode_mean_batch(const std::vector<float>& data, std::size_t rows) const {
  return impl_->encode(data, rows);
}
std::vector<float> Vae::reconstruct(const std::vector<float>& obs) const {
  const Tensor x = impl_->input(obs, 1, "vae.reconstruct");
  torch::NoGradGuard ng;
  return to_vector(impl_->denormalise(impl_->decoder->forward(impl_->posterior(x).first)));
}
bool Vae::normaliser_fitted() const { return impl_->fitted; }
std::vector<float> Vae::weights() const { return flatten({&impl_->encoder, &impl_->decoder}); }
std::string Vae::save() const { return impl_->save(true); }
std::string Vae::save_policy() const { return impl_->save(false); }
std::string Vae::export_encoder() const {
  DenseNet d = to_dense(impl_->encoder, NetKind::kEncoder, 0, static_cast<std::uint32_t>(impl_->L));
  if (impl_->cfg.normalize_input && impl_->fitted) {
    torch::NoGradGuard ng;
    const Tensor mean = impl_->mean.reshape({-1}).contiguous(), scale = impl_->scale.reshape({-1}).contiguous();
    d.in_mean = Eigen::Map<const Eigen::VectorXf>(mean.data_ptr<float>(), mean.size(0));
    d.in_scale = Eigen::Map<const Eigen::VectorXf>(scale.data_ptr<float>(), scale.size(0));
  }
  return serialise(d);
}
void Vae::load(const std::string& blob) {
  auto fresh = std::make_unique<Impl>(impl_->cfg);
  fresh->load(blob, true);
  impl_ = std::move(fresh);
}
void Vae::load_policy(const std::string& blob) {
  Impl fresh(impl_->cfg);
  fresh.load(blob, false);
  copy_weights(fresh.encoder, impl_->encoder);
  impl_->mean = fresh.mean;
  impl_->scale = fresh.scale;
  impl_->fitted = fresh.fitted;
}

// ---------------------------------------------------------------- TD3-VAE

namespace {

Td3VaeConfig td3vae_config(Td3VaeConfig c) {
  c.td3.obs_dim = c.vae.latent_dim;
  return c;
}

// Two nested blobs (the VAE's, the TD3's), each with its u64 length.
std::string pack2(const std::string& a, const std::string& b) {
  std::string out;
  state::Writer w(out);
  w(a)(b);
  return out;
}

std::pair<std::string, std::string> unpack2(const std::string& p, const std::string& kind) {
  std::pair<std::string, std::string> parts;
  try {
    state::Reader r(p, kind + " blob");
    r(parts.first)(parts.second).finish();
  } catch (const state::FormatError& e) {
    throw ModelFormatError(e.what());
  }
  return parts;
}

}  // namespace

Td3Vae::Td3Vae(const Td3VaeConfig& cfg) : cfg_(td3vae_config(cfg)), vae_(cfg_.vae), td3_(cfg_.td3) {}
Td3Vae::~Td3Vae() = default;
Td3Vae::Td3Vae(Td3Vae&&) noexcept = default;
Td3Vae& Td3Vae::operator=(Td3Vae&&) noexcept = default;
const Td3VaeConfig& Td3Vae::config() const { return cfg_; }
Vae& Td3Vae::vae() { return vae_; }
const Vae& Td3Vae::vae() const { return vae_; }
Td3& Td3Vae::td3() { return td3_; }
const Td3& Td3Vae::td3() const { return td3_; }

std::vector<VaeStats> Td3Vae::pretrain(const std::vector<float>& data, std::size_t rows, int epochs) {
  return vae_.pretrain(data, rows, epochs);
}
ContinuousAction Td3Vae::act(const std::vector<float>& obs) const { return td3_.act(vae_.encode_mean(obs)); }
ContinuousAction Td3Vae::act(const std::vector<float>& obs, bool explore, const NormalSource& normal) const {
  return td3_.act(vae_.encode_mean(obs), explore, normal);
}

Metrics Td3Vae::update(const ContinuousBatch& batch) {
  Metrics vm;
  if (!cfg_.freeze_encoder) {
    const VaeStats s = vae_.train_step(batch.obs, batch.size);
    vm = {{"vae_loss", s.loss}, {"vae_recon_mse", s.recon_mse}};
  }
  ContinuousBatch z;
  z.size = batch.size;
  z.obs = vae_.encode_mean_batch(batch.obs, batch.size);
  z.next_obs = vae_.encode_mean_batch(batch.next_obs, batch.size);
  z.action = batch.action;
  z.reward = batch.reward;
  z.done = batch.done;
  Metrics m = td3_.update(z);
  m.insert(m.end(), vm.begin(), vm.end());
  return m;
}

std::string Td3Vae::save() const { return seal("td3vae", pack2(vae_.save(), td3_.save())); }
std::string Td3Vae::save_policy() const {
  return seal("td3vae-policy", pack2(vae_.save_policy(), td3_.save_policy()));
}
void Td3Vae::load(const std::string& blob) {
  const auto parts = unpack2(unseal(blob, "td3vae"), "td3vae");
  Vae v(cfg_.vae);
  Td3 t(cfg_.td3);
  v.load(parts.first);
  t.load(parts.second);
  vae_ = std::move(v);
  td3_ = std::move(t);
}
// Both halves are parsed into scratch objects first, so a bad blob changes
// neither.
void Td3Vae::load_policy(const std::string& blob) {
  const auto parts = unpack2(unseal(blob, "td3vae-policy"), "td3vae-policy");
  Vae(cfg_.vae).load_policy(parts.first);
  Td3(cfg_.td3).load_policy(parts.second);
  vae_.load_policy(parts.first);
  td3_.load_policy(parts.second);
}

}  // namespace airs::learn
