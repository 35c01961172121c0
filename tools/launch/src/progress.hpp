// Run progress from step outcomes: steps done per actor (from the sample's
// episode / long / short indices, so a missed sample does not skew the
// count), reward of the last completed episode, rate and ETA.
//
// on_outcome() may be called from a DDS listener thread while the main
// thread calls snapshot() / line(): both lock one mutex.
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace airs::launch {

class Progress {
 public:
  // The scenario clock: J short intervals per long one, I long per episode
  // (0: unknown; steps are then counted by samples, with no total or ETA).
  Progress(int actors, int episodes, int short_per_long, int long_per_episode);

  void on_outcome(std::uint32_t actor, int episode, int long_index, int short_index, double reward, bool episode_end);

  struct Snapshot {
    long long steps = 0;           // short intervals done, summed over actors
    long long total = 0;           // expected, summed over actors (0: unknown)
    int episode = 0;               // 1-based episode of the slowest actor
    int episodes = 0;
    int last_episode = -1;         // 0-based index of the newest completed episode (-1: none)
    double last_reward = 0.0;      // its total reward, mean over the actors that completed it
    double last_step_reward = 0.0; // its mean reward per short interval
  };
  Snapshot snapshot() const;

  // "episode 1/2 | step 57/200 (28%) | last episode reward -1.23 (-0.0123/step) | 41.0 steps/s | ETA 3s"
  std::string line(double elapsed_s) const;

 private:
  struct Actor {
    long long steps = 0;           // highest global step index seen + 1
    int episode = 0;               // episode of that step
    std::map<int, double> reward;  // running reward sum per open episode
    std::map<int, int> count;      // short intervals seen per open episode
  };
  struct Done {
    double reward_sum = 0.0;       // over the actors that completed the episode
    double step_reward_sum = 0.0;
    int actors = 0;
  };
  int episodes_;
  int short_per_long_;
  int long_per_episode_;
  mutable std::mutex mu_;
  std::vector<Actor> actors_;
  std::map<int, Done> done_;
};

// "3s", "2m05s", "1h02m".
std::string format_duration(double seconds);

}  // namespace airs::launch
