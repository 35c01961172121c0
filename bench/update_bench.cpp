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
// The variants run interleaved, one update of each in turn, on identical
// batches, so drifts of the machine's speed hit all of them alike; the median
// over every timed update of a variant is reported.
//
//   update_bench [--config launch/local.yaml] [--rounds 2] [--updates 300]
#include <dlfcn.h>
#include <time.h>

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

}  // namespace

int main(int argc, char** argv) {
  std::string config = "launch/local.yaml";
  int rounds = 2, updates = 300;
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

  // Round-robin over the variants, one update at a time, so that every
  // variant sees the same moments of a shared machine's load.
  // Wall time, and the CPU time of the whole process (every OpenBLAS thread,
  // spinning included), which a loaded machine disturbs much less.
  std::map<std::string, std::vector<double>> td3_ms, dqn_ms, td3_cpu, dqn_cpu;  // key: width/variant
  auto cpu_ms = [] {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
  };
  auto timed = [&](auto&& f, std::vector<double>* wall, std::vector<double>* cpu) {
    const double c0 = cpu_ms();
    const auto t0 = Clock::now();
    f();
    const double w = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    const double c = cpu_ms() - c0;
    if (wall != nullptr) {
      wall->push_back(w);
      cpu->push_back(c);
    }
  };
  for (int r = 0; r < rounds; ++r) {
    for (int h : widths) {
      std::vector<Td3> td3s;
      std::vector<Dqn> dqns;
      for (const Variant& v : variants) {
        Td3Config tc = base.td3;
        tc.actor_hidden = tc.critic_hidden = {h, h};
        tc.update_impl = v.impl;
        td3s.emplace_back(tc);
        DqnConfig qc = base.dqn;
        qc.hidden = {2 * h, 2 * h};  // the main job's DQN is 128 wide next to a TD3 of 64
        qc.update_impl = v.impl;
        dqns.emplace_back(qc);
      }
      for (int i = 0; i < n_batches; ++i) {
        for (std::size_t k = 0; k < variants.size(); ++k) {
          set_blas_threads(variants[k].blas_default ? blas_threads : 1);
          const std::string key = std::to_string(h) + "/" + variants[k].name;
          const auto j = static_cast<std::size_t>(i);
          const bool keep = i >= 10;  // the first updates allocate
          timed([&] { td3s[k].update(tb[j]); }, keep ? &td3_ms[key] : nullptr, &td3_cpu[key]);
          timed([&] { dqns[k].update(db[j]); }, keep ? &dqn_ms[key] : nullptr, &dqn_cpu[key]);
        }
      }
    }
    std::fprintf(stderr, "update_bench: round %d/%d\n", r + 1, rounds);
  }
  set_blas_threads(blas_threads);

  std::printf("| hidden (TD3; DQN twice as wide) | variant | TD3 update ms (wall) | TD3 CPU ms | CPU vs before "
              "| DQN update ms (wall) | DQN CPU ms | CPU vs before |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (int h : widths) {
    const std::string b = std::to_string(h) + "/before";
    const double t0 = median(td3_cpu[b]), d0 = median(dqn_cpu[b]);
    for (const Variant& v : variants) {
      const std::string key = std::to_string(h) + "/" + v.name;
      const double tc = median(td3_cpu[key]), dc = median(dqn_cpu[key]);
      std::printf("| %d | %s | %.3f | %.3f | %.2fx | %.3f | %.3f | %.2fx |\n", h, v.name, median(td3_ms[key]), tc,
                  tc / t0, median(dqn_ms[key]), dc, dc / d0);
    }
  }
  std::printf("\nOpenBLAS default threads: %d; %d round(s) of %d timed updates per variant, interleaved one by one "
              "(medians).\n", blas_threads, rounds, updates);
  return 0;
}
