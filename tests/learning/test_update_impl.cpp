// The two update implementations of airs::rl (UpdateImpl: one flat buffer per
// network set, or torch::optim::Adam over separate tensors) give the same
// parameters, bit for bit, after many updates of every algorithm (TD3, DDPG,
// DQN with gradient clipping and target copies, the VAE), the same metrics at
// every update, and load each other's saved states. Tolerance: none (the flat
// implementation runs the same elementwise ATen kernels over a longer range).
#include <gtest/gtest.h>

#include <cstring>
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

ContinuousBatch continuous_batch(std::mt19937_64& g, const Td3Config& c, std::size_t n) {
  ContinuousBatch b;
  b.size = n;
  b.obs = normal_vec(g, n * static_cast<std::size_t>(c.obs_dim));
  b.next_obs = normal_vec(g, n * static_cast<std::size_t>(c.obs_dim));
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < c.num_ratios; ++k) b.action.push_back(u(g));
    for (int k = 0; k < c.num_phases; ++k) b.action.push_back(6.28f * u(g));
    b.reward.push_back(u(g) - 0.5f);
    b.done.push_back(i % 17 == 0 ? 1.0f : 0.0f);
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
  auto cfg = [](UpdateImpl impl) {
    DqnConfig c;
    c.obs_dim = 6;
    c.num_actions = 50;
    c.hidden = {32, 32};
    c.lr = 1e-3;
    c.max_grad_norm = 0.5;  // clips most steps
    c.target_period = 7;
    c.seed = 5;
    c.update_impl = impl;
    return c;
  };
  for (DqnLoss loss : {DqnLoss::kHuber, DqnLoss::kMse}) {
    DqnConfig rc = cfg(UpdateImpl::kReference), fc = cfg(UpdateImpl::kFlat);
    rc.loss = fc.loss = loss;
    rc.double_dqn = fc.double_dqn = loss == DqnLoss::kMse;
    Dqn ref(rc), flat(fc);
    std::mt19937_64 g(9);
    run_both(ref, flat, 400, [&] {
      DiscreteBatch b;
      b.size = 32;
      b.obs = normal_vec(g, 32 * 6);
      b.next_obs = normal_vec(g, 32 * 6);
      for (int i = 0; i < 32; ++i) {
        b.action.push_back(static_cast<std::int64_t>(g() % 50));
        b.reward.push_back(normal_vec(g, 1, 3.0f)[0]);
        b.done.push_back(i % 9 == 0 ? 1.0f : 0.0f);
      }
      return b;
    }, loss == DqnLoss::kHuber ? "dqn huber" : "double dqn mse");
  }
}

TEST(UpdateImpl, VaeFlatAndReferenceGiveIdenticalParameters) {
  auto cfg = [](UpdateImpl impl) {
    VaeConfig c;
    c.input_dim = 40;
    c.lr = 1e-3;
    c.batch_size = 32;
    c.seed = 4;
    c.update_impl = impl;
    return c;
  };
  Vae ref(cfg(UpdateImpl::kReference)), flat(cfg(UpdateImpl::kFlat));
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

}  // namespace
