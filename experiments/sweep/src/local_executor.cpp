// The local executor: --jobs airs_launch child processes on this host.
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>

#include "airs/env/config.hpp"
#include "executors.hpp"

namespace airs::sweep {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr auto kPoll = std::chrono::milliseconds(200);
constexpr double kKillAfterS = 90.0;  // after the first Ctrl-C, launchers still running get SIGKILL

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct Active {
  std::size_t run = 0;  // index into the expanded plan
  int slot = 0;         // job slot: the DDS domain is --domain + slot
  airs::launch::Child child;
  Clock::time_point started;
};

class LocalSchedule {
 public:
  explicit LocalSchedule(Session& s) : s_(s), log_(s.log()), records_(s.records()) {}

  int run() {
    std::size_t next = 0;
    auto next_pending = [&] {
      while (next < records_.size() && records_[next].status != RunStatus::kPending) ++next;
      return next;
    };
    const std::size_t todo = s_.pending();
    log_.info("{}: {} runs ({} finished earlier), {} to run, {} at a time; {}", s_.plan().plan.file.filename().string(),
              records_.size(), records_.size() - todo, todo, s_.cli().jobs, (s_.out() / "sweep.yaml").string());
    int handled_signals = 0;
    Clock::time_point stop_at{};
    auto last_progress = Clock::now();
    while (true) {
      const int signals = airs::launch::stop_signals();
      if (signals > handled_signals) {
        if (!s_.stopping()) {
          s_.stop();
          stop_at = Clock::now();
          log_.warn("interrupted: stopping {} running launcher(s); finished runs stay", active_.size());
        } else {
          log_.warn("interrupted again: the launchers kill their nodes now");
        }
        // One SIGINT per signal to each launcher (not its group: it counts them).
        for (Active& a : active_) ::kill(a.child.pid, SIGINT);
        handled_signals = signals;
      }
      if (s_.stopping() && seconds_since(stop_at) > kKillAfterS) {
        for (Active& a : active_) airs::launch::signal_child(a.child, SIGKILL);
      }
      bool changed = false;
      for (auto it = active_.begin(); it != active_.end();) {
        if (airs::launch::reap(it->child)) {
          s_.conclude(it->run, it->child.status, seconds_since(it->started));
          it = active_.erase(it);
          changed = true;
        } else {
          ++it;
        }
      }
      while (!s_.stopping() && static_cast<int>(active_.size()) < s_.cli().jobs && next_pending() < records_.size()) {
        start(next, free_slot());
        changed = true;
      }
      if (changed) s_.write_status("running");
      if (active_.empty() && (s_.stopping() || next_pending() >= records_.size())) break;
      if (seconds_since(last_progress) >= s_.cli().progress_s) {
        std::vector<RunningNow> running;
        for (const Active& a : active_) running.push_back({a.run, seconds_since(a.started)});
        log_.info("{}", s_.progress_line(running, s_.cli().jobs));
        last_progress = Clock::now();
      }
      std::this_thread::sleep_for(kPoll);
    }
    return s_.finish();
  }

 private:
  void start(std::size_t i, int slot) {
    const RunSpec& r = s_.plan().runs[i];
    RunRecord& rec = records_[i];
    s_.prepare(i);
    Active a;
    a.run = i;
    a.slot = slot;
    a.child.name = r.rel_dir.string();
    a.child.argv = launch_command(s_.launcher(), s_.out(), r, std::to_string(s_.cli().domain + slot));
    a.child.log = s_.out() / r.rel_log();
    a.started = Clock::now();
    rec.domain = s_.cli().domain + slot;
    if (!rec.note.empty()) log_.info("{}: {}", r.rel_dir.string(), rec.note);
    try {
      airs::launch::spawn(a.child);
    } catch (const std::exception& e) {
      rec.status = RunStatus::kFailed;
      rec.note = e.what();
      log_.error("{}: {}", r.rel_dir.string(), e.what());
      return;
    }
    rec.status = RunStatus::kRunning;
    log_.info("start {} (domain {})", r.rel_dir.string(), rec.domain);
    active_.push_back(std::move(a));
  }

  int free_slot() const {
    for (int s = 0;; ++s) {
      if (std::none_of(active_.begin(), active_.end(), [s](const Active& a) { return a.slot == s; })) return s;
    }
  }

  Session& s_;
  spdlog::logger& log_;
  std::vector<RunRecord>& records_;
  std::vector<Active> active_;
};

}  // namespace

void LocalExecutor::check(const Session& s) {
  const RunCli& c = s.cli();
  if (c.domain + c.jobs - 1 > 232) {
    throw airs::env::ConfigError("--domain: " + std::to_string(c.domain) + " + --jobs " + std::to_string(c.jobs) +
                                 " - 1 exceeds the last DDS domain id 232");
  }
}

int LocalExecutor::dry_run(Session& s) {
  int todo = 0;
  const auto& runs = s.plan().runs;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RunRecord& r = s.records()[i];
    if (r.status == RunStatus::kSkipped) {
      std::printf("skip   %s (finished)\n", runs[i].rel_dir.string().c_str());
      continue;
    }
    std::string line;
    for (const auto& a : launch_command(s.launcher(), s.out(), runs[i], std::to_string(s.cli().domain + todo % s.cli().jobs))) {
      line += (line.empty() ? "" : " ") + airs::launch::shell_quote(a);
    }
    std::printf("%s %s\n       %s\n", r.note.empty() ? "run   " : "rerun ", runs[i].rel_dir.string().c_str(), line.c_str());
    if (!r.note.empty()) std::printf("       (%s)\n", r.note.c_str());
    ++todo;
  }
  std::fflush(stdout);
  s.log().info("dry run: {} runs, {} to run, {} finished; nothing written", runs.size(), todo,
               runs.size() - static_cast<std::size_t>(todo));
  return kExitOk;
}

int LocalExecutor::schedule(Session& s) {
  if (const std::string why = earlier_array_in_queue(s, false); !why.empty()) {
    s.log().error("{}", why);
    return kExitUsage;
  }
  return LocalSchedule(s).run();
}

}  // namespace airs::sweep
