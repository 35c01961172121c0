// The fast agent's policies: what the AP decides every short interval
// (offloading ratios and AIRS phases) from its observation
// s = [L, H_AS, H_UA, R_prev] (paper eq. 21). One interface for every scheme;
// learned policies plug in behind it. No DDS. A policy is used from one
// thread at a time.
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

struct ShortObservation {
  int episode = 0, long_index = 0, short_index = 0;
  std::uint64_t step = 0;            // global short-interval index of the actor
  Eigen::VectorXd workload_bits;     // K
  Eigen::MatrixXcd h_as;             // N_A x M
  Eigen::MatrixXcd h_ua;             // N_A x K
  Eigen::VectorXd prev_rate_bps;     // K
  Eigen::Vector3d airs_position;
  int airs_grid_index = 0;
};

struct ShortDecision {
  Eigen::VectorXd offload_ratio;  // K, in [0, 1]
  Eigen::VectorXd airs_phase;     // N_A, [0, 2 pi)
  std::uint64_t policy_version = 0;
};

class ShortPolicy {
 public:
  virtual ~ShortPolicy() = default;
  virtual void act(const ShortObservation& obs, ShortDecision& out) = 0;
  virtual std::string name() const = 0;
};

struct ShortPolicyConfig {
  std::string kind = "model_based";  // fixed | random | model_based | learned
  double fixed_ratio = 0.5;          // fixed: every UE's ratio (phases zero)
  std::string phases = "random";     // learned, ratios only: AIRS phases random | zero | coherent
  std::uint64_t seed = 1;            // random: stream seed
};

// Reads the launch file's `short_agent_node:` mapping (policy, fixed_ratio,
// phases, seed) strictly; `seed` defaults to `default_seed`. Throws env::ConfigError.
ShortPolicyConfig parse_short_policy_config(const YAML::Node& section, std::uint64_t default_seed);

// Throws env::ConfigError for an unknown kind or a ratio outside [0, 1].
// `learned` is built by the node (LearnedShortPolicy), not here.
std::unique_ptr<ShortPolicy> make_short_policy(const ShortPolicyConfig& cfg, const env::Scenario& sc);

// Phases that add every AIRS element's path coherently for the UE with the
// strongest AIRS link, at the first AP antenna:
// theta_n = arg H_AS[n, 0] - arg H_UA[n, k*]. O(N_A).
Eigen::VectorXd coherent_phases(const Eigen::MatrixXcd& h_as, const Eigen::MatrixXcd& h_ua);

}  // namespace airs::agent
