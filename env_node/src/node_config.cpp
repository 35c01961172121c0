#include "airs/env/node_config.hpp"

#include "airs/config/limits.hpp"
#include "airs/config/yaml_reader.hpp"

namespace airs::env {

EnvNodeConfig parse_env_node_config(const YAML::Node& section) {
  EnvNodeConfig c;
  config::YamlReader r(section, "env_node");
  r.read_choice("mode", c.mode, {"lockstep", "async"});
  r.read("episodes", c.episodes);
  r.read("action_timeout_s", c.action_timeout_s);
  r.read("training_timeout_s", c.training_timeout_s);
  r.read("start_timeout_s", c.start_timeout_s);
  r.read("resend_ms", c.resend_ms);
  r.read("require_learner", c.require_learner);
  r.read("spin_us", c.spin_us);
  r.finish();
  if (c.episodes < 1 || c.episodes > config::limits::kMaxEpisodes) {
    r.fail("episodes", "must be in [1, " + std::to_string(config::limits::kMaxEpisodes) + "]");
  }
  if (!(c.start_timeout_s > 0.0 && c.start_timeout_s <= 1e6)) r.fail("start_timeout_s", "must be in (0, 1e6]");
  if (!(c.action_timeout_s > 0.0 && c.action_timeout_s <= 1e6)) r.fail("action_timeout_s", "must be in (0, 1e6]");
  if (!(c.training_timeout_s > 0.0 && c.training_timeout_s <= 1e6)) r.fail("training_timeout_s", "must be in (0, 1e6]");
  if (!(c.spin_us >= 0.0 && c.spin_us <= 1e6)) r.fail("spin_us", "must be in [0, 1e6]");
  if (!(c.resend_ms > 0.0 && c.resend_ms <= 1000.0)) r.fail("resend_ms", "must be in (0, 1000]");
  return c;
}

}  // namespace airs::env
