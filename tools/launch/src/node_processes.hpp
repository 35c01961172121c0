// The launcher's node processes and what it keeps about each: the children
// of the run (process.hpp), the participant id each incarnation gets, the
// shared-memory files each owns (shm.hpp) and what airs/heartbeat said of it
// (HeartbeatTable). The supervisor (launcher.hpp) decides when to start,
// restart and kill them; this says how. Not thread-safe except the heartbeat
// table, which a DDS listener fills.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "console.hpp"
#include "process.hpp"
#include "shm.hpp"

namespace airs::launch {

class NodeProcesses {
 public:
  explicit NodeProcesses(std::shared_ptr<spdlog::logger> log);

  // The run's DDS domain (its shared-memory port names) and where a hung
  // node's stacks go; before the first start().
  void configure(int domain, std::filesystem::path logs_dir);

  std::vector<Child>& all() { return children_; }
  const std::vector<Child>& all() const { return children_; }
  HeartbeatTable& heartbeats() { return table_; }
  const HeartbeatTable& heartbeats() const { return table_; }

  // Starts `c`. Every incarnation gets a participant id no earlier process
  // of the run had, so its shared-memory ports are new ones.
  void start(Child& c);
  // start() again after an earlier incarnation ended `how_it_ended`; it
  // starts unheard.
  void respawn(Child& c, const std::string& how_it_ended);
  // reap(), and the shared-memory files of a child that has ended go with it.
  bool reap(Child& c);
  // SIGKILL, so that the restart policy can act on the node (it is reaped
  // as a death). Returns what happened, for run.yaml.
  std::string kill_because(Child& c, const std::string& why);
  // Before a hung node is killed: where each of its threads is (dump_stacks).
  std::string save_stacks(const Child& c) const;
  // Nothing heard on airs/heartbeat from this incarnation yet.
  bool unheard(const Child& c) const { return table_.get(c.name, c.actor).state.empty(); }

  // What the running children (and the launcher's own participant) own in
  // /dev/shm, looked at every second. A node killed while it had a peer's
  // port open leaves that port's reference count up, so Fast DDS never
  // removes the peer's port either: the launcher removes whatever is left of
  // all of them at the end (release_all_shm()).
  void note_shm();
  std::size_t release_all_shm() { return shm_.release_all(); }

 private:
  using Clock = std::chrono::steady_clock;
  std::shared_ptr<spdlog::logger> log_;
  int domain_ = 0;
  std::filesystem::path logs_dir_;
  std::vector<Child> children_;
  ParticipantIds participant_ids_;
  std::map<pid_t, int> participant_id_of_;  // of the running children
  bool ids_ran_out_ = false;
  ShmLedger shm_;
  Clock::time_point last_shm_note_{};
  HeartbeatTable table_;
};

}  // namespace airs::launch
