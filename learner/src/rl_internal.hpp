// Internal to airs::rl (not installed): the helpers that the LibTorch
// translation units rl_common.cpp (helpers, misc, MLP), rl_td3.cpp (TD3 /
// DDPG) and rl_dqn.cpp (DQN, VAE, TD3-VAE) share: config and input checks,
// seeded set-up, network utilities and the AIRSRL01 blob serialisation.
// Defined in rl_common.cpp, except the class and the templates below.
//
// Only the LibTorch headers these files need are included (not
// <torch/torch.h>), which halves their compile time.
#pragma once

#include <ATen/CPUGeneratorImpl.h>
#include <torch/nn/module.h>
#include <torch/nn/modules/linear.h>
#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>
#include <torch/utils.h>

#include <cstdint>
#include <functional>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include "airs/learn/inference.hpp"
#include "airs/learn/mlp.hpp"
#include "airs/learn/rl.hpp"

namespace airs::learn::detail {

using torch::Tensor;
using torch::serialize::InputArchive;
using torch::serialize::OutputArchive;

// ------------------------------------------------------------ config checks

void require(bool ok, const std::string& key, const std::string& expected, double got);
void check_widths(const std::vector<int>& w, const std::string& key);
bool finite_pos(double v);
bool finite_nonneg(double v);

// ------------------------------------------------------------- input checks

void check_rows(const std::vector<float>& v, std::size_t rows, std::size_t cols, const char* what);
// A rows x cols float tensor owning a copy of v.
Tensor rows_tensor(const std::vector<float>& v, std::size_t rows, std::size_t cols);
std::vector<float> to_vector(const Tensor& t);
double next_draw(const std::function<double()>& f, const char* what);

// ------------------------------------------------------------ seeded set-up

// Restores a generator's state when it goes out of scope (SeededInit, and
// the networks' gradients(), which draw as an update does but leave no trace).
class GeneratorRestore {
 public:
  explicit GeneratorRestore(at::Generator& gen) : gen_(gen) {
    std::lock_guard<std::mutex> lock(gen_.mutex());
    saved_ = gen_.get_state();
  }
  ~GeneratorRestore() {
    std::lock_guard<std::mutex> lock(gen_.mutex());
    gen_.set_state(saved_);
  }
  GeneratorRestore(const GeneratorRestore&) = delete;
  GeneratorRestore& operator=(const GeneratorRestore&) = delete;

 private:
  at::Generator& gen_;
  Tensor saved_;
};

// Runs network construction with LibTorch's global generator seeded from the
// config (layer initialisers draw from it), then restores its state, so the
// initial weights depend on the config alone.
class SeededInit {
 public:
  explicit SeededInit(std::uint64_t seed) : gen_(at::detail::getDefaultCPUGenerator()), keep_(gen_) {
    std::lock_guard<std::mutex> lock(gen_.mutex());
    gen_.set_current_seed(seed);
  }

 private:
  at::Generator gen_;       // declared first: constructed before keep_ saves it
  GeneratorRestore keep_;
};

// A private stream, decorrelated from the initial-weights seed.
at::Generator private_generator(std::uint64_t seed);
Mlp make_mlp(int in, int out, const std::vector<int>& hidden, Activation act, double slope,
             bool activate_output = false);
// The network as a DenseNet (inference.hpp), the agents' airs-policy/2.
DenseNet to_dense(const Mlp& m, NetKind kind, std::uint32_t k, std::uint32_t n);
// Every parameter of `nets`, in order, as one vector.
std::vector<float> flatten(const std::vector<const Mlp*>& nets);
// A copy of `src` with its weights and no gradients (target networks).
Mlp frozen_copy(const Mlp& src);
// Copies the weights of `src` into `dst` (a network of the same sizes).
void copy_weights(const Mlp& src, Mlp& dst);
std::vector<Tensor> concat(std::vector<Tensor> a, const std::vector<Tensor>& b);

// ------------------------------------------------------------ serialisation
//
// A blob is: magic "AIRSRL01", u32 kind length, kind, u64 payload length,
// u32 CRC-32 of the payload, payload (airs/state/archive.hpp: little-endian). The payload is a LibTorch archive (or,
// for TD3-VAE, two nested blobs). The checksum catches corruption before
// LibTorch's parser sees the bytes; sizes are checked against the config so
// a blob of other networks is rejected rather than silently reshaping them.

std::string seal(const std::string& kind, const std::string& payload);
std::string unseal(const std::string& blob, const std::string& kind);
std::string archive_bytes(OutputArchive& a);

// Parses `payload` as an archive and runs `body` on it, turning every parse or
// read failure into a ModelFormatError.
template <typename F>
void with_archive(const std::string& payload, const std::string& kind, F&& body) {
  try {
    InputArchive a;
    std::istringstream is(payload, std::ios::binary);
    a.load_from(is);
    body(a);
  } catch (const ModelFormatError&) {
    throw;
  } catch (const c10::Error& e) {
    throw ModelFormatError(kind + " blob: " + e.what_without_backtrace());
  } catch (const std::exception& e) {
    throw ModelFormatError(kind + " blob: " + e.what());
  }
}

void write_net(OutputArchive& a, const std::string& prefix, const torch::nn::Module& m);
void read_net(InputArchive& a, const std::string& prefix, torch::nn::Module& m, const std::string& kind);
void write_int(OutputArchive& a, const std::string& key, std::int64_t v);
std::int64_t read_int(InputArchive& a, const std::string& key);
void write_shape(OutputArchive& a, const std::vector<std::int64_t>& shape);
void check_shape(InputArchive& a, const std::vector<std::int64_t>& shape, const std::string& kind);
void write_gen(OutputArchive& a, const std::string& key, at::Generator g);  // shares the state
void read_gen(InputArchive& a, const std::string& key, at::Generator& g);
std::vector<std::int64_t> widths_shape(std::vector<std::int64_t> s, const std::vector<int>& w);

}  // namespace airs::learn::detail
