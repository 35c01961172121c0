// Model-based AIRS phases (majorisation-minimisation) and the model-based
// short action (optimizer.hpp).
//
// The objective sum_k ||g_k||^2 is recomputed by explicit loops; the single-
// element case has a closed-form optimum (f(theta) = A + 2|c| cos(theta - phi),
// recovered from three evaluations); monotonicity is checked to 1e-9 relative;
// ratios are compared with a brute-force grid of step 1e-5 (1e-6 relative).
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>

#include <gtest/gtest.h>

#include "airs/env/link.hpp"
#include "airs/env/optimizer.hpp"
#include "airs/env/random.hpp"

namespace airs::env {
namespace {

ScenarioConfig small_config(std::uint64_t seed, int na = 32) {
  ScenarioConfig c;
  c.seed = seed;
  c.num_ues = 3;
  c.ap_antennas = 8;
  c.airs_elements = na;
  c.dirs_elements = 64;
  return c;
}

State drawn_state(const Scenario& sc, int step) {
  State st = sc.initial_state();
  st.clock.short_index = step % sc.config().short_per_long;
  st.clock.long_index = (step / sc.config().short_per_long) % sc.config().long_per_episode;
  begin_interval(sc, st);
  return st;
}

Eigen::VectorXd random_phases(int n, std::uint64_t seed) {
  Rng rng = make_stream(seed, Stream::kAction, 1);
  Eigen::VectorXd p(n);
  for (int i = 0; i < n; ++i) p[i] = rng.uniform(0.0, 2.0 * M_PI);
  return p;
}

// sum_k || h_US,k + H_AS^H diag(e^{j theta}) h_UA,k ||^2 by loops.
double direct_power(const State& st, const Eigen::VectorXd& theta) {
  const Eigen::Index m = st.ch.h_us.rows(), k_ues = st.ch.h_us.cols(), na = st.ch.h_ua.rows();
  double total = 0.0;
  for (Eigen::Index k = 0; k < k_ues; ++k)
    for (Eigen::Index j = 0; j < m; ++j) {
      Complex g = st.ch.h_us(j, k);
      for (Eigen::Index n = 0; n < na; ++n)
        g += std::conj(st.ch.h_as(n, j)) * std::polar(1.0, theta[n]) * st.ch.h_ua(n, k);
      total += std::norm(g);
    }
  return total;
}

TEST(AirsPhases, ObjectiveMatchesDirectSum) {
  const Scenario sc(small_config(1));
  const State st = drawn_state(sc, 0);
  for (std::uint64_t s = 0; s < 5; ++s) {
    const Eigen::VectorXd th = random_phases(32, s);
    const double f = direct_power(st, th);
    EXPECT_NEAR(legitimate_channel_power(st, th), f, 1e-12 * f);
  }
}

TEST(AirsPhases, ImprovesOverZeroAndRandomPhases) {
  double sum_opt = 0.0, sum_zero = 0.0, sum_rand = 0.0;
  int beats_random = 0;
  const int realisations = 20;
  for (int r = 0; r < realisations; ++r) {
    const Scenario sc(small_config(100 + r));
    const State st = drawn_state(sc, r);
    const Eigen::VectorXd opt = optimize_airs_phases(st);
    ASSERT_EQ(opt.size(), 32);
    for (int n = 0; n < 32; ++n) ASSERT_TRUE(std::isfinite(opt[n]));
    const double f_opt = direct_power(st, opt);
    const double f_zero = direct_power(st, Eigen::VectorXd::Zero(32));
    const double f_rand = direct_power(st, random_phases(32, 1000 + r));
    EXPECT_GT(f_opt, f_zero) << "realisation " << r;
    beats_random += (f_opt > f_rand);
    sum_opt += f_opt;
    sum_zero += f_zero;
    sum_rand += f_rand;
  }
  EXPECT_GT(sum_opt, sum_zero);
  EXPECT_GT(sum_opt, sum_rand);
  EXPECT_EQ(beats_random, realisations);
}

TEST(AirsPhases, MoreIterationsNeverDecreaseTheObjective) {
  for (int r = 0; r < 10; ++r) {
    const Scenario sc(small_config(200 + r));
    const State st = drawn_state(sc, r);
    double prev = -1.0;
    for (int it : {0, 1, 2, 5, 10, 25, 60}) {
      const double f = direct_power(st, optimize_airs_phases(st, it));
      EXPECT_GE(f, prev * (1.0 - 1e-9)) << "realisation " << r << " iterations " << it;
      prev = f;
    }
  }
}

TEST(AirsPhases, SingleElementReachesClosedFormOptimum) {
  // With one element f(theta) = A + 2 Re(e^{j theta} c): A = (f(0) + f(pi)) / 2,
  // Re c = (f(0) - f(pi)) / 4, Im c = (A - f(pi/2)) / 2; max f = A + 2|c|.
  for (int r = 0; r < 10; ++r) {
    const Scenario sc(small_config(300 + r, 1));
    const State st = drawn_state(sc, r);
    auto f = [&](double th) { return direct_power(st, Eigen::VectorXd::Constant(1, th)); };
    const double f0 = f(0.0), fpi = f(M_PI), fhalf = f(M_PI / 2.0);
    const double a = 0.5 * (f0 + fpi);
    const std::complex<double> c((f0 - fpi) / 4.0, (a - fhalf) / 2.0);
    const double best = a + 2.0 * std::abs(c);
    const double got = f(optimize_airs_phases(st)[0]);
    // Tolerance: the AIRS term 2|c| is ~1e-3 of A; compare to 1e-9 of it.
    EXPECT_NEAR(got, best, 1e-9 * 2.0 * std::abs(c) + 1e-12 * best) << "realisation " << r;
  }
}

TEST(AirsPhases, ConvergedPhasesAreCoordinatewiseOptimal) {
  // At a fixed point of the MM map each element already sits at the maximum
  // of f along its own phase, f(theta_n) = A_n + 2|c_n| cos(theta_n - phi_n).
  const Scenario sc(small_config(400, 16));
  const State st = drawn_state(sc, 3);
  const Eigen::VectorXd opt = optimize_airs_phases(st, 400);
  const double f_opt = direct_power(st, opt);
  const double airs_effect = f_opt - direct_power(st, Eigen::VectorXd::Zero(16));
  ASSERT_GT(airs_effect, 0.0);
  for (int n = 0; n < 16; ++n) {
    auto f = [&](double th) {
      Eigen::VectorXd p = opt;
      p[n] = th;
      return direct_power(st, p);
    };
    const double f0 = f(0.0), fpi = f(M_PI), fhalf = f(M_PI / 2.0);
    const double a = 0.5 * (f0 + fpi);
    const double best_n = a + 2.0 * std::abs(std::complex<double>((f0 - fpi) / 4.0, (a - fhalf) / 2.0));
    EXPECT_LE(best_n - f_opt, 1e-6 * airs_effect) << "element " << n;
  }
}

TEST(AirsPhases, NoAirsGivesNoPhases) {
  const Scenario sc(small_config(500, 0));
  const State st = drawn_state(sc, 0);
  EXPECT_EQ(optimize_airs_phases(st).size(), 0);
}

// U(chi) from DESIGN §1.3, independent of offload_cost().
double hand_utility(const TaskParams& t, double l, double r, double chi) {
  const double t_l = (1.0 - chi) * l * t.cycles_per_bit / t.f_local_hz;
  const double e_l = t.kappa * (1.0 - chi) * l * t.cycles_per_bit * t.f_local_hz * t.f_local_hz;
  double t_o = 0.0, e_o = 0.0;
  if (chi > 0.0) {
    if (r <= 0.0) return 0.0;
    t_o = chi * l * t.cycles_per_bit / t.f_server_hz + chi * l / r;
    e_o = t.tx_power_w * chi * l / r;
  }
  return std::max(t_l, t_o) >= t.t_max_s ? 0.0 : l / (e_l + e_o);
}

TEST(ModelBasedAction, RatiosAreGridOptimalGivenRates) {
  int positive = 0;
  for (double t_max : {3e-3, 8e-3}) {
    for (int r = 0; r < 4; ++r) {
      ScenarioConfig cfg = small_config(600 + r);
      cfg.t_max_s = t_max;
      const Scenario sc(cfg);
      const State st = drawn_state(sc, r);
      Outcome out;
      const ShortAction a = model_based_action(sc, st, &out);
      EXPECT_EQ(validate_short_action(sc, a), "");
      EXPECT_EQ(a.airs_phase, optimize_airs_phases(sc, st, PhaseObjective::kZfSumRate));
      // The returned outcome is the evaluation of the returned action.
      Outcome check;
      evaluate(sc, st, a, check);
      EXPECT_EQ(out.rate_bps, check.rate_bps);
      EXPECT_EQ(out.utility, check.utility);
      for (int k = 0; k < 3; ++k) {
        ASSERT_GE(a.offload_ratio[k], 0.0);
        ASSERT_LE(a.offload_ratio[k], 1.0);
        const TaskParams task = sc.task(k);
        const double l = st.workload_bits[k], rate = out.rate_bps[k];
        double best = 0.0;
        for (int i = 0; i <= 100000; ++i) best = std::max(best, hand_utility(task, l, rate, i * 1e-5));
        EXPECT_GE(out.utility[k], best * (1.0 - 1e-6)) << "T_max " << t_max << " r " << r << " k " << k;
        positive += (out.utility[k] > 0.0);
      }
    }
  }
  EXPECT_GE(positive, 6);  // the comparison is not vacuous
}

TEST(ModelBasedAction, WorksWithoutOutcome) {
  const Scenario sc(small_config(700));
  const State st = drawn_state(sc, 1);
  Outcome out;
  const ShortAction a = model_based_action(sc, st, &out);
  const ShortAction b = model_based_action(sc, st);
  EXPECT_EQ(a.offload_ratio, b.offload_ratio);
  EXPECT_EQ(a.airs_phase, b.airs_phase);
}

// ---------------------------------------------------------------- ZF sum rate

// The physics scale: p / sigma^2 of the paper (2 dBW over -80 dBm).
Eigen::VectorXd paper_snr(int k) { return Eigen::VectorXd::Constant(k, dbw_to_w(2.0) / dbm_to_w(-80.0)); }

// sum_k log2(1 + SNR_k) from the project's own ZF combiner and SINR with no
// jamming: independent of zf_sum_rate's Cholesky inverse.
double zf_rate_by_combiner(const State& st, const Eigen::VectorXd& theta, const Eigen::VectorXd& snr) {
  MatrixXc g, w;
  effective_channel(st, theta, g);
  if (!zf_combiner(g, w)) return -std::numeric_limits<double>::infinity();
  Eigen::VectorXd sinr;
  sinr_dirs(w, g, MatrixXc(g.rows(), 0), snr, 1.0, sinr);
  double f = 0.0;
  for (Eigen::Index k = 0; k < sinr.size(); ++k) f += std::log2(1.0 + sinr[k]);
  return f;
}

PilotCsi csi_of(const State& st) { return PilotCsi{st.ch.h_us, st.ch.h_ua, st.ch.h_as}; }

TEST(ZfSumRate, ObjectiveMatchesCombinerSinr) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const Scenario sc(small_config(seed));
    const State st = drawn_state(sc, 0);
    const Eigen::VectorXd snr = paper_snr(3);
    for (std::uint64_t s = 0; s < 3; ++s) {
      const Eigen::VectorXd th = random_phases(32, 10 * seed + s);
      const double want = zf_rate_by_combiner(st, th, snr);
      EXPECT_NEAR(zf_sum_rate(csi_of(st), th, snr), want, 1e-10 * std::abs(want));
    }
  }
}

TEST(ZfSumRate, GradientMatchesFiniteDifferences) {
  const Scenario sc(small_config(3, 16));
  const State st = drawn_state(sc, 2);
  // A blocked direct link, so the AIRS moves the objective visibly.
  const MatrixXc h_us = st.ch.h_us * 1e-2;
  const PilotCsi csi{h_us, st.ch.h_ua, st.ch.h_as};
  const Eigen::VectorXd snr = paper_snr(3) * 1e4;
  const Eigen::VectorXd th = random_phases(16, 5);
  Eigen::VectorXd grad;
  const double f = zf_sum_rate_gradient(csi, th, snr, grad);
  EXPECT_DOUBLE_EQ(f, zf_sum_rate(csi, th, snr));
  ASSERT_EQ(grad.size(), 16);
  const double h = 1e-6;
  for (int n = 0; n < 16; ++n) {
    Eigen::VectorXd a = th, b = th;
    a[n] += h;
    b[n] -= h;
    const double fd = (zf_sum_rate(csi, a, snr) - zf_sum_rate(csi, b, snr)) / (2.0 * h);
    EXPECT_NEAR(grad[n], fd, 1e-6 * grad.cwiseAbs().maxCoeff()) << "element " << n;
  }
  EXPECT_GT(grad.cwiseAbs().maxCoeff(), 0.0);
}

TEST(ZfSumRate, NeverBelowChannelPowerOptimiser) {
  // Seeded instances at the paper's scale and with a blocked direct link,
  // where the two objectives disagree most.
  int strictly_better = 0, instances = 0;
  for (double block : {1.0, 1e-2}) {
    for (int r = 0; r < 12; ++r) {
      const Scenario sc(small_config(200 + r));
      State st = drawn_state(sc, r);
      st.ch.h_us *= block;
      const Eigen::VectorXd snr = paper_snr(3) / (block * block) * 1e-2;
      const double f_mm = zf_sum_rate(csi_of(st), optimize_airs_phases(st), snr);
      const double f_zf = zf_sum_rate(csi_of(st), optimize_airs_phases_zf(st, snr), snr);
      EXPECT_GE(f_zf, f_mm * (1.0 - 1e-12)) << "block " << block << " r " << r;
      strictly_better += f_zf > f_mm * (1.0 + 1e-6);
      ++instances;
    }
  }
  EXPECT_GE(strictly_better, instances / 2);  // the optimiser does something beyond its start
}

TEST(ZfSumRate, EqualsExhaustiveSearchOnTinyInstances) {
  // N_A = 2 and 3 phases, K = 2 UEs, M = 2 antennas; the grid's best point is
  // within curvature * step^2 of the true optimum.
  for (int na : {2, 3}) {
    const int steps = na == 2 ? 720 : 100;
    for (int r = 0; r < 3; ++r) {
      ScenarioConfig cfg = small_config(300 + r, na);
      cfg.num_ues = 2;
      cfg.ap_antennas = 2;
      const Scenario sc(cfg);
      State st = drawn_state(sc, r);
      st.ch.h_us *= 1e-2;  // direct and cascaded paths of similar strength: a non-trivial landscape
      const Eigen::VectorXd snr = Eigen::VectorXd::Constant(2, 1e2) / st.ch.h_us.squaredNorm();
      const PilotCsi csi = csi_of(st);
      double grid_best = -std::numeric_limits<double>::infinity();
      Eigen::VectorXd th(na);
      const long total = static_cast<long>(std::pow(steps, na));
      for (long i = 0; i < total; ++i) {
        long rest = i;
        for (int n = 0; n < na; ++n) {
          th[n] = 2.0 * M_PI * static_cast<double>(rest % steps) / steps;
          rest /= steps;
        }
        grid_best = std::max(grid_best, zf_sum_rate(csi, th, snr));
      }
      const double ours = zf_sum_rate(csi, optimize_airs_phases_zf(st, snr, ZfRateOptions{200, 1e-12}), snr);
      const double tol = na == 2 ? 1e-4 : 2e-3;  // relative: grid spacing 0.5 and 3.6 degrees
      EXPECT_GE(ours, grid_best * (1.0 - 1e-9)) << "N_A " << na << " r " << r;
      EXPECT_LE(ours, grid_best * (1.0 + tol)) << "N_A " << na << " r " << r;
    }
  }
}

TEST(PhaseObjective, ParsesBothNamesAndRejectsOthers) {
  EXPECT_EQ(parse_phase_objective("channel_power", "k"), PhaseObjective::kChannelPower);
  EXPECT_EQ(parse_phase_objective("zf_sum_rate", "k"), PhaseObjective::kZfSumRate);
  EXPECT_STREQ(phase_objective_name(PhaseObjective::kZfSumRate), "zf_sum_rate");
  EXPECT_THROW(parse_phase_objective("mm", "physics.phase_optimizer"), ConfigError);
}

}  // namespace
}  // namespace airs::env
