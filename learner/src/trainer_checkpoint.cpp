// The trainer's checkpoint (Trainer::save / Trainer::load): networks,
// replays, pending intake, generator, statistics and the weights history,
// as one TRN3 byte string.
#include "airs/learn/trainer.hpp"

#include <cstring>
#include <sstream>

namespace airs::learn {

namespace {

// Little-endian byte strings of the checkpoint (this machine's layout).
class Out {
 public:
  template <typename T>
  void pod(const T& v) {
    const auto* p = reinterpret_cast<const char*>(&v);
    s_.append(p, sizeof(T));
  }
  void str(const std::string& v) {
    pod<std::uint64_t>(v.size());
    s_ += v;
  }
  template <typename T>
  void vec(const std::vector<T>& v) {
    pod<std::uint64_t>(v.size());
    s_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  void reserve(std::size_t n) { s_.reserve(n); }
  std::string take() { return std::move(s_); }

 private:
  std::string s_;
};

class In {
 public:
  explicit In(const std::string& s) : p_(s.data()), end_(s.data() + s.size()) {}
  template <typename T>
  T pod() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, p_, sizeof(T));
    p_ += sizeof(T);
    return v;
  }
  std::string str() {
    const auto n = pod<std::uint64_t>();
    need(n);
    std::string v(p_, n);
    p_ += n;
    return v;
  }
  template <typename T>
  std::vector<T> vec() {
    const auto n = pod<std::uint64_t>();
    need(n * sizeof(T));
    std::vector<T> v(n);
    std::memcpy(v.data(), p_, n * sizeof(T));
    p_ += n * sizeof(T);
    return v;
  }
  bool done() const { return p_ == end_; }

 private:
  void need(std::uint64_t n) const {
    if (static_cast<std::uint64_t>(end_ - p_) < n) throw ModelFormatError("trainer checkpoint truncated");
  }
  const char* p_;
  const char* end_;
};

constexpr std::uint32_t kTrainerMagic = 0x54524e33;  // "TRN3" (TRN2 had no weights history, TRN1 no reward standardisation)

}  // namespace

std::string Trainer::save() const {
  // The string reserved once: grown by doubling it held the old and the new
  // buffer at once (25 MB more at the peak for a 17 MB checkpoint).
  const std::string vae = vae_.save(), td3 = td3_.save(), dqn = dqn_.save();
  Out w;
  w.reserve(save_bytes_bound() + vae.size() + td3.size() + dqn.size() + (64 << 10));  // + generator, stats
  w.pod(kTrainerMagic);
  w.pod<std::uint8_t>(train_short_);
  w.pod<std::uint8_t>(train_long_);
  w.str(vae);
  w.str(td3);
  w.str(dqn);
  for (const Ring* r : {&short_ring_, &long_ring_}) {
    w.pod<std::uint64_t>(r->head);
    w.pod<std::uint64_t>(r->size);
    w.vec(r->obs);
    w.vec(r->act);
    w.vec(r->reward);
    w.vec(r->next_obs);
    w.vec(r->done);
  }
  w.pod<std::uint64_t>(explored_.size());
  for (const Explored& x : explored_) {
    w.pod(x.s_row);
    w.pod(x.next_row);
    w.vec(x.action);
    w.pod(x.reward);
    w.pod<std::uint8_t>(x.done);
  }
  w.pod<std::uint64_t>(store_ ? store_->rows() : 0);
  w.pod<std::uint64_t>(short_.size());
  for (const auto& [actor, p] : short_) {
    w.pod(actor);
    w.pod(p.next);
    w.pod<std::uint8_t>(p.started);
    w.pod<std::uint64_t>(p.outcomes.size());
    for (const auto& [step, o] : p.outcomes) {
      w.pod(step);
      w.vec(o.state);
      w.vec(o.action);
      w.pod(o.reward);
      w.pod<std::uint8_t>(o.episode_end);
    }
    w.pod<std::uint64_t>(p.states.size());
    for (const auto& [step, s] : p.states) {
      w.pod(step);
      w.vec(s);
    }
  }
  w.pod<std::uint64_t>(long_.size());
  for (const auto& [actor, p] : long_) {
    w.pod(actor);
    w.pod(p.next);
    w.pod<std::uint8_t>(p.started);
    w.pod<std::uint64_t>(p.outcomes.size());
    for (const auto& [step, o] : p.outcomes) {
      w.pod(step);
      w.pod(o.action);
      w.pod(o.reward);
      w.pod<std::uint8_t>(o.episode_end);
    }
    w.pod<std::uint64_t>(p.obs.size());
    for (const auto& [step, s] : p.obs) {
      w.pod(step);
      w.vec(s);
    }
  }
  std::ostringstream g;
  g << gen_;
  w.str(g.str());
  // Field by field (no padding bytes); wall-clock totals are this process's.
  const TrainerStats& st = stats_;
  for (std::uint64_t v : {st.short_transitions, st.long_transitions, st.short_updates, st.long_updates}) w.pod(v);
  w.pod<std::uint8_t>(st.encoder_trained);
  for (double v : {st.vae_first_loss, st.vae_last_loss, st.last_critic_loss, st.last_actor_loss, st.last_q, st.last_dqn_loss}) {
    w.pod(v);
  }
  for (double v : {st.reward_shift, st.reward_scale, st.long_reward_shift, st.long_reward_scale}) w.pod(v);
  w.pod<std::uint8_t>(long_rewards_fitted_);
  // The published weights before the newest (policy_lag > 0; the newest is
  // exported again from the networks on load).
  for (const std::deque<Publication>* recent : {&recent_actor_, &recent_long_}) {
    const std::size_t n = recent->empty() ? 0 : recent->size() - 1;
    w.pod<std::uint64_t>(n);
    for (std::size_t i = 0; i < n; ++i) {
      w.pod((*recent)[i].version);
      w.str((*recent)[i].blob);
    }
  }
  return w.take();
}

void Trainer::load(const std::string& blob) {
  In r(blob);
  if (r.pod<std::uint32_t>() != kTrainerMagic) throw ModelFormatError("not a trainer checkpoint");
  if (r.pod<std::uint8_t>() != static_cast<std::uint8_t>(train_short_) ||
      r.pod<std::uint8_t>() != static_cast<std::uint8_t>(train_long_)) {
    throw ModelFormatError("trainer checkpoint trains other policies");
  }
  vae_.load(r.str());
  td3_.load(r.str());
  dqn_.load(r.str());
  for (Ring* g : {&short_ring_, &long_ring_}) {
    const auto head = r.pod<std::uint64_t>();
    const auto size = r.pod<std::uint64_t>();
    auto obs = r.vec<float>(), act = r.vec<float>(), rew = r.vec<float>(), nobs = r.vec<float>(), done = r.vec<float>();
    if (obs.size() != g->obs.size() || act.size() != g->act.size() || rew.size() != g->reward.size()) {
      throw ModelFormatError("trainer checkpoint: replay of another size");
    }
    g->head = head;
    g->size = size;
    g->obs = std::move(obs);
    g->act = std::move(act);
    g->reward = std::move(rew);
    g->next_obs = std::move(nobs);
    g->done = std::move(done);
  }
  explored_.resize(r.pod<std::uint64_t>());
  for (Explored& x : explored_) {
    x.s_row = r.pod<std::uint64_t>();
    x.next_row = r.pod<std::uint64_t>();
    x.action = r.vec<float>();
    x.reward = r.pod<float>();
    x.done = r.pod<std::uint8_t>() != 0;
  }
  const auto rows = r.pod<std::uint64_t>();
  if (store_) {
    if (rows > store_->rows() && rows > 0) {
      // The store of the interrupted run is still on disk: reopened by size.
      throw ModelFormatError("trainer checkpoint: the VAE state store has fewer rows than recorded");
    }
    store_->truncate(rows);
  }
  short_.clear();
  for (auto n = r.pod<std::uint64_t>(); n > 0; --n) {
    const auto actor = r.pod<std::uint32_t>();
    ShortPending& p = short_[actor];
    p.next = r.pod<std::uint64_t>();
    p.started = r.pod<std::uint8_t>() != 0;
    for (auto m = r.pod<std::uint64_t>(); m > 0; --m) {
      const auto step = r.pod<std::uint64_t>();
      ShortStepIn& o = p.outcomes[step];
      o.actor = actor;
      o.step = step;
      o.state = r.vec<float>();
      o.action = r.vec<float>();
      o.reward = r.pod<float>();
      o.episode_end = r.pod<std::uint8_t>() != 0;
    }
    for (auto m = r.pod<std::uint64_t>(); m > 0; --m) {
      const auto step = r.pod<std::uint64_t>();
      p.states[step] = r.vec<float>();
    }
  }
  long_.clear();
  for (auto n = r.pod<std::uint64_t>(); n > 0; --n) {
    const auto actor = r.pod<std::uint32_t>();
    LongPending& p = long_[actor];
    p.next = r.pod<std::uint64_t>();
    p.started = r.pod<std::uint8_t>() != 0;
    for (auto m = r.pod<std::uint64_t>(); m > 0; --m) {
      const auto step = r.pod<std::uint64_t>();
      LongStepIn& o = p.outcomes[step];
      o.actor = actor;
      o.step = step;
      o.action = r.pod<int>();
      o.reward = r.pod<float>();
      o.episode_end = r.pod<std::uint8_t>() != 0;
    }
    for (auto m = r.pod<std::uint64_t>(); m > 0; --m) {
      const auto step = r.pod<std::uint64_t>();
      p.obs[step] = r.vec<float>();
    }
  }
  std::istringstream g(r.str());
  g >> gen_;
  stats_ = TrainerStats{};
  for (std::uint64_t* v : {&stats_.short_transitions, &stats_.long_transitions, &stats_.short_updates, &stats_.long_updates}) {
    *v = r.pod<std::uint64_t>();
  }
  stats_.encoder_trained = r.pod<std::uint8_t>() != 0;
  for (double* v : {&stats_.vae_first_loss, &stats_.vae_last_loss, &stats_.last_critic_loss, &stats_.last_actor_loss,
                    &stats_.last_q, &stats_.last_dqn_loss}) {
    *v = r.pod<double>();
  }
  for (double* v : {&stats_.reward_shift, &stats_.reward_scale, &stats_.long_reward_shift, &stats_.long_reward_scale}) {
    *v = r.pod<double>();
  }
  long_rewards_fitted_ = r.pod<std::uint8_t>() != 0;
  const auto read_recent = [&](std::deque<Publication>& recent, const char* policy) {
    recent.clear();
    const auto n = r.pod<std::uint64_t>();
    if (n > static_cast<std::uint64_t>(cfg_.policy_lag)) throw ModelFormatError("trainer checkpoint: weights history of another policy lag");
    for (std::uint64_t i = 0; i < n; ++i) {
      const auto version = r.pod<std::uint64_t>();
      recent.push_back({policy, version, r.str()});
    }
  };
  read_recent(recent_actor_, kShortActorPolicy);
  read_recent(recent_long_, kLongPolicy);
  if (!r.done()) throw ModelFormatError("trainer checkpoint: trailing bytes");
  if (train_short_ && stats_.encoder_trained) remember(recent_actor_, {kShortActorPolicy, stats_.short_transitions, td3_.export_actor()});
  if (train_long_) remember(recent_long_, {kLongPolicy, stats_.long_transitions, dqn_.export_q()});
  out_.clear();
}

}  // namespace airs::learn
