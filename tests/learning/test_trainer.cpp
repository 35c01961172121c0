// The learner's training core and the LibTorch-free inference the agents
// use: exported networks act as their LibTorch originals; corrupt weights are
// refused; the Trainer assembles the same transitions whatever the arrival
// order, follows the version schedule, and continues bit-identically from a
// checkpoint.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstring>
#include <iostream>
#include <limits>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <type_traits>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "airs/env/config.hpp"
#include "airs/env/random.hpp"
#include "airs/env/scenario.hpp"
#include "airs/learn/inference.hpp"
#include "airs/learn/learning.hpp"
#include "airs/learn/rl.hpp"
#include "airs/learn/trainer.hpp"

namespace {

namespace fs = std::filesystem;
using namespace airs::learn;

std::vector<float> random_vec(std::mt19937& g, std::size_t n, float scale = 1.0f) {
  std::normal_distribution<float> d(0.0f, scale);
  std::vector<float> v(n);
  for (float& x : v) x = d(g);
  return v;
}

TEST(Inference, ExportedActorActsAsTheLibTorchActor) {
  Td3Config c;
  c.obs_dim = 10;
  c.num_ratios = 3;
  c.num_phases = 16;
  c.actor_hidden = {32, 32};
  c.seed = 3;
  Td3 td3(c);
  const DenseNet actor = parse_dense_net(td3.export_actor());
  std::mt19937 g(1);
  for (int trial = 0; trial < 20; ++trial) {
    const auto obs = random_vec(g, 10);
    const ContinuousAction a = td3.act(obs);
    const ContinuousAction b = actor_act(actor, obs, 0.3, 0.3, nullptr);
    for (std::size_t k = 0; k < a.ratios.size(); ++k) EXPECT_NEAR(a.ratios[k], b.ratios[k], 1e-5);
    for (std::size_t n = 0; n < a.phases.size(); ++n) {
      const double d = std::abs(a.phases[n] - b.phases[n]);
      EXPECT_LT(std::min(d, 2 * M_PI - d), 1e-4) << "phase " << n;
    }
    // With noise: the same draws in the same order give the same action.
    std::mt19937 g1(trial), g2(trial);
    std::normal_distribution<double> n1, n2;
    const NormalSource s1 = [&] { return n1(g1); }, s2 = [&] { return n2(g2); };
    const ContinuousAction an = td3.act(obs, true, s1);
    const ContinuousAction bn = actor_act(actor, obs, c.explore_noise_ratio, c.explore_noise_phase, &s2);
    for (std::size_t k = 0; k < an.ratios.size(); ++k) EXPECT_NEAR(an.ratios[k], bn.ratios[k], 1e-5);
  }
}

TEST(Inference, ExportedEncoderAndQNetworkMatchLibTorch) {
  VaeConfig vc;
  vc.input_dim = 40;
  vc.seed = 5;
  Vae vae(vc);
  std::mt19937 g(2);
  const auto data = random_vec(g, 40 * 200, 3.0f);
  vae.pretrain(data, 200, 1);
  const DenseNet enc = parse_dense_net(vae.export_encoder());
  EXPECT_EQ(enc.in_mean.size(), 40);
  for (int trial = 0; trial < 10; ++trial) {
    const auto s = random_vec(g, 40, 3.0f);
    const auto a = vae.encode_mean(s), b = encoder_mean(enc, s);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-4);
  }
  DqnConfig dc;
  dc.obs_dim = 7;
  dc.num_actions = 30;
  dc.hidden = {16, 16};
  Dqn dqn(dc);
  const DenseNet q = parse_dense_net(dqn.export_q());
  int agree = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const auto obs = random_vec(g, 7);
    agree += dqn.greedy(obs) == q_act(q, obs, nullptr, 0, [] { return 0.0; }) ? 1 : 0;
  }
  EXPECT_GE(agree, 49);  // float rounding may flip a near tie
  // Epsilon-greedy as Dqn::act: same draws, same action.
  for (std::uint64_t step = 0; step < 40; ++step) {
    const auto obs = random_vec(g, 7);
    std::mt19937 g1(static_cast<unsigned>(step)), g2(static_cast<unsigned>(step));
    std::uniform_real_distribution<double> u1, u2;
    const int a = dqn.act(obs, step * 300, [&] { return u1(g1); });
    const int b = q_act(q, obs, &dc.epsilon, step * 300, [&] { return u2(g2); });
    EXPECT_EQ(a, b) << "step " << step;
  }
}

TEST(Inference, CorruptWeightsAreRejected) {
  Td3Config c;
  c.obs_dim = 4;
  c.num_ratios = 2;
  c.num_phases = 3;
  c.actor_hidden = {8};
  const std::string good = Td3(c).export_actor();
  EXPECT_NO_THROW(parse_dense_net(good));
  EXPECT_THROW(parse_dense_net(good.substr(0, good.size() - 1)), ModelFormatError);
  EXPECT_THROW(parse_dense_net(good + "x"), ModelFormatError);
  std::string bad_length = good;
  bad_length[0] ^= 1;  // the safetensors header's length
  EXPECT_THROW(parse_dense_net(bad_length), ModelFormatError);
  std::string nan = good;
  const float qnan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&nan[nan.size() - sizeof(float)], &qnan, sizeof(float));  // the last weight (layers.1.weight is laid out last)
  EXPECT_THROW(parse_dense_net(nan), ModelFormatError);
  EXPECT_THROW(parse_dense_net(""), ModelFormatError);
}

// A small scenario and its learning config, as the nodes read them.
struct Fixture {
  Fixture() : sc(make_config()) {
    YAML::Node l = YAML::Load(
        "{exploration_states: 30, long_warmup_transitions: 4, vae: {epochs: 2},"
        " td3: {actor_hidden: [16], critic_hidden: [16], batch_size: 8},"
        " dqn: {hidden: [16], batch_size: 8}}");
    cfg = parse_learning_config(l, sc);
  }
  static airs::env::ScenarioConfig make_config() {
    airs::env::ScenarioConfig c;
    c.num_ues = 2;
    c.ap_antennas = 4;
    c.airs_elements = 4;
    c.dirs_elements = 16;
    c.short_per_long = 3;
    c.long_per_episode = 2;
    return c;
  }
  airs::env::Scenario sc;
  LearningConfig cfg;
};

// Synthetic inputs of `episodes` episodes, in the env's publication order.
struct Inputs {
  std::vector<ShortStepIn> outcomes;
  std::vector<std::vector<float>> states;  // state of every step
  std::vector<LongStepIn> long_outcomes;
  std::vector<std::vector<float>> long_obs;
};

Inputs make_inputs(const Fixture& f, int episodes) {
  Inputs in;
  std::mt19937 g(7);
  const int per_long = f.sc.config().short_per_long, longs = f.sc.config().long_per_episode;
  const std::size_t sd = short_state_dim(f.sc);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::uint64_t t = 0, l = 0;
  for (int e = 0; e < episodes; ++e) {
    for (int i = 0; i < longs; ++i, ++l) {
      in.long_obs.push_back(random_vec(g, long_obs_dim(f.sc)));
      for (int j = 0; j < per_long; ++j, ++t) {
        ShortStepIn o;
        o.step = t;
        o.state = random_vec(g, sd);
        for (int k = 0; k < f.sc.num_ues(); ++k) o.state[static_cast<std::size_t>(k)] = 2e4f + 2e4f * u(g);
        in.states.push_back(o.state);
        for (int k = 0; k < f.sc.num_ues() + f.sc.airs_elements(); ++k) o.action.push_back(u(g));
        o.reward = u(g) - 0.5f;
        o.episode_end = (i == longs - 1) && (j == per_long - 1);
        in.outcomes.push_back(o);
      }
      LongStepIn lo;
      lo.step = l;
      lo.action = static_cast<int>(g() % static_cast<unsigned>(f.sc.config().grid.size()));
      lo.reward = u(g);
      lo.episode_end = i == longs - 1;
      in.long_outcomes.push_back(lo);
    }
  }
  return in;
}

struct Feed {
  std::vector<Publication> pubs;
  void all(Trainer& tr, const Inputs& in, std::size_t from_long, std::size_t to_long, bool states_first) {
    const std::size_t per_long = in.outcomes.size() / in.long_outcomes.size();
    for (std::size_t l = from_long; l < to_long; ++l) {
      tr.on_long_state(0, l, in.long_obs[l]);
      for (std::size_t j = 0; j < per_long; ++j) {
        const std::size_t t = l * per_long + j;
        if (states_first && t + 1 < in.states.size()) tr.on_short_state(0, t + 1, in.states[t + 1]);
        tr.on_step_outcome(in.outcomes[t]);
        if (!states_first && t + 1 < in.states.size()) tr.on_short_state(0, t + 1, in.states[t + 1]);
        for (auto& p : tr.take_publications()) pubs.push_back(std::move(p));
      }
      tr.on_long_outcome(in.long_outcomes[l]);
      for (auto& p : tr.take_publications()) pubs.push_back(std::move(p));
    }
  }
};

// Where two byte strings first differ (npos: equal), to keep failures short.
std::size_t first_difference(const std::string& a, const std::string& b) {
  if (a == b) return std::string::npos;
  const std::size_t n = std::min(a.size(), b.size());
  for (std::size_t i = 0; i < n; ++i)
    if (a[i] != b[i]) return i;
  return n;
}

// The same networks (their exported weights; LibTorch archives are not
// byte-reproducible, so save() strings are not compared) and counters.
void expect_same_state(const Trainer& a, const Trainer& b) {
  const auto pa = a.current_publications(), pb = b.current_publications();
  ASSERT_EQ(pa.size(), pb.size());
  for (std::size_t i = 0; i < pa.size(); ++i) {
    EXPECT_EQ(pa[i].policy, pb[i].policy);
    EXPECT_EQ(pa[i].version, pb[i].version);
    EXPECT_EQ(first_difference(pa[i].blob, pb[i].blob), std::string::npos) << pa[i].policy;
  }
  EXPECT_EQ(a.stats().short_updates, b.stats().short_updates);
  EXPECT_EQ(a.stats().long_updates, b.stats().long_updates);
  EXPECT_EQ(a.stats().last_critic_loss, b.stats().last_critic_loss);
  EXPECT_EQ(a.stats().last_dqn_loss, b.stats().last_dqn_loss);
}

fs::path tmp_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("airs_trainer_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

TEST(Trainer, FollowsTheVersionScheduleAndIsIndependentOfArrivalOrder) {
  Fixture f;
  const Inputs in = make_inputs(f, 8);  // 48 short, 16 long transitions
  Trainer a(f.cfg, f.sc, true, true, tmp_dir("a").string());
  Trainer b(f.cfg, f.sc, true, true, tmp_dir("b").string());
  Feed fa, fb;
  fa.all(a, in, 0, in.long_outcomes.size(), false);
  fb.all(b, in, 0, in.long_outcomes.size(), true);
  EXPECT_EQ(a.stats().short_transitions, 48u);
  EXPECT_EQ(a.stats().long_transitions, 16u);
  EXPECT_TRUE(a.stats().encoder_trained);
  // Short actor versions: 30 (end of exploration) .. 48, one per transition;
  // one encoder at 30; long versions 1 .. 16.
  std::vector<std::uint64_t> actor, enc, lng;
  for (const auto& p : fa.pubs) {
    (p.policy == kShortActorPolicy ? actor : p.policy == kShortEncoderPolicy ? enc : lng).push_back(p.version);
  }
  ASSERT_EQ(actor.size(), 19u);
  for (std::size_t i = 0; i < actor.size(); ++i) EXPECT_EQ(actor[i], 30 + i);
  EXPECT_EQ(enc, std::vector<std::uint64_t>{30});
  ASSERT_EQ(lng.size(), 16u);
  for (std::size_t i = 0; i < lng.size(); ++i) EXPECT_EQ(lng[i], i + 1);
  // The lockstep schedule the environment applies asks for exactly these.
  EXPECT_EQ(required_short_version(30, 29), 0u);
  EXPECT_EQ(required_short_version(30, 30), 30u);
  EXPECT_EQ(required_long_version(7), 7u);
  // The order of states and outcomes does not matter.
  expect_same_state(a, b);
  ASSERT_EQ(fa.pubs.size(), fb.pubs.size());
  for (std::size_t i = 0; i < fa.pubs.size(); ++i) {
    EXPECT_EQ(first_difference(fa.pubs[i].blob, fb.pubs[i].blob), std::string::npos) << "publication " << i;
  }
}

TEST(Trainer, ContinuesBitIdenticallyFromACheckpoint) {
  Fixture f;
  const Inputs in = make_inputs(f, 8);
  const fs::path whole_dir = tmp_dir("whole"), split_dir = tmp_dir("split");
  Trainer whole(f.cfg, f.sc, true, true, whole_dir.string());
  Feed fw;
  fw.all(whole, in, 0, in.long_outcomes.size(), false);
  // Stop after 3 episodes (6 long intervals, 18 of the 30 exploration
  // states) and resume in a new Trainer from the checkpoint.
  std::string ckpt;
  Feed fs1, fs2;
  {
    Trainer first(f.cfg, f.sc, true, true, split_dir.string());
    fs1.all(first, in, 0, 6, false);
    ckpt = first.save();
  }
  Trainer second(f.cfg, f.sc, true, true, split_dir.string(), /*resume=*/true);
  second.load(ckpt);
  fs2.all(second, in, 6, in.long_outcomes.size(), false);
  expect_same_state(whole, second);
  std::vector<Publication> split = fs1.pubs;
  split.insert(split.end(), fs2.pubs.begin(), fs2.pubs.end());
  ASSERT_EQ(split.size(), fw.pubs.size());
  for (std::size_t i = 0; i < split.size(); ++i) {
    EXPECT_EQ(first_difference(split[i].blob, fw.pubs[i].blob), std::string::npos) << "publication " << i;
  }
  // A checkpoint of another configuration is refused.
  Trainer short_only(f.cfg, f.sc, true, false, tmp_dir("other").string(), true);
  EXPECT_THROW(short_only.load(ckpt), ModelFormatError);
  EXPECT_THROW(second.load(ckpt.substr(0, ckpt.size() / 2)), ModelFormatError);
}

// save() reserves the checkpoint's bulk once its networks are written
// (save_bytes_bound()): grown by doubling,
// the string held its old and new buffers at once (the learner's peak RSS
// at a checkpoint) and ended with up to twice the room it needed.
TEST(Trainer, CheckpointStringIsAllocatedOnce) {
  Fixture f;
  const Inputs in = make_inputs(f, 8);
  Trainer t(f.cfg, f.sc, true, true, tmp_dir("once").string());
  Feed feed;
  std::size_t from = 0;
  for (const std::size_t until : {std::size_t{4}, in.long_outcomes.size()}) {  // exploring, then training
    feed.all(t, in, from, until, false);
    from = until;
    const std::string ckpt = t.save();
    ASSERT_GT(ckpt.size(), std::size_t{1} << 20);  // the replay rings (capacity 10000)
    EXPECT_LT(ckpt.capacity() - ckpt.size(), std::size_t{128} << 10) << ckpt.size() << " bytes in " << ckpt.capacity();
  }
}

// The TRN3 layout as it was hand-written before the archive (host layout,
// this machine's little-endian), kept as the reference: the trainer's save()
// must parse with it and come back from its writer byte for byte, and bytes
// it writes must load.
namespace trn3 {

class Out {
 public:
  template <typename T>
  void pod(const T& v) {
    s_.append(reinterpret_cast<const char*>(&v), sizeof(T));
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
    if (static_cast<std::uint64_t>(end_ - p_) < n) throw std::runtime_error("TRN3 reference: truncated");
  }
  const char* p_;
  const char* end_;
};

struct Ring {
  std::uint64_t head = 0, size = 0;
  std::vector<float> obs, act, reward, next_obs, done;
};
struct Explored {
  std::uint64_t s_row = 0, next_row = 0;
  std::vector<float> action;
  float reward = 0.0f;
  std::uint8_t done = 0;
};
struct ShortOutcome {
  std::uint64_t step = 0;
  std::vector<float> state, action;
  float reward = 0.0f;
  std::uint8_t end = 0;
};
struct LongOutcome {
  std::uint64_t step = 0;
  int action = 0;
  float reward = 0.0f;
  std::uint8_t end = 0;
};
template <class Outcome>
struct Pending {
  std::uint32_t actor = 0;
  std::uint64_t next = 0;
  std::uint8_t started = 0;
  std::vector<Outcome> outcomes;
  std::vector<std::pair<std::uint64_t, std::vector<float>>> states;
};
struct Image {
  std::uint32_t magic = 0;
  std::uint8_t train_short = 0, train_long = 0;
  std::string vae, td3, dqn;
  Ring rings[2];
  std::vector<Explored> explored;
  std::uint64_t store_rows = 0;
  std::vector<Pending<ShortOutcome>> short_pending;
  std::vector<Pending<LongOutcome>> long_pending;
  std::string gen;
  std::uint64_t counts[4] = {};
  std::uint8_t encoder_trained = 0;
  double losses[6] = {}, rewards[4] = {};
  std::uint8_t long_rewards_fitted = 0;
  std::vector<std::pair<std::uint64_t, std::string>> recent[2];
};

// Fields in order, each as the old code wrote it: strings and vectors with
// their u64 count, everything else as its bytes.
template <class T>
void put1(Out& w, const T& v) {
  if constexpr (std::is_same_v<T, std::string>) {
    w.str(v);
  } else if constexpr (std::is_same_v<T, std::vector<float>>) {
    w.vec(v);
  } else {
    w.pod(v);
  }
}
template <class T>
void get1(In& r, T& v) {
  if constexpr (std::is_same_v<T, std::string>) {
    v = r.str();
  } else if constexpr (std::is_same_v<T, std::vector<float>>) {
    v = r.vec<float>();
  } else {
    v = r.pod<T>();
  }
}
template <class... T>
void put(Out& w, const T&... v) {
  (put1(w, v), ...);
}
template <class... T>
void get(In& r, T&... v) {
  (get1(r, v), ...);
}

// The fields of each record, for both directions (F is put or get).
template <class S, class R, class F>
void fields(S& s, R& g, F&& f) {
  using T = std::remove_const_t<R>;
  if constexpr (std::is_same_v<T, Ring>) {
    f(s, g.head, g.size, g.obs, g.act, g.reward, g.next_obs, g.done);
  } else if constexpr (std::is_same_v<T, Explored>) {
    f(s, g.s_row, g.next_row, g.action, g.reward, g.done);
  } else if constexpr (std::is_same_v<T, ShortOutcome>) {
    f(s, g.step, g.state, g.action, g.reward, g.end);
  } else {
    f(s, g.step, g.action, g.reward, g.end);
  }
}

// A u64 count, then each element.
template <class T, class Each>
void read_list(In& r, std::vector<T>& v, Each&& each) {
  v.resize(r.pod<std::uint64_t>());
  for (T& x : v) each(x);
}
template <class T, class Each>
void write_list(Out& w, const std::vector<T>& v, Each&& each) {
  w.pod<std::uint64_t>(v.size());
  for (const T& x : v) each(x);
}

template <class Outcome>
void read_pending(In& r, Pending<Outcome>& p) {
  get(r, p.actor, p.next, p.started);
  read_list(r, p.outcomes, [&](Outcome& o) { fields(r, o, [](auto&... a) { get(a...); }); });
  read_list(r, p.states, [&](auto& st) { get(r, st.first, st.second); });
}
template <class Outcome>
void write_pending(Out& w, const Pending<Outcome>& p) {
  put(w, p.actor, p.next, p.started);
  write_list(w, p.outcomes, [&](const Outcome& o) { fields(w, o, [](auto&... a) { put(a...); }); });
  write_list(w, p.states, [&](const auto& st) { put(w, st.first, st.second); });
}

Image read(const std::string& bytes) {
  In r(bytes);
  Image x;
  get(r, x.magic, x.train_short, x.train_long, x.vae, x.td3, x.dqn);
  for (Ring& g : x.rings) fields(r, g, [](auto&... a) { get(a...); });
  read_list(r, x.explored, [&](Explored& e) { fields(r, e, [](auto&... a) { get(a...); }); });
  get(r, x.store_rows);
  read_list(r, x.short_pending, [&](auto& p) { read_pending(r, p); });
  read_list(r, x.long_pending, [&](auto& p) { read_pending(r, p); });
  get(r, x.gen);
  for (auto& v : x.counts) get(r, v);
  get(r, x.encoder_trained);
  for (auto& v : x.losses) get(r, v);
  for (auto& v : x.rewards) get(r, v);
  get(r, x.long_rewards_fitted);
  for (auto& recent : x.recent) read_list(r, recent, [&](auto& p) { get(r, p.first, p.second); });
  if (!r.done()) throw std::runtime_error("TRN3 reference: trailing bytes");
  return x;
}

std::string write(const Image& x) {
  Out w;
  put(w, x.magic, x.train_short, x.train_long, x.vae, x.td3, x.dqn);
  for (const Ring& g : x.rings) fields(w, g, [](auto&... a) { put(a...); });
  write_list(w, x.explored, [&](const Explored& e) { fields(w, e, [](auto&... a) { put(a...); }); });
  put(w, x.store_rows);
  write_list(w, x.short_pending, [&](const auto& p) { write_pending(w, p); });
  write_list(w, x.long_pending, [&](const auto& p) { write_pending(w, p); });
  put(w, x.gen);
  for (auto v : x.counts) put(w, v);
  put(w, x.encoder_trained);
  for (auto v : x.losses) put(w, v);
  for (auto v : x.rewards) put(w, v);
  put(w, x.long_rewards_fitted);
  for (const auto& recent : x.recent) write_list(w, recent, [&](const auto& p) { put(w, p.first, p.second); });
  return w.take();
}

}  // namespace trn3

// The trainer's checkpoint is TRN3 as before the archive, byte for byte:
// mid-exploration (transitions waiting for the encoder) and after it (full
// replays, updates, a weights history), each with steps still pending.
TEST(Trainer, CheckpointKeepsTheTrn3Layout) {
  Fixture f;
  LearningConfig cfg = f.cfg;
  cfg.policy_lag = 1;
  cfg.td3.replay_capacity = 5;  // small rings that wrap: head and size differ
  cfg.dqn.replay_capacity = 5;
  const Inputs in = make_inputs(f, 8);  // 48 short, 16 long transitions
  for (const std::size_t longs : {std::size_t{6}, std::size_t{12}}) {
    SCOPED_TRACE("after " + std::to_string(longs) + " long intervals");
    const fs::path dir = tmp_dir("trn3_" + std::to_string(longs));
    Trainer a(cfg, f.sc, true, true, dir.string());
    Feed fa;
    fa.all(a, in, 0, longs, false);
    // Steps still pending: an outcome without its successor, a state ahead,
    // a long state without its outcome.
    const std::size_t t = 3 * longs;
    a.on_step_outcome(in.outcomes[t]);
    a.on_short_state(0, t + 2, in.states[t + 2]);
    a.on_long_state(0, longs, in.long_obs[longs]);
    const std::string bytes = a.save();
    a.store()->sync();  // as the learner before a checkpoint: b reopens the store by its size
    const trn3::Image x = trn3::read(bytes);
    EXPECT_EQ(first_difference(trn3::write(x), bytes), std::string::npos);
    // The image holds what the trainer does.
    EXPECT_EQ(x.magic, 0x54524e33u);
    EXPECT_EQ(x.train_short, 1);
    EXPECT_EQ(x.train_long, 1);
    EXPECT_EQ(x.counts[0], a.stats().short_transitions);
    EXPECT_EQ(x.counts[1], a.stats().long_transitions);
    EXPECT_EQ(x.counts[2], a.stats().short_updates);
    EXPECT_EQ(x.encoder_trained, a.stats().encoder_trained ? 1 : 0);
    EXPECT_EQ(x.losses[2], a.stats().last_critic_loss);
    EXPECT_EQ(x.rewards[1], a.stats().reward_scale);
    EXPECT_EQ(x.store_rows, a.store()->rows());
    ASSERT_EQ(x.short_pending.size(), 1u);
    ASSERT_EQ(x.short_pending[0].outcomes.size(), 1u);
    EXPECT_EQ(x.short_pending[0].outcomes[0].step, t);
    EXPECT_EQ(x.short_pending[0].outcomes[0].state, in.outcomes[t].state);
    EXPECT_EQ(x.short_pending[0].next, t);
    ASSERT_EQ(x.short_pending[0].states.size(), 1u);
    EXPECT_EQ(x.short_pending[0].states[0].first, t + 2);
    ASSERT_EQ(x.long_pending.size(), 1u);
    ASSERT_EQ(x.long_pending[0].states.size(), 1u);
    EXPECT_EQ(x.long_pending[0].states[0].second, in.long_obs[longs]);
    // Fields in their places (a swap of two fields of one type in both
    // directions would still round-trip): the rings' position and fill, the
    // store rows of each exploration transition (its state, then the next;
    // the same row at an episode's end).
    const auto ring_at = [](const trn3::Ring& g, std::uint64_t pushed) {
      EXPECT_EQ(g.size, std::min<std::uint64_t>(pushed, 5));
      EXPECT_EQ(g.head, pushed % 5);
      EXPECT_EQ(g.obs.size() % 5, 0u);
    };
    if (longs == 6) {
      ASSERT_FALSE(x.explored.empty());
      for (const trn3::Explored& e : x.explored) EXPECT_EQ(e.next_row, e.done ? e.s_row : e.s_row + 1);
      ring_at(x.rings[0], 0);
    } else {
      EXPECT_TRUE(x.explored.empty());
      ring_at(x.rings[0], a.stats().short_transitions);
      EXPECT_EQ(x.recent[0].size(), 1u);  // the actor version before the newest
    }
    ring_at(x.rings[1], a.stats().long_transitions);
    EXPECT_EQ(x.recent[1].size(), 1u);
    // What the reference writes loads, and saves again as the same image
    // (but for the LibTorch archives inside, which hold tensor addresses).
    Trainer b(cfg, f.sc, true, true, dir.string(), /*resume=*/true);
    b.load(trn3::write(x));
    expect_same_state(a, b);
    trn3::Image y = trn3::read(b.save());
    y.vae = x.vae;
    y.td3 = x.td3;
    y.dqn = x.dqn;
    EXPECT_EQ(first_difference(trn3::write(y), bytes), std::string::npos);
    fs::remove_all(dir);
  }
}

// A checkpoint cut anywhere, with a bad magic or with bytes after its end is
// refused with an error naming what is wrong.
TEST(Trainer, RefusesTruncatedOrForeignCheckpoints) {
  Fixture f;
  const Inputs in = make_inputs(f, 2);
  const fs::path dir = tmp_dir("cut");
  Trainer a(f.cfg, f.sc, true, true, dir.string());
  Feed fa;
  fa.all(a, in, 0, in.long_outcomes.size(), false);
  const std::string good = a.save();
  a.store()->sync();
  const auto error_of = [&](const std::string& bytes) {
    Trainer b(f.cfg, f.sc, true, true, dir.string(), /*resume=*/true);
    try {
      b.load(bytes);
    } catch (const ModelFormatError& e) {
      return std::string(e.what());
    }
    return std::string("loaded");
  };
  ASSERT_EQ(error_of(good), "loaded");
  for (const std::size_t cut : {std::size_t{0}, std::size_t{3}, std::size_t{5}, std::size_t{40}, good.size() / 3,
                                good.size() - 200, good.size() - 1}) {
    const std::string e = error_of(good.substr(0, cut));
    EXPECT_EQ(e.rfind("trainer checkpoint: truncated at byte ", 0), 0u) << "cut at " << cut << ": " << e;
  }
  std::string magic = good;
  magic[0] ^= 1;
  EXPECT_EQ(error_of(magic), "trainer checkpoint: bad magic, not TRN3 (header)");
  EXPECT_NE(error_of(good + "x").find("1 trailing bytes"), std::string::npos) << error_of(good + "x");
  fs::remove_all(dir);
}

// learning.policy_lag 2: a (restarted) learner publishes the newest weights
// of each policy after the two versions before them, as they were published,
// and a checkpoint keeps them.
TEST(Trainer, KeepsTheVersionsALaggingStateMayAskFor) {
  Fixture f;
  LearningConfig cfg = f.cfg;
  cfg.policy_lag = 2;
  const Inputs in = make_inputs(f, 8);  // 48 short, 16 long transitions
  const fs::path dir = tmp_dir("lag");
  Trainer a(cfg, f.sc, true, true, dir.string());
  // At start: the DQN's initial weights only (version 0).
  auto start = a.current_publications();
  ASSERT_EQ(start.size(), 1u);
  EXPECT_EQ(start[0].policy, kLongPolicy);
  EXPECT_EQ(start[0].version, 0u);
  Feed fa;
  fa.all(a, in, 0, 12, false);  // 6 episodes: 36 short, 12 long transitions
  auto published = [&](const std::string& policy, std::uint64_t version) {
    for (const auto& p : fa.pubs) {
      if (p.policy == policy && p.version == version) return p.blob;
    }
    ADD_FAILURE() << policy << " " << version << " was not published";
    return std::string();
  };
  const auto expect_history = [&](const std::vector<Publication>& v) {
    const std::vector<std::pair<std::string, std::uint64_t>> want = {{kShortEncoderPolicy, 30}, {kShortActorPolicy, 34},
                                                                     {kShortActorPolicy, 35}, {kShortActorPolicy, 36},
                                                                     {kLongPolicy, 10}, {kLongPolicy, 11}, {kLongPolicy, 12}};
    ASSERT_EQ(v.size(), want.size());
    for (std::size_t i = 0; i < v.size(); ++i) {
      EXPECT_EQ(v[i].policy, want[i].first) << i;
      EXPECT_EQ(v[i].version, want[i].second) << i;
      EXPECT_EQ(first_difference(v[i].blob, published(v[i].policy, v[i].version)), std::string::npos) << i;
    }
  };
  expect_history(a.current_publications());
  const std::string ckpt = a.save();
  Trainer b(cfg, f.sc, true, true, dir.string(), /*resume=*/true);
  b.load(ckpt);
  expect_history(b.current_publications());
  EXPECT_EQ(a.episodes_complete(0), 6u);
  EXPECT_EQ(b.episodes_complete(0), 6u);
  // A history blob that is not an airs-policy/2 file (an older build's
  // airs-mlp/1 starts "AMLP") is refused, not published again.
  {
    std::string old = ckpt;
    const std::string blob = published(kShortActorPolicy, 34);
    const std::size_t at = old.find(blob);
    ASSERT_NE(at, std::string::npos);
    old.replace(at, 4, "AMLP");
    Trainer d(cfg, f.sc, true, true, dir.string(), /*resume=*/true);
    try {
      d.load(old);
      ADD_FAILURE() << "a weights history of another format was loaded";
    } catch (const ModelFormatError& e) {
      EXPECT_NE(std::string(e.what()).find("older build"), std::string::npos) << e.what();
    }
  }
  // A lag of 0 keeps no history: the checkpoint of lag 2 is refused.
  Trainer c(f.cfg, f.sc, true, true, dir.string(), /*resume=*/true);
  EXPECT_THROW(c.load(ckpt), ModelFormatError);
  fs::remove_all(dir);
}

// learning.publish_every: the same updates as N = 1, published only after
// every N-th transition and the last of each episode, and the versions the
// environment's states ask for are among them. Between two episodes the
// networks are the newest publication, so a checkpoint there resumes with the
// weights the states ask for.
TEST(Trainer, PublishEveryPublishesASubsetOfTheSameWeights) {
  Fixture f;  // exploration 30; episodes of 6 short and 2 long transitions
  LearningConfig cfg = f.cfg;
  cfg.publish_every = 4;
  const Inputs in = make_inputs(f, 8);  // 48 short, 16 long transitions
  const fs::path dir_all = tmp_dir("every1"), dir_some = tmp_dir("every4");
  Trainer all(f.cfg, f.sc, true, true, dir_all.string());
  Trainer some(cfg, f.sc, true, true, dir_some.string());
  Feed fa, fs4;
  fa.all(all, in, 0, in.long_outcomes.size(), false);
  fs4.all(some, in, 0, 12, false);  // 6 episodes
  const std::vector<Publication> at_boundary = some.current_publications();
  const std::string ckpt = some.save();
  fs4.all(some, in, 12, in.long_outcomes.size(), false);
  expect_same_state(all, some);
  std::vector<std::uint64_t> actor, lng;
  for (const auto& p : fs4.pubs) {
    if (p.policy == kShortActorPolicy) actor.push_back(p.version);
    if (p.policy == kLongPolicy) lng.push_back(p.version);
    bool found = false;  // the same bytes as the N = 1 trainer's publication of that version
    for (const auto& q : fa.pubs) {
      if (q.policy == p.policy && q.version == p.version) {
        found = true;
        EXPECT_EQ(first_difference(p.blob, q.blob), std::string::npos) << p.policy << " " << p.version;
      }
    }
    EXPECT_TRUE(found) << p.policy << " " << p.version;
  }
  EXPECT_EQ(actor, (std::vector<std::uint64_t>{30, 32, 36, 40, 42, 44, 48}));
  EXPECT_EQ(lng, (std::vector<std::uint64_t>{2, 4, 6, 8, 10, 12, 14, 16}));  // episodes of 2: every second
  const auto was_published = [&](const std::vector<std::uint64_t>& v, std::uint64_t x) {
    return std::find(v.begin(), v.end(), x) != v.end();
  };
  for (std::uint64_t t = 0; t < 48; ++t) {
    const std::uint64_t want = required_short_version(30, t, 0, 4, 6);
    EXPECT_TRUE(want == 0 || was_published(actor, want)) << "short state " << t << " asks for " << want;
  }
  for (std::uint64_t i = 0; i < 16; ++i) {
    const std::uint64_t want = required_long_version(i, 0, 4, 2);
    EXPECT_TRUE(want == 0 || was_published(lng, want)) << "long state " << i << " asks for " << want;
  }
  // After 6 episodes (36 short, 12 long transitions): the networks as
  // published at 36 and 12, also from the checkpoint.
  Trainer resumed(cfg, f.sc, true, true, dir_some.string(), /*resume=*/true);
  resumed.load(ckpt);
  for (const auto& v : {at_boundary, resumed.current_publications()}) {
    ASSERT_EQ(v.size(), 3u);
    for (const auto& p : v) {
      if (p.policy == kShortEncoderPolicy) continue;
      EXPECT_EQ(p.version, p.policy == kShortActorPolicy ? 36u : 12u);
      bool found = false;
      for (const auto& q : fs4.pubs) {
        if (q.policy == p.policy && q.version == p.version) {
          found = true;
          EXPECT_EQ(first_difference(p.blob, q.blob), std::string::npos) << p.policy;
        }
      }
      EXPECT_TRUE(found) << p.policy << " " << p.version;
    }
  }
  fs::remove_all(dir_all);
  fs::remove_all(dir_some);
}

// learning.update_impl: the reference optimisers publish the same weights, bit
// for bit, as the flat default (so the lockstep metrics do not depend on it).
TEST(Trainer, ReferenceAndFlatUpdatesPublishIdenticalWeights) {
  Fixture f;
  const LearningConfig ref_cfg = parse_learning_config(
      YAML::Load("{exploration_states: 30, long_warmup_transitions: 4, vae: {epochs: 2}, update_impl: reference,"
                 " td3: {actor_hidden: [16], critic_hidden: [16], batch_size: 8},"
                 " dqn: {hidden: [16], batch_size: 8}}"),
      f.sc);
  ASSERT_EQ(ref_cfg.td3.update_impl, UpdateImpl::kReference);
  ASSERT_EQ(ref_cfg.dqn.update_impl, UpdateImpl::kReference);
  ASSERT_EQ(ref_cfg.vae.update_impl, UpdateImpl::kReference);
  ASSERT_EQ(f.cfg.td3.update_impl, UpdateImpl::kFlat);
  const Inputs in = make_inputs(f, 14);  // 84 short transitions (TD3 updates from the 30th on), 28 long
  Trainer flat(f.cfg, f.sc, true, true, tmp_dir("flat").string());
  Trainer ref(ref_cfg, f.sc, true, true, tmp_dir("ref").string());
  Feed ff, fr;
  ff.all(flat, in, 0, in.long_outcomes.size(), false);
  fr.all(ref, in, 0, in.long_outcomes.size(), false);
  EXPECT_EQ(flat.stats().short_updates, 55u);
  expect_same_state(flat, ref);
  ASSERT_EQ(ff.pubs.size(), fr.pubs.size());
  for (std::size_t i = 0; i < ff.pubs.size(); ++i) {
    EXPECT_EQ(first_difference(ff.pubs[i].blob, fr.pubs[i].blob), std::string::npos) << "publication " << i;
  }
}

// The Fig. 10 failure in miniature: K = 15 UEs and a reward shaped like the
// environment's, sum_k (lambda1 U_k + lambda2 R_out,k). Each UE's utility
// term rewards a ratio inside a window (a deadline met; ratios near 0 or 1
// miss it) and its penalty term is about -0.7 whatever the action (R_out
// depends on the rate only), so the step reward carries an offset of -10.5.
// Unstandardised, the critic spends its updates fitting that offset, which
// tilts Q down along every ratio; the actor follows and drives every ratio
// to 0, missing every deadline. The trained policy must keep its ratios in
// the window and beat uniform random ratios.
//
// The critic learns at the actor's rate here (1e-4). At the paper's critic
// rate (2e-5, five times slower than its actor) the actor outruns the
// critic and sends each ratio to 0 or 1 even without an offset.
TEST(Trainer, LargeActionIndependentRewardOffsetDoesNotDriveRatiosToTheBounds) {
  airs::env::ScenarioConfig c;
  c.num_ues = 15;
  c.ap_antennas = 16;
  c.airs_elements = 4;
  c.dirs_elements = 16;
  c.short_per_long = 10;
  c.long_per_episode = 10;
  const airs::env::Scenario sc(c);
  const LearningConfig cfg = parse_learning_config(
      YAML::Load("{exploration_states: 500, vae: {epochs: 2},"
                 " td3: {actor_hidden: [64, 64], critic_hidden: [64, 64], critic_lr: 1.0e-4}}"),
      sc);
  const int k_ues = sc.num_ues(), na = sc.airs_elements();
  const std::size_t sd = short_state_dim(sc);
  // Utility term of one UE: 0 outside [0.3, 0.9], 1 at 0.6; 0.4 on average over uniform ratios.
  const auto window = [](double chi) { return std::max(0.0, 1.0 - (chi - 0.6) * (chi - 0.6) / 0.09); };
  const double offset = -0.7;  // per UE
  const fs::path dir = tmp_dir("offset");
  Trainer tr(cfg, sc, true, false, dir.string());
  DenseNet actor, encoder;
  bool have_actor = false, have_encoder = false;
  std::mt19937 g(5);
  std::normal_distribution<double> noise(0.0, 0.08);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  airs::env::Rng explore = airs::env::make_stream(3, airs::env::Stream::kAction, 0);
  const NormalSource normal = [&explore] { return explore.normal(); };
  auto draw_state = [&] {
    std::vector<float> s = random_vec(g, sd);
    for (int k = 0; k < k_ues; ++k) s[static_cast<std::size_t>(k)] = static_cast<float>(2e4 + 2e4 * u(g));
    return s;
  };
  std::vector<float> obs;
  auto act = [&](const std::vector<float>& s, bool noisy) {
    short_obs(cfg, sc, encoder_mean(encoder, s), s, obs);
    return actor_act(actor, obs, cfg.td3.explore_noise_ratio, cfg.td3.explore_noise_phase, noisy ? &normal : nullptr);
  };
  // Uniform random actions until the first weights, as the agent; then the
  // actor with its exploration noise (2000 TD3 updates in all, ~3 s).
  const std::uint64_t steps = 2500;
  std::vector<float> state = draw_state();
  for (std::uint64_t t = 0; t < steps; ++t) {
    ContinuousAction a;
    if (have_actor && have_encoder) {
      a = act(state, true);
    } else {
      for (int k = 0; k < k_ues; ++k) a.ratios.push_back(u(g));
      for (int n = 0; n < na; ++n) a.phases.push_back(6.283 * u(g));
    }
    ShortStepIn in;
    in.step = t;
    in.state = state;
    double r = 0.0;
    for (double chi : a.ratios) r += 0.1 * window(chi) + offset + noise(g);
    in.reward = static_cast<float>(r);
    in.action.assign(a.ratios.begin(), a.ratios.end());
    in.action.insert(in.action.end(), a.phases.begin(), a.phases.end());
    in.episode_end = (t + 1) % 100 == 0;
    tr.on_step_outcome(in);
    state = draw_state();
    tr.on_short_state(0, t + 1, state);
    for (const Publication& p : tr.take_publications()) {
      if (p.policy == kShortActorPolicy) {
        actor = parse_dense_net(p.blob);
        have_actor = true;
      } else if (p.policy == kShortEncoderPolicy) {
        encoder = parse_dense_net(p.blob);
        have_encoder = true;
      }
    }
  }
  ASSERT_TRUE(have_actor && have_encoder);
  // Fitted on the 500 exploration rewards: mean 15 (0.1 * 0.4 - 0.7) = -9.9.
  EXPECT_NEAR(tr.stats().reward_shift, k_ues * (0.1 * 0.4 + offset), 0.1);
  EXPECT_GT(tr.stats().reward_scale, 0.1);
  double ratio = 0.0, utility = 0.0, in_window = 0.0;
  const int evals = 200;
  for (int i = 0; i < evals; ++i) {
    for (double chi : act(draw_state(), false).ratios) {
      ratio += chi;
      utility += window(chi);
      in_window += window(chi) > 0.0 ? 1.0 : 0.0;
    }
  }
  const double n = static_cast<double>(evals * k_ues);
  std::cout << "greedy ratios: mean " << ratio / n << ", utility term " << utility / n
            << " (uniform random 0.4, optimum 1), in the window " << in_window / n << "\n";
  EXPECT_GT(utility / n, 0.6);
  EXPECT_GT(in_window / n, 0.9);
  fs::remove_all(dir);
}

TEST(Trainer, LearningConfigRejectsBadValuesWithTheirKey) {
  Fixture f;
  auto bad = [&](const char* yaml, const char* key) {
    try {
      parse_learning_config(YAML::Load(yaml), f.sc);
      ADD_FAILURE() << yaml << " was accepted";
    } catch (const airs::env::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  bad("{short_algorithm: sac}", "learning.short_algorithm");
  bad("{exploration_states: 10}", "learning.exploration_states");
  bad("{td3: {gamma: 1.5}}", "learning.td3.gamma");
  bad("{td3: {actor_hidden: [0]}}", "learning.td3.actor_hidden");
  bad("{dqn: {loss: l1}}", "learning.dqn.loss");
  bad("{dqn: {epsilon: {start: 2}}}", "learning.dqn.epsilon.start");
  bad("{vae: {latent: 3}}", "learning.vae.latent");
  bad("{typo: 1}", "learning.typo");
  bad("{update_impl: fused}", "learning.update_impl");
  const LearningConfig d = parse_learning_config(YAML::Load("{short_algorithm: ddpg, learn_phases: false}"), f.sc);
  EXPECT_FALSE(d.td3.twin_critics);
  EXPECT_EQ(d.td3.policy_delay, 1);
  EXPECT_EQ(d.td3.num_phases, 0);
  EXPECT_EQ(d.td3.num_ratios, 2);
  EXPECT_EQ(d.vae.input_dim, static_cast<int>(short_state_dim(f.sc)));
  EXPECT_EQ(d.dqn.num_actions, f.sc.config().grid.size());
  EXPECT_TRUE(d.normalize_rewards);
  EXPECT_FALSE(parse_learning_config(YAML::Load("{normalize_rewards: false}"), f.sc).normalize_rewards);
  bad("{normalize_rewards: 3}", "learning.normalize_rewards");
  bad("{phase_reference: zf}", "learning.phase_reference");
  bad("{learn_phases: false, phase_reference: coherent}", "learning.phase_reference");
  bad("{td3: {phase_start_bias: -1}}", "learning.td3.phase_start_bias");
  bad("{td3: {phase_offset_penalty: .nan}}", "learning.td3.phase_offset_penalty");
  EXPECT_EQ(parse_learning_config(YAML::Load("{}"), f.sc).phase_reference, LearningConfig::PhaseReference::kNone);
  bad("{update_impl: manual, td3: {phase_offset_penalty: 1}}", "learning.update_impl");
  const LearningConfig m = parse_learning_config(YAML::Load("{update_impl: manual}"), f.sc);
  EXPECT_EQ(m.td3.update_impl, UpdateImpl::kManual);
  EXPECT_EQ(m.dqn.update_impl, UpdateImpl::kManual);
  EXPECT_EQ(m.vae.update_impl, UpdateImpl::kManual);
}

// The reference against an independent computation with std::complex, and
// offsets that map back to the executed phases.
TEST(Learning, CoherentReferenceAlignsTheStrongestUesCascade) {
  Fixture f;
  const int k = f.sc.num_ues(), m = f.sc.ap_antennas(), na = f.sc.airs_elements();
  std::mt19937 g(11);
  std::normal_distribution<float> n01(0.0f, 1.0f);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<float> state;
    for (int i = 0; i < k; ++i) state.push_back(3e4f);
    std::vector<std::complex<double>> h_as(static_cast<std::size_t>(na * m)), h_ua(static_cast<std::size_t>(na * k));
    for (auto* h : {&h_as, &h_ua}) {
      for (auto& c : *h) {
        const float re = n01(g), im = n01(g);
        c = {re, im};
        state.push_back(re);
        state.push_back(im);
      }
    }
    // UE 1's channel made the strongest in half the trials.
    if (trial % 2 == 1) {
      for (int n = 0; n < na; ++n) {
        auto& c = h_ua[static_cast<std::size_t>(na + n)];
        c *= 4.0;
        state[static_cast<std::size_t>(k + 2 * na * m + 2 * (na + n))] = static_cast<float>(c.real());
        state[static_cast<std::size_t>(k + 2 * na * m + 2 * (na + n) + 1)] = static_cast<float>(c.imag());
      }
    }
    for (int i = 0; i < k + 3; ++i) state.push_back(1.0f);
    ASSERT_EQ(state.size(), short_state_dim(f.sc));
    int best = 0;
    double best_norm = -1.0;
    for (int u = 0; u < k; ++u) {
      double s = 0.0;
      for (int n = 0; n < na; ++n) s += std::norm(h_ua[static_cast<std::size_t>(u * na + n)]);
      if (s > best_norm) best_norm = s, best = u;
    }
    if (trial % 2 == 1) {
      EXPECT_EQ(best, 1);
    }
    std::vector<double> ref;
    coherent_reference_phases(f.sc, state, ref);
    ASSERT_EQ(ref.size(), static_cast<std::size_t>(na));
    // Aligned: arg H_AS(n, 0) - arg H_UA(n, best) - theta_n = 0 (mod 2 pi) for every element.
    for (int n = 0; n < na; ++n) {
      const std::complex<double> c = h_as[static_cast<std::size_t>(n)] * std::conj(h_ua[static_cast<std::size_t>(best * na + n)]) *
                                     std::polar(1.0, -ref[static_cast<std::size_t>(n)]);
      EXPECT_NEAR(std::arg(c), 0.0, 1e-9) << "trial " << trial << " element " << n;
      EXPECT_GE(ref[static_cast<std::size_t>(n)], 0.0);
      EXPECT_LT(ref[static_cast<std::size_t>(n)], 2.0 * M_PI);
    }
    LearningConfig coherent = f.cfg, none = f.cfg;
    coherent.phase_reference = LearningConfig::PhaseReference::kCoherent;
    std::vector<float> executed(static_cast<std::size_t>(na)), offsets;
    for (auto& x : executed) x = static_cast<float>(2.0 * M_PI * std::uniform_real_distribution<double>(0.0, 1.0)(g));
    offsets = executed;
    phases_to_actor(none, f.sc, state, offsets.data(), offsets.size());
    EXPECT_EQ(offsets, executed);
    phases_to_actor(coherent, f.sc, state, offsets.data(), offsets.size());
    std::vector<double> back(offsets.begin(), offsets.end());
    actor_to_phases(coherent, f.sc, state, back.data(), back.size());
    for (int n = 0; n < na; ++n) {
      const double d = std::remainder(back[static_cast<std::size_t>(n)] - executed[static_cast<std::size_t>(n)], 2.0 * M_PI);
      EXPECT_NEAR(d, 0.0, 1e-5);
      EXPECT_NEAR(std::remainder(offsets[static_cast<std::size_t>(n)] + ref[static_cast<std::size_t>(n)] -
                                     executed[static_cast<std::size_t>(n)], 2.0 * M_PI), 0.0, 1e-5);
    }
  }
}

// phase_start_bias starts the actor's phases near 0 rad; without it they spread.
TEST(Learning, PhaseStartBiasStartsThePhasesNearZero) {
  Fixture f;
  auto spread = [&](double bias) {
    Td3Config c = f.cfg.td3;
    c.phase_start_bias = bias;
    Td3 td3(c);
    std::mt19937 g(3);
    double worst = 0.0;
    for (int i = 0; i < 20; ++i) {
      const ContinuousAction a = td3.act(random_vec(g, static_cast<std::size_t>(c.obs_dim)));
      for (double p : a.phases) worst = std::max(worst, std::abs(std::remainder(p, 2.0 * M_PI)));
    }
    return worst;
  };
  EXPECT_LT(spread(20.0), 0.1);
  EXPECT_GT(spread(0.0), 0.5);
}

// phase_offset_penalty pulls the actor's phases towards 0 rad where the
// critic has nothing to say (zero rewards): the mean 1 - cos(phase) falls.
TEST(Learning, PhaseOffsetPenaltyPullsThePhasesTowardsZero) {
  Fixture f;
  auto mean_one_minus_cos = [&](double penalty) {
    Td3Config c = f.cfg.td3;
    c.phase_offset_penalty = penalty;
    c.actor_lr = 1e-2;
    Td3 td3(c);
    std::mt19937 g(5);
    const std::size_t B = 16, D = static_cast<std::size_t>(c.obs_dim), A = static_cast<std::size_t>(c.num_ratios + c.num_phases);
    ContinuousBatch b;
    b.size = B;
    b.obs = random_vec(g, B * D);
    b.next_obs = random_vec(g, B * D);
    b.action = random_vec(g, B * A);
    b.reward.assign(B, 0.0f);
    b.done.assign(B, 1.0f);
    for (int i = 0; i < 200; ++i) td3.update(b);
    double s = 0.0;
    std::size_t n = 0;
    for (std::size_t r = 0; r < B; ++r) {
      const std::vector<float> o(b.obs.begin() + static_cast<std::ptrdiff_t>(r * D), b.obs.begin() + static_cast<std::ptrdiff_t>((r + 1) * D));
      for (double p : td3.act(o).phases) s += 1.0 - std::cos(p), ++n;
    }
    return s / static_cast<double>(n);
  };
  const double off = mean_one_minus_cos(0.0), on = mean_one_minus_cos(10.0);
  EXPECT_LT(on, 0.05) << "without the penalty: " << off;
  EXPECT_GT(off, 4.0 * on);
}

}  // namespace
