// Child processes of the launcher: fork/exec into their own process group,
// output appended to a log file, reaped with wait4() for the exit status and
// peak RSS, signalled as a group.
//
// Each child gets its own process group, so a Ctrl-C at the terminal reaches
// only the launcher, which then stops the nodes in order (RUN_STOP, SIGTERM,
// SIGKILL); PR_SET_PDEATHSIG sends SIGTERM to a child whose launcher dies.
// Not thread-safe: one thread owns the children.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace airs::launch {

struct ExitStatus {
  bool exited = false;  // returned from main or called exit
  int code = 0;         // exit code, when exited
  int signal = 0;       // terminating signal, when !exited
  bool ok() const { return exited && code == 0; }
  std::string describe() const;  // "exit code 3" or "signal 9 (Killed)"
};

struct Child {
  std::string name;                 // node name
  std::optional<int> actor;         // set for per-actor nodes
  std::vector<std::string> argv;    // argv[0] is the executable
  std::filesystem::path log;        // stdout and stderr, appended
  int nice = 0;                     // added to the launcher's niceness before exec
  std::vector<std::string> env;     // "NAME=value" set for the child, on top of the launcher's environment
  pid_t pid = -1;
  bool running = false;
  ExitStatus status;
  long peak_rss_kb = 0;             // ru_maxrss of the reaped child, kB
  std::chrono::steady_clock::time_point exited_at;
  bool signalled_term = false;      // the launcher sent SIGTERM
  bool signalled_kill = false;      // the launcher sent SIGKILL
  std::vector<std::string> earlier_exits;  // how each earlier incarnation ended (restarts)
  // When this incarnation was started; why the launcher killed it, if it did.
  std::chrono::steady_clock::time_point started_at;
  std::string killed_because;

  // "env_node (actor 0)" or "learner".
  std::string label() const;
  // How the incarnation ended: the launcher's reason if it killed it, else
  // the exit status.
  std::string ended_how() const;
};

// Starts `c` (argv, log) and sets pid and running. Throws std::runtime_error
// when fork or exec fails (exec failure is reported through a pipe).
void spawn(Child& c);

// Non-blocking: reaps `c` if it has exited. Returns true when it did now.
bool reap(Child& c);

// Sends `sig` to the child's process group (and the child itself).
void signal_child(Child& c, int sig);

// Writes the stack of every thread of the running child `c` to `out` with
// gdb, when gdb is on PATH, waiting for it at most `timeout_s`. For a node the
// launcher is about to kill because it hangs (seen: inside Fast DDS at exit),
// so that the kill leaves a trace of where. Returns a phrase for the log:
// where the stacks are, or why there are none.
std::string dump_stacks(const Child& c, const std::filesystem::path& out, double timeout_s = 30.0);

// The last `lines` lines of a text file (empty if unreadable).
std::vector<std::string> tail_lines(const std::filesystem::path& file, std::size_t lines);

// One word of a shell command line, single-quoted when it needs to be (for
// printing the commands a supervisor would run).
std::string shell_quote(const std::string& s);

// SIGINT, SIGTERM and SIGHUP are counted, not acted on: a supervisor (the
// launcher, the sweep) polls the count in its loop and stops its children in
// order; a second signal hurries it. Async-signal-safe (two atomics).
void count_stop_signals();
int stop_signals();      // received since count_stop_signals()
int last_stop_signal();  // the newest one, 0 before any

// The build tree of the running executable, which lives at
// <build>/<dir>/<subdir>/<exe> (tools/launch/airs_launch,
// experiments/sweep/airs_sweep); the current directory if unknown.
std::filesystem::path build_root_of_self();

}  // namespace airs::launch
