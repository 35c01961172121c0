// Published policies as airs-policy/2 (learner/include/airs/learn/
// inference.hpp): every network kind the learner exports survives a round
// trip bit for bit, the container is plain safetensors with the documented
// names, every malformed policy is refused with ModelFormatError, and both
// agents refuse weights of another format label. No LibTorch.
#include <gtest/gtest.h>

#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "airs/agent/learned_long_policy.hpp"
#include "airs/agent/learned_short_policy.hpp"
#include "airs/env/scenario.hpp"
#include "airs/learn/inference.hpp"
#include "airs/learn/learning.hpp"
#include "airs/tensors/safetensors.hpp"

namespace {

using namespace airs::learn;
using airs::tensors::TensorFile;

DenseNet random_net(NetKind kind, std::vector<int> widths, std::uint32_t k, std::uint32_t n, unsigned seed) {
  std::mt19937 g(seed);
  std::normal_distribution<float> d(0.0f, 0.5f);
  DenseNet net;
  net.kind = kind;
  net.activation = seed % 2 ? Activation::kReLU : Activation::kLeakyReLU;
  net.leaky_slope = 0.1 / 3.0;  // no short decimal: must come back exactly
  net.activate_output = seed % 3 == 0;  // the Q-network's "true"
  net.k = k;
  net.n = n;
  for (std::size_t i = 1; i < widths.size(); ++i) {
    DenseLayer l;
    l.w = Eigen::MatrixXf::NullaryExpr(widths[i], widths[i - 1], [&] { return d(g); });
    l.b = Eigen::VectorXf::NullaryExpr(widths[i], [&] { return d(g); });
    net.layers.push_back(l);
  }
  if (kind == NetKind::kEncoder) {
    net.in_mean = Eigen::VectorXf::NullaryExpr(widths[0], [&] { return d(g); });
    net.in_scale = Eigen::VectorXf::NullaryExpr(widths[0], [&] { return 1.0f + std::abs(d(g)); });
  }
  return net;
}

// One of each kind the learner exports (rl.hpp: export_actor, export_encoder, export_q).
std::vector<DenseNet> every_kind() {
  std::vector<DenseNet> nets = {random_net(NetKind::kActor, {7, 8, 8, 2 + 2 * 3}, 2, 3, 1),
                                random_net(NetKind::kEncoder, {9, 16, 8}, 0, 4, 2),
                                random_net(NetKind::kQ, {5, 6, 30}, 0, 0, 3),
                                random_net(NetKind::kBranchingQ, {5, 6, 1 + 3 + 4 + 2}, 3, 4, 4)};
  DenseNet bare = random_net(NetKind::kEncoder, {9, 8}, 0, 4, 5);  // an encoder without a normaliser
  bare.in_mean.resize(0);
  bare.in_scale.resize(0);
  nets.push_back(bare);
  return nets;
}

void expect_same(const DenseNet& a, const DenseNet& b) {
  EXPECT_EQ(a.kind, b.kind);
  EXPECT_EQ(a.activation, b.activation);
  EXPECT_EQ(a.leaky_slope, b.leaky_slope);
  EXPECT_EQ(a.activate_output, b.activate_output);
  EXPECT_EQ(a.k, b.k);
  EXPECT_EQ(a.n, b.n);
  ASSERT_EQ(a.layers.size(), b.layers.size());
  for (std::size_t i = 0; i < a.layers.size(); ++i) {
    EXPECT_EQ(a.layers[i].w, b.layers[i].w) << "layer " << i;
    EXPECT_EQ(a.layers[i].b, b.layers[i].b) << "layer " << i;
  }
  EXPECT_EQ(a.in_mean, b.in_mean);
  EXPECT_EQ(a.in_scale, b.in_scale);
}

TEST(PolicyFormat, EveryKindRoundTripsBitForBit) {
  for (const DenseNet& net : every_kind()) {
    const std::string blob = serialise(net);
    const DenseNet back = parse_dense_net(blob);
    expect_same(net, back);
    EXPECT_EQ(serialise(back), blob);
    const Eigen::VectorXf x = Eigen::VectorXf::LinSpaced(net.in_dim(), -1.0f, 2.0f);
    EXPECT_EQ(net.forward(x), back.forward(x));
  }
  // A normaliser is a mean and a scale of one size, or neither.
  DenseNet half = every_kind()[1];
  half.in_mean.resize(0);
  EXPECT_THROW(serialise(half), std::invalid_argument);
}

TEST(PolicyFormat, IsPlainSafetensorsWithTheDocumentedNames) {
  const DenseNet enc = every_kind()[1];
  const TensorFile f = airs::tensors::read_safetensors(serialise(enc));
  EXPECT_EQ(f.metadata.at("format"), "airs-policy/2");
  EXPECT_EQ(f.metadata.at("kind"), "encoder");
  EXPECT_EQ(f.metadata.at("latent"), "4");
  EXPECT_EQ(f.metadata.at("activation"), "leaky_relu");
  EXPECT_EQ(f.metadata.at("activate_output"), "false");
  EXPECT_EQ(std::stod(f.metadata.at("leaky_slope")), enc.leaky_slope);
  EXPECT_EQ(f.tensors.size(), 6u);
  EXPECT_EQ(f.tensors.at("layers.0.weight").shape, (std::vector<std::uint64_t>{16, 9}));
  EXPECT_EQ(f.tensors.at("layers.1.bias").shape, (std::vector<std::uint64_t>{8}));
  // Row-major: element (0, 1) is the second float.
  EXPECT_EQ(airs::tensors::f32_values(f.tensors.at("layers.0.weight"))[1], enc.layers[0].w(0, 1));
  EXPECT_EQ(airs::tensors::f32_values(f.tensors.at("normaliser.scale"))[3], enc.in_scale[3]);
  const TensorFile b = airs::tensors::read_safetensors(serialise(every_kind()[3]));
  EXPECT_EQ(b.metadata.at("kind"), "branching_q");
  EXPECT_EQ(b.metadata.at("nx") + b.metadata.at("ny") + b.metadata.at("nz"), "342");
}

// The actor's file with one change.
std::string edited(const std::function<void(TensorFile&)>& change) {
  TensorFile f = airs::tensors::read_safetensors(serialise(every_kind()[0]));
  change(f);
  return airs::tensors::write_safetensors(f);
}

TEST(PolicyFormat, MalformedPoliciesAreRefused) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "safetensors"},
      {std::string("AMLP\x01\0\0\0\x01\0\0\0\0\0\0\0", 16), "safetensors"},  // an airs-mlp/1 blob's start
      {edited([](TensorFile& f) { f.metadata["format"] = "airs-mlp/1"; }), "the format label is 'airs-mlp/1'"},
      {edited([](TensorFile& f) { f.metadata.erase("format"); }), "no metadata 'format'"},
      {edited([](TensorFile& f) { f.metadata["kind"] = "critic"; }), "'kind' is 'critic'"},
      {edited([](TensorFile& f) { f.metadata["activation"] = "tanh"; }), "'activation' is 'tanh'"},
      {edited([](TensorFile& f) { f.metadata["leaky_slope"] = "0.01x"; }), "not a finite number"},
      {edited([](TensorFile& f) { f.metadata["leaky_slope"] = "nan"; }), "not a finite number"},
      {edited([](TensorFile& f) { f.metadata["leaky_slope"] = "0x1p-7"; }), "not a finite number"},  // strtod's hex
      {edited([](TensorFile& f) { f.metadata["leaky_slope"] = " 0.01"; }), "not a finite number"},
      {edited([](TensorFile& f) { f.metadata["activate_output"] = "1"; }), "'activate_output' is '1'"},
      {edited([](TensorFile& f) { f.metadata["ratios"] = "-2"; }), "not a count"},
      {edited([](TensorFile& f) { f.metadata["ratios"] = "3"; }), "actor output is not K + 2N"},
      {edited([](TensorFile& f) { f.metadata["latent"] = "4"; }), "unknown metadata 'latent'"},
      {edited([](TensorFile& f) { f.tensors.erase("layers.1.bias"); }), "no tensor 'layers.1.bias'"},
      {edited([](TensorFile& f) { f.tensors.erase("layers.0.weight"); }), "no tensor 'layers.0.weight'"},
      {edited([](TensorFile& f) { f.tensors["extra"] = f.tensors["layers.0.bias"]; }), "unknown tensor 'extra'"},
      {edited([](TensorFile& f) { f.tensors["layers.4.weight"] = f.tensors["layers.0.weight"]; }), "unknown tensor"},
      {edited([](TensorFile& f) { std::swap(f.tensors["layers.0.weight"], f.tensors["layers.2.weight"]); }), "do not chain"},
      {edited([](TensorFile& f) {
         const float v[3] = {0.0f, 0.0f, 0.0f};
         f.tensors["layers.0.bias"] = airs::tensors::f32_tensor({3}, v);
       }),
       "bias of layer 0"},
      {edited([](TensorFile& f) { f.tensors["layers.0.bias"].shape = {1, 8}; }), "2 dimensions"},
      {edited([](TensorFile& f) {
         const std::vector<float> v(8, std::numeric_limits<float>::quiet_NaN());
         f.tensors["layers.1.bias"] = airs::tensors::f32_tensor({8}, v.data());
       }),
       "non-finite value in 'layers.1.bias'"},
      {edited([](TensorFile& f) {
         auto& t = f.tensors["layers.1.bias"];
         t.dtype = airs::tensors::Dtype::kF64;
         t.shape = {4};
       }),
       "is not F32"},
  };
  for (const auto& [blob, message] : cases) {
    try {
      parse_dense_net(blob);
      ADD_FAILURE() << message << ": accepted";
    } catch (const ModelFormatError& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  }
  DenseNet enc = every_kind()[1];
  enc.in_scale[2] = 0.0f;
  EXPECT_THROW(parse_dense_net(serialise(enc)), ModelFormatError);
  const std::string br = serialise(every_kind()[3]);
  TensorFile f = airs::tensors::read_safetensors(br);
  f.metadata["nz"] = "3";  // 1 + 3 + 4 + 3 is not its 10 outputs
  EXPECT_THROW(parse_dense_net(airs::tensors::write_safetensors(f)), ModelFormatError);
}

// The agents' scenario: K = 2, M = 4, N_A = 4.
struct Agents : ::testing::Test {
  Agents() : sc(config()), cfg(parse_learning_config(YAML::Load("{exploration_states: 64}"), sc)) {}
  static airs::env::ScenarioConfig config() {
    airs::env::ScenarioConfig c;
    c.num_ues = 2;
    c.ap_antennas = 4;
    c.airs_elements = 4;
    c.dirs_elements = 16;
    return c;
  }
  airs::env::Scenario sc;
  LearningConfig cfg;
};

std::string relabelled(const std::string& blob, const std::string& label) {
  TensorFile f = airs::tensors::read_safetensors(blob);
  f.metadata["format"] = label;
  return airs::tensors::write_safetensors(f);
}

TEST_F(Agents, RefuseWeightsOfAnotherFormatLabel) {
  const DenseNet actor = random_net(NetKind::kActor, {cfg.td3.obs_dim, 8, cfg.td3.num_ratios + 2 * cfg.td3.num_phases},
                                    static_cast<std::uint32_t>(cfg.td3.num_ratios),
                                    static_cast<std::uint32_t>(cfg.td3.num_phases), 7);
  const DenseNet encoder =
      random_net(NetKind::kEncoder, {cfg.vae.input_dim, 8, 2 * cfg.vae.latent_dim}, 0, static_cast<std::uint32_t>(cfg.vae.latent_dim), 8);
  const DenseNet q = random_net(NetKind::kQ, {cfg.dqn.obs_dim, 8, cfg.dqn.outputs()}, 0, 0, 9);

  airs::agent::LearnedShortPolicy fast(cfg, sc, "random", 1);
  EXPECT_THROW(fast.load(kShortActorPolicy, 1, relabelled(serialise(actor), "airs-mlp/1")), ModelFormatError);
  EXPECT_THROW(fast.load(kShortEncoderPolicy, 1, relabelled(serialise(encoder), "airs-policy/3")), ModelFormatError);
  EXPECT_FALSE(fast.ready());
  fast.load(kShortActorPolicy, 1, serialise(actor));
  fast.load(kShortEncoderPolicy, 1, serialise(encoder));
  EXPECT_TRUE(fast.ready());

  airs::agent::LearnedLongPolicy slow(cfg, sc, 1);
  EXPECT_THROW(slow.load(1, relabelled(serialise(q), "airs-mlp/1")), ModelFormatError);
  EXPECT_FALSE(slow.has_weights());
  slow.load(1, serialise(q));
  EXPECT_TRUE(slow.has_weights());
}

}  // namespace
