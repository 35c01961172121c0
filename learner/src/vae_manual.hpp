// The VAE update written out by hand (UpdateImpl::kManual, rl.hpp): the
// encoder's posterior [mu | log sigma^2] with the log-variance clamped to
// [-20, 20], the reparameterised sample z = mu + exp(logvar / 2) eps, the
// decoder, the negative ELBO of eq. 33 (half the summed squared
// reconstruction error plus beta times the KL divergence to N(0, I), both
// averaged over the batch) and its gradient through both networks. Adam runs
// as AdamStep::loop_step (param_set.hpp).
//
// It computes what rl_dqn.cpp's autograd update (Vae::Impl::terms) computes,
// in the same order, on the same flat buffer (ParamSet), with the same eps
// drawn by the caller from the same generator, so save, load and the
// exported encoder do not depend on the implementation; the products are
// Eigen's, so results agree with autograd's within a tolerance
// (tests/learning/test_update_impl.cpp).
//
// LibTorch-free (Eigen only). The caller owns the parameter and gradient
// buffers; a VaePasses owns its scratch. Not thread-safe.
#pragma once

#include "td3_manual.hpp"

namespace airs::learn::manual {

struct VaeShape {
  int input_dim = 0, latent_dim = 0;  // S_in, L
  Net encoder;                        // S_in -> [mu L | logvar L]
  Net decoder;                        // L -> S_in
  double beta = 1.0;                  // weight of the KL term
};

// The terms of the loss, as Vae::Impl::Terms (per sample, normalised space).
struct VaeTerms {
  double loss = 0.0;       // 0.5 recon_sum + beta kl
  double recon_sum = 0.0;  // batch mean of sum_d (xhat_d - x_d)^2
  double kl = 0.0;         // batch mean of KL(q(z|x) || N(0, I))
};

class VaePasses {
 public:
  explicit VaePasses(VaeShape shape);

  // The loss gradient of one batch of `rows` normalised states x (rows x
  // S_in, row-major) with reparameterisation draws eps (rows x L, standard
  // normal), at the parameters `params`, written into `grad` (replacing what
  // was there; a buffer of the parameters' layout).
  VaeTerms gradients(const float* params, const float* x, int rows, const float* eps, float* grad);

 private:
  VaeShape s_;
  MlpPass encoder_pass_, decoder_pass_;
  Buffer in_, z_, std_, dout_, dz_, dpost_;
};

}  // namespace airs::learn::manual
