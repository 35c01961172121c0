// Time of one TD3 update and one DQN update at the main job's sizes
// (launch/local.yaml: latent + 2K + 3 observations, K = 3, N_A = 128, batch
// 64) for hidden widths 64 and 128, before and after the flat update:
//
//   before        UpdateImpl::kReference, OpenBLAS with its default pool
//                 (one thread per core; what the learner ran until now)
//   flat          kFlat, OpenBLAS's pool (the learner's default now; the
//                 same results, bit for bit)
//   flat+blas1    kFlat, OpenBLAS on one thread (learner.blas_threads: 1;
//                 results differ in the last bits)
//
// The variants run interleaved, in rounds, on identical batches, so drifts
// of the machine's speed hit all of them alike; each round's median per
// variant, then the median over rounds, is reported.
//
//   update_bench [--config launch/local.yaml] [--rounds 7] [--updates 150]
#include <dlfcn.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "airs/env/config.hpp"
#include "airs/env/scenario.hpp"
#include "airs/learn/learning.hpp"
#include "airs/learn/rl.hpp"

namespace {

using namespace airs::learn;
using Clock = std::chrono::steady_clock;

int blas_default_threads() {
  using GetThreads = int (*)();
  auto f = reinterpret_cast<GetThreads>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  return f ? f() : 1;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

struct Variant {
  const char* name;
  UpdateImpl impl;
  bool blas_default;
};

std::vector<float> normal_vec(std::mt19937_64& g, std::size_t n) {
  std::normal_distribution<float> d;
  std::vector<float> v(n);
  for (float& x : v) x = d(g);
  return v;
}

ContinuousBatch td3_batch(std::mt19937_64& g, const Td3Config& c) {
  const auto B = static_cast<std::size_t>(c.batch_size);
  ContinuousBatch b;
  b.size = B;
  b.obs = normal_vec(g, B * static_cast<std::size_t>(c.obs_dim));
  b.next_obs = normal_vec(g, B * static_cast<std::size_t>(c.obs_dim));
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (std::size_t i = 0; i < B; ++i) {
    for (int k = 0; k < c.num_ratios; ++k) b.action.push_back(u(g));
    for (int k = 0; k < c.num_phases; ++k) b.action.push_back(6.28f * u(g));
    b.reward.push_back(u(g) - 0.5f);
    b.done.push_back(0.0f);
  }
  return b;
}

DiscreteBatch dqn_batch(std::mt19937_64& g, const DqnConfig& c) {
  const auto B = static_cast<std::size_t>(c.batch_size);
  DiscreteBatch b;
  b.size = B;
  b.obs = normal_vec(g, B * static_cast<std::size_t>(c.obs_dim));
  b.next_obs = normal_vec(g, B * static_cast<std::size_t>(c.obs_dim));
  for (std::size_t i = 0; i < B; ++i) {
    b.action.push_back(static_cast<std::int64_t>(g() % static_cast<std::uint64_t>(c.num_actions)));
    b.reward.push_back(normal_vec(g, 1)[0]);
    b.done.push_back(0.0f);
  }
  return b;
}

// Median ms of `n` calls of f(i) after 10 untimed ones.
template <typename F>
double time_ms(int n, F&& f) {
  for (int i = 0; i < 10; ++i) f(i);
  std::vector<double> ms;
  for (int i = 0; i < n; ++i) {
    const auto t0 = Clock::now();
    f(i);
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  return median(ms);
}

}  // namespace

int main(int argc, char** argv) {
  std::string config = "launch/local.yaml";
  int rounds = 7, updates = 150;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    if (k == "--config") config = argv[i + 1];
    else if (k == "--rounds") rounds = std::stoi(argv[i + 1]);
    else if (k == "--updates") updates = std::stoi(argv[i + 1]);
    else {
      std::fprintf(stderr, "usage: update_bench [--config FILE] [--rounds N] [--updates N]\n");
      return 2;
    }
  }
  const int blas_threads = blas_default_threads();
  set_torch_threads(1, 1);  // ATen on one thread, as the learner
  const airs::env::Scenario sc(airs::env::load_scenario_file(config, airs::env::kLaunchFileSections));
  const LearningConfig base = parse_learning_config(YAML::LoadFile(config)["learning"], sc);
  const std::vector<Variant> variants = {{"before", UpdateImpl::kReference, true},
                                         {"flat", UpdateImpl::kFlat, true},
                                         {"flat+blas1", UpdateImpl::kFlat, false}};
  const std::vector<int> widths = {64, 128};

  // Identical batches for every variant.
  std::mt19937_64 g(1);
  const int n_batches = updates + 10;
  std::vector<ContinuousBatch> tb;
  std::vector<DiscreteBatch> db;
  for (int i = 0; i < n_batches; ++i) tb.push_back(td3_batch(g, base.td3));
  for (int i = 0; i < n_batches; ++i) db.push_back(dqn_batch(g, base.dqn));

  std::map<std::string, std::vector<double>> td3_ms, dqn_ms;  // key: width/variant
  for (int r = 0; r < rounds; ++r) {
    for (int h : widths) {
      for (const Variant& v : variants) {
        set_blas_threads(v.blas_default ? blas_threads : 1);
        Td3Config tc = base.td3;
        tc.actor_hidden = tc.critic_hidden = {h, h};
        tc.update_impl = v.impl;
        Td3 td3(tc);
        DqnConfig qc = base.dqn;
        qc.hidden = {2 * h, 2 * h};  // the main job's DQN is 128 wide next to a TD3 of 64
        qc.update_impl = v.impl;
        Dqn dqn(qc);
        const std::string key = std::to_string(h) + "/" + v.name;
        td3_ms[key].push_back(time_ms(updates, [&](int i) { td3.update(tb[static_cast<std::size_t>(i)]); }));
        dqn_ms[key].push_back(time_ms(updates, [&](int i) { dqn.update(db[static_cast<std::size_t>(i)]); }));
      }
    }
    std::fprintf(stderr, "update_bench: round %d/%d\n", r + 1, rounds);
  }
  std::printf("| hidden (TD3; DQN twice as wide) | variant | TD3 update ms | vs before | DQN update ms | vs before |\n");
  std::printf("|---|---|---|---|---|---|\n");
  for (int h : widths) {
    const double t0 = median(td3_ms[std::to_string(h) + "/before"]), d0 = median(dqn_ms[std::to_string(h) + "/before"]);
    for (const Variant& v : variants) {
      const std::string key = std::to_string(h) + "/" + v.name;
      const double t = median(td3_ms[key]), d = median(dqn_ms[key]);
      std::printf("| %d | %s | %.3f | %.2fx | %.3f | %.2fx |\n", h, v.name, t, t / t0, d, d / d0);
    }
  }
  std::printf("\nOpenBLAS default threads: %d; %d rounds of %d timed updates per variant (medians of medians).\n",
              blas_threads, rounds, updates);
  return 0;
}
