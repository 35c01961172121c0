#include "airs/learn/inference.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <initializer_list>
#include <map>

#include "airs/tensors/policy_format.hpp"
#include "airs/tensors/safetensors.hpp"

namespace airs::learn {

namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;

double wrap(double a) {
  double w = std::fmod(a, kTwoPi);
  if (w < 0.0) w += kTwoPi;
  if (w >= kTwoPi) w = 0.0;
  return w;
}

double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

}  // namespace

Eigen::VectorXf DenseNet::forward(const Eigen::VectorXf& x) const {
  if (x.size() != in_dim()) {
    throw std::invalid_argument("network input of " + std::to_string(x.size()) + " values, expected " + std::to_string(in_dim()));
  }
  Eigen::VectorXf h = x;
  if (in_mean.size() > 0) h = (h - in_mean).cwiseQuotient(in_scale);
  const float slope = activation == Activation::kReLU ? 0.0f : static_cast<float>(leaky_slope);
  for (std::size_t i = 0; i < layers.size(); ++i) {
    Eigen::VectorXf y = layers[i].b;
    y.noalias() += layers[i].w * h;
    if (i + 1 < layers.size() || activate_output) y = y.unaryExpr([slope](float v) { return v > 0.0f ? v : slope * v; });
    h.swap(y);
  }
  return h;
}

namespace {

using tensors::SafetensorsError;
using tensors::TensorFile;
using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

constexpr std::uint32_t kMaxLayers = 64;
constexpr std::uint64_t kMaxWidth = 1u << 20;

struct KindName {
  NetKind kind;
  const char* name;
};
constexpr KindName kKinds[] = {
    {NetKind::kActor, "actor"}, {NetKind::kEncoder, "encoder"}, {NetKind::kQ, "q"}, {NetKind::kBranchingQ, "branching_q"}};

const char* kind_name(NetKind k) {
  for (const KindName& e : kKinds) {
    if (e.kind == k) return e.name;
  }
  throw std::invalid_argument("unknown network kind");
}

std::string layer_key(std::size_t i, const char* what) { return "layers." + std::to_string(i) + "." + what; }

std::string decimal(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// The policy's metadata entries, each read once; what() names the format.
class Meta {
 public:
  explicit Meta(const std::map<std::string, std::string>& m) : m_(m) {}
  [[noreturn]] static void fail(const std::string& why) {
    throw ModelFormatError(std::string(tensors::kPolicyFormat) + ": " + why);
  }
  const std::string& text(const std::string& key) {
    const auto it = m_.find(key);
    if (it == m_.end()) fail("no metadata '" + key + "'");
    used_.push_back(key);
    return it->second;
  }
  std::uint32_t count(const std::string& key) {
    const std::string& v = text(key);
    if (v.empty() || v.size() > 7 || v.find_first_not_of("0123456789") != std::string::npos || (v.size() > 1 && v[0] == '0')) {
      fail("metadata '" + key + "' is '" + v + "', not a count");
    }
    const std::uint64_t n = std::stoull(v);
    if (n > kMaxWidth) fail("metadata '" + key + "' is " + v + ", above " + std::to_string(kMaxWidth));
    return static_cast<std::uint32_t>(n);
  }
  double real(const std::string& key) {
    const std::string& v = text(key);
    // Plain decimal or exponent form only (no blanks, no hex: what Python's
    // float() of the documented loader reads too).
    double d = 0.0;
    const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), d, std::chars_format::general);
    if (v.empty() || ec != std::errc() || end != v.data() + v.size() || !std::isfinite(d)) fail("metadata '" + key + "' is '" + v + "', not a finite number");
    return d;
  }
  // The value of `key`, which must be one of `choices`.
  std::size_t choice(const std::string& key, std::initializer_list<const char*> choices) {
    const std::string& v = text(key);
    std::size_t i = 0;
    for (const char* c : choices) {
      if (v == c) return i;
      ++i;
    }
    fail("metadata '" + key + "' is '" + v + "'");
  }
  void no_others() const {
    for (const auto& [key, value] : m_) {
      if (std::find(used_.begin(), used_.end(), key) == used_.end()) fail("unknown metadata '" + key + "'");
    }
  }

 private:
  const std::map<std::string, std::string>& m_;
  std::vector<std::string> used_;
};

// A tensor of `t` by name, removed from it, as finite floats of `rank` dimensions.
std::vector<float> take(TensorFile& t, const std::string& name, std::size_t rank, std::vector<std::uint64_t>& shape) {
  const auto it = t.tensors.find(name);
  if (it == t.tensors.end()) Meta::fail("no tensor '" + name + "'");
  if (it->second.dtype != tensors::Dtype::kF32) Meta::fail("tensor '" + name + "' is not F32");
  shape = it->second.shape;
  if (shape.size() != rank) Meta::fail("tensor '" + name + "' has " + std::to_string(shape.size()) + " dimensions");
  for (std::uint64_t d : shape) {
    if (d < 1 || d > kMaxWidth) Meta::fail("tensor '" + name + "' has a dimension of " + std::to_string(d));
  }
  std::vector<float> v = tensors::f32_values(it->second);
  t.tensors.erase(it);
  for (float x : v) {
    if (!std::isfinite(x)) Meta::fail("non-finite value in '" + name + "'");
  }
  return v;
}

Eigen::VectorXf vector_of(const std::vector<float>& v) {
  return Eigen::Map<const Eigen::VectorXf>(v.data(), static_cast<Eigen::Index>(v.size()));
}

}  // namespace

std::string serialise(const DenseNet& net) {
  TensorFile f;
  f.metadata = {{"format", tensors::kPolicyFormat},
                {"kind", kind_name(net.kind)},
                {"activation", net.activation == Activation::kReLU ? "relu" : "leaky_relu"},
                {"leaky_slope", decimal(net.leaky_slope)},
                {"activate_output", net.activate_output ? "true" : "false"}};
  if (net.kind == NetKind::kActor) {
    f.metadata["ratios"] = std::to_string(net.k);
    f.metadata["phases"] = std::to_string(net.n);
  } else if (net.kind == NetKind::kEncoder) {
    f.metadata["latent"] = std::to_string(net.n);
  } else if (net.kind == NetKind::kBranchingQ) {
    f.metadata["nx"] = std::to_string(net.k);
    f.metadata["ny"] = std::to_string(net.n);
    f.metadata["nz"] = std::to_string(net.out_dim() - 1 - static_cast<int>(net.k) - static_cast<int>(net.n));
  }
  for (std::size_t i = 0; i < net.layers.size(); ++i) {
    const DenseLayer& l = net.layers[i];
    const RowMajor w = l.w;
    f.tensors[layer_key(i, "weight")] =
        tensors::f32_tensor({static_cast<std::uint64_t>(w.rows()), static_cast<std::uint64_t>(w.cols())}, w.data());
    f.tensors[layer_key(i, "bias")] = tensors::f32_tensor({static_cast<std::uint64_t>(l.b.size())}, l.b.data());
  }
  if (net.in_mean.size() != net.in_scale.size()) throw std::invalid_argument("serialise: normaliser mean and scale of different sizes");
  if (net.kind == NetKind::kEncoder && net.in_mean.size() > 0) {
    const auto d = static_cast<std::uint64_t>(net.in_mean.size());
    f.tensors["normaliser.mean"] = tensors::f32_tensor({d}, net.in_mean.data());
    f.tensors["normaliser.scale"] = tensors::f32_tensor({d}, net.in_scale.data());
  }
  return tensors::write_safetensors(f);
}

DenseNet parse_dense_net(const std::string& blob) {
  TensorFile f;
  try {
    f = tensors::read_safetensors(blob, tensors::kMaxPolicyHeaderBytes);
  } catch (const SafetensorsError& e) {
    Meta::fail(e.what());
  }
  Meta meta(f.metadata);
  const std::string& format = meta.text("format");
  if (format != tensors::kPolicyFormat) Meta::fail("the format label is '" + format + "'");
  DenseNet net;
  net.kind = kKinds[meta.choice("kind", {"actor", "encoder", "q", "branching_q"})].kind;
  net.activation = meta.choice("activation", {"relu", "leaky_relu"}) == 0 ? Activation::kReLU : Activation::kLeakyReLU;
  net.leaky_slope = meta.real("leaky_slope");
  net.activate_output = meta.choice("activate_output", {"false", "true"}) == 1;
  std::uint32_t nz = 0;
  if (net.kind == NetKind::kActor) {
    net.k = meta.count("ratios");
    net.n = meta.count("phases");
  } else if (net.kind == NetKind::kEncoder) {
    net.n = meta.count("latent");
  } else if (net.kind == NetKind::kBranchingQ) {
    net.k = meta.count("nx");
    net.n = meta.count("ny");
    nz = meta.count("nz");
  }
  meta.no_others();
  std::vector<std::uint64_t> shape;
  for (std::size_t i = 0; f.tensors.count(layer_key(i, "weight")) != 0; ++i) {
    if (i == kMaxLayers) Meta::fail("more than " + std::to_string(kMaxLayers) + " layers");
    const std::vector<float> w = take(f, layer_key(i, "weight"), 2, shape);
    DenseLayer l;
    l.w = Eigen::Map<const RowMajor>(w.data(), static_cast<Eigen::Index>(shape[0]), static_cast<Eigen::Index>(shape[1]));
    if (i > 0 && l.w.cols() != net.layers.back().w.rows()) Meta::fail("layer shapes do not chain at layer " + std::to_string(i));
    l.b = vector_of(take(f, layer_key(i, "bias"), 1, shape));
    if (l.b.size() != l.w.rows()) Meta::fail("bias of layer " + std::to_string(i) + " is not its output size");
    net.layers.push_back(std::move(l));
  }
  if (net.layers.empty()) Meta::fail("no tensor 'layers.0.weight'");
  if (net.kind == NetKind::kEncoder && f.tensors.count("normaliser.mean") + f.tensors.count("normaliser.scale") > 0) {
    net.in_mean = vector_of(take(f, "normaliser.mean", 1, shape));
    net.in_scale = vector_of(take(f, "normaliser.scale", 1, shape));
    if (net.in_mean.size() != net.in_dim() || net.in_scale.size() != net.in_dim()) Meta::fail("normaliser of another size");
    if ((net.in_scale.array() == 0.0f).any()) Meta::fail("zero normaliser scale");
  }
  if (!f.tensors.empty()) Meta::fail("unknown tensor '" + f.tensors.begin()->first + "'");
  const auto out = static_cast<std::uint64_t>(net.out_dim());
  if (net.kind == NetKind::kEncoder && out != 2ULL * net.n) Meta::fail("encoder output is not 2 x latent");
  if (net.kind == NetKind::kActor && out != std::uint64_t{net.k} + 2ULL * net.n) Meta::fail("actor output is not K + 2N");
  if (net.kind == NetKind::kBranchingQ && (net.k < 1 || net.n < 1 || nz < 1 || out != 1ULL + net.k + net.n + nz)) {
    Meta::fail("branching q output is not 1 + nx + ny + nz");
  }
  return net;
}

ContinuousAction actor_act(const DenseNet& actor, const std::vector<float>& obs, double explore_ratio, double explore_phase,
                           const NormalSource* normal) {
  const Eigen::VectorXf o = actor.forward(Eigen::Map<const Eigen::VectorXf>(obs.data(), static_cast<Eigen::Index>(obs.size())));
  if (!o.allFinite()) throw std::runtime_error("actor output is not finite");
  const std::uint32_t K = actor.k, N = actor.n;
  ContinuousAction a;
  a.ratios.resize(K);
  a.phases.resize(N);
  for (std::uint32_t k = 0; k < K; ++k) {
    double logit = o[k];
    if (normal) logit += explore_ratio * (*normal)();
    a.ratios[k] = sigmoid(logit);
  }
  for (std::uint32_t n = 0; n < N; ++n) {
    double angle = std::atan2(static_cast<double>(o[K + n]), static_cast<double>(o[K + N + n]));
    if (normal) angle += explore_phase * (*normal)();
    a.phases[n] = wrap(angle);
  }
  return a;
}

std::vector<float> encoder_mean(const DenseNet& encoder, const std::vector<float>& state) {
  const Eigen::VectorXf o =
      encoder.forward(Eigen::Map<const Eigen::VectorXf>(state.data(), static_cast<Eigen::Index>(state.size())));
  return std::vector<float>(o.data(), o.data() + encoder.n);
}

int branching_greedy(const float* out, const std::array<int, 3>& axes) {
  std::array<int, 3> best{};
  const float* a = out + 1;
  for (std::size_t d = 0; d < 3; ++d) {
    for (int i = 1; i < axes[d]; ++i) {
      if (a[i] > a[best[d]]) best[d] = i;  // first maximum
    }
    a += axes[d];
  }
  return (best[2] * axes[1] + best[1]) * axes[0] + best[0];
}

void branching_q_values(const float* out, const std::array<int, 3>& axes, std::vector<float>& q) {
  std::array<std::vector<double>, 3> c;  // centred advantages
  const float* a = out + 1;
  for (std::size_t d = 0; d < 3; ++d) {
    double mean = 0.0;
    for (int i = 0; i < axes[d]; ++i) mean += a[i];
    mean /= axes[d];
    for (int i = 0; i < axes[d]; ++i) c[d].push_back(a[i] - mean);
    a += axes[d];
  }
  q.clear();
  for (int iz = 0; iz < axes[2]; ++iz)
    for (int iy = 0; iy < axes[1]; ++iy)
      for (int ix = 0; ix < axes[0]; ++ix) q.push_back(static_cast<float>(out[0] + c[0][ix] + c[1][iy] + c[2][iz]));
}

namespace {

std::array<int, 3> branching_axes(const DenseNet& q) {
  const int nx = static_cast<int>(q.k), ny = static_cast<int>(q.n);
  return {nx, ny, q.out_dim() - 1 - nx - ny};
}

}  // namespace

int q_actions(const DenseNet& q) {
  if (q.kind != NetKind::kBranchingQ) return q.out_dim();
  const auto axes = branching_axes(q);
  return axes[0] * axes[1] * axes[2];
}

int q_act(const DenseNet& q, const std::vector<float>& obs, const EpsilonSchedule* epsilon, std::uint64_t step,
          const UniformSource& uniform) {
  if (epsilon != nullptr) {
    const double u = uniform();
    if (u < epsilon->at(step)) {
      const int n = q_actions(q);
      return std::clamp(static_cast<int>(uniform() * n), 0, n - 1);
    }
  }
  const Eigen::VectorXf v = q.forward(Eigen::Map<const Eigen::VectorXf>(obs.data(), static_cast<Eigen::Index>(obs.size())));
  if (!v.allFinite()) throw std::runtime_error("Q-values are not finite");
  if (q.kind == NetKind::kBranchingQ) return branching_greedy(v.data(), branching_axes(q));
  Eigen::Index best = 0;
  for (Eigen::Index i = 1; i < v.size(); ++i) {
    if (v[i] > v[best]) best = i;  // first maximum, as Dqn::greedy
  }
  return static_cast<int>(best);
}

// Torch-free definitions of rl.hpp's plain helpers, shared with the rl_*.cpp TUs.
double EpsilonSchedule::at(std::uint64_t step) const {
  const double t = static_cast<double>(step);
  if (kind == Kind::kExponential) return end + (start - end) * std::exp(-t / steps);
  if (t >= steps) return end;
  return start + (end - start) * (t / steps);
}

int DqnConfig::outputs() const {
  return action_space == DqnActionSpace::kBranching ? 1 + axes[0] + axes[1] + axes[2] : num_actions;
}

Td3Config ddpg(Td3Config base) {
  base.twin_critics = false;
  base.policy_delay = 1;
  base.target_noise = 0.0;
  base.target_noise_clip = 0.0;
  return base;
}

}  // namespace airs::learn
