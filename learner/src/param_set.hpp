// Parameters of a set of networks and their Adam optimiser, in one of two
// implementations with bitwise-identical results (UpdateImpl, rl.hpp):
//
// - kReference: every tensor is its own allocation; torch::optim::Adam does
//   ten ATen calls per tensor per step, soft target updates two per tensor.
// - kFlat: the tensors are views of one float buffer (and their gradients
//   views of a second one), each starting on a 64-byte boundary as its own
//   allocation would; Adam, zeroing, clipping and target updates run the same
//   ATen kernels once over the buffer (or a contiguous range of it). The
//   kernels are elementwise, so only the number of dispatcher calls changes:
//   about 8 per optimiser step instead of 10 per tensor.
//
// kManual lays the tensors out as kFlat does; its TD3, DQN and VAE updates
// write the gradients themselves and run clipping and Adam as one loop over
// the range (AdamStep::loop_step, td3_manual.hpp).
//
// Both save and load torch::optim::Adam's archive, so checkpoints do not
// depend on the implementation. Included by rl_td3.cpp and rl_dqn.cpp only (LibTorch).
// Not thread-safe.
#pragma once

#include <ATen/ATen.h>
#include <c10/util/string_utils.h>
#include <torch/nn/utils/clip_grad.h>
#include <torch/optim/adam.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "airs/learn/rl.hpp"
#include "rl_internal.hpp"
#include "td3_manual.hpp"

namespace airs::learn {

class ParamSet {
 public:
  ParamSet() = default;
  // Takes the tensors of `params` (in order); with kFlat moves their values
  // into one buffer and makes each tensor a view of it, and with `grads`
  // gives each a gradient that is a view of a second buffer.
  ParamSet(std::vector<torch::Tensor> params, UpdateImpl impl, bool grads) : params_(std::move(params)), impl_(impl) {
    if (!flat()) return;
    offset_.push_back(0);
    for (const auto& p : params_) offset_.push_back(offset_.back() + (p.numel() + kAlign - 1) / kAlign * kAlign);
    torch::NoGradGuard ng;
    data_ = torch::zeros({offset_.back()});
    if (grads) grad_ = torch::zeros({offset_.back()});
    for (std::size_t i = 0; i < params_.size(); ++i) {
      torch::Tensor& p = params_[i];
      const torch::Tensor view = segment(data_, i);
      view.copy_(p);
      p.set_data(view);
      if (grads) p.mutable_grad() = segment(grad_, i);
    }
  }

  bool flat() const { return impl_ != UpdateImpl::kReference; }  // kFlat or kManual
  const std::vector<torch::Tensor>& params() const { return params_; }
  std::size_t size() const { return params_.size(); }
  // kFlat: tensors [first, last) of a buffer of this set's layout, as one 1-D view.
  torch::Tensor range(const torch::Tensor& buf, std::size_t first, std::size_t last) const {
    return buf.narrow(0, offset_[first], offset_[last] - offset_[first]);
  }
  // Flat: where tensor i starts in a buffer of this set's layout (floats).
  std::int64_t offset(std::size_t i) const { return offset_[i]; }
  const torch::Tensor& data() const { return data_; }
  const torch::Tensor& grad() const { return grad_; }
  // kFlat: tensor i of a buffer of this set's layout, shaped as parameter i.
  torch::Tensor segment(const torch::Tensor& buf, std::size_t i) const {
    return buf.narrow(0, offset_[i], params_[i].numel()).view(params_[i].sizes());
  }

 private:
  static constexpr std::int64_t kAlign = 16;  // floats: 64 bytes, LibTorch's CPU allocation alignment
  std::vector<torch::Tensor> params_;
  UpdateImpl impl_ = UpdateImpl::kReference;
  torch::Tensor data_, grad_;
  std::vector<std::int64_t> offset_;
};

// The MLP `layers` (Linear modules, weight then bias each) whose tensors
// are those of `set` from index `first` on, as a manual::Net over the set's
// flat layout (kManual; its gradients and its targets share the layout).
template <typename Layers>
manual::Net manual_net(const Layers& layers, const ParamSet& set, std::size_t first, Activation act,
                       double leaky_slope) {
  manual::Net n;
  n.activation = act;
  n.slope = act == Activation::kReLU ? 0.0f : static_cast<float>(leaky_slope);
  std::size_t i = first;
  for (const auto& l : layers) {
    manual::Dense d;
    d.in = static_cast<int>(l->weight.size(1));
    d.out = static_cast<int>(l->weight.size(0));
    d.w = set.offset(i++);
    d.b = set.offset(i++);
    n.layers.push_back(d);
  }
  return n;
}

// The gradients of a set's tensors, in order, as one vector (what
// Td3::gradients and Dqn::gradients return).
inline std::vector<float> gradient_values(const ParamSet& set) {
  std::vector<float> out;
  for (const torch::Tensor& p : set.params()) {
    const std::vector<float> g = detail::to_vector(p.grad());
    out.insert(out.end(), g.begin(), g.end());
  }
  return out;
}

// rows x cols standard normal draws from `gen` into `buf`, the values and
// the generator's advance of torch::randn({rows, cols}, gen) (which is
// empty() then normal_()); `buf` is reallocated when its shape changes. For
// the hand-written updates (kManual), which take the draws as floats.
inline const float* standard_normal(torch::Tensor& buf, std::int64_t rows, std::int64_t cols, at::Generator& gen) {
  if (!buf.defined() || buf.size(0) != rows || buf.size(1) != cols) buf = at::empty({rows, cols}, at::kFloat);
  buf.normal_(0.0, 1.0, gen);
  return buf.data_ptr<float>();
}

// dst <- tau * src + (1 - tau) * dst (eq. 32); sets of one layout.
inline void soft_update(const ParamSet& src, ParamSet& dst, double tau) {
  torch::NoGradGuard ng;
  if (src.flat()) {
    dst.data().mul_(1.0 - tau).add_(src.data(), tau);
    return;
  }
  for (std::size_t i = 0; i < src.size(); ++i) dst.params()[i].mul_(1.0 - tau).add_(src.params()[i], tau);
}

inline void hard_copy(const ParamSet& src, ParamSet& dst) {
  torch::NoGradGuard ng;
  if (src.flat()) {
    dst.data().copy_(src.data());
    return;
  }
  for (std::size_t i = 0; i < src.size(); ++i) dst.params()[i].copy_(src.params()[i]);
}

// Adam on tensors [first, last) of a set, with torch::optim::Adam's
// arithmetic (eps 1e-8, betas 0.9 / 0.999, no weight decay).
class AdamStep {
 public:
  AdamStep(const ParamSet& set, std::size_t first, std::size_t last, double lr)
      : set_(&set), first_(first), last_(last), opts_(lr),
        params_(set.params().begin() + static_cast<std::ptrdiff_t>(first),
                set.params().begin() + static_cast<std::ptrdiff_t>(last)) {
    if (!set.flat()) {
      ref_ = std::make_unique<torch::optim::Adam>(params_, opts_);
      return;
    }
    g_ = set.range(set.grad(), first, last);
    p_ = set.range(set.data(), first, last);
    m_ = torch::zeros_like(set.grad());
    v_ = torch::zeros_like(set.grad());
  }

  void zero_grad() {
    if (ref_) {
      ref_->zero_grad();
    } else {
      g_.zero_();
    }
  }

  // Scales the gradients to a total 2-norm of at most max_norm (0: off), as
  // torch::nn::utils::clip_grad_norm_ does (per-tensor norms, then theirs).
  void clip(double max_norm) {
    if (max_norm <= 0.0) return;
    if (ref_) {
      torch::nn::utils::clip_grad_norm_(params_, max_norm);
      return;
    }
    torch::NoGradGuard ng;
    std::vector<torch::Tensor> norms;
    for (std::size_t i = first_; i < last_; ++i) norms.push_back(set_->segment(set_->grad(), i).norm(2.0));
    const torch::Tensor total = norms.size() == 1 ? norms[0] : torch::stack(norms).norm(2.0);
    g_.mul_(torch::clamp(max_norm / (total + 1e-6), c10::nullopt, 1.0));
  }

  void step() {
    if (ref_) {
      ref_->step();
      return;
    }
    torch::NoGradGuard ng;
    ++steps_;
    const double beta1 = std::get<0>(opts_.betas()), beta2 = std::get<1>(opts_.betas());
    const double bias_correction1 = 1 - std::pow(beta1, steps_);
    const double bias_correction2 = 1 - std::pow(beta2, steps_);
    const torch::Tensor m = set_->range(m_, first_, last_), v = set_->range(v_, first_, last_);
    m.mul_(beta1).add_(g_, 1 - beta1);
    v.mul_(beta2).addcmul_(g_, g_, 1 - beta2);
    const torch::Tensor denom = (v.sqrt() / std::sqrt(bias_correction2)).add_(opts_.eps());
    p_.addcdiv_(m, denom, -(opts_.lr() / bias_correction1));
  }

  // The flat layout's clip() and step() as one loop each over the range's
  // floats (td3_manual.hpp): the same arithmetic in another rounding order,
  // on the same moments and step count.
  void loop_step(double max_norm) {
    const std::int64_t first = set_->offset(first_);
    const auto n = static_cast<std::size_t>(set_->offset(last_) - first);
    const float* g = set_->grad().data_ptr<float>() + first;
    float scale = 1.0f;
    if (max_norm > 0.0) {
      const double coef = max_norm / (std::sqrt(manual::sum_squares(g, n)) + 1e-6);
      if (coef < 1.0) scale = static_cast<float>(coef);
    }
    ++steps_;
    manual::AdamHyper h;
    h.lr = opts_.lr();
    h.beta1 = std::get<0>(opts_.betas());
    h.beta2 = std::get<1>(opts_.betas());
    h.eps = opts_.eps();
    manual::adam(set_->data().data_ptr<float>() + first, g, m_.data_ptr<float>() + first, v_.data_ptr<float>() + first,
                 n, h, steps_, scale);
  }

  // torch::optim::Adam's archive (kFlat: through an Adam over the same
  // tensors holding a copy of the moments).
  void save(torch::serialize::OutputArchive& a, const std::string& key) const {
    torch::serialize::OutputArchive sub(a.compilation_unit());
    if (ref_) {
      ref_->save(sub);
    } else {
      torch::optim::Adam holder(params_, opts_);
      if (steps_ > 0) {
        for (std::size_t i = first_; i < last_; ++i) {
          auto st = std::make_unique<torch::optim::AdamParamState>();
          st->step(steps_);
          st->exp_avg(set_->segment(m_, i).clone());
          st->exp_avg_sq(set_->segment(v_, i).clone());
          holder.state()[key_of(set_->params()[i])] = std::move(st);
        }
      }
      holder.save(sub);
    }
    a.write(key, sub);
  }

  // Throws ModelFormatError (kFlat: moments of other shapes or unequal step counts).
  void load(torch::serialize::InputArchive& a, const std::string& key) {
    torch::serialize::InputArchive sub;
    a.read(key, sub);
    if (ref_) {
      ref_->load(sub);
      return;
    }
    torch::optim::Adam holder(params_, opts_);
    holder.load(sub);
    opts_ = static_cast<const torch::optim::AdamOptions&>(holder.param_groups().at(0).options());
    torch::NoGradGuard ng;
    m_.zero_();
    v_.zero_();
    steps_ = 0;
    bool first = true;
    for (std::size_t i = first_; i < last_; ++i) {
      const auto it = holder.state().find(key_of(set_->params()[i]));
      const bool found = it != holder.state().end();
      std::int64_t s = 0;
      if (found) {
        const auto& st = static_cast<const torch::optim::AdamParamState&>(*it->second);
        const torch::Tensor m = set_->segment(m_, i), v = set_->segment(v_, i);
        if (st.exp_avg().sizes() != m.sizes() || st.exp_avg_sq().sizes() != v.sizes())
          throw ModelFormatError(key + ": Adam moments of another shape");
        m.copy_(st.exp_avg());
        v.copy_(st.exp_avg_sq());
        s = st.step();
      }
      if (!first && s != steps_) throw ModelFormatError(key + ": Adam step counts differ between tensors");
      steps_ = s;
      first = false;
    }
  }

 private:
  static std::string key_of(const torch::Tensor& p) { return c10::guts::to_string(p.unsafeGetTensorImpl()); }

  const ParamSet* set_;
  std::size_t first_, last_;
  torch::optim::AdamOptions opts_;
  std::vector<torch::Tensor> params_;
  std::unique_ptr<torch::optim::Adam> ref_;  // kReference
  torch::Tensor p_, g_, m_, v_;              // kFlat: parameter and gradient ranges, moments (whole layout)
  std::int64_t steps_ = 0;
};

}  // namespace airs::learn
