// policy_export DIR: writes the networks the learner exports (Td3::
// export_actor, Vae::export_encoder with its fitted normaliser, Dqn::
// export_q of the flat and the branching head), the bytes it publishes on
// airs/policy_weights, to DIR/<kind>.safetensors, and beside each
// DIR/<kind>.json: an input and the output of the agents' C++ DenseNet
// (parse_dense_net of the same bytes) on it. policy_numpy_test.py evaluates
// the files with the Python loader of docs/topics.md and compares.
#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "airs/learn/inference.hpp"
#include "airs/learn/rl.hpp"

namespace {

using namespace airs::learn;

void write(const std::string& dir, const std::string& kind, const std::string& blob, std::mt19937& g) {
  std::ofstream(dir + "/" + kind + ".safetensors", std::ios::binary) << blob;
  const DenseNet net = parse_dense_net(blob);
  std::normal_distribution<float> d(0.0f, 2.0f);
  const Eigen::VectorXf x = Eigen::VectorXf::NullaryExpr(net.in_dim(), [&] { return d(g); });
  const Eigen::VectorXf y = net.forward(x);
  const nlohmann::json j = {{"input", std::vector<float>(x.data(), x.data() + x.size())},
                            {"output", std::vector<float>(y.data(), y.data() + y.size())}};
  std::ofstream(dir + "/" + kind + ".json") << j.dump() << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: policy_export DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  std::mt19937 g(11);
  Td3Config tc;
  tc.obs_dim = 10;
  tc.num_ratios = 3;
  tc.num_phases = 8;
  tc.actor_hidden = {32, 32};
  tc.seed = 3;
  write(dir, "actor", Td3(tc).export_actor(), g);

  VaeConfig vc;
  vc.input_dim = 40;
  vc.seed = 5;
  Vae vae(vc);
  std::normal_distribution<float> d(1.0f, 3.0f);
  std::vector<float> data(40 * 128);
  for (float& v : data) v = d(g);
  vae.pretrain(data, 128, 1);  // fits the normaliser, moves the weights
  write(dir, "encoder", vae.export_encoder(), g);

  DqnConfig qc;
  qc.obs_dim = 7;
  qc.num_actions = 30;
  qc.hidden = {16, 16};
  write(dir, "q", Dqn(qc).export_q(), g);
  qc.action_space = DqnActionSpace::kBranching;
  qc.axes = {5, 3, 2};
  write(dir, "branching_q", Dqn(qc).export_q(), g);
  std::printf("policy_export: 4 networks written to %s\n", dir.c_str());
  return 0;
}
