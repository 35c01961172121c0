// The launcher: starts the node set of a launch YAML on this host and runs it
// to the end (main.cpp has the command line, help.cpp its help).
//
// Sequence: resolve the launch file into <run_dir>/config.yaml, spawn every
// node with --wait-start, wait until each reports "ready" on airs/heartbeat and
// has matched the run-control writer, publish RUN_START, show progress from
// the heartbeats, and when every env_node has exited 0 publish RUN_STOP,
// wait for the rest, write run.yaml. Any node failing first stops the run.
//
// Its parts: launcher.cpp sets the run up (config, run directory, the
// nodes' command lines), wires it to DDS and writes the report;
// supervise.cpp is the supervisor (ready, running, restarts, the orderly
// and the hurried stop); node_processes.hpp keeps the processes. One thread.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "airs/config/exit_codes.hpp"
#include "airs/dds/node.hpp"
#include "airs/state/files.hpp"
#include "console.hpp"
#include "launch_config.hpp"
#include "node_processes.hpp"
#include "progress.hpp"

namespace airs::launch {

// The launcher's exit codes are the nodes' (airs/config/exit_codes.hpp).
using config::kExitFailed;
using config::kExitInterrupted;
using config::kExitNoRestart;
using config::kExitOk;
using config::kExitUsage;

using Clock = std::chrono::steady_clock;
inline constexpr auto kPoll = std::chrono::milliseconds(50);
inline constexpr double kResendS = 2.0;  // RUN_START / RUN_STOP re-sent this often while unanswered
inline constexpr std::size_t kTailLines = 10;

inline double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

inline std::string fmt_s(double s) {
  std::ostringstream o;
  o << s << " s";
  return o.str();
}

struct Cli {
  std::string launch_file;
  std::string run_dir;
  std::string build_dir;
  Overrides overrides;
  bool quiet = false;
  bool dry_run = false;
  bool resume = false;
};

class Launcher {
 public:
  Launcher(Cli cli, std::shared_ptr<spdlog::logger> log)
      : cli_(std::move(cli)), log_(log), console_(cli_.quiet), nodes_(std::move(log)) {}

  // The whole run; its exit code (airs/config/exit_codes.hpp).
  int run();

 private:
  using RunControlWriter = airs::dds::Writer<airs::msg::RunControl, airs::msg::RunControlPubSubType>;

  // ---- set-up (launcher.cpp) ----------------------------------------------
  void check_executables();
  void make_run_dir();
  void write_security_profiles();
  std::string node_profiles(const std::string& identity) const;
  void build_children();
  std::vector<std::string> argv_of(const NodeSpec& n, std::optional<int> actor) const;
  int run_nodes();
  void publish(airs::msg::RunCommand command);
  bool finish_report(int rc);

  // ---- the supervisor (supervise.cpp) -------------------------------------
  int wait_ready(Clock::time_point since);
  std::string readers_hint(const std::vector<std::string>& waiting) const;
  int supervise();
  int restart(Child& dead);
  std::string kill_silent(Child& c);
  int interrupt();
  int fail(const Child& c, const std::string& when);
  void shutdown(double grace_s);

  Cli cli_;
  std::shared_ptr<spdlog::logger> log_;
  Console console_;
  LaunchConfig config_;
  std::filesystem::path run_dir_;
  std::optional<airs::state::DirLock> lock_;  // on run_dir_, for as long as this launcher runs
  int resume_episode_ = 0;  // --resume or a restart: episodes per actor already done
  bool resume_learner_ = false;  // the learner loads its checkpoint
  int restarts_ = 0;             // restart: on-failure, so far
  std::uint64_t run_id_ = 0;
  NodeProcesses nodes_;
  std::unique_ptr<Progress> progress_;
  RunControlWriter* control_ = nullptr;
  std::uint64_t control_seq_ = 0;
  std::chrono::system_clock::time_point wall_start_;
  Clock::time_point t_start_, t_run_;
  double run_s_ = 0.0;
  bool started_ = false;
  bool interrupted_ = false;
  std::string failure_;
};

}  // namespace airs::launch
