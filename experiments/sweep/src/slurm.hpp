// A sweep's unfinished runs as one Slurm job array: the batch script, the
// report each array task writes, and what squeue says about the tasks.
//
// Task i of the array runs the i-th run of the submission exactly as the
// local executor would (launch_command(), output to <rel_dir>.log), on the
// lowest DDS domain of [first_domain, first_domain + domains) that no other
// task holds on its node: the script holds an flock on <lock_dir>/<d>.lock
// (/tmp/airs_sweep_domains, node-local) while the launcher and its nodes run. It writes
// <out>/slurm/job<J>_task<i>.yaml when it starts (state running, node,
// domain, start time) and again when the launcher has exited (state done,
// failed or interrupted, end time, exit code). airs_sweep follows the array
// through those files and squeue; sacct would need the accounting daemon
// (slurmdbd), which a cluster may not run.
//
// Pure: text in, text out; no processes. Not thread-safe (yaml-cpp).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "plan.hpp"

namespace airs::sweep {

struct SlurmArray {
  std::filesystem::path out_dir;   // the sweep directory, absolute (on a file system every node sees)
  std::filesystem::path launcher;  // airs_launch, absolute (likewise)
  std::string job_name = "airs_sweep";
  std::string partition;           // "" = the cluster's default partition
  int max_parallel = 0;            // tasks running at once (the array's %N); 0 = no limit
  int first_domain = 20;           // DDS domains a task may take on its node: first_domain ...
  int domains = 1;                 // ... first_domain + domains - 1
  std::filesystem::path lock_dir = "/tmp/airs_sweep_domains";  // a node-local folder of <domain>.lock files
  std::vector<const RunSpec*> runs;  // array task i runs runs[i]
};

// "0-7%2" (or "0-7" without a limit) for n >= 1 tasks.
std::string array_range(std::size_t tasks, int max_parallel);

// The batch script (bash, with #SBATCH lines for the name, array, output
// files, working directory and partition).
std::string slurm_script(const SlurmArray& array);

// <out>/slurm/job<J>_task<i>.yaml and Slurm's output of the task beside it.
std::filesystem::path task_report_path(const std::filesystem::path& out_dir, const std::string& job, std::size_t task);
std::filesystem::path task_output_path(const std::filesystem::path& out_dir, const std::string& job, std::size_t task);

// What a task wrote about itself.
struct TaskReport {
  std::string state;          // running | done | failed | interrupted
  std::string node;           // hostname -s of the node it ran on
  int domain = -1;            // DDS domain it took (-1: none was free)
  double started_epoch_s = 0;  // Unix time, seconds
  double ended_epoch_s = 0;    // when the launcher exited (final states only)
  int exit_code = -1;          // the launcher's, as bash saw it (128 + n: signal n)
  std::string note;            // e.g. the signal the task got

  bool final() const { return state != "running"; }
  double wall_s() const { return ended_epoch_s - started_epoch_s; }
};
// nullopt when the file is missing, not (yet) complete or not a report.
std::optional<TaskReport> read_task_report(const std::filesystem::path& file);

// One line of `squeue --noheader --array --states=all --format=%K|%T|%N|%r`.
struct QueuedTask {
  std::size_t task = 0;  // array index
  std::string state;     // PENDING, RUNNING, COMPLETED, CANCELLED, TIMEOUT, ...
  std::string node;      // "" while pending (and for a task cancelled before it started)
  std::string reason;
};
// Lines that are not of that form are skipped.
std::vector<QueuedTask> parse_squeue(const std::string& text);

// A state in which the task may still run or write its report.
bool slurm_state_active(const std::string& state);

// The job id in `sbatch --parsable` output ("123" or "123;cluster");
// "" when there is none.
std::string parse_sbatch_job_id(const std::string& text);

}  // namespace airs::sweep
