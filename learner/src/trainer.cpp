#include "airs/learn/trainer.hpp"

#include <algorithm>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <numeric>
#include <stdexcept>

#include <unistd.h>

#include "airs/state/archive.hpp"
#include "airs/state/files.hpp"

namespace airs::learn {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// Mean and standard deviation of `rewards`, accumulated in double in order
// (deterministic); a spread of 0 (or no rewards) gives scale 1.
template <typename It>
void fit_standardisation(It first, It last, double& shift, double& scale) {
  double n = 0.0, sum = 0.0;
  for (It i = first; i != last; ++i, n += 1.0) sum += static_cast<double>(*i);
  shift = n > 0.0 ? sum / n : 0.0;
  double ss = 0.0;
  for (It i = first; i != last; ++i) ss += (static_cast<double>(*i) - shift) * (static_cast<double>(*i) - shift);
  const double sd = n > 0.0 ? std::sqrt(ss / n) : 0.0;
  scale = sd > 1e-12 ? sd : 1.0;
}

}  // namespace

// ------------------------------------------------------------------ StateStore

StateStore::StateStore(std::string path, std::size_t dim) : path_(std::move(path)), dim_(dim) {
  if (fs::exists(path_)) {
    f_ = std::fopen(path_.c_str(), "r+b");
    rows_ = static_cast<std::size_t>(fs::file_size(path_)) / (dim_ * sizeof(float));
  } else {
    f_ = std::fopen(path_.c_str(), "w+b");
  }
  if (f_ == nullptr) throw std::runtime_error("cannot write " + path_);
  if (rows_ > 0) crc_ = state::crc32_of_file(path_, bytes());
}

StateStore::~StateStore() {
  if (f_ != nullptr) std::fclose(f_);
}

void StateStore::append(const std::vector<float>& row) {
  if (row.size() != dim_) throw std::invalid_argument("state store: row of " + std::to_string(row.size()) + " floats");
  // Little-endian floats on disk, as the archive's (airs/state/archive.hpp).
  const void* bytes = row.data();
  std::vector<std::uint8_t> swapped;
  if constexpr (!state::kBlockCopy) {
    swapped.resize(dim_ * sizeof(float));
    state::le::store_n(row.data(), dim_, swapped.data());
    bytes = swapped.data();
  }
  if (std::fseek(f_, static_cast<long>(rows_ * dim_ * sizeof(float)), SEEK_SET) != 0 ||
      std::fwrite(bytes, sizeof(float), dim_, f_) != dim_) {
    state::flush_or_throw(f_, path_);  // names the errno
    throw std::runtime_error("cannot append to " + path_);
  }
  crc_ = state::crc32(state::ByteSpan(bytes, dim_ * sizeof(float)), crc_);
  ++rows_;
}

void StateStore::read(std::size_t i, float* out) const {
  if (i >= rows_) throw std::out_of_range("state store: row " + std::to_string(i));
  if (std::fseek(f_, static_cast<long>(i * dim_ * sizeof(float)), SEEK_SET) != 0 ||
      std::fread(out, sizeof(float), dim_, f_) != dim_) {
    throw std::runtime_error("cannot read " + path_);
  }
  if constexpr (!state::kBlockCopy) state::le::load_n(reinterpret_cast<const std::uint8_t*>(out), dim_, out);
}

void StateStore::truncate(std::size_t n) {
  state::flush_or_throw(f_, path_);
  fs::resize_file(path_, n * dim_ * sizeof(float));
  if (n != rows_) {
    rows_ = n;
    crc_ = n > 0 ? state::crc32_of_file(path_, bytes()) : 0;
  }
}

void StateStore::sync() {
  state::flush_or_throw(f_, path_);
  if (::fsync(::fileno(f_)) != 0) throw state::StateError("cannot write " + path_ + ": " + std::strerror(errno));
}

// ------------------------------------------------------------------------ Ring

void Trainer::Ring::init(std::size_t o, std::size_t a, std::size_t cap) {
  obs_dim = o;
  act_dim = a;
  capacity = cap;
  head = size = 0;
  obs.assign(cap * o, 0.0f);
  act.assign(cap * a, 0.0f);
  reward.assign(cap, 0.0f);
  next_obs.assign(cap * o, 0.0f);
  done.assign(cap, 0.0f);
}

void Trainer::Ring::push(const float* o, const float* a, float r, const float* no, bool d) {
  std::copy(o, o + obs_dim, obs.begin() + static_cast<std::ptrdiff_t>(head * obs_dim));
  std::copy(a, a + act_dim, act.begin() + static_cast<std::ptrdiff_t>(head * act_dim));
  std::copy(no, no + obs_dim, next_obs.begin() + static_cast<std::ptrdiff_t>(head * obs_dim));
  reward[head] = r;
  done[head] = d ? 1.0f : 0.0f;
  head = (head + 1) % capacity;
  size = std::min(size + 1, capacity);
}

// --------------------------------------------------------------------- Trainer

Trainer::Trainer(const LearningConfig& cfg, const env::Scenario& sc, bool train_short, bool train_long,
                 const std::string& store_dir, bool resume)
    : cfg_(cfg), sc_(sc), train_short_(train_short), train_long_(train_long), vae_(cfg.vae), td3_(cfg.td3),
      dqn_(cfg.dqn), gen_(cfg.td3.seed * 7919 + 17) {
  short_ring_.init(static_cast<std::size_t>(cfg.td3.obs_dim), static_cast<std::size_t>(td3_.action_dim()),
                   static_cast<std::size_t>(cfg.td3.replay_capacity));
  long_ring_.init(static_cast<std::size_t>(cfg.dqn.obs_dim), 1, static_cast<std::size_t>(cfg.dqn.replay_capacity));
  if (train_short_) {
    fs::create_directories(store_dir);
    store_ = std::make_unique<StateStore>((fs::path(store_dir) / "vae_states.f32").string(),
                                          static_cast<std::size_t>(cfg.vae.input_dim));
    if (!resume) store_->truncate(0);
  }
  if (train_long_) remember(recent_long_, {kLongPolicy, 0, dqn_.export_q()});
}

void Trainer::remember(std::deque<Publication>& recent, const Publication& p) {
  if (cfg_.policy_lag <= 0) return;  // only the newest is ever wanted: exported again when needed
  recent.push_back(p);
  while (recent.size() > static_cast<std::size_t>(weights_history_depth(cfg_.policy_lag))) recent.pop_front();
}

Trainer::~Trainer() = default;

std::uint64_t Trainer::draw(std::uint64_t n) { return gen_() % n; }

std::size_t Trainer::save_bytes_bound() const {
  // A count (8 bytes) per vector and up to 32 bytes of fixed fields per element.
  const auto floats = [](const std::vector<float>& v) { return 8 + v.size() * sizeof(float); };
  std::size_t n = 0;
  for (const Ring* r : {&short_ring_, &long_ring_}) {
    n += 16 + floats(r->obs) + floats(r->act) + floats(r->reward) + floats(r->next_obs) + floats(r->done);
  }
  for (const Explored& x : explored_) n += 32 + floats(x.action);
  for (const auto& [actor, p] : short_) {
    for (const auto& [step, o] : p.outcomes) n += 32 + floats(o.state) + floats(o.action);
    for (const auto& [step, s] : p.states) n += 32 + floats(s);
  }
  for (const auto& [actor, p] : long_) {
    n += 32 * p.outcomes.size();
    for (const auto& [step, s] : p.states) n += 32 + floats(s);
  }
  for (const std::deque<Publication>* recent : {&recent_actor_, &recent_long_}) {
    for (const Publication& pub : *recent) n += 32 + pub.blob.size();
  }
  return n;
}

void Trainer::on_step_outcome(const ShortStepIn& in) {
  ShortPending& p = short_[in.actor];
  if (!p.started) {
    p.started = true;
    p.next = in.step;
  }
  if (in.step < p.next) return;  // already complete (a duplicate)
  p.outcomes[in.step] = in;
  drain_short(in.actor);
}

void Trainer::on_short_state(std::uint32_t actor, std::uint64_t step, const std::vector<float>& state) {
  ShortPending& p = short_[actor];
  if (p.started && step < p.next + 1) return;  // only successors of transitions not yet complete matter
  p.states[step] = state;
  drain_short(actor);
}

void Trainer::drain_short(std::uint32_t actor) {
  ShortPending& p = short_[actor];
  for (;;) {
    auto o = p.outcomes.find(p.next);
    if (o == p.outcomes.end()) break;
    if (o->second.episode_end) {
      complete_short(o->second, nullptr);
    } else {
      auto s = p.states.find(p.next + 1);
      if (s == p.states.end()) break;
      complete_short(o->second, &s->second);
    }
    p.outcomes.erase(o);
    ++p.next;
    p.states.erase(p.states.begin(), p.states.lower_bound(p.next + 1));
  }
}

void Trainer::on_long_outcome(const LongStepIn& in) {
  LongPending& p = long_[in.actor];
  if (!p.started) {
    p.started = true;
    p.next = in.step;
  }
  if (in.step < p.next) return;
  p.outcomes[in.step] = in;
  drain_long(in.actor);
}

void Trainer::on_long_state(std::uint32_t actor, std::uint64_t step, const std::vector<float>& obs) {
  LongPending& p = long_[actor];
  if (p.started && step < p.next) return;
  p.states[step] = obs;
  drain_long(actor);
}

void Trainer::drain_long(std::uint32_t actor) {
  LongPending& p = long_[actor];
  for (;;) {
    auto o = p.outcomes.find(p.next);
    auto s = p.states.find(p.next);
    if (o == p.outcomes.end() || s == p.states.end()) break;
    if (o->second.episode_end) {
      complete_long(o->second, s->second, nullptr);
    } else {
      auto ns = p.states.find(p.next + 1);
      if (ns == p.states.end()) break;
      complete_long(o->second, s->second, &ns->second);
    }
    p.outcomes.erase(o);
    ++p.next;
    p.states.erase(p.states.begin(), p.states.lower_bound(p.next));
  }
}

std::vector<float> Trainer::td3_action(const std::vector<float>& state, const std::vector<float>& action) const {
  const auto k = static_cast<std::size_t>(cfg_.td3.num_ratios);
  const auto n = static_cast<std::size_t>(cfg_.td3.num_phases);
  std::vector<float> a(action.begin(), action.begin() + static_cast<std::ptrdiff_t>(std::min(action.size(), k + n)));
  if (a.size() == k + n) phases_to_actor(cfg_, sc_, state, a.data() + k, n);
  return a;
}

void Trainer::features(const std::vector<float>& state, std::vector<float>& out) const {
  short_obs(cfg_, sc_, vae_.encode_mean(state), state, out);
}

void Trainer::complete_short(const ShortStepIn& o, const std::vector<float>* next_state) {
  ++stats_.short_transitions;
  if (!train_short_) return;
  if (!stats_.encoder_trained) {
    // An exploratory transition: its states go to the pre-training store.
    Explored x;
    x.s_row = store_->rows();
    store_->append(o.state);
    x.next_row = x.s_row;
    if (next_state != nullptr) {
      x.next_row = store_->rows();
      store_->append(*next_state);
    }
    x.action = td3_action(o.state, o.action);
    x.reward = o.reward;
    x.done = next_state == nullptr;
    explored_.push_back(std::move(x));
    if (explored_.size() > short_ring_.capacity) explored_.pop_front();
    if (stats_.short_transitions >= static_cast<std::uint64_t>(cfg_.exploration_states)) {
      pretrain_encoder();
      short_updates();
      publish_short_actor();
    }
    return;
  }
  features(o.state, f_);
  if (next_state != nullptr) {
    features(*next_state, nf_);
  } else {
    nf_ = f_;
  }
  const std::vector<float> a = td3_action(o.state, o.action);
  short_ring_.push(f_.data(), a.data(), o.reward, nf_.data(), next_state == nullptr);
  short_updates();
  const auto per_episode = static_cast<std::uint64_t>(sc_.config().short_per_long) * sc_.config().long_per_episode;
  if (publishes_after(stats_.short_transitions, static_cast<std::uint64_t>(cfg_.publish_every), per_episode)) publish_short_actor();
}

void Trainer::pretrain_encoder() {
  const auto t0 = Clock::now();
  const std::size_t dim = static_cast<std::size_t>(cfg_.vae.input_dim);
  const std::size_t rows = store_->rows();
  // Normaliser (per-dimension mean and spread) from the first 500 states,
  // which estimate each spread to a few per cent while keeping the fit's
  // copies small (the peak memory of pre-training); then shuffled minibatch
  // epochs over every stored state.
  const std::size_t fit_rows = std::min<std::size_t>(rows, 500);
  std::vector<float> buf(fit_rows * dim);
  for (std::size_t i = 0; i < fit_rows; ++i) store_->read(i, &buf[i * dim]);
  vae_.pretrain(buf, fit_rows, 0);
  const std::size_t batch = static_cast<std::size_t>(cfg_.vae.batch_size);
  std::vector<std::size_t> order(rows);
  std::iota(order.begin(), order.end(), 0);
  buf.assign(batch * dim, 0.0f);
  for (int e = 0; e < cfg_.vae.epochs; ++e) {
    for (std::size_t i = rows; i > 1; --i) std::swap(order[i - 1], order[draw(i)]);
    double loss = 0.0;
    std::size_t n = 0;
    for (std::size_t b = 0; b + batch <= rows; b += batch) {
      for (std::size_t r = 0; r < batch; ++r) store_->read(order[b + r], &buf[r * dim]);
      loss += vae_.train_step(buf, batch).loss;
      ++n;
    }
    if (n > 0) {
      if (e == 0) stats_.vae_first_loss = loss / static_cast<double>(n);
      stats_.vae_last_loss = loss / static_cast<double>(n);
    }
  }
  stats_.encoder_trained = true;
  stats_.pretrain_s = ms_since(t0) / 1000.0;
  fit_short_rewards();
  // The explored transitions enter the TD3 replay with their latent states.
  std::vector<float> s(dim), ns(dim);
  for (const Explored& x : explored_) {
    store_->read(x.s_row, s.data());
    features(s, f_);
    store_->read(x.next_row, ns.data());
    features(ns, nf_);
    short_ring_.push(f_.data(), x.action.data(), x.reward, nf_.data(), x.done);
  }
  explored_.clear();
  out_.push_back({kShortEncoderPolicy, stats_.short_transitions, vae_.export_encoder()});
}

void Trainer::fit_short_rewards() {
  if (!cfg_.normalize_rewards) return;
  std::vector<float> r;
  r.reserve(explored_.size());
  for (const Explored& x : explored_) r.push_back(x.reward);
  fit_standardisation(r.begin(), r.end(), stats_.reward_shift, stats_.reward_scale);
}

void Trainer::fit_long_rewards() {
  long_rewards_fitted_ = true;
  if (!cfg_.normalize_rewards) return;
  const auto end = long_ring_.reward.begin() + static_cast<std::ptrdiff_t>(long_ring_.size);
  fit_standardisation(long_ring_.reward.begin(), end, stats_.long_reward_shift, stats_.long_reward_scale);
}

void Trainer::short_updates() {
  if (short_ring_.size < static_cast<std::size_t>(cfg_.td3.batch_size)) return;
  const auto t0 = Clock::now();
  const std::size_t bs = static_cast<std::size_t>(cfg_.td3.batch_size);
  const std::size_t od = short_ring_.obs_dim, ad = short_ring_.act_dim;
  ContinuousBatch b;
  b.size = bs;
  b.obs.resize(bs * od);
  b.action.resize(bs * ad);
  b.reward.resize(bs);
  b.next_obs.resize(bs * od);
  b.done.resize(bs);
  for (int u = 0; u < cfg_.updates_per_transition; ++u) {
    for (std::size_t r = 0; r < bs; ++r) {
      const std::size_t i = draw(short_ring_.size);
      std::copy_n(&short_ring_.obs[i * od], od, &b.obs[r * od]);
      std::copy_n(&short_ring_.act[i * ad], ad, &b.action[r * ad]);
      std::copy_n(&short_ring_.next_obs[i * od], od, &b.next_obs[r * od]);
      b.reward[r] = static_cast<float>((short_ring_.reward[i] - stats_.reward_shift) / stats_.reward_scale);
      b.done[r] = short_ring_.done[i];
    }
    const auto tu = Clock::now();
    short_metrics_ = td3_.update(b);
    stats_.short_update_ms.push_back(static_cast<float>(ms_since(tu)));
    ++stats_.short_updates;
    stats_.last_critic_loss = metric(short_metrics_, "critic_loss");
    stats_.last_q = metric(short_metrics_, "q_mean");
    for (const Metric& m : short_metrics_) {
      if (m.name == "actor_loss") stats_.last_actor_loss = m.value;
    }
  }
  stats_.update_ms_total += ms_since(t0);
}

void Trainer::complete_long(const LongStepIn& o, const std::vector<float>& obs, const std::vector<float>* next_obs) {
  ++stats_.long_transitions;
  if (!train_long_) return;
  const float a = static_cast<float>(o.action);
  long_ring_.push(obs.data(), &a, o.reward, next_obs != nullptr ? next_obs->data() : obs.data(), next_obs == nullptr);
  long_updates();
  const auto per_episode = static_cast<std::uint64_t>(sc_.config().long_per_episode);
  if (publishes_after(stats_.long_transitions, static_cast<std::uint64_t>(cfg_.publish_every), per_episode)) publish_long();
}

void Trainer::long_updates() {
  if (long_ring_.size < static_cast<std::size_t>(std::max(cfg_.long_warmup_transitions, 1))) return;
  if (!long_rewards_fitted_) fit_long_rewards();
  const auto t0 = Clock::now();
  const std::size_t bs = std::min(static_cast<std::size_t>(cfg_.dqn.batch_size), long_ring_.size);
  const std::size_t od = long_ring_.obs_dim;
  DiscreteBatch b;
  b.size = bs;
  b.obs.resize(bs * od);
  b.action.resize(bs);
  b.reward.resize(bs);
  b.next_obs.resize(bs * od);
  b.done.resize(bs);
  for (int u = 0; u < cfg_.long_updates_per_transition; ++u) {
    for (std::size_t r = 0; r < bs; ++r) {
      const std::size_t i = draw(long_ring_.size);
      std::copy_n(&long_ring_.obs[i * od], od, &b.obs[r * od]);
      std::copy_n(&long_ring_.next_obs[i * od], od, &b.next_obs[r * od]);
      b.action[r] = static_cast<std::int64_t>(long_ring_.act[i]);
      b.reward[r] = static_cast<float>((long_ring_.reward[i] - stats_.long_reward_shift) / stats_.long_reward_scale);
      b.done[r] = long_ring_.done[i];
    }
    const auto tu = Clock::now();
    stats_.last_dqn_loss = metric(dqn_.update(b), "loss");
    stats_.long_update_ms.push_back(static_cast<float>(ms_since(tu)));
    ++stats_.long_updates;
  }
  stats_.update_ms_total += ms_since(t0);
}

void Trainer::publish_short_actor() {
  const auto t0 = Clock::now();
  out_.push_back({kShortActorPolicy, stats_.short_transitions, td3_.export_actor()});
  remember(recent_actor_, out_.back());
  stats_.publish_ms_total += ms_since(t0);
}

void Trainer::publish_long() {
  const auto t0 = Clock::now();
  out_.push_back({kLongPolicy, stats_.long_transitions, dqn_.export_q()});
  remember(recent_long_, out_.back());
  stats_.publish_ms_total += ms_since(t0);
}

std::uint64_t Trainer::episodes_complete(std::uint32_t actor) const {
  const auto per_long = static_cast<std::uint64_t>(sc_.config().long_per_episode);
  const auto per_short = per_long * static_cast<std::uint64_t>(sc_.config().short_per_long);
  const auto s = short_.find(actor);
  const auto l = long_.find(actor);
  const std::uint64_t short_done = s == short_.end() ? 0 : s->second.next;
  const std::uint64_t long_done = l == long_.end() ? 0 : l->second.next;
  return std::min(short_done / per_short, long_done / per_long);
}

std::vector<Publication> Trainer::take_publications() {
  std::vector<Publication> v;
  v.swap(out_);
  return v;
}

std::vector<Publication> Trainer::current_publications() const {
  std::vector<Publication> v;
  // The versions before the newest that a lagging state may still ask for.
  const auto older = [&v](const std::deque<Publication>& recent) {
    for (std::size_t i = 0; i + 1 < recent.size(); ++i) v.push_back(recent[i]);
  };
  if (train_short_ && stats_.encoder_trained) {
    v.push_back({kShortEncoderPolicy, static_cast<std::uint64_t>(cfg_.exploration_states), vae_.export_encoder()});
    older(recent_actor_);
    v.push_back({kShortActorPolicy, stats_.short_transitions, td3_.export_actor()});
  }
  if (train_long_) {
    older(recent_long_);
    v.push_back({kLongPolicy, stats_.long_transitions, dqn_.export_q()});
  }
  return v;
}

}  // namespace airs::learn
