// Run progress from the environments' heartbeats: steps done per actor,
// reward of the last completed episode, rate and ETA. Heartbeats are small and
// arrive about once a second, so watching a run costs it nothing (reading
// every step outcome would add a subscriber of every 16 kB sample).
//
// on_heartbeat() may be called from a DDS listener thread while the main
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

  // An env_node heartbeat: cumulative steps, completed episodes and the last one's reward.
  void on_heartbeat(std::uint32_t actor, long long steps, int episodes_done, double last_episode_reward);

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
    long long steps = 0;           // short intervals done
    int episode = 0;               // 0-based episode in progress
    int episodes_done = 0;         // completed episodes already counted in done_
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
