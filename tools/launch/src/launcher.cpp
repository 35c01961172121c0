// The launcher's set-up, its DDS wiring and its report (launcher.hpp).
#include "launcher.hpp"

#include <algorithm>
#include <cstdio>
#include <random>

#include <spdlog/sinks/basic_file_sink.h>
#include <yaml-cpp/yaml.h>

#include "airs/config/error.hpp"
#include "resume.hpp"
#include "run_report.hpp"

namespace airs::launch {

namespace fs = std::filesystem;
using airs::dds::Channel;

namespace {

std::uint64_t random_run_id() {
  std::random_device rd;
  std::uint64_t id = 0;
  while (id == 0) id = (static_cast<std::uint64_t>(rd()) << 32) ^ rd();
  return id;
}

}  // namespace

int Launcher::run() {
  wall_start_ = std::chrono::system_clock::now();
  t_start_ = Clock::now();
  try {
    config_ = load_launch(cli_.launch_file, cli_.overrides);
    resolve_executables(config_, cli_.build_dir.empty() ? build_root_of_self() : fs::path(cli_.build_dir));
    check_executables();
    make_run_dir();
  } catch (const airs::config::ConfigError& e) {
    log_->error("{}", e.what());
    return kExitUsage;
  } catch (const YAML::Exception& e) {
    log_->error("{}: {}", cli_.launch_file, e.what());
    return kExitUsage;
  }
  run_id_ = random_run_id();
  try {
    airs::state::write_file_atomic(run_dir_ / "config.yaml", resolved_yaml(config_, run_id_));
  } catch (const airs::state::StateError& e) {
    log_->error("{}", e.what());
    return kExitFailed;
  }
  build_children();
  if (cli_.dry_run) {
    for (const Child& c : nodes_.all()) {
      std::string line;
      for (const auto& a : c.argv) line += (line.empty() ? "" : " ") + shell_quote(a);
      std::printf("%s >> %s 2>&1\n", line.c_str(), shell_quote(c.log.string()).c_str());
    }
    log_->info("dry run: {} wrote config.yaml; nothing started", run_dir_.string());
    return kExitOk;
  }
  count_stop_signals();
  const int rc = run_nodes();  // the launcher's own participant is gone when it returns
  if (const std::size_t n = nodes_.release_all_shm()) log_->debug("removed {} shared-memory files the nodes left", n);
  // A run whose report cannot be written (a full disk) did not end well.
  return finish_report(rc) || rc != kExitOk ? rc : kExitFailed;
}

void Launcher::check_executables() {
  for (const std::string& why : missing_executables(config_)) {
    if (!cli_.dry_run) throw airs::config::ConfigError(why);
    log_->warn("{}", why);
  }
}

void Launcher::make_run_dir() {
  RunDir d = open_run_dir(cli_.run_dir, cli_.resume, config_, wall_start_);
  run_dir_ = d.path;
  lock_ = std::move(d.lock);
  resume_episode_ = d.resume_episode;
  resume_learner_ = cli_.resume;
  auto file = std::make_shared<spdlog::sinks::basic_file_sink_mt>((run_dir_ / "logs" / "airs_launch.log").string());
  file->set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%n] [%l] %v");
  log_->sinks().push_back(file);
}

// security: on: one profiles file per identity in RUN/security/.
void Launcher::write_security_profiles() {
  if (config_.security) write_secure_profiles(config_, run_dir_ / "security", kLauncherIdentity);
}

std::string Launcher::node_profiles(const std::string& identity) const {
  return config_.security ? secure_profiles_path(run_dir_ / "security", identity).string() : config_.profiles.string();
}

void Launcher::build_children() {
  nodes_.configure(config_.domain, run_dir_ / "logs");
  write_security_profiles();
  for (const auto& n : config_.nodes) {
    const int count = n.per_actor ? config_.actors : 1;
    for (int a = 0; a < count; ++a) {
      Child c;
      c.name = n.name;
      if (n.per_actor) c.actor = a;
      c.argv = argv_of(n, c.actor);
      c.nice = n.nice;
      c.log = run_dir_ / "logs" / (n.per_actor ? n.name + "_" + std::to_string(a) + ".out" : n.name + ".out");
      nodes_.all().push_back(std::move(c));
    }
  }
}

// The command line of node `n` (per-actor nodes: of `actor`), resuming at
// resume_episode_ (env_node) and from the checkpoint when resume_learner_.
std::vector<std::string> Launcher::argv_of(const NodeSpec& n, std::optional<int> actor) const {
  std::vector<std::string> argv = {n.exe};
  if (!n.subcommand.empty()) argv.push_back(n.subcommand);
  argv.insert(argv.end(), {"--config", (run_dir_ / "config.yaml").string(), "--run-dir", run_dir_.string(), "--domain",
                           std::to_string(config_.domain), "--run-id", std::to_string(run_id_)});
  if (actor) argv.insert(argv.end(), {"--actor", std::to_string(*actor)});
  if (n.pass_actors) argv.insert(argv.end(), {"--actors", std::to_string(config_.actors)});
  argv.insert(argv.end(), {"--profiles", node_profiles(n.name), "--wait-start"});
  if (resume_episode_ > 0 && n.name == "env_node") argv.insert(argv.end(), {"--start-episode", std::to_string(resume_episode_)});
  if (resume_learner_ && n.name == "learner") argv.push_back("--resume");
  argv.insert(argv.end(), n.args.begin(), n.args.end());
  return argv;
}

int Launcher::run_nodes() {
  airs::dds::NodeCli dcli;
  dcli.config = (run_dir_ / "config.yaml").string();
  dcli.domain = config_.domain;
  dcli.run_id = run_id_;
  dcli.profiles = node_profiles(kLauncherIdentity);
  std::unique_ptr<airs::dds::Participant> part;
  std::unique_ptr<airs::dds::Writer<airs::msg::RunControl, airs::msg::RunControlPubSubType>> control;
  std::unique_ptr<airs::dds::Reader<airs::msg::Heartbeat, airs::msg::HeartbeatPubSubType>> heartbeats;
  progress_ = std::make_unique<Progress>(config_.actors, config_.episodes, config_.short_per_long, config_.long_per_episode);
  try {
    // Control channel only: progress comes from heartbeats.
    part = airs::dds::make_participant(dcli, "airs_launch", airs::dds::kAllActorsPartition);
    control = std::make_unique<airs::dds::Writer<airs::msg::RunControl, airs::msg::RunControlPubSubType>>(
        *part, Channel::kControl, airs::dds::kRunControlTopic, airs::dds::kReliableProfile);
    heartbeats = std::make_unique<airs::dds::Reader<airs::msg::Heartbeat, airs::msg::HeartbeatPubSubType>>(
        *part, Channel::kControl, airs::dds::kHeartbeatTopic, airs::dds::kHeartbeatProfile,
        [this](airs::msg::Heartbeat& h, const eprosima::fastdds::dds::SampleInfo&) {
          if (h.header().run_id() != run_id_) return;
          nodes_.heartbeats().on_heartbeat(h.node(), h.header().actor_id(), h.state());
          if (h.node() == "env_node") {
            progress_->on_heartbeat(h.header().actor_id(), static_cast<long long>(h.steps()), h.episodes_done(),
                                    h.last_episode_reward());
          }
        });
  } catch (const std::exception& e) {
    log_->error("{}", e.what());
    failure_ = e.what();
    return kExitFailed;
  }
  control_ = control.get();

  log_->info("run {} in {}: {} node processes, {} actor(s), {} episode(s), {} mode, domain {}", run_id_,
             run_dir_.string(), nodes_.all().size(), config_.actors, config_.episodes, config_.mode, config_.domain);
  for (Child& c : nodes_.all()) {
    try {
      nodes_.start(c);
      log_->debug("started {} (pid {})", c.label(), c.pid);
    } catch (const std::exception& e) {
      log_->error("{}", e.what());
      failure_ = e.what();
      shutdown(0.0);
      return kExitFailed;
    }
  }

  int rc = wait_ready(t_start_);
  if (rc == kExitOk) rc = supervise();
  control_ = nullptr;
  console_.clear();
  // Let the last RUN_STOP reach any reader still there.
  control->get()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(1, 0));
  return rc;
}

void Launcher::publish(airs::msg::RunCommand command) {
  if (control_ == nullptr) return;
  airs::msg::RunControl rc;
  rc.header(airs::dds::make_header(run_id_, 0, 0, 0, 0, ++control_seq_));
  rc.command(command);
  rc.target("");
  control_->write(rc);
}

// Writes run.yaml; false (and one error line) when it cannot.
bool Launcher::finish_report(int rc) {
  RunReport r;
  r.run_id = run_id_;
  r.run_dir = run_dir_;
  r.launch_file = config_.launch_file;
  r.domain = config_.domain;
  r.mode = config_.mode;
  r.actors = config_.actors;
  r.episodes = config_.episodes;
  r.status = rc == kExitOk ? "ok" : interrupted_ ? "interrupted" : "failed";
  r.exit_code = rc;
  r.failure = failure_;
  r.start_time = wall_start_;
  r.end_time = std::chrono::system_clock::now();
  r.wall_s = seconds_since(t_start_);
  r.run_s = started_ ? (run_s_ > 0 ? run_s_ : seconds_since(t_run_)) : 0.0;
  r.total_steps = progress_ ? progress_->snapshot().steps : 0;
  r.expected_steps = expected_steps(config_);
  r.restarts = restarts_;
  r.launcher_peak_rss_kb = static_cast<long>(airs::dds::peak_rss_kb());
  try {
    write_run_yaml(run_dir_ / "run.yaml", r, nodes_.all());
    return true;
  } catch (const std::exception& e) {
    log_->error("{}", e.what());
    return false;
  }
}

}  // namespace airs::launch
