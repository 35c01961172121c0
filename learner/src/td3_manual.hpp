// The TD3 / DDPG update written out by hand (UpdateImpl::kManual, rl.hpp):
// forward and backward passes of the actor and critics, the clipped
// double-Q target with target-policy smoothing (eq. 31), the deterministic
// policy gradient through critic 1 (eq. 32), and Adam, gradient clipping and
// the soft target update as one loop each over a flat float buffer.
//
// It computes what rl_td3.cpp's autograd update computes, in the same order, on
// the same flat buffers (ParamSet, param_set.hpp): parameters, gradients and
// Adam moments stay where the autograd version keeps them, so save, load,
// weights() and the exported actor do not depend on the implementation. The
// matrix products are Eigen's; float rounding differs from ATen's, so the
// results agree within a tolerance, not bit for bit
// (tests/learning/test_update_impl.cpp).
//
// LibTorch-free (Eigen only). The caller owns every buffer; a Td3Passes owns
// its scratch. Not thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <vector>

#include "airs/learn/rl.hpp"

namespace airs::learn::manual {

// Scratch floats on a 64-byte boundary, as LibTorch allocates. Eigen's
// vectorised loops run scalar up to the first aligned element, and a scalar
// sin or fused multiply-add rounds differently from the packet one: with a
// fixed alignment the same elements take the same path in every run.
template <typename T>
struct Aligned64 {
  using value_type = T;
  Aligned64() = default;
  template <typename U>
  Aligned64(const Aligned64<U>&) noexcept {}  // NOLINT(google-explicit-constructor): allocator rebinding
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t{64})); }
  void deallocate(T* p, std::size_t) noexcept { ::operator delete(p, std::align_val_t{64}); }
  template <typename U>
  bool operator==(const Aligned64<U>&) const noexcept { return true; }
  template <typename U>
  bool operator!=(const Aligned64<U>&) const noexcept { return false; }
};
using Buffer = std::vector<float, Aligned64<float>>;

// One Linear layer: y = x W^T + b, W out x in, row-major, at float offsets
// `w` and `b` of a network set's buffers (its parameters, its gradients).
struct Dense {
  int in = 0, out = 0;
  std::int64_t w = 0, b = 0;
};

// An MLP of rl_common.cpp's MlpImpl: the activation after every layer but the last.
struct Net {
  std::vector<Dense> layers;
  Activation activation = Activation::kLeakyReLU;
  float slope = 0.01f;  // LeakyReLU negative slope (kReLU: 0)
  int in() const { return layers.front().in; }
  int out() const { return layers.back().out; }
};

// Activations of one pass of a Net over a batch, kept for its backward pass.
class MlpPass {
 public:
  // Runs `net` (parameters in `params`) on `rows` rows of x (rows x in,
  // row-major, 64-byte aligned; read again by backward, so it must outlive
  // it). Returns the output, rows x out, valid until the next forward.
  const float* forward(const Net& net, const float* params, const float* x, int rows);
  // Back-propagates dy (rows x out, the loss gradient of the last forward's
  // output). With `grad`, writes the weight and bias gradients
  // at the layers' offsets (replacing what was there). With `dx`, writes the
  // input gradient of columns [dx_first, dx_first + dx_cols) (rows x dx_cols).
  void backward(const Net& net, const float* params, const float* dy, float* grad, float* dx = nullptr, int dx_first = 0,
                int dx_cols = 0);

 private:
  const float* x_ = nullptr;
  int rows_ = 0;
  std::vector<Buffer> h_;  // per layer: activation (the last: the output)
  Buffer d_, d_prev_;      // back-propagated gradients
};

// What the TD3 update needs beyond the networks' shapes.
struct Td3Shape {
  int obs_dim = 0, num_ratios = 0, num_phases = 0;  // D, K, N_A
  Net actor;                                        // D -> [logits K | sin N_A | cos N_A]
  std::vector<Net> critics;                         // one (DDPG) or two; D + K + 2 N_A -> 1
  double gamma = 0.9;
  double target_noise = 0.0, target_noise_clip = 0.0;
  double phase_norm_penalty = 0.0;
};

struct CriticStats {
  double loss = 0.0;  // sum over the critics of the mean squared TD error
  double q_mean = 0.0, target_mean = 0.0;
};

// The loss gradients of one update, written into a gradient buffer laid out
// as the parameter buffers (offsets of the Dense layers).
class Td3Passes {
 public:
  explicit Td3Passes(Td3Shape shape);

  // Critic step gradients (eq. 31): the target from the target networks
  // (`targets`) on next_obs with smoothing noise `noise` (rows x (K + N_A),
  // standard normal draws; null when target_noise is 0), then the critics'
  // mean squared errors on obs and action (`online`). Writes the critics'
  // gradients into `grad`. Parameter and gradient buffers start on a
  // 64-byte boundary (Buffer).
  CriticStats critic(const float* online, const float* targets, const ContinuousBatch& b, const float* noise,
                     float* grad);
  // Actor step gradient (eq. 32): minus the mean of critic 1 on obs and the
  // actor's action features, plus the phase-norm penalty. Writes the actor's
  // gradients into `grad`; returns the loss.
  double actor(const float* online, const float* obs, int rows, float* grad);

 private:
  Td3Shape s_;
  MlpPass actor_pass_;
  std::vector<MlpPass> critic_pass_;
  Buffer in_, x_, y_, dq_, dfeat_, dout_, angle_, cos_, sin_;
};

// Sum of squares of n floats (for the gradient-norm clip), in double.
double sum_squares(const float* g, std::size_t n);

// Mean of a buffer's floats, summed in double (the metrics' means).
double mean(const Buffer& v);

// torch::optim::Adam's step (no weight decay) on n floats, with the
// gradient scaled by `grad_scale` (the clip factor); `step` counts from 1.
struct AdamHyper {
  double lr = 1e-3, beta1 = 0.9, beta2 = 0.999, eps = 1e-8;
};
void adam(float* param, const float* grad, float* m, float* v, std::size_t n, const AdamHyper& h, std::int64_t step,
          float grad_scale);

// dst <- tau * src + (1 - tau) * dst (eq. 32), as ATen's mul_ then add_.
void polyak(const float* src, float* dst, std::size_t n, double tau);

}  // namespace airs::learn::manual
