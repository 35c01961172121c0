// airs_sweep: runs an experiment plan (schemes x sweep values x seeds) through
// airs_launch, and aggregates the finished runs into CSVs and PNGs.
//
//   airs_sweep run experiments/plans/smoke.yaml --profile quick --out runs/smoke
//   airs_sweep aggregate runs/smoke --out results/smoke
//
// run: expands the plan (sweep_core), checks every derived launch file as
// airs_launch would, skips finished runs, cleans partial ones, and keeps
// --jobs launchers going, each on its own DDS domain. Progress is one line
// every few seconds; Ctrl-C sends SIGINT to every launcher (each stops its
// nodes) and leaves the finished runs as they are.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <thread>

#include <CLI/CLI.hpp>
#include <spdlog/cfg/env.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "aggregate.hpp"
#include "airs/config/exit_codes.hpp"
#include "airs/env/config.hpp"
#include "launch_config.hpp"
#include "plan.hpp"
#include "process.hpp"
#include "run_state.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using namespace airs::sweep;
using Clock = std::chrono::steady_clock;

using airs::config::kExitFailed;
using airs::config::kExitInterrupted;
using airs::config::kExitOk;
using airs::config::kExitUsage;
constexpr auto kPoll = std::chrono::milliseconds(200);
constexpr double kKillAfterS = 90.0;  // after the first Ctrl-C, launchers still running get SIGKILL

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// ---- run --------------------------------------------------------------------

struct RunCli {
  std::string plan;
  std::string profile;
  std::string out;
  std::string launcher;
  int jobs = 2;
  int domain = 20;
  double progress_s = 5.0;
  bool dry_run = false;
};

struct Active {
  std::size_t run = 0;  // index into the expanded plan
  int slot = 0;         // job slot: the DDS domain is --domain + slot
  airs::launch::Child child;
  Clock::time_point started;
};

class Sweep {
 public:
  Sweep(RunCli cli, std::shared_ptr<spdlog::logger> log) : cli_(std::move(cli)), log_(std::move(log)) {}

  int run() {
    t_start_ = Clock::now();
    try {
      plan_ = expand(load_plan(cli_.plan), cli_.profile);
      out_ = fs::absolute(cli_.out).lexically_normal();
      launcher_ = cli_.launcher.empty() ? airs::launch::build_root_of_self() / "tools" / "launch" / "airs_launch" : fs::absolute(cli_.launcher);
      if (cli_.domain + cli_.jobs - 1 > 232) {
        throw airs::env::ConfigError("--domain: " + std::to_string(cli_.domain) + " + --jobs " + std::to_string(cli_.jobs) +
                                     " - 1 exceeds the last DDS domain id 232");
      }
      validate_launch_files();
      if (::access(launcher_.c_str(), X_OK) != 0) {
        const std::string why = "no launcher " + launcher_.string() + " (build the target airs_launch, or give --launcher)";
        if (!cli_.dry_run) throw airs::env::ConfigError(why);
        log_->warn("{}", why);
      }
    } catch (const airs::env::ConfigError& e) {
      log_->error("{}", e.what());
      return kExitUsage;
    }
    inspect_all();
    if (cli_.dry_run) return dry_run();
    try {
      fs::create_directories(out_);
      lock_out_dir();
      write_file_atomically(out_ / "plan.yaml", expanded_plan_yaml(plan_));
      write_status("running");
    } catch (const airs::env::ConfigError& e) {
      log_->error("{}", e.what());
      return kExitUsage;
    } catch (const std::exception& e) {
      log_->error("{}", e.what());
      return kExitFailed;
    }
    airs::launch::count_stop_signals();
    const int rc = schedule();
    write_status(rc == kExitInterrupted ? "interrupted" : rc == kExitOk ? "done" : "failed");
    return rc;
  }

 private:
  // Every derived launch file must pass airs_launch's own checks (the
  // launcher section and the scenario, strictly) before anything starts.
  void validate_launch_files() {
    const fs::path tmp = fs::temp_directory_path() / ("airs_sweep_check_" + std::to_string(::getpid()) + ".yaml");
    struct Remove {
      fs::path p;
      ~Remove() {
        std::error_code ec;
        fs::remove(p, ec);
      }
    } remove{tmp};
    for (const RunSpec& r : plan_.runs) {
      {
        std::ofstream out(tmp, std::ios::trunc);
        out << r.launch_yaml;
        if (!out) throw airs::env::ConfigError("cannot write " + tmp.string());
      }
      try {
        airs::launch::load_launch(tmp, {});
      } catch (const airs::env::ConfigError& e) {
        throw airs::env::ConfigError("run " + r.rel_dir.string() + ": " + e.what());
      } catch (const YAML::Exception& e) {
        throw airs::env::ConfigError("run " + r.rel_dir.string() + ": " + e.what());
      }
    }
  }

  // One airs_sweep per directory: another one would clean this one's runs.
  void lock_out_dir() {
    const fs::path lock = out_ / ".airs_sweep.lock";
    lock_fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (lock_fd_ < 0) throw std::runtime_error("cannot open " + lock.string() + ": " + std::strerror(errno));
    if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
      throw airs::env::ConfigError("--out: another airs_sweep is running on " + out_.string() + " (" + lock.string() + " is locked)");
    }
  }

  void inspect_all() {
    records_.assign(plan_.runs.size(), RunRecord{});
    for (std::size_t i = 0; i < plan_.runs.size(); ++i) {
      const Inspection x = inspect(out_, plan_.runs[i]);
      RunRecord& r = records_[i];
      switch (x.state) {
        case DiskState::kDone:
          r.status = RunStatus::kSkipped;
          r.wall_s = x.wall_s;
          r.exit_code = 0;
          finished_s_.push_back(x.wall_s);
          break;
        case DiskState::kNew: break;
        case DiskState::kPartial: r.note = "rerun: " + x.why; break;
        case DiskState::kChanged: r.note = "rerun, plan changed: " + x.why; break;
      }
    }
  }

  std::vector<std::string> command(std::size_t i, int domain) const {
    const RunSpec& r = plan_.runs[i];
    return {launcher_.string(), (out_ / r.rel_launch()).string(), "--run-dir", (out_ / r.rel_dir).string(),
            "--domain", std::to_string(domain), "--quiet", "--episodes", std::to_string(r.episodes)};
  }

  int dry_run() {
    int todo = 0;
    for (std::size_t i = 0; i < plan_.runs.size(); ++i) {
      const RunRecord& r = records_[i];
      if (r.status == RunStatus::kSkipped) {
        std::printf("skip   %s (finished)\n", plan_.runs[i].rel_dir.string().c_str());
        continue;
      }
      std::string line;
      for (const auto& a : command(i, cli_.domain + todo % cli_.jobs)) line += (line.empty() ? "" : " ") + airs::launch::shell_quote(a);
      std::printf("%s %s\n       %s\n", r.note.empty() ? "run   " : "rerun ", plan_.runs[i].rel_dir.string().c_str(), line.c_str());
      if (!r.note.empty()) std::printf("       (%s)\n", r.note.c_str());
      ++todo;
    }
    std::fflush(stdout);
    log_->info("dry run: {} runs, {} to run, {} finished; nothing written", plan_.runs.size(), todo,
               plan_.runs.size() - static_cast<std::size_t>(todo));
    return kExitOk;
  }

  void start(std::size_t i, int slot) {
    const RunSpec& r = plan_.runs[i];
    RunRecord& rec = records_[i];
    clean(out_, r);
    fs::create_directories((out_ / r.rel_dir).parent_path());
    write_file_atomically(out_ / r.rel_launch(), r.launch_yaml);
    Active a;
    a.run = i;
    a.slot = slot;
    a.child.name = r.rel_dir.string();
    a.child.argv = command(i, cli_.domain + slot);
    a.child.log = out_ / r.rel_log();
    a.started = Clock::now();
    rec.domain = cli_.domain + slot;
    if (!rec.note.empty()) log_->info("{}: {}", r.rel_dir.string(), rec.note);
    try {
      airs::launch::spawn(a.child);
    } catch (const std::exception& e) {
      rec.status = RunStatus::kFailed;
      rec.note = e.what();
      log_->error("{}: {}", r.rel_dir.string(), e.what());
      return;
    }
    rec.status = RunStatus::kRunning;
    log_->info("start {} (domain {})", r.rel_dir.string(), rec.domain);
    active_.push_back(std::move(a));
  }

  // A launcher has exited: what became of its run.
  void finished(const Active& a) {
    const RunSpec& r = plan_.runs[a.run];
    RunRecord& rec = records_[a.run];
    rec.wall_s = seconds_since(a.started);
    rec.exit_code = a.child.status.exited ? a.child.status.code : 128 + a.child.status.signal;
    const Inspection x = inspect(out_, r);
    if (a.child.status.ok() && x.state == DiskState::kDone) {
      rec.status = RunStatus::kDone;
      rec.note.clear();
      finished_s_.push_back(rec.wall_s);
      log_->info("done  {} in {}", r.rel_dir.string(), format_duration(rec.wall_s));
      return;
    }
    if (stopping_ || rec.exit_code == kExitInterrupted) {
      rec.status = RunStatus::kInterrupted;
      rec.note = "interrupted; rerun next time";
      log_->warn("interrupted {} after {}", r.rel_dir.string(), format_duration(rec.wall_s));
      return;
    }
    rec.status = RunStatus::kFailed;
    // The launcher's one-line verdict ("airs_launch: <node> failed: ...") and
    // the last line it quotes from that node's log, else its last error.
    std::string verdict, quoted, error;
    for (const auto& line : airs::launch::tail_lines(out_ / r.rel_log(), 30)) {
      if (line.rfind("airs_launch: ", 0) == 0) verdict = line.substr(13);
      if (line.rfind("  | ", 0) == 0) quoted = line.substr(4);
      if (line.find("[error]") != std::string::npos) error = line;
    }
    std::string why = verdict.empty() ? error : verdict + (quoted.empty() ? "" : " | " + quoted);
    rec.note = a.child.status.describe() + (a.child.status.ok() ? " but " + x.why : "") + (why.empty() ? "" : ": " + why);
    log_->error("FAILED {} ({}); see {}", r.rel_dir.string(), rec.note, (out_ / r.rel_log()).string());
  }

  int schedule() {
    std::size_t next = 0;
    auto next_pending = [&] {
      while (next < records_.size() && records_[next].status != RunStatus::kPending) ++next;
      return next;
    };
    const std::size_t todo = static_cast<std::size_t>(std::count_if(records_.begin(), records_.end(),
        [](const RunRecord& r) { return r.status == RunStatus::kPending; }));
    log_->info("{}: {} runs ({} finished earlier), {} to run, {} at a time; {}", plan_.plan.file.filename().string(),
               records_.size(), records_.size() - todo, todo, cli_.jobs, (out_ / "sweep.yaml").string());
    int handled_signals = 0;
    Clock::time_point stop_at{};
    auto last_progress = Clock::now();
    while (true) {
      const int signals = airs::launch::stop_signals();
      if (signals > handled_signals) {
        if (!stopping_) {
          stopping_ = true;
          stop_at = Clock::now();
          log_->warn("interrupted: stopping {} running launcher(s); finished runs stay", active_.size());
        } else {
          log_->warn("interrupted again: the launchers kill their nodes now");
        }
        // One SIGINT per signal to each launcher (not its group: it counts them).
        for (Active& a : active_) ::kill(a.child.pid, SIGINT);
        handled_signals = signals;
      }
      if (stopping_ && seconds_since(stop_at) > kKillAfterS) {
        for (Active& a : active_) airs::launch::signal_child(a.child, SIGKILL);
      }
      bool changed = false;
      for (auto it = active_.begin(); it != active_.end();) {
        if (airs::launch::reap(it->child)) {
          finished(*it);
          it = active_.erase(it);
          changed = true;
        } else {
          ++it;
        }
      }
      while (!stopping_ && static_cast<int>(active_.size()) < cli_.jobs && next_pending() < records_.size()) {
        start(next, free_slot());
        changed = true;
      }
      if (changed) write_status("running");
      if (active_.empty() && (stopping_ || next_pending() >= records_.size())) break;
      if (seconds_since(last_progress) >= cli_.progress_s) {
        log_->info("{}", progress_line());
        last_progress = Clock::now();
      }
      std::this_thread::sleep_for(kPoll);
    }
    int failed = 0, done = 0, skipped = 0;
    for (const RunRecord& r : records_) {
      failed += r.status == RunStatus::kFailed;
      done += r.status == RunStatus::kDone;
      skipped += r.status == RunStatus::kSkipped;
    }
    log_->info("{} runs: {} done now, {} finished earlier, {} failed{} in {}; {}", records_.size(), done, skipped, failed,
               stopping_ ? ", interrupted" : "", format_duration(seconds_since(t_start_)), (out_ / "sweep.yaml").string());
    if (stopping_) return kExitInterrupted;
    return failed > 0 ? kExitFailed : kExitOk;
  }

  int free_slot() const {
    for (int s = 0;; ++s) {
      if (std::none_of(active_.begin(), active_.end(), [s](const Active& a) { return a.slot == s; })) return s;
    }
  }

  std::string progress_line() const {
    int finished = 0, failed = 0, pending = 0;
    for (const RunRecord& r : records_) {
      finished += r.status == RunStatus::kDone || r.status == RunStatus::kSkipped;
      failed += r.status == RunStatus::kFailed;
      pending += r.status == RunStatus::kPending;
    }
    std::vector<RunningRun> running;
    std::string current;
    for (const Active& a : active_) {
      const RunSpec& r = plan_.runs[a.run];
      RunningRun rr;
      rr.elapsed_s = seconds_since(a.started);
      rr.episodes_done = episodes_written(out_ / r.rel_dir);
      rr.episodes = r.episodes;
      running.push_back(rr);
      current += " | " + r.rel_dir.string() + " ep " + std::to_string(rr.episodes_done) + "/" + std::to_string(r.episodes) +
                 " " + format_duration(rr.elapsed_s);
    }
    return "runs " + std::to_string(finished) + "/" + std::to_string(records_.size()) + " done" +
           (failed > 0 ? ", " + std::to_string(failed) + " failed" : "") + ", " + std::to_string(active_.size()) +
           " running, ETA " + format_duration(eta_s(finished_s_, running, pending, cli_.jobs)) + current;
  }

  void write_status(const std::string& state) {
    try {
      write_file_atomically(out_ / "sweep.yaml", sweep_yaml(plan_, records_, state, seconds_since(t_start_)));
    } catch (const std::exception& e) {
      log_->error("{}", e.what());
    }
  }

  RunCli cli_;
  std::shared_ptr<spdlog::logger> log_;
  ExpandedPlan plan_;
  fs::path out_;
  fs::path launcher_;
  std::vector<RunRecord> records_;
  std::vector<double> finished_s_;
  std::vector<Active> active_;
  bool stopping_ = false;
  int lock_fd_ = -1;  // held (flock) until exit
  Clock::time_point t_start_;
};

// ---- aggregate --------------------------------------------------------------

struct AggregateCli {
  std::string dir;
  std::string out;
  std::string plots;
  std::vector<std::string> plot_metrics{"mean_sum_energy_j", "mean_sum_utility", "reward"};
  bool no_plots = false;
  AggregateOptions options;
};

std::string axis_label(const std::string& metric) {
  static const std::map<std::string, std::string> kLabels = {
      {"reward", "episode reward"},
      {"mean_step_reward", "mean reward per interval"},
      {"mean_sum_utility", "utility, sum over UEs (bit/J)"},
      {"mean_sum_energy_j", "energy, sum over UEs (J per interval)"},
      {"mean_sinr", "mean SINR (linear)"},
      {"deadline_met_fraction", "deadline met (fraction of UEs)"},
  };
  const auto it = kLabels.find(metric);
  return it == kLabels.end() ? metric : it->second;
}

// A gnuplot single-quoted string.
std::string gp_string(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

bool run_gnuplot(const std::string& vars, const fs::path& script, const std::shared_ptr<spdlog::logger>& log) {
  std::vector<std::string> args = {"gnuplot", "-e", vars, script.string()};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (::posix_spawnp(&pid, "gnuplot", nullptr, nullptr, argv.data(), environ) != 0) {
    log->error("cannot run gnuplot (install gnuplot-nox)");
    return false;
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    log->error("gnuplot failed on {}", script.string());
    return false;
  }
  return true;
}

int aggregate_main(const AggregateCli& cli, const std::shared_ptr<spdlog::logger>& log) {
  AggregateResult res;
  const fs::path out = fs::absolute(cli.out).lexically_normal();
  try {
    res = aggregate(fs::absolute(cli.dir), out, cli.options);
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return kExitFailed;
  }
  log->info("{} runs of {} schemes x {} point(s) -> {} ({} files)", res.runs_used, res.schemes.size(), res.points.size(),
            out.string(), res.files.size());
  if (!res.runs_missing.empty()) {
    log->warn("{} run(s) not finished, left out: {}{}", res.runs_missing.size(), res.runs_missing.front(),
              res.runs_missing.size() > 1 ? ", ..." : "");
  }
  if (cli.no_plots) return kExitOk;
  std::vector<std::string> metrics;
  for (const auto& m : cli.plot_metrics) {
    if (std::find(res.metrics.begin(), res.metrics.end(), m) != res.metrics.end()) {
      metrics.push_back(m);
    } else {
      log->warn("--plot-metrics: no column '{}' in the episodes CSVs; not plotted", m);
    }
  }
  if (metrics.empty()) return kExitOk;
  std::string mvars = "nm=" + std::to_string(metrics.size()) + "; ";
  for (std::size_t k = 0; k < metrics.size(); ++k) {
    const std::string i = std::to_string(k + 1);
    mvars += "metric" + i + "=" + gp_string(value_label(YAML::Node(metrics[k]))) + "; ylabel" + i + "=" +
             gp_string(axis_label(metrics[k])) + "; ";
  }
  const fs::path plots = cli.plots.empty() ? fs::path(AIRS_SWEEP_PLOTS_DIR) : fs::path(cli.plots);
  bool ok = true;
  for (std::size_t p = 0; p < res.points.size(); ++p) {
    const std::string suffix = res.points[p].empty() ? "" : "_" + res.points[p];
    const std::string title = res.points[p].empty() ? "convergence, mean and 95% CI over seeds"
                                                    : "convergence at " + res.points[p] + ", mean and 95% CI over seeds";
    ok = run_gnuplot("dir=" + gp_string(out.string()) + "; suffix=" + gp_string(suffix) + "; title=" + gp_string(title) +
                         "; " + mvars,
                     plots / "curves.gp", log) && ok;
  }
  if (!res.param.empty()) {
    const std::string window = "mean of each run's last " + std::to_string(res.final_episodes) + " episode" +
                               (res.final_episodes == 1 ? "" : "s");
    ok = run_gnuplot("dir=" + gp_string(out.string()) + "; param=" + gp_string(res.param) + "; categorical=" +
                         (res.numeric_values ? "0" : "1") + "; title=" +
                         gp_string("final values (" + window + "), mean and 95% CI over seeds") + "; " + mvars,
                     plots / "final.gp", log) && ok;
  }
  return ok ? kExitOk : kExitFailed;
}

const char* kFooter = R"(
PLAN FILE (experiments/sweep/README.md)
  base: ../../launch/local.yaml          launch file every run derives from (relative to the plan)
  episodes: 20                           per run
  seeds: 3                               a count (1..N) or a list [7, 11]; each is written at seed_keys
  seed_keys: [scenario.seed]             key paths that receive the seed
  overrides: {scenario.clock.long_per_episode: 5}    key path -> value, every run
  sweep: {key: scenario.sizes.airs_elements, name: N_A, values: [16, 64, 128]}   optional
  schemes:
    - {name: random, overrides: {short_agent_node.policy: random}}
  profiles:
    quick: {episodes: 3, seeds: 2, values: [16, 64], overrides: {...}}

RUN DIRECTORY (--out DIR)
  DIR/plan.yaml                      the expanded plan: every run, in the order they run
  DIR/sweep.yaml                     per run: status, wall seconds, exit code (rewritten as runs end)
  DIR/<scheme>/<name>=<value>/seed<k>/      the airs_launch run directory (config.yaml, logs/, metrics/, run.yaml)
  DIR/<scheme>/<name>=<value>/seed<k>.yaml  its derived launch file; .log: the launcher's output
  Without a sweep: DIR/<scheme>/seed<k>/. Rerunning skips every run whose run.yaml says exit code 0,
  whose metrics hold every episode and whose launch file is unchanged; anything else is removed and rerun.

EXIT STATUS
  0 every run finished; 1 a run failed (the others still ran) or aggregation failed; 2 bad plan or
  command line; 130 interrupted (running launchers got SIGINT and stopped their nodes).
)";

}  // namespace

int main(int argc, char** argv) {
  auto log = std::make_shared<spdlog::logger>("airs_sweep", std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  log->set_pattern("[%H:%M:%S] [%n] [%^%l%$] %v");
  spdlog::register_logger(log);
  spdlog::cfg::load_env_levels();

  CLI::App app{"airs_sweep: run an experiment plan (schemes x sweep values x seeds) through airs_launch, and aggregate it."};
  app.footer(kFooter);
  app.require_subcommand(1);

  RunCli rc;
  CLI::App* run = app.add_subcommand("run", "Run every unfinished run of a plan");
  run->add_option("plan", rc.plan, "Plan YAML (e.g. experiments/plans/smoke.yaml)")->required()->check(CLI::ExistingFile);
  run->add_option("--profile", rc.profile, "Profile of the plan (e.g. quick, paper); default: the plan's top-level values");
  run->add_option("--out", rc.out, "Sweep directory (created; reused to resume)")->required();
  run->add_option("--jobs", rc.jobs, "Runs at a time")->check(CLI::Range(1, 32))->capture_default_str();
  run->add_option("--domain", rc.domain, "DDS domain of job slot 0; slot j uses domain + j")
      ->check(CLI::Range(0, 232))->capture_default_str();
  run->add_option("--launcher", rc.launcher, "airs_launch executable (default: <build>/tools/launch/airs_launch)");
  run->add_option("--progress-s", rc.progress_s, "Seconds between progress lines")->check(CLI::PositiveNumber)->capture_default_str();
  run->add_flag("--dry-run", rc.dry_run, "Print what would run (and what is skipped), write nothing");

  AggregateCli ac;
  CLI::App* agg = app.add_subcommand("aggregate", "Mean and 95% CI over seeds of the finished runs -> CSVs and PNGs");
  agg->add_option("dir", ac.dir, "Sweep directory written by airs_sweep run")->required()->check(CLI::ExistingDirectory);
  agg->add_option("--out", ac.out, "Output directory for CSVs and PNGs (e.g. results/fig8)")->required();
  CLI::Option* last = agg->add_option("--last-episodes", ac.options.window.last_episodes,
                                      "Final value: mean over the last N episodes of each run (all when fewer)")
                          ->check(CLI::PositiveNumber)->capture_default_str();
  agg->add_option("--last-percent", ac.options.window.last_percent, "Final value: mean over the last P% of the episodes instead")
      ->check(CLI::Range(0.0, 100.0))->excludes(last);
  agg->add_option("--plot-metrics", ac.plot_metrics, "Episode CSV columns to plot")->delimiter(',')->capture_default_str();
  agg->add_option("--plots", ac.plots, "Folder of curves.gp and final.gp (default: next to the sources)");
  agg->add_flag("--no-plots", ac.no_plots, "CSVs only");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitUsage;
  }
  try {
    if (*run) return Sweep(rc, log).run();
    return aggregate_main(ac, log);
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return kExitFailed;
  }
}
