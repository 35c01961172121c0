// env_node: the jammed-channel environment.
//
//   env_node dump --config launch/paper.yaml --seed 7 --theta optimized
//   env_node serve --config launch/local.yaml --actor 0 --run-dir runs/x
//
// dump prints one short interval as JSON (schema airs-mec-step/1); serve runs
// the environment behind the DDS topics of docs/topics.md.
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>
#include <spdlog/cfg/env.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "airs/dds/node.hpp"
#include "airs/env/config.hpp"
#include "airs/env/dump.hpp"
#include "airs/env/optimizer.hpp"
#include "airs/env/random.hpp"
#include "airs/env/scenario.hpp"
#include "serve.hpp"

namespace {

using namespace airs::env;


struct DumpOptions {
  std::string config;
  std::uint64_t seed = 0;
  bool seed_set = false;
  std::string airs;
  std::string theta = "optimized";
  double ratio = -1.0;
  std::uint64_t step = 0;
  int indent = 1;
};

Vec3 parse_position(const std::string& text) {
  std::stringstream ss(text);
  Vec3 p;
  char c1 = 0, c2 = 0;
  if (!(ss >> p.x() >> c1 >> p.y() >> c2 >> p.z()) || c1 != ',' || c2 != ',' || !(ss >> std::ws).eof()) {
    throw ConfigError("--airs: expected X,Y,Z in metres (got '" + text + "')");
  }
  return p;
}

int run_dump(const DumpOptions& o) {
  ScenarioConfig cfg = load_scenario_file(o.config, kLaunchFileSections);
  if (o.seed_set) cfg.seed = o.seed;
  const Scenario sc(cfg);
  State st = sc.initial_state();
  if (!o.airs.empty()) {
    const Vec3 p = parse_position(o.airs);
    if (!sc.config().grid.contains(p)) {
      throw ConfigError("--airs: position " + o.airs + " lies outside the AIRS grid");
    }
    set_airs_position(sc, st, p);
  }
  const std::uint64_t per_episode =
      static_cast<std::uint64_t>(cfg.short_per_long) * static_cast<std::uint64_t>(cfg.long_per_episode);
  st.clock.episode = static_cast<int>(o.step / per_episode);
  st.clock.long_index = static_cast<int>((o.step % per_episode) / static_cast<std::uint64_t>(cfg.short_per_long));
  st.clock.short_index = static_cast<int>(o.step % static_cast<std::uint64_t>(cfg.short_per_long));
  begin_interval(sc, st);

  ShortAction a;
  if (o.theta == "optimized") {
    a = model_based_action(sc, st);
  } else {
    a.airs_phase = Eigen::VectorXd::Zero(sc.airs_elements());
    if (o.theta == "random") {
      Rng rng = make_stream(cfg.seed, Stream::kAction, o.step);
      for (Eigen::Index n = 0; n < a.airs_phase.size(); ++n) a.airs_phase[n] = rng.uniform(0.0, 2.0 * M_PI);
    }
    a.offload_ratio = Eigen::VectorXd::Zero(sc.num_ues());
    Outcome tmp;
    evaluate(sc, st, a, tmp);
    for (int k = 0; k < sc.num_ues(); ++k) {
      a.offload_ratio[k] = optimal_offload_ratio(sc.task(k), st.workload_bits[k], tmp.rate_bps[k]);
    }
  }
  if (o.ratio >= 0.0) a.offload_ratio.setConstant(o.ratio);
  Outcome out;
  evaluate(sc, st, a, out);
  std::cout << dump_interval(sc, st, a, out).dump(o.indent) << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  auto log = spdlog::stderr_color_mt("env_node");
  spdlog::set_pattern("[%H:%M:%S.%e] [%n] [%^%l%$] %v");
  spdlog::cfg::load_env_levels();

  CLI::App app{"env_node: the jammed-channel environment (K UEs, an M-antenna ZF AP, a DISCO IRS jammer and an aerial IRS)"};
  app.require_subcommand(1);

  DumpOptions dump;
  CLI::App* dump_cmd = app.add_subcommand("dump", "Print one short interval as JSON (schema airs-mec-step/1)");
  dump_cmd->add_option("--config", dump.config, "Launch YAML with a scenario: section")->required()->check(CLI::ExistingFile);
  CLI::Option* seed_opt = dump_cmd->add_option("--seed", dump.seed, "Seed (overrides scenario.seed)");
  dump_cmd->add_option("--airs", dump.airs, "AIRS position X,Y,Z in metres (default scenario.airs.initial_position_m)");
  dump_cmd->add_option("--theta", dump.theta, "AIRS phases: zero, random or optimized")
      ->check(CLI::IsMember({"zero", "random", "optimized"}));
  dump_cmd->add_option("--ratio", dump.ratio, "Offloading ratio for every UE (default: the optimal ratio per UE)")
      ->check(CLI::Range(0.0, 1.0));
  dump_cmd->add_option("--step", dump.step, "Global short-interval index to draw (default 0)");
  dump_cmd->add_option("--indent", dump.indent, "JSON indentation (-1 for one line)");

  airs::env_node::ServeOptions serve;
  CLI::App* serve_cmd = app.add_subcommand("serve", "Serve the environment over DDS (docs/topics.md)");
  airs::dds::add_node_options(*serve_cmd, serve.cli);
  serve_cmd->add_option("--episodes", serve.episodes, "Episodes to run (overrides env_node.episodes)")->check(CLI::PositiveNumber);
  serve_cmd->add_option("--start-episode", serve.start_episode,
                        "Resume: start at this episode (sequence numbers, policy versions and metrics files continue)")
      ->check(CLI::NonNegativeNumber);
  CLI::Option* serve_seed = serve_cmd->add_option("--seed", serve.seed, "Seed (overrides scenario.seed)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);  // prints help or the usage error
    return rc == 0 ? 0 : 2;
  }
  dump.seed_set = seed_opt->count() > 0;
  serve.seed_set = serve_seed->count() > 0;
  try {
    if (*dump_cmd) return run_dump(dump);
    if (*serve_cmd) {
      airs::dds::install_shutdown_handlers();
      return airs::env_node::run_serve(serve);
    }
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return airs::dds::exit_code_for(e);  // 2 a bad configuration, 3 unusable run state (not restarted)
  }
  return 0;
}
