// Policy inference without LibTorch: the networks the agents act with,
// evaluated with Eigen from the weights the learner publishes (format
// "airs-policy/2", tensors::kPolicyFormat). An agent that links only this
// stays small (no LibTorch in its address space) and selects an action in
// microseconds.
//
// Format airs-policy/2: a safetensors file (airs/tensors/safetensors.hpp)
// holding F32 tensors layers.I.weight [out, in] (row-major, as
// torch::nn::Linear stores them) and layers.I.bias [out] for I = 0 .. L-1
// (1 <= L <= 64, each layer's in the previous layer's out), an encoder's
// input normaliser normaliser.mean and normaliser.scale [in] (x' = (x -
// mean) / scale; absent: none), and the metadata (all strings): format
// "airs-policy/2"; kind actor, encoder, q or branching_q; activation relu or
// leaky_relu after every hidden layer; leaky_slope (a decimal that reads back
// to the same double); activate_output true or false; an actor's ratios (K)
// and phases (N, its outputs K + 2N: ratio logits, phase sines, phase
// cosines); an encoder's latent (its outputs: latent means, then
// log-variances); a branching Q-network's nx, ny and nz (its outputs V, A_x,
// A_y, A_z). Nothing else.
//
// The output heads repeat rl_td3.cpp's: ratio = sigmoid(logit + noise), phase =
// atan2(sin, cos) + noise wrapped to [0, 2 pi); the encoder's latent mean is
// the first half of its output; a Q-network's action is the argmax, a
// branching Q-network's (DqnActionSpace::kBranching) the per-axis argmax.
//
// Objects are immutable after parse and safe to share between threads.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "airs/learn/rl.hpp"
#include "airs/tensors/policy_format.hpp"

namespace airs::learn {

enum class NetKind : std::uint32_t { kActor = 1, kEncoder = 2, kQ = 3, kBranchingQ = 4 };

struct DenseLayer {
  Eigen::MatrixXf w;  // out x in
  Eigen::VectorXf b;  // out
};

struct DenseNet {
  NetKind kind = NetKind::kActor;
  Activation activation = Activation::kLeakyReLU;
  double leaky_slope = 0.01;
  bool activate_output = false;
  std::uint32_t k = 0, n = 0;  // actor: K ratios, N phases; encoder: n latent; branching q: nx, ny
  std::vector<DenseLayer> layers;
  Eigen::VectorXf in_mean, in_scale;  // encoder normaliser (empty: none)

  int in_dim() const { return layers.empty() ? 0 : static_cast<int>(layers.front().w.cols()); }
  int out_dim() const { return layers.empty() ? 0 : static_cast<int>(layers.back().w.rows()); }
  // Throws std::invalid_argument for a wrong input size.
  Eigen::VectorXf forward(const Eigen::VectorXf& x) const;
};

// Serialises / parses airs-policy/2. parse throws ModelFormatError naming the
// problem (not safetensors, another format label, a tensor or metadata entry
// missing or unknown, shapes that do not chain, non-finite values).
std::string serialise(const DenseNet& net);
DenseNet parse_dense_net(const std::string& blob);

// The actor's action for `obs`; with `normal`, adds explore_ratio /
// explore_phase times its draws (K then N of them) before the squashing.
ContinuousAction actor_act(const DenseNet& actor, const std::vector<float>& obs, double explore_ratio,
                           double explore_phase, const NormalSource* normal);
// The encoder's latent mean of a raw state.
std::vector<float> encoder_mean(const DenseNet& encoder, const std::vector<float>& state);
// The branching head (DqnActionSpace::kBranching): `out` holds [V, A_x
// (axes[0]), A_y (axes[1]), A_z (axes[2])]. Its greedy grid index
// (iz * ny + iy) * nx + ix from the first maximum of each axis's advantage,
// and the reference it must agree with: Q of every grid index,
// V + sum_d (A_d - mean A_d), in the same order.
int branching_greedy(const float* out, const std::array<int, 3>& axes);
void branching_q_values(const float* out, const std::array<int, 3>& axes, std::vector<float>& q);
// Actions of a Q-network (kQ: its outputs; kBranchingQ: nx ny nz).
int q_actions(const DenseNet& q);
// epsilon-greedy at `step` as Dqn::act: one uniform, if below epsilon a
// second picks a uniform action (of q_actions); otherwise the greedy one
// (argmax of the Q-values, or branching_greedy).
int q_act(const DenseNet& q, const std::vector<float>& obs, const EpsilonSchedule* epsilon, std::uint64_t step,
          const UniformSource& uniform);

}  // namespace airs::learn
