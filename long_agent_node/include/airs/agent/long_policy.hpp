// The slow agent's policies: where the AIRS hovers during the next long
// interval, as an index into the scenario's grid. One interface for every
// scheme; the DQN plugs in behind it. No DDS. Used from one thread at a time.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <Eigen/Core>

#include "airs/env/scenario.hpp"

namespace YAML {
class Node;
}

namespace airs::agent {

struct LongObservation {
  int episode = 0, long_index = 0;
  std::uint64_t long_step = 0;    // global long-interval index of the actor
  Eigen::Vector3d airs_position;  // where the AIRS is now
  int airs_grid_index = 0;
  Eigen::MatrixXcd g_last;        // M x K, G of the last short interval (zeros at an episode start)
  double last_long_reward = 0.0;
};

class LongPolicy {
 public:
  virtual ~LongPolicy() = default;
  // A grid index in [0, grid.size()).
  virtual int act(const LongObservation& obs) = 0;
  virtual std::string name() const = 0;
  virtual std::uint64_t version() const { return 0; }
};

struct LongPolicyConfig {
  std::string kind = "fixed";  // fixed | random | model_based
  std::uint64_t seed = 1;
};

// Reads the launch file's `long_agent_node:` mapping (policy, seed) strictly;
// `seed` defaults to `default_seed`. Throws env::ConfigError.
LongPolicyConfig parse_long_policy_config(const YAML::Node& section, std::uint64_t default_seed);

// fixed: the grid point nearest scenario.airs.initial_position_m.
// random: a uniform grid point per long interval (stream keyed by the step).
// model_based: the grid point nearest above the UE area's centre at the
//   lowest altitude. The UE-AIRS link's path loss (exponent 3) dominates the
//   cascaded gain, and Fig. 6's blocked maps peak there.
std::unique_ptr<LongPolicy> make_long_policy(const LongPolicyConfig& cfg, const env::Scenario& sc);

}  // namespace airs::agent
