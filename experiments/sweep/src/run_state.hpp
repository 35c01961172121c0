// What is on disk for each run of a sweep, and the bookkeeping around it.
//
// A run lives in <out>/<rel_dir>/ (the airs_launch run directory), beside its
// derived launch file <rel_dir>.yaml and the launcher's output <rel_dir>.log.
// It is finished when run.yaml says exit_code 0, every actor's
// metrics/episodes_actor<a>.csv holds the run's episodes, and the launch file
// beside it is the one the plan derives now. Anything else that exists is
// partial (interrupted, failed, or from a changed plan) and is removed before
// the run starts again.
//
// Filesystem only: no processes. Not thread-safe.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "plan.hpp"

namespace airs::sweep {

enum class DiskState {
  kNew,      // nothing on disk
  kDone,     // finished with this plan's launch file
  kPartial,  // started, not finished (interrupted, failed, cut short)
  kChanged,  // finished, but from another launch file (the plan or the base changed)
};

struct Inspection {
  DiskState state = DiskState::kNew;
  std::string why;     // for kPartial and kChanged: what is missing or different
  double wall_s = 0;   // for kDone: run.yaml wall_s
};

Inspection inspect(const std::filesystem::path& out_dir, const RunSpec& run);

// Removes the run directory, its launch file and its log (whatever exists).
void clean(const std::filesystem::path& out_dir, const RunSpec& run);

// Completed episodes in metrics/episodes_actor<actor>.csv of a run directory
// (data lines after the header; 0 when the file is missing).
int episodes_written(const std::filesystem::path& run_dir, int actor = 0);

// The airs_launch command of one run: its derived launch file, run
// directory, DDS domain, --quiet and its episodes. The local executor runs it;
// a Slurm task runs it with the domain it took on its node.
std::vector<std::string> launch_command(const std::filesystem::path& launcher, const std::filesystem::path& out_dir,
                                        const RunSpec& run, const std::string& domain);

// Seconds until the plan is done with `jobs` runs at a time, from the mean
// duration of finished runs: the running ones need what is left of that mean
// (at least 0 each), the pending ones the mean each. Without finished runs,
// each running run's own pace (elapsed / fraction of episodes done) stands in
// for the mean. Returns a negative value when there is nothing to go on.
struct RunningRun {
  double elapsed_s = 0;
  int episodes_done = 0;
  int episodes = 1;
};
double eta_s(const std::vector<double>& finished_s, const std::vector<RunningRun>& running, int pending, int jobs);

// "1h02m", "4m05s", "12s", "?" (negative).
std::string format_duration(double s);

// The status of one run in sweep.yaml.
enum class RunStatus { kPending, kRunning, kSkipped, kDone, kFailed, kInterrupted };
const char* to_string(RunStatus s);

struct RunRecord {
  RunStatus status = RunStatus::kPending;
  double wall_s = 0;    // this invocation's time for done/failed/interrupted, run.yaml's for skipped
  int exit_code = -1;   // the launcher's, once it exited
  int domain = -1;      // DDS domain it ran on
  std::string node;     // Slurm: the node it ran on ("" for the local executor)
  std::string job;      // Slurm: <array job id>_<task> ("" for the local executor)
  std::string note;     // why it was rerun, or the failure
};

// The text of <out>/sweep.yaml.
std::string sweep_yaml(const ExpandedPlan& plan, const std::vector<RunRecord>& records, const std::string& state,
                       double elapsed_s);

// Writes `text` to `file` through a temporary file and a rename.
void write_file_atomically(const std::filesystem::path& file, const std::string& text);

// The whole content of a file ("" when unreadable).
std::string read_text(const std::filesystem::path& file);

}  // namespace airs::sweep
