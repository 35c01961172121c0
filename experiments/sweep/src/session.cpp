#include "session.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>

#include "airs/env/config.hpp"
#include "launch_config.hpp"

namespace airs::sweep {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

int Session::run(Executor& executor) {
  t_start_ = Clock::now();
  try {
    plan_ = expand(load_plan(cli_.plan), cli_.profile);
    out_ = fs::absolute(cli_.out).lexically_normal();
    launcher_ = cli_.launcher.empty() ? airs::launch::build_root_of_self() / "tools" / "launch" / "airs_launch"
                                      : fs::absolute(cli_.launcher);
    executor.check(*this);
    validate_launch_files();
    if (::access(launcher_.c_str(), X_OK) != 0) {
      const std::string why = "no launcher " + launcher_.string() + " (build the target airs_launch, or give --launcher)";
      if (!cli_.dry_run) throw airs::env::ConfigError(why);
      log_->warn("{}", why);
    }
  } catch (const airs::env::ConfigError& e) {
    log_->error("{}", e.what());
    return kExitUsage;
  }
  inspect_all();
  if (cli_.dry_run) return executor.dry_run(*this);
  try {
    fs::create_directories(out_);
    lock_out_dir();
    write_file_atomically(out_ / "plan.yaml", expanded_plan_yaml(plan_));
    write_status("running");
  } catch (const airs::env::ConfigError& e) {
    log_->error("{}", e.what());
    return kExitUsage;
  } catch (const std::exception& e) {
    log_->error("{}", e.what());
    return kExitFailed;
  }
  airs::launch::count_stop_signals();
  const int rc = executor.schedule(*this);
  write_status(rc == kExitInterrupted ? "interrupted" : rc == kExitOk ? "done" : "failed");
  return rc;
}

double Session::elapsed_s() const { return std::chrono::duration<double>(Clock::now() - t_start_).count(); }

std::size_t Session::pending() const {
  return static_cast<std::size_t>(
      std::count_if(records_.begin(), records_.end(), [](const RunRecord& r) { return r.status == RunStatus::kPending; }));
}

// Every derived launch file must pass airs_launch's own checks (the
// launcher section and the scenario, strictly) before anything starts.
void Session::validate_launch_files() {
  const fs::path tmp = fs::temp_directory_path() / ("airs_sweep_check_" + std::to_string(::getpid()) + ".yaml");
  struct Remove {
    fs::path p;
    ~Remove() {
      std::error_code ec;
      fs::remove(p, ec);
    }
  } remove{tmp};
  for (const RunSpec& r : plan_.runs) {
    {
      std::ofstream out(tmp, std::ios::trunc);
      out << r.launch_yaml;
      if (!out) throw airs::env::ConfigError("cannot write " + tmp.string());
    }
    try {
      airs::launch::load_launch(tmp, {});
    } catch (const airs::env::ConfigError& e) {
      throw airs::env::ConfigError("run " + r.rel_dir.string() + ": " + e.what());
    } catch (const YAML::Exception& e) {
      throw airs::env::ConfigError("run " + r.rel_dir.string() + ": " + e.what());
    }
  }
}

// One airs_sweep per directory: another one would clean this one's runs.
void Session::lock_out_dir() {
  const fs::path lock = out_ / ".airs_sweep.lock";
  lock_fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd_ < 0) throw std::runtime_error("cannot open " + lock.string() + ": " + std::strerror(errno));
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    throw airs::env::ConfigError("--out: another airs_sweep is running on " + out_.string() + " (" + lock.string() + " is locked)");
  }
}

void Session::inspect_all() {
  records_.assign(plan_.runs.size(), RunRecord{});
  for (std::size_t i = 0; i < plan_.runs.size(); ++i) {
    const Inspection x = inspect(out_, plan_.runs[i]);
    RunRecord& r = records_[i];
    switch (x.state) {
      case DiskState::kDone:
        r.status = RunStatus::kSkipped;
        r.wall_s = x.wall_s;
        r.exit_code = 0;
        finished_s_.push_back(x.wall_s);
        break;
      case DiskState::kNew: break;
      case DiskState::kPartial: r.note = "rerun: " + x.why; break;
      case DiskState::kChanged: r.note = "rerun, plan changed: " + x.why; break;
    }
  }
}

void Session::prepare(std::size_t i) {
  const RunSpec& r = plan_.runs[i];
  clean(out_, r);
  fs::create_directories((out_ / r.rel_dir).parent_path());
  write_file_atomically(out_ / r.rel_launch(), r.launch_yaml);
}

void Session::conclude(std::size_t i, const airs::launch::ExitStatus& status, double wall_s) {
  const RunSpec& r = plan_.runs[i];
  RunRecord& rec = records_[i];
  rec.wall_s = wall_s;
  rec.exit_code = status.exited ? status.code : 128 + status.signal;
  const Inspection x = inspect(out_, r);
  if (status.ok() && x.state == DiskState::kDone) {
    rec.status = RunStatus::kDone;
    rec.note.clear();
    finished_s_.push_back(rec.wall_s);
    log_->info("done  {} in {}", r.rel_dir.string(), format_duration(rec.wall_s));
    return;
  }
  if (stopping_ || rec.exit_code == kExitInterrupted) {
    rec.status = RunStatus::kInterrupted;
    rec.note = "interrupted; rerun next time";
    log_->warn("interrupted {} after {}", r.rel_dir.string(), format_duration(rec.wall_s));
    return;
  }
  rec.status = RunStatus::kFailed;
  // The launcher's one-line verdict ("airs_launch: <node> failed: ...") and
  // the last line it quotes from that node's log, else its last error.
  std::string verdict, quoted, error;
  for (const auto& line : airs::launch::tail_lines(out_ / r.rel_log(), 30)) {
    if (line.rfind("airs_launch: ", 0) == 0) verdict = line.substr(13);
    if (line.rfind("  | ", 0) == 0) quoted = line.substr(4);
    if (line.find("[error]") != std::string::npos) error = line;
  }
  std::string why = verdict.empty() ? error : verdict + (quoted.empty() ? "" : " | " + quoted);
  rec.note = status.describe() + (status.ok() ? " but " + x.why : "") + (why.empty() ? "" : ": " + why);
  log_->error("FAILED {} ({}); see {}", r.rel_dir.string(), rec.note, (out_ / r.rel_log()).string());
}

void Session::lost(std::size_t i, const std::string& why, double wall_s) {
  const RunSpec& r = plan_.runs[i];
  RunRecord& rec = records_[i];
  rec.wall_s = wall_s;
  if (stopping_) {
    rec.status = RunStatus::kInterrupted;
    rec.note = "interrupted; rerun next time";
    log_->warn("interrupted {}{}", r.rel_dir.string(), wall_s > 0 ? " after " + format_duration(wall_s) : std::string());
    return;
  }
  rec.status = RunStatus::kFailed;
  rec.note = why;
  log_->error("FAILED {} ({})", r.rel_dir.string(), why);
}

std::string Session::progress_line(const std::vector<RunningNow>& running_now, int jobs, const std::string& extra) const {
  int finished = 0, failed = 0, pending = 0;
  for (const RunRecord& r : records_) {
    finished += r.status == RunStatus::kDone || r.status == RunStatus::kSkipped;
    failed += r.status == RunStatus::kFailed;
    pending += r.status == RunStatus::kPending;
  }
  std::vector<RunningRun> running;
  std::string current;
  for (const RunningNow& a : running_now) {
    const RunSpec& r = plan_.runs[a.run];
    RunningRun rr;
    rr.elapsed_s = a.elapsed_s;
    rr.episodes_done = episodes_written(out_ / r.rel_dir);
    rr.episodes = r.episodes;
    running.push_back(rr);
    current += " | " + r.rel_dir.string() + " ep " + std::to_string(rr.episodes_done) + "/" + std::to_string(r.episodes) +
               " " + format_duration(rr.elapsed_s);
  }
  return "runs " + std::to_string(finished) + "/" + std::to_string(records_.size()) + " done" +
         (failed > 0 ? ", " + std::to_string(failed) + " failed" : "") + ", " + std::to_string(running_now.size()) +
         " running" + extra + ", ETA " + format_duration(eta_s(finished_s_, running, pending, jobs)) + current;
}

void Session::write_status(const std::string& state) {
  try {
    write_file_atomically(out_ / "sweep.yaml", sweep_yaml(plan_, records_, state, elapsed_s()));
  } catch (const std::exception& e) {
    log_->error("{}", e.what());
  }
}

int Session::finish() {
  int failed = 0, done = 0, skipped = 0;
  for (const RunRecord& r : records_) {
    failed += r.status == RunStatus::kFailed;
    done += r.status == RunStatus::kDone;
    skipped += r.status == RunStatus::kSkipped;
  }
  log_->info("{} runs: {} done now, {} finished earlier, {} failed{} in {}; {}", records_.size(), done, skipped, failed,
             stopping_ ? ", interrupted" : "", format_duration(elapsed_s()), (out_ / "sweep.yaml").string());
  if (stopping_) return kExitInterrupted;
  return failed > 0 ? kExitFailed : kExitOk;
}

}  // namespace airs::sweep
