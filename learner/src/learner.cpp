#include "airs/learn/learner.hpp"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <functional>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "airs/config/launch_file.hpp"
#include "airs/protocol/schedule.hpp"
#include "airs/learn/trainer_node.hpp"
#include "airs/state/manifest.hpp"

namespace airs::learn {

namespace fs = std::filesystem;

namespace {

LearningConfig learning_of(const YAML::Node& root, const env::Scenario& sc, bool training) {
  return training ? parse_learning_config(config::child_or_null(root, "learning"), sc) : LearningConfig{};
}

}  // namespace

Learner::Learner(const Options& o, const YAML::Node& root, const env::Scenario& sc, spdlog::logger& log)
    : run_dir_(o.run_dir),
      actors_(o.actors),
      cfg_(parse_learner_config(config::child_or_null(root, "learner"))),
      train_short_(short_learned(root)),
      train_long_(long_learned(root)),
      lcfg_(learning_of(root, sc, train_short_ || train_long_)),
      intake_(sc.config().short_per_long, sc.config().long_per_episode, o.actors),
      // Writes again what a state written twice waits for: any of the
      // versions a lagging state may ask for.
      repair_(static_cast<std::size_t>(std::max(4, weights_history_depth(lcfg_.policy_lag)))) {
  if (train_short_ || train_long_) {
    set_torch_threads(1);
    if (!keep_heap_for_updates()) log.warn("learner: glibc refused the heap settings for updates (heap.cpp)");
    if (cfg_.blas_threads > 0 && !set_blas_threads(cfg_.blas_threads)) {
      log.warn("learner.blas_threads: the BLAS is not OpenBLAS; left as it is");
    }
    const fs::path store = run_dir_.empty() ? fs::temp_directory_path() / ("airs_learner_" + std::to_string(::getpid()))
                                            : fs::path(run_dir_) / "learner";
    trainer_ = std::make_unique<Trainer>(lcfg_, sc, train_short_, train_long_, store.string(), o.resume);
  }
  // The run this learner's checkpoints belong to (airs_launch --resume and a resumed learner compare it).
  const state::RunIdentity identity = run_identity(o.config_file, o.actors, root);
  if (o.resume) {
    const ResumePoint point = read_resume_point(run_dir_, identity, root);
    if (point.renamed_manifest) log.warn("{}: the manifest of learner.ckpt, renamed into place", point.manifest.source.string());
    restore(point, intake_, trainer_ ? [this](const std::string& s) { trainer_->load(s); }
                                     : std::function<void(const std::string&)>());
    log.info("resumed from {} ({} steps, {} episodes)", point.ckpt.string(), intake_.total_steps(), intake_.episodes_done());
  }
  checkpoints_.emplace(run_dir_, cfg_, identity, intake_.episodes_done());
  // With a lag, or weights published every N > 1 transitions, the env no
  // longer waits for every transition and can run into the next episode.
  gated_ = trainer_ && state::mode_of(root) == "lockstep" && (lcfg_.policy_lag > 0 || lcfg_.publish_every > 1);
}

std::string Learner::training_label() const {
  if (!trainer_) return "";
  return fmt::format(" (training{}{})", train_short_ ? " short " + lcfg_.short_algorithm + "-vae" : "",
                     train_long_ ? " long dqn" : "");
}

bool Learner::step_outcome(const SampleKey& k, ShortStepIn& in) {
  if (!intake_.take(k, in)) return false;
  if (trainer_) trainer_->on_step_outcome(in);
  return true;
}

bool Learner::long_outcome(const SampleKey& k, LongStepIn& in) {
  if (!intake_.take(k, in)) return false;
  if (trainer_) trainer_->on_long_outcome(in);
  return true;
}

void Learner::short_state(const SampleKey& k, const std::vector<float>& state) {
  trainer_->on_short_state(k.actor, intake_.short_step(k), state);
}

void Learner::long_state(const SampleKey& k, const std::vector<float>& obs) {
  trainer_->on_long_state(k.actor, intake_.long_step(k), obs);
}

std::vector<Publication> Learner::held(std::vector<Publication> pubs) {
  for (const auto& p : pubs) repair_.published(p.policy, p.version, p.blob);
  return pubs;
}

std::vector<Publication> Learner::after_input(std::chrono::steady_clock::time_point now) {
  std::vector<Publication> pubs;
  if (trainer_) pubs = held(trainer_->take_publications());
  // Checkpoint once every actor's episode has fully arrived (both of its
  // terminal outcomes): the state between two episodes.
  if (checkpoints_->due(episodes_done(), now)) checkpoint();
  return pubs;
}

std::vector<Publication> Learner::current_publications() {
  return trainer_ ? held(trainer_->current_publications()) : std::vector<Publication>{};
}

std::vector<const WeightsRepair::Held*> Learner::repair(WeightsRepair::StateKind kind, const SampleKey& k,
                                                        std::uint64_t min_version,
                                                        std::chrono::steady_clock::time_point now) {
  return repair_.on_state(kind, k.actor, k.seq, min_version, now);
}

void Learner::checkpoint() {
  checkpoints_->write(intake_, [&] { return trainer_ ? trainer_->save() : std::string(); },
                      [&] { return synced_store_check(trainer_.get(), run_dir_); });
}

std::uint64_t Learner::episodes_done() const {
  if (!gated_) return intake_.episodes_done();
  std::uint64_t trained = 0;
  for (std::uint32_t a = 0; a < static_cast<std::uint32_t>(actors_); ++a) trained += trainer_->episodes_complete(a);
  return std::min(intake_.episodes_done(), trained);
}

bool Learner::between_episodes(std::size_t held) const {
  return intake_.at_episode_boundary() && episodes_done() == intake_.episodes_done() && held == 0;
}

std::vector<std::pair<std::string, std::string>> Learner::summary_fields(double wall_s) const {
  std::vector<std::pair<std::string, std::string>> fields = {
      {"actors", intake_.summary_yaml()},
      {"checkpoints",
       fmt::format("{{written: {}, ms_total: {:.1f}}}", checkpoints_->written(), checkpoints_->ms_total())}};
  if (trainer_) fields.push_back({"training", training_summary_yaml(trainer_->stats(), wall_s, checkpoints_->ms_total())});
  fields.push_back({"weights_rewritten", std::to_string(repair_.rewritten())});
  return fields;
}

}  // namespace airs::learn
