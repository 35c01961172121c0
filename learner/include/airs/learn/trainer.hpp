// The learner's training core (no DDS): assembles transitions from the
// states and outcomes of each actor, pre-trains the VAE on the exploratory
// rollouts, runs the TD3 (or DDPG) and DQN updates on standardised rewards
// (LearningConfig::normalize_rewards) and produces the policy weights to
// publish, following the version schedule of schedule.hpp.
//
// Inputs may arrive in any order across topics: a short transition t of an
// actor is complete once its outcome and either the state of step t + 1 or
// its episode end are known, and complete transitions are processed in step
// order per actor (likewise for long transitions). Every update draws its
// minibatch from the trainer's own generator, so a checkpoint (save/load)
// taken between two inputs continues bit-identically.
//
// The VAE pre-training states go to a file in `store_dir` (about 15 kB per
// state at the paper's sizes: 80 000 of them would not fit the memory
// budget), read back in shuffled minibatches.
//
// Not thread-safe: one thread feeds a Trainer.
#pragma once

#include <cstdint>
#include <cstdio>
#include <deque>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "airs/env/scenario.hpp"
#include "airs/learn/learning.hpp"
#include "airs/learn/rl.hpp"
#include "airs/learn/transition.hpp"  // ShortStepIn, LongStepIn

namespace airs::learn {

struct Publication {
  std::string policy;  // kShortActorPolicy, kShortEncoderPolicy or kLongPolicy
  std::uint64_t version = 0;
  std::string blob;
};

struct TrainerStats {
  std::uint64_t short_transitions = 0, long_transitions = 0;
  std::uint64_t short_updates = 0, long_updates = 0;
  bool encoder_trained = false;
  double vae_first_loss = 0.0, vae_last_loss = 0.0;  // ELBO per sample, first and last pre-training epoch
  double last_critic_loss = 0.0, last_actor_loss = 0.0, last_q = 0.0, last_dqn_loss = 0.0;
  double update_ms_total = 0.0, pretrain_s = 0.0, publish_ms_total = 0.0;
  // The reward standardisation (LearningConfig::normalize_rewards): the
  // networks learn from (r - shift) / scale; 0 and 1 until fitted or when off.
  double reward_shift = 0.0, reward_scale = 1.0, long_reward_shift = 0.0, long_reward_scale = 1.0;
  // Wall time of each TD3 (DDPG) and DQN update of this process, ms (not checkpointed).
  std::vector<float> short_update_ms, long_update_ms;
};

// Raw pre-training states in a file of little-endian float rows; an existing file is
// reopened with the rows it holds. Keeps the CRC-32 of its rows, which the
// checkpoint manifest records (checkpoints/learner.yaml) so that a resume
// refuses a store whose bytes changed.
class StateStore {
 public:
  StateStore(std::string path, std::size_t dim);
  ~StateStore();
  StateStore(const StateStore&) = delete;
  StateStore& operator=(const StateStore&) = delete;
  void append(const std::vector<float>& row);
  void read(std::size_t i, float* out) const;
  std::size_t rows() const { return rows_; }
  // Drops rows from n on (resume from a checkpoint with n rows).
  void truncate(std::size_t n);
  // Every row on disk (fflush, fsync): before a checkpoint that counts them.
  // Throws state::StateError naming the file (a full disk, say).
  void sync();
  const std::string& path() const { return path_; }
  std::uint64_t bytes() const { return static_cast<std::uint64_t>(rows_) * dim_ * sizeof(float); }
  std::uint32_t crc() const { return crc_; }  // CRC-32 of the first bytes() bytes

 private:
  std::string path_;
  std::size_t dim_, rows_ = 0;
  std::uint32_t crc_ = 0;
  std::FILE* f_ = nullptr;
};

class Trainer {
 public:
  // Throws RlConfigError / std::runtime_error (store not writable). With
  // `resume` the state store in store_dir is kept for load().
  Trainer(const LearningConfig& cfg, const env::Scenario& sc, bool train_short, bool train_long,
          const std::string& store_dir, bool resume = false);
  ~Trainer();

  // The outcome of short step `in.step`.
  void on_step_outcome(const ShortStepIn& in);
  // The state of `step` (the successor of transition step - 1).
  void on_short_state(std::uint32_t actor, std::uint64_t step, const std::vector<float>& state);
  void on_long_outcome(const LongStepIn& in);
  // s_long of `step` (long_obs layout).
  void on_long_state(std::uint32_t actor, std::uint64_t step, const std::vector<float>& obs);

  // Weights produced since the last call, in order.
  std::vector<Publication> take_publications();
  // The newest weights of each trained policy, after the learning.policy_lag
  // versions before it (oldest first) that a lagging state may still ask for:
  // published at start (the DQN's initial weights, version 0) and by a
  // restarted learner. Weights travel as airs-policy/2 (inference.hpp). The
  // networks as they are: with learning.publish_every > 1 that is a
  // published version only between two episodes (where checkpoints are).
  std::vector<Publication> current_publications() const;

  // Episodes of `actor` whose every short and long transition is complete
  // (the trainer's state between two episodes; EpisodeGate).
  std::uint64_t episodes_complete(std::uint32_t actor) const;

  const TrainerStats& stats() const { return stats_; }
  // Metrics of the last updates, for the node's log.
  const Metrics& last_short_metrics() const { return short_metrics_; }

  std::string save() const;
  void load(const std::string& blob);  // throws ModelFormatError
  // At least the bytes save() writes for the replay rings, the exploration
  // transitions, the pending inputs and the weights history (all but the
  // networks' and a few fixed fields): save() reserves that much up front.
  std::size_t save_bytes_bound() const;
  // The VAE pre-training store (nullptr when the short policy is not learned).
  StateStore* store() const { return store_.get(); }

 private:
  // The intake of one actor's short (ShortStepIn, states s_t) or long
  // (LongStepIn, s_long) steps not yet complete. The io() members are the
  // checkpoint's layout (trainer_checkpoint.cpp).
  template <class Outcome>
  struct Pending {
    std::map<std::uint64_t, Outcome> outcomes;
    std::map<std::uint64_t, std::vector<float>> states;
    std::uint64_t next = 0;  // next transition to complete
    bool started = false;
    template <class A>
    void io(A& a);
  };
  using ShortPending = Pending<ShortStepIn>;
  using LongPending = Pending<LongStepIn>;
  // A transition ring of fixed-width rows.
  struct Ring {
    std::size_t obs_dim = 0, act_dim = 0, capacity = 0, head = 0, size = 0;
    std::vector<float> obs, act, reward, next_obs, done;
    void init(std::size_t o, std::size_t a, std::size_t cap);
    void push(const float* o, const float* a, float r, const float* no, bool d);
    template <class A>
    void io(A& a);
  };
  // An exploration transition waiting for the encoder: rows of the store.
  struct Explored {
    std::uint64_t s_row = 0, next_row = 0;
    std::vector<float> action;
    float reward = 0.0f;
    bool done = false;
    template <class A>
    void io(A& a);
  };

  // The checkpoint (save, load): one description for both.
  template <class A>
  void io(A& a);

  void drain_short(std::uint32_t actor);
  void drain_long(std::uint32_t actor);
  void complete_short(const ShortStepIn& o, const std::vector<float>* next_state);
  void complete_long(const LongStepIn& o, const std::vector<float>& obs, const std::vector<float>* next_obs);
  void pretrain_encoder();
  void features(const std::vector<float>& state, std::vector<float>& out) const;
  // The replay's action of a transition: ratios and the actor's phase
  // outputs (the executed phases less the state's reference, if any).
  std::vector<float> td3_action(const std::vector<float>& state, const std::vector<float>& action) const;
  void fit_short_rewards();
  void fit_long_rewards();
  void short_updates();
  void long_updates();
  void publish_short_actor();
  void publish_long();
  // Keeps `p` among the policy's last weights_history_depth(policy_lag)
  // publications (nothing with a lag of 0).
  void remember(std::deque<Publication>& recent, const Publication& p);
  std::uint64_t draw(std::uint64_t n);

  LearningConfig cfg_;
  const env::Scenario& sc_;
  bool train_short_, train_long_;
  Vae vae_;
  Td3 td3_;
  Dqn dqn_;
  std::unique_ptr<StateStore> store_;
  std::map<std::uint32_t, ShortPending> short_;
  std::map<std::uint32_t, LongPending> long_;
  Ring short_ring_, long_ring_;
  std::deque<Explored> explored_;
  std::mt19937_64 gen_;
  TrainerStats stats_;
  Metrics short_metrics_;
  std::vector<Publication> out_;
  std::deque<Publication> recent_actor_, recent_long_;  // oldest first; the newest last
  std::vector<float> f_, nf_;
  bool long_rewards_fitted_ = false;
};

}  // namespace airs::learn
