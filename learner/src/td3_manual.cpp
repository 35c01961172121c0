// The hand-written TD3 / DDPG update (td3_manual.hpp). Every formula follows
// rl_td3.cpp's autograd update (Td3::Impl::critic_backward / actor_backward) and
// the derivatives ATen's autograd takes of it; scalar constants are rounded
// to float where ATen rounds them.
#include "td3_manual.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <utility>

namespace airs::learn::manual {

namespace {

using RowMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using CMat = Eigen::Map<const RowMat>;
using MMat = Eigen::Map<RowMat>;
using CRow = Eigen::Map<const Eigen::RowVectorXf>;
using MRow = Eigen::Map<Eigen::RowVectorXf>;
using Strided = Eigen::Map<const RowMat, 0, Eigen::OuterStride<>>;

float sigmoidf(float x) { return 1.0f / (1.0f + std::exp(-x)); }

// rl_td3.cpp's centred(): 2 ratio - 1.
float centred(float ratio) { return 2.0f * ratio - 1.0f; }

// Hidden activation, and its derivative from the activation's value (its
// sign is the pre-activation's, slope >= 0): ATen's leaky_relu_backward and
// threshold_backward. Both sides computed, then selected, so that the loops
// vectorise (a branch per entry mispredicts on half of them).
void activate(Buffer& h, Activation act, float slope) {
  const float neg = act == Activation::kReLU ? 0.0f : slope;
  float* __restrict p = h.data();
  for (std::size_t i = 0; i < h.size(); ++i) {
    const float v = p[i], w = v * neg;
    p[i] = v > 0.0f ? v : w;
  }
}

void activation_grad(float* __restrict d, const float* __restrict h, std::size_t n, Activation act, float slope) {
  const float neg = act == Activation::kReLU ? 0.0f : slope;
  for (std::size_t i = 0; i < n; ++i) {
    const float g = d[i], w = g * neg;
    d[i] = h[i] > 0.0f ? g : w;
  }
}

// cos and sin of n angles (Eigen's vectorised kernels).
void sincos(const float* angle, std::size_t n, float* c, float* s) {
  const auto len = static_cast<Eigen::Index>(n);
  const Eigen::Map<const Eigen::ArrayXf> a(angle, len);
  Eigen::Map<Eigen::ArrayXf>(c, len) = a.cos();
  Eigen::Map<Eigen::ArrayXf>(s, len) = a.sin();
}

}  // namespace

double mean(const Buffer& v) {
  double s = 0.0;
  for (float x : v) s += x;
  return s / static_cast<double>(v.size());
}

// ------------------------------------------------------------------ MlpPass

const float* MlpPass::forward(const Net& net, const float* params, const float* x, int rows) {
  x_ = x;
  rows_ = rows;
  h_.resize(net.layers.size());
  const float* in = x;
  for (std::size_t l = 0; l < net.layers.size(); ++l) {
    const Dense& d = net.layers[l];
    Buffer& h = h_[l];
    h.resize(static_cast<std::size_t>(rows) * static_cast<std::size_t>(d.out));
    MMat y(h.data(), rows, d.out);
    y.noalias() = CMat(in, rows, d.in) * CMat(params + d.w, d.out, d.in).transpose();
    y.rowwise() += CRow(params + d.b, d.out);
    if (l + 1 < net.layers.size()) activate(h, net.activation, net.slope);
    in = h.data();
  }
  return h_.back().data();
}

void MlpPass::backward(const Net& net, const float* params, const float* dy, float* grad, float* dx, int dx_first,
                       int dx_cols) {
  const float* d = dy;
  for (std::size_t l = net.layers.size(); l-- > 0;) {
    const Dense& L = net.layers[l];
    const float* in = l == 0 ? x_ : h_[l - 1].data();
    const CMat dz(d, rows_, L.out);
    if (grad != nullptr) {
      MMat(grad + L.w, L.out, L.in).noalias() = dz.transpose() * CMat(in, rows_, L.in);
      MRow(grad + L.b, L.out) = dz.colwise().sum();
    }
    if (l > 0) {
      d_prev_.resize(static_cast<std::size_t>(rows_) * static_cast<std::size_t>(L.in));
      MMat(d_prev_.data(), rows_, L.in).noalias() = dz * CMat(params + L.w, L.out, L.in);
      activation_grad(d_prev_.data(), h_[l - 1].data(), d_prev_.size(), net.activation, net.slope);
      d_.swap(d_prev_);
      d = d_.data();
    } else if (dx != nullptr) {
      const Strided w(params + L.w + dx_first, L.out, dx_cols, Eigen::OuterStride<>(L.in));
      MMat(dx, rows_, dx_cols).noalias() = dz * w;
    }
  }
}

// ---------------------------------------------------------------- Td3Passes

Td3Passes::Td3Passes(Td3Shape shape) : s_(std::move(shape)), critic_pass_(s_.critics.size()) {}

CriticStats Td3Passes::critic(const float* online, const float* targets, const ContinuousBatch& b, const float* noise,
                              float* grad) {
  const int B = static_cast<int>(b.size), D = s_.obs_dim, K = s_.num_ratios, N = s_.num_phases;
  const int A = K + 2 * N, X = D + A;
  const auto rows = static_cast<std::size_t>(B), cols = static_cast<std::size_t>(X);
  x_.resize(rows * cols);
  y_.resize(rows);

  // Clipped double-Q target with target-policy smoothing (eq. 31). The
  // angle atan2(s, c) + e enters as its cos and sin, computed without the
  // atan2 as the rotation of (c, s) / |(c, s)| by e; the noise's cos and sin
  // are Eigen's vectorised ones.
  in_.assign(b.next_obs.begin(), b.next_obs.end());
  const float* out2 = actor_pass_.forward(s_.actor, targets, in_.data(), B);
  const auto scale = static_cast<float>(s_.target_noise);
  const auto lo = static_cast<float>(-s_.target_noise_clip), hi = static_cast<float>(s_.target_noise_clip);
  const auto eps = [&](int i, int j) { return std::clamp(noise[i * (K + N) + j] * scale, lo, hi); };
  const auto phases = static_cast<std::size_t>(B) * static_cast<std::size_t>(N);
  angle_.resize(phases);
  cos_.resize(phases);
  sin_.resize(phases);
  if (noise != nullptr) {
    for (int i = 0; i < B; ++i)
      for (int n = 0; n < N; ++n) angle_[static_cast<std::size_t>(i * N + n)] = eps(i, K + n);
    sincos(angle_.data(), phases, cos_.data(), sin_.data());
  } else {
    std::fill(cos_.begin(), cos_.end(), 1.0f);
    std::fill(sin_.begin(), sin_.end(), 0.0f);
  }
  for (int i = 0; i < B; ++i) {
    const float* o = out2 + static_cast<std::ptrdiff_t>(i) * A;
    float* x = x_.data() + static_cast<std::ptrdiff_t>(i) * X;
    std::copy_n(b.next_obs.data() + static_cast<std::ptrdiff_t>(i) * D, D, x);
    for (int k = 0; k < K; ++k) x[D + k] = centred(sigmoidf(noise != nullptr ? o[k] + eps(i, k) : o[k]));
    const float* ce = cos_.data() + static_cast<std::ptrdiff_t>(i) * N;
    const float* se = sin_.data() + static_cast<std::ptrdiff_t>(i) * N;
    for (int n = 0; n < N; ++n) {
      const float sn = o[K + n], cs = o[K + N + n];
      const float r2 = sn * sn + cs * cs;
      if (r2 > 0.0f && std::isfinite(r2)) {
        const float inv = 1.0f / std::sqrt(r2);
        x[D + K + n] = (cs * ce[n] - sn * se[n]) * inv;
        x[D + K + N + n] = (sn * ce[n] + cs * se[n]) * inv;
      } else {  // atan2's conventions at 0 and infinity
        const float angle = std::atan2(sn, cs) + (noise != nullptr ? eps(i, K + n) : 0.0f);
        x[D + K + n] = std::cos(angle);
        x[D + K + N + n] = std::sin(angle);
      }
    }
  }
  Buffer& q2 = dq_;  // scratch until the online critics run
  q2.assign(rows, 0.0f);
  for (std::size_t c = 0; c < s_.critics.size(); ++c) {
    const float* q = critic_pass_[c].forward(s_.critics[c], targets, x_.data(), B);
    for (std::size_t i = 0; i < rows; ++i) q2[i] = c == 0 ? q[i] : std::min(q2[i], q[i]);
  }
  const auto gamma = static_cast<float>(s_.gamma);
  for (std::size_t i = 0; i < rows; ++i) y_[i] = b.reward[i] + gamma * (1.0f - b.done[i]) * q2[i];

  // The critics on the stored transitions: [obs, 2 ratios - 1, cos, sin].
  for (int i = 0; i < B; ++i)
    std::copy_n(b.action.data() + static_cast<std::ptrdiff_t>(i) * (K + N) + K, N,
                angle_.data() + static_cast<std::ptrdiff_t>(i) * N);
  sincos(angle_.data(), phases, cos_.data(), sin_.data());
  for (int i = 0; i < B; ++i) {
    const float* a = b.action.data() + static_cast<std::ptrdiff_t>(i) * (K + N);
    float* x = x_.data() + static_cast<std::ptrdiff_t>(i) * X;
    std::copy_n(b.obs.data() + static_cast<std::ptrdiff_t>(i) * D, D, x);
    for (int k = 0; k < K; ++k) x[D + k] = centred(a[k]);
    std::copy_n(cos_.data() + static_cast<std::ptrdiff_t>(i) * N, N, x + D + K);
    std::copy_n(sin_.data() + static_cast<std::ptrdiff_t>(i) * N, N, x + D + K + N);
  }
  CriticStats st;
  st.target_mean = mean(y_);
  const float norm = 2.0f / static_cast<float>(B);  // d mean((q - y)^2) / dq
  for (std::size_t c = 0; c < s_.critics.size(); ++c) {
    const float* q = critic_pass_[c].forward(s_.critics[c], online, x_.data(), B);
    double se = 0.0, qs = 0.0;
    dq_.resize(rows);
    for (std::size_t i = 0; i < rows; ++i) {
      const float e = q[i] - y_[i];
      se += static_cast<double>(e) * e;
      qs += q[i];
      dq_[i] = norm * e;
    }
    st.loss += se / static_cast<double>(B);
    if (c == 0) st.q_mean = qs / static_cast<double>(B);
    critic_pass_[c].backward(s_.critics[c], online, dq_.data(), grad);
  }
  return st;
}

double Td3Passes::actor(const float* online, const float* obs, int B, float* grad) {
  const int D = s_.obs_dim, K = s_.num_ratios, N = s_.num_phases, A = K + 2 * N, X = D + A;
  const auto rows = static_cast<std::size_t>(B);
  x_.resize(rows * static_cast<std::size_t>(X));

  // Features [2 sigmoid(logits) - 1, cos, sin] with (cos, sin) = (c, s) /
  // |(s, c)|, the actor's (sin, cos) pairs normalised.
  in_.assign(obs, obs + rows * static_cast<std::size_t>(D));
  const float* out = actor_pass_.forward(s_.actor, online, in_.data(), B);
  const bool penalty = s_.phase_norm_penalty > 0.0 && N > 0;
  double pen_sum = 0.0;
  for (int i = 0; i < B; ++i) {
    const float* o = out + static_cast<std::ptrdiff_t>(i) * A;
    float* x = x_.data() + static_cast<std::ptrdiff_t>(i) * X;
    std::copy_n(obs + static_cast<std::ptrdiff_t>(i) * D, D, x);
    for (int k = 0; k < K; ++k) x[D + k] = centred(sigmoidf(o[k]));
    for (int n = 0; n < N; ++n) {
      const float sn = o[K + n], cs = o[K + N + n];
      const float norm2 = sn * sn + cs * cs;
      const float inv = 1.0f / std::sqrt(norm2 + 1e-8f);
      x[D + K + n] = cs * inv;
      x[D + K + N + n] = sn * inv;
      if (penalty) pen_sum += static_cast<double>(norm2 - 1.0f) * (norm2 - 1.0f);
    }
  }
  const float* q = critic_pass_[0].forward(s_.critics[0], online, x_.data(), B);
  double loss = 0.0;
  for (std::size_t i = 0; i < rows; ++i) loss -= q[i];
  loss /= static_cast<double>(B);
  if (penalty) loss += s_.phase_norm_penalty * pen_sum / (static_cast<double>(B) * N);

  // d loss / d features through critic 1 (its weights take no gradient).
  dq_.assign(rows, -1.0f / static_cast<float>(B));
  dfeat_.resize(rows * static_cast<std::size_t>(A));
  critic_pass_[0].backward(s_.critics[0], online, dq_.data(), nullptr, dfeat_.data(), D, A);

  // ... and through the squashing to the actor's outputs.
  dout_.resize(rows * static_cast<std::size_t>(A));
  const float pen_scale =
      penalty ? static_cast<float>(s_.phase_norm_penalty) * (2.0f / static_cast<float>(static_cast<std::int64_t>(B) * N))
              : 0.0f;
  for (int i = 0; i < B; ++i) {
    const std::ptrdiff_t r = static_cast<std::ptrdiff_t>(i) * A;
    const float* o = out + r;
    const float* df = dfeat_.data() + r;
    float* g = dout_.data() + r;
    for (int k = 0; k < K; ++k) {
      const float y = sigmoidf(o[k]);
      g[k] = 2.0f * df[k] * (1.0f - y) * y;
    }
    for (int n = 0; n < N; ++n) {
      const float sn = o[K + n], cs = o[K + N + n];
      const float norm2 = sn * sn + cs * cs;
      const float inv = 1.0f / std::sqrt(norm2 + 1e-8f);
      const float d_cos = df[K + n], d_sin = df[K + N + n];
      const float d_inv = d_cos * cs + d_sin * sn;
      const float d_norm2 = -0.5f * d_inv * inv * inv * inv + pen_scale * (norm2 - 1.0f);
      g[K + n] = d_sin * inv + 2.0f * sn * d_norm2;
      g[K + N + n] = d_cos * inv + 2.0f * cs * d_norm2;
    }
  }
  actor_pass_.backward(s_.actor, online, dout_.data(), grad);
  return loss;
}

// ------------------------------------------------ optimiser and target loops

// Eigen array expressions: vectorised, sqrt included (a plain loop's
// std::sqrt keeps errno and stays scalar).
using CArr = Eigen::Map<const Eigen::ArrayXf>;
using MArr = Eigen::Map<Eigen::ArrayXf>;

double sum_squares(const float* g, std::size_t n) {
  return CArr(g, static_cast<Eigen::Index>(n)).cast<double>().square().sum();
}

void adam(float* param, const float* grad, float* m, float* v, std::size_t n, const AdamHyper& h, std::int64_t step,
          float grad_scale) {
  const double bc1 = 1.0 - std::pow(h.beta1, static_cast<double>(step));
  const double bc2 = 1.0 - std::pow(h.beta2, static_cast<double>(step));
  const auto b1 = static_cast<float>(h.beta1), a1 = static_cast<float>(1.0 - h.beta1);
  const auto b2 = static_cast<float>(h.beta2), a2 = static_cast<float>(1.0 - h.beta2);
  const auto sqrt_bc2 = static_cast<float>(std::sqrt(bc2)), eps = static_cast<float>(h.eps);
  const auto step_size = static_cast<float>(-(h.lr / bc1));
  const auto len = static_cast<Eigen::Index>(n);
  const CArr g(grad, len);
  MArr mm(m, len), vv(v, len);
  mm = mm * b1 + a1 * (g * grad_scale);
  vv = vv * b2 + a2 * (g * grad_scale).square();
  MArr(param, len) += step_size * (mm / (vv.sqrt() / sqrt_bc2 + eps));
}

void polyak(const float* src, float* dst, std::size_t n, double tau) {
  const auto keep = static_cast<float>(1.0 - tau), take = static_cast<float>(tau);
  const auto len = static_cast<Eigen::Index>(n);
  MArr d(dst, len);
  d = d * keep + take * CArr(src, len);
}

}  // namespace airs::learn::manual
