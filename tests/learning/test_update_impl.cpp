// The update implementations of airs::rl (UpdateImpl). kFlat (one flat
// buffer per network set) and kReference (torch::optim::Adam over separate
// tensors) give the same parameters, bit for bit, after many updates of every
// algorithm (TD3, DDPG, DQN with gradient clipping and target copies, the
// VAE), the same metrics at every update, and load each other's saved
// states. Tolerance: none (the flat implementation runs the same elementwise
// ATen kernels over a longer range).
//
// kManual (hand-written TD3 / DDPG / DQN / VAE passes on Eigen, one-loop Adam) rounds
// differently, so it is compared within tolerances stated at the tests: its
// gradients against autograd's for one batch, and its parameters against the
// reference's after many updates.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "airs/learn/rl.hpp"

namespace {

using namespace airs::learn;

class OneThread : public ::testing::Environment {
 public:
  void SetUp() override { set_torch_threads(1, 1); }
};
[[maybe_unused]] auto* const kOneThread = ::testing::AddGlobalTestEnvironment(new OneThread);

std::vector<float> normal_vec(std::mt19937_64& g, std::size_t n, float scale = 1.0f) {
  std::normal_distribution<float> d(0.0f, scale);
  std::vector<float> v(n);
  for (float& x : v) x = d(g);
  return v;
}

// Bitwise equality of two float vectors, reporting the first difference.
void expect_bitwise_equal(const std::vector<float>& a, const std::vector<float>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  ASSERT_FALSE(a.empty()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::memcmp(&a[i], &b[i], sizeof(float)) != 0) {
      FAIL() << what << ": first difference at parameter " << i << " of " << a.size() << ": " << a[i] << " vs " << b[i];
    }
  }
}

void expect_same_metrics(const Metrics& a, const Metrics& b, int update) {
  ASSERT_EQ(a.size(), b.size()) << "update " << update;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].name, b[i].name);
    EXPECT_EQ(a[i].value, b[i].value) << a[i].name << " at update " << update;
  }
}

Td3Config td3_config(UpdateImpl impl) {
  Td3Config c;
  c.obs_dim = 13;
  c.num_ratios = 3;
  c.num_phases = 16;
  c.actor_hidden = {32, 24};
  c.critic_hidden = {32, 24};
  c.actor_lr = 1e-3;  // large steps: differences would grow quickly
  c.critic_lr = 1e-3;
  c.max_grad_norm = 0.5;
  c.seed = 11;
  c.update_impl = impl;
  return c;
}

// A batch of n transitions with standard normal observations and successors.
template <typename Batch>
Batch with_observations(std::mt19937_64& g, int obs_dim, std::size_t n) {
  Batch b;
  b.size = n;
  b.obs = normal_vec(g, n * static_cast<std::size_t>(obs_dim));
  b.next_obs = normal_vec(g, n * static_cast<std::size_t>(obs_dim));
  return b;
}

ContinuousBatch continuous_batch(std::mt19937_64& g, const Td3Config& c, std::size_t n) {
  ContinuousBatch b = with_observations<ContinuousBatch>(g, c.obs_dim, n);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < c.num_ratios; ++k) b.action.push_back(u(g));
    for (int k = 0; k < c.num_phases; ++k) b.action.push_back(6.28f * u(g));
    b.reward.push_back(u(g) - 0.5f);
    b.done.push_back(i % 17 == 0 ? 1.0f : 0.0f);
  }
  return b;
}

DqnConfig dqn_config(UpdateImpl impl, bool branching) {
  DqnConfig c;
  c.obs_dim = 6;
  c.hidden = {32, 24};
  if (branching) {
    c.action_space = DqnActionSpace::kBranching;
    c.axes = {5, 4, 3};
    c.num_actions = 60;
  } else {
    c.num_actions = 50;
  }
  c.lr = 1e-4;
  c.max_grad_norm = 0.5;  // clips most steps
  c.target_period = 7;
  c.seed = 5;
  c.update_impl = impl;
  return c;
}

DiscreteBatch discrete_batch(std::mt19937_64& g, const DqnConfig& c, std::size_t n) {
  DiscreteBatch b = with_observations<DiscreteBatch>(g, c.obs_dim, n);
  for (std::size_t i = 0; i < n; ++i) {
    b.action.push_back(static_cast<std::int64_t>(g() % static_cast<std::uint64_t>(c.num_actions)));
    b.reward.push_back(normal_vec(g, 1, 3.0f)[0]);  // large enough that the Huber loss takes both branches
    b.done.push_back(i % 9 == 0 ? 1.0f : 0.0f);
  }
  return b;
}

// Runs `updates` identical updates on both and checks metrics and weights.
template <typename Net, typename MakeBatch>
void run_both(Net& ref, Net& flat, int updates, MakeBatch make_batch, const std::string& what) {
  for (int u = 0; u < updates; ++u) {
    const auto b = make_batch();
    expect_same_metrics(ref.update(b), flat.update(b), u);
  }
  expect_bitwise_equal(ref.weights(), flat.weights(), what);
}

void check_td3(const Td3Config& ref_cfg, const Td3Config& flat_cfg, const std::string& what) {
  Td3 ref(ref_cfg), flat(flat_cfg);
  expect_bitwise_equal(ref.weights(), flat.weights(), what + " initial");
  std::mt19937_64 g(3);
  run_both(ref, flat, 400, [&] { return continuous_batch(g, ref_cfg, 32); }, what);
  // The updated networks also act alike.
  const std::vector<float> obs = normal_vec(g, static_cast<std::size_t>(ref_cfg.obs_dim));
  EXPECT_EQ(ref.act(obs).ratios, flat.act(obs).ratios);
  EXPECT_EQ(ref.act(obs).phases, flat.act(obs).phases);
}

TEST(UpdateImpl, Td3FlatAndReferenceGiveIdenticalParameters) {
  check_td3(td3_config(UpdateImpl::kReference), td3_config(UpdateImpl::kFlat), "td3");
}

TEST(UpdateImpl, DdpgFlatAndReferenceGiveIdenticalParameters) {
  check_td3(ddpg(td3_config(UpdateImpl::kReference)), ddpg(td3_config(UpdateImpl::kFlat)), "ddpg");
}

TEST(UpdateImpl, DqnFlatAndReferenceGiveIdenticalParameters) {
  for (DqnLoss loss : {DqnLoss::kHuber, DqnLoss::kMse}) {
    DqnConfig rc = dqn_config(UpdateImpl::kReference, /*branching=*/false), fc = dqn_config(UpdateImpl::kFlat, false);
    rc.lr = fc.lr = 1e-3;  // large steps: differences would grow quickly
    rc.loss = fc.loss = loss;
    rc.double_dqn = fc.double_dqn = loss == DqnLoss::kMse;
    Dqn ref(rc), flat(fc);
    std::mt19937_64 g(9);
    run_both(ref, flat, 400, [&] { return discrete_batch(g, rc, 32); },
             loss == DqnLoss::kHuber ? "dqn huber" : "double dqn mse");
  }
}

VaeConfig vae_config(UpdateImpl impl) {
  VaeConfig c;
  c.input_dim = 40;
  c.lr = 1e-3;
  c.batch_size = 32;
  c.seed = 4;
  c.update_impl = impl;
  return c;
}

TEST(UpdateImpl, VaeFlatAndReferenceGiveIdenticalParameters) {
  Vae ref(vae_config(UpdateImpl::kReference)), flat(vae_config(UpdateImpl::kFlat));
  std::mt19937_64 g(2);
  const std::vector<float> data = normal_vec(g, 40 * 320, 2.0f);
  const auto sr = ref.pretrain(data, 320, 10), sf = flat.pretrain(data, 320, 10);  // 100 steps
  ASSERT_EQ(sr.size(), sf.size());
  for (std::size_t e = 0; e < sr.size(); ++e) EXPECT_EQ(sr[e].loss, sf[e].loss) << "epoch " << e;
  for (int s = 0; s < 100; ++s) {
    const std::vector<float> batch = normal_vec(g, 40 * 32, 2.0f);
    EXPECT_EQ(ref.train_step(batch, 32).loss, flat.train_step(batch, 32).loss) << "step " << s;
  }
  expect_bitwise_equal(ref.weights(), flat.weights(), "vae");
}

// A state saved by one implementation continues in the other exactly as in
// the one that saved it (the optimiser archive is torch::optim::Adam's).
TEST(UpdateImpl, SavedStatesLoadAcrossImplementations) {
  for (bool ref_saves : {true, false}) {
    const Td3Config rc = td3_config(UpdateImpl::kReference), fc = td3_config(UpdateImpl::kFlat);
    Td3 saver(ref_saves ? rc : fc), loader(ref_saves ? fc : rc);
    std::mt19937_64 g(7);
    for (int u = 0; u < 150; ++u) saver.update(continuous_batch(g, rc, 32));
    loader.load(saver.save());
    EXPECT_EQ(loader.updates(), 150u);
    run_both(saver, loader, 151, [&] { return continuous_batch(g, rc, 32); },
             ref_saves ? "reference saved, flat loaded" : "flat saved, reference loaded");
  }
}

// ----------------------------------------------------------------- kManual

// Sizes of the parameter tensors of an MLP (weight, bias per layer), in
// weights() order.
std::vector<std::size_t> mlp_tensors(int in, const std::vector<int>& hidden, int out) {
  std::vector<std::size_t> t;
  std::vector<int> widths = hidden;
  widths.push_back(out);
  for (int w : widths) {
    t.push_back(static_cast<std::size_t>(in) * static_cast<std::size_t>(w));
    t.push_back(static_cast<std::size_t>(w));
    in = w;
  }
  return t;
}

// The online networks [actor, critic 1, critic 2] of a config, each as its
// tensors' sizes (Td3::gradients order; Td3::weights has them twice, the
// targets after).
std::vector<std::vector<std::size_t>> td3_nets(const Td3Config& c) {
  const int a = c.num_ratios + 2 * c.num_phases;
  std::vector<std::vector<std::size_t>> nets{mlp_tensors(c.obs_dim, c.actor_hidden, a)};
  for (int k = 0; k < (c.twin_critics ? 2 : 1); ++k) nets.push_back(mlp_tensors(c.obs_dim + a, c.critic_hidden, 1));
  return nets;
}

// ||a - b|| / ||b|| (2-norms) over consecutive blocks of the given sizes;
// returns the worst block's, and its index in *worst.
double worst_block(const std::vector<float>& a, const std::vector<float>& b, const std::vector<std::size_t>& blocks,
                   std::size_t* worst = nullptr) {
  EXPECT_EQ(a.size(), b.size());
  double out = 0.0;
  std::size_t at = 0;
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    double d2 = 0.0, b2 = 0.0;
    for (std::size_t i = at; i < at + blocks[k] && i < a.size(); ++i) {
      const double d = static_cast<double>(a[i]) - b[i];
      d2 += d * d;
      b2 += static_cast<double>(b[i]) * b[i];
    }
    const double r = b2 > 0.0 ? std::sqrt(d2 / b2) : std::sqrt(d2);
    if (r > out && worst != nullptr) *worst = k;
    out = std::max(out, r);
    at += blocks[k];
  }
  EXPECT_EQ(at, a.size()) << "the blocks do not cover the vector";
  return out;
}

Td3Config with_impl(Td3Config c, UpdateImpl impl) {
  c.update_impl = impl;
  return c;
}

// The hand-written gradients equal autograd's for one batch: for each
// network, ||g_manual - g_autograd|| <= 1e-6 ||g_autograd||. Both evaluate
// the same float expression in another rounding order (Eigen's and
// OpenBLAS's sums, std::exp and Eigen's sin against ATen's kernels). Not per
// entry: an entry that is a sum of cancelling terms (the critics' output
// bias: the batch mean of the TD errors) has no relative accuracy of its
// own. Taken after 60 reference updates, from a state the reference saved
// and the manual implementation loaded, with smoothing noise and clipping
// on, and the phase-norm penalty at 1 rather than 1e-3: where an actor
// (sin, cos) output pair has a small norm, the normalisation's derivative
// scales rounding by 1 / norm (up to 1.1e-5 of the gradient's norm with the
// penalty at 0.1, whichever implementation is right), and a strong penalty
// keeps the pairs near norm 1. Measured with it: at most 5.4e-7 over six
// seeds, two batch streams and the TD3, DDPG and ReLU configurations.
void check_gradients(Td3Config cfg, const std::string& what) {
  if (cfg.num_phases > 0) cfg.phase_norm_penalty = 1.0;
  Td3 ref(with_impl(cfg, UpdateImpl::kReference)), man(with_impl(cfg, UpdateImpl::kManual));
  std::mt19937_64 g(21);
  for (int u = 0; u < 60; ++u) ref.update(continuous_batch(g, cfg, 32));
  const std::string state = ref.save();
  man.load(state);
  const ContinuousBatch b = continuous_batch(g, cfg, 32);
  const std::vector<float> gr = ref.gradients(b), gm = man.gradients(b);
  std::vector<std::size_t> net_sizes;
  for (const auto& n : td3_nets(cfg)) {
    std::size_t total = 0;
    for (std::size_t t : n) total += t;
    net_sizes.push_back(total);
  }
  std::size_t net = 0;
  const double worst = worst_block(gm, gr, net_sizes, &net);
  EXPECT_LE(worst, 1e-6) << what << ": network " << net << " (0: actor, 1-2: critics)";
  std::printf("%s: hand-written vs autograd gradient, worst network's relative difference %.2e\n", what.c_str(), worst);
  double norm = 0.0;
  for (float x : gr) norm += static_cast<double>(x) * x;
  EXPECT_GT(norm, 1e-6) << what << ": a real gradient";
  expect_bitwise_equal(man.gradients(b), gm, what + " gradients() twice");
  // gradients() changed no parameter, moment, counter or generator: the next
  // updates are those of a copy that never called it.
  for (UpdateImpl impl : {UpdateImpl::kReference, UpdateImpl::kManual}) {
    Td3 untouched(with_impl(cfg, impl));
    untouched.load(state);
    Td3& called = impl == UpdateImpl::kReference ? ref : man;
    std::mt19937_64 g2(5);
    run_both(untouched, called, 2, [&] { return continuous_batch(g2, cfg, 32); }, what + " after gradients()");
  }
}

TEST(UpdateImpl, Td3ManualGradientsMatchAutograd) { check_gradients(td3_config(UpdateImpl::kReference), "td3"); }

TEST(UpdateImpl, DdpgManualGradientsMatchAutograd) {
  check_gradients(ddpg(td3_config(UpdateImpl::kReference)), "ddpg");
}

// Every metric of every update of `mm` within 1e-5 of the same metric of
// `mr` relative to that metric's largest magnitude over the run; `names`
// metrics in all. Returns the worst relative difference.
double compare_metrics(const std::vector<Metrics>& mr, const std::vector<Metrics>& mm, std::size_t names,
                       const std::string& what) {
  std::map<std::string, double> scale;
  for (const Metrics& m : mr)
    for (const Metric& x : m) scale[x.name] = std::max(scale[x.name], std::abs(x.value));
  EXPECT_EQ(scale.size(), names) << what;
  EXPECT_EQ(mr.size(), mm.size()) << what;
  double worst = 0.0;
  for (std::size_t u = 0; u < std::min(mr.size(), mm.size()); ++u) {
    EXPECT_EQ(mr[u].size(), mm[u].size()) << what << " update " << u;
    for (std::size_t i = 0; i < std::min(mr[u].size(), mm[u].size()); ++i) {
      EXPECT_EQ(mr[u][i].name, mm[u][i].name);
      const double rel = std::abs(mr[u][i].value - mm[u][i].value) / scale[mr[u][i].name];
      EXPECT_LE(rel, 1e-5) << what << ": " << mr[u][i].name << " at update " << u << ": " << mr[u][i].value << " vs "
                           << mm[u][i].value;
      worst = std::max(worst, rel);
    }
  }
  return worst;
}

// 200 updates at the paper's learning rates (actor 1e-4, critic 2e-5, what
// the learner runs) with clipping, smoothing noise and the delayed actor on:
// every parameter tensor of the networks and their targets ends within 1e-5
// of the reference's (||w_manual - w_ref|| <= 1e-5 ||w_ref||), and every
// metric of every update within 1e-5 of that metric's largest magnitude
// over the run. Measured: 2.5e-8 to 7.5e-7 over three seeds and the four
// configurations here (a weight whose gradient is near 0 moves first, since
// Adam divides each step by the gradient's own RMS). Not at larger rates: at 1e-3 the two runs
// separate exponentially after 100 to 200 updates (1e-3 to 1e-2 at 400), as
// any two float orders of one training run do; a LeakyReLU input within
// rounding of 0 takes the other slope and the training's chaos amplifies it.
// A wrong derivative, step or schedule is off by far more (checked by
// breaking the hand-written code in several places).
void check_manual_run(Td3Config cfg, const std::string& what) {
  cfg.actor_lr = 1e-4;
  cfg.critic_lr = 2e-5;
  Td3 ref(with_impl(cfg, UpdateImpl::kReference)), man(with_impl(cfg, UpdateImpl::kManual));
  expect_bitwise_equal(ref.weights(), man.weights(), what + " initial");
  std::mt19937_64 g(3);
  std::vector<Metrics> mr, mm;
  for (int u = 0; u < 200; ++u) {
    const ContinuousBatch b = continuous_batch(g, cfg, 32);
    mr.push_back(ref.update(b));
    mm.push_back(man.update(b));
  }
  EXPECT_EQ(man.updates(), 200u);
  const double worst_metric = compare_metrics(mr, mm, 4, what);  // critic_loss, q_mean, target_mean, actor_loss
  std::vector<std::size_t> tensors;
  for (int copy = 0; copy < 2; ++copy)
    for (const auto& n : td3_nets(cfg)) tensors.insert(tensors.end(), n.begin(), n.end());
  std::size_t t = 0;
  const double worst = worst_block(man.weights(), ref.weights(), tensors, &t);
  EXPECT_LE(worst, 1e-5) << what << ": parameter tensor " << t;
  std::printf("%s: manual vs reference after 200 updates, worst tensor's relative difference %.2e, worst metric %.2e\n",
              what.c_str(), worst, worst_metric);
  // The weights moved far more than the tolerance.
  Td3 fresh(with_impl(cfg, UpdateImpl::kReference));
  EXPECT_GT(worst_block(fresh.weights(), ref.weights(), tensors), 1e-3) << what;
  // The manual state saves and loads like the others.
  Td3 loaded(with_impl(cfg, UpdateImpl::kReference));
  loaded.load(man.save());
  expect_bitwise_equal(loaded.weights(), man.weights(), what + " saved by manual, loaded by reference");
}

TEST(UpdateImpl, Td3ManualAndReferenceAgreeAfterManyUpdates) {
  check_manual_run(td3_config(UpdateImpl::kReference), "td3");
}

TEST(UpdateImpl, DdpgManualAndReferenceAgreeAfterManyUpdates) {
  check_manual_run(ddpg(td3_config(UpdateImpl::kReference)), "ddpg");
}

// Two manual runs of one config give the same parameters bit for bit, with
// their scratch and the batches' copies at other heap addresses (Eigen's
// vectorised loops would round by alignment if the buffers had none fixed).
TEST(UpdateImpl, ManualIsDeterministic) {
  const Td3Config cfg = td3_config(UpdateImpl::kManual);
  Td3 a(cfg);
  std::vector<std::vector<float>> spacers;
  for (std::size_t n = 1; n < 9; ++n) spacers.emplace_back(n * 3 + 1, 0.0f);
  Td3 b(cfg);
  std::mt19937_64 g(8);
  for (int u = 0; u < 40; ++u) {
    const ContinuousBatch x = continuous_batch(g, cfg, 32 - u % 3);
    spacers.emplace_back(static_cast<std::size_t>(u % 7) + 1, 0.0f);
    const ContinuousBatch y = x;
    expect_same_metrics(a.update(x), b.update(y), u);
  }
  expect_bitwise_equal(a.weights(), b.weights(), "manual twice");
}

// ReLU, other depths, no clipping; then no phases (learning.learn_phases:
// false) and no penalty: the other branches of the hand-written passes.
TEST(UpdateImpl, Td3ManualOtherShapes) {
  Td3Config c = td3_config(UpdateImpl::kReference);
  c.activation = Activation::kReLU;
  c.actor_hidden = {40};
  c.critic_hidden = {24, 16, 8};
  c.max_grad_norm = 0.0;
  check_gradients(c, "relu");
  check_manual_run(c, "relu");
  c.num_phases = 0;
  c.phase_norm_penalty = 0.0;
  c.activation = Activation::kLeakyReLU;
  check_gradients(c, "no phases");
  check_manual_run(c, "no phases");
}


// ------------------------------------------------------------ kManual DQN

std::vector<std::size_t> dqn_tensors(const DqnConfig& c) { return mlp_tensors(c.obs_dim, c.hidden, c.outputs()); }

// Every DQN variant the config offers: grid or branching head, Huber or
// squared error, plain or double DQN.
template <typename Check>
void for_each_dqn(Check check) {
  for (bool branching : {false, true})
    for (DqnLoss loss : {DqnLoss::kHuber, DqnLoss::kMse})
      for (bool double_dqn : {false, true}) {
        DqnConfig c = dqn_config(UpdateImpl::kReference, branching);
        c.loss = loss;
        c.double_dqn = double_dqn;
        check(c, std::string(branching ? "branching" : "grid") + (loss == DqnLoss::kHuber ? " huber" : " mse") +
                     (double_dqn ? " double" : ""));
      }
}

// The hand-written DQN gradient equals autograd's for one batch within 1e-6
// of its norm (as for TD3 above), after 60 reference updates at a large rate
// without a target copy, whose state the manual implementation loaded: the
// online network's choices then differ from the target's (double DQN).
TEST(UpdateImpl, DqnManualGradientsMatchAutograd) {
  for_each_dqn([](DqnConfig cfg, const std::string& what) {
    cfg.lr = 1e-2;
    cfg.target_period = 1000;
    DqnConfig mc = cfg;
    mc.update_impl = UpdateImpl::kManual;
    Dqn ref(cfg), man(mc);
    std::mt19937_64 g(21);
    for (int u = 0; u < 60; ++u) ref.update(discrete_batch(g, cfg, 32));
    man.load(ref.save());
    const DiscreteBatch b = discrete_batch(g, cfg, 32);
    const std::vector<float> gr = ref.gradients(b), gm = man.gradients(b);
    std::size_t total = 0;
    for (std::size_t t : dqn_tensors(cfg)) total += t;
    const double worst = worst_block(gm, gr, {total});
    EXPECT_LE(worst, 1e-6) << what;
    std::printf("dqn %s: hand-written vs autograd gradient, relative difference %.2e\n", what.c_str(), worst);
    double norm = 0.0;
    for (float x : gr) norm += static_cast<double>(x) * x;
    EXPECT_GT(norm, 1e-6) << what << ": a real gradient";
    // gradients() changed nothing: the next updates are those of a copy that never called it.
    Dqn untouched(mc);
    untouched.load(man.save());
    std::mt19937_64 g2(5);
    run_both(untouched, man, 2, [&] { return discrete_batch(g2, cfg, 32); }, what + " after gradients()");
  });
}

// 300 updates with clipping and target copies: every parameter tensor of
// the network and its target within 1e-5 of the reference's, every metric
// within 1e-5 of its largest magnitude over the run, as for TD3 above.
TEST(UpdateImpl, DqnManualAndReferenceAgreeAfterManyUpdates) {
  for_each_dqn([](const DqnConfig& cfg, const std::string& what) {
    DqnConfig mc = cfg;
    mc.update_impl = UpdateImpl::kManual;
    Dqn ref(cfg), man(mc);
    expect_bitwise_equal(ref.weights(), man.weights(), what + " initial");
    std::mt19937_64 g(3);
    std::vector<Metrics> mr, mm;
    for (int u = 0; u < 300; ++u) {
      const DiscreteBatch b = discrete_batch(g, cfg, 32);
      mr.push_back(ref.update(b));
      mm.push_back(man.update(b));
    }
    EXPECT_EQ(man.updates(), 300u);
    const double worst_metric = compare_metrics(mr, mm, 3, what);  // loss, q_mean, target_mean
    std::vector<std::size_t> tensors = dqn_tensors(cfg);
    tensors.insert(tensors.end(), tensors.begin(), tensors.end());  // the target's
    std::size_t t = 0;
    const double worst = worst_block(man.weights(), ref.weights(), tensors, &t);
    EXPECT_LE(worst, 1e-5) << what << ": parameter tensor " << t;
    std::printf("dqn %s: manual vs reference after 300 updates, worst tensor %.2e, worst metric %.2e\n", what.c_str(),
                worst, worst_metric);
    Dqn fresh(cfg);
    EXPECT_GT(worst_block(fresh.weights(), ref.weights(), tensors), 1e-3) << what << ": the weights moved";
    // Same actions from the trained networks (greedy over the heads).
    for (int k = 0; k < 20; ++k) {
      const std::vector<float> obs = normal_vec(g, static_cast<std::size_t>(cfg.obs_dim));
      EXPECT_EQ(ref.greedy(obs), man.greedy(obs)) << what;
    }
  });
}

// ------------------------------------------------------------ kManual VAE

// The tensors of the encoder and the decoder, in weights() order.
std::vector<std::size_t> vae_tensors(const VaeConfig& c) {
  std::vector<std::size_t> t = mlp_tensors(c.input_dim, c.hidden, 2 * c.latent_dim);
  const std::vector<int> rev(c.hidden.rbegin(), c.hidden.rend());
  const std::vector<std::size_t> d = mlp_tensors(c.latent_dim, rev, c.input_dim);
  t.insert(t.end(), d.begin(), d.end());
  return t;
}

// The two networks' sizes (encoder, decoder), as blocks for worst_block.
std::vector<std::size_t> vae_nets(const VaeConfig& c) {
  const std::vector<std::size_t> t = vae_tensors(c);
  const std::size_t enc = 2 * (c.hidden.size() + 1);
  std::size_t e = 0, d = 0;
  for (std::size_t i = 0; i < t.size(); ++i) (i < enc ? e : d) += t[i];
  return {e, d};
}

VaeConfig with_impl(VaeConfig c, UpdateImpl impl) {
  c.update_impl = impl;
  return c;
}

// `rows` states of c.input_dim normal entries of spread `scale` around `offset`.
std::vector<float> vae_states(std::mt19937_64& g, const VaeConfig& c, std::size_t rows, float scale = 2.0f,
                              float offset = 0.5f) {
  std::vector<float> v = normal_vec(g, rows * static_cast<std::size_t>(c.input_dim), scale);
  for (float& x : v) x += offset;
  return v;
}

// The hand-written VAE gradient equals autograd's for one batch, with the
// same reparameterisation draws: for each network, ||g_manual - g_autograd||
// <= tolerance ||g_autograd||, after 30 reference steps whose state (the
// generator's included) the manual implementation loaded. `scale`: the
// spread of the states; with normalize_input off, a large one drives some
// log-variances past the clamp at +-20.
void check_vae_gradients(const VaeConfig& cfg, float scale, const std::string& what, double tolerance = 1e-6) {
  Vae ref(with_impl(cfg, UpdateImpl::kReference)), man(with_impl(cfg, UpdateImpl::kManual));
  std::mt19937_64 g(21);
  ref.pretrain(vae_states(g, cfg, 320, scale), 320, 3);
  const std::string state = ref.save();
  man.load(state);
  const std::vector<float> b = vae_states(g, cfg, 32, scale);
  const std::vector<float> gr = ref.gradients(b, 32), gm = man.gradients(b, 32);
  std::size_t net = 0;
  const double worst = worst_block(gm, gr, vae_nets(cfg), &net);
  EXPECT_LE(worst, tolerance) << what << ": network " << net << " (0: encoder, 1: decoder)";
  std::printf("vae %s: hand-written vs autograd gradient, worst network's relative difference %.2e\n", what.c_str(),
              worst);
  double norm = 0.0;
  for (float x : gr) norm += static_cast<double>(x) * x;
  EXPECT_GT(norm, 1e-6) << what << ": a real gradient";
  expect_bitwise_equal(man.gradients(b, 32), gm, what + " gradients() twice");
  // gradients() changed no parameter, moment or generator: the next steps
  // are those of a copy that never called it.
  for (UpdateImpl impl : {UpdateImpl::kReference, UpdateImpl::kManual}) {
    Vae untouched(with_impl(cfg, impl));
    untouched.load(state);
    Vae& called = impl == UpdateImpl::kReference ? ref : man;
    for (int s = 0; s < 2; ++s) {
      const std::vector<float> x = vae_states(g, cfg, 32, scale);
      EXPECT_EQ(untouched.train_step(x, 32).loss, called.train_step(x, 32).loss) << what << " step " << s;
    }
    expect_bitwise_equal(untouched.weights(), called.weights(), what + " after gradients()");
  }
}

// Tolerance 1e-6 (as for TD3 above; measured 1.3e-7 and 2.3e-7) on
// normalised states, 2e-5 (measured 5.9e-6) on raw states of spread 100:
// there the log-variances reach the clamp, where float's spacing is 2e-6,
// and exp() turns a log-variance's rounding into the same relative
// difference of the gradient. Passing the gradient through the clamp gives
// 20 there; dropping the KL term's gradient, or the sample's, or pairing z
// with another draw, 0.04 to 1.5 in one case or more.
TEST(UpdateImpl, VaeManualGradientsMatchAutograd) {
  check_vae_gradients(vae_config(UpdateImpl::kReference), 2.0f, "paper sizes");
  VaeConfig c = vae_config(UpdateImpl::kReference);
  c.hidden = {24};
  c.latent_dim = 3;
  c.beta = 0.25;
  check_vae_gradients(c, 2.0f, "one layer, beta 0.25");
  c.normalize_input = false;
  check_vae_gradients(c, 100.0f, "raw inputs, clamped log-variances", 2e-5);
}

// 300 updates (10 pre-training epochs of 320 states, then 200 train_step()
// calls): every parameter tensor of both networks within 1e-5 of the
// reference's (||w_manual - w_ref|| <= 1e-5 ||w_ref||), every loss, KL and
// reconstruction error of every step and epoch within 1e-5 of that
// statistic's largest magnitude over the run; a second manual run equal to
// the first bit for bit. Measured: at most 1.2e-7 (tensors) and 1.6e-7
// (statistics) at lr 1e-4 and 1e-3; the breakages listed above give 9e-3 to 30.
TEST(UpdateImpl, VaeManualAndReferenceAgreeAfterManyUpdates) {
  for (const bool paper_rate : {true, false}) {
    VaeConfig cfg = vae_config(UpdateImpl::kReference);
    if (paper_rate) cfg.lr = 1e-4;
    const std::string what = paper_rate ? "lr 1e-4" : "lr 1e-3";
    Vae ref(cfg), man(with_impl(cfg, UpdateImpl::kManual)), again(with_impl(cfg, UpdateImpl::kManual));
    expect_bitwise_equal(ref.weights(), man.weights(), what + " initial");
    std::mt19937_64 g(3);
    const std::vector<float> data = vae_states(g, cfg, 320);
    std::vector<VaeStats> sr = ref.pretrain(data, 320, 10), sm = man.pretrain(data, 320, 10);
    again.pretrain(data, 320, 10);
    for (int s = 0; s < 200; ++s) {
      const std::vector<float> b = vae_states(g, cfg, 32);
      sr.push_back(ref.train_step(b, 32));
      sm.push_back(man.train_step(b, 32));
      again.train_step(b, 32);
    }
    const auto metrics = [](const std::vector<VaeStats>& v) {
      std::vector<Metrics> out;
      for (const VaeStats& x : v) out.push_back({{"loss", x.loss}, {"recon_mse", x.recon_mse}, {"kl", x.kl}});
      return out;
    };
    const double worst_metric = compare_metrics(metrics(sr), metrics(sm), 3, what);
    const std::vector<std::size_t> tensors = vae_tensors(cfg);
    std::size_t t = 0;
    const double worst = worst_block(man.weights(), ref.weights(), tensors, &t);
    EXPECT_LE(worst, 1e-5) << what << ": parameter tensor " << t;
    std::printf("vae %s: manual vs reference after 300 updates, worst tensor %.2e, worst statistic %.2e\n",
                what.c_str(), worst, worst_metric);
    expect_bitwise_equal(again.weights(), man.weights(), what + " manual twice");
    Vae fresh(cfg);
    EXPECT_GT(worst_block(fresh.weights(), ref.weights(), tensors), 1e-3) << what << ": the weights moved";
    // The manual state saves and loads like the others.
    Vae loaded(cfg);
    loaded.load(man.save());
    expect_bitwise_equal(loaded.weights(), man.weights(), what + " saved by manual, loaded by reference");
    const std::vector<float> obs = vae_states(g, cfg, 1);
    const std::vector<float> zr = ref.encode_mean(obs), zm = man.encode_mean(obs);
    for (std::size_t k = 0; k < zr.size(); ++k) EXPECT_NEAR(zr[k], zm[k], 1e-4) << what << " latent " << k;
  }
}

}  // namespace
