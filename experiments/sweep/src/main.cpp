// airs_sweep: runs an experiment plan (schemes x sweep values x seeds) through
// airs_launch, and aggregates the finished runs into CSVs and PNGs.
//
//   airs_sweep run experiments/plans/smoke.yaml --profile quick --out runs/smoke
//   airs_sweep run experiments/plans/fig8.yaml --profile paper --out /shared/fig8 --executor slurm
//   airs_sweep aggregate runs/smoke --out results/smoke
//
// run: the Session (session.hpp) expands the plan, checks every derived
// launch file as airs_launch would, skips finished runs and cleans partial
// ones; the executor (executors.hpp) runs the launchers: --jobs at a time on
// this host, each on its own DDS domain, or as one Slurm job array. Progress
// is one line every few seconds; Ctrl-C stops the launchers (SIGINT, or
// scancel of the array) and leaves the finished runs as they are.
#include <sys/wait.h>
#include <spawn.h>

#include <algorithm>
#include <cerrno>
#include <filesystem>
#include <map>

#include <CLI/CLI.hpp>
#include <spdlog/cfg/env.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "aggregate.hpp"
#include "executors.hpp"
#include "plan.hpp"
#include "session.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using namespace airs::sweep;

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

SLURM (--executor slurm; docs/cluster.md)
  The unfinished runs go to one job array, a task per run (DIR/slurm/job<J>.sh); each task runs the
  run's launcher on the lowest DDS domain of --domain .. --domain + --max-parallel - 1 free on its node
  and writes DIR/slurm/job<J>_task<i>.yaml (node, domain, times, exit code), which airs_sweep reads
  together with squeue (no sacct: it needs slurmdbd). DIR and the build must be on a file system every
  node sees. Ctrl-C: scancel of the array. --sbatch-arg=--time=2:00:00 (repeatable) goes to sbatch.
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
  run->add_flag("--dry-run", rc.dry_run, "Print what would run (and what is skipped; with slurm the sbatch script), write nothing");
  run->add_option("--executor", rc.executor, "Where the launchers run: local (this host) or slurm (one job array)")
      ->check(CLI::IsMember({"local", "slurm"}))->capture_default_str();
  CLI::Option* partition = run->add_option("--partition", rc.partition, "slurm: the partition (default: the cluster's)");
  CLI::Option* max_parallel = run->add_option("--max-parallel", rc.max_parallel, "slurm: array tasks running at once (default: no limit)")
      ->check(CLI::Range(1, 233));
  CLI::Option* sbatch_arg = run->add_option("--sbatch-arg", rc.sbatch_args, "slurm: one more sbatch argument, e.g. --sbatch-arg=--time=1:00:00 (repeatable)")
      ->expected(1)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)->allow_extra_args(false);
  CLI::Option* queue_poll = run->add_option("--queue-poll-s", rc.queue_poll_s, "slurm: seconds between squeue calls")
      ->check(CLI::Range(0.5, 600.0))->capture_default_str();
  CLI::Option* lock_dir = run->add_option("--lock-dir", rc.lock_dir, "slurm: node-local folder where tasks lock their DDS domains")
      ->capture_default_str();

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
  if (*run) {
    CLI::Option* jobs = run->get_option("--jobs");
    const bool slurm = rc.executor == "slurm";
    for (CLI::Option* o : {partition, max_parallel, sbatch_arg, queue_poll, lock_dir}) {
      if (!slurm && o->count() > 0) {
        log->error("{}: only with --executor slurm", o->get_name());
        return kExitUsage;
      }
    }
    if (slurm && jobs->count() > 0) {
      log->error("--jobs: the local executor's; with --executor slurm use --max-parallel");
      return kExitUsage;
    }
  }
  try {
    if (*run) {
      LocalExecutor local;
      SlurmExecutor slurm;
      Executor& ex = rc.executor == "slurm" ? static_cast<Executor&>(slurm) : static_cast<Executor&>(local);
      return Session(rc, log).run(ex);
    }
    return aggregate_main(ac, log);
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return kExitFailed;
  }
}
