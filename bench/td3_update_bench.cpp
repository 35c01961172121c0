// Google Benchmark of one TD3 update, one DQN update (BM_DqnUpdate) and one
// VAE step (BM_VaeUpdate) per update implementation (UpdateImpl) at the main job's sizes (launch/local.yaml: obs 13 = latent 4 + 2 K + 3,
// K = 3, N_A = 128, batch 64) for hidden widths 64 and 128, and of one
// exploring action at the paper's sizes. LibTorch on one thread. Variants:
//
//   reference    torch::optim::Adam per tensor, OpenBLAS on one thread
//   flat         one buffer per network set, OpenBLAS on one thread
//                (learner.blas_threads: 1)
//   flat+pool    flat with OpenBLAS's own pool (learner.blas_threads: 0,
//                launch/local.yaml's setting)
//   manual       hand-written passes on Eigen, no BLAS, no autograd
//
// Interleaved and summarised by medians over repetitions:
//
//   build/bench/td3_update_bench --benchmark_filter=Td3Update
//     --benchmark_repetitions=9 --benchmark_enable_random_interleaving=true
//     --benchmark_report_aggregates_only=true --benchmark_min_time=0.3
//
// (one command line). Counters: the size of a checkpoint and of a policy,
// and the OpenBLAS threads the variant ran with.
//
// Time is wall time; CPU is the calling thread's only (not OpenBLAS's pool).
// Moved here from the learning tests, where it was a timing dressed as a
// test; `scripts/measure_training.sh` measures the update inside a real
// training run.
#include <benchmark/benchmark.h>

#include <dlfcn.h>

#include <cmath>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "airs/learn/rl.hpp"

namespace {

using airs::learn::ContinuousBatch;
using airs::learn::Td3;
using airs::learn::Td3Config;

constexpr double kTwoPi = 6.28318530717958647692;

// `count` batches of `size` random transitions (ratios in [0, 1], phases in [0, 2 pi)).
std::vector<ContinuousBatch> random_batches(const Td3Config& cfg, std::size_t count, std::size_t size, std::uint64_t seed) {
  std::mt19937_64 gen(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const auto k = static_cast<std::size_t>(cfg.num_ratios), na = static_cast<std::size_t>(cfg.num_phases);
  const auto od = static_cast<std::size_t>(cfg.obs_dim);
  std::vector<ContinuousBatch> out(count);
  for (auto& b : out) {
    b.size = size;
    for (std::size_t i = 0; i < size; ++i) {
      for (std::size_t j = 0; j < od; ++j) b.obs.push_back(normal(gen));
      for (std::size_t j = 0; j < od; ++j) b.next_obs.push_back(normal(gen));
      for (std::size_t j = 0; j < k + na; ++j) {
        b.action.push_back(j < k ? unit(gen) : static_cast<float>(kTwoPi) * unit(gen));
      }
      b.reward.push_back(normal(gen));
      b.done.push_back(0.0f);
    }
  }
  return out;
}

// OpenBLAS's own thread count, read before any benchmark changes it.
int read_blas_threads() {
  using GetThreads = int (*)();
  auto f = reinterpret_cast<GetThreads>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  return f ? f() : 1;
}
const int kBlasPool = read_blas_threads();
int blas_pool_threads() { return kBlasPool; }

// The learner keeps its heap between updates (keep_heap_for_updates); set
// AIRS_BENCH_GLIBC_HEAP=1 to time glibc's default trimming instead (the
// setting holds for the rest of the process once made).
const bool kKeepHeap = [] {
  const char* v = std::getenv("AIRS_BENCH_GLIBC_HEAP");
  return v == nullptr || std::string(v) != "1";
}();

struct Variant {
  const char* name;
  airs::learn::UpdateImpl impl;
  bool blas_pool;
};
const Variant kVariants[] = {{"reference", airs::learn::UpdateImpl::kReference, false},
                             {"flat", airs::learn::UpdateImpl::kFlat, false},
                             {"flat+pool", airs::learn::UpdateImpl::kFlat, true},
                             {"manual", airs::learn::UpdateImpl::kManual, false}};

// state.range(0): variant; state.range(1): hidden width (actor and critics, two layers).
void BM_Td3Update(benchmark::State& state) {
  const Variant& v = kVariants[state.range(0)];
  const int hidden = static_cast<int>(state.range(1));
  state.SetLabel(std::string(v.name) + " h" + std::to_string(hidden));
  airs::learn::set_torch_threads(1, 1);
  airs::learn::set_blas_threads(v.blas_pool ? blas_pool_threads() : 1);
  if (kKeepHeap) airs::learn::keep_heap_for_updates();
  Td3Config cfg;
  cfg.obs_dim = 13;
  cfg.actor_hidden = cfg.critic_hidden = {hidden, hidden};
  cfg.update_impl = v.impl;
  Td3 agent(cfg);
  const auto batches = random_batches(cfg, 64, static_cast<std::size_t>(cfg.batch_size), 5);
  for (int i = 0; i < 4; ++i) agent.update(batches[static_cast<std::size_t>(i)]);  // first allocations
  std::size_t i = 0;
  for (auto _ : state) {
    auto m = agent.update(batches[i++ % batches.size()]);
    benchmark::DoNotOptimize(m);
  }
  state.counters["checkpoint_bytes"] = static_cast<double>(agent.save().size());
  state.counters["policy_bytes"] = static_cast<double>(agent.save_policy().size());
  state.counters["blas_threads"] = v.blas_pool ? blas_pool_threads() : 1;
  airs::learn::set_blas_threads(blas_pool_threads());
}
BENCHMARK(BM_Td3Update)
    ->ArgsProduct({{0, 1, 2, 3}, {64, 128}})
    ->ArgNames({"impl", "hidden"})
    ->Unit(benchmark::kMillisecond);

// One DQN update at the main job's sizes (launch/local.yaml: obs 76 = 3 +
// 2 M K + 1 with M = 12, K = 3; 847 grid positions = 11 x 11 x 7; hidden 128,
// 128; batch 64; Huber loss). state.range(0): variant; state.range(1): 0 the
// grid head (the paper's), 1 the branching head.
void BM_DqnUpdate(benchmark::State& state) {
  const Variant& v = kVariants[state.range(0)];
  const bool branching = state.range(1) == 1;
  state.SetLabel(std::string(v.name) + (branching ? " branching" : " grid"));
  airs::learn::set_torch_threads(1, 1);
  airs::learn::set_blas_threads(v.blas_pool ? blas_pool_threads() : 1);
  if (kKeepHeap) airs::learn::keep_heap_for_updates();
  airs::learn::DqnConfig cfg;
  cfg.obs_dim = 76;
  cfg.num_actions = 847;
  cfg.axes = {11, 11, 7};
  if (branching) cfg.action_space = airs::learn::DqnActionSpace::kBranching;
  cfg.update_impl = v.impl;
  airs::learn::Dqn agent(cfg);
  std::mt19937_64 gen(6);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::vector<airs::learn::DiscreteBatch> batches(64);
  for (auto& b : batches) {
    b.size = static_cast<std::size_t>(cfg.batch_size);
    for (std::size_t i = 0; i < b.size; ++i) {
      for (int j = 0; j < cfg.obs_dim; ++j) b.obs.push_back(normal(gen));
      for (int j = 0; j < cfg.obs_dim; ++j) b.next_obs.push_back(normal(gen));
      b.action.push_back(static_cast<std::int64_t>(gen() % 847));
      b.reward.push_back(normal(gen));
      b.done.push_back(0.0f);
    }
  }
  for (int i = 0; i < 4; ++i) agent.update(batches[static_cast<std::size_t>(i)]);  // first allocations
  std::size_t i = 0;
  for (auto _ : state) {
    auto m = agent.update(batches[i++ % batches.size()]);
    benchmark::DoNotOptimize(m);
  }
  state.counters["blas_threads"] = v.blas_pool ? blas_pool_threads() : 1;
  airs::learn::set_blas_threads(blas_pool_threads());
}
BENCHMARK(BM_DqnUpdate)
    ->ArgsProduct({{0, 1, 2, 3}, {0, 1}})
    ->ArgNames({"impl", "branching"})
    ->Unit(benchmark::kMillisecond);

// One VAE step (Vae::train_step, the learner's pre-training and
// learning.td3vae.freeze_encoder: false) at the main job's sizes
// (launch/local.yaml: S_in = 3849 = K + 2 N_A M + 2 N_A K + K + 3 with K = 3,
// M = 12, N_A = 128; hidden 16, 8; latent 4; batch 64), the normaliser fitted
// first. state.range(0): variant (reference, flat, manual; no BLAS pool).
void BM_VaeUpdate(benchmark::State& state) {
  const Variant& v = kVariants[state.range(0)];
  state.SetLabel(v.name);
  airs::learn::set_torch_threads(1, 1);
  airs::learn::set_blas_threads(1);
  if (kKeepHeap) airs::learn::keep_heap_for_updates();
  airs::learn::VaeConfig cfg;
  cfg.input_dim = 3849;
  cfg.update_impl = v.impl;
  airs::learn::Vae vae(cfg);
  const auto rows = static_cast<std::size_t>(cfg.batch_size), dim = static_cast<std::size_t>(cfg.input_dim);
  std::mt19937_64 gen(7);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::vector<std::vector<float>> batches(16, std::vector<float>(rows * dim));
  for (auto& b : batches)
    for (float& x : b) x = normal(gen);
  vae.pretrain(batches[0], rows, 0);  // the normaliser only
  for (int i = 0; i < 4; ++i) vae.train_step(batches[static_cast<std::size_t>(i)], rows);  // first allocations
  std::size_t i = 0;
  for (auto _ : state) {
    auto s = vae.train_step(batches[i++ % batches.size()], rows);
    benchmark::DoNotOptimize(s);
  }
  airs::learn::set_blas_threads(blas_pool_threads());
}
BENCHMARK(BM_VaeUpdate)->ArgsProduct({{0, 1, 3}})->ArgNames({"impl"})->Unit(benchmark::kMillisecond);

void BM_Td3ActExploring(benchmark::State& state) {
  airs::learn::set_torch_threads(1, 1);
  Td3 agent{Td3Config{}};
  std::mt19937_64 gen(4);
  std::normal_distribution<double> normal(0.0, 1.0);
  const std::vector<float> obs{0.1f, 0.2f, 0.3f, 0.4f};
  for (auto _ : state) {
    auto a = agent.act(obs, true, [&] { return normal(gen); });
    benchmark::DoNotOptimize(a);
  }
}
BENCHMARK(BM_Td3ActExploring)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
