// Random streams and fading draws (random.hpp; DESIGN §1.1).
//
// Statistical checks use a fixed seed and a bound of 5 standard errors of
// the estimator (the standard error derived from the known distribution and
// stated next to each check), so a correct generator passes deterministically
// and a biased one (wrong scale, missing 1/sqrt(2), correlated parts) fails.
#include <array>
#include <cmath>
#include <complex>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "airs/env/random.hpp"
#include "airs/env/scenario.hpp"

namespace airs::env {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSigmas = 5.0;

ScenarioConfig small_config() {
  ScenarioConfig c;
  c.seed = 2024;
  c.num_ues = 3;
  c.ap_antennas = 8;
  c.airs_elements = 16;
  c.dirs_elements = 64;
  return c;
}

State interval_at(const Scenario& sc, int episode, int long_index, int short_index) {
  State st = sc.initial_state();
  st.clock.episode = episode;
  st.clock.long_index = long_index;
  st.clock.short_index = short_index;
  begin_interval(sc, st);
  return st;
}

// --- Generator ------------------------------------------------------------

TEST(Rng, Splitmix64MatchesPublishedVectors) {
  // Reference outputs of splitmix64 from state 0 (Vigna's splitmix64.c).
  std::uint64_t state = 0;
  EXPECT_EQ(splitmix64(state), 0xE220A8397B1DCDAFULL);
  EXPECT_EQ(splitmix64(state), 0x6E789E6AA1B965F4ULL);
  EXPECT_EQ(splitmix64(state), 0x06C45D188009454FULL);
  EXPECT_EQ(splitmix64(state), 0xF88BB8A8724C81ECULL);
}

// Independent xoshiro256++ (Blackman & Vigna), seeded through splitmix64.
struct ReferenceXoshiro {
  std::uint64_t s[4];
  explicit ReferenceXoshiro(std::uint64_t seed) {
    std::uint64_t x = seed;
    for (auto& w : s) {
      x += 0x9E3779B97F4A7C15ULL;
      std::uint64_t z = x;
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
      w = z ^ (z >> 31);
    }
  }
  static std::uint64_t rotl(std::uint64_t v, int k) { return (v << k) | (v >> (64 - k)); }
  std::uint64_t next() {
    const std::uint64_t r = rotl(s[0] + s[3], 23) + s[0];
    const std::uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return r;
  }
};

TEST(Rng, IsXoshiro256PlusPlusSeededBySplitmix) {
  for (std::uint64_t seed : {0ULL, 1ULL, 0xDEADBEEFULL, ~0ULL}) {
    Rng rng(seed);
    ReferenceXoshiro ref(seed);
    for (int i = 0; i < 1000; ++i) ASSERT_EQ(rng.next(), ref.next()) << "seed " << seed << " draw " << i;
  }
}

TEST(Rng, SameSeedSameSequenceDifferentSeedDifferent) {
  Rng a(5), b(5), c(6);
  int equal_to_other_seed = 0;
  for (int i = 0; i < 1000; ++i) {
    const std::uint64_t x = a.next();
    ASSERT_EQ(x, b.next());
    equal_to_other_seed += (x == c.next());
  }
  EXPECT_EQ(equal_to_other_seed, 0);
}

TEST(Rng, UniformMomentsAndRange) {
  Rng rng(17);
  const int n = 400000;
  double s = 0.0, s2 = 0.0;
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    s += u;
    s2 += u * u;
  }
  const double mean = s / n, var = s2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.5, kSigmas * std::sqrt(1.0 / 12.0 / n));
  // var(U^2) = 1/5 - 1/9 = 4/45 bounds the second-moment estimator.
  EXPECT_NEAR(var, 1.0 / 12.0, kSigmas * std::sqrt(4.0 / 45.0 / n));
  for (int i = 0; i < 1000; ++i) {
    const double v = rng.uniform(-3.0, 5.0);
    ASSERT_GE(v, -3.0);
    ASSERT_LT(v, 5.0);
  }
}

TEST(Rng, BelowIsUniformOverRange) {
  Rng rng(99);
  const int n = 700000;
  std::array<int, 7> count{};
  for (int i = 0; i < n; ++i) {
    const std::uint64_t v = rng.below(7);
    ASSERT_LT(v, 7U);
    ++count[v];
  }
  const double p = 1.0 / 7.0;
  for (int c : count) EXPECT_NEAR(c / double(n), p, kSigmas * std::sqrt(p * (1 - p) / n));
  for (int i = 0; i < 100; ++i) EXPECT_EQ(rng.below(1), 0U);
  const std::uint64_t big = (1ULL << 63) + 12345;
  for (int i = 0; i < 1000; ++i) EXPECT_LT(rng.below(big), big);
}

TEST(Rng, NormalMoments) {
  Rng rng(3);
  const int n = 400000;
  double s = 0.0, s2 = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = rng.normal();
    ASSERT_TRUE(std::isfinite(x));
    s += x;
    s2 += x * x;
  }
  EXPECT_NEAR(s / n, 0.0, kSigmas / std::sqrt(n));
  EXPECT_NEAR(s2 / n, 1.0, kSigmas * std::sqrt(2.0 / n));  // var(x^2) = 2
}

// --- Complex normal -------------------------------------------------------

TEST(ComplexNormal, MomentsCircularityAndDistribution) {
  Rng rng(make_stream(42, Stream::kExperiment, 0));
  const std::size_t n = (1U << 20) + 3;  // not a multiple of the internal chunk
  std::vector<std::complex<double>> z(n);
  fill_complex_normal(rng, z.data(), n);
  double sre = 0, sim = 0, sp = 0, sz2re = 0, sz2im = 0, sre2 = 0, sim2 = 0, lag_re = 0, lag_im = 0;
  double tail1 = 0, tail3 = 0;
  std::array<double, 4> quadrant{};
  for (std::size_t i = 0; i < n; ++i) {
    const double x = z[i].real(), y = z[i].imag();
    ASSERT_TRUE(std::isfinite(x) && std::isfinite(y));
    sre += x;
    sim += y;
    sre2 += x * x;
    sim2 += y * y;
    sp += x * x + y * y;
    sz2re += x * x - y * y;
    sz2im += 2 * x * y;
    tail1 += (x * x + y * y > 1.0);
    tail3 += (x * x + y * y > 3.0);
    quadrant[(x < 0 ? 1 : 0) + (y < 0 ? 2 : 0)] += 1;
    if (i + 1 < n) {
      const std::complex<double> c = z[i] * std::conj(z[i + 1]);
      lag_re += c.real();
      lag_im += c.imag();
    }
  }
  const double nn = double(n);
  // Re, Im ~ N(0, 1/2): SE of the mean sqrt(0.5/n).
  EXPECT_NEAR(sre / nn, 0.0, kSigmas * std::sqrt(0.5 / nn));
  EXPECT_NEAR(sim / nn, 0.0, kSigmas * std::sqrt(0.5 / nn));
  // |z|^2 ~ Exp(1): mean 1, variance 1.
  EXPECT_NEAR(sp / nn, 1.0, kSigmas / std::sqrt(nn));
  // Circularity E[z^2] = 0: var(x^2 - y^2) = var(2xy) = 1.
  EXPECT_NEAR(sz2re / nn, 0.0, kSigmas / std::sqrt(nn));
  EXPECT_NEAR(sz2im / nn, 0.0, kSigmas / std::sqrt(nn));
  // Var(Re) = Var(Im) = 1/2; var(x^2) = 2 (1/2)^2 = 1/2.
  EXPECT_NEAR(sre2 / nn, 0.5, kSigmas * std::sqrt(0.5 / nn));
  EXPECT_NEAR(sim2 / nn, 0.5, kSigmas * std::sqrt(0.5 / nn));
  // P(|z|^2 > t) = e^{-t}; binomial SE.
  for (auto [count, t] : {std::pair{tail1, 1.0}, std::pair{tail3, 3.0}}) {
    const double q = std::exp(-t);
    EXPECT_NEAR(count / nn, q, kSigmas * std::sqrt(q * (1 - q) / nn)) << "t=" << t;
  }
  // Uniform phase: each quadrant 1/4.
  for (double c : quadrant) EXPECT_NEAR(c / nn, 0.25, kSigmas * std::sqrt(0.1875 / nn));
  // Successive samples uncorrelated: E[z_i conj z_{i+1}] = 0, parts have variance 1/2.
  EXPECT_NEAR(lag_re / (nn - 1), 0.0, kSigmas * std::sqrt(0.5 / nn));
  EXPECT_NEAR(lag_im / (nn - 1), 0.0, kSigmas * std::sqrt(0.5 / nn));
}

TEST(ComplexNormal, WritesExactlyNAndContinuesTheStream) {
  const std::complex<double> sentinel(-1234.5, 6789.0);
  std::vector<std::complex<double>> buf(301, sentinel);
  Rng a(8);
  fill_complex_normal(a, buf.data(), 300);
  EXPECT_EQ(buf[300], sentinel);
  for (int i = 0; i < 300; ++i) EXPECT_NE(buf[i], sentinel);
  // Same generator state -> same samples; the stream moves on after a fill.
  Rng b(8);
  std::vector<std::complex<double>> again(300), next(300);
  fill_complex_normal(b, again.data(), 300);
  fill_complex_normal(b, next.data(), 300);
  for (int i = 0; i < 300; ++i) {
    EXPECT_EQ(buf[i], again[i]);
    EXPECT_NE(buf[i], next[i]);
  }
  // n = 0 touches nothing.
  fill_complex_normal(b, buf.data() + 300, 0);
  EXPECT_EQ(buf[300], sentinel);
}

TEST(ComplexNormal, GeneratorScaleAndOffsetAreAffine) {
  // fill(out, n, s, offset, a) = a * offset + s * z with the same z as fill(out, n).
  const std::size_t n = 517;
  std::vector<std::complex<double>> offset(n), plain(n), shifted(n);
  for (std::size_t i = 0; i < n; ++i) offset[i] = std::polar(1.0, 0.01 * double(i));
  Rng ra(123), rb(123);
  NormalGenerator ga(ra), gb(rb);
  ga.fill(plain.data(), n);
  gb.fill(shifted.data(), n, 0.3, offset.data(), 2.5);
  for (std::size_t i = 0; i < n; ++i) {
    const std::complex<double> expected = 2.5 * offset[i] + 0.3 * plain[i];
    ASSERT_NEAR(std::abs(shifted[i] - expected), 0.0, 1e-14) << i;
  }
  // Scale alone.
  Rng rc(123);
  NormalGenerator gc(rc);
  std::vector<std::complex<double>> scaled(n);
  gc.fill(scaled.data(), n, 1e-5);
  for (std::size_t i = 0; i < n; ++i) ASSERT_NEAR(std::abs(scaled[i] - 1e-5 * plain[i]), 0.0, 1e-19) << i;
}

TEST(ComplexNormal, ShortFillsKeepStatistics) {
  // Channels are filled column by column (8 to 128 rows per call): the
  // moments must hold for many short fills from one generator too.
  Rng rng(555);
  NormalGenerator gen(rng);
  std::vector<std::complex<double>> col(7);
  double sp = 0, sre = 0, sz2 = 0;
  const int calls = 60000;
  for (int c = 0; c < calls; ++c) {
    gen.fill(col.data(), col.size());
    for (const auto& z : col) {
      sp += std::norm(z);
      sre += z.real();
      sz2 += (z * z).real();
    }
  }
  const double nn = 7.0 * calls;
  EXPECT_NEAR(sp / nn, 1.0, kSigmas / std::sqrt(nn));
  EXPECT_NEAR(sre / nn, 0.0, kSigmas * std::sqrt(0.5 / nn));
  EXPECT_NEAR(sz2 / nn, 0.0, kSigmas / std::sqrt(nn));
}

// --- Streams --------------------------------------------------------------

TEST(Streams, SameKeySameDrawsAnyComponentChangesThem) {
  const std::uint64_t ref = make_stream(10, Stream::kFadingUS, 5).next();
  EXPECT_EQ(make_stream(10, Stream::kFadingUS, 5).next(), ref);
  EXPECT_NE(make_stream(11, Stream::kFadingUS, 5).next(), ref);
  EXPECT_NE(make_stream(10, Stream::kFadingUD, 5).next(), ref);
  EXPECT_NE(make_stream(10, Stream::kFadingUS, 6).next(), ref);
  EXPECT_NE(make_stream(10, Stream::kFadingUS, 0).next(), ref);
}

TEST(Streams, NeighbouringCountersAreUncorrelated) {
  // Uniforms from counters t and t + 1: sample correlation ~ N(0, 1/n).
  const int n = 100000;
  Rng a = make_stream(1, Stream::kFadingUS, 100);
  Rng b = make_stream(1, Stream::kFadingUS, 101);
  double sab = 0, sa = 0, sb = 0, saa = 0, sbb = 0;
  for (int i = 0; i < n; ++i) {
    const double x = a.uniform(), y = b.uniform();
    sab += x * y;
    sa += x;
    sb += y;
    saa += x * x;
    sbb += y * y;
  }
  const double cov = sab / n - (sa / n) * (sb / n);
  const double corr = cov / std::sqrt((saa / n - sa * sa / n / n) * (sbb / n - sb * sb / n / n));
  EXPECT_NEAR(corr, 0.0, kSigmas / std::sqrt(n));
}

TEST(Streams, SameSeedGivesIdenticalIntervals) {
  const Scenario a(small_config()), b(small_config());
  const State sa = interval_at(a, 1, 2, 3);
  const State sb = interval_at(b, 1, 2, 3);
  EXPECT_EQ(sa.ch.h_us, sb.ch.h_us);
  EXPECT_EQ(sa.ch.h_ud, sb.ch.h_ud);
  EXPECT_EQ(sa.ch.h_ds, sb.ch.h_ds);
  EXPECT_EQ(sa.ch.h_ua, sb.ch.h_ua);
  EXPECT_EQ(sa.ch.h_as, sb.ch.h_as);
  EXPECT_EQ(sa.dirs_state, sb.dirs_state);
  EXPECT_EQ(sa.jam, sb.jam);
  EXPECT_EQ(sa.workload_bits, sb.workload_bits);
  // Rebuilding the same step from scratch in the same scenario is also identical.
  const State sa2 = interval_at(a, 1, 2, 3);
  EXPECT_EQ(sa.ch.h_us, sa2.ch.h_us);
  EXPECT_EQ(sa.dirs_coeff, sa2.dirs_coeff);
}

TEST(Streams, ChangingDirsSizeOrAttackerKeepsOtherDraws) {
  const Scenario base(small_config());
  const State s0 = interval_at(base, 0, 1, 4);
  for (int nd : {100, 1024}) {
    ScenarioConfig c = small_config();
    c.dirs_elements = nd;
    const Scenario sc(c);
    const State s = interval_at(sc, 0, 1, 4);
    EXPECT_EQ(s.ch.h_us, s0.ch.h_us) << "N_D=" << nd;
    EXPECT_EQ(s.ch.h_ua, s0.ch.h_ua) << "N_D=" << nd;
    EXPECT_EQ(s.ch.h_as, s0.ch.h_as) << "N_D=" << nd;
    EXPECT_EQ(s.workload_bits, s0.workload_bits) << "N_D=" << nd;
    EXPECT_EQ(s.ch.h_ud.rows(), nd);
  }
  for (JammerKind kind : {JammerKind::kNone, JammerKind::kActive}) {
    ScenarioConfig c = small_config();
    c.jammer = kind;
    const Scenario sc(c);
    const State s = interval_at(sc, 0, 1, 4);
    EXPECT_EQ(s.ch.h_us, s0.ch.h_us);
    EXPECT_EQ(s.ch.h_ua, s0.ch.h_ua);
    EXPECT_EQ(s.workload_bits, s0.workload_bits);
  }
  {
    ScenarioConfig c = small_config();
    c.airs_elements = 40;
    const Scenario sc(c);
    const State s = interval_at(sc, 0, 1, 4);
    EXPECT_EQ(s.ch.h_us, s0.ch.h_us);
    EXPECT_EQ(s.ch.h_ud, s0.ch.h_ud);
    EXPECT_EQ(s.ch.h_ds, s0.ch.h_ds);
    EXPECT_EQ(s.dirs_state, s0.dirs_state);
  }
}

int count_equal(const MatrixXc& a, const MatrixXc& b) {
  int n = 0;
  for (Eigen::Index i = 0; i < a.size(); ++i) n += (a.data()[i] == b.data()[i]);
  return n;
}

TEST(Streams, DifferentStepsAndSeedsDiffer) {
  const Scenario sc(small_config());
  const State s0 = interval_at(sc, 0, 0, 0);
  const State s1 = interval_at(sc, 0, 0, 1);
  const State s2 = interval_at(sc, 0, 1, 0);
  const State s3 = interval_at(sc, 1, 0, 0);
  for (const State* s : {&s1, &s2, &s3}) {
    EXPECT_EQ(count_equal(s->ch.h_us, s0.ch.h_us), 0);
    EXPECT_EQ(count_equal(s->ch.h_ud, s0.ch.h_ud), 0);
    EXPECT_EQ(count_equal(s->ch.h_as, s0.ch.h_as), 0);
    EXPECT_NE(s->workload_bits, s0.workload_bits);
    EXPECT_NE(s->dirs_state, s0.dirs_state);
  }
  ScenarioConfig c = small_config();
  c.seed += 1;
  const Scenario other(c);
  const State t0 = interval_at(other, 0, 0, 0);
  EXPECT_EQ(count_equal(t0.ch.h_us, s0.ch.h_us), 0);
  EXPECT_NE(t0.workload_bits, s0.workload_bits);
}

TEST(Streams, FadingCoherenceLongIntervalAndEpisode) {
  ScenarioConfig c = small_config();
  c.fading_coherence = FadingCoherence::kLongInterval;
  const Scenario lng(c);
  const State a = interval_at(lng, 0, 2, 0), b = interval_at(lng, 0, 2, 7), d = interval_at(lng, 0, 3, 0);
  EXPECT_EQ(a.ch.h_us, b.ch.h_us);  // same long interval: same fading
  EXPECT_EQ(a.ch.h_as, b.ch.h_as);
  EXPECT_EQ(a.ch.h_ud, b.ch.h_ud);
  EXPECT_NE(a.workload_bits, b.workload_bits);  // workload and DIRS slot still per short interval
  EXPECT_NE(a.dirs_state, b.dirs_state);
  EXPECT_EQ(count_equal(a.ch.h_us, d.ch.h_us), 0);

  c.fading_coherence = FadingCoherence::kEpisode;
  const Scenario ep(c);
  const State e = interval_at(ep, 1, 0, 0), f = interval_at(ep, 1, 9, 9), g = interval_at(ep, 2, 0, 0);
  EXPECT_EQ(e.ch.h_us, f.ch.h_us);
  EXPECT_EQ(e.ch.h_ds, f.ch.h_ds);
  EXPECT_EQ(count_equal(e.ch.h_us, g.ch.h_us), 0);
}

}  // namespace
}  // namespace airs::env
