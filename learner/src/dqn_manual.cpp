// The hand-written DQN update (dqn_manual.hpp). Every formula follows
// rl_dqn.cpp's autograd update (Dqn::Impl::q_and_target and update) and the
// derivatives ATen's autograd takes of it.
#include "dqn_manual.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace airs::learn::manual {

namespace {

// Index of the first maximum of n floats (torch.argmax's choice).
int first_max(const float* x, int n) { return static_cast<int>(std::max_element(x, x + n) - x); }

}  // namespace

DqnPasses::DqnPasses(DqnShape shape) : s_(std::move(shape)) {}

void DqnPasses::centre(const float* out, int rows) {
  const int outputs = s_.q.out(), width = adv_width();
  adv_.resize(static_cast<std::size_t>(rows) * static_cast<std::size_t>(width));
  for (int i = 0; i < rows; ++i) {
    const float* o = out + static_cast<std::ptrdiff_t>(i) * outputs + 1;
    float* a = adv_.data() + static_cast<std::ptrdiff_t>(i) * width;
    for (int n : s_.axes) {
      float sum = 0.0f;
      for (int j = 0; j < n; ++j) sum += o[j];
      const float m = sum / static_cast<float>(n);
      for (int j = 0; j < n; ++j) a[j] = o[j] - m;
      o += n;
      a += n;
    }
  }
}

void DqnPasses::next_values(const float* target_out, const float* online_out, int rows) {
  const int outputs = s_.q.out();
  next_.resize(static_cast<std::size_t>(rows));
  if (!s_.branching) {
    for (int i = 0; i < rows; ++i) {
      const float* t = target_out + static_cast<std::ptrdiff_t>(i) * outputs;
      const int a = s_.double_dqn ? first_max(online_out + static_cast<std::ptrdiff_t>(i) * outputs, outputs)
                                  : first_max(t, outputs);
      next_[static_cast<std::size_t>(i)] = t[a];
    }
    return;
  }
  // The online network's centred advantages pick the per-axis actions
  // (double DQN); the target's give the values.
  const int width = adv_width();
  if (s_.double_dqn) {
    centre(online_out, rows);
    adv_online_.swap(adv_);
  }
  centre(target_out, rows);
  for (int i = 0; i < rows; ++i) {
    const float* t = adv_.data() + static_cast<std::ptrdiff_t>(i) * width;
    const float* pick = s_.double_dqn ? adv_online_.data() + static_cast<std::ptrdiff_t>(i) * width : t;
    float q = target_out[static_cast<std::ptrdiff_t>(i) * outputs];  // V
    for (int n : s_.axes) {
      q = q + t[first_max(pick, n)];
      t += n;
      pick += n;
    }
    next_[static_cast<std::size_t>(i)] = q;
  }
}

DqnStats DqnPasses::gradients(const float* online, const float* target, const DiscreteBatch& b, float* grad) {
  const int B = static_cast<int>(b.size), outputs = s_.q.out();
  const auto rows = static_cast<std::size_t>(B);

  // eq. 30's target y = r + gamma (1 - done) max Q_target(s', .), no gradient.
  in_.assign(b.next_obs.begin(), b.next_obs.end());
  const float* online_next = s_.double_dqn ? online_pass_.forward(s_.q, online, in_.data(), B) : nullptr;
  const float* target_next = target_pass_.forward(s_.q, target, in_.data(), B);
  next_values(target_next, online_next, B);
  const auto gamma = static_cast<float>(s_.gamma);
  y_.resize(rows);
  for (std::size_t i = 0; i < rows; ++i) y_[i] = b.reward[i] + gamma * (1.0f - b.done[i]) * next_[i];

  // Q(s, a) of the stored actions.
  in_.assign(b.obs.begin(), b.obs.end());
  const float* out = online_pass_.forward(s_.q, online, in_.data(), B);
  const int width = adv_width();
  if (s_.branching) centre(out, B);
  choice_.resize(rows * (s_.branching ? 3 : 1));
  Buffer& qa = next_;  // the next-state values are folded into y_
  for (int i = 0; i < B; ++i) {
    const std::int64_t g = b.action[static_cast<std::size_t>(i)];
    if (!s_.branching) {
      choice_[static_cast<std::size_t>(i)] = static_cast<int>(g);
      qa[static_cast<std::size_t>(i)] = out[static_cast<std::ptrdiff_t>(i) * outputs + g];
      continue;
    }
    const std::array<int, 3> idx{static_cast<int>(g % s_.axes[0]), static_cast<int>((g / s_.axes[0]) % s_.axes[1]),
                                 static_cast<int>(g / (static_cast<std::int64_t>(s_.axes[0]) * s_.axes[1]))};
    const float* a = adv_.data() + static_cast<std::ptrdiff_t>(i) * width;
    float q = out[static_cast<std::ptrdiff_t>(i) * outputs];
    for (std::size_t d = 0; d < 3; ++d) {
      q = q + a[idx[d]];
      a += s_.axes[d];
      choice_[static_cast<std::size_t>(i) * 3 + d] = idx[d];
    }
    qa[static_cast<std::size_t>(i)] = q;
  }

  // The loss and its derivative by Q(s, a): mean over the batch of the
  // Huber (or squared) error of diff = Q(s, a) - y.
  DqnStats st;
  st.q_mean = mean(qa);
  st.target_mean = mean(y_);
  const auto delta = static_cast<float>(s_.huber_delta);
  const float inv_b = 1.0f / static_cast<float>(B);
  double loss = 0.0;
  dout_.assign(rows * static_cast<std::size_t>(outputs), 0.0f);
  for (int i = 0; i < B; ++i) {
    const float diff = qa[static_cast<std::size_t>(i)] - y_[static_cast<std::size_t>(i)];
    float dq;
    if (!s_.huber) {
      loss += static_cast<double>(diff) * diff;
      dq = 2.0f * diff * inv_b;
    } else if (std::abs(diff) <= delta) {
      loss += 0.5 * static_cast<double>(diff) * diff;
      dq = diff * inv_b;
    } else {
      loss += static_cast<double>(delta) * (std::abs(diff) - 0.5 * delta);
      dq = (diff > 0.0f ? delta : -delta) * inv_b;
    }
    float* d = dout_.data() + static_cast<std::ptrdiff_t>(i) * outputs;
    if (!s_.branching) {
      d[choice_[static_cast<std::size_t>(i)]] = dq;
      continue;
    }
    // Q = V + sum_d (A_d[a_d] - mean A_d): dV = dq, dA_d[j] = dq ([j = a_d] - 1 / n_d).
    d[0] = dq;
    float* da = d + 1;
    for (std::size_t ax = 0; ax < 3; ++ax) {
      const int n = s_.axes[ax];
      const float share = dq / static_cast<float>(n);
      for (int j = 0; j < n; ++j) da[j] = -share;
      da[choice_[static_cast<std::size_t>(i) * 3 + ax]] += dq;
      da += n;
    }
  }
  st.loss = loss / static_cast<double>(B);
  online_pass_.backward(s_.q, online, dout_.data(), grad);
  return st;
}

}  // namespace airs::learn::manual
