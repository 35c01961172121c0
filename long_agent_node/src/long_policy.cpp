#include "airs/agent/long_policy.hpp"

#include "airs/env/random.hpp"
#include "airs/config/yaml_reader.hpp"

namespace airs::agent {

namespace {

class FixedPlacement : public LongPolicy {
 public:
  explicit FixedPlacement(int index) : index_(index) {}
  int act(const LongObservation&) override { return index_; }
  std::string name() const override { return "fixed"; }

 private:
  int index_;
};

class RandomPlacement : public LongPolicy {
 public:
  RandomPlacement(int grid_size, std::uint64_t seed) : grid_size_(grid_size), seed_(seed) {}
  int act(const LongObservation& obs) override {
    env::Rng rng = env::make_stream(seed_, env::Stream::kAction, 0x4C4F4E47ULL ^ obs.long_step);  // "LONG"
    return static_cast<int>(rng.below(static_cast<std::uint64_t>(grid_size_)));
  }
  std::string name() const override { return "random"; }

 private:
  int grid_size_;
  std::uint64_t seed_;
};

}  // namespace

LongPolicyConfig parse_long_policy_config(const YAML::Node& section, std::uint64_t default_seed) {
  LongPolicyConfig c;
  c.seed = default_seed;
  config::YamlReader r(section, "long_agent_node");
  r.read("policy", c.kind);
  r.read("seed", c.seed);
  r.finish();
  if (c.kind != "fixed" && c.kind != "random" && c.kind != "model_based" && c.kind != "learned") {
    r.fail("policy", "expected fixed, random, model_based or learned");
  }
  return c;
}

std::unique_ptr<LongPolicy> make_long_policy(const LongPolicyConfig& cfg, const env::Scenario& sc) {
  const env::AirsGrid& g = sc.config().grid;
  if (cfg.kind == "fixed") return std::make_unique<FixedPlacement>(g.nearest_index(sc.config().airs_initial_position));
  if (cfg.kind == "random") return std::make_unique<RandomPlacement>(g.size(), cfg.seed);
  if (cfg.kind == "model_based") {
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (const auto& u : sc.ue_positions()) centre += u;
    centre /= static_cast<double>(sc.ue_positions().size());
    return std::make_unique<FixedPlacement>(g.nearest_index({centre.x(), centre.y(), g.z_min_m}));
  }
  throw env::ConfigError("long_agent_node.policy: expected fixed, random, model_based or learned (got '" + cfg.kind + "')");
}

}  // namespace airs::agent
