#include "run_report.hpp"

#include <ctime>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "airs/state/files.hpp"

namespace airs::launch {

namespace {
std::string format_utc(std::chrono::system_clock::time_point t, const char* fmt) {
  const std::time_t tt = std::chrono::system_clock::to_time_t(t);
  std::tm tm{};
  gmtime_r(&tt, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, fmt, &tm);
  return buf;
}
}  // namespace

std::string utc_iso(std::chrono::system_clock::time_point t) { return format_utc(t, "%Y-%m-%dT%H:%M:%SZ"); }
std::string utc_stamp(std::chrono::system_clock::time_point t) { return format_utc(t, "%Y%m%dT%H%M%SZ"); }

void write_run_yaml(const std::filesystem::path& file, const RunReport& r, const std::vector<Child>& children) {
  YAML::Emitter e;
  e.SetDoublePrecision(6);
  e << YAML::BeginMap;
  e << YAML::Key << "run_id" << YAML::Value << r.run_id;
  e << YAML::Key << "run_dir" << YAML::Value << r.run_dir.string();
  e << YAML::Key << "launch_file" << YAML::Value << r.launch_file.string();
  e << YAML::Key << "domain" << YAML::Value << r.domain;
  e << YAML::Key << "mode" << YAML::Value << r.mode;
  e << YAML::Key << "actors" << YAML::Value << r.actors;
  e << YAML::Key << "episodes" << YAML::Value << r.episodes;
  e << YAML::Key << "status" << YAML::Value << r.status;
  e << YAML::Key << "exit_code" << YAML::Value << r.exit_code;
  if (!r.failure.empty()) e << YAML::Key << "failure" << YAML::Value << r.failure;
  e << YAML::Key << "start_time" << YAML::Value << utc_iso(r.start_time);
  e << YAML::Key << "end_time" << YAML::Value << utc_iso(r.end_time);
  e << YAML::Key << "wall_s" << YAML::Value << r.wall_s;
  e << YAML::Key << "run_s" << YAML::Value << r.run_s;
  e << YAML::Key << "total_steps" << YAML::Value << r.total_steps;
  e << YAML::Key << "expected_steps" << YAML::Value << r.expected_steps;
  e << YAML::Key << "steps_per_s" << YAML::Value << (r.run_s > 0 ? static_cast<double>(r.total_steps) / r.run_s : 0.0);
  e << YAML::Key << "launcher_peak_rss_kb" << YAML::Value << r.launcher_peak_rss_kb;
  e << YAML::Key << "nodes" << YAML::Value << YAML::BeginSeq;
  long total_rss = 0;
  int failed = 0;
  for (const Child& c : children) {
    e << YAML::BeginMap;
    e << YAML::Key << "name" << YAML::Value << c.name;
    e << YAML::Key << "actor" << YAML::Value;
    if (c.actor) {
      e << *c.actor;
    } else {
      e << YAML::Null;
    }
    e << YAML::Key << "pid" << YAML::Value << c.pid;
    if (c.pid < 0) {
      e << YAML::Key << "exit" << YAML::Value << "not started";
    } else if (c.running) {
      e << YAML::Key << "exit" << YAML::Value << "still running";
    } else {
      e << YAML::Key << "exit" << YAML::Value << c.status.describe();
      if (c.status.exited) {
        e << YAML::Key << "exit_code" << YAML::Value << c.status.code;
      } else {
        e << YAML::Key << "signal" << YAML::Value << c.status.signal;
      }
    }
    e << YAML::Key << "stopped_by" << YAML::Value
      << (c.signalled_kill ? "SIGKILL" : c.signalled_term ? "SIGTERM" : "itself");
    e << YAML::Key << "peak_rss_kb" << YAML::Value << c.peak_rss_kb;
    e << YAML::Key << "restarts" << YAML::Value << c.earlier_exits.size();
    if (!c.earlier_exits.empty()) e << YAML::Key << "earlier_exits" << YAML::Value << YAML::Flow << c.earlier_exits;
    e << YAML::Key << "log" << YAML::Value << c.log.string();
    e << YAML::EndMap;
    total_rss += c.peak_rss_kb;
    if (c.pid >= 0 && !c.running && !c.status.ok()) ++failed;
  }
  e << YAML::EndSeq;
  e << YAML::Key << "total" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "processes" << YAML::Value << children.size();
  e << YAML::Key << "not_ok" << YAML::Value << failed;
  e << YAML::Key << "peak_rss_kb" << YAML::Value << total_rss;
  e << YAML::Key << "restarts" << YAML::Value << r.restarts;
  e << YAML::EndMap;
  e << YAML::EndMap;
  // Whole or not at all: a full disk leaves no run.yaml rather than a cut one.
  state::write_file_atomic(file, std::string("# airs_launch run report. peak_rss_kb: ru_maxrss from wait4(); "
                                             "total.peak_rss_kb sums the nodes.\n") +
                                     e.c_str() + "\n");
}

}  // namespace airs::launch
