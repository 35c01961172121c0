#include "airs/env/metrics.hpp"

#include <cinttypes>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include "airs/state/files.hpp"

namespace airs::env {

namespace fs = std::filesystem;

namespace {

constexpr const char* kStepsHeader =
    "episode,long_index,short_index,airs_grid_index,reward,sum_utility,sum_energy_j,mean_sinr,"
    "mean_rate_bps,mean_offload_ratio,deadline_met,policy_version";
constexpr const char* kEpisodesHeader =
    "episode,reward,mean_step_reward,mean_sum_utility,mean_sum_energy_j,mean_sinr,deadline_met_fraction";

std::string steps_file(const std::string& dir, std::uint32_t actor) {
  return (fs::path(dir) / ("steps_actor" + std::to_string(actor) + ".csv")).string();
}
std::string episodes_file(const std::string& dir, std::uint32_t actor) {
  return (fs::path(dir) / ("episodes_actor" + std::to_string(actor) + ".csv")).string();
}

// The leading integer columns of a row, or fewer when they do not parse.
std::vector<long> leading_ints(const std::string& line, std::size_t n) {
  std::vector<long> out;
  const char* p = line.c_str();
  while (out.size() < n) {
    char* end = nullptr;
    const long v = std::strtol(p, &end, 10);
    if (end == p || (*end != ',' && *end != '\0')) break;
    out.push_back(v);
    if (*end == '\0') break;
    p = end + 1;
  }
  return out;
}

std::string label(const std::vector<long>& idx) {
  static const char* names[] = {"episode ", ", long ", ", short "};
  std::string s;
  for (std::size_t i = 0; i < idx.size(); ++i) s += names[i] + std::to_string(idx[i]);
  return s;
}

// Header and rows 0 .. rows-1, whose leading columns must be want(k).
template <typename Want>
std::string resumable(const std::string& path, const char* header, std::size_t rows, std::size_t ncols, Want want) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot resume " + path + ": no such file");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::size_t pos = text.find('\n');
  if (pos == std::string::npos || text.compare(0, pos, header) != 0 || pos != std::strlen(header)) {
    throw std::runtime_error("cannot resume " + path + ": not a metrics file of this version (another header)");
  }
  ++pos;
  for (std::size_t k = 0; k <= rows; ++k) {
    const std::size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) {  // the end, perhaps a partial line of a killed writer
      if (k == rows) break;
      throw std::runtime_error("cannot resume " + path + ": " + std::to_string(k) + " complete rows, the checkpoint needs " +
                               std::to_string(rows) + " (truncated)");
    }
    const std::vector<long> got = leading_ints(text.substr(pos, nl - pos), ncols);
    const std::vector<long> expected = want(k);
    if (k == rows) {
      // The first row after the kept ones belongs to the interrupted episode.
      if (got.size() == ncols && got[0] < expected[0]) {
        throw std::runtime_error("cannot resume " + path + ": row " + std::to_string(k + 1) + " (" + label(got) +
                                 ") is beyond the " + std::to_string(rows) + " rows of the checkpoint's episodes");
      }
      break;
    }
    if (got != expected) {
      throw std::runtime_error("cannot resume " + path + ": row " + std::to_string(k + 1) + " is " +
                               (got.size() == ncols ? label(got) : std::string("malformed")) + ", expected " +
                               label(expected) + " (rows missing, out of order or corrupt)");
    }
    pos = nl + 1;
  }
  return text.substr(0, pos);
}

// A new file with `header`, or the kept part of the existing one (replaced
// whole), open for appending.
std::FILE* open_csv(const std::string& path, const char* header, const std::string& kept) {
  state::write_file_atomic(path, kept.empty() ? std::string(header) + "\n" : kept);
  std::FILE* f = std::fopen(path.c_str(), "a");
  if (f == nullptr) throw std::runtime_error("cannot write " + path);
  return f;
}

}  // namespace

std::string resumable_steps(const std::string& path, int first, EpisodeShape shape) {
  const long j = shape.short_per_long, i = shape.long_per_episode;
  if (j < 1 || i < 1) throw std::invalid_argument("resumable_steps: no episode shape");
  return resumable(path, kStepsHeader, static_cast<std::size_t>(first) * static_cast<std::size_t>(i * j), 3,
                   [&](std::size_t k) {
                     const long r = static_cast<long>(k);
                     return std::vector<long>{r / (i * j), (r / j) % i, r % j};
                   });
}

std::string resumable_episodes(const std::string& path, int first) {
  return resumable(path, kEpisodesHeader, static_cast<std::size_t>(first), 1,
                   [](std::size_t k) { return std::vector<long>{static_cast<long>(k)}; });
}

void check_resumable_metrics(const std::string& dir, std::uint32_t actor, int first, EpisodeShape shape) {
  resumable_steps(steps_file(dir, actor), first, shape);
  resumable_episodes(episodes_file(dir, actor), first);
}

RunMetrics::~RunMetrics() {
  if (steps_ != nullptr) std::fclose(steps_);
  if (episodes_ != nullptr) std::fclose(episodes_);
}

void RunMetrics::open(const std::string& dir, std::uint32_t actor, int first_episode, EpisodeShape shape) {
  fs::create_directories(dir);
  steps_path_ = steps_file(dir, actor);
  episodes_path_ = episodes_file(dir, actor);
  // Both checked before either is rewritten.
  const std::string steps = first_episode > 0 ? resumable_steps(steps_path_, first_episode, shape) : std::string();
  const std::string episodes = first_episode > 0 ? resumable_episodes(episodes_path_, first_episode) : std::string();
  steps_ = open_csv(steps_path_, kStepsHeader, steps);
  episodes_ = open_csv(episodes_path_, kEpisodesHeader, episodes);
}

void RunMetrics::step(const Clock& c, int grid_index, const ShortAction& action, const Outcome& out,
                      std::uint64_t policy_version) {
  const double met = out.penalty.mean();
  if (steps_ != nullptr) {
    std::fprintf(steps_, "%d,%d,%d,%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%" PRIu64 "\n", c.episode, c.long_index,
                 c.short_index, grid_index, out.reward, out.utility.sum(), out.energy_j.sum(), out.sinr.mean(),
                 out.rate_bps.mean(), action.offload_ratio.mean(), met, policy_version);
  }
  reward_ += out.reward;
  utility_ += out.utility.sum();
  energy_ += out.energy_j.sum();
  sinr_ += out.sinr.mean();
  met_ += met;
  ++n_;
}

void RunMetrics::end_episode(int episode) {
  if (episodes_ != nullptr && n_ > 0) {
    const double n = n_;
    std::fprintf(episodes_, "%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", episode, reward_, reward_ / n, utility_ / n,
                 energy_ / n, sinr_ / n, met_ / n);
    state::flush_or_throw(steps_, steps_path_);
    state::flush_or_throw(episodes_, episodes_path_);
  }
  reward_ = utility_ = energy_ = sinr_ = met_ = 0.0;
  n_ = 0;
}

}  // namespace airs::env
