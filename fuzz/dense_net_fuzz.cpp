// libFuzzer target: the airs-mlp/1 weights parser (learner/include/airs/learn/
// inference.hpp). Any input either parses or throws ModelFormatError; a parsed
// network has consistent shapes, serialises back to the same bytes' meaning
// and evaluates a zero input to a finite-sized output without crashing.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include "airs/learn/inference.hpp"

namespace {

// Known findings (docs/fuzzing.md): parse_dense_net allocates a layer's
// out x in weights before checking that the blob holds them (a 100-byte blob
// can ask for 64 GiB), and an encoder with no normaliser (D = 0) makes it call
// memcpy(nullptr, p, 0), and an encoder's latent size N >= 2^30 overflows the
// int in "2 * N": undefined behaviour that UBSan reports. With
// AIRS_FUZZ_SKIP_KNOWN set such inputs are skipped, so that the rest of the
// parser is fuzzed past them.
bool known_finding(const std::uint8_t* data, std::size_t size) {
  auto u32 = [&](std::size_t at, std::uint32_t& v) {
    if (at + 4 > size) return false;
    std::memcpy(&v, data + at, 4);
    return true;
  };
  std::uint32_t kind = 0, layers = 0;
  if (!u32(8, kind) || !u32(36, layers)) return false;
  std::size_t at = 40;
  for (std::uint32_t i = 0; i < layers && i < 64; ++i) {
    std::uint32_t out = 0, in = 0;
    if (!u32(at, out) || !u32(at + 4, in)) return false;
    at += 8 + 4 * (static_cast<std::size_t>(out) * in + out);
    if (at > size) return static_cast<std::size_t>(out) * in > (1u << 24);  // an allocation the blob cannot fill
  }
  if (kind != 2) return false;
  std::uint32_t n = 0;
  if (u32(32, n) && n >= (1u << 30)) return true;
  std::uint32_t d = 1;
  return u32(at, d) && d == 0;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool skip_known = std::getenv("AIRS_FUZZ_SKIP_KNOWN") != nullptr;
  if (skip_known && known_finding(data, size)) return 0;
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
  const airs::learn::DenseNet again = airs::learn::parse_dense_net(airs::learn::serialise(net));
  if (again.layers.size() != net.layers.size() || again.in_dim() != net.in_dim() || again.out_dim() != net.out_dim()) std::abort();
  // Bound the work per input: evaluate small networks only.
  std::size_t weights = 0;
  for (const auto& l : net.layers) weights += static_cast<std::size_t>(l.w.size());
  if (!net.layers.empty() && weights < (1u << 16)) {
    const Eigen::VectorXf y = net.forward(Eigen::VectorXf::Zero(net.in_dim()));
    if (y.size() != net.out_dim()) std::abort();
  }
  return 0;
}
