// The multilayer perceptron every network of rl.hpp is built from: Linear
// layers with a hidden activation, a linear output. Includes LibTorch (only
// the rl_*.cpp and other LibTorch TUs include this header). Owned by its holder;
// not thread-safe.
#pragma once

#include <vector>

#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include "airs/learn/rl.hpp"

namespace airs::learn {

struct MlpConfig {
  int in = 1;
  int out = 1;
  std::vector<int> hidden;  // widths of the hidden layers, in order
  Activation activation = Activation::kLeakyReLU;
  double leaky_slope = 0.01;
  // Activation after the output layer too (encoder trunks); default linear.
  bool activate_output = false;
};

class MlpImpl : public torch::nn::Module {
 public:
  explicit MlpImpl(const MlpConfig& cfg);
  torch::Tensor forward(torch::Tensor x);
  const MlpConfig& config() const { return cfg_; }
  const std::vector<torch::nn::Linear>& layers() const { return layers_; }

 private:
  MlpConfig cfg_;
  std::vector<torch::nn::Linear> layers_;
};
TORCH_MODULE(Mlp);

}  // namespace airs::learn
