// The one LibTorch translation unit of airs::rl: MLP, TD3/DDPG, DQN, VAE,
// TD3-VAE and their serialisation. See rl.hpp for the contract.
//
// Only the LibTorch headers this file needs are included (not
// <torch/torch.h>), which halves its compile time.
#include "airs/learn/rl.hpp"

#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Parallel.h>
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>
#include <torch/utils.h>
#include <dlfcn.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <sstream>
#include <utility>

#include "airs/learn/inference.hpp"
#include "airs/learn/mlp.hpp"
#include "param_set.hpp"
#include "td3_manual.hpp"

namespace airs::learn {

namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;
using torch::Tensor;
using torch::serialize::InputArchive;
using torch::serialize::OutputArchive;

// ------------------------------------------------------------ config checks

std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

void require(bool ok, const std::string& key, const std::string& expected, double got) {
  if (!ok) throw RlConfigError(key + ": expected " + expected + ", got " + num(got));
}

void check_widths(const std::vector<int>& w, const std::string& key) {
  for (std::size_t i = 0; i < w.size(); ++i)
    require(w[i] >= 1, key + "[" + std::to_string(i) + "]", ">= 1", w[i]);
}

bool finite_pos(double v) { return std::isfinite(v) && v > 0.0; }
bool finite_nonneg(double v) { return std::isfinite(v) && v >= 0.0; }

// ------------------------------------------------------------- input checks

void check_rows(const std::vector<float>& v, std::size_t rows, std::size_t cols, const char* what) {
  if (v.size() != rows * cols)
    throw std::invalid_argument(std::string(what) + ": expected " + std::to_string(rows * cols) +
                                " values, got " + std::to_string(v.size()));
  for (float x : v)
    if (!std::isfinite(x)) throw std::invalid_argument(std::string(what) + ": non-finite value");
}

// A rows x cols float tensor owning a copy of v.
Tensor rows_tensor(const std::vector<float>& v, std::size_t rows, std::size_t cols) {
  return torch::from_blob(const_cast<float*>(v.data()),
                          {static_cast<std::int64_t>(rows), static_cast<std::int64_t>(cols)}, torch::kFloat32)
      .clone();
}

std::vector<float> to_vector(const Tensor& t) {
  const Tensor c = t.contiguous();
  const float* p = c.data_ptr<float>();
  return std::vector<float>(p, p + c.numel());
}

double next_draw(const std::function<double()>& f, const char* what) {
  if (!f) throw std::invalid_argument(std::string(what) + ": no random source");
  const double v = f();
  if (!std::isfinite(v)) throw std::invalid_argument(std::string(what) + ": non-finite noise draw");
  return v;
}

// Angle in [0, 2 pi): the wrap is the construction of a phase, not a clip.
double wrap_phase(double a) {
  double w = std::fmod(a, kTwoPi);
  if (w < 0.0) w += kTwoPi;
  if (w >= kTwoPi) w = 0.0;  // w + 2 pi rounded up to 2 pi: the angle is ~0
  return w;
}

double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

// ------------------------------------------------------------ seeded set-up

// Runs network construction with LibTorch's global generator seeded from the
// config (layer initialisers draw from it), then restores its state, so the
// initial weights depend on the config alone.
class SeededInit {
 public:
  explicit SeededInit(std::uint64_t seed) : gen_(at::detail::getDefaultCPUGenerator()) {
    std::lock_guard<std::mutex> lock(gen_.mutex());
    saved_ = gen_.get_state();
    gen_.set_current_seed(seed);
  }
  ~SeededInit() {
    std::lock_guard<std::mutex> lock(gen_.mutex());
    gen_.set_state(saved_);
  }
  SeededInit(const SeededInit&) = delete;
  SeededInit& operator=(const SeededInit&) = delete;

 private:
  at::Generator gen_;
  Tensor saved_;
};

// A private stream, decorrelated from the initial-weights seed.
at::Generator private_generator(std::uint64_t seed) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL;  // one splitmix64 round
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return at::detail::createCPUGenerator(z ^ (z >> 31));
}

Mlp make_mlp(int in, int out, const std::vector<int>& hidden, Activation act, double slope,
             bool activate_output = false) {
  MlpConfig c;
  c.in = in;
  c.out = out;
  c.hidden = hidden;
  c.activation = act;
  c.leaky_slope = slope;
  c.activate_output = activate_output;
  return Mlp(c);
}

// The network as an airs-mlp/1 DenseNet (inference.hpp).
DenseNet to_dense(const Mlp& m, NetKind kind, std::uint32_t k, std::uint32_t n) {
  torch::NoGradGuard ng;
  DenseNet d;
  d.kind = kind;
  d.activation = m->config().activation;
  d.leaky_slope = m->config().leaky_slope;
  d.activate_output = m->config().activate_output;
  d.k = k;
  d.n = n;
  for (const auto& l : m->layers()) {
    const Tensor w = l->weight.detach().contiguous();
    const Tensor bias = l->bias.detach().contiguous();
    DenseLayer dl;
    dl.w = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        w.data_ptr<float>(), w.size(0), w.size(1));
    dl.b = Eigen::Map<const Eigen::VectorXf>(bias.data_ptr<float>(), bias.size(0));
    d.layers.push_back(std::move(dl));
  }
  return d;
}

// Every parameter of `nets`, in order, as one vector.
std::vector<float> flatten(const std::vector<const Mlp*>& nets) {
  torch::NoGradGuard ng;
  std::vector<float> out;
  for (const Mlp* m : nets) {
    if (!*m) continue;
    for (const auto& p : (*m)->parameters()) {
      const std::vector<float> v = to_vector(p.detach());
      out.insert(out.end(), v.begin(), v.end());
    }
  }
  return out;
}

// A copy of `src` with its weights and no gradients (target networks).
Mlp frozen_copy(const Mlp& src) {
  Mlp dst(src->config());
  torch::NoGradGuard ng;
  auto s = src->parameters();
  auto d = dst->parameters();
  for (std::size_t i = 0; i < s.size(); ++i) {
    d[i].copy_(s[i]);
    d[i].set_requires_grad(false);
  }
  return dst;
}

// Copies the weights of `src` into `dst` (a network of the same sizes).
void copy_weights(const Mlp& src, Mlp& dst) {
  torch::NoGradGuard ng;
  auto s = src->parameters();
  auto d = dst->parameters();
  for (std::size_t i = 0; i < s.size(); ++i) d[i].copy_(s[i]);
}

void set_requires_grad(const Mlp& m, bool on) {
  for (auto& p : m->parameters()) p.set_requires_grad(on);
}

std::vector<Tensor> concat(std::vector<Tensor> a, const std::vector<Tensor>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// ------------------------------------------------------------ serialisation
//
// A blob is: magic "AIRSRL01", u32 kind length, kind, u64 payload length,
// u32 CRC-32 of the payload, payload. The payload is a LibTorch archive (or,
// for TD3-VAE, two nested blobs). The checksum catches corruption before
// LibTorch's parser sees the bytes; sizes are checked against the config so
// a blob of other networks is rejected rather than silently reshaping them.

constexpr char kBlobMagic[8] = {'A', 'I', 'R', 'S', 'R', 'L', '0', '1'};

template <typename T>
void put(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.append(b, sizeof(T));
}

template <typename T>
T get(const std::string& in, std::size_t& pos, const std::string& kind) {
  if (in.size() - pos < sizeof(T)) throw ModelFormatError(kind + " blob: truncated header");
  T v;
  std::memcpy(&v, in.data() + pos, sizeof(T));
  pos += sizeof(T);
  return v;
}

std::uint32_t crc32_of(const std::string& s) {
  uLong c = crc32(0L, Z_NULL, 0);
  const auto* p = reinterpret_cast<const Bytef*>(s.data());
  std::size_t left = s.size();
  while (left > 0) {  // zlib takes uInt lengths
    const auto n = static_cast<uInt>(std::min<std::size_t>(left, 1u << 30));
    c = crc32(c, p, n);
    p += n;
    left -= n;
  }
  return static_cast<std::uint32_t>(c);
}

std::string seal(const std::string& kind, const std::string& payload) {
  std::string out(kBlobMagic, sizeof(kBlobMagic));
  put<std::uint32_t>(out, static_cast<std::uint32_t>(kind.size()));
  out += kind;
  put<std::uint64_t>(out, payload.size());
  put<std::uint32_t>(out, crc32_of(payload));
  out += payload;
  return out;
}

std::string unseal(const std::string& blob, const std::string& kind) {
  if (blob.size() < sizeof(kBlobMagic) || std::memcmp(blob.data(), kBlobMagic, sizeof(kBlobMagic)) != 0)
    throw ModelFormatError(kind + " blob: bad magic (not an airs::rl blob)");
  std::size_t pos = sizeof(kBlobMagic);
  const auto klen = get<std::uint32_t>(blob, pos, kind);
  if (klen > 64 || blob.size() - pos < klen) throw ModelFormatError(kind + " blob: bad kind field");
  const std::string got(blob.data() + pos, klen);
  pos += klen;
  if (got != kind) throw ModelFormatError(kind + " blob: holds a '" + got + "'");
  const auto len = get<std::uint64_t>(blob, pos, kind);
  const auto crc = get<std::uint32_t>(blob, pos, kind);
  if (blob.size() - pos != len)
    throw ModelFormatError(kind + " blob: payload is " + std::to_string(blob.size() - pos) + " bytes, header says " +
                           std::to_string(len));
  std::string payload = blob.substr(pos);
  if (crc32_of(payload) != crc) throw ModelFormatError(kind + " blob: checksum mismatch (corrupt)");
  return payload;
}

std::string archive_bytes(OutputArchive& a) {
  std::ostringstream os(std::ios::binary);
  a.save_to(os);
  return os.str();
}

// Parses `payload` as an archive and runs `body` on it, turning every parse or
// read failure into a ModelFormatError.
template <typename F>
void with_archive(const std::string& payload, const std::string& kind, F&& body) {
  try {
    InputArchive a;
    std::istringstream is(payload, std::ios::binary);
    a.load_from(is);
    body(a);
  } catch (const ModelFormatError&) {
    throw;
  } catch (const c10::Error& e) {
    throw ModelFormatError(kind + " blob: " + e.what_without_backtrace());
  } catch (const std::exception& e) {
    throw ModelFormatError(kind + " blob: " + e.what());
  }
}

std::string slash_key(const std::string& prefix, std::string name) {
  std::replace(name.begin(), name.end(), '.', '/');
  return prefix + "/" + name;
}

// Each tensor as its own copy: a view of a flat buffer (UpdateImpl::kFlat)
// would otherwise be written with the whole buffer.
void write_net(OutputArchive& a, const std::string& prefix, const torch::nn::Module& m) {
  for (const auto& p : m.named_parameters(true)) a.write(slash_key(prefix, p.key()), p.value().detach().clone());
}

// Copies every parameter in place (the optimisers' references stay valid),
// after checking shape and type.
void read_net(InputArchive& a, const std::string& prefix, torch::nn::Module& m, const std::string& kind) {
  torch::NoGradGuard ng;
  for (auto& p : m.named_parameters(true)) {
    const std::string key = slash_key(prefix, p.key());
    Tensor t;
    a.read(key, t);
    if (t.scalar_type() != p.value().scalar_type() || t.sizes() != p.value().sizes())
      throw ModelFormatError(kind + " blob: " + key + " has another shape or type");
    p.value().copy_(t);
  }
}

void write_int(OutputArchive& a, const std::string& key, std::int64_t v) { a.write(key, c10::IValue(v)); }

std::int64_t read_int(InputArchive& a, const std::string& key) {
  c10::IValue v;
  a.read(key, v);
  return v.toInt();
}

void write_shape(OutputArchive& a, const std::vector<std::int64_t>& shape) {
  a.write("shape", torch::tensor(shape, torch::kInt64));
}

void check_shape(InputArchive& a, const std::vector<std::int64_t>& shape, const std::string& kind) {
  Tensor t;
  a.read("shape", t);
  const Tensor want = torch::tensor(shape, torch::kInt64);
  if (t.scalar_type() != torch::kInt64 || t.sizes() != want.sizes() || !torch::equal(t, want))
    throw ModelFormatError(kind + " blob: saved for other network sizes");
}

void write_gen(OutputArchive& a, const std::string& key, at::Generator g) {  // shares the state
  std::lock_guard<std::mutex> lock(g.mutex());
  a.write(key, g.get_state());
}

void read_gen(InputArchive& a, const std::string& key, at::Generator& g) {
  Tensor t;
  a.read(key, t);
  std::lock_guard<std::mutex> lock(g.mutex());
  g.set_state(t);
}

std::vector<std::int64_t> widths_shape(std::vector<std::int64_t> s, const std::vector<int>& w) {
  s.push_back(static_cast<std::int64_t>(w.size()));
  for (int x : w) s.push_back(x);
  return s;
}

}  // namespace

// ------------------------------------------------------------------- misc

double metric(const Metrics& m, const std::string& name) {
  for (const auto& x : m)
    if (x.name == name) return x.value;
  throw std::out_of_range("metric '" + name + "' not reported");
}

void set_torch_threads(int intra_op, int inter_op) {
  if (intra_op >= 1) at::set_num_threads(intra_op);
  static std::once_flag once;
  std::call_once(once, [inter_op] {
    try {
      if (inter_op >= 1) at::set_num_interop_threads(inter_op);
    } catch (const std::exception&) {
      // Already started: LibTorch allows one setting per process.
    }
  });
}

// The pthread OpenBLAS that LibTorch calls for matrix products keeps its own
// pool, which at::set_num_threads does not reach. Looked up at run time, so
// another BLAS is left alone.
bool set_blas_threads(int n) {
  if (n < 1) return false;
  using SetThreads = void (*)(int);
  auto f = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  if (f == nullptr) return false;
  f(n);
  return true;
}

void torch_manual_seed(std::uint64_t seed) { torch::manual_seed(seed); }

// -------------------------------------------------------------------- MLP

MlpImpl::MlpImpl(const MlpConfig& cfg) : cfg_(cfg) {
  int in = cfg.in;
  std::vector<int> outs = cfg.hidden;
  outs.push_back(cfg.out);
  for (std::size_t i = 0; i < outs.size(); ++i) {
    layers_.push_back(register_module("l" + std::to_string(i), torch::nn::Linear(in, outs[i])));
    in = outs[i];
  }
}

Tensor MlpImpl::forward(Tensor x) {
  const auto act = [this](const Tensor& t) {
    return cfg_.activation == Activation::kReLU ? torch::relu(t) : torch::leaky_relu(t, cfg_.leaky_slope);
  };
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    x = layers_[i]->forward(x);
    if (i + 1 < layers_.size() || cfg_.activate_output) x = act(x);
  }
  return x;
}

// -------------------------------------------------------------- TD3 / DDPG


namespace {

void validate(const Td3Config& c) {
  require(c.obs_dim >= 1, "td3.obs_dim", ">= 1", c.obs_dim);
  require(c.num_ratios >= 0, "td3.num_ratios", ">= 0", c.num_ratios);
  require(c.num_phases >= 0, "td3.num_phases", ">= 0", c.num_phases);
  require(c.num_ratios + c.num_phases >= 1, "td3.num_ratios + td3.num_phases", ">= 1",
          c.num_ratios + c.num_phases);
  check_widths(c.actor_hidden, "td3.actor_hidden");
  check_widths(c.critic_hidden, "td3.critic_hidden");
  require(finite_nonneg(c.leaky_slope), "td3.leaky_slope", ">= 0", c.leaky_slope);
  require(finite_pos(c.actor_lr), "td3.actor_lr", "> 0", c.actor_lr);
  require(finite_pos(c.critic_lr), "td3.critic_lr", "> 0", c.critic_lr);
  require(c.batch_size >= 1, "td3.batch_size", ">= 1", c.batch_size);
  require(c.replay_capacity >= 1, "td3.replay_capacity", ">= 1", c.replay_capacity);
  require(std::isfinite(c.gamma) && c.gamma >= 0.0 && c.gamma <= 1.0, "td3.gamma", "[0, 1]", c.gamma);
  require(std::isfinite(c.tau) && c.tau > 0.0 && c.tau <= 1.0, "td3.tau", "(0, 1]", c.tau);
  require(c.policy_delay >= 1, "td3.policy_delay", ">= 1", c.policy_delay);
  require(finite_nonneg(c.target_noise), "td3.target_noise", ">= 0", c.target_noise);
  require(finite_nonneg(c.target_noise_clip), "td3.target_noise_clip", ">= 0", c.target_noise_clip);
  require(finite_nonneg(c.explore_noise_ratio), "td3.explore_noise_ratio", ">= 0", c.explore_noise_ratio);
  require(finite_nonneg(c.explore_noise_phase), "td3.explore_noise_phase", ">= 0", c.explore_noise_phase);
  require(finite_nonneg(c.phase_norm_penalty), "td3.phase_norm_penalty", ">= 0", c.phase_norm_penalty);
  require(finite_nonneg(c.phase_start_bias), "td3.phase_start_bias", ">= 0", c.phase_start_bias);
  require(finite_nonneg(c.phase_offset_penalty), "td3.phase_offset_penalty", ">= 0", c.phase_offset_penalty);
  require(c.update_impl != UpdateImpl::kManual || c.phase_offset_penalty == 0.0, "td3.phase_offset_penalty",
          "0 with update_impl manual (not written by hand)", c.phase_offset_penalty);
  require(finite_nonneg(c.max_grad_norm), "td3.max_grad_norm", ">= 0", c.max_grad_norm);
}

std::vector<std::int64_t> td3_shape(const Td3Config& c) {
  auto s = widths_shape({c.obs_dim, c.num_ratios, c.num_phases, c.twin_critics ? 2 : 1, static_cast<int>(c.activation)},
                        c.actor_hidden);
  return widths_shape(s, c.critic_hidden);
}

}  // namespace

struct Td3::Impl {
  Td3Config cfg;
  std::int64_t K, N;
  Mlp actor{nullptr}, actor_target{nullptr};
  Mlp critic1{nullptr}, critic2{nullptr}, critic1_target{nullptr}, critic2_target{nullptr};
  ParamSet online, targets;  // [actor | critic1 | critic2] and their targets, in one layout
  std::unique_ptr<AdamStep> actor_opt, critic_opt;
  std::unique_ptr<manual::Td3Passes> passes;  // kManual
  Tensor noise;                               // kManual: smoothing draws
  at::Generator gen;
  std::uint64_t updates = 0, actor_updates = 0;

  explicit Impl(const Td3Config& c) : cfg(c), K(c.num_ratios), N(c.num_phases), gen(private_generator(c.seed)) {
    validate(c);
    const int act_out = static_cast<int>(K + 2 * N);  // [logits | sin | cos]
    const int critic_in = static_cast<int>(c.obs_dim + K + 2 * N);
    {
      SeededInit init(c.seed);
      actor = make_mlp(c.obs_dim, act_out, c.actor_hidden, c.activation, c.leaky_slope);
      if (c.phase_start_bias != 0.0 && N > 0) {
        torch::NoGradGuard ng;
        actor->layers().back()->bias.narrow(0, K + N, N).fill_(c.phase_start_bias);
      }
      critic1 = make_mlp(critic_in, 1, c.critic_hidden, c.activation, c.leaky_slope);
      if (c.twin_critics) critic2 = make_mlp(critic_in, 1, c.critic_hidden, c.activation, c.leaky_slope);
      actor_target = frozen_copy(actor);
      critic1_target = frozen_copy(critic1);
      if (c.twin_critics) critic2_target = frozen_copy(critic2);
    }
    std::vector<Tensor> target_params = concat(actor_target->parameters(), critic1_target->parameters());
    if (c.twin_critics) target_params = concat(target_params, critic2_target->parameters());
    online = ParamSet(concat(actor->parameters(), critic_params()), c.update_impl, true);
    targets = ParamSet(target_params, c.update_impl, false);
    const std::size_t n_actor = actor->parameters().size();
    actor_opt = std::make_unique<AdamStep>(online, 0, n_actor, c.actor_lr);
    critic_opt = std::make_unique<AdamStep>(online, n_actor, online.size(), c.critic_lr);
    if (c.update_impl == UpdateImpl::kManual) passes = std::make_unique<manual::Td3Passes>(manual_shape());
  }

  std::vector<Tensor> critic_params() const {
    return cfg.twin_critics ? concat(critic1->parameters(), critic2->parameters()) : critic1->parameters();
  }

  // Critic features [2 ratios - 1, cos, sin] from pre-squash logits and
  // angles: every action feature is centred on 0 over uniform actions, so
  // fitting a state value does not tilt Q along the ratios.
  static Tensor centred(const Tensor& ratio) { return 2.0 * ratio - 1.0; }
  static Tensor features(const Tensor& logits, const Tensor& angle) {
    return torch::cat({centred(torch::sigmoid(logits)), torch::cos(angle), torch::sin(angle)}, 1);
  }

  ContinuousAction act(const std::vector<float>& obs, const NormalSource* normal) {
    check_rows(obs, 1, static_cast<std::size_t>(cfg.obs_dim), "td3.act obs");
    torch::NoGradGuard ng;
    const Tensor out = actor->forward(rows_tensor(obs, 1, static_cast<std::size_t>(cfg.obs_dim))).contiguous();
    const float* o = out.data_ptr<float>();
    for (std::int64_t i = 0; i < out.numel(); ++i)
      if (!std::isfinite(o[i])) throw std::runtime_error("td3.act: actor output is not finite");
    ContinuousAction a;
    a.ratios.resize(static_cast<std::size_t>(K));
    a.phases.resize(static_cast<std::size_t>(N));
    for (std::int64_t k = 0; k < K; ++k) {
      double logit = o[k];
      if (normal) logit += cfg.explore_noise_ratio * next_draw(*normal, "td3.act");
      a.ratios[static_cast<std::size_t>(k)] = sigmoid(logit);
    }
    for (std::int64_t n = 0; n < N; ++n) {
      double angle = std::atan2(static_cast<double>(o[K + n]), static_cast<double>(o[K + N + n]));
      if (normal) angle += cfg.explore_noise_phase * next_draw(*normal, "td3.act");
      a.phases[static_cast<std::size_t>(n)] = wrap_phase(angle);
    }
    return a;
  }

  void check(const ContinuousBatch& b) const {
    const std::size_t B = b.size, D = static_cast<std::size_t>(cfg.obs_dim), A = static_cast<std::size_t>(K + N);
    if (B == 0) throw std::invalid_argument("td3.update: empty batch");
    check_rows(b.obs, B, D, "td3.update obs");
    check_rows(b.action, B, A, "td3.update action");
    check_rows(b.reward, B, 1, "td3.update reward");
    check_rows(b.next_obs, B, D, "td3.update next_obs");
    check_rows(b.done, B, 1, "td3.update done");
  }

  struct Inputs {
    Tensor s, a, r, s2, done;
  };
  Inputs inputs(const ContinuousBatch& b) const {
    const std::size_t B = b.size, D = static_cast<std::size_t>(cfg.obs_dim), A = static_cast<std::size_t>(K + N);
    return {rows_tensor(b.obs, B, D), rows_tensor(b.action, B, A), rows_tensor(b.reward, B, 1),
            rows_tensor(b.next_obs, B, D), rows_tensor(b.done, B, 1)};
  }

  // Autograd: the critic loss and its gradients (eq. 31).
  struct CriticTerms {
    Tensor loss, q1, y;
  };
  CriticTerms critic_backward(const Inputs& in) {
    const auto B = in.s.size(0);
    // Clipped double-Q target with target-policy smoothing (eq. 31).
    Tensor y;
    {
      torch::NoGradGuard ng;
      const Tensor out2 = actor_target->forward(in.s2);
      Tensor logits2 = out2.narrow(1, 0, K);
      Tensor angle2 = torch::atan2(out2.narrow(1, K, N), out2.narrow(1, K + N, N));
      if (cfg.target_noise > 0.0) {
        const Tensor eps = (torch::randn({B, K + N}, gen, torch::kFloat32) * cfg.target_noise)
                               .clamp(-cfg.target_noise_clip, cfg.target_noise_clip);
        logits2 = logits2 + eps.narrow(1, 0, K);
        angle2 = angle2 + eps.narrow(1, K, N);
      }
      const Tensor x2 = torch::cat({in.s2, features(logits2, angle2)}, 1);
      Tensor q2 = critic1_target->forward(x2);
      if (cfg.twin_critics) q2 = torch::min(q2, critic2_target->forward(x2));
      y = in.r + cfg.gamma * (1.0 - in.done) * q2;
    }

    const Tensor phases = in.a.narrow(1, K, N);
    const Tensor x = torch::cat({in.s, centred(in.a.narrow(1, 0, K)), torch::cos(phases), torch::sin(phases)}, 1);
    const Tensor q1 = critic1->forward(x);
    Tensor critic_loss = torch::mse_loss(q1, y);
    if (cfg.twin_critics) critic_loss = critic_loss + torch::mse_loss(critic2->forward(x), y);
    critic_opt->zero_grad();
    critic_loss.backward();
    return {critic_loss, q1, y};
  }

  // Autograd: the actor loss and its gradients, the deterministic policy
  // gradient through Q1 (eq. 32); the critic's weights take no gradient.
  Tensor actor_backward(const Tensor& s) {
    set_requires_grad(critic1, false);
    const Tensor out = actor->forward(s);
    const Tensor sn = out.narrow(1, K, N), cs = out.narrow(1, K + N, N);
    const Tensor norm2 = sn * sn + cs * cs;
    const Tensor inv = torch::rsqrt(norm2 + 1e-8);
    const Tensor f = torch::cat({centred(torch::sigmoid(out.narrow(1, 0, K))), cs * inv, sn * inv}, 1);
    Tensor actor_loss = -critic1->forward(torch::cat({s, f}, 1)).mean();
    if (cfg.phase_norm_penalty > 0.0 && N > 0)
      actor_loss = actor_loss + cfg.phase_norm_penalty * (norm2 - 1.0).pow(2).mean();
    if (cfg.phase_offset_penalty > 0.0 && N > 0)
      actor_loss = actor_loss + cfg.phase_offset_penalty * (1.0 - cs * inv).sum(1).mean();
    actor_opt->zero_grad();
    actor_loss.backward();
    set_requires_grad(critic1, true);
    return actor_loss;
  }

  Metrics update(const ContinuousBatch& b) {
    check(b);
    if (passes) return update_manual(b);
    const Inputs in = inputs(b);
    const CriticTerms c = critic_backward(in);
    critic_opt->clip(cfg.max_grad_norm);
    critic_opt->step();
    ++updates;

    Metrics m;
    m.push_back({"critic_loss", c.loss.item<double>() / (cfg.twin_critics ? 2.0 : 1.0)});
    m.push_back({"q_mean", c.q1.mean().item<double>()});
    m.push_back({"target_mean", c.y.mean().item<double>()});

    if (updates % static_cast<std::uint64_t>(cfg.policy_delay) == 0) {
      const Tensor actor_loss = actor_backward(in.s);
      actor_opt->clip(cfg.max_grad_norm);
      actor_opt->step();
      soft_update(online, targets, cfg.tau);
      ++actor_updates;
      m.push_back({"actor_loss", actor_loss.item<double>()});
    }
    return m;
  }

  // ------------------------------------------------------------- kManual

  // The networks as manual::Net over the online layout (the targets' and
  // the gradients' are the same).
  manual::Net manual_net(const Mlp& m, std::size_t first) const {
    manual::Net n;
    n.activation = cfg.activation;
    n.slope = cfg.activation == Activation::kReLU ? 0.0f : static_cast<float>(cfg.leaky_slope);
    std::size_t i = first;
    for (const auto& l : m->layers()) {
      manual::Dense d;
      d.in = static_cast<int>(l->weight.size(1));
      d.out = static_cast<int>(l->weight.size(0));
      d.w = online.offset(i++);
      d.b = online.offset(i++);
      n.layers.push_back(d);
    }
    return n;
  }

  manual::Td3Shape manual_shape() const {
    manual::Td3Shape sh;
    sh.obs_dim = cfg.obs_dim;
    sh.num_ratios = static_cast<int>(K);
    sh.num_phases = static_cast<int>(N);
    sh.actor = manual_net(actor, 0);
    const std::size_t n_actor = actor->parameters().size(), n_critic = critic1->parameters().size();
    sh.critics.push_back(manual_net(critic1, n_actor));
    if (cfg.twin_critics) sh.critics.push_back(manual_net(critic2, n_actor + n_critic));
    sh.gamma = cfg.gamma;
    sh.target_noise = cfg.target_noise;
    sh.target_noise_clip = cfg.target_noise_clip;
    sh.phase_norm_penalty = cfg.phase_norm_penalty;
    return sh;
  }

  // The standard normal draws of critic_backward's torch::randn (which is
  // empty() then normal_()), from the same generator; null without noise.
  const float* smoothing_noise(std::size_t rows) {
    if (cfg.target_noise <= 0.0) return nullptr;
    torch::NoGradGuard ng;
    const auto B = static_cast<std::int64_t>(rows);
    if (!noise.defined() || noise.size(0) != B) noise = torch::empty({B, K + N}, torch::kFloat32);
    noise.normal_(0.0, 1.0, gen);
    return noise.data_ptr<float>();
  }

  float* param_ptr() { return online.data().data_ptr<float>(); }
  float* grad_ptr() { return online.grad().data_ptr<float>(); }

  Metrics update_manual(const ContinuousBatch& b) {
    const manual::CriticStats c =
        passes->critic(param_ptr(), targets.data().data_ptr<float>(), b, smoothing_noise(b.size), grad_ptr());
    critic_opt->loop_step(cfg.max_grad_norm);
    ++updates;
    Metrics m;
    m.push_back({"critic_loss", c.loss / (cfg.twin_critics ? 2.0 : 1.0)});
    m.push_back({"q_mean", c.q_mean});
    m.push_back({"target_mean", c.target_mean});
    if (updates % static_cast<std::uint64_t>(cfg.policy_delay) == 0) {
      const double actor_loss = passes->actor(param_ptr(), b.obs.data(), static_cast<int>(b.size), grad_ptr());
      actor_opt->loop_step(cfg.max_grad_norm);
      manual::polyak(param_ptr(), targets.data().data_ptr<float>(), static_cast<std::size_t>(online.data().numel()),
                     cfg.tau);
      ++actor_updates;
      m.push_back({"actor_loss", actor_loss});
    }
    return m;
  }

  std::vector<float> gradients(const ContinuousBatch& b) {
    check(b);
    Tensor saved;
    {
      std::lock_guard<std::mutex> lock(gen.mutex());
      saved = gen.get_state();
    }
    if (passes) {
      passes->critic(param_ptr(), targets.data().data_ptr<float>(), b, smoothing_noise(b.size), grad_ptr());
      passes->actor(param_ptr(), b.obs.data(), static_cast<int>(b.size), grad_ptr());
    } else {
      const Inputs in = inputs(b);
      critic_backward(in);
      actor_backward(in.s);
    }
    {
      std::lock_guard<std::mutex> lock(gen.mutex());
      gen.set_state(saved);
    }
    std::vector<float> out;
    for (const Tensor& p : online.params()) {
      const std::vector<float> g = to_vector(p.grad());
      out.insert(out.end(), g.begin(), g.end());
    }
    return out;
  }

  std::string save(bool full) const {
    OutputArchive a;
    write_shape(a, td3_shape(cfg));
    write_net(a, "actor", *actor);
    if (full) {
      write_net(a, "actor_target", *actor_target);
      write_net(a, "critic1", *critic1);
      write_net(a, "critic1_target", *critic1_target);
      if (cfg.twin_critics) {
        write_net(a, "critic2", *critic2);
        write_net(a, "critic2_target", *critic2_target);
      }
      actor_opt->save(a, "actor_opt");
      critic_opt->save(a, "critic_opt");
      write_gen(a, "gen", gen);
      write_int(a, "updates", static_cast<std::int64_t>(updates));
      write_int(a, "actor_updates", static_cast<std::int64_t>(actor_updates));
    }
    return seal(full ? "td3" : "td3-policy", archive_bytes(a));
  }

  void load(const std::string& blob, bool full) {
    const std::string kind = full ? "td3" : "td3-policy";
    with_archive(unseal(blob, kind), kind, [&](InputArchive& a) {
      check_shape(a, td3_shape(cfg), kind);
      read_net(a, "actor", *actor, kind);
      if (!full) return;
      read_net(a, "actor_target", *actor_target, kind);
      read_net(a, "critic1", *critic1, kind);
      read_net(a, "critic1_target", *critic1_target, kind);
      if (cfg.twin_critics) {
        read_net(a, "critic2", *critic2, kind);
        read_net(a, "critic2_target", *critic2_target, kind);
      }
      actor_opt->load(a, "actor_opt");
      critic_opt->load(a, "critic_opt");
      read_gen(a, "gen", gen);
      updates = static_cast<std::uint64_t>(read_int(a, "updates"));
      actor_updates = static_cast<std::uint64_t>(read_int(a, "actor_updates"));
    });
  }
};

Td3::Td3(const Td3Config& cfg) : impl_(std::make_unique<Impl>(cfg)) {}
Td3::~Td3() = default;
Td3::Td3(Td3&&) noexcept = default;
Td3& Td3::operator=(Td3&&) noexcept = default;
const Td3Config& Td3::config() const { return impl_->cfg; }
int Td3::action_dim() const { return static_cast<int>(impl_->K + impl_->N); }
ContinuousAction Td3::act(const std::vector<float>& obs) const { return impl_->act(obs, nullptr); }
ContinuousAction Td3::act(const std::vector<float>& obs, bool explore, const NormalSource& normal) const {
  return impl_->act(obs, explore ? &normal : nullptr);
}
Metrics Td3::update(const ContinuousBatch& batch) { return impl_->update(batch); }
std::uint64_t Td3::updates() const { return impl_->updates; }
std::vector<float> Td3::gradients(const ContinuousBatch& batch) { return impl_->gradients(batch); }
std::vector<float> Td3::weights() const {
  const Impl& i = *impl_;
  return flatten({&i.actor, &i.critic1, &i.critic2, &i.actor_target, &i.critic1_target, &i.critic2_target});
}
std::string Td3::save() const { return impl_->save(true); }
std::string Td3::save_policy() const { return impl_->save(false); }
std::string Td3::export_actor() const {
  return serialise(to_dense(impl_->actor, NetKind::kActor, static_cast<std::uint32_t>(impl_->K), static_cast<std::uint32_t>(impl_->N)));
}
// Loads into a fresh copy and swaps, so a failed load leaves *this unchanged.
void Td3::load(const std::string& blob) {
  auto fresh = std::make_unique<Impl>(impl_->cfg);
  fresh->load(blob, true);
  impl_ = std::move(fresh);
}
// Parses into a fresh actor, then copies it in: the critics, targets,
// optimisers and counters are kept.
void Td3::load_policy(const std::string& blob) {
  Impl fresh(impl_->cfg);
  fresh.load(blob, false);
  copy_weights(fresh.actor, impl_->actor);
}

// -------------------------------------------------------------------- DQN


namespace {

void validate(const DqnConfig& c) {
  require(c.obs_dim >= 1, "dqn.obs_dim", ">= 1", c.obs_dim);
  require(c.num_actions >= 1, "dqn.num_actions", ">= 1", c.num_actions);
  check_widths(c.hidden, "dqn.hidden");
  require(finite_nonneg(c.leaky_slope), "dqn.leaky_slope", ">= 0", c.leaky_slope);
  require(finite_pos(c.lr), "dqn.lr", "> 0", c.lr);
  require(std::isfinite(c.gamma) && c.gamma >= 0.0 && c.gamma <= 1.0, "dqn.gamma", "[0, 1]", c.gamma);
  require(c.batch_size >= 1, "dqn.batch_size", ">= 1", c.batch_size);
  require(c.replay_capacity >= 1, "dqn.replay_capacity", ">= 1", c.replay_capacity);
  require(finite_pos(c.huber_delta), "dqn.huber_delta", "> 0", c.huber_delta);
  require(c.target_period >= 1, "dqn.target_period", ">= 1", c.target_period);
  require(finite_nonneg(c.max_grad_norm), "dqn.max_grad_norm", ">= 0", c.max_grad_norm);
  if (c.action_space == DqnActionSpace::kBranching) {
    long product = 1;
    for (std::size_t d = 0; d < c.axes.size(); ++d) {
      require(c.axes[d] >= 1, "dqn.axes[" + std::to_string(d) + "]", ">= 1", c.axes[d]);
      product *= c.axes[d];
    }
    require(product == c.num_actions, "dqn.axes", "a product of num_actions (" + std::to_string(c.num_actions) + ")",
            static_cast<double>(product));
  }
  const auto& e = c.epsilon;
  require(std::isfinite(e.start) && e.start >= 0.0 && e.start <= 1.0, "dqn.epsilon.start", "[0, 1]", e.start);
  require(std::isfinite(e.end) && e.end >= 0.0 && e.end <= 1.0, "dqn.epsilon.end", "[0, 1]", e.end);
  require(finite_pos(e.steps), "dqn.epsilon.steps", "> 0", e.steps);
}

std::vector<std::int64_t> dqn_shape(const DqnConfig& c) {
  auto s = widths_shape({c.obs_dim, c.num_actions, static_cast<int>(c.activation)}, c.hidden);
  if (c.action_space == DqnActionSpace::kBranching) s.insert(s.end(), {1, c.axes[0], c.axes[1], c.axes[2]});
  return s;
}

// The branching head's outputs [V, A_x, A_y, A_z] of a batch (B rows) as the
// value and the centred advantages A_d - mean A_d (DqnActionSpace::kBranching).
struct BranchHeads {
  Tensor v;
  std::array<Tensor, 3> adv;
  BranchHeads(const Tensor& out, const std::array<int, 3>& axes) : v(out.narrow(1, 0, 1)) {
    std::int64_t off = 1;
    for (std::size_t d = 0; d < 3; ++d) {
      const Tensor a = out.narrow(1, off, axes[d]);
      adv[d] = a - a.mean(1, /*keepdim=*/true);
      off += axes[d];
    }
  }
  // Q(s, a) of per-axis indices (three B x 1 int64 tensors).
  Tensor q(const std::array<Tensor, 3>& idx) const {
    return v + adv[0].gather(1, idx[0]) + adv[1].gather(1, idx[1]) + adv[2].gather(1, idx[2]);
  }
  // max over the grid of Q: the per-axis maxima.
  Tensor q_max() const {
    Tensor m = v;
    for (const Tensor& a : adv) m = m + std::get<0>(a.max(1, /*keepdim=*/true));
    return m;
  }
  std::array<Tensor, 3> argmax() const {
    return {adv[0].argmax(1, true), adv[1].argmax(1, true), adv[2].argmax(1, true)};
  }
};

}  // namespace

struct Dqn::Impl {
  DqnConfig cfg;
  Mlp q{nullptr}, q_target{nullptr};
  ParamSet online, target;
  std::unique_ptr<AdamStep> opt;
  std::uint64_t updates = 0;

  explicit Impl(const DqnConfig& c) : cfg(c) {
    validate(c);
    {
      SeededInit init(c.seed);
      q = make_mlp(c.obs_dim, c.outputs(), c.hidden, c.activation, c.leaky_slope);
      q_target = frozen_copy(q);
    }
    online = ParamSet(q->parameters(), c.update_impl, true);
    target = ParamSet(q_target->parameters(), c.update_impl, false);
    opt = std::make_unique<AdamStep>(online, 0, online.size(), c.lr);
  }

  bool branching() const { return cfg.action_space == DqnActionSpace::kBranching; }

  // The network's outputs for one observation (Q-values with kGrid, the heads with kBranching).
  std::vector<float> outputs(const std::vector<float>& obs) {
    check_rows(obs, 1, static_cast<std::size_t>(cfg.obs_dim), "dqn obs");
    torch::NoGradGuard ng;
    auto v = to_vector(q->forward(rows_tensor(obs, 1, static_cast<std::size_t>(cfg.obs_dim))));
    for (float x : v)
      if (!std::isfinite(x)) throw std::runtime_error("dqn: Q-values are not finite");
    return v;
  }

  std::vector<float> q_values(const std::vector<float>& obs) {
    auto v = outputs(obs);
    if (!branching()) return v;
    std::vector<float> q;
    branching_q_values(v.data(), cfg.axes, q);
    return q;
  }

  int greedy(const std::vector<float>& obs) {
    const auto v = outputs(obs);
    if (branching()) return branching_greedy(v.data(), cfg.axes);
    return static_cast<int>(std::max_element(v.begin(), v.end()) - v.begin());  // first maximum
  }

  // Q(s, a) of the batch's actions `a` (B x 1) and eq. 30's target y.
  std::pair<Tensor, Tensor> q_and_target(const DiscreteBatch& b, const Tensor& s, const Tensor& s2, const Tensor& a,
                                         const Tensor& r, const Tensor& done) {
    if (!branching()) {
      Tensor y;
      {
        torch::NoGradGuard ng;
        const Tensor qt = q_target->forward(s2);
        Tensor next;
        if (cfg.double_dqn)
          next = qt.gather(1, q->forward(s2).argmax(1, /*keepdim=*/true));
        else
          next = std::get<0>(qt.max(1, /*keepdim=*/true));
        y = r + cfg.gamma * (1.0 - done) * next;  // eq. 30
      }
      return {q->forward(s).gather(1, a), y};
    }
    const auto Bi = static_cast<std::int64_t>(b.size);
    std::array<std::vector<std::int64_t>, 3> axis_index;
    for (std::int64_t g : b.action) {
      axis_index[0].push_back(g % cfg.axes[0]);
      axis_index[1].push_back((g / cfg.axes[0]) % cfg.axes[1]);
      axis_index[2].push_back(g / (static_cast<std::int64_t>(cfg.axes[0]) * cfg.axes[1]));
    }
    std::array<Tensor, 3> idx;
    for (std::size_t d = 0; d < 3; ++d) idx[d] = torch::tensor(axis_index[d], torch::kInt64).view({Bi, 1});
    Tensor y;
    {
      torch::NoGradGuard ng;
      const BranchHeads t(q_target->forward(s2), cfg.axes);
      const Tensor next = cfg.double_dqn ? t.q(BranchHeads(q->forward(s2), cfg.axes).argmax()) : t.q_max();
      y = r + cfg.gamma * (1.0 - done) * next;  // eq. 30, the max over the grid of the branching Q
    }
    return {BranchHeads(q->forward(s), cfg.axes).q(idx), y};
  }

  Metrics update(const DiscreteBatch& b) {
    const std::size_t B = b.size, D = static_cast<std::size_t>(cfg.obs_dim);
    if (B == 0) throw std::invalid_argument("dqn.update: empty batch");
    check_rows(b.obs, B, D, "dqn.update obs");
    check_rows(b.reward, B, 1, "dqn.update reward");
    check_rows(b.next_obs, B, D, "dqn.update next_obs");
    check_rows(b.done, B, 1, "dqn.update done");
    if (b.action.size() != B) throw std::invalid_argument("dqn.update action: expected one per transition");
    for (auto x : b.action)
      if (x < 0 || x >= cfg.num_actions) throw std::invalid_argument("dqn.update action: out of range");
    const auto Bi = static_cast<std::int64_t>(B);
    const Tensor s = rows_tensor(b.obs, B, D), r = rows_tensor(b.reward, B, 1);
    const Tensor s2 = rows_tensor(b.next_obs, B, D), done = rows_tensor(b.done, B, 1);
    const Tensor a = torch::from_blob(const_cast<std::int64_t*>(b.action.data()), {Bi, 1}, torch::kInt64).clone();

    const auto [qa, y] = q_and_target(b, s, s2, a, r, done);
    const Tensor diff = qa - y;
    Tensor loss;
    if (cfg.loss == DqnLoss::kMse) {
      loss = diff.pow(2).mean();
    } else {
      const double d = cfg.huber_delta;
      const Tensor ad = diff.abs();
      loss = torch::where(ad <= d, 0.5 * diff.pow(2), d * (ad - 0.5 * d)).mean();
    }
    opt->zero_grad();
    loss.backward();
    opt->clip(cfg.max_grad_norm);
    opt->step();
    ++updates;
    if (updates % static_cast<std::uint64_t>(cfg.target_period) == 0) hard_copy(online, target);
    return {{"loss", loss.item<double>()}, {"q_mean", qa.mean().item<double>()}, {"target_mean", y.mean().item<double>()}};
  }

  std::string save(bool full) const {
    OutputArchive a;
    write_shape(a, dqn_shape(cfg));
    write_net(a, "q", *q);
    if (full) {
      write_net(a, "q_target", *q_target);
      opt->save(a, "opt");
      write_int(a, "updates", static_cast<std::int64_t>(updates));
    }
    return seal(full ? "dqn" : "dqn-policy", archive_bytes(a));
  }

  void load(const std::string& blob, bool full) {
    const std::string kind = full ? "dqn" : "dqn-policy";
    with_archive(unseal(blob, kind), kind, [&](InputArchive& a) {
      check_shape(a, dqn_shape(cfg), kind);
      read_net(a, "q", *q, kind);
      if (!full) return;
      read_net(a, "q_target", *q_target, kind);
      opt->load(a, "opt");
      updates = static_cast<std::uint64_t>(read_int(a, "updates"));
    });
  }
};

Dqn::Dqn(const DqnConfig& cfg) : impl_(std::make_unique<Impl>(cfg)) {}
Dqn::~Dqn() = default;
Dqn::Dqn(Dqn&&) noexcept = default;
Dqn& Dqn::operator=(Dqn&&) noexcept = default;
const DqnConfig& Dqn::config() const { return impl_->cfg; }

int Dqn::act(const std::vector<float>& obs, std::uint64_t step, const UniformSource& uniform) const {
  const double u = next_draw(uniform, "dqn.act");
  if (u < impl_->cfg.epsilon.at(step)) {
    check_rows(obs, 1, static_cast<std::size_t>(impl_->cfg.obs_dim), "dqn obs");
    const double v = next_draw(uniform, "dqn.act");
    const int n = impl_->cfg.num_actions;
    return std::clamp(static_cast<int>(v * n), 0, n - 1);
  }
  return impl_->greedy(obs);
}
int Dqn::greedy(const std::vector<float>& obs) const { return impl_->greedy(obs); }
std::vector<float> Dqn::q_values(const std::vector<float>& obs) const { return impl_->q_values(obs); }
Metrics Dqn::update(const DiscreteBatch& batch) { return impl_->update(batch); }
std::uint64_t Dqn::updates() const { return impl_->updates; }
std::vector<float> Dqn::weights() const { return flatten({&impl_->q, &impl_->q_target}); }
std::string Dqn::save() const { return impl_->save(true); }
std::string Dqn::save_policy() const { return impl_->save(false); }
std::string Dqn::export_q() const {
  const DqnConfig& c = impl_->cfg;
  if (c.action_space == DqnActionSpace::kBranching) {
    return serialise(to_dense(impl_->q, NetKind::kBranchingQ, static_cast<std::uint32_t>(c.axes[0]),
                              static_cast<std::uint32_t>(c.axes[1])));
  }
  return serialise(to_dense(impl_->q, NetKind::kQ, 0, 0));
}
void Dqn::load(const std::string& blob) {
  auto fresh = std::make_unique<Impl>(impl_->cfg);
  fresh->load(blob, true);
  impl_ = std::move(fresh);
}
void Dqn::load_policy(const std::string& blob) {
  Impl fresh(impl_->cfg);
  fresh.load(blob, false);
  copy_weights(fresh.q, impl_->q);
}

// -------------------------------------------------------------------- VAE

namespace {

void validate(const VaeConfig& c) {
  require(c.input_dim >= 1, "vae.input_dim", ">= 1", c.input_dim);
  check_widths(c.hidden, "vae.hidden");
  require(c.latent_dim >= 1, "vae.latent_dim", ">= 1", c.latent_dim);
  require(finite_nonneg(c.leaky_slope), "vae.leaky_slope", ">= 0", c.leaky_slope);
  require(finite_pos(c.lr), "vae.lr", "> 0", c.lr);
  require(c.batch_size >= 1, "vae.batch_size", ">= 1", c.batch_size);
  require(c.epochs >= 0, "vae.epochs", ">= 0", c.epochs);
  require(finite_nonneg(c.beta), "vae.beta", ">= 0", c.beta);
}

std::vector<std::int64_t> vae_shape(const VaeConfig& c) {
  return widths_shape({c.input_dim, c.latent_dim}, c.hidden);
}

}  // namespace

struct Vae::Impl {
  VaeConfig cfg;
  std::int64_t D, L;
  Mlp encoder{nullptr};  // S_in -> hidden... -> [mu | logvar]
  Mlp decoder{nullptr};  // latent -> reversed hidden... -> S_in
  ParamSet params;
  std::unique_ptr<AdamStep> opt;
  at::Generator gen;
  Tensor mean, scale;  // 1 x S_in normaliser
  bool fitted = false;

  explicit Impl(const VaeConfig& c) : cfg(c), D(c.input_dim), L(c.latent_dim), gen(private_generator(c.seed)) {
    validate(c);
    std::vector<int> rev(c.hidden.rbegin(), c.hidden.rend());
    {
      SeededInit init(c.seed);
      encoder = make_mlp(c.input_dim, 2 * c.latent_dim, c.hidden, Activation::kLeakyReLU, c.leaky_slope);
      decoder = make_mlp(c.latent_dim, c.input_dim, rev, Activation::kLeakyReLU, c.leaky_slope);
    }
    params = ParamSet(concat(encoder->parameters(), decoder->parameters()), c.update_impl, true);
    opt = std::make_unique<AdamStep>(params, 0, params.size(), c.lr);
    mean = torch::zeros({1, D});
    scale = torch::ones({1, D});
  }

  // Per-dimension mean and std over `rows` states, in double. A dimension
  // whose spread is below 1e-6 of its magnitude counts as constant (scale
  // 1e-6 of the magnitude, or 1 for an all-zero column).
  void fit(const std::vector<float>& data, std::size_t rows) {
    std::vector<double> m(static_cast<std::size_t>(D), 0.0), sq(static_cast<std::size_t>(D), 0.0);
    for (std::size_t i = 0; i < rows; ++i)
      for (std::int64_t d = 0; d < D; ++d) {
        const double x = data[i * static_cast<std::size_t>(D) + static_cast<std::size_t>(d)];
        m[static_cast<std::size_t>(d)] += x;
        sq[static_cast<std::size_t>(d)] += x * x;
      }
    std::vector<float> mv(static_cast<std::size_t>(D)), sv(static_cast<std::size_t>(D));
    for (std::int64_t d = 0; d < D; ++d) {
      const auto j = static_cast<std::size_t>(d);
      const double mu = m[j] / static_cast<double>(rows);
      const double rms = std::sqrt(sq[j] / static_cast<double>(rows));
      const double var = std::max(0.0, sq[j] / static_cast<double>(rows) - mu * mu);
      double sd = std::sqrt(var);
      if (rms == 0.0) sd = 1.0;
      sd = std::max(sd, 1e-6 * rms);
      mv[j] = static_cast<float>(mu);
      sv[j] = static_cast<float>(sd);
    }
    mean = rows_tensor(mv, 1, static_cast<std::size_t>(D));
    scale = rows_tensor(sv, 1, static_cast<std::size_t>(D));
    fitted = true;
  }

  Tensor normalise(const Tensor& x) const { return cfg.normalize_input ? (x - mean) / scale : x; }
  Tensor denormalise(const Tensor& x) const { return cfg.normalize_input ? x * scale + mean : x; }

  std::pair<Tensor, Tensor> posterior(const Tensor& xn) {
    const Tensor h = encoder->forward(xn);
    return {h.narrow(1, 0, L), h.narrow(1, L, L).clamp(-20.0, 20.0)};
  }

  // Negative ELBO terms on a normalised batch (eq. 33), z sampled or at mu.
  struct Terms {
    Tensor loss, recon_sum, kl;
  };
  Terms terms(const Tensor& xn, bool sample) {
    auto [mu, logvar] = posterior(xn);
    Tensor z = mu;
    if (sample) z = mu + torch::exp(0.5 * logvar) * torch::randn(mu.sizes(), gen, torch::kFloat32);
    const Tensor xh = decoder->forward(z);
    const Tensor recon_sum = (xh - xn).pow(2).sum(1).mean();
    const Tensor kl = (-0.5 * (1.0 + logvar - mu.pow(2) - logvar.exp()).sum(1)).mean();
    return {0.5 * recon_sum + cfg.beta * kl, recon_sum, kl};
  }

  VaeStats stats(const Terms& t) const {
    return {t.loss.item<double>(), t.recon_sum.item<double>() / static_cast<double>(D), t.kl.item<double>()};
  }

  VaeStats step(const Tensor& xn) {
    const Terms t = terms(xn, true);
    opt->zero_grad();
    t.loss.backward();
    opt->step();
    return stats(t);
  }

  Tensor input(const std::vector<float>& data, std::size_t rows, const char* what) const {
    if (rows == 0) throw std::invalid_argument(std::string(what) + ": no rows");
    check_rows(data, rows, static_cast<std::size_t>(D), what);
    return normalise(rows_tensor(data, rows, static_cast<std::size_t>(D)));
  }

  std::vector<VaeStats> pretrain(const std::vector<float>& data, std::size_t rows, int epochs) {
    if (epochs < 0) epochs = cfg.epochs;
    if (rows == 0) throw std::invalid_argument("vae.pretrain: no rows");
    check_rows(data, rows, static_cast<std::size_t>(D), "vae.pretrain");
    if (cfg.normalize_input && !fitted) fit(data, rows);
    const Tensor x = input(data, rows, "vae.pretrain");
    const auto n = static_cast<std::int64_t>(rows), bs = static_cast<std::int64_t>(cfg.batch_size);
    std::vector<VaeStats> out;
    for (int e = 0; e < epochs; ++e) {
      const Tensor perm = torch::randperm(n, gen, torch::kInt64);
      VaeStats sum;
      for (std::int64_t i = 0; i < n; i += bs) {
        const std::int64_t m = std::min(bs, n - i);
        const VaeStats s = step(x.index_select(0, perm.narrow(0, i, m)));
        const double w = static_cast<double>(m) / static_cast<double>(n);
        sum.loss += w * s.loss;
        sum.recon_mse += w * s.recon_mse;
        sum.kl += w * s.kl;
      }
      out.push_back(sum);
    }
    return out;
  }

  std::vector<float> encode(const std::vector<float>& data, std::size_t rows) {
    const Tensor x = input(data, rows, "vae.encode_mean");
    torch::NoGradGuard ng;
    return to_vector(posterior(x).first);
  }

  std::string save(bool full) const {
    OutputArchive a;
    write_shape(a, vae_shape(cfg));
    write_int(a, "fitted", fitted ? 1 : 0);
    a.write("norm_mean", mean);
    a.write("norm_scale", scale);
    write_net(a, "encoder", *encoder);
    if (full) {
      write_net(a, "decoder", *decoder);
      opt->save(a, "opt");
      write_gen(a, "gen", gen);
    }
    return seal(full ? "vae" : "vae-policy", archive_bytes(a));
  }

  void load(const std::string& blob, bool full) {
    const std::string kind = full ? "vae" : "vae-policy";
    with_archive(unseal(blob, kind), kind, [&](InputArchive& a) {
      check_shape(a, vae_shape(cfg), kind);
      fitted = read_int(a, "fitted") != 0;
      Tensor m, s;
      a.read("norm_mean", m);
      a.read("norm_scale", s);
      if (m.scalar_type() != torch::kFloat32 || s.scalar_type() != torch::kFloat32 || m.sizes() != mean.sizes() ||
          s.sizes() != scale.sizes())
        throw ModelFormatError(kind + " blob: normaliser has another shape or type");
      mean = m.clone();
      scale = s.clone();
      read_net(a, "encoder", *encoder, kind);
      if (!full) return;
      read_net(a, "decoder", *decoder, kind);
      opt->load(a, "opt");
      read_gen(a, "gen", gen);
    });
  }
};

Vae::Vae(const VaeConfig& cfg) : impl_(std::make_unique<Impl>(cfg)) {}
Vae::~Vae() = default;
Vae::Vae(Vae&&) noexcept = default;
Vae& Vae::operator=(Vae&&) noexcept = default;
const VaeConfig& Vae::config() const { return impl_->cfg; }
std::vector<VaeStats> Vae::pretrain(const std::vector<float>& data, std::size_t rows, int epochs) {
  return impl_->pretrain(data, rows, epochs);
}
VaeStats Vae::train_step(const std::vector<float>& data, std::size_t rows) {
  return impl_->step(impl_->input(data, rows, "vae.train_step"));
}
VaeStats Vae::evaluate(const std::vector<float>& data, std::size_t rows) const {
  const Tensor x = impl_->input(data, rows, "vae.evaluate");
  torch::NoGradGuard ng;
  return impl_->stats(impl_->terms(x, false));
}
std::vector<float> Vae::encode_mean(const std::vector<float>& obs) const { return impl_->encode(obs, 1); }
std::vector<float> Vae::encode_mean_batch(const std::vector<float>& data, std::size_t rows) const {
  return impl_->encode(data, rows);
}
std::vector<float> Vae::reconstruct(const std::vector<float>& obs) const {
  const Tensor x = impl_->input(obs, 1, "vae.reconstruct");
  torch::NoGradGuard ng;
  return to_vector(impl_->denormalise(impl_->decoder->forward(impl_->posterior(x).first)));
}
bool Vae::normaliser_fitted() const { return impl_->fitted; }
std::vector<float> Vae::weights() const { return flatten({&impl_->encoder, &impl_->decoder}); }
std::string Vae::save() const { return impl_->save(true); }
std::string Vae::save_policy() const { return impl_->save(false); }
std::string Vae::export_encoder() const {
  DenseNet d = to_dense(impl_->encoder, NetKind::kEncoder, 0, static_cast<std::uint32_t>(impl_->L));
  if (impl_->cfg.normalize_input && impl_->fitted) {
    torch::NoGradGuard ng;
    const Tensor mean = impl_->mean.reshape({-1}).contiguous(), scale = impl_->scale.reshape({-1}).contiguous();
    d.in_mean = Eigen::Map<const Eigen::VectorXf>(mean.data_ptr<float>(), mean.size(0));
    d.in_scale = Eigen::Map<const Eigen::VectorXf>(scale.data_ptr<float>(), scale.size(0));
  }
  return serialise(d);
}
void Vae::load(const std::string& blob) {
  auto fresh = std::make_unique<Impl>(impl_->cfg);
  fresh->load(blob, true);
  impl_ = std::move(fresh);
}
void Vae::load_policy(const std::string& blob) {
  Impl fresh(impl_->cfg);
  fresh.load(blob, false);
  copy_weights(fresh.encoder, impl_->encoder);
  impl_->mean = fresh.mean;
  impl_->scale = fresh.scale;
  impl_->fitted = fresh.fitted;
}

// ---------------------------------------------------------------- TD3-VAE

namespace {

Td3VaeConfig td3vae_config(Td3VaeConfig c) {
  c.td3.obs_dim = c.vae.latent_dim;
  return c;
}

std::string pack2(const std::string& a, const std::string& b) {
  std::string out;
  put<std::uint64_t>(out, a.size());
  out += a;
  put<std::uint64_t>(out, b.size());
  out += b;
  return out;
}

std::pair<std::string, std::string> unpack2(const std::string& p, const std::string& kind) {
  std::size_t pos = 0;
  const auto na = get<std::uint64_t>(p, pos, kind);
  if (p.size() - pos < na) throw ModelFormatError(kind + " blob: truncated");
  std::string a = p.substr(pos, na);
  pos += na;
  const auto nb = get<std::uint64_t>(p, pos, kind);
  if (p.size() - pos != nb) throw ModelFormatError(kind + " blob: truncated");
  return {a, p.substr(pos)};
}

}  // namespace

Td3Vae::Td3Vae(const Td3VaeConfig& cfg) : cfg_(td3vae_config(cfg)), vae_(cfg_.vae), td3_(cfg_.td3) {}
Td3Vae::~Td3Vae() = default;
Td3Vae::Td3Vae(Td3Vae&&) noexcept = default;
Td3Vae& Td3Vae::operator=(Td3Vae&&) noexcept = default;
const Td3VaeConfig& Td3Vae::config() const { return cfg_; }
Vae& Td3Vae::vae() { return vae_; }
const Vae& Td3Vae::vae() const { return vae_; }
Td3& Td3Vae::td3() { return td3_; }
const Td3& Td3Vae::td3() const { return td3_; }

std::vector<VaeStats> Td3Vae::pretrain(const std::vector<float>& data, std::size_t rows, int epochs) {
  return vae_.pretrain(data, rows, epochs);
}
ContinuousAction Td3Vae::act(const std::vector<float>& obs) const { return td3_.act(vae_.encode_mean(obs)); }
ContinuousAction Td3Vae::act(const std::vector<float>& obs, bool explore, const NormalSource& normal) const {
  return td3_.act(vae_.encode_mean(obs), explore, normal);
}

Metrics Td3Vae::update(const ContinuousBatch& batch) {
  Metrics vm;
  if (!cfg_.freeze_encoder) {
    const VaeStats s = vae_.train_step(batch.obs, batch.size);
    vm = {{"vae_loss", s.loss}, {"vae_recon_mse", s.recon_mse}};
  }
  ContinuousBatch z;
  z.size = batch.size;
  z.obs = vae_.encode_mean_batch(batch.obs, batch.size);
  z.next_obs = vae_.encode_mean_batch(batch.next_obs, batch.size);
  z.action = batch.action;
  z.reward = batch.reward;
  z.done = batch.done;
  Metrics m = td3_.update(z);
  m.insert(m.end(), vm.begin(), vm.end());
  return m;
}

std::string Td3Vae::save() const { return seal("td3vae", pack2(vae_.save(), td3_.save())); }
std::string Td3Vae::save_policy() const {
  return seal("td3vae-policy", pack2(vae_.save_policy(), td3_.save_policy()));
}
void Td3Vae::load(const std::string& blob) {
  const auto parts = unpack2(unseal(blob, "td3vae"), "td3vae");
  Vae v(cfg_.vae);
  Td3 t(cfg_.td3);
  v.load(parts.first);
  t.load(parts.second);
  vae_ = std::move(v);
  td3_ = std::move(t);
}
// Both halves are parsed into scratch objects first, so a bad blob changes
// neither.
void Td3Vae::load_policy(const std::string& blob) {
  const auto parts = unpack2(unseal(blob, "td3vae-policy"), "td3vae-policy");
  Vae(cfg_.vae).load_policy(parts.first);
  Td3(cfg_.td3).load_policy(parts.second);
  vae_.load_policy(parts.first);
  td3_.load_policy(parts.second);
}

}  // namespace airs::learn
