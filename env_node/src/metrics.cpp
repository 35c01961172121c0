#include "airs/env/metrics.hpp"

#include <cinttypes>
#include <filesystem>
#include <fstream>
#include <string>
#include <stdexcept>

namespace airs::env {

namespace fs = std::filesystem;

namespace {
// A new file with `header`; or, from episode `first` > 0 on, the existing
// file cut after its last row of an episode before `first` and opened for
// appending (a resumed run continues its files).
std::FILE* open_csv(const fs::path& p, const char* header, int first) {
  std::string keep = std::string(header) + "\n";
  if (first > 0) {
    std::ifstream in(p);
    if (!in) throw std::runtime_error("cannot resume " + p.string() + ": no such file");
    std::string line;
    std::getline(in, line);
    if (line != header) throw std::runtime_error("cannot resume " + p.string() + ": another header");
    while (std::getline(in, line)) {
      if (!line.empty() && std::stoi(line.substr(0, line.find(','))) < first) keep += line + "\n";
    }
  }
  std::FILE* f = std::fopen(p.string().c_str(), "w");
  if (f == nullptr) throw std::runtime_error("cannot write " + p.string());
  std::fputs(keep.c_str(), f);
  return f;
}
}  // namespace

RunMetrics::~RunMetrics() {
  if (steps_ != nullptr) std::fclose(steps_);
  if (episodes_ != nullptr) std::fclose(episodes_);
}

void RunMetrics::open(const std::string& dir, std::uint32_t actor, int first_episode) {
  fs::create_directories(dir);
  const std::string a = std::to_string(actor);
  steps_ = open_csv(fs::path(dir) / ("steps_actor" + a + ".csv"),
                    "episode,long_index,short_index,airs_grid_index,reward,sum_utility,sum_energy_j,mean_sinr,"
                    "mean_rate_bps,mean_offload_ratio,deadline_met,policy_version", first_episode);
  episodes_ = open_csv(fs::path(dir) / ("episodes_actor" + a + ".csv"),
                       "episode,reward,mean_step_reward,mean_sum_utility,mean_sum_energy_j,mean_sinr,deadline_met_fraction",
                       first_episode);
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
    std::fflush(episodes_);
    std::fflush(steps_);
  }
  reward_ = utility_ = energy_ = sinr_ = met_ = 0.0;
  n_ = 0;
}

}  // namespace airs::env
