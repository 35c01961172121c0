// One `airs_sweep run`: what every executor shares. The Session expands the
// plan, checks every derived launch file as airs_launch would, finds what is
// finished on disk, locks the sweep directory, writes plan.yaml and
// sweep.yaml, prepares a run before it starts and judges it when its
// launcher has exited; an Executor decides where and when the launchers run
// (LocalExecutor: child processes on this host; SlurmExecutor: a job array).
// Either way the sweep directory is the same, so resume and aggregate do not
// depend on the executor.
//
// One thread; not thread-safe.
#pragma once

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "airs/config/exit_codes.hpp"
#include "plan.hpp"
#include "process.hpp"
#include "run_state.hpp"

namespace airs::sweep {

using airs::config::kExitFailed;
using airs::config::kExitInterrupted;
using airs::config::kExitOk;
using airs::config::kExitUsage;

struct RunCli {
  std::string plan;
  std::string profile;
  std::string out;
  std::string launcher;
  std::string executor = "local";  // local | slurm
  int jobs = 2;                    // local: runs at a time
  int domain = 20;                 // local: domain of job slot 0; slurm: the first domain a task may take
  double progress_s = 5.0;
  bool dry_run = false;
  // Slurm only.
  std::string partition;
  int max_parallel = 0;            // 0: no limit
  std::vector<std::string> sbatch_args;
  double queue_poll_s = 10.0;      // seconds between squeue calls
  std::string lock_dir = "/tmp/airs_sweep_domains";  // node-local folder of the DDS domain locks
};

// A run under way, for the progress line.
struct RunningNow {
  std::size_t run = 0;   // index into the expanded plan
  double elapsed_s = 0;
};

class Session;

class Executor {
 public:
  virtual ~Executor() = default;
  // Checks of the command line that need the plan; throws ConfigError.
  virtual void check(const Session& s) = 0;
  // Prints what would run; writes nothing.
  virtual int dry_run(Session& s) = 0;
  // Runs every pending run (status kPending); returns Session::finish(),
  // or kExitUsage / kExitFailed when nothing could start.
  virtual int schedule(Session& s) = 0;
};

class Session {
 public:
  Session(RunCli cli, std::shared_ptr<spdlog::logger> log) : cli_(std::move(cli)), log_(std::move(log)) {}

  int run(Executor& executor);

  const RunCli& cli() const { return cli_; }
  spdlog::logger& log() const { return *log_; }
  const ExpandedPlan& plan() const { return plan_; }
  const std::filesystem::path& out() const { return out_; }
  const std::filesystem::path& launcher() const { return launcher_; }
  std::vector<RunRecord>& records() { return records_; }
  const std::vector<RunRecord>& records() const { return records_; }
  std::size_t pending() const;

  // Removes what an earlier attempt left of run i and writes its derived
  // launch file (before its launcher starts or its task is submitted).
  void prepare(std::size_t i);
  // Run i's launcher exited with `status` after `wall_s`: done (exit 0 and
  // finished on disk), interrupted (while stopping, or exit 130) or failed
  // (with the launcher's verdict from <rel_dir>.log in the note).
  void conclude(std::size_t i, const airs::launch::ExitStatus& status, double wall_s);
  // Run i ended without its launcher telling: interrupted while stopping,
  // else failed with `why`.
  void lost(std::size_t i, const std::string& why, double wall_s);

  // "runs 3/8 done, 2 running, ETA 12s | random/N_A=4/seed1 ep 1/3 4s ..."
  std::string progress_line(const std::vector<RunningNow>& running, int jobs, const std::string& extra = "") const;
  void write_status(const std::string& state);

  // Logs the totals; the exit status: interrupted, a run failed, or all done.
  int finish();

  void stop() { stopping_ = true; }
  bool stopping() const { return stopping_; }
  double elapsed_s() const;

 private:
  void validate_launch_files();
  void lock_out_dir();
  void inspect_all();

  RunCli cli_;
  std::shared_ptr<spdlog::logger> log_;
  ExpandedPlan plan_;
  std::filesystem::path out_;
  std::filesystem::path launcher_;
  std::vector<RunRecord> records_;
  std::vector<double> finished_s_;
  bool stopping_ = false;
  int lock_fd_ = -1;  // held (flock) until exit
  std::chrono::steady_clock::time_point t_start_;
};

}  // namespace airs::sweep
