// Statistics over the seeds of a sweep: per scheme and sweep value, the mean
// and the 95% confidence interval (Student t) of every per-episode metric of
// metrics/episodes_actor<a>.csv.
//
// A run contributes one sample per episode: the mean over its actors. Curves
// are per episode; final values are per run the mean over its last episodes
// (a count, or a percentage of the run), then mean and CI over the seeds.
// The half-width is t(0.975, n-1) * s / sqrt(n), and 0 when n = 1.
//
// aggregate() reads <sweep>/plan.yaml and the finished runs (run.yaml exit
// code 0) and writes CSVs; plotting is the caller's. Not thread-safe.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace airs::sweep {

// t quantile of probability 0.975 with `df` >= 1 degrees of freedom.
double t_quantile_975(int df);

struct Estimate {
  int n = 0;
  double mean = 0;
  double ci95 = 0;  // half-width
};
Estimate estimate(const std::vector<double>& samples);

// One episodes CSV: the header after `episode`, and a row per episode.
struct EpisodeTable {
  std::vector<std::string> columns;        // metric names, without "episode"
  std::vector<int> episodes;               // episode index of each row
  std::vector<std::vector<double>> rows;   // rows[i][c]
};
// Throws std::runtime_error naming the file and line for malformed content.
EpisodeTable read_episode_csv(const std::filesystem::path& file);
// The per-episode mean over actors 0..actors-1 of a run directory (episodes
// every actor has).
EpisodeTable read_run(const std::filesystem::path& run_dir, int actors);

// How many of a run's `episodes` the final value averages.
struct FinalWindow {
  int last_episodes = 10;    // the last N episodes (all when fewer)
  double last_percent = 0;   // > 0: instead, the last P% of the episodes (at least one)
  int count(int episodes) const;
};

struct AggregateOptions {
  FinalWindow window;
};

// What aggregate() found and wrote.
struct AggregateResult {
  std::string param;                  // the sweep name, or "" without a sweep
  std::vector<std::string> points;    // point labels ("airs_elements=16"), or {""} without a sweep
  std::vector<std::string> values;    // sweep values as text, per point
  bool numeric_values = false;        // every value is a number
  std::vector<std::string> schemes;   // plan order
  std::vector<std::string> metrics;   // episodes CSV columns
  int final_episodes = 0;             // the most episodes a final value averaged
  int runs_used = 0;
  std::vector<std::string> runs_missing;  // relative dirs without a finished run
  std::vector<std::filesystem::path> files;  // written
};

// Writes into `out`:
//   curves_<metric>[_<point>].csv  episode, then <scheme>_mean, <scheme>_ci95, <scheme>_n per scheme
//   final_<metric>.csv             <param>, then the same per scheme: one row per sweep value
//   summary.csv                    scheme, <param>, metric, n, mean, ci95, final_episodes (long form)
//   schemes.txt                    scheme names, one a line (plot titles)
// Throws std::runtime_error when plan.yaml is missing or no run is finished.
AggregateResult aggregate(const std::filesystem::path& sweep_dir, const std::filesystem::path& out,
                          const AggregateOptions& options);

}  // namespace airs::sweep
