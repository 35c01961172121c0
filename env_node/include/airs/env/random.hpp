// Reproducible random streams.
//
// Every random quantity of the simulator comes from a stream keyed by
// (seed, purpose, counter): the fading of link US at short interval t is
// make_stream(seed, Stream::kFadingUS, t), and so on. Streams are
// independent of each other, so changing one part of a scenario (say N_D)
// never reshuffles another (the UE-AP fading), and any interval can be
// regenerated without replaying the ones before it. The generator is
// xoshiro256++ seeded through splitmix64. A Rng is a small value type; it is
// not shared between threads.
#pragma once

#include <complex>
#include <cstddef>
#include <cstdint>

namespace airs::env {

enum class Stream : std::uint64_t {
  kUePlacement = 1,
  kFadingUS = 2,
  kFadingUD = 3,
  kFadingDS = 4,
  kFadingUA = 5,
  kFadingAS = 6,
  kFadingAJ = 7,
  kDirs = 8,
  kWorkload = 9,
  kAction = 10,  // random policies and random AIRS phases
  kExperiment = 11,
};

std::uint64_t splitmix64(std::uint64_t& state);

class Rng {
 public:
  explicit Rng(std::uint64_t seed);

  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[0] + s_[3], 23) + s_[0];
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [0, n), n > 0 (Lemire's multiply-shift, unbiased).
  std::uint64_t below(std::uint64_t n);
  // One standard normal (Box-Muller, scalar path).
  double normal();

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
};

Rng make_stream(std::uint64_t seed, Stream purpose, std::uint64_t counter = 0);

// A vectorised source of CN(0, 1) samples (E|z|^2 = 1): four xoshiro256++
// lanes seeded from `seed_source`. |z| = sqrt(-ln u1), arg z = 2 pi u2, from
// one 64-bit draw per sample, computed in single precision (relative error
// ~1e-7). About 2 ns per sample on this project's machines.
class NormalGenerator {
 public:
  explicit NormalGenerator(Rng& seed_source);
  // out[i] = offset_scale * offset[i] + scale * z_i (offset may be null).
  void fill(std::complex<double>* out, std::size_t n, double scale = 1.0,
            const std::complex<double>* offset = nullptr, double offset_scale = 0.0);

 private:
  alignas(32) std::uint64_t state_[16];
};

// Fills out[0..n) with i.i.d. CN(0, 1) samples (E|z|^2 = 1): |z| = sqrt(-ln u1),
// arg z = 2 pi u2 (a NormalGenerator seeded from rng).
void fill_complex_normal(Rng& rng, std::complex<double>* out, std::size_t n);

}  // namespace airs::env
