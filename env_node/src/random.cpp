#include "airs/env/random.hpp"

#include <array>
#include <cmath>

#include <Eigen/Core>

namespace airs::env {

std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

Rng::Rng(std::uint64_t seed) {
  std::uint64_t sm = seed;
  for (auto& s : s_) s = splitmix64(sm);
}

std::uint64_t Rng::below(std::uint64_t n) {
  // Lemire, "Fast random integer generation in an interval" (2019).
  std::uint64_t x = next();
  __uint128_t m = static_cast<__uint128_t>(x) * n;
  std::uint64_t l = static_cast<std::uint64_t>(m);
  if (l < n) {
    const std::uint64_t t = (0 - n) % n;
    while (l < t) {
      x = next();
      m = static_cast<__uint128_t>(x) * n;
      l = static_cast<std::uint64_t>(m);
    }
  }
  return static_cast<std::uint64_t>(m >> 64);
}

double Rng::normal() {
  const double u1 = (static_cast<double>(next() >> 11) + 0.5) * 0x1.0p-53;
  const double u2 = uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

Rng make_stream(std::uint64_t seed, Stream purpose, std::uint64_t counter) {
  // Mix the three words so nearby keys give unrelated generator states.
  std::uint64_t sm = seed;
  std::uint64_t key = splitmix64(sm);
  sm = key ^ (static_cast<std::uint64_t>(purpose) * 0xD1B54A32D192ED03ULL);
  key = splitmix64(sm);
  sm = key ^ (counter * 0x8CB92BA72F3D8DD7ULL);
  return Rng(splitmix64(sm));
}

void fill_complex_normal(Rng& rng, std::complex<double>* out, std::size_t n) {
  constexpr std::size_t kChunk = 256;
  alignas(64) std::array<double, kChunk> u;
  alignas(64) std::array<float, kChunk> phase;
  alignas(64) std::array<double, kChunk> radius;
  alignas(64) std::array<float, kChunk> c;
  alignas(64) std::array<float, kChunk> s;
  constexpr double kU32 = 0x1.0p-32;
  constexpr float kTwoPiU32 = static_cast<float>(2.0 * M_PI * 0x1.0p-32);
  for (std::size_t base = 0; base < n; base += kChunk) {
    const std::size_t m = std::min(kChunk, n - base);
    for (std::size_t i = 0; i < m; ++i) {
      const std::uint64_t x = rng.next();
      // High word: u in (0, 1), never 0, so -ln u is finite (|z| <= 4.8).
      u[i] = (static_cast<double>(x >> 32) + 0.5) * kU32;
      phase[i] = static_cast<float>(static_cast<std::uint32_t>(x)) * kTwoPiU32;
    }
    Eigen::Map<Eigen::ArrayXd> um(u.data(), static_cast<Eigen::Index>(m));
    Eigen::Map<Eigen::ArrayXd> rm(radius.data(), static_cast<Eigen::Index>(m));
    Eigen::Map<Eigen::ArrayXf> pm(phase.data(), static_cast<Eigen::Index>(m));
    Eigen::Map<Eigen::ArrayXf> cm(c.data(), static_cast<Eigen::Index>(m));
    Eigen::Map<Eigen::ArrayXf> sm(s.data(), static_cast<Eigen::Index>(m));
    rm = (-um.log()).sqrt();
    cm = pm.cos();
    sm = pm.sin();
    for (std::size_t i = 0; i < m; ++i) {
      out[base + i] = std::complex<double>(radius[i] * static_cast<double>(c[i]),
                                           radius[i] * static_cast<double>(s[i]));
    }
  }
}

}  // namespace airs::env
