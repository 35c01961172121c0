#include "airs/learn/inference.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace airs::learn {

namespace {

constexpr std::uint32_t kMagic = 0x504c4d41;  // "AMLP"
constexpr double kTwoPi = 6.283185307179586476925286766559;

double wrap(double a) {
  double w = std::fmod(a, kTwoPi);
  if (w < 0.0) w += kTwoPi;
  if (w >= kTwoPi) w = 0.0;
  return w;
}

template <typename T>
void put(std::string& s, const T& v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof(T));
}
void put_floats(std::string& s, const float* p, std::size_t n) { s.append(reinterpret_cast<const char*>(p), n * sizeof(float)); }

class Reader {
 public:
  explicit Reader(const std::string& s) : p_(s.data()), end_(s.data() + s.size()) {}
  template <typename T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, p_, sizeof(T));
    p_ += sizeof(T);
    return v;
  }
  void floats(float* out, std::size_t n) {
    if (n == 0) return;
    need(n * sizeof(float));
    std::memcpy(out, p_, n * sizeof(float));
    p_ += n * sizeof(float);
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(out[i])) throw ModelFormatError(std::string(kMlpFormat) + ": non-finite weight");
    }
  }
  bool done() const { return p_ == end_; }
  std::size_t left() const { return static_cast<std::size_t>(end_ - p_); }

 private:
  void need(std::size_t n) const {
    if (static_cast<std::size_t>(end_ - p_) < n) throw ModelFormatError(std::string(kMlpFormat) + ": truncated");
  }
  const char* p_;
  const char* end_;
};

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

std::string serialise(const DenseNet& net) {
  std::string s;
  put(s, kMagic);
  put<std::uint32_t>(s, 1);
  put(s, static_cast<std::uint32_t>(net.kind));
  put(s, static_cast<std::uint32_t>(net.activation == Activation::kReLU ? 0 : 1));
  put(s, net.leaky_slope);
  put<std::uint32_t>(s, net.activate_output ? 1 : 0);
  put(s, net.k);
  put(s, net.n);
  put(s, static_cast<std::uint32_t>(net.layers.size()));
  for (const DenseLayer& l : net.layers) {
    put(s, static_cast<std::uint32_t>(l.w.rows()));
    put(s, static_cast<std::uint32_t>(l.w.cols()));
    const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> w = l.w;
    put_floats(s, w.data(), static_cast<std::size_t>(w.size()));
    put_floats(s, l.b.data(), static_cast<std::size_t>(l.b.size()));
  }
  if (net.kind == NetKind::kEncoder) {
    put(s, static_cast<std::uint32_t>(net.in_mean.size()));
    put_floats(s, net.in_mean.data(), static_cast<std::size_t>(net.in_mean.size()));
    put_floats(s, net.in_scale.data(), static_cast<std::size_t>(net.in_scale.size()));
  }
  return s;
}

DenseNet parse_dense_net(const std::string& blob) {
  Reader r(blob);
  const std::string f = kMlpFormat;
  if (r.get<std::uint32_t>() != kMagic) throw ModelFormatError(f + ": bad magic");
  if (r.get<std::uint32_t>() != 1) throw ModelFormatError(f + ": unknown version");
  DenseNet net;
  const auto kind = r.get<std::uint32_t>();
  if (kind < 1 || kind > 4) throw ModelFormatError(f + ": unknown network kind " + std::to_string(kind));
  net.kind = static_cast<NetKind>(kind);
  const auto act = r.get<std::uint32_t>();
  if (act > 1) throw ModelFormatError(f + ": unknown activation");
  net.activation = act == 0 ? Activation::kReLU : Activation::kLeakyReLU;
  net.leaky_slope = r.get<double>();
  net.activate_output = r.get<std::uint32_t>() != 0;
  net.k = r.get<std::uint32_t>();
  net.n = r.get<std::uint32_t>();
  const auto layers = r.get<std::uint32_t>();
  if (layers < 1 || layers > 64) throw ModelFormatError(f + ": " + std::to_string(layers) + " layers");
  for (std::uint32_t i = 0; i < layers; ++i) {
    const auto out = r.get<std::uint32_t>(), in = r.get<std::uint32_t>();
    if (out < 1 || in < 1 || out > (1u << 20) || in > (1u << 20)) throw ModelFormatError(f + ": bad layer shape");
    if (i > 0 && static_cast<int>(in) != net.layers.back().w.rows()) throw ModelFormatError(f + ": layer shapes do not chain");
    // The bytes must be there before anything of that size is allocated.
    if (r.left() / sizeof(float) < static_cast<std::uint64_t>(out) * in + out) throw ModelFormatError(f + ": truncated");
    Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> w(out, in);
    r.floats(w.data(), static_cast<std::size_t>(w.size()));
    DenseLayer l;
    l.w = w;
    l.b.resize(out);
    r.floats(l.b.data(), out);
    net.layers.push_back(std::move(l));
  }
  if (net.kind == NetKind::kEncoder) {
    const auto d = r.get<std::uint32_t>();
    if (d != 0 && static_cast<int>(d) != net.in_dim()) throw ModelFormatError(f + ": normaliser of another size");
    if (r.left() / sizeof(float) < 2ULL * d) throw ModelFormatError(f + ": truncated");
    net.in_mean.resize(d);
    net.in_scale.resize(d);
    r.floats(net.in_mean.data(), d);
    r.floats(net.in_scale.data(), d);
    if (d > 0 && (net.in_scale.array() == 0.0f).any()) throw ModelFormatError(f + ": zero normaliser scale");
    if (static_cast<std::uint64_t>(net.out_dim()) != 2ULL * net.n) throw ModelFormatError(f + ": encoder output is not 2 x latent");
  }
  if (net.kind == NetKind::kActor && static_cast<std::uint64_t>(net.out_dim()) != std::uint64_t{net.k} + 2ULL * net.n) {
    throw ModelFormatError(f + ": actor output is not K + 2N");
  }
  if (net.kind == NetKind::kBranchingQ &&
      (net.k < 1 || net.n < 1 || static_cast<std::uint64_t>(net.out_dim()) < std::uint64_t{net.k} + net.n + 2)) {
    throw ModelFormatError(f + ": branching q output is not 1 + nx + ny + nz");
  }
  if (!r.done()) throw ModelFormatError(f + ": trailing bytes");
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
