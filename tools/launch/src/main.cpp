// airs_launch: starts the node set of a launch YAML on this host and runs it
// to the end (launcher.hpp).
//
//   airs_launch launch/local.yaml --episodes 1
#include <spdlog/cfg/env.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>

#include "help.hpp"
#include "launcher.hpp"

using airs::launch::kExitFailed;
using airs::launch::kExitUsage;
using airs::launch::Cli;
using airs::launch::kLaunchDescription;
using airs::launch::kLaunchFooter;
using airs::launch::Launcher;

int main(int argc, char** argv) {
  auto log = std::make_shared<spdlog::logger>("airs_launch", std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  log->set_pattern("[%H:%M:%S.%e] [%n] [%^%l%$] %v");
  spdlog::register_logger(log);
  spdlog::cfg::load_env_levels();
  log->flush_on(spdlog::level::info);

  Cli cli;
  CLI::App app{kLaunchDescription};
  app.footer(kLaunchFooter);
  app.add_option("launch_file", cli.launch_file, "Launch YAML (e.g. launch/local.yaml)")->required()->check(CLI::ExistingFile);
  app.add_option("--run-dir", cli.run_dir, "Run directory (default <runs_dir>/<UTC time>_<launch file stem>); must be new or empty");
  CLI::Option* episodes = app.add_option("--episodes", "Episodes per actor (overrides launcher.episodes and env_node.episodes)")
                              ->check(CLI::PositiveNumber);
  CLI::Option* actors = app.add_option("--actors", "Number of actors (overrides launcher.actors)")->check(CLI::Range(1, 256));
  CLI::Option* domain = app.add_option("--domain", "DDS domain id (overrides launcher.domain)")->check(CLI::Range(0, 232));
  CLI::Option* mode = app.add_option("--mode", "lockstep or async (overrides launcher.mode and env_node.mode)")
                          ->check(CLI::IsMember({"lockstep", "async"}));
  app.add_flag("--quiet", cli.quiet, "No progress line");
  app.add_flag("--resume", cli.resume,
               "Continue the run in --run-dir from its learner checkpoint (checkpoints/learner.yaml): env_node starts at the "
               "next episode, the learner loads its state; give the total --episodes. Refused (exit 2) unless the "
               "checkpoint verifies and is of the same run (RESUME below)");
  app.add_flag("--dry-run", cli.dry_run, "Write the run directory's config.yaml, print the node commands, start nothing");
  app.add_option("--build-dir", cli.build_dir, "Where node executables are built (default: the build tree of airs_launch)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kExitUsage;
  }
  if (cli.resume && cli.run_dir.empty()) {
    log->error("--resume needs --run-dir");
    return kExitUsage;
  }
  if (episodes->count() > 0) cli.overrides.episodes = episodes->as<int>();
  if (actors->count() > 0) cli.overrides.actors = actors->as<int>();
  if (domain->count() > 0) cli.overrides.domain = domain->as<int>();
  if (mode->count() > 0) cli.overrides.mode = mode->as<std::string>();
  try {
    return Launcher(std::move(cli), log).run();
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return kExitFailed;
  }
}
