#include "slurm.hpp"

#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "process.hpp"
#include "run_state.hpp"

namespace airs::sweep {

namespace fs = std::filesystem;

namespace {

constexpr const char* kDomainArg = "\x01domain";  // stands for the task's domain in launch_command()

std::string q(const std::string& s) { return airs::launch::shell_quote(s); }

}  // namespace

std::string array_range(std::size_t tasks, int max_parallel) {
  if (tasks == 0) throw std::invalid_argument("array_range: no tasks");
  std::string r = "0-" + std::to_string(tasks - 1);
  if (max_parallel > 0) r += "%" + std::to_string(max_parallel);
  return r;
}

fs::path task_report_path(const fs::path& out_dir, const std::string& job, std::size_t task) {
  return out_dir / "slurm" / ("job" + job + "_task" + std::to_string(task) + ".yaml");
}

fs::path task_output_path(const fs::path& out_dir, const std::string& job, std::size_t task) {
  return out_dir / "slurm" / ("job" + job + "_task" + std::to_string(task) + ".out");
}

std::string slurm_script(const SlurmArray& a) {
  if (a.runs.empty()) throw std::invalid_argument("slurm_script: no runs");
  const int last_domain = a.first_domain + a.domains - 1;
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# airs_sweep run --executor slurm: one array task per run (experiments/sweep/README.md).\n"
    << "# Task i runs airs_launch on run i's derived launch file, as the local executor does,\n"
    << "# on the lowest DDS domain of " << a.first_domain << ".." << last_domain
    << " that no other task holds on its node, and reports\n"
    << "# node, domain, times and exit code in slurm/job<J>_task<i>.yaml for airs_sweep.\n"
    << "#SBATCH --job-name=" << a.job_name << "\n"
    << "#SBATCH --array=" << array_range(a.runs.size(), a.max_parallel) << "\n"
    << "#SBATCH --output=" << (a.out_dir / "slurm" / "job%A_task%a.out").string() << "\n"
    << "#SBATCH --chdir=" << a.out_dir.string() << "\n";
  if (!a.partition.empty()) s << "#SBATCH --partition=" << a.partition << "\n";
  s << "set -u\n"
    << "LC_NUMERIC=C  # a dot in $EPOCHREALTIME\n"
    << "sweep_dir=" << q(a.out_dir.string()) << "\n"
    << "task=${SLURM_ARRAY_TASK_ID:?not an array task}\n"
    << "report=\"$sweep_dir/slurm/job${SLURM_ARRAY_JOB_ID}_task${task}.yaml\"\n"
    << "runs=(\n";
  for (const RunSpec* r : a.runs) s << "  " << q(r->rel_dir.string()) << "\n";
  s << ")\n"
    << "if [ \"$task\" -ge ${#runs[@]} ]; then echo \"airs_sweep: no run for array task $task\" >&2; exit 2; fi\n"
    << "run=${runs[$task]}\n"
    << "\n"
    << "launch() {  # run $task's airs_launch on DDS domain $1\n"
    << "  case \"$task\" in\n";
  for (std::size_t i = 0; i < a.runs.size(); ++i) {
    s << "    " << i << ") exec";
    for (const std::string& arg : launch_command(a.launcher, a.out_dir, *a.runs[i], kDomainArg)) {
      s << " " << (arg == kDomainArg ? std::string("\"$1\"") : q(arg));
    }
    s << " ;;\n";
  }
  s << "  esac\n"
    << "}\n"
    << "\n"
    << "node=$(hostname -s)\n"
    << "started=$EPOCHREALTIME\n"
    << "domain=-1\n"
    << "note=''\n"
    << "report_state() {  # state [ended exit_code]: written through a rename, so a reader sees all of it or the old one\n"
    << "  {\n"
    << "    printf 'state: %s\\nnode: %s\\ndomain: %s\\njob: %s\\nstarted_epoch_s: %s\\n' \"$1\" \"$node\" \"$domain\" \\\n"
    << "      \"${SLURM_ARRAY_JOB_ID}_$task\" \"$started\"\n"
    << "    if [ $# -ge 3 ]; then printf 'ended_epoch_s: %s\\nexit_code: %s\\n' \"$2\" \"$3\"; fi\n"
    << "    if [ -n \"$note\" ]; then printf \"note: '%s'\\n\" \"$note\"; fi\n"
    << "  } >\"$report.tmp\" && mv -f \"$report.tmp\" \"$report\"\n"
    << "}\n"
    << "\n"
    << "# The DDS domain: an flock held by this script and the processes it starts.\n"
    << "lock_dir=" << q(a.lock_dir.string()) << "\n"
    << "mkdir -p -m 1777 \"$lock_dir\" 2>/dev/null  # other users may take domains too\n"
    << "for ((d = " << a.first_domain << "; d <= " << last_domain << "; d++)); do\n"
    << "  if { exec 9>>\"$lock_dir/$d.lock\"; } 2>/dev/null && flock -n 9; then domain=$d; break; fi\n"
    << "  exec 9>&-\n"
    << "done\n"
    << "if [ \"$domain\" -lt 0 ]; then\n"
    << "  note=\"no free DDS domain in " << a.first_domain << ".." << last_domain << " on $node ($lock_dir/*.lock)\"\n"
    << "  echo \"airs_sweep: $note\" >&2\n"
    << "  report_state failed \"$EPOCHREALTIME\" 1\n"
    << "  exit 1\n"
    << "fi\n"
    << "report_state running\n"
    << "echo \"airs_sweep: array task $task: $run on $node, DDS domain $domain\"\n"
    << "\n"
    << "# scancel and the time limit signal every process of the task: the launcher\n"
    << "# stops its nodes and writes run.yaml; this script only notes the signal.\n"
    << "signalled=''\n"
    << "trap 'signalled=TERM' TERM\n"
    << "trap 'signalled=INT' INT\n"
    << "launch \"$domain\" </dev/null >>\"$sweep_dir/$run.log\" 2>&1 &\n"
    << "pid=$!\n"
    << "rc=0\n"
    << "wait \"$pid\" || rc=$?\n"
    << "while kill -0 \"$pid\" 2>/dev/null; do rc=0; wait \"$pid\" || rc=$?; done\n"
    << "ended=$EPOCHREALTIME\n"
    << "state=failed\n"
    << "if [ \"$rc\" -eq 0 ]; then state=done; fi\n"
    << "if [ -n \"$signalled\" ]; then state=interrupted; note=\"the task got SIG$signalled (scancel or the time limit)\"; fi\n"
    << "report_state \"$state\" \"$ended\" \"$rc\"\n"
    << "echo \"airs_sweep: array task $task: $run: $state, exit code $rc\"\n"
    << "exit \"$rc\"\n";
  return s.str();
}

std::optional<TaskReport> read_task_report(const fs::path& file) {
  const std::string text = read_text(file);
  if (text.empty()) return std::nullopt;
  try {
    const YAML::Node n = YAML::Load(text);
    if (!n.IsMap() || !n["state"] || !n["node"] || !n["started_epoch_s"]) return std::nullopt;
    TaskReport r;
    r.state = n["state"].as<std::string>();
    r.node = n["node"].as<std::string>();
    r.domain = n["domain"] ? n["domain"].as<int>() : -1;
    r.started_epoch_s = n["started_epoch_s"].as<double>();
    if (n["note"]) r.note = n["note"].as<std::string>();
    if (r.state == "running") return r;
    if (r.state != "done" && r.state != "failed" && r.state != "interrupted") return std::nullopt;
    if (!n["ended_epoch_s"] || !n["exit_code"]) return std::nullopt;
    r.ended_epoch_s = n["ended_epoch_s"].as<double>();
    r.exit_code = n["exit_code"].as<int>();
    return r;
  } catch (const YAML::Exception&) {
    return std::nullopt;
  }
}

std::vector<QueuedTask> parse_squeue(const std::string& text) {
  std::vector<QueuedTask> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::size_t from = 0;
    while (true) {
      const std::size_t bar = line.find('|', from);
      f.push_back(line.substr(from, bar == std::string::npos ? std::string::npos : bar - from));
      if (bar == std::string::npos) break;
      from = bar + 1;
    }
    if (f.size() != 4 || f[0].empty() || f[0].find_first_not_of("0123456789") != std::string::npos || f[1].empty()) continue;
    QueuedTask t;
    t.task = std::stoul(f[0]);
    t.state = f[1];
    t.node = f[2];
    t.reason = f[3];
    out.push_back(t);
  }
  return out;
}

bool slurm_state_active(const std::string& state) {
  for (const char* s : {"PENDING", "RUNNING", "CONFIGURING", "COMPLETING", "SUSPENDED", "REQUEUED", "REQUEUE_HOLD",
                        "REQUEUE_FED", "RESIZING", "SIGNALING", "STAGE_OUT", "STOPPED", "RESV_DEL_HOLD"}) {
    if (state == s) return true;
  }
  return false;
}

std::string parse_sbatch_job_id(const std::string& text) {
  std::istringstream in(text);
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  const std::string id = last.substr(0, last.find(';'));
  if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos) return "";
  return id;
}

}  // namespace airs::sweep
