// The hand-written VAE update (vae_manual.hpp). Every formula follows
// rl_dqn.cpp's autograd update (Vae::Impl::posterior and terms) and the
// derivatives ATen's autograd takes of it; scalar constants are rounded to
// float where ATen rounds them.
#include "vae_manual.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace airs::learn::manual {

VaePasses::VaePasses(VaeShape shape) : s_(std::move(shape)) {}

VaeTerms VaePasses::gradients(const float* params, const float* x, int B, const float* eps, float* grad) {
  const int D = s_.input_dim, L = s_.latent_dim;
  const auto rows = static_cast<std::size_t>(B);
  const auto latent = rows * static_cast<std::size_t>(L), inputs = rows * static_cast<std::size_t>(D);

  // The posterior [mu | logvar] and the sample z = mu + exp(logvar / 2) eps.
  in_.assign(x, x + inputs);
  const float* post = encoder_pass_.forward(s_.encoder, params, in_.data(), B);
  z_.resize(latent);
  std_.resize(latent);
  double kl = 0.0;
  for (int i = 0; i < B; ++i) {
    const float* mu = post + static_cast<std::ptrdiff_t>(i) * 2 * L;
    float kl_row = 0.0f;
    for (int l = 0; l < L; ++l) {
      const auto j = static_cast<std::size_t>(i) * static_cast<std::size_t>(L) + static_cast<std::size_t>(l);
      const float lv = std::clamp(mu[L + l], -20.0f, 20.0f);
      const float sd = std::exp(0.5f * lv);
      std_[j] = sd;
      z_[j] = mu[l] + sd * eps[j];
      kl_row += 1.0f + lv - mu[l] * mu[l] - std::exp(lv);
    }
    kl += -0.5 * static_cast<double>(kl_row);
  }
  kl /= static_cast<double>(B);

  // Reconstruction: d (0.5 mean_i sum_d (xhat - x)^2) / d xhat = (0.5 / B) 2 (xhat - x).
  const float* xh = decoder_pass_.forward(s_.decoder, params, z_.data(), B);
  dout_.resize(inputs);
  const float half_over_b = 0.5f / static_cast<float>(B);
  double recon = 0.0;
  for (std::size_t k = 0; k < inputs; ++k) {
    const float diff = xh[k] - in_[k];
    recon += static_cast<double>(diff) * diff;
    dout_[k] = half_over_b * (2.0f * diff);
  }
  recon /= static_cast<double>(B);
  dz_.resize(latent);
  decoder_pass_.backward(s_.decoder, params, dout_.data(), grad, dz_.data(), 0, L);

  // Through the sample and the KL term to [mu | logvar]: with
  // g = -0.5 beta / B, the KL's d / d mu = -2 g mu and d / d logvar =
  // g (1 - exp(logvar)); the sample's d / d mu = dz and d / d logvar =
  // 0.5 dz eps exp(logvar / 2). The clamp passes the gradient on [-20, 20].
  const float g = static_cast<float>(-0.5 * s_.beta) / static_cast<float>(B);
  dpost_.resize(rows * 2 * static_cast<std::size_t>(L));
  for (int i = 0; i < B; ++i) {
    const float* mu = post + static_cast<std::ptrdiff_t>(i) * 2 * L;
    float* d = dpost_.data() + static_cast<std::ptrdiff_t>(i) * 2 * L;
    for (int l = 0; l < L; ++l) {
      const auto j = static_cast<std::size_t>(i) * static_cast<std::size_t>(L) + static_cast<std::size_t>(l);
      const float raw = mu[L + l];
      const float lv = std::clamp(raw, -20.0f, 20.0f);
      d[l] = dz_[j] + -g * (2.0f * mu[l]);
      const float dlv = 0.5f * (dz_[j] * eps[j] * std_[j]) + (g - g * std::exp(lv));
      d[L + l] = raw >= -20.0f && raw <= 20.0f ? dlv : 0.0f;
    }
  }
  encoder_pass_.backward(s_.encoder, params, dpost_.data(), grad);

  VaeTerms t;
  t.recon_sum = recon;
  t.kl = kl;
  t.loss = 0.5 * recon + s_.beta * kl;
  return t;
}

}  // namespace airs::learn::manual
