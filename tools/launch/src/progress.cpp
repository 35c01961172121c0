#include "progress.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace airs::launch {

Progress::Progress(int actors, int episodes, int short_per_long, int long_per_episode)
    : episodes_(episodes),
      short_per_long_(short_per_long),
      long_per_episode_(long_per_episode),
      actors_(static_cast<std::size_t>(std::max(actors, 0))) {}

void Progress::on_heartbeat(std::uint32_t actor, long long steps, int episodes_done, double last_episode_reward) {
  std::lock_guard<std::mutex> lock(mu_);
  if (actor >= actors_.size() || episodes_done < 0) return;
  Actor& a = actors_[actor];
  a.steps = std::max(a.steps, steps);
  a.episode = std::max(a.episode, episodes_done);
  if (episodes_done > a.episodes_done) {
    // Heartbeats are best effort: a skipped episode gets no reward entry.
    Done& d = done_[episodes_done - 1];
    const long long per_episode = static_cast<long long>(short_per_long_) * long_per_episode_;
    d.reward_sum += last_episode_reward;
    d.step_reward_sum += per_episode > 0 ? last_episode_reward / static_cast<double>(per_episode) : 0.0;
    d.actors += 1;
    a.episodes_done = episodes_done;
  }
}

Progress::Snapshot Progress::snapshot() const {
  std::lock_guard<std::mutex> lock(mu_);
  Snapshot s;
  s.episodes = episodes_;
  s.total = static_cast<long long>(actors_.size()) * episodes_ * short_per_long_ * long_per_episode_;
  const long long per_episode = static_cast<long long>(short_per_long_) * long_per_episode_;
  long long slowest = -1;
  for (const Actor& a : actors_) {
    s.steps += a.steps;
    slowest = slowest < 0 ? a.steps : std::min(slowest, a.steps);
  }
  if (per_episode > 0) {
    s.episode = static_cast<int>(std::min<long long>(std::max<long long>(slowest, 0) / per_episode + 1, episodes_));
  } else {
    int e = 0;
    for (const Actor& a : actors_) e = std::max(e, a.episode);
    s.episode = e + 1;
  }
  if (!done_.empty()) {
    const auto& [episode, d] = *done_.rbegin();
    s.last_episode = episode;
    s.last_reward = d.reward_sum / d.actors;
    s.last_step_reward = d.step_reward_sum / d.actors;
  }
  return s;
}

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long t = std::lround(seconds);
  char buf[32];
  if (t < 60) {
    std::snprintf(buf, sizeof buf, "%lds", t);
  } else if (t < 3600) {
    std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t % 3600) / 60);
  }
  return buf;
}

std::string Progress::line(double elapsed_s) const {
  const Snapshot s = snapshot();
  const double rate = elapsed_s > 0 ? static_cast<double>(s.steps) / elapsed_s : 0.0;
  char buf[256];
  std::string out;
  std::snprintf(buf, sizeof buf, "episode %d/%d | step %lld", s.episode, s.episodes, s.steps);
  out += buf;
  if (s.total > 0) {
    std::snprintf(buf, sizeof buf, "/%lld (%.0f%%)", s.total, 100.0 * static_cast<double>(s.steps) / static_cast<double>(s.total));
    out += buf;
  }
  if (s.last_episode >= 0) {
    std::snprintf(buf, sizeof buf, " | episode %d reward %.4g (%.4g/step)", s.last_episode + 1, s.last_reward,
                  s.last_step_reward);
    out += buf;
  }
  std::snprintf(buf, sizeof buf, " | %.1f steps/s", rate);
  out += buf;
  if (s.total > 0) {
    out += " | ETA " + (rate > 0 ? format_duration(static_cast<double>(s.total - s.steps) / rate) : std::string("?"));
  }
  return out;
}

}  // namespace airs::launch
