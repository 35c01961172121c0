// The learner node's cores together, without DDS: set up from the launch file
// (the learner: section and, when agents are learned, learning: and a
// Trainer), resumed from a checkpoint on request, then driven by the node's
// one worker thread. Each input of an actor goes into the intake (its
// sequence ledgers drop a duplicate) and into the trainer; after each input
// the weights to publish are handed back (and held to be written again for a
// state that waits for them, weights_repair.hpp) and a checkpoint is written
// when one is due (between two episodes). In lockstep with a policy lag the
// node holds inputs of an actor's next episode (episode_gate.hpp, gated())
// and checkpoints count the episodes the trainer has completed. The node
// turns samples into these inputs and publishes.
//
// Not thread-safe: the learner's one ingesting thread.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "airs/env/scenario.hpp"
#include "airs/learn/checkpoint.hpp"
#include "airs/learn/learner_config.hpp"
#include "airs/learn/learning.hpp"
#include "airs/learn/ledger.hpp"
#include "airs/learn/trainer.hpp"
#include "airs/learn/weights_repair.hpp"

namespace spdlog {
class logger;
}

namespace airs::learn {

class Learner {
 public:
  struct Options {
    std::string config_file;  // the launch file (its text is the run's identity)
    std::string run_dir;      // empty: no checkpoints, the state store in the temporary directory
    int actors = 1;
    bool resume = false;  // continue from <run_dir>/checkpoints/learner.ckpt
  };
  // `root`: the resolved launch file. Throws config::ConfigError (a bad
  // section, --resume of another run) or state::StateError.
  Learner(const Options& o, const YAML::Node& root, const env::Scenario& sc, spdlog::logger& log);

  const LearnerConfig& config() const { return cfg_; }
  const LearningConfig& learning() const { return lcfg_; }  // defaults when nothing is learned
  bool training() const { return trainer_ != nullptr; }
  Trainer* trainer() { return trainer_.get(); }
  const Intake& intake() const { return intake_; }
  const Checkpointer& checkpoints() const { return *checkpoints_; }
  bool gated() const { return gated_; }
  // " (training short td3-vae long dqn)", or empty when nothing is learned.
  std::string training_label() const;

  // A step or long outcome: false (nothing taken) for a duplicate or an
  // actor not configured (Intake::take).
  bool step_outcome(const SampleKey& k, ShortStepIn& in);
  bool long_outcome(const SampleKey& k, LongStepIn& in);
  // A successor state (training() only).
  void short_state(const SampleKey& k, const std::vector<float>& state);
  void long_state(const SampleKey& k, const std::vector<float>& obs);

  // After each input: the weights to publish (none without a trainer), and a
  // checkpoint when one is due at `now`.
  std::vector<Publication> after_input(std::chrono::steady_clock::time_point now);
  // The newest weights of each policy (a restarted learner publishes them again).
  std::vector<Publication> current_publications();
  // The held weights to write again for a state (WeightsRepair::on_state).
  std::vector<const WeightsRepair::Held*> repair(WeightsRepair::StateKind kind, const SampleKey& k,
                                                 std::uint64_t min_version, std::chrono::steady_clock::time_point now);
  // Writes a checkpoint now (a request, the final one).
  void checkpoint();
  // Episodes whose every input is taken in (gated: and trained).
  std::uint64_t episodes_done() const;
  // Whether a checkpoint now holds whole episodes only, with `held` inputs
  // waiting in the gate.
  bool between_episodes(std::size_t held) const;
  // The actors, checkpoints, training and weights_rewritten entries of
  // learner_summary.yaml; `wall_s`: the time from ready to stop.
  std::vector<std::pair<std::string, std::string>> summary_fields(double wall_s) const;

 private:
  std::vector<Publication> held(std::vector<Publication> pubs);

  std::string run_dir_;
  int actors_;
  LearnerConfig cfg_;
  bool train_short_, train_long_;
  LearningConfig lcfg_;
  std::unique_ptr<Trainer> trainer_;
  Intake intake_;
  std::optional<Checkpointer> checkpoints_;
  WeightsRepair repair_;
  bool gated_;
};

}  // namespace airs::learn
