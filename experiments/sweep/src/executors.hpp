// The two places a sweep's launchers can run.
//
// LocalExecutor keeps --jobs launchers going on this host, each in its own
// job slot j on DDS domain --domain + j; Ctrl-C sends SIGINT to each (they
// stop their nodes), a second one hurries them, and after 90 s they get
// SIGKILL.
//
// SlurmExecutor submits the pending runs as one job array (slurm.hpp: the
// script and the task reports), follows it through the reports and squeue,
// and on Ctrl-C cancels it (scancel). It needs sbatch, squeue and scancel on
// PATH and the sweep directory and the build on a file system every node
// sees.
#pragma once

#include "session.hpp"

namespace airs::sweep {

class LocalExecutor : public Executor {
 public:
  void check(const Session& s) override;
  int dry_run(Session& s) override;
  int schedule(Session& s) override;
};

class SlurmExecutor : public Executor {
 public:
  void check(const Session& s) override;
  int dry_run(Session& s) override;
  int schedule(Session& s) override;
};

// When <out>/slurm/last_job names an array that still has tasks in the Slurm
// queue: why the sweep must not start (it would clean their runs); else "".
// Without a working squeue: an error when `need_squeue`, else a warning.
std::string earlier_array_in_queue(const Session& s, bool need_squeue);

}  // namespace airs::sweep
