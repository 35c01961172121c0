#include "airs/learn/learner_config.hpp"

#include "airs/config/yaml_reader.hpp"

namespace airs::learn {

LearnerConfig parse_learner_config(const YAML::Node& section) {
  LearnerConfig c;
  config::YamlReader r(section, "learner");
  r.read("checkpoint_every_episodes", c.checkpoint_every_episodes);
  r.read("checkpoint_min_interval_s", c.checkpoint_min_interval_s);
  r.read("nice_when_storing", c.nice_when_storing);
  r.read("blas_threads", c.blas_threads);
  r.read_choice("ingest", c.ingest, {{"listener", LearnerConfig::Ingest::kListener}, {"queue", LearnerConfig::Ingest::kQueue}});
  r.finish();
  if (c.checkpoint_every_episodes < 0) r.fail("checkpoint_every_episodes", "must be >= 0");
  if (!(c.checkpoint_min_interval_s >= 0.0 && c.checkpoint_min_interval_s <= 1e6)) {
    r.fail("checkpoint_min_interval_s", "must be in [0, 1e6]");
  }
  if (c.nice_when_storing < 0 || c.nice_when_storing > 19) r.fail("nice_when_storing", "must be 0 to 19");
  if (c.blas_threads < 0 || c.blas_threads > 64) r.fail("blas_threads", "must be 0 to 64");
  return c;
}

}  // namespace airs::learn
