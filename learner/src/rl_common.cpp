// airs::rl's shared helpers (rl_internal.hpp) and the misc and MLP parts of
// rl.hpp, on LibTorch. TD3/DDPG is in rl_td3.cpp; DQN, VAE and TD3-VAE in
// rl_dqn.cpp. See rl.hpp for the contract.
#include "rl_internal.hpp"

#include <ATen/Parallel.h>
#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "airs/state/archive.hpp"

namespace airs::learn::detail {

namespace {

std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace

// ------------------------------------------------------------ config checks

void require(bool ok, const std::string& key, const std::string& expected, double got) {
  if (!ok) throw RlConfigError(key + ": expected " + expected + ", got " + num(got));
}

void check_widths(const std::vector<int>& w, const std::string& key) {
  for (std::size_t i = 0; i < w.size(); ++i)
    require(w[i] >= 1, key + "[" + std::to_string(i) + "]", ">= 1", w[i]);
}

bool finite_pos(double v) { return std::isfinite(v) && v > 0.0; }
bool finite_nonneg(double v) { return std::isfinite(v) && v >= 0.0; }

// ------------------------------------------------------------- input checks

void check_rows(const std::vector<float>& v, std::size_t rows, std::size_t cols, const char* what) {
  if (v.size() != rows * cols)
    throw std::invalid_argument(std::string(what) + ": expected " + std::to_string(rows * cols) +
                                " values, got " + std::to_string(v.size()));
  for (float x : v)
    if (!std::isfinite(x)) throw std::invalid_argument(std::string(what) + ": non-finite value");
}

Tensor rows_tensor(const std::vector<float>& v, std::size_t rows, std::size_t cols) {
  return torch::from_blob(const_cast<float*>(v.data()),
                          {static_cast<std::int64_t>(rows), static_cast<std::int64_t>(cols)}, torch::kFloat32)
      .clone();
}

std::vector<float> to_vector(const Tensor& t) {
  const Tensor c = t.contiguous();
  const float* p = c.data_ptr<float>();
  return std::vector<float>(p, p + c.numel());
}

double next_draw(const std::function<double()>& f, const char* what) {
  if (!f) throw std::invalid_argument(std::string(what) + ": no random source");
  const double v = f();
  if (!std::isfinite(v)) throw std::invalid_argument(std::string(what) + ": non-finite noise draw");
  return v;
}

// ------------------------------------------------------------ seeded set-up

at::Generator private_generator(std::uint64_t seed) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL;  // one splitmix64 round
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return at::detail::createCPUGenerator(z ^ (z >> 31));
}

Mlp make_mlp(int in, int out, const std::vector<int>& hidden, Activation act, double slope,
             bool activate_output) {
  MlpConfig c;
  c.in = in;
  c.out = out;
  c.hidden = hidden;
  c.activation = act;
  c.leaky_slope = slope;
  c.activate_output = activate_output;
  return Mlp(c);
}

DenseNet to_dense(const Mlp& m, NetKind kind, std::uint32_t k, std::uint32_t n) {
  torch::NoGradGuard ng;
  DenseNet d;
  d.kind = kind;
  d.activation = m->config().activation;
  d.leaky_slope = m->config().leaky_slope;
  d.activate_output = m->config().activate_output;
  d.k = k;
  d.n = n;
  for (const auto& l : m->layers()) {
    const Tensor w = l->weight.detach().contiguous();
    const Tensor bias = l->bias.detach().contiguous();
    DenseLayer dl;
    dl.w = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        w.data_ptr<float>(), w.size(0), w.size(1));
    dl.b = Eigen::Map<const Eigen::VectorXf>(bias.data_ptr<float>(), bias.size(0));
    d.layers.push_back(std::move(dl));
  }
  return d;
}

std::vector<float> flatten(const std::vector<const Mlp*>& nets) {
  torch::NoGradGuard ng;
  std::vector<float> out;
  for (const Mlp* m : nets) {
    if (!*m) continue;
    for (const auto& p : (*m)->parameters()) {
      const std::vector<float> v = to_vector(p.detach());
      out.insert(out.end(), v.begin(), v.end());
    }
  }
  return out;
}

Mlp frozen_copy(const Mlp& src) {
  Mlp dst(src->config());
  torch::NoGradGuard ng;
  auto s = src->parameters();
  auto d = dst->parameters();
  for (std::size_t i = 0; i < s.size(); ++i) {
    d[i].copy_(s[i]);
    d[i].set_requires_grad(false);
  }
  return dst;
}

void copy_weights(const Mlp& src, Mlp& dst) {
  torch::NoGradGuard ng;
  auto s = src->parameters();
  auto d = dst->parameters();
  for (std::size_t i = 0; i < s.size(); ++i) d[i].copy_(s[i]);
}

std::vector<Tensor> concat(std::vector<Tensor> a, const std::vector<Tensor>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// ------------------------------------------------------------ serialisation

namespace {

constexpr char kBlobMagic[8] = {'A', 'I', 'R', 'S', 'R', 'L', '0', '1'};

// The envelope of a blob (rl_internal.hpp), both directions: `kind` is the
// kind written, or the one the reader requires.
template <class A>
void envelope_io(A& a, std::string& kind, std::string& payload) {
  a.expect_bytes(state::ByteSpan(kBlobMagic, sizeof kBlobMagic), "bad magic (not an airs::rl blob)");
  const std::string want = kind;
  auto kind_len = static_cast<std::uint32_t>(kind.size());
  a(kind_len);
  if constexpr (A::kLoading) {
    if (kind_len > 64 || a.left() < kind_len) a.fail("bad kind field");
  }
  a.bytes(kind, kind_len);
  if constexpr (A::kLoading) {
    if (kind != want) a.fail("holds a '" + kind + "'");
  }
  std::uint64_t len = payload.size();
  std::uint32_t crc = A::kLoading ? 0 : state::crc32(payload);
  a(len)(crc);
  if constexpr (A::kLoading) {
    if (a.left() != len) a.fail("payload is " + std::to_string(a.left()) + " bytes, header says " + std::to_string(len));
  }
  a.bytes(payload, len);
  if constexpr (A::kLoading) {
    if (state::crc32(payload) != crc) a.fail("checksum mismatch (corrupt)");
  }
}

std::string slash_key(const std::string& prefix, std::string name) {
  std::replace(name.begin(), name.end(), '.', '/');
  return prefix + "/" + name;
}

}  // namespace

std::string seal(const std::string& kind, const std::string& payload) {
  std::string out, k = kind;
  out.reserve(payload.size() + 64);
  state::Writer w(out);
  envelope_io(w, k, const_cast<std::string&>(payload));  // a Writer only reads
  return out;
}

std::string unseal(const std::string& blob, const std::string& kind) {
  std::string k = kind, payload;
  try {
    state::Reader r(blob, kind + " blob");
    envelope_io(r, k, payload);
  } catch (const state::FormatError& e) {
    throw ModelFormatError(e.what());
  }
  return payload;
}

std::string archive_bytes(OutputArchive& a) {
  std::ostringstream os(std::ios::binary);
  a.save_to(os);
  return os.str();
}

// Each tensor as its own copy: a view of a flat buffer (UpdateImpl::kFlat)
// would otherwise be written with the whole buffer.
void write_net(OutputArchive& a, const std::string& prefix, const torch::nn::Module& m) {
  for (const auto& p : m.named_parameters(true)) a.write(slash_key(prefix, p.key()), p.value().detach().clone());
}

// Copies every parameter in place (the optimisers' references stay valid),
// after checking shape and type.
void read_net(InputArchive& a, const std::string& prefix, torch::nn::Module& m, const std::string& kind) {
  torch::NoGradGuard ng;
  for (auto& p : m.named_parameters(true)) {
    const std::string key = slash_key(prefix, p.key());
    Tensor t;
    a.read(key, t);
    if (t.scalar_type() != p.value().scalar_type() || t.sizes() != p.value().sizes())
      throw ModelFormatError(kind + " blob: " + key + " has another shape or type");
    p.value().copy_(t);
  }
}

void write_int(OutputArchive& a, const std::string& key, std::int64_t v) { a.write(key, c10::IValue(v)); }

std::int64_t read_int(InputArchive& a, const std::string& key) {
  c10::IValue v;
  a.read(key, v);
  return v.toInt();
}

void write_shape(OutputArchive& a, const std::vector<std::int64_t>& shape) {
  a.write("shape", torch::tensor(shape, torch::kInt64));
}

void check_shape(InputArchive& a, const std::vector<std::int64_t>& shape, const std::string& kind) {
  Tensor t;
  a.read("shape", t);
  const Tensor want = torch::tensor(shape, torch::kInt64);
  if (t.scalar_type() != torch::kInt64 || t.sizes() != want.sizes() || !torch::equal(t, want))
    throw ModelFormatError(kind + " blob: saved for other network sizes");
}

void write_gen(OutputArchive& a, const std::string& key, at::Generator g) {  // shares the state
  std::lock_guard<std::mutex> lock(g.mutex());
  a.write(key, g.get_state());
}

void read_gen(InputArchive& a, const std::string& key, at::Generator& g) {
  Tensor t;
  a.read(key, t);
  std::lock_guard<std::mutex> lock(g.mutex());
  g.set_state(t);
}

std::vector<std::int64_t> widths_shape(std::vector<std::int64_t> s, const std::vector<int>& w) {
  s.push_back(static_cast<std::int64_t>(w.size()));
  for (int x : w) s.push_back(x);
  return s;
}

}  // namespace airs::learn::detail

namespace airs::learn {

using detail::Tensor;

// ------------------------------------------------------------------- misc

double metric(const Metrics& m, const std::string& name) {
  for (const auto& x : m)
    if (x.name == name) return x.value;
  throw std::out_of_range("metric '" + name + "' not reported");
}

void set_torch_threads(int intra_op, int inter_op) {
  if (intra_op >= 1) at::set_num_threads(intra_op);
  static std::once_flag once;
  std::call_once(once, [inter_op] {
    try {
      if (inter_op >= 1) at::set_num_interop_threads(inter_op);
    } catch (const std::exception&) {
      // Already started: LibTorch allows one setting per process.
    }
  });
}

// The pthread OpenBLAS that LibTorch calls for matrix products keeps its own
// pool, which at::set_num_threads does not reach. Looked up at run time, so
// another BLAS is left alone.
bool set_blas_threads(int n) {
  if (n < 1) return false;
  using SetThreads = void (*)(int);
  auto f = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  if (f == nullptr) return false;
  f(n);
  return true;
}

void torch_manual_seed(std::uint64_t seed) { torch::manual_seed(seed); }

// -------------------------------------------------------------------- MLP

MlpImpl::MlpImpl(const MlpConfig& cfg) : cfg_(cfg) {
  int in = cfg.in;
  std::vector<int> outs = cfg.hidden;
  outs.push_back(cfg.out);
  for (std::size_t i = 0; i < outs.size(); ++i) {
    layers_.push_back(register_module("l" + std::to_string(i), torch::nn::Linear(in, outs[i])));
    in = outs[i];
  }
}

Tensor MlpImpl::forward(Tensor x) {
  const auto act = [this](const Tensor& t) {
    return cfg_.activation == Activation::kReLU ? torch::relu(t) : torch::leaky_relu(t, cfg_.leaky_slope);
  };
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    x = layers_[i]->forward(x);
    if (i + 1 < layers_.size() || cfg_.activate_output) x = act(x);
  }
  return x;
}

}  // namespace airs::learn
