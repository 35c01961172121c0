// The Slurm executor: the pending runs as one job array (slurm.hpp), followed
// through the tasks' reports (every second) and squeue (every
// --queue-poll-s seconds), cancelled with scancel on Ctrl-C.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <map>
#include <optional>
#include <thread>

#include "airs/env/config.hpp"
#include "executors.hpp"
#include "slurm.hpp"

extern char** environ;

namespace airs::sweep {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr auto kPoll = std::chrono::milliseconds(200);
constexpr double kReportPollS = 1.0;     // seconds between reads of the task reports
constexpr double kReportGraceS = 30.0;   // a task gone from the queue this long without a final report is lost
constexpr double kGiveUpS = 180.0;       // after Ctrl-C, stop waiting for the array to leave the queue
constexpr int kLastDomain = 232;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

double epoch_s() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }

// A program's exit code (-1: it could not start, or died of a signal) and its
// stdout and stderr. In its own process group, so that a Ctrl-C at the
// terminal reaches only airs_sweep.
struct Output {
  int rc = -1;
  std::string text;
};

Output capture(const std::vector<std::string>& args) {
  Output out;
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    out.text = "cannot create a pipe";
    return out;
  }
  std::vector<std::string> copy = args;
  std::vector<char*> argv;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&fa, fds[1], STDERR_FILENO);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  pid_t pid = -1;
  const int err = ::posix_spawnp(&pid, argv[0], &fa, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  ::close(fds[1]);
  if (err != 0) {
    ::close(fds[0]);
    out.text = "cannot run " + args[0] + ": " + std::strerror(err);
    return out;
  }
  char buf[4096];
  while (true) {
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n > 0) {
      out.text.append(buf, static_cast<std::size_t>(n));
    } else if (n == 0 || errno != EINTR) {
      break;
    }
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  out.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

std::string one_line(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

// squeue's view of the tasks of array `job`: nullopt when squeue failed
// (not an unknown job: Slurm forgets finished jobs after MinJobAge).
std::optional<std::vector<QueuedTask>> query_queue(const std::string& job, bool all_states, std::string* error) {
  std::vector<std::string> args = {"squeue", "--noheader", "--array", "--jobs=" + job, "--format=%K|%T|%N|%r"};
  if (all_states) args.insert(args.begin() + 3, "--states=all");
  const Output o = capture(args);
  if (o.rc == 0) return parse_squeue(o.text);
  if (o.text.find("Invalid job id") != std::string::npos) return std::vector<QueuedTask>{};
  if (error != nullptr) *error = "squeue: " + (o.rc < 0 ? one_line(o.text) : "exit code " + std::to_string(o.rc) + ": " + one_line(o.text));
  return std::nullopt;
}

fs::path last_job_file(const fs::path& out) { return out / "slurm" / "last_job"; }

// The domains a task may take: --domain .. --domain + --max-parallel - 1
// (at most that many tasks run at once, so each finds one), or up to the
// last DDS domain without a limit.
int domain_span(const RunCli& c) { return c.max_parallel > 0 ? c.max_parallel : kLastDomain - c.domain + 1; }

SlurmArray array_of(const Session& s, const std::vector<std::size_t>& runs) {
  SlurmArray a;
  a.out_dir = s.out();
  a.launcher = s.launcher();
  a.partition = s.cli().partition;
  a.max_parallel = s.cli().max_parallel;
  a.first_domain = s.cli().domain;
  a.domains = domain_span(s.cli());
  a.lock_dir = fs::absolute(s.cli().lock_dir);
  for (std::size_t i : runs) a.runs.push_back(&s.plan().runs[i]);
  return a;
}

std::vector<std::string> sbatch_command(const RunCli& c, const fs::path& script) {
  std::vector<std::string> args = {"sbatch", "--parsable"};
  args.insert(args.end(), c.sbatch_args.begin(), c.sbatch_args.end());
  args.push_back(script.string());
  return args;
}

std::vector<std::size_t> pending_runs(const Session& s) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < s.records().size(); ++i) {
    if (s.records()[i].status == RunStatus::kPending) out.push_back(i);
  }
  return out;
}

struct Task {
  std::size_t run = 0;            // index into the expanded plan
  bool started = false;           // its report said running (or final)
  bool resolved = false;          // concluded
  double started_epoch_s = 0;
  std::string slurm_state;        // the last state squeue gave
  double gone_since = -1;         // Session time it was first seen out of the queue without a final report
};

class SlurmSchedule {
 public:
  explicit SlurmSchedule(Session& s) : s_(s), log_(s.log()), records_(s.records()) {}

  int run() {
    const std::vector<std::size_t> todo = pending_runs(s_);
    const std::string plan_name = s_.plan().plan.file.filename().string();
    if (todo.empty()) {
      log_.info("{}: {} runs, every one finished earlier; nothing to submit", plan_name, records_.size());
      return s_.finish();
    }
    if (const std::string why = earlier_array_in_queue(s_, true); !why.empty()) {
      log_.error("{}", why);
      return kExitUsage;
    }
    fs::path script;
    try {
      for (std::size_t i : todo) {
        if (!records_[i].note.empty()) log_.info("{}: {}", s_.plan().runs[i].rel_dir.string(), records_[i].note);
        s_.prepare(i);
      }
      fs::create_directories(s_.out() / "slurm");
      script = s_.out() / "slurm" / "submit.sh";
      write_file_atomically(script, slurm_script(array_of(s_, todo)));
    } catch (const std::exception& e) {
      log_.error("{}", e.what());
      return kExitFailed;
    }
    const Output o = capture(sbatch_command(s_.cli(), script));
    job_ = o.rc == 0 ? parse_sbatch_job_id(o.text) : "";
    if (job_.empty()) {
      log_.error("sbatch {}: {}", o.rc < 0 ? "could not run" : "failed (exit code " + std::to_string(o.rc) + ")", one_line(o.text));
      return kExitFailed;
    }
    const fs::path kept = s_.out() / "slurm" / ("job" + job_ + ".sh");
    try {
      fs::rename(script, kept);
      write_file_atomically(last_job_file(s_.out()), job_ + "\n");
    } catch (const std::exception& e) {
      log_.warn("{}", e.what());
    }
    for (std::size_t t = 0; t < todo.size(); ++t) {
      tasks_.push_back(Task{todo[t], false, false, 0, "", -1});
      records_[todo[t]].job = job_ + "_" + std::to_string(t);
    }
    s_.write_status("running");
    const int mp = s_.cli().max_parallel;
    log_.info("{}: {} runs ({} finished earlier), {} to run as Slurm array {} ({}); {}; {}", plan_name, records_.size(),
              records_.size() - todo.size(), todo.size(), job_, mp > 0 ? "at most " + std::to_string(mp) + " at a time" : "no limit",
              kept.string(), (s_.out() / "sweep.yaml").string());
    follow();
    return s_.finish();
  }

 private:
  void follow() {
    int handled_signals = 0;
    Clock::time_point stop_at{};
    auto last_progress = Clock::now(), last_reports = Clock::time_point{}, last_queue = Clock::now();
    while (true) {
      const int signals = airs::launch::stop_signals();
      if (signals > handled_signals) {
        if (!s_.stopping()) {
          s_.stop();
          stop_at = Clock::now();
          log_.warn("interrupted: cancelling Slurm array {} (scancel); finished runs stay", job_);
          cancel({"scancel", job_});
        } else {
          log_.warn("interrupted again: SIGKILL to every task of array {}", job_);
          cancel({"scancel", "--full", "--signal=KILL", job_});
        }
        handled_signals = signals;
      }
      bool changed = false;
      if (seconds_since(last_reports) >= kReportPollS) {
        changed |= poll_reports();
        last_reports = Clock::now();
      }
      if (seconds_since(last_queue) >= (s_.stopping() ? kReportPollS : s_.cli().queue_poll_s)) {
        changed |= poll_queue();
        last_queue = Clock::now();
      }
      if (s_.stopping() && seconds_since(stop_at) > kGiveUpS) {
        log_.warn("array {} still has tasks after {}; not waiting for them (squeue --jobs={})", job_, format_duration(kGiveUpS), job_);
        for (Task& t : tasks_) {
          if (!t.resolved) resolve_lost(t, "still in the Slurm queue when airs_sweep stopped waiting");
        }
        changed = true;
      }
      if (changed) s_.write_status("running");
      if (std::all_of(tasks_.begin(), tasks_.end(), [](const Task& t) { return t.resolved; })) {
        if (s_.stopping()) drain(stop_at);
        break;
      }
      if (seconds_since(last_progress) >= s_.cli().progress_s) {
        log_.info("{}", progress_line());
        last_progress = Clock::now();
      }
      std::this_thread::sleep_for(kPoll);
    }
  }

  // After a cancel: until Slurm has cleaned up every task (COMPLETING), so
  // that nothing of the array runs when airs_sweep exits.
  void drain(Clock::time_point stop_at) {
    while (seconds_since(stop_at) < kGiveUpS) {
      const auto queue = query_queue(job_, false, nullptr);
      if (queue && std::none_of(queue->begin(), queue->end(), [](const QueuedTask& q) { return slurm_state_active(q.state); })) {
        return;
      }
      std::this_thread::sleep_for(std::chrono::duration<double>(kReportPollS));
    }
    log_.warn("array {} still has tasks in the queue after {} (squeue --jobs={})", job_, format_duration(kGiveUpS), job_);
  }

  void cancel(const std::vector<std::string>& args) {
    const Output o = capture(args);
    if (o.rc != 0) log_.error("{} failed: {}", args.front(), one_line(o.text));
  }

  // New reports: a task that started, or ended.
  bool poll_reports() {
    bool changed = false;
    for (std::size_t k = 0; k < tasks_.size(); ++k) {
      Task& t = tasks_[k];
      if (t.resolved) continue;
      const auto rep = read_task_report(task_report_path(s_.out(), job_, k));
      if (!rep) continue;
      RunRecord& rec = records_[t.run];
      if (!t.started) {
        t.started = true;
        t.started_epoch_s = rep->started_epoch_s;
        rec.status = RunStatus::kRunning;
        rec.node = rep->node;
        rec.domain = rep->domain;
        changed = true;
        if (rep->domain >= 0) log_.info("start {} on {} (domain {}, task {})", s_.plan().runs[t.run].rel_dir.string(), rep->node, rep->domain, rec.job);
      }
      if (!rep->final()) continue;
      t.resolved = true;
      changed = true;
      if (rep->domain < 0) {
        s_.lost(t.run, "task " + rec.job + ": " + rep->note, 0);
        continue;
      }
      airs::launch::ExitStatus st;
      st.exited = true;
      st.code = rep->exit_code;
      s_.conclude(t.run, st, rep->wall_s());
      if (rec.status != RunStatus::kDone && !rep->note.empty()) rec.note += " (" + rep->note + ")";
    }
    return changed;
  }

  // Tasks that left the queue without a final report.
  bool poll_queue() {
    std::string error;
    const auto queue = query_queue(job_, true, &error);
    if (!queue) {
      if (seconds_since(last_queue_warning_) > 60 || !warned_queue_) log_.warn("{} (trying again)", error);
      warned_queue_ = true;
      last_queue_warning_ = Clock::now();
      return false;
    }
    std::map<std::size_t, QueuedTask> by_task;
    for (const QueuedTask& q : *queue) by_task[q.task] = q;
    bool changed = poll_reports();
    const double now = s_.elapsed_s();
    for (std::size_t k = 0; k < tasks_.size(); ++k) {
      Task& t = tasks_[k];
      if (t.resolved) continue;
      const auto it = by_task.find(k);
      if (it != by_task.end()) t.slurm_state = it->second.state;
      if (it != by_task.end() && slurm_state_active(it->second.state)) {
        t.gone_since = -1;
        continue;
      }
      const std::string state = it != by_task.end() ? "Slurm state " + it->second.state : "gone from squeue";
      if (!t.started && it != by_task.end() && it->second.node.empty()) {
        resolve_lost(t, "task " + records_[t.run].job + " ended before it started (" + state + ")");
        changed = true;
      } else if (t.gone_since < 0) {
        t.gone_since = now;
      } else if (now - t.gone_since > kReportGraceS) {
        resolve_lost(t, "task " + records_[t.run].job + " left the queue (" + state + ") without its final report; see " +
                            task_output_path(s_.out(), job_, k).string());
        changed = true;
      }
    }
    return changed;
  }

  void resolve_lost(Task& t, const std::string& why) {
    t.resolved = true;
    s_.lost(t.run, why, t.started ? epoch_s() - t.started_epoch_s : 0);
  }

  std::string progress_line() const {
    std::vector<RunningNow> running;
    int queued = 0;
    const double now = epoch_s();
    for (const Task& t : tasks_) {
      if (t.resolved) continue;
      if (t.started) {
        running.push_back({t.run, std::max(now - t.started_epoch_s, 0.0)});
      } else {
        ++queued;
      }
    }
    const int mp = s_.cli().max_parallel;
    const int jobs = mp > 0 ? mp : std::max<int>(static_cast<int>(running.size()), 1);
    return s_.progress_line(running, jobs, ", " + std::to_string(queued) + " queued");
  }

  Session& s_;
  spdlog::logger& log_;
  std::vector<RunRecord>& records_;
  std::string job_;
  std::vector<Task> tasks_;  // index = array task id
  bool warned_queue_ = false;
  Clock::time_point last_queue_warning_{};
};

}  // namespace

std::string earlier_array_in_queue(const Session& s, bool need_squeue) {
  const std::string job = parse_sbatch_job_id(read_text(last_job_file(s.out())));
  if (job.empty()) return "";
  std::string error;
  const auto queue = query_queue(job, false, &error);
  if (!queue) {
    if (need_squeue) return "cannot check Slurm array " + job + " of an earlier airs_sweep on " + s.out().string() + ": " + error;
    s.log().warn("cannot check Slurm array {} of an earlier airs_sweep on {}: {}", job, s.out().string(), error);
    return "";
  }
  // A task that wrote its final report is only being cleaned up (COMPLETING).
  const auto active = std::count_if(queue->begin(), queue->end(), [&](const QueuedTask& q) {
    if (!slurm_state_active(q.state)) return false;
    const auto rep = read_task_report(task_report_path(s.out(), job, q.task));
    return !(rep && rep->final());
  });
  if (active == 0) return "";
  return "Slurm array " + job + " of an earlier airs_sweep on " + s.out().string() + " still has " + std::to_string(active) +
         " task(s) in the queue; wait for them or `scancel " + job + "`, then run again";
}

void SlurmExecutor::check(const Session& s) {
  const RunCli& c = s.cli();
  if (c.domain + domain_span(c) - 1 > kLastDomain) {
    throw airs::env::ConfigError("--domain: " + std::to_string(c.domain) + " + --max-parallel " + std::to_string(c.max_parallel) +
                                 " - 1 exceeds the last DDS domain id " + std::to_string(kLastDomain));
  }
}

int SlurmExecutor::dry_run(Session& s) {
  const auto& runs = s.plan().runs;
  const std::vector<std::size_t> todo = pending_runs(s);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RunRecord& r = s.records()[i];
    if (r.status == RunStatus::kSkipped) {
      std::printf("skip   %s (finished)\n", runs[i].rel_dir.string().c_str());
      continue;
    }
    const std::size_t task = static_cast<std::size_t>(std::find(todo.begin(), todo.end(), i) - todo.begin());
    std::printf("%s %s (array task %zu)\n", r.note.empty() ? "run   " : "rerun ", runs[i].rel_dir.string().c_str(), task);
    if (!r.note.empty()) std::printf("       (%s)\n", r.note.c_str());
  }
  if (!todo.empty()) {
    std::string line;
    for (const auto& a : sbatch_command(s.cli(), s.out() / "slurm" / "submit.sh")) {
      line += (line.empty() ? "" : " ") + airs::launch::shell_quote(a);
    }
    std::printf("\n%s\n\n%s", line.c_str(), slurm_script(array_of(s, todo)).c_str());
  }
  std::fflush(stdout);
  s.log().info("dry run: {} runs, {} to run as one Slurm array, {} finished; nothing written", runs.size(), todo.size(),
               runs.size() - todo.size());
  return kExitOk;
}

int SlurmExecutor::schedule(Session& s) { return SlurmSchedule(s).run(); }

}  // namespace airs::sweep
