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

// The progress line and the log share stderr: a log line first clears an
// open \r line.
class Console {
 public:
  explicit Console(bool quiet) : quiet_(quiet), tty_(::isatty(STDERR_FILENO) == 1) {}
  void progress(const std::string& line, bool force = false) {
    if (quiet_) return;
    const double every = tty_ ? 1.0 : 5.0;
    if (!force && last_ != Clock::time_point{} && seconds_since(last_) < every) return;
    last_ = Clock::now();
    if (tty_) {
      std::fprintf(stderr, "\r%s\x1b[K", line.c_str());
      open_ = true;
    } else {
      std::fprintf(stderr, "%s\n", line.c_str());
    }
    std::fflush(stderr);
  }
  // The first line comes one period after this.
  void start() { last_ = Clock::now(); }
  void clear() {
    if (!open_) return;
    std::fprintf(stderr, "\n");
    open_ = false;
  }

 private:
  bool quiet_;
  bool tty_;
  bool open_ = false;
  Clock::time_point last_{};
};

// Newest heartbeat state per (node, actor) of this run, plus per node name
// for nodes that run once.
class HeartbeatTable {
 public:
  void on_heartbeat(const std::string& node, std::uint32_t actor, const std::string& state) {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& key : {Key{node, static_cast<long>(actor)}, Key{node, -1L}}) {
      Seen& s = seen_[key];
      s.state = state;
      if (state != "starting") s.ready = true;  // ready, running, done and failed all follow ready
      if (state == "failed") s.failed = true;
    }
  }
  struct Seen {
    std::string state;
    bool ready = false;
    bool failed = false;
  };
  Seen get(const std::string& node, std::optional<int> actor) const {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = seen_.find(Key{node, actor ? static_cast<long>(*actor) : -1L});
    return it == seen_.end() ? Seen{} : it->second;
  }
  // Drops what was heard from (node, actor): a restarted node starts unheard.
  void forget(const std::string& node, std::optional<int> actor) {
    std::lock_guard<std::mutex> lock(mu_);
    seen_.erase(Key{node, actor ? static_cast<long>(*actor) : -1L});
    seen_.erase(Key{node, -1L});
  }
  // "learner_x (actor 0): ready, ..." for diagnostics.
  std::string heard() const {
    std::lock_guard<std::mutex> lock(mu_);
    std::string out;
    for (const auto& [k, s] : seen_) {
      if (k.second < 0) continue;
      out += (out.empty() ? "" : ", ") + k.first + " (actor " + std::to_string(k.second) + "): " + s.state;
    }
    return out.empty() ? "no heartbeats of this run" : out;
  }

 private:
  using Key = std::pair<std::string, long>;
  mutable std::mutex mu_;
  std::map<Key, Seen> seen_;
};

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
    for (const auto& n : config_.nodes) {
      if (::access(n.exe.c_str(), X_OK) == 0 && fs::is_regular_file(n.exe)) continue;
      const std::string why = "launcher.nodes: " + n.name + ": no executable " + n.exe +
                              (n.exe.find("/" + n.name + "/" + n.name) != std::string::npos
                                   ? " (build the target " + n.name + ", or give exe: in the node entry)"
                                   : "");
      if (!cli_.dry_run) throw airs::env::ConfigError(why);
      log_->warn("{}", why);
    }
  }

  void make_run_dir() {
    if (cli_.resume) {
      // Continue a run from the learner's last checkpoint (the state between
      // two episodes): the env starts at the next episode, the learner loads.
      // Locked, then checked (resume.hpp), before anything in it is touched.
      run_dir_ = fs::absolute(cli_.run_dir);
      if (!fs::is_directory(run_dir_)) throw airs::env::ConfigError("--resume: " + run_dir_.string() + ": no such run directory");
      lock_ = lock_run_dir(run_dir_);
      resume_episode_ = check_resume(run_dir_, config_, resolved_yaml(config_, 0)).episode;
      resume_learner_ = true;
      std::error_code ec;
      if (fs::exists(run_dir_ / "run.yaml")) {
        fs::rename(run_dir_ / "run.yaml", run_dir_ / ("run.until_episode_" + std::to_string(resume_episode_) + ".yaml"), ec);
      }
    } else if (!cli_.run_dir.empty()) {
      run_dir_ = fs::absolute(cli_.run_dir);
      if (fs::exists(run_dir_) && !fs::is_empty(run_dir_)) {
        if (fs::is_directory(run_dir_)) lock_run_dir(run_dir_);  // names a launcher that holds it
        throw airs::env::ConfigError("--run-dir: " + run_dir_.string() + " exists and is not empty");
      }
    } else {
      const fs::path base = fs::absolute(config_.runs_dir) /
                            (utc_stamp(wall_start_) + "_" + config_.launch_file.stem().string());
      run_dir_ = base;
      for (int i = 2; fs::exists(run_dir_); ++i) run_dir_ = base.string() + "_" + std::to_string(i);
    }
    std::error_code ec;
    fs::create_directories(run_dir_ / "logs", ec);
    if (ec) throw airs::env::ConfigError("cannot create " + (run_dir_ / "logs").string() + ": " + ec.message());
    run_dir_ = fs::canonical(run_dir_);
    if (!lock_) lock_ = lock_run_dir(run_dir_);
    auto file = std::make_shared<spdlog::sinks::basic_file_sink_mt>((run_dir_ / "logs" / "airs_launch.log").string());
    file->set_pattern("[%Y-%m-%d %H:%M:%S.%e] [%n] [%l] %v");
    log_->sinks().push_back(file);
  }

  // security: on: one profiles file per identity in RUN/security/ (the
  // launch file's profiles plus that identity's DDS-Security properties).
  void write_security_profiles() {
    if (!config_.security) return;
    std::ifstream in(config_.profiles);
    const std::string base((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    fs::create_directories(run_dir_ / "security");
    std::set<std::string> identities = {kLauncherIdentity};
    for (const auto& n : config_.nodes) identities.insert(n.name);
    for (const auto& id : identities) {
      std::ofstream out(node_profiles(id));
      out << secure_profiles_xml(base, config_.certificates, id);
      if (!out) throw airs::env::ConfigError("cannot write " + node_profiles(id));
    }
  }

  std::string node_profiles(const std::string& identity) const {
    return config_.security ? (run_dir_ / "security" / (identity + ".xml")).string() : config_.profiles.string();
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
    c.started_at = Clock::now();
    log_->debug("restarted {} (pid {})", c.label(), c.pid);
  }

  // A restarted node that has sent no heartbeat at all within
  // restart_heartbeat_timeout_s (seen once: a restarted agent that never came
  // up) is killed, so that the restart policy can try again. Returns what
  // happened, for run.yaml.
  std::string kill_silent(Child& c) {
    c.killed_because =
        "no heartbeat within " + fmt_s(config_.restart_heartbeat_timeout_s) + " of its restart (killed by the launcher)";
    signal_child(c, SIGKILL);
    return c.label() + ": " + c.killed_because;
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
      log_->warn("{} still running {:.0f} s after SIGTERM: SIGKILL", c.label(), config_.kill_timeout_s);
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

const char* kDescription =
    "airs_launch: run a set of AIRS DDS nodes (env_node, short_agent_node, long_agent_node, learner, ...) on this host "
    "from one launch YAML, to the end of the run.";

const char* kFooter = R"(
LAUNCH FILE
  launcher:                  read strictly; an unknown key is an error (exit 2)
    domain: 0                DDS domain id (--domain overrides)
    actors: 1                env/agent pairs; per-actor nodes start once per actor (--actors)
    mode: lockstep           lockstep | async, written to env_node.mode (--mode)
    episodes: 2              episodes per actor, written to env_node.episodes (--episodes);
                             default: env_node.episodes, else 2
    start_timeout_s: 60      every node must report "ready" within this
    stop_timeout_s: 30       after RUN_STOP, nodes must exit within this, else SIGTERM
    kill_timeout_s: 5        after SIGTERM, before SIGKILL
    restart: never           on-failure: a node that dies (non-zero exit but 2 or 3, signal) after RUN_START
                             is started again. An agent alone; for env_node or the learner every node stops and the
                             run resumes from the learner's last checkpoint (checkpoints/learner.yaml),
                             or from the start without one (see RESTARTS below)
    max_restarts: 3          on-failure: restarts allowed over the whole run; one more death fails it
    restart_heartbeat_timeout_s: 15
                             on-failure: a restarted node that has sent no heartbeat within this is
                             killed and started again (one more restart); keep it below env_node's
                             action_timeout_s and start_timeout_s, which wait for the node meanwhile
    runs_dir: runs           parent of the default run directory (relative to the cwd)
    profiles: dds_profiles.xml   Fast DDS XML, relative to the launch file
    security: off            on: DDS-Security (PKI-DH, Access-Permissions, AES-GCM) for every node;
                             each gets RUN/security/<name>.xml, the profiles plus its identity
    certificates: certs      security material, relative to the launch file
                             (scripts/security/make_certs.sh DIR; docs/security.md)
    wait_for_readers: {}     {topic: N}: every env_node reports ready, so RUN_START waits, only once its writer
                             of each topic has matched N readers for 2 s, the run's own included (a learner reads
                             airs/step_outcome): a monitor, recorder or AP's own software that is not a node
                             of the run then sees the first sample. Topics env_node writes: airs/short_state,
                             airs/long_state, airs/step_outcome, airs/long_outcome; N 1 to 1000. Not there
                             within start_timeout_s: the run fails (exit 1), naming the counts (docs/topics.md)
    nodes:                   what to start, in order
      - {name: env_node, per_actor: true, args: []}
        name        node name: the heartbeat's node field, the log name and the build target
        per_actor   true (default): one process per actor, with --actor A
        args        extra arguments, appended
        exe         executable (default <build>/<name>/<name>, where <build> holds tools/launch/airs_launch)
        subcommand  leading argument (default "serve" for env_node, none otherwise)
        pass_actors add --actors N (default true for the learner only)
        nice        0 (default) to 19, added to the launcher's niceness as nice -n does: a node off the
                    step's critical path (a recorder, a monitor) yields shared cores to the env and
                    the agents. A learner with nothing to train lowers its own priority already
                    (learner.nice_when_storing); both add up, to at most 19
  scenario_from: paper.yaml  inline that file's scenario: (relative to the launch file; it may itself have
                             scenario_from:, a chain); a scenario: beside it is merged on top, key by key
  scenario:, physics:, env_node:, short_agent_node:, long_agent_node:, learner:, <node name>:
                             node sections, copied through to config.yaml; scenario, env_node, the agents',
                             learning and learner are parsed by their nodes' parsers before anything starts
                             (a wrong type, range, null or key given twice: exit 2, no run directory)

WHAT HAPPENS
  1. The run directory (--run-dir, default <runs_dir>/<UTC time>_<launch file stem>) gets config.yaml
     (the resolved launch file every node reads) and logs/; a random non-zero 64-bit run id is drawn.
  2. Every node starts as
       EXE [SUBCOMMAND] --config RUN/config.yaml --run-dir RUN --domain D --run-id R [--actor A]
           [--actors N] --profiles XML --wait-start ARGS...
     with stdout and stderr appended to RUN/logs/<name>[_<actor>].out, and AIRS_DDS_PARTICIPANT_ID=N in
     its environment: a participant id (so shared-memory ports) no earlier process of the run had, so a
     restarted node never takes a killed one's ports. Shared-memory files a node leaves in /dev/shm
     (killed, it cannot remove them) are removed when it has ended.
  3. When each has reported "ready" on airs/heartbeat and matched the airs/run_control writer,
     RUN_START is published. A node not ready within start_timeout_s fails the run (named).
  4. Progress on stderr from the env_nodes' heartbeats (airs/heartbeat): episode, steps done out of
     actors x episodes x I x J, reward of the last completed episode, steps/s, ETA. A \r line on a
     terminal, a line every 5 s otherwise; --quiet hides it.
  5. When every env_node has exited 0 (with no env_node: when every node has exited), RUN_STOP is
     published; the others get stop_timeout_s to exit, then SIGTERM, then SIGKILL.
     A node that exits non-zero or dies of a signal first fails the run: one line
       airs_launch: <name> (actor A) failed: exit code N; see <log>
     and the last lines of its log; the other nodes get RUN_STOP and SIGTERM at once, SIGKILL after
     kill_timeout_s. Ctrl-C / SIGTERM to the launcher: the same, then exit 130; a second Ctrl-C
     sends SIGKILL at once. Nodes run in their own process groups and get SIGTERM if the
     launcher dies.
  6. RUN/run.yaml: run id, domain, mode, actors, episodes, start/end time, wall and run seconds,
     steps, steps/s, and per node its pid, exit status and peak RSS (wait4 ru_maxrss, kB), with a total.

RESTARTS (restart: on-failure)
  An agent holds no state of its own: its weights come back (transient-local) from the learner, its
  exploration noise is a function of the step, and env_node sends a pending state again when a new
  reader matches. env_node's and the learner's state is the learner's checkpoint, taken between
  episodes (learner.checkpoint_every_episodes): the metrics files are cut back to it and the episodes
  after it run again, so a lockstep run ends byte-identical to one never interrupted and the
  learner's ledger counts each transition once. A restarted node that has sent no heartbeat on
  airs/heartbeat within restart_heartbeat_timeout_s is killed and counts as one more restart, so a node that
  hangs on its way up is tried again instead of stalling the run. run.yaml lists each node's
  restarts and how its earlier incarnations ended.

RESUME (--resume --run-dir RUN --episodes TOTAL)
  Before anything in RUN is touched (RUN is locked first: a second launcher gets exit 2), the
  learner's checkpoint must verify: checkpoints/learner.yaml (its own CRC-32), learner.ckpt and the
  VAE state store it lists (length and CRC-32), each actor's metrics files (exactly the rows of the
  episodes it holds), and it must be of the same run: the same actor count, mode and configuration
  (a fingerprint of config.yaml without the episode count and the launcher's domain, timeouts and
  restart policy). A refusal is one line naming the file or the key that differs, exit 2, and RUN
  stays byte-identical (docs/resume.md).

EXIT STATUS
  0 the run completed; 1 a node failed or never got ready; 2 bad command line, launch file,
  missing executable, a run directory in use, or a resume refused; 130 interrupted. A node
  exiting 2 rejected its configuration, one exiting 3 found run state it cannot use or write (a
  corrupt or truncated file, a full disk): neither is restarted.
Logging: SPDLOG_LEVEL (e.g. debug); the launcher's own log is also RUN/logs/airs_launch.log.
)";

}  // namespace

int main(int argc, char** argv) {
  auto log = std::make_shared<spdlog::logger>("airs_launch", std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  log->set_pattern("[%H:%M:%S.%e] [%n] [%^%l%$] %v");
  spdlog::register_logger(log);
  spdlog::cfg::load_env_levels();
  log->flush_on(spdlog::level::info);

  Cli cli;
  CLI::App app{kDescription};
  app.footer(kFooter);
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
