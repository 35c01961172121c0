#include "airs/learn/learner_config.hpp"

#include "airs/config/limits.hpp"
#include "airs/config/yaml_reader.hpp"

namespace airs::learn {

LearnerConfig parse_learner_config(const YAML::Node& section, std::size_t state_floats) {
  namespace limits = config::limits;
  LearnerConfig c;
  config::YamlReader r(section, "learner");
  r.read("replay_capacity", c.replay_capacity);
  r.read("checkpoint_every_episodes", c.checkpoint_every_episodes);
  r.read("checkpoint_min_interval_s", c.checkpoint_min_interval_s);
  r.read("nice_when_storing", c.nice_when_storing);
  r.finish();
  if (c.replay_capacity < 1 || c.replay_capacity > limits::kMaxReplayCapacity) {
    r.fail("replay_capacity", "must be in [1, " + std::to_string(limits::kMaxReplayCapacity) + "]");
  }
  if (static_cast<double>(c.replay_capacity) * static_cast<double>(state_floats) * 4.0 > limits::kMaxReplayBytes) {
    r.fail("replay_capacity", "the raw states of one actor would take more than 4 GiB (" + std::to_string(state_floats) +
                                  " floats each)");
  }
  if (c.checkpoint_every_episodes < 0) r.fail("checkpoint_every_episodes", "must be >= 0");
  if (!(c.checkpoint_min_interval_s >= 0.0 && c.checkpoint_min_interval_s <= 1e6)) {
    r.fail("checkpoint_min_interval_s", "must be in [0, 1e6]");
  }
  if (c.nice_when_storing < 0 || c.nice_when_storing > 19) r.fail("nice_when_storing", "must be 0 to 19");
  return c;
}

}  // namespace airs::learn
