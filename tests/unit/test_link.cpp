// Zero-forcing combiner, SINR under DIRS and active jamming, Shannon rate
// (link.hpp; DESIGN §1.1).
//
// Expected values come from explicit sums over antennas and UEs or from an
// SVD pseudo-inverse, never from the functions under test. Tolerances:
// 1e-12 relative for formula checks, 1e-9 for W^H G = I on channel-scale
// matrices (condition numbers up to ~1e3).
#include <cmath>
#include <complex>

#include <Eigen/SVD>
#include <gtest/gtest.h>

#include "airs/env/link.hpp"
#include "airs/env/random.hpp"
#include "airs/env/scenario.hpp"

namespace airs::env {
namespace {

MatrixXc random_matrix(std::uint64_t seed, int rows, int cols, double scale = 1.0) {
  Rng rng(seed);
  MatrixXc m(rows, cols);
  fill_complex_normal(rng, m.data(), static_cast<std::size_t>(rows * cols));
  return scale * m;
}

// w^H x by an explicit sum.
Complex inner(const MatrixXc& w, int k, const MatrixXc& x, int i) {
  Complex s(0.0, 0.0);
  for (Eigen::Index m = 0; m < w.rows(); ++m) s += std::conj(w(m, k)) * x(m, i);
  return s;
}

double sq_norm(const MatrixXc& w, int k) {
  double s = 0.0;
  for (Eigen::Index m = 0; m < w.rows(); ++m) s += std::norm(w(m, k));
  return s;
}

double rel_err(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

TEST(ZfCombiner, RandomMatrixGivesIdentityAndPseudoInverse) {
  for (auto [m, k] : {std::pair{12, 3}, std::pair{8, 8}, std::pair{5, 1}, std::pair{16, 15}}) {
    const MatrixXc g = random_matrix(100 + m * 31 + k, m, k);
    MatrixXc w;
    ASSERT_TRUE(zf_combiner(g, w));
    ASSERT_EQ(w.rows(), m);
    ASSERT_EQ(w.cols(), k);
    const MatrixXc wg = w.adjoint() * g;
    EXPECT_LT((wg - MatrixXc::Identity(k, k)).cwiseAbs().maxCoeff(), 1e-9) << m << "x" << k;
    // W^H = pinv(G) for a full-column-rank G; pseudo-inverse from the SVD.
    Eigen::JacobiSVD<MatrixXc> svd(g, Eigen::ComputeThinU | Eigen::ComputeThinV);
    const Eigen::VectorXd s = svd.singularValues();
    const MatrixXc pinv = svd.matrixV() * s.cwiseInverse().asDiagonal() * svd.matrixU().adjoint();
    EXPECT_LT((w.adjoint() - pinv).norm(), 1e-9 * pinv.norm()) << m << "x" << k;
  }
}

TEST(ZfCombiner, ChannelScaleMatrix) {
  // Entries ~1e-5 like the UE-AP channels at 180 m: W ~ 1e5, W^H G still I.
  const MatrixXc g = random_matrix(7, 12, 3, 1e-5);
  MatrixXc w;
  ASSERT_TRUE(zf_combiner(g, w));
  EXPECT_LT((w.adjoint() * g - MatrixXc::Identity(3, 3)).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(ZfCombiner, RankDeficientIsRejectedWithZeroW) {
  MatrixXc g = random_matrix(9, 6, 3);
  g.col(1).setZero();
  MatrixXc w = MatrixXc::Constant(2, 2, Complex(1.0, 1.0));
  EXPECT_FALSE(zf_combiner(g, w));
  ASSERT_EQ(w.rows(), 6);
  ASSERT_EQ(w.cols(), 3);
  EXPECT_EQ(w.cwiseAbs().maxCoeff(), 0.0);

  // Two identical columns with exact arithmetic: G^H G = [[1,1],[1,1]].
  MatrixXc h = MatrixXc::Zero(4, 2);
  h(0, 0) = h(0, 1) = 1.0;
  EXPECT_FALSE(zf_combiner(h, w));
}

TEST(Sinr, DirsMatchesDirectSumWithUnequalPowers) {
  const int m = 10, k = 4;
  const MatrixXc g = random_matrix(1, m, k, 3e-5);
  const MatrixXc jam = random_matrix(2, m, k, 1e-6);
  MatrixXc w;
  ASSERT_TRUE(zf_combiner(g, w));
  // Use a generic (non-ZF) combiner too: the formula must not assume W^H G = I.
  const MatrixXc w_generic = random_matrix(3, m, k, 2.0);
  const Eigen::VectorXd p = (Eigen::VectorXd(k) << 0.5, 1.58, 3.0, 10.0).finished();
  const double noise = 1e-11;
  for (const MatrixXc* wp : {static_cast<const MatrixXc*>(&w), &w_generic}) {
    Eigen::VectorXd sinr;
    sinr_dirs(*wp, g, jam, p, noise, sinr);
    ASSERT_EQ(sinr.size(), k);
    for (int kk = 0; kk < k; ++kk) {
      double interference = 0.0;
      for (int i = 0; i < k; ++i) interference += p[i] * std::norm(inner(*wp, kk, jam, i));
      const double expected = p[kk] * std::norm(inner(*wp, kk, g, kk)) / (interference + noise * sq_norm(*wp, kk));
      EXPECT_LT(rel_err(sinr[kk], expected), 1e-12) << "k=" << kk;
    }
  }
}

TEST(Sinr, NoJamColumnsIsNoiseLimited) {
  const MatrixXc g = random_matrix(4, 6, 2, 1e-5);
  MatrixXc w;
  ASSERT_TRUE(zf_combiner(g, w));
  const Eigen::VectorXd p = Eigen::VectorXd::Constant(2, 1.58);
  Eigen::VectorXd sinr;
  sinr_dirs(w, g, MatrixXc(6, 0), p, 1e-11, sinr);
  for (int k = 0; k < 2; ++k) EXPECT_LT(rel_err(sinr[k], 1.58 / (1e-11 * sq_norm(w, k))), 1e-12);
}

TEST(Sinr, ActiveMatchesDirectSum) {
  const int m = 8, k = 3;
  const MatrixXc g = random_matrix(5, m, k, 2e-5);
  const MatrixXc hj = random_matrix(6, m, 1, 4e-6);
  MatrixXc w;
  ASSERT_TRUE(zf_combiner(g, w));
  const Eigen::VectorXd p = (Eigen::VectorXd(k) << 1.0, 2.0, 4.0).finished();
  const double pj = 2.5, noise = 1e-11;
  Eigen::VectorXd sinr;
  sinr_active(w, g, hj.col(0), pj, p, noise, sinr);
  for (int kk = 0; kk < k; ++kk) {
    const double expected =
        p[kk] * std::norm(inner(w, kk, g, kk)) / (pj * std::norm(inner(w, kk, hj, 0)) + noise * sq_norm(w, kk));
    EXPECT_LT(rel_err(sinr[kk], expected), 1e-12);
  }
}

TEST(Rate, ShannonValues) {
  EXPECT_DOUBLE_EQ(shannon_rate(2e6, 0.0), 0.0);
  EXPECT_NEAR(shannon_rate(2e6, 1.0), 2e6, 1e-6);
  EXPECT_NEAR(shannon_rate(2e6, 3.0), 4e6, 1e-6);
  EXPECT_NEAR(shannon_rate(1e6, 1023.0), 1e7, 1e-5);
  EXPECT_NEAR(shannon_rate(2e6, 100.0), 2e6 * std::log(101.0) / std::log(2.0), 1e-6);
}

// One fixed realisation of a small jammed scenario.
struct Realisation {
  MatrixXc w, g, jam;
  VectorXc hj;
  double noise = 0.0;
};

Realisation dirs_realisation() {
  ScenarioConfig c;
  c.seed = 31;
  c.num_ues = 3;
  c.ap_antennas = 8;
  c.airs_elements = 16;
  c.dirs_elements = 64;
  const Scenario sc(c);
  State st = sc.initial_state();
  begin_interval(sc, st);
  ShortAction a;
  a.offload_ratio = Eigen::VectorXd::Constant(3, 0.5);
  a.airs_phase = Eigen::VectorXd::Zero(16);
  Outcome out;
  evaluate(sc, st, a, out);
  return {out.w, out.g, st.jam, VectorXc(), c.noise_w};
}

Realisation aj_realisation() {
  ScenarioConfig c;
  c.seed = 31;
  c.num_ues = 3;
  c.ap_antennas = 8;
  c.airs_elements = 16;
  c.dirs_elements = 64;
  c.jammer = JammerKind::kActive;
  const Scenario sc(c);
  State st = sc.initial_state();
  begin_interval(sc, st);
  ShortAction a;
  a.offload_ratio = Eigen::VectorXd::Constant(3, 0.5);
  a.airs_phase = Eigen::VectorXd::Zero(16);
  Outcome out;
  evaluate(sc, st, a, out);
  return {out.w, out.g, MatrixXc(), st.ch.h_aj, c.noise_w};
}

TEST(Sinr, DirsSaturatesAtAnalyticLimit) {
  const Realisation r = dirs_realisation();
  ASSERT_EQ(r.jam.cols(), 3);
  ASSERT_GT(r.jam.cwiseAbs().maxCoeff(), 0.0);
  for (int k = 0; k < 3; ++k) {
    // With equal powers p -> inf: Gamma_k -> |w_k^H g_k|^2 / sum_i |w_k^H h_D,i|^2,
    // and |w_k^H g_k| = 1 under ZF.
    double leak = 0.0;
    for (int i = 0; i < 3; ++i) leak += std::norm(inner(r.w, k, r.jam, i));
    const double limit = 1.0 / leak;
    double prev = 0.0;
    for (double p : {1e-3, 1e-2, 0.1, 1.0, 4.0, 20.0, 1e2, 1e4, 1e6}) {
      Eigen::VectorXd sinr;
      sinr_dirs(r.w, r.g, r.jam, Eigen::VectorXd::Constant(3, p), r.noise, sinr);
      EXPECT_GT(sinr[k], prev) << "k=" << k << " p=" << p;
      EXPECT_LT(sinr[k], limit) << "k=" << k << " p=" << p;
      prev = sinr[k];
      if (p == 1e6) {
        EXPECT_LT(rel_err(sinr[k], limit), 1e-4) << "k=" << k;
      }
    }
  }
}

TEST(Sinr, ActiveJammerSinrIsLinearInPower) {
  const Realisation r = aj_realisation();
  ASSERT_EQ(r.hj.size(), 8);
  ASSERT_GT(r.hj.cwiseAbs().maxCoeff(), 0.0);
  const double pj = 1.0;
  Eigen::VectorXd s1;
  sinr_active(r.w, r.g, r.hj, pj, Eigen::VectorXd::Constant(3, 1.0), r.noise, s1);
  for (double p : {0.5, 1.58, 4.0, 20.0, 1e3, 1e6}) {
    Eigen::VectorXd a, b;
    sinr_active(r.w, r.g, r.hj, pj, Eigen::VectorXd::Constant(3, p), r.noise, a);
    sinr_active(r.w, r.g, r.hj, pj, Eigen::VectorXd::Constant(3, 2.0 * p), r.noise, b);
    for (int k = 0; k < 3; ++k) {
      EXPECT_LT(rel_err(b[k], 2.0 * a[k]), 1e-12) << "p=" << p;
      EXPECT_LT(rel_err(a[k], p * s1[k]), 1e-12) << "p=" << p;  // no saturation at all
    }
  }
}

}  // namespace
}  // namespace airs::env
