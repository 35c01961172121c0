// airs_launch: starts the node set of a launch YAML on this host and runs it
// to the end.
//
//   airs_launch launch/local.yaml --episodes 1
//
// Sequence: resolve the launch file into <run_dir>/config.yaml, spawn every
// node with --wait-start, wait until each reports "ready" on airs/heartbeat and
// has matched the run-control writer, publish RUN_START, show progress from
// airs/step_outcome, and when every env_node has exited 0 publish RUN_STOP,
// wait for the rest, write run.yaml. Any node failing first stops the run.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <sstream>

#include <CLI/CLI.hpp>
#include <spdlog/cfg/env.h>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <yaml-cpp/yaml.h>

#include "airs/config/exit_codes.hpp"
#include "airs/dds/node.hpp"
#include "airs/env/config.hpp"
#include "console.hpp"
#include "help.hpp"
#include "launch_config.hpp"
#include "process.hpp"
#include "progress.hpp"
#include "resume.hpp"
#include "run_report.hpp"
#include "shm.hpp"

namespace {

namespace fs = std::filesystem;
using namespace airs::launch;
using Clock = std::chrono::steady_clock;
using airs::dds::Channel;

using airs::config::kExitFailed;
using airs::config::kExitInterrupted;
using airs::config::kExitNoRestart;
using airs::config::kExitOk;
using airs::config::kExitUsage;
constexpr auto kPoll = std::chrono::milliseconds(50);
constexpr double kResendS = 2.0;          // RUN_START / RUN_STOP re-sent this often while unanswered
constexpr std::size_t kTailLines = 10;

struct Cli {
  std::string launch_file;
  std::string run_dir;
  std::string build_dir;
  Overrides overrides;
  bool quiet = false;
  bool dry_run = false;
  bool resume = false;
};

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::uint64_t random_run_id() {
  std::random_device rd;
  std::uint64_t id = 0;
  while (id == 0) id = (static_cast<std::uint64_t>(rd()) << 32) ^ rd();
  return id;
}

class Launcher {
 public:
  Launcher(Cli cli, std::shared_ptr<spdlog::logger> log) : cli_(std::move(cli)), log_(std::move(log)), console_(cli_.quiet) {}

  int run() {
    wall_start_ = std::chrono::system_clock::now();
    t_start_ = Clock::now();
    try {
      config_ = load_launch(cli_.launch_file, cli_.overrides);
      resolve_executables(config_, cli_.build_dir.empty() ? build_root_of_self() : fs::path(cli_.build_dir));
      check_executables();
      make_run_dir();
    } catch (const airs::env::ConfigError& e) {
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
      for (const Child& c : children_) {
        std::string line;
        for (const auto& a : c.argv) line += (line.empty() ? "" : " ") + shell_quote(a);
        std::printf("%s >> %s 2>&1\n", line.c_str(), shell_quote(c.log.string()).c_str());
      }
      log_->info("dry run: {} wrote config.yaml; nothing started", run_dir_.string());
      return kExitOk;
    }
    count_stop_signals();
    const int rc = run_nodes();  // the launcher's own participant is gone when it returns
    if (const std::size_t n = shm_.release_all()) log_->debug("removed {} shared-memory files the nodes left", n);
    // A run whose report cannot be written (a full disk) did not end well.
    return finish_report(rc) || rc != kExitOk ? rc : kExitFailed;
  }

 private:
  // ---- set-up -------------------------------------------------------------
  void check_executables() {
    for (const std::string& why : missing_executables(config_)) {
      if (!cli_.dry_run) throw airs::env::ConfigError(why);
      log_->warn("{}", why);
    }
  }

  void make_run_dir() {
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
  void write_security_profiles() {
    if (config_.security) write_secure_profiles(config_, run_dir_ / "security", kLauncherIdentity);
  }

  std::string node_profiles(const std::string& identity) const {
    return config_.security ? secure_profiles_path(run_dir_ / "security", identity).string() : config_.profiles.string();
  }

  void build_children() {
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
        children_.push_back(std::move(c));
      }
    }
  }

  // The command line of node `n` (per-actor nodes: of `actor`), resuming at
  // resume_episode_ (env_node) and from the checkpoint when resume_learner_.
  std::vector<std::string> argv_of(const NodeSpec& n, std::optional<int> actor) const {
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

  // ---- the run ------------------------------------------------------------
  int run_nodes() {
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
            table_.on_heartbeat(h.node(), h.header().actor_id(), h.state());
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
               run_dir_.string(), children_.size(), config_.actors, config_.episodes, config_.mode, config_.domain);
    for (Child& c : children_) {
      try {
        start(c);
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

  // Every node ready and matched with the run-control writer, within
  // start_timeout_s of `since`.
  int wait_ready(Clock::time_point since) {
    const auto deadline = since + std::chrono::milliseconds(static_cast<long>(config_.start_timeout_s * 1000));
    while (true) {
      if (stop_signals() > 0) return interrupt();
      for (Child& c : children_) {
        if (reap_child(c)) return fail(c, "it exited before it was ready");
      }
      note_shm();
      std::vector<std::string> waiting;
      for (const Child& c : children_) {
        if (!table_.get(c.name, c.actor).ready) waiting.push_back(c.label());
      }
      const int matched = control_->matched();
      if (waiting.empty() && matched >= static_cast<int>(children_.size())) break;
      if (started_ && seconds_since(since) > config_.restart_heartbeat_timeout_s && restarts_ < config_.max_restarts &&
          std::any_of(children_.begin(), children_.end(), [&](const Child& c) { return unheard(c); })) {
        // After a restart: a node never heard from is started once more (one
        // that reports "starting" waits for another and is left alone).
        for (Child& c : children_) {
          if (!unheard(c) || restarts_ >= config_.max_restarts) continue;
          ++restarts_;
          const std::string how = kill_silent(c);
          const auto until = Clock::now() + std::chrono::seconds(5);
          while (c.running && !reap_child(c) && Clock::now() < until) std::this_thread::sleep_for(kPoll);
          if (c.running) return fail(c, "it did not die of SIGKILL within 5 s");
          log_->warn("{}: restart {} of {}: starting it again", how, restarts_, config_.max_restarts);
          respawn(c, c.killed_because);
        }
        return wait_ready(Clock::now());
      }
      if (Clock::now() >= deadline) {
        std::string names;
        for (const auto& w : waiting) names += (names.empty() ? "" : ", ") + w;
        failure_ = waiting.empty()
                       ? "run-control writer matched by " + std::to_string(matched) + " of " +
                             std::to_string(children_.size()) + " nodes within " + fmt_s(config_.start_timeout_s)
                       : "not ready within " + fmt_s(config_.start_timeout_s) + ": " + names + " (heard: " +
                             table_.heard() + ")" + readers_hint(waiting);
        std::fprintf(stderr, "airs_launch: %s\n", failure_.c_str());
        log_->error("{}", failure_);
        shutdown(0.0);
        return kExitFailed;
      }
      std::this_thread::sleep_for(kPoll);
    }
    publish(airs::msg::RUN_START);
    if (started_) {
      log_->info("all {} nodes ready again after {:.1f} s; RUN_START sent", children_.size(), seconds_since(since));
      return kExitOk;
    }
    t_run_ = Clock::now();
    started_ = true;
    console_.start();
    log_->info("all {} nodes ready after {:.1f} s; RUN_START sent, running", children_.size(), seconds_since(t_start_));
    return kExitOk;
  }

  // Why an env_node may not be ready: it waits for the readers of
  // launcher.wait_for_readers too (its log names the counts).
  std::string readers_hint(const std::vector<std::string>& waiting) const {
    if (config_.wait_for_readers.empty()) return {};
    if (std::none_of(waiting.begin(), waiting.end(), [](const std::string& w) { return w.rfind("env_node", 0) == 0; })) return {};
    return "; env_node also waits for launcher.wait_for_readers " + airs::config::describe(config_.wait_for_readers) +
           " (matched readers per writer; see its log)";
  }

  // From RUN_START until every env_node has exited 0, then the orderly stop.
  int supervise() {
    const bool has_env = std::any_of(children_.begin(), children_.end(), [](const Child& c) { return c.name == "env_node"; });
    auto last_start = Clock::now();
    std::set<std::string> reported_failed;
    while (true) {
      if (stop_signals() > 0) return interrupt();
      bool restarted = false;
      for (Child& c : children_) {
        if (!reap_child(c)) continue;
        if (!c.status.ok()) {
          // Exit codes 2 and 3 are deterministic failures: a restart would fail the same way.
          if (c.status.exited && c.status.code == kExitUsage) return fail(c, "exit code 2 is a configuration error: not restarted");
          if (c.status.exited && c.status.code == kExitNoRestart) {
            return fail(c, "exit code 3 is run state it cannot use or write (a corrupt file, a full disk): not restarted");
          }
          if (config_.restart != "on-failure" || restarts_ >= config_.max_restarts) return fail(c, "");
          const int rc = restart(c);
          if (rc != kExitOk) return rc;
          last_start = Clock::now() - std::chrono::seconds(static_cast<long>(kResendS) + 1);  // RUN_START as soon as it is ready
          restarted = true;
          break;
        }
        if (c.name != "env_node") log_->warn("{} exited (exit code 0) before the run ended", c.label());
      }
      if (restarted) continue;
      note_shm();
      for (Child& c : children_) {
        const bool restarted_silent = c.running && !c.earlier_exits.empty() && !c.signalled_kill && unheard(c);
        if (restarted_silent && seconds_since(c.started_at) > config_.restart_heartbeat_timeout_s) {
          log_->warn("{}", kill_silent(c));  // reaped as a death on the next pass
        }
        // Reported 'failed' and still running kill_timeout_s later (seen:
        // env_node's exit held by a Fast DDS deadlock).
        const auto seen = table_.get(c.name, c.actor);
        if (c.running && !c.signalled_kill && seen.failed && seen.failed_at > c.started_at &&
            seconds_since(seen.failed_at) > config_.kill_timeout_s) {
          log_->warn("{}", kill_because(c, "reported 'failed' and had not exited " + fmt_s(config_.kill_timeout_s) +
                                               " later"));  // reaped as a death on the next pass
        }
      }
      const bool env_done = std::all_of(children_.begin(), children_.end(), [](const Child& c) {
        return c.name != "env_node" || !c.running;
      });
      const bool all_done = std::none_of(children_.begin(), children_.end(), [](const Child& c) { return c.running; });
      if ((has_env && env_done) || all_done) break;
      // RUN_START again for anyone still waiting (it is idempotent).
      bool someone_waiting = false;
      for (const Child& c : children_) {
        const auto seen = table_.get(c.name, c.actor);
        if (c.running && seen.state == "ready") someone_waiting = true;
        if (seen.failed && reported_failed.insert(c.label()).second) {
          console_.clear();
          log_->warn("{} reports state 'failed'", c.label());
        }
      }
      if (someone_waiting && seconds_since(last_start) > kResendS) {
        publish(airs::msg::RUN_START);
        last_start = Clock::now();
      }
      console_.progress(progress_->line(seconds_since(t_run_)));
      std::this_thread::sleep_for(kPoll);
    }
    run_s_ = seconds_since(t_run_);
    console_.progress(progress_->line(run_s_), true);
    console_.clear();
    // Orderly stop: the others finish on RUN_STOP (the learner checkpoints).
    log_->info("environment finished after {:.1f} s; RUN_STOP sent", run_s_);
    shutdown(config_.stop_timeout_s);
    if (stop_signals() > 0) return interrupt();
    for (Child& c : children_) {
      if (c.status.ok()) {
        if (c.signalled_term) log_->warn("{} needed SIGTERM to exit after RUN_STOP", c.label());
        continue;
      }
      return fail(c, "after RUN_STOP");
    }
    const auto snap = progress_->snapshot();
    log_->info("run {} done: {} steps in {:.1f} s ({:.1f} steps/s); {}", run_id_, snap.steps, run_s_,
               run_s_ > 0 ? snap.steps / run_s_ : 0.0, (run_dir_ / "run.yaml").string());
    return kExitOk;
  }

  // restart: on-failure. An agent holds no state of its own (its weights come
  // back transient-local, its noise is a function of the step, and the env
  // sends a pending state again to a newly matched reader): it alone starts
  // again. The env's and the learner's state is the learner's last checkpoint
  // (taken between episodes): every node stops and the run resumes from it, as
  // `airs_launch --resume` would, so a lockstep run ends as if never killed.
  int restart(Child& dead) {
    console_.clear();
    ++restarts_;
    const std::string how = dead.ended_how();
    if (dead.name != "env_node" && dead.name != "learner") {
      log_->warn("{} died ({}); restart {} of {}: starting it again", dead.label(), how, restarts_, config_.max_restarts);
      respawn(dead, how);
      return kExitOk;
    }
    log_->warn("{} died ({}); restart {} of {}: every node restarts from the learner's last checkpoint", dead.label(), how,
               restarts_, config_.max_restarts);
    shutdown(config_.stop_timeout_s);
    if (stop_signals() > 0) return interrupt();
    std::optional<ResumePoint> point;
    try {
      point = restart_point(run_dir_, config_);
    } catch (const std::exception& e) {
      failure_ = dead.label() + " died (" + how + ") and its checkpoint cannot be used: " + e.what();
      log_->error("{}", failure_);
      return kExitFailed;
    }
    const fs::path meta = run_dir_ / airs::state::CheckpointManifest::kPath;
    resume_learner_ = point.has_value();
    resume_episode_ = point ? point->episode : 0;
    if (resume_episode_ >= config_.episodes) {
      failure_ = dead.label() + " died (" + how + ") after the checkpoint holds every episode";
      log_->error("{}", failure_);
      return kExitFailed;
    }
    log_->info("resuming at episode {} ({})", resume_episode_,
               resume_learner_ ? "learner checkpoint " + meta.string() : "no checkpoint yet: from the start");
    for (Child& c : children_) {
      const auto spec = std::find_if(config_.nodes.begin(), config_.nodes.end(), [&](const NodeSpec& n) { return n.name == c.name; });
      c.argv = argv_of(*spec, c.actor);
      respawn(c, &c == &dead || !c.killed_because.empty() ? c.ended_how()
                                                           : c.status.describe() + " (stopped for the restart)");
    }
    return wait_ready(Clock::now());
  }

  // ---- shared memory of the children (shm.hpp) -------------------------------
  // Every incarnation gets a participant id no earlier process of the run
  // had, so its shared-memory ports are new ones.
  void start(Child& c) {
    c.env.clear();
    const auto id = participant_ids_.next();
    if (id) {
      c.env.push_back(std::string(airs::dds::kParticipantIdEnv) + "=" + std::to_string(*id));
    } else if (!ids_ran_out_) {
      ids_ran_out_ = true;
      log_->warn("more than {} node starts in this run: the next ones get Fast DDS's participant ids (a restarted node may "
                 "then reuse a dead node's shared-memory ports)", airs::dds::kMaxParticipantId);
    }
    spawn(c);
    c.started_at = Clock::now();
    if (id) {
      participant_id_of_[c.pid] = *id;
      shm_.expect(c.pid, default_port_names(config_.domain, *id));
    }
  }

  // What the running children (and the launcher's own participant) own in
  // /dev/shm, looked at every second. A node killed while it had a peer's
  // port open leaves that port's reference count up, so Fast DDS never removes
  // the peer's port either: the launcher removes whatever is left of all of
  // them at the end (shm_.release_all()).
  void note_shm() {
    if (last_shm_note_ != Clock::time_point{} && seconds_since(last_shm_note_) < 1.0) return;
    last_shm_note_ = Clock::now();
    std::vector<pid_t> pids = {::getpid()};
    for (const Child& c : children_) {
      if (c.running) pids.push_back(c.pid);
    }
    shm_.note(pids);
  }

  // reap(), and the shared-memory files of a child that has ended go with it.
  bool reap_child(Child& c) {
    const pid_t pid = c.pid;
    if (!reap(c)) return false;
    const auto id = participant_id_of_.find(pid);
    const std::size_t n = shm_.release(pid, id == participant_id_of_.end() ? std::nullopt : std::optional<int>(id->second));
    if (id != participant_id_of_.end()) participant_id_of_.erase(id);
    if (n > 0) {
      log_->debug("{} ({}): removed {} shared-memory files it left", c.label(), c.status.describe(), n);
    }
    return true;
  }

  void respawn(Child& c, const std::string& how_it_ended) {
    c.earlier_exits.push_back(how_it_ended);
    c.signalled_term = c.signalled_kill = false;
    c.killed_because.clear();
    table_.forget(c.name, c.actor);
    start(c);
    log_->debug("restarted {} (pid {})", c.label(), c.pid);
  }

  // SIGKILL, so that the restart policy can act on the node (it is reaped
  // as a death). Returns what happened, for run.yaml.
  std::string kill_because(Child& c, const std::string& why) {
    c.killed_because = why + " (killed by the launcher)";
    const std::string stacks = save_stacks(c);
    signal_child(c, SIGKILL);
    return c.label() + ": " + c.killed_because + "; " + stacks;
  }

  // Before a hung node is killed: where each of its threads is (dump_stacks).
  std::string save_stacks(const Child& c) {
    return dump_stacks(c, run_dir_ / "logs" / (c.log.stem().string() + ".stacks.txt"));
  }

  // A restarted node that has sent no heartbeat at all within
  // restart_heartbeat_timeout_s (seen once: a restarted agent that never came up).
  std::string kill_silent(Child& c) {
    return kill_because(c, "no heartbeat within " + fmt_s(config_.restart_heartbeat_timeout_s) + " of its restart");
  }

  // Nothing heard on airs/heartbeat from this incarnation yet.
  bool unheard(const Child& c) const { return table_.get(c.name, c.actor).state.empty(); }

  int interrupt() {
    console_.clear();
    interrupted_ = true;
    const int s = last_stop_signal();
    failure_ = std::string("interrupted by ") + (s == SIGINT ? "SIGINT" : s == SIGTERM ? "SIGTERM" : s == SIGHUP ? "SIGHUP" : "a signal");
    log_->warn("{}: stopping every node", failure_);
    shutdown(0.0);
    return kExitInterrupted;
  }

  // One clear line, the tail of the node's log, then stop the others.
  int fail(const Child& c, const std::string& when) {
    console_.clear();
    failure_ = c.label() + " failed: " + c.ended_how() + "; see " + c.log.string();
    std::fprintf(stderr, "airs_launch: %s\n", failure_.c_str());
    if (!when.empty()) std::fprintf(stderr, "  (%s)\n", when.c_str());
    const auto tail = tail_lines(c.log, kTailLines);
    if (!tail.empty()) std::fprintf(stderr, "  last %zu lines of %s:\n", tail.size(), c.log.filename().c_str());
    for (const auto& line : tail) std::fprintf(stderr, "  | %s\n", line.c_str());
    std::fflush(stderr);
    if (!when.empty()) failure_ += " (" + when + ")";
    log_->error("{}", failure_);
    if (std::any_of(children_.begin(), children_.end(), [](const Child& x) { return x.running; })) {
      shutdown(0.0);
    }
    return kExitFailed;
  }

  // RUN_STOP, up to `grace_s` for the nodes to leave, SIGTERM, up to
  // kill_timeout_s, SIGKILL. grace_s 0 (Ctrl-C, a failure): RUN_STOP and
  // SIGTERM at once. A further signal skips straight to SIGKILL.
  void shutdown(double grace_s) {
    // A signal during the grace period skips to SIGTERM; a second one in all skips to SIGKILL.
    const int signals_at_entry = stop_signals();
    const auto hurry = [&](bool terminating) {
      return terminating ? stop_signals() >= 2 : stop_signals() > signals_at_entry;
    };
    auto running = [&] {
      bool any = false;
      for (Child& c : children_) {
        reap_child(c);
        any = any || c.running;
      }
      return any;
    };
    auto wait_for_exit = [&](double seconds, bool resend_stop) {
      const auto until = Clock::now() + std::chrono::milliseconds(static_cast<long>(seconds * 1000));
      auto last = Clock::now();
      while (running() && Clock::now() < until && !hurry(!resend_stop)) {
        if (resend_stop && seconds_since(last) > kResendS) {
          publish(airs::msg::RUN_STOP);
          last = Clock::now();
        }
        std::this_thread::sleep_for(kPoll);
      }
    };
    publish(airs::msg::RUN_STOP);
    if (grace_s > 0) wait_for_exit(grace_s, true);
    if (!running()) return;
    for (Child& c : children_) {
      if (!c.running) continue;
      if (grace_s > 0) log_->warn("{} still running {:.0f} s after RUN_STOP: SIGTERM", c.label(), grace_s);
      signal_child(c, SIGTERM);
    }
    wait_for_exit(config_.kill_timeout_s, false);
    if (!running()) return;
    for (Child& c : children_) {
      if (!c.running) continue;
      const std::string stacks = save_stacks(c);
      log_->warn("{} still running {:.0f} s after SIGTERM: SIGKILL; {}", c.label(), config_.kill_timeout_s, stacks);
      signal_child(c, SIGKILL);
    }
    const auto until = Clock::now() + std::chrono::seconds(5);
    while (running() && Clock::now() < until) std::this_thread::sleep_for(kPoll);
  }

  void publish(airs::msg::RunCommand command) {
    if (control_ == nullptr) return;
    airs::msg::RunControl rc;
    rc.header(airs::dds::make_header(run_id_, 0, 0, 0, 0, ++control_seq_));
    rc.command(command);
    rc.target("");
    control_->write(rc);
  }

  // Writes run.yaml; false (and one error line) when it cannot.
  bool finish_report(int rc) {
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
      write_run_yaml(run_dir_ / "run.yaml", r, children_);
      return true;
    } catch (const std::exception& e) {
      log_->error("{}", e.what());
      return false;
    }
  }

  static std::string fmt_s(double s) {
    std::ostringstream o;
    o << s << " s";
    return o.str();
  }

  Cli cli_;
  std::shared_ptr<spdlog::logger> log_;
  Console console_;
  LaunchConfig config_;
  fs::path run_dir_;
  std::optional<airs::state::DirLock> lock_;  // on run_dir_, for as long as this launcher runs
  int resume_episode_ = 0;  // --resume or a restart: episodes per actor already done
  bool resume_learner_ = false;  // the learner loads its checkpoint
  int restarts_ = 0;             // restart: on-failure, so far
  std::uint64_t run_id_ = 0;
  std::vector<Child> children_;
  ParticipantIds participant_ids_{airs::dds::kMaxParticipantId};
  std::map<pid_t, int> participant_id_of_;  // of the running children
  bool ids_ran_out_ = false;
  ShmLedger shm_;
  Clock::time_point last_shm_note_{};
  HeartbeatTable table_;
  std::unique_ptr<Progress> progress_;
  airs::dds::Writer<airs::msg::RunControl, airs::msg::RunControlPubSubType>* control_ = nullptr;
  std::uint64_t control_seq_ = 0;
  std::chrono::system_clock::time_point wall_start_;
  Clock::time_point t_start_, t_run_;
  double run_s_ = 0.0;
  bool started_ = false;
  bool interrupted_ = false;
  std::string failure_;
};

}  // namespace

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
