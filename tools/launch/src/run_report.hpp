// <run_dir>/run.yaml: what a run was and how it ended, per node and in total.
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "process.hpp"

namespace airs::launch {

struct RunReport {
  std::uint64_t run_id = 0;
  std::filesystem::path run_dir;
  std::filesystem::path launch_file;
  int domain = 0;
  std::string mode;
  int actors = 0;
  int episodes = 0;
  std::string status;            // ok | failed | interrupted
  int exit_code = 0;             // the launcher's
  std::string failure;           // one line; empty when ok
  std::chrono::system_clock::time_point start_time, end_time;
  double wall_s = 0.0;           // launcher start to end, seconds
  double run_s = 0.0;            // RUN_START to the last env_node exit, seconds (0: never started)
  long long total_steps = 0;     // short intervals seen on airs/step_outcome, all actors
  long long expected_steps = 0;  // actors x episodes x I x J
  int restarts = 0;               // restart: on-failure events
  long launcher_peak_rss_kb = 0;
};

void write_run_yaml(const std::filesystem::path& file, const RunReport& report, const std::vector<Child>& children);

// 2024-05-01T12:00:00Z
std::string utc_iso(std::chrono::system_clock::time_point t);
// 20240501T120000Z, for directory names.
std::string utc_stamp(std::chrono::system_clock::time_point t);

}  // namespace airs::launch
