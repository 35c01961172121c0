// fake_node: a stand-in that follows the node contract airs_launch relies on
// (the options of add_node_options, a heartbeat, "ready" once the run-control
// reader is matched, RUN_START / RUN_STOP), so the launcher's system tests do
// not depend on the real agents and learner. Misbehaviours are switched on
// from the command line.
//
//   fake_node [serve] --config C --run-dir R --domain D --run-id I [--actor A] [--actors N]
//             [--profiles X] [--wait-start] --name env_node --role env|peer
//             [--step-ms 2] [--fail-after-start CODE] [--full-disk-after-start] [--ignore-stop]
//             [--ignore-term] [--never-ready]
//
// role env: publishes one StepOutcome per short interval (episodes from
// env_node.episodes, I and J from scenario.clock of the config), then exits 0.
// role peer: waits for RUN_STOP, then exits 0.
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>
#include <yaml-cpp/yaml.h>

#include "airs/dds/node.hpp"
#include "airs/state/files.hpp"

namespace {

int read_int(const YAML::Node& root, const char* section, const char* key, int fallback) {
  if (!root[section].IsDefined() || !root[section].IsMap() || !root[section][key].IsDefined()) return fallback;
  return root[section][key].as<int>();
}

}  // namespace

int main(int argc, char** argv) {
  namespace dds = airs::dds;
  dds::NodeCli cli;
  std::string name = "env_node", role = "peer", subcommand;
  int actors = 1, step_ms = 2, fail_after_start = -1;
  bool ignore_stop = false, ignore_term = false, never_ready = false, full_disk = false;
  CLI::App app{"fake_node: a scriptable stand-in for an AIRS node (launcher tests)"};
  app.add_option("subcommand", subcommand, "Ignored (env_node takes 'serve')");
  dds::add_node_options(app, cli);
  app.add_option("--actors", actors, "Ignored (the learner takes it)");
  app.add_option("--name", name, "Node name in the heartbeat");
  app.add_option("--role", role, "env (publish outcomes, then exit 0) or peer (wait for RUN_STOP)")
      ->check(CLI::IsMember({"env", "peer"}));
  app.add_option("--step-ms", step_ms, "Milliseconds per short interval (role env)");
  app.add_option("--fail-after-start", fail_after_start, "Exit with this code right after RUN_START");
  app.add_flag("--full-disk-after-start", full_disk,
               "Right after RUN_START write run state to /dev/full and exit as a node does on that error");
  app.add_flag("--ignore-stop", ignore_stop, "Ignore RUN_STOP");
  app.add_flag("--ignore-term", ignore_term, "Ignore SIGTERM and SIGINT");
  app.add_flag("--never-ready", never_ready, "Stay in state 'starting'");
  bool fail_and_hang = false;
  app.add_flag("--fail-and-hang-after-start", fail_and_hang,
               "Report state 'failed' after RUN_START, then hang ignoring SIGTERM (a process held by a deadlock)");
  CLI11_PARSE(app, argc, argv);

  if (ignore_term) {
    ::signal(SIGTERM, SIG_IGN);
    ::signal(SIGINT, SIG_IGN);
  } else {
    dds::install_shutdown_handlers();
  }
  const YAML::Node root = YAML::LoadFile(cli.config);
  const int episodes = read_int(root, "env_node", "episodes", 2);
  const YAML::Node scenario = root["scenario"];
  int j_len = 10, i_len = 10;
  if (scenario.IsDefined() && scenario["clock"].IsDefined()) {
    j_len = read_int(scenario, "clock", "short_per_long", 10);
    i_len = read_int(scenario, "clock", "long_per_episode", 10);
  }
  std::fprintf(stderr, "fake_node %s actor %u: pid %d, role %s, %d episodes of %d x %d\n", name.c_str(), cli.actor,
               static_cast<int>(::getpid()), role.c_str(), episodes, i_len, j_len);

  dds::NodeCounters counters;
  if (!cli.run_dir.empty()) {  // the niceness it was started with (launcher.nodes[].nice)
    std::ofstream(cli.run_dir + "/fake_" + name + "_" + std::to_string(cli.actor) + ".nice") << ::getpriority(PRIO_PROCESS, 0) << "\n";
  }
  auto part = dds::make_participant(cli, "fake_" + name, dds::partition_of(cli.actor));
  dds::HeartbeatPublisher heartbeat(*part, name, cli.run_id, cli.actor, counters);
  dds::RunControlListener control(*part, cli.run_id, name);
  std::unique_ptr<dds::Writer<airs::msg::StepOutcome, airs::msg::StepOutcomePubSubType>> outcomes;
  if (role == "env") {
    outcomes = std::make_unique<dds::Writer<airs::msg::StepOutcome, airs::msg::StepOutcomePubSubType>>(
        *part, dds::Channel::kData, dds::kStepOutcomeTopic, dds::kReliableProfile);
  }
  const auto alive = [&] { return ignore_term || !dds::shutdown_requested(); };

  while (alive() && (never_ready || control.matched() < 1)) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (!alive()) return 0;
  counters.state.store(dds::kReady);
  std::fprintf(stderr, "ready\n");
  while (alive() && !control.started() && !(control.stopped() && !ignore_stop)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (!alive() || !control.started()) return 0;
  counters.state.store(dds::kRunning);
  std::fprintf(stderr, "running\n");
  if (fail_and_hang) {
    ::signal(SIGTERM, SIG_IGN);
    ::signal(SIGINT, SIG_IGN);
    counters.state.store(dds::kFailed);
    heartbeat.publish_now();
    std::fprintf(stderr, "failed, hanging\n");
    while (true) std::this_thread::sleep_for(std::chrono::seconds(1));
  }
  if (fail_after_start >= 0) {
    for (int i = 1; i <= 12; ++i) std::fprintf(stderr, "fake failure line %d\n", i);
    return fail_after_start;
  }
  if (full_disk) {  // what a node's writer of run state meets on a full disk (ENOSPC)
    const int fd = ::open("/dev/full", O_WRONLY | O_CLOEXEC);
    try {
      airs::state::write_all(fd, std::string(4096, 'x'), "/dev/full");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s\n", name.c_str(), e.what());
      return dds::exit_code_for(e);
    }
    return 0;
  }
  if (role == "env") {
    std::uint64_t seq = 0;
    for (int e = 0; e < episodes; ++e) {
      for (int i = 0; i < i_len; ++i) {
        for (int j = 0; j < j_len; ++j) {
          if (!alive() || (control.stopped() && !ignore_stop)) return 0;
          airs::msg::StepOutcome o;
          o.header(dds::make_header(cli.run_id, cli.actor, e, i, j, ++seq));
          o.reward(-0.5);
          o.episode_end(i == i_len - 1 && j == j_len - 1);
          outcomes->write(o);
          counters.published.fetch_add(1);
          counters.steps.store(seq);
          std::this_thread::sleep_for(std::chrono::milliseconds(step_ms));
        }
      }
      counters.last_episode_reward.store(-0.5 * i_len * j_len);
      counters.episodes_done.store(e + 1);
    }
    outcomes->get()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(5, 0));
    counters.state.store(dds::kDone);
    heartbeat.publish_now();
    std::fprintf(stderr, "done, %llu steps\n", static_cast<unsigned long long>(seq));
    if (!cli.run_dir.empty()) {
      std::ofstream(cli.run_dir + "/fake_" + name + "_" + std::to_string(cli.actor) + ".steps") << seq << "\n";
    }
    return 0;
  }
  while (true) {
    if (!alive()) break;
    if (control.stopped() && !ignore_stop) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  counters.state.store(dds::kDone);
  std::fprintf(stderr, "stopped\n");
  return 0;
}
