// Google Benchmark of one TD3 update and one exploring action at the paper's
// sizes (obs 4 = the VAE latent, K = 3, N_A = 128, hidden 128 x 2, batch 64),
// LibTorch on one thread. Moved here from the learning tests, where it was a
// timing dressed as a test; `scripts/measure_training.sh` measures the update
// inside a real training run.
//
//   build/bench/td3_update_bench --benchmark_min_time=2
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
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

void BM_Td3Update(benchmark::State& state) {
  airs::learn::set_torch_threads(1, 1);
  Td3Config cfg;  // the paper's sizes
  Td3 agent(cfg);
  const auto batches = random_batches(cfg, 64, static_cast<std::size_t>(cfg.batch_size), 5);
  std::size_t i = 0;
  for (auto _ : state) {
    auto m = agent.update(batches[i++ % batches.size()]);
    benchmark::DoNotOptimize(m);
  }
  state.counters["checkpoint_bytes"] = static_cast<double>(agent.save().size());
  state.counters["policy_bytes"] = static_cast<double>(agent.save_policy().size());
}
BENCHMARK(BM_Td3Update)->Unit(benchmark::kMillisecond);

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
