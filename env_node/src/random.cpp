#include "airs/env/random.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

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

namespace {

// Four xoshiro256++ generators side by side, one per 64-bit vector lane.
typedef std::uint64_t U64x4 __attribute__((vector_size(32)));

inline U64x4 rotl4(U64x4 x, int k) { return (x << k) | (x >> (64 - k)); }

struct Lanes {
  U64x4 s0, s1, s2, s3;
};

inline void next4(Lanes& l, std::uint64_t* out) {
  const U64x4 r = rotl4(l.s0 + l.s3, 23) + l.s0;
  const U64x4 t = l.s1 << 17;
  l.s2 ^= l.s0;
  l.s3 ^= l.s1;
  l.s1 ^= l.s2;
  l.s0 ^= l.s3;
  l.s2 ^= t;
  l.s3 = rotl4(l.s3, 45);
  std::memcpy(out, &r, sizeof r);
}

// -ln(u) for u in (0, 1], relative error below 2e-7: u = 2^e m with m in
// [sqrt(1/2), sqrt(2)), ln m = 2 atanh(s), s = (m - 1) / (m + 1), |s| < 0.172.
inline float neg_log(float u) {
  std::uint32_t b;
  std::memcpy(&b, &u, sizeof b);
  std::int32_t e = static_cast<std::int32_t>((b >> 23) & 0xFFU) - 127;
  const std::uint32_t mb = (b & 0x7FFFFFU) | 0x3F800000U;
  float m;
  std::memcpy(&m, &mb, sizeof m);
  const std::int32_t big = static_cast<std::int32_t>(m > 1.41421356f);
  m *= 1.0f - 0.5f * static_cast<float>(big);
  e += big;
  const float s = (m - 1.0f) / (m + 1.0f);
  const float s2 = s * s;
  const float ln_m = 2.0f * s * (1.0f + s2 * (1.0f / 3 + s2 * (1.0f / 5 + s2 * (1.0f / 7 + s2 * (1.0f / 9)))));
  return -(static_cast<float>(e) * 0.693147180559945f + ln_m);
}

}  // namespace

NormalGenerator::NormalGenerator(Rng& seed_source) {
  static_assert(sizeof(Lanes) == sizeof(state_), "lane state size");
  for (std::uint64_t& w : state_) w = seed_source.next();
}

void NormalGenerator::fill(std::complex<double>* out, std::size_t n, double scale,
                           const std::complex<double>* offset, double offset_scale) {
  // Branch-free so that the compiler vectorises it: each 64-bit draw gives
  // |z| = sqrt(-ln u) from its high word (u in (0, 1), |z| <= 4.72) and the
  // phase from its low word: the top two bits pick the quadrant, the other
  // 30 an angle a in [-pi/4, pi/4) where short Taylor series are accurate to
  // 2e-9. Single precision suffices for fading draws (relative error ~1e-7).
  constexpr std::size_t kChunk = 256;
  Lanes lanes;
  std::memcpy(&lanes, state_, sizeof lanes);
  alignas(64) std::array<std::uint64_t, kChunk> bits;
  alignas(64) std::array<float, kChunk> re, im;
  for (std::size_t base = 0; base < n; base += kChunk) {
    const std::size_t m = std::min(kChunk, n - base);
    for (std::size_t i = 0; i < m; i += 4) next4(lanes, bits.data() + i);
    for (std::size_t i = 0; i < m; ++i) {
      const auto hi = static_cast<std::uint32_t>(bits[i] >> 32);
      const auto lo = static_cast<std::uint32_t>(bits[i]);
      const float u = static_cast<float>(static_cast<std::int32_t>(hi >> 1)) * 0x1.0p-31f + 0x1.0p-32f;
      const float r = std::sqrt(neg_log(u));
      const auto q = static_cast<std::int32_t>(lo >> 30);
      const float a = (static_cast<float>(static_cast<std::int32_t>(lo & 0x3FFFFFFFU)) * 0x1.0p-30f - 0.5f) *
                      1.5707963267948966f;
      const float a2 = a * a;
      const float sn = a * (1.0f + a2 * (-1.0f / 6 + a2 * (1.0f / 120 + a2 * (-1.0f / 5040 + a2 * (1.0f / 362880)))));
      const float cs = 1.0f + a2 * (-0.5f + a2 * (1.0f / 24 + a2 * (-1.0f / 720 + a2 * (1.0f / 40320))));
      // Rotate (cs, sn) by q quarter turns.
      const float odd = static_cast<float>(q & 1);
      const float sign = 1.0f - 2.0f * static_cast<float>((q >> 1) & 1);
      re[i] = r * sign * (cs + odd * (-sn - cs));
      im[i] = r * sign * (sn + odd * (cs - sn));
    }
    std::complex<double>* o = out + base;
    if (offset != nullptr) {
      const std::complex<double>* c = offset + base;
      for (std::size_t i = 0; i < m; ++i) {
        o[i] = offset_scale * c[i] + scale * std::complex<double>(static_cast<double>(re[i]), static_cast<double>(im[i]));
      }
    } else {
      for (std::size_t i = 0; i < m; ++i) {
        o[i] = std::complex<double>(scale * static_cast<double>(re[i]), scale * static_cast<double>(im[i]));
      }
    }
  }
  std::memcpy(state_, &lanes, sizeof lanes);
}

void fill_complex_normal(Rng& rng, std::complex<double>* out, std::size_t n) {
  NormalGenerator(rng).fill(out, n);
}

}  // namespace airs::env
