// libFuzzer target: the published-policy parser, airs-policy/2 on the
// safetensors reader (learner/include/airs/learn/inference.hpp,
// common/include/airs/tensors/safetensors.hpp). Any input either parses or
// throws ModelFormatError; a parsed network has consistent shapes,
// serialises back to the same bytes and evaluates a zero input to an output
// of its size without crashing.
//
// The airs-mlp/1 parser this replaced had three findings (docs/fuzzing.md)
// that AIRS_FUZZ_SKIP_KNOWN skipped; the safetensors reader allocates nothing
// the input does not hold, so nothing is skipped any more.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "airs/learn/inference.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string blob(reinterpret_cast<const char*>(data), size);
  airs::learn::DenseNet net;
  try {
    net = airs::learn::parse_dense_net(blob);
  } catch (const airs::learn::ModelFormatError&) {
    return 0;
  }
  for (std::size_t i = 1; i < net.layers.size(); ++i) {
    if (net.layers[i].w.cols() != net.layers[i - 1].w.rows()) std::abort();
  }
  for (const auto& l : net.layers) {
    if (l.b.size() != l.w.rows()) std::abort();
  }
  const std::string bytes = airs::learn::serialise(net);
  const airs::learn::DenseNet again = airs::learn::parse_dense_net(bytes);
  if (again.layers.size() != net.layers.size() || again.in_dim() != net.in_dim() || again.out_dim() != net.out_dim()) std::abort();
  if (airs::learn::serialise(again) != bytes) std::abort();
  // Bound the work per input: evaluate small networks only.
  std::size_t weights = 0;
  for (const auto& l : net.layers) weights += static_cast<std::size_t>(l.w.size());
  if (!net.layers.empty() && weights < (1u << 16)) {
    const Eigen::VectorXf y = net.forward(Eigen::VectorXf::Zero(net.in_dim()));
    if (y.size() != net.out_dim()) std::abort();
  }
  return 0;
}
