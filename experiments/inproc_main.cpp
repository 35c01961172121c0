// airs_inproc: the lockstep loop of env_node serve with the agents' policies
// called in the same process, no DDS. It is the reference the DDS service is
// measured against: the same seed must give byte-identical metrics files,
// and its steps/s is the in-process baseline.
//
//   airs_inproc --config launch/local.yaml --run-dir /tmp/ref --episodes 2
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <CLI/CLI.hpp>
#include <yaml-cpp/yaml.h>

#include "airs/agent/long_policy.hpp"
#include "airs/config/launch_file.hpp"
#include "airs/agent/short_policy.hpp"
#include "airs/env/config.hpp"
#include "airs/env/metrics.hpp"
#include "airs/env/node_config.hpp"
#include "airs/env/scenario.hpp"

namespace {

namespace fs = std::filesystem;
using namespace airs;


// What crosses the wire as float (channel estimates) is rounded the same way here.
Eigen::MatrixXcd as_sent(const Eigen::MatrixXcd& m) { return m.cast<std::complex<float>>().cast<std::complex<double>>(); }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"airs_inproc: the lockstep env/agent loop in one process (reference for the DDS service)"};
  std::string config, run_dir;
  int episodes = -1;
  std::uint32_t actor = 0;
  app.add_option("--config", config, "Launch YAML")->required()->check(CLI::ExistingFile);
  app.add_option("--run-dir", run_dir, "Where metrics/ is written");
  app.add_option("--episodes", episodes, "Episodes (default env_node.episodes)");
  app.add_option("--actor", actor, "Actor id (selects the per-actor seed)");
  CLI11_PARSE(app, argc, argv);
  try {
    env::ScenarioConfig sc_cfg = env::load_scenario_file(config, env::kLaunchFileSections);
    sc_cfg.seed += 1000003ULL * actor;
    const env::Scenario sc(sc_cfg);
    const YAML::Node root = airs::config::resolve_launch_file(config);
    if (episodes < 0) episodes = env::parse_env_node_config(airs::config::child_or_null(root, "env_node")).episodes;
    // The same readers as the agent nodes, so both loops run the same policies.
    auto short_policy =
        agent::make_short_policy(agent::parse_short_policy_config(airs::config::child_or_null(root, "short_agent_node"), sc_cfg.seed), sc);
    auto long_policy =
        agent::make_long_policy(agent::parse_long_policy_config(airs::config::child_or_null(root, "long_agent_node"), sc_cfg.seed), sc);

    env::RunMetrics metrics;
    if (!run_dir.empty()) metrics.open((fs::path(run_dir) / "metrics").string(), actor);
    const env::AirsGrid& grid = sc.config().grid;
    env::State st = sc.initial_state();
    int grid_index = grid.nearest_index(sc.config().airs_initial_position);
    env::set_airs_position(sc, st, grid.position(grid_index));
    env::Outcome out;
    agent::ShortObservation obs;
    agent::ShortDecision dec;
    agent::LongObservation lobs;
    const int J = sc.config().short_per_long, I = sc.config().long_per_episode;
    std::uint64_t steps = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (int e = 0; e < episodes; ++e) {
      Eigen::MatrixXcd g_last = Eigen::MatrixXcd::Zero(sc.ap_antennas(), sc.num_ues());
      double last_long_reward = 0.0;
      for (int i = 0; i < I; ++i) {
        lobs.episode = e;
        lobs.long_index = i;
        lobs.long_step = static_cast<std::uint64_t>(e) * I + i;
        lobs.airs_position = st.airs.position;
        lobs.airs_grid_index = grid_index;
        lobs.g_last = as_sent(g_last);
        lobs.last_long_reward = last_long_reward;
        grid_index = long_policy->act(lobs);
        env::set_airs_position(sc, st, grid.position(grid_index));
        double long_reward = 0.0;
        for (int j = 0; j < J; ++j) {
          st.clock = {e, i, j};
          env::begin_interval(sc, st);
          obs.episode = e;
          obs.long_index = i;
          obs.short_index = j;
          obs.step = (static_cast<std::uint64_t>(e) * I + i) * J + j;
          obs.workload_bits = st.workload_bits;
          obs.prev_rate_bps = st.prev_rate_bps;
          obs.h_as = as_sent(st.ch.h_as);
          obs.h_ua = as_sent(st.ch.h_ua);
          obs.airs_position = st.airs.position;
          obs.airs_grid_index = grid_index;
          short_policy->act(obs, dec);
          env::ShortAction a{dec.offload_ratio, dec.airs_phase};
          env::evaluate(sc, st, a, out);
          metrics.step(st.clock, grid_index, a, out, dec.policy_version);
          long_reward += out.reward;
          g_last = out.g;
          env::advance(sc, st, out);
          ++steps;
        }
        last_long_reward = long_reward;
      }
      metrics.end_episode(e);
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("airs_inproc: %llu steps in %.3f s (%.0f steps/s)\n", static_cast<unsigned long long>(steps), wall, steps / wall);
    if (!run_dir.empty()) std::ofstream(fs::path(run_dir) / "inproc_summary.yaml") << "steps: " << steps << "\nwall_s: " << wall << "\nsteps_per_s: " << steps / wall << "\n";
  } catch (const env::ConfigError& e) {
    std::fprintf(stderr, "airs_inproc: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "airs_inproc: %s\n", e.what());
    return 1;
  }
  return 0;
}
