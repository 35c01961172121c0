#include "run_state.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

namespace airs::sweep {

namespace fs = std::filesystem;

std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return "";
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

int episodes_written(const fs::path& run_dir, int actor) {
  std::ifstream in(run_dir / "metrics" / ("episodes_actor" + std::to_string(actor) + ".csv"));
  if (!in) return 0;
  std::string line;
  int rows = -1;  // the header
  while (std::getline(in, line)) {
    if (!line.empty()) ++rows;
  }
  return std::max(rows, 0);
}

Inspection inspect(const fs::path& out_dir, const RunSpec& run) {
  Inspection x;
  const fs::path dir = out_dir / run.rel_dir;
  const fs::path launch = out_dir / run.rel_launch();
  const fs::path log = out_dir / run.rel_log();
  std::error_code ec;
  if (!fs::exists(dir, ec) && !fs::exists(launch, ec) && !fs::exists(log, ec)) return x;
  x.state = DiskState::kPartial;
  const fs::path report = dir / "run.yaml";
  if (!fs::is_regular_file(report, ec)) {
    x.why = "no run.yaml";
    return x;
  }
  YAML::Node r;
  try {
    r = YAML::LoadFile(report.string());
  } catch (const YAML::Exception& e) {
    x.why = "unreadable run.yaml (" + std::string(e.what()) + ")";
    return x;
  }
  int exit_code = -1;
  try {
    if (r.IsMap() && r["exit_code"].IsDefined()) exit_code = r["exit_code"].as<int>();
  } catch (const YAML::Exception&) {
  }
  if (exit_code != 0) {
    const std::string status = r.IsMap() && r["status"].IsDefined() && r["status"].IsScalar() ? r["status"].Scalar() : "?";
    x.why = "run.yaml: status " + status + ", exit code " + std::to_string(exit_code);
    return x;
  }
  for (int a = 0; a < run.actors; ++a) {
    const int n = episodes_written(dir, a);
    if (n < run.episodes) {
      x.why = "metrics/episodes_actor" + std::to_string(a) + ".csv has " + std::to_string(n) + " of " +
              std::to_string(run.episodes) + " episodes";
      return x;
    }
  }
  if (!fs::is_regular_file(launch, ec)) {
    x.state = DiskState::kChanged;
    x.why = "no " + launch.filename().string() + " beside it";
    return x;
  }
  if (read_text(launch) != run.launch_yaml) {
    x.state = DiskState::kChanged;
    x.why = launch.filename().string() + " differs from what the plan derives now";
    return x;
  }
  x.state = DiskState::kDone;
  try {
    if (r["wall_s"].IsDefined()) x.wall_s = r["wall_s"].as<double>();
  } catch (const YAML::Exception&) {
  }
  return x;
}

void clean(const fs::path& out_dir, const RunSpec& run) {
  std::error_code ec;
  fs::remove_all(out_dir / run.rel_dir, ec);
  if (ec) throw std::runtime_error("cannot remove " + (out_dir / run.rel_dir).string() + ": " + ec.message());
  for (const fs::path& f : {out_dir / run.rel_launch(), out_dir / run.rel_log()}) {
    fs::remove(f, ec);
    if (ec) throw std::runtime_error("cannot remove " + f.string() + ": " + ec.message());
  }
}

std::vector<std::string> launch_command(const fs::path& launcher, const fs::path& out_dir, const RunSpec& run,
                                        const std::string& domain) {
  return {launcher.string(), (out_dir / run.rel_launch()).string(), "--run-dir", (out_dir / run.rel_dir).string(),
          "--domain", domain, "--quiet", "--episodes", std::to_string(run.episodes)};
}

double eta_s(const std::vector<double>& finished_s, const std::vector<RunningRun>& running, int pending, int jobs) {
  jobs = std::max(jobs, 1);
  if (running.empty() && pending == 0) return 0.0;
  double mean = 0;
  if (!finished_s.empty()) {
    for (double s : finished_s) mean += s;
    mean /= static_cast<double>(finished_s.size());
  } else {
    // No finished run yet: the mean of the running runs' projected durations.
    int n = 0;
    for (const RunningRun& r : running) {
      if (r.episodes_done <= 0 || r.episodes <= 0) continue;
      mean += r.elapsed_s * r.episodes / std::min(r.episodes_done, r.episodes);
      ++n;
    }
    if (n == 0) return -1.0;
    mean /= n;
  }
  double work = pending * mean;
  for (const RunningRun& r : running) work += std::max(mean - r.elapsed_s, 0.0);
  return work / jobs;
}

std::string format_duration(double s) {
  if (s < 0 || !std::isfinite(s)) return "?";
  const long t = std::lround(s);
  char buf[32];
  if (t >= 3600) {
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t % 3600) / 60);
  } else if (t >= 60) {
    std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%lds", t);
  }
  return buf;
}

const char* to_string(RunStatus s) {
  switch (s) {
    case RunStatus::kPending: return "pending";
    case RunStatus::kRunning: return "running";
    case RunStatus::kSkipped: return "skipped";
    case RunStatus::kDone: return "done";
    case RunStatus::kFailed: return "failed";
    case RunStatus::kInterrupted: return "interrupted";
  }
  return "?";
}

std::string sweep_yaml(const ExpandedPlan& plan, const std::vector<RunRecord>& records, const std::string& state,
                       double elapsed_s) {
  YAML::Emitter e;
  e.SetDoublePrecision(6);
  int counts[6] = {0, 0, 0, 0, 0, 0};
  for (const RunRecord& r : records) ++counts[static_cast<int>(r.status)];
  e << YAML::BeginMap;
  e << YAML::Key << "plan_file" << YAML::Value << plan.plan.file.string();
  e << YAML::Key << "profile" << YAML::Value << plan.profile;
  e << YAML::Key << "state" << YAML::Value << state;
  e << YAML::Key << "elapsed_s" << YAML::Value << elapsed_s;
  e << YAML::Key << "runs_total" << YAML::Value << records.size();
  e << YAML::Key << "counts" << YAML::Value << YAML::Flow << YAML::BeginMap;
  for (RunStatus s : {RunStatus::kDone, RunStatus::kSkipped, RunStatus::kFailed, RunStatus::kInterrupted,
                      RunStatus::kRunning, RunStatus::kPending}) {
    e << YAML::Key << to_string(s) << YAML::Value << counts[static_cast<int>(s)];
  }
  e << YAML::EndMap;
  e << YAML::Key << "runs" << YAML::Value << YAML::BeginSeq;
  for (std::size_t i = 0; i < records.size() && i < plan.runs.size(); ++i) {
    const RunRecord& r = records[i];
    e << YAML::Flow << YAML::BeginMap;
    e << YAML::Key << "dir" << YAML::Value << plan.runs[i].rel_dir.string();
    e << YAML::Key << "status" << YAML::Value << to_string(r.status);
    e << YAML::Key << "wall_s" << YAML::Value << r.wall_s;
    if (r.exit_code >= 0) e << YAML::Key << "exit_code" << YAML::Value << r.exit_code;
    if (r.domain >= 0) e << YAML::Key << "domain" << YAML::Value << r.domain;
    if (!r.node.empty()) e << YAML::Key << "node" << YAML::Value << r.node;
    if (!r.job.empty()) e << YAML::Key << "job" << YAML::Value << r.job;
    if (!r.note.empty()) e << YAML::Key << "note" << YAML::Value << r.note;
    e << YAML::EndMap;
  }
  e << YAML::EndSeq << YAML::EndMap;
  return "# airs_sweep status: per run its status (done = ran now, skipped = finished earlier), wall seconds and exit code.\n" +
         std::string(e.c_str()) + "\n";
}

void write_file_atomically(const fs::path& file, const std::string& text) {
  const fs::path tmp = file.string() + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) throw std::runtime_error("cannot rename " + tmp.string() + " to " + file.string() + ": " + ec.message());
}

}  // namespace airs::sweep
