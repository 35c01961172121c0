// The supervisor (launcher.hpp): every node ready, RUN_START, the run with
// its restart policy, and the stop: orderly (RUN_STOP, then SIGTERM, then
// SIGKILL) or hurried (a failure, a signal).
#include <signal.h>

#include <algorithm>
#include <cstdio>
#include <set>
#include <thread>

#include "airs/state/manifest.hpp"
#include "launcher.hpp"
#include "resume.hpp"

namespace airs::launch {

namespace fs = std::filesystem;

// Every node ready and matched with the run-control writer, within
// start_timeout_s of `since`.
int Launcher::wait_ready(Clock::time_point since) {
  const auto deadline = since + std::chrono::milliseconds(static_cast<long>(config_.start_timeout_s * 1000));
  while (true) {
    if (stop_signals() > 0) return interrupt();
    for (Child& c : nodes_.all()) {
      if (nodes_.reap(c)) return fail(c, "it exited before it was ready");
    }
    nodes_.note_shm();
    std::vector<std::string> waiting;
    for (const Child& c : nodes_.all()) {
      if (!nodes_.heartbeats().get(c.name, c.actor).ready) waiting.push_back(c.label());
    }
    const int matched = control_->matched();
    if (waiting.empty() && matched >= static_cast<int>(nodes_.all().size())) break;
    if (started_ && seconds_since(since) > config_.restart_heartbeat_timeout_s && restarts_ < config_.max_restarts &&
        std::any_of(nodes_.all().begin(), nodes_.all().end(), [&](const Child& c) { return nodes_.unheard(c); })) {
      // After a restart: a node never heard from is started once more (one
      // that reports "starting" waits for another and is left alone).
      for (Child& c : nodes_.all()) {
        if (!nodes_.unheard(c) || restarts_ >= config_.max_restarts) continue;
        ++restarts_;
        const std::string how = kill_silent(c);
        const auto until = Clock::now() + std::chrono::seconds(5);
        while (c.running && !nodes_.reap(c) && Clock::now() < until) std::this_thread::sleep_for(kPoll);
        if (c.running) return fail(c, "it did not die of SIGKILL within 5 s");
        log_->warn("{}: restart {} of {}: starting it again", how, restarts_, config_.max_restarts);
        nodes_.respawn(c, c.killed_because);
      }
      return wait_ready(Clock::now());
    }
    if (Clock::now() >= deadline) {
      std::string names;
      for (const auto& w : waiting) names += (names.empty() ? "" : ", ") + w;
      failure_ = waiting.empty()
                     ? "run-control writer matched by " + std::to_string(matched) + " of " +
                           std::to_string(nodes_.all().size()) + " nodes within " + fmt_s(config_.start_timeout_s)
                     : "not ready within " + fmt_s(config_.start_timeout_s) + ": " + names + " (heard: " +
                           nodes_.heartbeats().heard() + ")" + readers_hint(waiting);
      std::fprintf(stderr, "airs_launch: %s\n", failure_.c_str());
      log_->error("{}", failure_);
      shutdown(0.0);
      return kExitFailed;
    }
    std::this_thread::sleep_for(kPoll);
  }
  publish(airs::msg::RUN_START);
  if (started_) {
    log_->info("all {} nodes ready again after {:.1f} s; RUN_START sent", nodes_.all().size(), seconds_since(since));
    return kExitOk;
  }
  t_run_ = Clock::now();
  started_ = true;
  console_.start();
  log_->info("all {} nodes ready after {:.1f} s; RUN_START sent, running", nodes_.all().size(), seconds_since(t_start_));
  return kExitOk;
}

// Why an env_node may not be ready: it waits for the readers of
// launcher.wait_for_readers too (its log names the counts).
std::string Launcher::readers_hint(const std::vector<std::string>& waiting) const {
  if (config_.wait_for_readers.empty()) return {};
  if (std::none_of(waiting.begin(), waiting.end(), [](const std::string& w) { return w.rfind("env_node", 0) == 0; })) return {};
  return "; env_node also waits for launcher.wait_for_readers " + airs::config::describe(config_.wait_for_readers) +
         " (matched readers per writer; see its log)";
}

// From RUN_START until every env_node has exited 0, then the orderly stop.
int Launcher::supervise() {
  const bool has_env = std::any_of(nodes_.all().begin(), nodes_.all().end(), [](const Child& c) { return c.name == "env_node"; });
  auto last_start = Clock::now();
  std::set<std::string> reported_failed;
  while (true) {
    if (stop_signals() > 0) return interrupt();
    bool restarted = false;
    for (Child& c : nodes_.all()) {
      if (!nodes_.reap(c)) continue;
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
    nodes_.note_shm();
    for (Child& c : nodes_.all()) {
      const bool restarted_silent = c.running && !c.earlier_exits.empty() && !c.signalled_kill && nodes_.unheard(c);
      if (restarted_silent && seconds_since(c.started_at) > config_.restart_heartbeat_timeout_s) {
        log_->warn("{}", kill_silent(c));  // reaped as a death on the next pass
      }
      // Reported 'failed' and still running kill_timeout_s later (seen:
      // env_node's exit held by a Fast DDS deadlock).
      const auto seen = nodes_.heartbeats().get(c.name, c.actor);
      if (c.running && !c.signalled_kill && seen.failed && seen.failed_at > c.started_at &&
          seconds_since(seen.failed_at) > config_.kill_timeout_s) {
        log_->warn("{}", nodes_.kill_because(c, "reported 'failed' and had not exited " + fmt_s(config_.kill_timeout_s) +
                                             " later"));  // reaped as a death on the next pass
      }
    }
    const bool env_done = std::all_of(nodes_.all().begin(), nodes_.all().end(), [](const Child& c) {
      return c.name != "env_node" || !c.running;
    });
    const bool all_done = std::none_of(nodes_.all().begin(), nodes_.all().end(), [](const Child& c) { return c.running; });
    if ((has_env && env_done) || all_done) break;
    // RUN_START again for anyone still waiting (it is idempotent).
    bool someone_waiting = false;
    for (const Child& c : nodes_.all()) {
      const auto seen = nodes_.heartbeats().get(c.name, c.actor);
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
  for (Child& c : nodes_.all()) {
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
int Launcher::restart(Child& dead) {
  console_.clear();
  ++restarts_;
  const std::string how = dead.ended_how();
  if (dead.name != "env_node" && dead.name != "learner") {
    log_->warn("{} died ({}); restart {} of {}: starting it again", dead.label(), how, restarts_, config_.max_restarts);
    nodes_.respawn(dead, how);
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
  for (Child& c : nodes_.all()) {
    const auto spec = std::find_if(config_.nodes.begin(), config_.nodes.end(), [&](const NodeSpec& n) { return n.name == c.name; });
    c.argv = argv_of(*spec, c.actor);
    nodes_.respawn(c, &c == &dead || !c.killed_because.empty() ? c.ended_how()
                                                         : c.status.describe() + " (stopped for the restart)");
  }
  return wait_ready(Clock::now());
}

// A restarted node that has sent no heartbeat at all within
// restart_heartbeat_timeout_s (seen once: a restarted agent that never came up).
std::string Launcher::kill_silent(Child& c) {
  return nodes_.kill_because(c, "no heartbeat within " + fmt_s(config_.restart_heartbeat_timeout_s) + " of its restart");
}

int Launcher::interrupt() {
  console_.clear();
  interrupted_ = true;
  const int s = last_stop_signal();
  failure_ = std::string("interrupted by ") + (s == SIGINT ? "SIGINT" : s == SIGTERM ? "SIGTERM" : s == SIGHUP ? "SIGHUP" : "a signal");
  log_->warn("{}: stopping every node", failure_);
  shutdown(0.0);
  return kExitInterrupted;
}

// One clear line, the tail of the node's log, then stop the others.
int Launcher::fail(const Child& c, const std::string& when) {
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
  if (std::any_of(nodes_.all().begin(), nodes_.all().end(), [](const Child& x) { return x.running; })) {
    shutdown(0.0);
  }
  return kExitFailed;
}

// RUN_STOP, up to `grace_s` for the nodes to leave, SIGTERM, up to
// kill_timeout_s, SIGKILL. grace_s 0 (Ctrl-C, a failure): RUN_STOP and
// SIGTERM at once. A further signal skips straight to SIGKILL.
void Launcher::shutdown(double grace_s) {
  // A signal during the grace period skips to SIGTERM; a second one in all skips to SIGKILL.
  const int signals_at_entry = stop_signals();
  const auto hurry = [&](bool terminating) {
    return terminating ? stop_signals() >= 2 : stop_signals() > signals_at_entry;
  };
  auto running = [&] {
    bool any = false;
    for (Child& c : nodes_.all()) {
      nodes_.reap(c);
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
  for (Child& c : nodes_.all()) {
    if (!c.running) continue;
    if (grace_s > 0) log_->warn("{} still running {:.0f} s after RUN_STOP: SIGTERM", c.label(), grace_s);
    signal_child(c, SIGTERM);
  }
  wait_for_exit(config_.kill_timeout_s, false);
  if (!running()) return;
  for (Child& c : nodes_.all()) {
    if (!c.running) continue;
    const std::string stacks = nodes_.save_stacks(c);
    log_->warn("{} still running {:.0f} s after SIGTERM: SIGKILL; {}", c.label(), config_.kill_timeout_s, stacks);
    signal_child(c, SIGKILL);
  }
  const auto until = Clock::now() + std::chrono::seconds(5);
  while (running() && Clock::now() < until) std::this_thread::sleep_for(kPoll);
}

}  // namespace airs::launch
