#include "node_processes.hpp"

#include <signal.h>
#include <unistd.h>

#include <optional>

#include "airs/dds/runtime.hpp"

namespace airs::launch {

NodeProcesses::NodeProcesses(std::shared_ptr<spdlog::logger> log)
    : log_(std::move(log)), participant_ids_(airs::dds::kMaxParticipantId) {}

void NodeProcesses::configure(int domain, std::filesystem::path logs_dir) {
  domain_ = domain;
  logs_dir_ = std::move(logs_dir);
}

void NodeProcesses::start(Child& c) {
  c.env.clear();
  const auto id = participant_ids_.next();
  if (id) {
    c.env.push_back(std::string(airs::dds::kParticipantIdEnv) + "=" + std::to_string(*id));
  } else if (!ids_ran_out_) {
    ids_ran_out_ = true;
    log_->warn("more than {} node starts in this run: the next ones get Fast DDS's participant ids (a restarted node may "
               "then reuse a dead node's shared-memory ports)", airs::dds::kMaxParticipantId);
  }
  spawn(c);
  c.started_at = Clock::now();
  if (id) {
    participant_id_of_[c.pid] = *id;
    shm_.expect(c.pid, default_port_names(domain_, *id));
  }
}

void NodeProcesses::note_shm() {
  if (last_shm_note_ != Clock::time_point{} && Clock::now() - last_shm_note_ < std::chrono::seconds(1)) return;
  last_shm_note_ = Clock::now();
  std::vector<pid_t> pids = {::getpid()};
  for (const Child& c : children_) {
    if (c.running) pids.push_back(c.pid);
  }
  shm_.note(pids);
}

bool NodeProcesses::reap(Child& c) {
  const pid_t pid = c.pid;
  if (!launch::reap(c)) return false;
  const auto id = participant_id_of_.find(pid);
  const std::size_t n = shm_.release(pid, id == participant_id_of_.end() ? std::nullopt : std::optional<int>(id->second));
  if (id != participant_id_of_.end()) participant_id_of_.erase(id);
  if (n > 0) {
    log_->debug("{} ({}): removed {} shared-memory files it left", c.label(), c.status.describe(), n);
  }
  return true;
}

void NodeProcesses::respawn(Child& c, const std::string& how_it_ended) {
  c.earlier_exits.push_back(how_it_ended);
  c.signalled_term = c.signalled_kill = false;
  c.killed_because.clear();
  table_.forget(c.name, c.actor);
  start(c);
  log_->debug("restarted {} (pid {})", c.label(), c.pid);
}

std::string NodeProcesses::kill_because(Child& c, const std::string& why) {
  c.killed_because = why + " (killed by the launcher)";
  const std::string stacks = save_stacks(c);
  signal_child(c, SIGKILL);
  return c.label() + ": " + c.killed_because + "; " + stacks;
}

std::string NodeProcesses::save_stacks(const Child& c) const {
  return dump_stacks(c, logs_dir_ / (c.log.stem().string() + ".stacks.txt"));
}

}  // namespace airs::launch
