// What every node executable shares: the common command-line options, logging
// to stderr and the run directory, the per-actor partitions, readiness and
// heartbeats.
//
// Data topics (states, actions, outcomes) travel in the DDS partition
// "actor_<id>", so an environment and its agents see only each other while a
// learner subscribes to "actor_*" and hears every actor. Control topics (run
// control, heartbeats, policy weights) use the default partition.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "airs/config/sections.hpp"
#include "airs/dds/runtime.hpp"
#include "airs/dds/validate.hpp"
#include "airs/protocol/sample_sizes.hpp"
#include "airs_mec.h"
#include "airs_mecPubSubTypes.h"

namespace airs::dds {

struct NodeCli {
  std::string config;                  // launch YAML
  std::string run_dir;                 // logs and outputs; empty: none
  int domain = 0;
  std::uint64_t run_id = 1;
  std::uint32_t actor = 0;
  std::string profiles;                // Fast DDS XML; default: dds_profiles.xml beside the config
  std::string participant_profile = "airs_participant";
  bool wait_start = false;             // wait for RUN_START from a launcher
};

// Adds --config, --run-dir, --domain, --run-id, --actor, --profiles,
// --participant-profile, --wait-start.
void add_node_options(CLI::App& app, NodeCli& cli, bool with_actor = true);

// Named logger to stderr and, with a run directory, to <run_dir>/logs/<name>.log.
// Level from SPDLOG_LEVEL (default info).
std::shared_ptr<spdlog::logger> make_logger(const std::string& name, const std::string& run_dir);

std::string partition_of(std::uint32_t actor);
inline constexpr const char* kAllActorsPartition = "actor_*";

// The node's participant from the CLI options, its data channel in
// `data_partition`.
std::unique_ptr<Participant> make_participant(const NodeCli& cli, const std::string& name,
                                              const std::string& data_partition);

msg::SampleHeader make_header(std::uint64_t run_id, std::uint32_t actor, int episode, int long_index, int short_index,
                              std::uint64_t seq);

// Counters a node reports in its heartbeat.
struct NodeCounters {
  std::atomic<std::uint64_t> received{0};
  std::atomic<std::uint64_t> rejected{0};
  std::atomic<std::uint64_t> published{0};
  std::atomic<std::uint64_t> lag{0};
  std::atomic<double> steps_per_s{0.0};
  std::atomic<int> state{0};  // index into kNodeStates
  std::atomic<std::uint64_t> steps{0};           // env: short intervals done
  std::atomic<int> episodes_done{0};             // env: episodes completed
  std::atomic<double> last_episode_reward{0.0};  // env: reward of the last completed episode
};
inline constexpr const char* kNodeStates[] = {"starting", "ready", "running", "done", "failed"};
enum NodeState : int { kStarting = 0, kReady = 1, kRunning = 2, kDone = 3, kFailed = 4 };

// Publishes a Heartbeat about once a second until destroyed.
class HeartbeatPublisher {
 public:
  HeartbeatPublisher(Participant& p, std::string node, std::uint64_t run_id, std::uint32_t actor,
                     const NodeCounters& counters);
  ~HeartbeatPublisher();
  void publish_now();

  // A write in progress this long ends the process (exit 1: a restart may help).
  static constexpr double kStuckWriteS = 60.0;

 private:
  void loop();
  void exit_if_a_write_is_stuck();
  Writer<msg::Heartbeat, msg::HeartbeatPubSubType> writer_;
  std::string node_;
  std::uint64_t run_id_;
  std::uint32_t actor_;
  const NodeCounters& counters_;
  std::uint64_t seq_ = 0;
  std::atomic<bool> stop_{false};
  std::mutex mu_;
  std::thread thread_;
};

// Receives RunControl; remembers whether START and STOP were seen.
class RunControlListener {
 public:
  RunControlListener(Participant& p, std::uint64_t run_id, std::string node);
  bool started() const { return started_.load(); }
  bool stopped() const { return stopped_.load(); }
  int matched() const { return reader_.matched(); }
  std::uint64_t checkpoints() const { return checkpoints_.load(); }

 private:
  std::atomic<bool> started_{false}, stopped_{false};
  std::atomic<std::uint64_t> checkpoints_{0};
  Reader<msg::RunControl, msg::RunControlPubSubType> reader_;
};

// Counts one received sample and checks it (and, with `fresh`, that its seq
// is newer than any seen from its actor). A failure is counted by kind and
// logged once per kind. True if the sample may be used.
template <typename T>
bool admit(const T& s, const Expected& e, SeqTracker* fresh, RejectCounter& rejects, NodeCounters& counters,
           const char* topic, spdlog::logger* log) {
  counters.received.fetch_add(1);
  Verdict v = check(s, e);
  if (v.ok() && fresh != nullptr && !fresh->accept(s.header().actor_id(), s.header().seq())) {
    v = {Reject::kStale, "seq " + std::to_string(s.header().seq()) + " is not newer than " +
                             std::to_string(fresh->last(s.header().actor_id()))};
  }
  if (v.ok()) return true;
  rejects.count(v.kind, topic, v.why, log);
  counters.rejected.store(rejects.total());
  return false;
}

// The life of a node that answers samples from its listeners (the agents):
// "ready" once `matched` holds, then serve until RUN_STOP or a signal, then "done".
void serve_until_stopped(NodeCounters& counters, const RunControlListener& control, const std::function<bool()>& matched);

// Called once a node's outputs are complete (its summary written): if the
// rest of its stop (status reads, entity and participant teardown) has not
// ended `limit` later, logs that it gives up on it, flushes the log and ends
// the process with exit code 0 without the rest. Seen three times in 50 agent
// runs on a loaded host: an agent that had written its summary never returned
// from Fast DDS 2.9.1 after RUN_STOP (the launcher then killed it and failed a
// finished run). Whatever is left undone is the operating system's to reclaim;
// the peers see the participant's lease expire.
inline constexpr std::chrono::milliseconds kStopHangLimit{10000};
void exit_if_stop_hangs(std::shared_ptr<spdlog::logger> log, std::chrono::milliseconds limit = kStopHangLimit);

// What every receiver of this run expects of a sample: the run id and the
// scenario's sizes, grid and clock (env::sample_sizes of the scenario).
Expected expected_for(const protocol::SampleSizes& sizes, std::uint64_t run_id);

// The launch-file sections every node accepts (besides scenario:).
inline const std::vector<std::string>& kLaunchSections = config::kLaunchFileSections;

// Writes <path> as YAML: the given `key: value` lines, the rejection counts
// by kind and the peak RSS. Whole or not at all (state::write_file_atomic:
// PATH.tmp, fsync, rename); a failure (a full disk) throws state::StateError
// naming the file and leaves the previous file.
void write_summary(const std::string& path, const std::vector<std::pair<std::string, std::string>>& fields,
                   const RejectCounter& rejects);

// The exit code for an exception that ends a node (config/exit_codes.hpp):
// ConfigError kExitUsage; state::StateError, and a std::system_error (a
// std::filesystem error, say) of a full disk or quota, kExitNoRestart; any
// other kExitFailed.
int exit_code_for(const std::exception& e);

// A node's main(): parses `app` (usage errors exit 2), installs the
// shutdown handlers and runs `run`; an exception ends it with one line
// naming the node and exit_code_for(e).
int node_main(CLI::App& app, int argc, char** argv, const char* node, const std::function<int()>& run);

}  // namespace airs::dds
