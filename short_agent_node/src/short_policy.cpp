#include "airs/agent/short_policy.hpp"

#include <cmath>

#include "airs/env/offload.hpp"
#include "airs/env/random.hpp"
#include "airs/config/yaml_reader.hpp"

namespace airs::agent {

namespace {

double wrap(double a) {
  a = std::fmod(a, 2.0 * M_PI);
  return a < 0.0 ? a + 2.0 * M_PI : a;
}

class FixedPolicy : public ShortPolicy {
 public:
  FixedPolicy(int k, int na, double ratio) : k_(k), na_(na), ratio_(ratio) {}
  void act(const ShortObservation&, ShortDecision& out) override {
    out.offload_ratio = Eigen::VectorXd::Constant(k_, ratio_);
    out.airs_phase = Eigen::VectorXd::Zero(na_);
    out.policy_version = 0;
  }
  std::string name() const override { return "fixed"; }

 private:
  int k_, na_;
  double ratio_;
};

class RandomPolicy : public ShortPolicy {
 public:
  RandomPolicy(int k, int na, std::uint64_t seed) : k_(k), na_(na), seed_(seed) {}
  void act(const ShortObservation& obs, ShortDecision& out) override {
    // Keyed by the step, so the same run gives the same actions in any process.
    env::Rng rng = env::make_stream(seed_, env::Stream::kAction, obs.step);
    out.offload_ratio.resize(k_);
    for (int k = 0; k < k_; ++k) out.offload_ratio[k] = rng.uniform();
    out.airs_phase.resize(na_);
    for (int n = 0; n < na_; ++n) out.airs_phase[n] = rng.uniform(0.0, 2.0 * M_PI);
    out.policy_version = 0;
  }
  std::string name() const override { return "random"; }

 private:
  int k_, na_;
  std::uint64_t seed_;
};

// Coherent AIRS phases and, per UE, the optimal ratio for the rate of the
// previous interval (the newest rate the AP has measured).
class ModelBasedPolicy : public ShortPolicy {
 public:
  explicit ModelBasedPolicy(const env::Scenario& sc) : sc_(sc), last_rate_(Eigen::VectorXd::Zero(sc.num_ues())) {}
  void act(const ShortObservation& obs, ShortDecision& out) override {
    out.airs_phase = coherent_phases(obs.h_as, obs.h_ua);
    out.offload_ratio.resize(sc_.num_ues());
    for (int k = 0; k < sc_.num_ues(); ++k) {
      // At an episode start R_prev is 0: keep the last rate measured.
      if (obs.prev_rate_bps[k] > 0.0) last_rate_[k] = obs.prev_rate_bps[k];
      out.offload_ratio[k] = env::optimal_offload_ratio(sc_.task(k), obs.workload_bits[k], last_rate_[k]);
    }
    out.policy_version = 0;
  }
  std::string name() const override { return "model_based"; }

 private:
  const env::Scenario& sc_;
  Eigen::VectorXd last_rate_;
};

}  // namespace

Eigen::VectorXd coherent_phases(const Eigen::MatrixXcd& h_as, const Eigen::MatrixXcd& h_ua) {
  const Eigen::Index na = h_ua.rows();
  Eigen::VectorXd phase(na);
  if (na == 0) return phase;
  Eigen::Index best = 0;
  h_ua.colwise().squaredNorm().maxCoeff(&best);
  for (Eigen::Index n = 0; n < na; ++n) phase[n] = wrap(std::arg(h_as(n, 0)) - std::arg(h_ua(n, best)));
  return phase;
}

ShortPolicyConfig parse_short_policy_config(const YAML::Node& section, std::uint64_t default_seed) {
  ShortPolicyConfig c;
  c.seed = default_seed;
  config::YamlReader r(section, "short_agent_node");
  r.read("policy", c.kind);
  r.read("fixed_ratio", c.fixed_ratio);
  r.read("phases", c.phases);
  r.read("seed", c.seed);
  r.finish();
  if (c.kind != "fixed" && c.kind != "random" && c.kind != "model_based" && c.kind != "learned") {
    r.fail("policy", "expected fixed, random, model_based or learned");
  }
  if (!(c.fixed_ratio >= 0.0 && c.fixed_ratio <= 1.0)) r.fail("fixed_ratio", "must lie in [0, 1]");
  if (c.phases != "random" && c.phases != "zero" && c.phases != "coherent") r.fail("phases", "expected random, zero or coherent");
  return c;
}

std::unique_ptr<ShortPolicy> make_short_policy(const ShortPolicyConfig& cfg, const env::Scenario& sc) {
  if (cfg.kind == "fixed") {
    return std::make_unique<FixedPolicy>(sc.num_ues(), sc.airs_elements(), cfg.fixed_ratio);
  }
  if (cfg.kind == "random") return std::make_unique<RandomPolicy>(sc.num_ues(), sc.airs_elements(), cfg.seed);
  if (cfg.kind == "model_based") return std::make_unique<ModelBasedPolicy>(sc);
  throw env::ConfigError("short_agent_node.policy: expected fixed, random, model_based or learned (got '" + cfg.kind + "')");
}

}  // namespace airs::agent
