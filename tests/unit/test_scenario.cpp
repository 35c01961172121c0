// The simulator step: channel statistics, DIRS slots, evaluate() against an
// independent recomputation, the jam-free limit, the two-timescale clock and
// action validation (scenario.hpp; DESIGN §1.1, §1.3).
//
// Fading statistics use fixed seeds and 5-standard-error bounds derived from
// the channel model (Rayleigh |h|^2/g ~ Exp(1); Rician |h|^2/g has variance
// (1 + 2k)/(k + 1)^2). Deterministic recomputations use 1e-9 relative (ZF by
// SVD vs. Cholesky) or 1e-12 relative.
#include <array>
#include <cmath>
#include <limits>
#include <complex>
#include <string>
#include <vector>

#include <Eigen/SVD>
#include <gtest/gtest.h>

#include "airs/env/random.hpp"
#include "airs/env/scenario.hpp"

namespace airs::env {
namespace {

constexpr double kSigmas = 5.0;

ScenarioConfig small_config(std::uint64_t seed = 5) {
  ScenarioConfig c;
  c.seed = seed;
  c.num_ues = 3;
  c.ap_antennas = 8;
  c.airs_elements = 16;
  c.dirs_elements = 64;
  return c;
}

ShortAction action_for(const Scenario& sc, double ratio, std::uint64_t phase_seed) {
  ShortAction a;
  a.offload_ratio = Eigen::VectorXd::Constant(sc.num_ues(), ratio);
  a.airs_phase.resize(sc.airs_elements());
  Rng rng = make_stream(phase_seed, Stream::kAction, 0);
  for (int n = 0; n < sc.airs_elements(); ++n) a.airs_phase[n] = rng.uniform(0.0, 2.0 * M_PI);
  return a;
}

// Accumulates entry means and mean power of a channel normalised by sqrt(g).
struct ChannelStats {
  MatrixXc sum;
  Eigen::VectorXd col_power;  // per column (UE or AP antenna)
  long count = 0;             // number of matrices
  void add(const MatrixXc& h, const Eigen::VectorXd& col_gain) {
    MatrixXc n = h;
    for (Eigen::Index k = 0; k < h.cols(); ++k) n.col(k) /= std::sqrt(col_gain[k]);
    if (count == 0) {
      sum = MatrixXc::Zero(h.rows(), h.cols());
      col_power = Eigen::VectorXd::Zero(h.cols());
    }
    sum += n;
    col_power += n.colwise().squaredNorm().transpose();
    ++count;
  }
  // E|h|^2 / g over the entries of column k.
  double mean_power(Eigen::Index k) const { return col_power[k] / (double(count) * double(sum.rows())); }
  MatrixXc mean() const { return sum / double(count); }
};

void expect_rician(const ChannelStats& s, const MatrixXc& los, double k, const std::string& name) {
  const double n = double(s.count);
  const double rows = double(s.sum.rows());
  // E|h|^2 = g, for every column (each UE has its own g).
  const double power_se = std::sqrt((1.0 + 2.0 * k) / ((k + 1.0) * (k + 1.0)) / (n * rows));
  for (Eigen::Index c = 0; c < s.sum.cols(); ++c) EXPECT_NEAR(s.mean_power(c), 1.0, kSigmas * power_se) << name << " column " << c;
  // E h = sqrt(g k / (k + 1)) LoS; each part of the NLoS mean has SE sqrt(1/(2(k+1)n)).
  const double mean_se = std::sqrt(1.0 / (2.0 * (k + 1.0) * n));
  const MatrixXc err = s.mean() - std::sqrt(k / (k + 1.0)) * los;
  int bad = 0;
  for (Eigen::Index i = 0; i < err.size(); ++i) {
    bad += std::abs(err.data()[i].real()) > kSigmas * mean_se;
    bad += std::abs(err.data()[i].imag()) > kSigmas * mean_se;
  }
  EXPECT_EQ(bad, 0) << name << ": entry means off the LoS term";
}

void expect_rayleigh(const ChannelStats& s, const std::string& name) {
  const double n = double(s.count), rows = double(s.sum.rows());
  for (Eigen::Index c = 0; c < s.sum.cols(); ++c)
    EXPECT_NEAR(s.mean_power(c), 1.0, kSigmas / std::sqrt(n * rows)) << name << " column " << c;
  const double mean_se = std::sqrt(0.5 / n);
  EXPECT_LT(s.mean().cwiseAbs().maxCoeff(), kSigmas * std::sqrt(2.0) * mean_se) << name;
}

TEST(Fading, MeanPowersEqualPathLossGains) {
  ScenarioConfig cfg = small_config(101);
  cfg.rician_k_ds = 10.0;
  cfg.rician_k_ua = 4.0;  // distinct factors catch a mixed-up k
  cfg.rician_k_as = 2.0;
  const Scenario sc(cfg);
  State st = sc.initial_state();
  const int k_ues = cfg.num_ues;
  Eigen::VectorXd g_us(k_ues), g_ud(k_ues), g_ua(k_ues);
  for (int k = 0; k < k_ues; ++k) {
    g_us[k] = std::pow(10.0, -sc.path_loss_us_db()[k] / 10.0);
    g_ud[k] = std::pow(10.0, -sc.path_loss_ud_db()[k] / 10.0);
    g_ua[k] = std::pow(10.0, -st.airs.path_loss_ua_db[k] / 10.0);
  }
  const double g_ds = std::pow(10.0, -sc.path_loss_ds_db() / 10.0);
  const double g_as = std::pow(10.0, -st.airs.path_loss_as_db / 10.0);
  ChannelStats us, ud, ds, ua, as;
  const int draws = 3000;
  for (int t = 0; t < draws; ++t) {
    st.clock.episode = t;
    begin_interval(sc, st);
    us.add(st.ch.h_us, g_us);
    ud.add(st.ch.h_ud, g_ud);
    ds.add(st.ch.h_ds, Eigen::VectorXd::Constant(cfg.ap_antennas, g_ds));
    ua.add(st.ch.h_ua, g_ua);
    as.add(st.ch.h_as, Eigen::VectorXd::Constant(cfg.ap_antennas, g_as));
  }
  expect_rayleigh(us, "H_US");
  expect_rayleigh(ud, "H_UD");
  expect_rician(ds, sc.los_ds(), cfg.rician_k_ds, "H_DS");
  expect_rician(ua, st.airs.los_ua, cfg.rician_k_ua, "H_UA");
  expect_rician(as, st.airs.los_as, cfg.rician_k_as, "H_AS");
}

TEST(Fading, ActiveJammerChannelPower) {
  ScenarioConfig cfg = small_config(202);
  cfg.jammer = JammerKind::kActive;
  cfg.aj_position = Vec3(200.0, 200.0, 0.0);
  const Scenario sc(cfg);
  State st = sc.initial_state();
  // Path loss of the UE law at 200 sqrt(2) m, computed by hand.
  const double g = std::pow(10.0, -(32.6 + 30.0 * std::log10(200.0 * std::sqrt(2.0))) / 10.0);
  ChannelStats aj;
  for (int t = 0; t < 4000; ++t) {
    st.clock.episode = t;
    begin_interval(sc, st);
    ASSERT_EQ(st.ch.h_aj.size(), cfg.ap_antennas);
    ASSERT_EQ(st.jam.cols(), 0);  // no DIRS term with an active jammer
    aj.add(MatrixXc(st.ch.h_aj), Eigen::VectorXd::Constant(1, g));
  }
  expect_rayleigh(aj, "h_J");
}

TEST(Dirs, SlotStatesCoefficientsAndJammingChannel) {
  const ScenarioConfig cfg = small_config(303);
  const Scenario sc(cfg);
  State st = sc.initial_state();
  const int nd = cfg.dirs_elements, m = cfg.ap_antennas, k_ues = cfg.num_ues;
  long ones = 0, total = 0, agree = 0;
  Eigen::VectorXi prev;
  for (int t = 0; t < 400; ++t) {
    st.clock.episode = t;
    begin_interval(sc, st);
    ASSERT_EQ(st.dirs_state.size(), nd);
    for (int i = 0; i < nd; ++i) {
      const int s = st.dirs_state[i];
      ASSERT_TRUE(s == 0 || s == 1);
      ones += s;
      ++total;
      if (t > 0) agree += (s == prev[i]);
    }
    prev = st.dirs_state;
    if (t % 50 == 0) {
      // Coefficients are rho e^{j theta} of the drawn state (30 deg, 0.5) / (120 deg, 0.8).
      for (int i = 0; i < nd; ++i) {
        const Complex expected = st.dirs_state[i] == 0 ? std::polar(0.5, M_PI / 6.0) : std::polar(0.8, 2.0 * M_PI / 3.0);
        ASSERT_NEAR(std::abs(st.dirs_coeff[i] - expected), 0.0, 1e-15);
      }
      // h_D,k = H_DS^H Theta_D H_UD[:, k], by an explicit triple loop.
      ASSERT_EQ(st.jam.rows(), m);
      ASSERT_EQ(st.jam.cols(), k_ues);
      for (int k = 0; k < k_ues; ++k)
        for (int j = 0; j < m; ++j) {
          Complex s(0.0, 0.0);
          for (int i = 0; i < nd; ++i) s += std::conj(st.ch.h_ds(i, j)) * st.dirs_coeff[i] * st.ch.h_ud(i, k);
          EXPECT_LT(std::abs(st.jam(j, k) - s), 1e-12 * std::abs(s) + 1e-30);
        }
    }
  }
  // Each state with probability 1/2, independently per slot.
  EXPECT_NEAR(ones / double(total), 0.5, kSigmas * 0.5 / std::sqrt(double(total)));
  const double pairs = double(nd) * 399.0;
  EXPECT_NEAR(agree / pairs, 0.5, kSigmas * 0.5 / std::sqrt(pairs));
}

TEST(Dirs, ThreeStatesAreEquiprobable) {
  ScenarioConfig cfg = small_config(404);
  cfg.dirs_states = {{0.0, 0.2}, {1.0, 0.6}, {2.0, 1.0}};
  const Scenario sc(cfg);
  State st = sc.initial_state();
  std::array<long, 3> count{};
  for (int t = 0; t < 300; ++t) {
    st.clock.episode = t;
    begin_interval(sc, st);
    for (int i = 0; i < cfg.dirs_elements; ++i) {
      ASSERT_GE(st.dirs_state[i], 0);
      ASSERT_LT(st.dirs_state[i], 3);
      ++count[st.dirs_state[i]];
      ASSERT_NEAR(std::abs(st.dirs_coeff[i] - std::polar(cfg.dirs_states[st.dirs_state[i]].amplitude,
                                                         cfg.dirs_states[st.dirs_state[i]].phase_rad)),
                  0.0, 1e-15);
    }
  }
  const double n = 300.0 * cfg.dirs_elements, p = 1.0 / 3.0;
  for (long c : count) EXPECT_NEAR(c / n, p, kSigmas * std::sqrt(p * (1 - p) / n));
}

TEST(Workload, UniformBetweenBounds) {
  ScenarioConfig cfg = small_config(505);
  const Scenario sc(cfg);
  State st = sc.initial_state();
  EXPECT_EQ(st.workload_bits, Eigen::VectorXd::Zero(3));
  double sum = 0.0;
  const int n = 3000;
  for (int t = 0; t < n; ++t) {
    st.clock.short_index = t % 10;
    st.clock.long_index = (t / 10) % 10;
    st.clock.episode = t / 100;
    begin_interval(sc, st);
    for (int k = 0; k < 3; ++k) {
      ASSERT_GE(st.workload_bits[k], 20e3);
      ASSERT_LT(st.workload_bits[k], 40e3);
      sum += st.workload_bits[k];
    }
  }
  EXPECT_NEAR(sum / (3.0 * n), 30e3, kSigmas * 20e3 / std::sqrt(12.0 * 3.0 * n));
}

// --- evaluate() -------------------------------------------------------------

// Every output of evaluate() recomputed from the state's channels by loops,
// with W from an SVD pseudo-inverse and the costs from DESIGN §1.3.
void expect_evaluate_matches_independent(const Scenario& sc, const State& st, const ShortAction& a) {
  const ScenarioConfig& cfg = sc.config();
  const int m = cfg.ap_antennas, k_ues = cfg.num_ues, na = cfg.airs_elements;
  Outcome out;
  evaluate(sc, st, a, out);

  MatrixXc g = st.ch.h_us;
  for (int k = 0; k < k_ues; ++k)
    for (int j = 0; j < m; ++j)
      for (int n = 0; n < na; ++n)
        g(j, k) += std::conj(st.ch.h_as(n, j)) * std::polar(1.0, a.airs_phase[n]) * st.ch.h_ua(n, k);
  EXPECT_LT((out.g - g).norm(), 1e-12 * g.norm());

  Eigen::JacobiSVD<MatrixXc> svd(g, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const MatrixXc w = (svd.matrixV() * svd.singularValues().cwiseInverse().asDiagonal() * svd.matrixU().adjoint()).adjoint();
  EXPECT_LT((out.w - w).norm(), 1e-9 * w.norm());
  // W^H G = I.
  EXPECT_LT((out.w.adjoint() * out.g - MatrixXc::Identity(k_ues, k_ues)).cwiseAbs().maxCoeff(), 1e-9);

  double reward = 0.0;
  for (int k = 0; k < k_ues; ++k) {
    const double p_k = cfg.tx_power_w[k];
    double interference = 0.0, wn = 0.0;
    Complex wg(0.0, 0.0);
    for (int j = 0; j < m; ++j) {
      wn += std::norm(w(j, k));
      wg += std::conj(w(j, k)) * g(j, k);
    }
    if (cfg.jammer == JammerKind::kDirs) {
      for (int i = 0; i < k_ues; ++i) {
        Complex s(0.0, 0.0);
        for (int j = 0; j < m; ++j) s += std::conj(w(j, k)) * st.jam(j, i);
        interference += cfg.tx_power_w[i] * std::norm(s);
      }
    } else if (cfg.jammer == JammerKind::kActive) {
      Complex s(0.0, 0.0);
      for (int j = 0; j < m; ++j) s += std::conj(w(j, k)) * st.ch.h_aj[j];
      interference = cfg.aj_power_w * std::norm(s);
    }
    const double sinr = p_k * std::norm(wg) / (interference + cfg.noise_w * wn);
    EXPECT_NEAR(out.sinr[k], sinr, 1e-9 * sinr) << "k=" << k;
    const double rate = cfg.bandwidth_hz * std::log(1.0 + sinr) / std::log(2.0);
    EXPECT_NEAR(out.rate_bps[k], rate, 1e-9 * rate) << "k=" << k;

    const double l = st.workload_bits[k], chi = a.offload_ratio[k], f_l = cfg.f_local_hz[k];
    const double t_l = (1 - chi) * l * cfg.cycles_per_bit / f_l;
    const double e_l = cfg.kappa * (1 - chi) * l * cfg.cycles_per_bit * f_l * f_l;
    const double t_o = chi * l * cfg.cycles_per_bit / cfg.f_server_hz + chi * l / rate;
    const double e_o = p_k * chi * l / rate;
    const double lat = std::max(t_l, t_o);
    const double varrho = lat < cfg.t_max_s ? 1.0 : 0.0;
    const double u = varrho * l / (e_l + e_o);
    const double r_out = rate >= cfg.r_min_bps ? 0.0 : -(cfg.r_min_bps - rate) / cfg.r_min_bps;
    EXPECT_NEAR(out.t_local_s[k], t_l, 1e-12 * t_l);
    EXPECT_NEAR(out.t_offload_s[k], t_o, 1e-9 * t_o);
    EXPECT_NEAR(out.latency_s[k], lat, 1e-9 * lat);
    EXPECT_NEAR(out.energy_local_j[k], e_l, 1e-12 * e_l);
    EXPECT_NEAR(out.energy_offload_j[k], e_o, 1e-9 * e_o);
    EXPECT_NEAR(out.energy_j[k], e_l + e_o, 1e-9 * (e_l + e_o));
    EXPECT_EQ(out.penalty[k], varrho);
    EXPECT_NEAR(out.utility[k], u, 1e-9 * u);
    EXPECT_NEAR(out.r_out[k], r_out, 1e-9);
    reward += cfg.lambda1 * u + cfg.lambda2 * r_out;
  }
  EXPECT_NEAR(out.reward, reward, 1e-9 * std::abs(reward) + 1e-12);
}

TEST(Evaluate, PaperScenarioMatchesIndependentRecomputation) {
  const Scenario sc(ScenarioConfig{});  // paper defaults, N_D = 1024, N_A = 128
  State st = sc.initial_state();
  begin_interval(sc, st);
  for (double ratio : {0.0, 0.55, 0.8, 1.0}) {
    SCOPED_TRACE(ratio);
    expect_evaluate_matches_independent(sc, st, action_for(sc, ratio, 9));
  }
}

TEST(Evaluate, SmallScenariosMatchIndependentRecomputation) {
  for (JammerKind kind : {JammerKind::kDirs, JammerKind::kActive, JammerKind::kNone}) {
    ScenarioConfig cfg = small_config(606);
    cfg.jammer = kind;
    cfg.tx_power_w = {0.5, 1.58, 4.0};
    cfg.f_local_hz = {2e9, 4e9, 5e9};
    cfg.t_max_s = 8e-3;  // some UEs meet the deadline, so utilities are non-zero
    cfg.r_min_bps = 4e6;
    const Scenario sc(cfg);
    State st = sc.initial_state();
    for (int t = 0; t < 5; ++t) {
      st.clock.short_index = t;
      begin_interval(sc, st);
      SCOPED_TRACE(::testing::Message() << "kind " << int(kind) << " t " << t);
      expect_evaluate_matches_independent(sc, st, action_for(sc, 0.2 * t, 100 + t));
    }
  }
}

// The AIRS phasors e^{j theta} of effective_channel(), one per AP antenna:
// with H_AS = I, H_UA = 1 and H_US = 0, g_j = e^{j theta_j}. Angles cover
// every quadrant boundary, large multiples of pi/2 and magnitudes past the
// range of the fast argument reduction.
TEST(EffectiveChannel, PhasorsMatchStdPolar) {
  std::vector<double> theta = {0.0, -0.0, 1e-300, M_PI / 4, M_PI / 2, 3 * M_PI / 4, M_PI, -M_PI / 2, -M_PI,
                               2 * M_PI, 6.283185307179586, 100.0 * M_PI, -1e3, 12345.678, 1048575.9,
                               1048576.0, -1048577.0, 3e6, 1e12, -7.5e15};
  Rng rng = make_stream(77, Stream::kExperiment, 0);
  for (int i = 0; i < 101; ++i) theta.push_back(rng.uniform(-40.0, 40.0));
  const int n = static_cast<int>(theta.size());
  State st;
  st.ch.h_us = MatrixXc::Zero(n, 1);
  st.ch.h_as = MatrixXc::Identity(n, n);
  st.ch.h_ua = MatrixXc::Ones(n, 1);
  MatrixXc g;
  effective_channel(st, Eigen::Map<const Eigen::VectorXd>(theta.data(), n), g);
  ASSERT_EQ(g.rows(), n);
  for (int j = 0; j < n; ++j) {
    EXPECT_LT(std::abs(g(j, 0) - std::polar(1.0, theta[j])), 4e-16) << "theta=" << theta[j];
  }
}

// Jamming channels and the effective channel against direct sums for sizes
// that leave remainders everywhere: UEs not a multiple of three, element
// counts not a multiple of the vector width or of the product block.
TEST(EffectiveChannel, ProductsMatchDirectSumsForUnevenSizes) {
  struct Size {
    int k, m, na, nd;
  };
  for (const Size z : {Size{1, 2, 1, 9}, Size{2, 3, 5, 25}, Size{4, 5, 7, 49}, Size{5, 6, 130, 300},
                       Size{7, 8, 257, 529}}) {
    ScenarioConfig cfg = small_config(900 + z.k);
    cfg.num_ues = z.k;
    cfg.ap_antennas = z.m;
    cfg.airs_elements = z.na;
    cfg.dirs_elements = z.nd;
    cfg.tx_power_w.assign(z.k, 1.0);
    cfg.f_local_hz.assign(z.k, 4e9);
    const Scenario sc(cfg);
    State st = sc.initial_state();
    begin_interval(sc, st);
    SCOPED_TRACE(::testing::Message() << "K " << z.k << " M " << z.m << " N_A " << z.na << " N_D " << z.nd);
    ASSERT_EQ(st.jam.rows(), z.m);
    ASSERT_EQ(st.jam.cols(), z.k);
    const ShortAction a = action_for(sc, 0.5, 31);
    MatrixXc g;
    effective_channel(st, a.airs_phase, g);
    for (int k = 0; k < z.k; ++k) {
      for (int j = 0; j < z.m; ++j) {
        Complex jam(0.0, 0.0), gain(0.0, 0.0);
        double jam_scale = 0.0, gain_scale = std::abs(st.ch.h_us(j, k));
        for (int i = 0; i < z.nd; ++i) {
          const Complex t = std::conj(st.ch.h_ds(i, j)) * st.dirs_coeff[i] * st.ch.h_ud(i, k);
          jam += t;
          jam_scale += std::abs(t);
        }
        for (int n = 0; n < z.na; ++n) {
          const Complex t = std::conj(st.ch.h_as(n, j)) * std::polar(1.0, a.airs_phase[n]) * st.ch.h_ua(n, k);
          gain += t;
          gain_scale += std::abs(t);
        }
        gain += st.ch.h_us(j, k);
        // Rounding is bounded by the sum of the magnitudes of the terms.
        EXPECT_LT(std::abs(st.jam(j, k) - jam), 1e-13 * jam_scale) << "j=" << j << " k=" << k;
        EXPECT_LT(std::abs(g(j, k) - gain), 1e-13 * gain_scale) << "j=" << j << " k=" << k;
      }
    }
  }
}

TEST(Evaluate, WhGIsIdentityAfterEvaluate) {
  const Scenario sc(ScenarioConfig{});
  State st = sc.initial_state();
  for (int t = 0; t < 5; ++t) {
    st.clock.short_index = t;
    begin_interval(sc, st);
    Outcome out;
    evaluate(sc, st, action_for(sc, 0.5, t), out);
    ASSERT_EQ(out.w.rows(), 12);
    ASSERT_EQ(out.w.cols(), 3);
    const MatrixXc wg = out.w.adjoint() * out.g;
    EXPECT_LT((wg - MatrixXc::Identity(3, 3)).norm(), 1e-9 * std::sqrt(3.0)) << "t=" << t;
  }
}

TEST(Evaluate, ZeroDirsAmplitudeEqualsJamFree) {
  ScenarioConfig silent = small_config(707);
  silent.dirs_states = {{M_PI / 6.0, 0.0}, {2.0 * M_PI / 3.0, 0.0}};
  ScenarioConfig none = small_config(707);
  none.jammer = JammerKind::kNone;
  const Scenario a(silent), b(none);
  State sa = a.initial_state(), sb = b.initial_state();
  for (int t = 0; t < 5; ++t) {
    sa.clock.short_index = sb.clock.short_index = t;
    begin_interval(a, sa);
    begin_interval(b, sb);
    ASSERT_EQ(sa.jam.cols(), 3);
    EXPECT_EQ(sa.jam.cwiseAbs().maxCoeff(), 0.0);
    const ShortAction act = action_for(a, 0.6, 40 + t);
    Outcome oa, ob;
    evaluate(a, sa, act, oa);
    evaluate(b, sb, act, ob);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(oa.sinr[k], ob.sinr[k], 1e-12 * ob.sinr[k]) << "t=" << t << " k=" << k;
      // Noise-limited ZF: Gamma_k = p_k / (sigma^2 ||w_k||^2).
      double wn = 0.0;
      for (int j = 0; j < 8; ++j) wn += std::norm(ob.w(j, k));
      const double expected = a.tx_power_w()[k] / (a.config().noise_w * wn);
      EXPECT_NEAR(ob.sinr[k], expected, 1e-12 * expected) << "t=" << t << " k=" << k;
    }
  }
}

TEST(Evaluate, DirsJammingLowersSinr) {
  // The same fading with the attack on: every UE's SINR drops.
  ScenarioConfig on = small_config(808), off = small_config(808);
  off.jammer = JammerKind::kNone;
  const Scenario a(on), b(off);
  State sa = a.initial_state(), sb = b.initial_state();
  begin_interval(a, sa);
  begin_interval(b, sb);
  const ShortAction act = action_for(a, 0.5, 1);
  Outcome oa, ob;
  evaluate(a, sa, act, oa);
  evaluate(b, sb, act, ob);
  for (int k = 0; k < 3; ++k) EXPECT_LT(oa.sinr[k], ob.sinr[k]);
}

TEST(Evaluate, NoAirsUsesDirectChannelOnly) {
  ScenarioConfig cfg = small_config(909);
  cfg.airs_elements = 0;
  const Scenario sc(cfg);
  State st = sc.initial_state();
  begin_interval(sc, st);
  EXPECT_EQ(st.ch.h_ua.rows(), 0);
  EXPECT_EQ(st.ch.h_as.rows(), 0);
  ShortAction a;
  a.offload_ratio = Eigen::VectorXd::Constant(3, 0.5);
  a.airs_phase.resize(0);
  EXPECT_EQ(validate_short_action(sc, a), "");
  Outcome out;
  evaluate(sc, st, a, out);
  EXPECT_EQ(out.g, st.ch.h_us);
}

TEST(Scenario, InitialStateAndAirsMove) {
  const ScenarioConfig cfg = small_config(1001);
  const Scenario sc(cfg);
  State st = sc.initial_state();
  EXPECT_EQ(st.clock.episode, 0);
  EXPECT_EQ(st.clock.long_index, 0);
  EXPECT_EQ(st.clock.short_index, 0);
  EXPECT_EQ(st.airs.position, cfg.airs_initial_position);
  EXPECT_EQ(st.prev_rate_bps, Eigen::VectorXd::Zero(3));
  const Vec3 p = cfg.grid.position(500);
  set_airs_position(sc, st, p);
  EXPECT_EQ(st.airs.position, p);
  const AirsGeometry ref = sc.airs_geometry(p);
  EXPECT_EQ(st.airs.los_as, ref.los_as);
  EXPECT_EQ(st.airs.los_ua, ref.los_ua);
  EXPECT_NEAR(st.airs.path_loss_as_db, 35.6 + 20.0 * std::log10(p.norm()), 1e-12);
  // The next interval's AIRS channels use the new geometry (AS path loss):
  // the LoS part of H_AS is sqrt(g k/(k+1)) a_N a_M^T, so its entries
  // scale by the new gain; check the average magnitude over many draws.
  double mag = 0.0;
  const int draws = 500;
  for (int t = 0; t < draws; ++t) {
    st.clock.episode = t;
    begin_interval(sc, st);
    mag += st.ch.h_as.squaredNorm() / double(st.ch.h_as.size());
  }
  const double g = std::pow(10.0, -st.airs.path_loss_as_db / 10.0);
  const double k = cfg.rician_k_as;
  const double se = std::sqrt((1.0 + 2.0 * k) / ((k + 1.0) * (k + 1.0)) / (draws * 16.0 * 8.0));
  EXPECT_NEAR(mag / draws / g, 1.0, kSigmas * se);
}

TEST(Scenario, ExtraLossScalesEachLinkExactly) {
  // Same seed: the extra loss x dB must multiply that link's draws by
  // 10^(-x/20) (LoS and NLoS parts alike) and touch nothing else.
  ScenarioConfig base = small_config(1050), lossy = small_config(1050);
  lossy.extra_loss_us_db = 3.0;
  lossy.extra_loss_ud_db = 1.0;
  lossy.extra_loss_ds_db = 2.0;
  lossy.extra_loss_ua_db = 4.0;
  lossy.extra_loss_as_db = 5.0;
  const Scenario a(base), b(lossy);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(b.path_loss_us_db()[k] - a.path_loss_us_db()[k], 3.0, 1e-12);
    EXPECT_NEAR(b.path_loss_ud_db()[k] - a.path_loss_ud_db()[k], 1.0, 1e-12);
  }
  EXPECT_NEAR(b.path_loss_ds_db() - a.path_loss_ds_db(), 2.0, 1e-12);
  EXPECT_EQ(b.path_loss_aj_db(), a.path_loss_aj_db());
  State sa = a.initial_state(), sb = b.initial_state();
  EXPECT_NEAR(sb.airs.path_loss_as_db - sa.airs.path_loss_as_db, 5.0, 1e-12);
  sa.clock.short_index = sb.clock.short_index = 2;
  begin_interval(a, sa);
  begin_interval(b, sb);
  auto scaled = [](const MatrixXc& x, double db) { return MatrixXc(std::pow(10.0, -db / 20.0) * x); };
  EXPECT_LT((sb.ch.h_us - scaled(sa.ch.h_us, 3.0)).norm(), 1e-12 * sb.ch.h_us.norm());
  EXPECT_LT((sb.ch.h_ud - scaled(sa.ch.h_ud, 1.0)).norm(), 1e-12 * sb.ch.h_ud.norm());
  EXPECT_LT((sb.ch.h_ds - scaled(sa.ch.h_ds, 2.0)).norm(), 1e-12 * sb.ch.h_ds.norm());
  EXPECT_LT((sb.ch.h_ua - scaled(sa.ch.h_ua, 4.0)).norm(), 1e-12 * sb.ch.h_ua.norm());
  EXPECT_LT((sb.ch.h_as - scaled(sa.ch.h_as, 5.0)).norm(), 1e-12 * sb.ch.h_as.norm());
  EXPECT_EQ(sa.dirs_state, sb.dirs_state);
  EXPECT_EQ(sa.workload_bits, sb.workload_bits);
}

TEST(Scenario, FadingCounterFollowsCoherence) {
  ScenarioConfig c = small_config(1060);
  c.short_per_long = 4;
  c.long_per_episode = 3;
  Clock clk;
  clk.episode = 5;
  clk.long_index = 2;
  clk.short_index = 3;
  c.fading_coherence = FadingCoherence::kShortInterval;
  EXPECT_EQ(fading_counter(c, clk), (5u * 3u + 2u) * 4u + 3u);
  c.fading_coherence = FadingCoherence::kLongInterval;
  EXPECT_EQ(fading_counter(c, clk), 5u * 3u + 2u);
  c.fading_coherence = FadingCoherence::kEpisode;
  EXPECT_EQ(fading_counter(c, clk), 5u);
}

TEST(Scenario, DrawAirsChannelsMatchesAFreshIntervalAtTheNewPosition) {
  const ScenarioConfig cfg = small_config(1070);
  const Scenario sc(cfg);
  const Vec3 p2 = cfg.grid.position(321);
  State moved = sc.initial_state();
  moved.clock.long_index = 4;
  moved.clock.short_index = 1;
  begin_interval(sc, moved);
  const Channels before = moved.ch;
  const MatrixXc jam_before = moved.jam;
  set_airs_position(sc, moved, p2);
  draw_airs_channels(sc, moved);

  State fresh = sc.initial_state();
  fresh.clock = moved.clock;
  set_airs_position(sc, fresh, p2);
  begin_interval(sc, fresh);
  EXPECT_EQ(moved.ch.h_ua, fresh.ch.h_ua);
  EXPECT_EQ(moved.ch.h_as, fresh.ch.h_as);
  EXPECT_NE(moved.ch.h_as, before.h_as);
  // The other links and the DIRS slot are untouched.
  EXPECT_EQ(moved.ch.h_us, before.h_us);
  EXPECT_EQ(moved.ch.h_ud, before.h_ud);
  EXPECT_EQ(moved.ch.h_ds, before.h_ds);
  EXPECT_EQ(moved.jam, jam_before);
}

// --- Clock --------------------------------------------------------------------

TEST(Clock, StepIndexFormula) {
  Clock c;
  c.episode = 2;
  c.long_index = 1;
  c.short_index = 4;
  EXPECT_EQ(c.step_index(10, 7), (2u * 7u + 1u) * 10u + 4u);  // 154
  c.episode = 0;
  c.long_index = 0;
  c.short_index = 0;
  EXPECT_EQ(c.step_index(10, 10), 0u);
  c.episode = 1000000;
  EXPECT_EQ(c.step_index(50, 100), 1000000ull * 100ull * 50ull);  // no 32-bit overflow
}

TEST(Clock, AdvanceWrapsAndCountsEpisodes) {
  ScenarioConfig cfg = small_config(1101);
  cfg.short_per_long = 3;   // J
  cfg.long_per_episode = 2; // I
  const Scenario sc(cfg);
  State st = sc.initial_state();
  Outcome out;
  out.rate_bps = Eigen::VectorXd::Zero(3);
  for (int n = 1; n <= 3 * 2 * 3 + 2; ++n) {
    out.rate_bps = Eigen::VectorXd::Constant(3, 1e6 * n);
    advance(sc, st, out);
    const int j = n % 3, i = (n / 3) % 2, e = n / 6;
    ASSERT_EQ(st.clock.short_index, j) << "n=" << n;
    ASSERT_EQ(st.clock.long_index, i) << "n=" << n;
    ASSERT_EQ(st.clock.episode, e) << "n=" << n;
    EXPECT_EQ(st.clock.step_index(3, 2), static_cast<std::uint64_t>(n));
    // Previous rates carried over within an episode, cleared at its start.
    if (n % 6 == 0) {
      EXPECT_EQ(st.prev_rate_bps, Eigen::VectorXd::Zero(3)) << "n=" << n;
    } else {
      EXPECT_EQ(st.prev_rate_bps, out.rate_bps) << "n=" << n;
    }
  }
}

// --- validate_short_action ----------------------------------------------------

TEST(ValidateAction, AcceptsValidRejectsBad) {
  const Scenario sc(small_config(1201));
  ShortAction ok = action_for(sc, 0.5, 3);
  ok.offload_ratio << 0.0, 0.5, 1.0;  // closed interval
  EXPECT_EQ(validate_short_action(sc, ok), "");

  auto expect_rejected = [&](const ShortAction& a, const char* what) {
    const std::string why = validate_short_action(sc, a);
    EXPECT_FALSE(why.empty()) << what;
  };
  ShortAction a = ok;
  a.offload_ratio.resize(2);
  expect_rejected(a, "too few ratios");
  a = ok;
  a.offload_ratio = Eigen::VectorXd::Constant(4, 0.5);
  expect_rejected(a, "too many ratios");
  a = ok;
  a.airs_phase.resize(15);
  expect_rejected(a, "too few phases");
  a = ok;
  a.airs_phase = Eigen::VectorXd::Zero(17);
  expect_rejected(a, "too many phases");
  a = ok;
  a.offload_ratio[1] = std::nan("");
  expect_rejected(a, "NaN ratio");
  a = ok;
  a.offload_ratio[2] = 1.0 + 1e-12;
  expect_rejected(a, "ratio above 1");
  a = ok;
  a.offload_ratio[0] = -1e-12;
  expect_rejected(a, "ratio below 0");
  a = ok;
  a.offload_ratio[0] = std::numeric_limits<double>::infinity();
  expect_rejected(a, "infinite ratio");
  a = ok;
  a.airs_phase[7] = std::nan("");
  expect_rejected(a, "NaN phase");
  a = ok;
  a.airs_phase[0] = -std::numeric_limits<double>::infinity();
  expect_rejected(a, "infinite phase");
  // Any finite phase is fine (angles wrap).
  a = ok;
  a.airs_phase[3] = -40.0;
  a.airs_phase[4] = 1e3;
  EXPECT_EQ(validate_short_action(sc, a), "");
}

}  // namespace
}  // namespace airs::env
