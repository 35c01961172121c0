// Offloading latency, energy, utility, rate penalty and the optimal ratio
// (offload.hpp; DESIGN §1.3).
//
// Expected values are worked out by hand in the comments (1e-12 relative),
// and the optimal-ratio solver is compared with a brute-force search over a
// grid of step 1e-5 using an independent implementation of U(chi).
#include <algorithm>
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "airs/env/offload.hpp"
#include "airs/env/random.hpp"

namespace airs::env {
namespace {

constexpr double kRel = 1e-12;

TaskParams paper_task() {
  TaskParams t;
  t.cycles_per_bit = 800.0;
  t.f_local_hz = 4e9;
  t.f_server_hz = 8e10;
  t.kappa = 1e-28;
  t.tx_power_w = 1.58;
  t.t_max_s = 3e-3;
  return t;
}

void expect_rel(double actual, double expected, const char* what) {
  EXPECT_NEAR(actual, expected, kRel * std::abs(expected)) << what;
}

// L = 30000 bit, so L eps = 2.4e7 cycles; T_l(0) = 6e-3 s; E_l(0) = 1e-28 *
// 2.4e7 * 1.6e19 = 3.84e-2 J.
TEST(OffloadCost, HandComputedHalfOffloadMeetsDeadlineExactly) {
  // chi = 0.5, R = 1e7:
  //   T_l = 0.5 * 2.4e7 / 4e9               = 3.0e-3 s (= T_max)
  //   E_l = 1e-28 * 0.5 * 2.4e7 * 1.6e19    = 1.92e-2 J
  //   T_o = 0.5 * 2.4e7 / 8e10 + 1.5e4 / 1e7 = 1.5e-4 + 1.5e-3 = 1.65e-3 s
  //   E_o = 1.58 * 1.5e4 / 1e7              = 2.37e-3 J
  //   T = 3.0e-3 = T_max -> varrho = 0, U = 0.
  const OffloadCost c = offload_cost(paper_task(), 30000.0, 1e7, 0.5);
  expect_rel(c.t_local_s, 3.0e-3, "T_l");
  expect_rel(c.energy_local_j, 1.92e-2, "E_l");
  expect_rel(c.t_offload_s, 1.65e-3, "T_o");
  expect_rel(c.energy_offload_j, 2.37e-3, "E_o");
  expect_rel(c.latency_s, 3.0e-3, "T");
  expect_rel(c.energy_j, 2.157e-2, "E");
  EXPECT_EQ(c.penalty, 0.0) << "T == T_max misses the deadline (strict T < T_max)";
  EXPECT_EQ(c.utility, 0.0);
}

TEST(OffloadCost, HandComputedHalfOffloadWithLooserDeadline) {
  TaskParams t = paper_task();
  t.t_max_s = 3.5e-3;
  const OffloadCost c = offload_cost(t, 30000.0, 1e7, 0.5);
  EXPECT_EQ(c.penalty, 1.0);
  expect_rel(c.utility, 30000.0 / 2.157e-2, "U = L / E");  // 1.3908e6 bit/J
}

TEST(OffloadCost, HandComputedSixtyPercent) {
  // chi = 0.6, R = 1e7:
  //   T_l = 0.4 * 6e-3 = 2.4e-3; E_l = 0.4 * 3.84e-2 = 1.536e-2
  //   T_o = 0.6 * 3e-4 + 1.8e4 / 1e7 = 1.8e-4 + 1.8e-3 = 1.98e-3
  //   E_o = 1.58 * 1.8e4 / 1e7 = 2.844e-3
  //   T = 2.4e-3 < 3e-3 -> varrho = 1; E = 1.8204e-2; U = 3e4 / 1.8204e-2.
  const OffloadCost c = offload_cost(paper_task(), 30000.0, 1e7, 0.6);
  expect_rel(c.t_local_s, 2.4e-3, "T_l");
  expect_rel(c.energy_local_j, 1.536e-2, "E_l");
  expect_rel(c.t_offload_s, 1.98e-3, "T_o");
  expect_rel(c.energy_offload_j, 2.844e-3, "E_o");
  expect_rel(c.latency_s, 2.4e-3, "T");
  expect_rel(c.energy_j, 1.8204e-2, "E");
  EXPECT_EQ(c.penalty, 1.0);
  expect_rel(c.utility, 30000.0 / 1.8204e-2, "U");
}

TEST(OffloadCost, FullOffload) {
  // chi = 1, R = 2e7: T_l = E_l = 0; T_o = 3e-4 + 3e4 / 2e7 = 1.8e-3;
  // E_o = 1.58 * 3e4 / 2e7 = 2.37e-3.
  const OffloadCost c = offload_cost(paper_task(), 30000.0, 2e7, 1.0);
  EXPECT_EQ(c.t_local_s, 0.0);
  EXPECT_EQ(c.energy_local_j, 0.0);
  expect_rel(c.t_offload_s, 1.8e-3, "T_o");
  expect_rel(c.energy_offload_j, 2.37e-3, "E_o");
  EXPECT_EQ(c.penalty, 1.0);
  expect_rel(c.utility, 30000.0 / 2.37e-3, "U");
}

TEST(OffloadCost, NoOffloadSpendsNoOffloadEnergyEvenAtZeroRate) {
  TaskParams t = paper_task();
  t.t_max_s = 1e-2;
  const OffloadCost c = offload_cost(t, 30000.0, 0.0, 0.0);
  EXPECT_EQ(c.t_offload_s, 0.0);
  EXPECT_EQ(c.energy_offload_j, 0.0);
  expect_rel(c.t_local_s, 6e-3, "T_l");
  expect_rel(c.energy_local_j, 3.84e-2, "E_l");
  EXPECT_EQ(c.penalty, 1.0);
  expect_rel(c.utility, 781250.0, "U = 3e4 / 3.84e-2");
  // With the paper's 3 ms deadline local-only misses it (6 ms).
  const OffloadCost d = offload_cost(paper_task(), 30000.0, 0.0, 0.0);
  EXPECT_EQ(d.penalty, 0.0);
  EXPECT_EQ(d.utility, 0.0);
}

TEST(OffloadCost, PositiveRatioAtZeroRateNeverCompletes) {
  TaskParams t = paper_task();
  t.t_max_s = 1.0;  // even a generous deadline cannot be met
  const OffloadCost c = offload_cost(t, 30000.0, 0.0, 0.3);
  EXPECT_TRUE(std::isinf(c.t_offload_s));
  EXPECT_TRUE(std::isinf(c.latency_s));
  EXPECT_EQ(c.penalty, 0.0);
  EXPECT_EQ(c.utility, 0.0);
  expect_rel(c.t_local_s, 0.7 * 6e-3, "T_l");
}

TEST(RatePenalty, NormalisedShortfall) {
  const double r_min = 13.3e6;
  EXPECT_EQ(rate_penalty(2e7, r_min), 0.0);
  EXPECT_EQ(rate_penalty(r_min, r_min), 0.0);
  EXPECT_NEAR(rate_penalty(6.65e6, r_min), -0.5, 1e-15);
  EXPECT_NEAR(rate_penalty(1e6, r_min), -12.3 / 13.3, 1e-15);
  EXPECT_NEAR(rate_penalty(r_min * (1 - 1e-9), r_min), -1e-9, 1e-15);  // continuous at R_min
  EXPECT_NEAR(rate_penalty(1e-6, r_min), -1.0, 1e-12);                  // continuous at 0
  EXPECT_EQ(rate_penalty(0.0, r_min), -1.0);
}

TEST(OptimalRatio, HandCases) {
  const TaskParams t = paper_task();
  // R = 1e7: local deadline chi > 1 - 3/6 = 0.5; offload deadline
  // chi < 3e-3 / (3e-4 + 3e-3) = 1/1.1. Offloading is cheaper per bit
  // (E_o(1) = 4.74e-3 J < E_l(0) = 3.84e-2 J), so chi* -> 1/1.1 from below.
  const double a = optimal_offload_ratio(t, 30000.0, 1e7);
  EXPECT_NEAR(a, 1.0 / 1.1, 1e-8);
  EXPECT_LT(a, 1.0 / 1.1);
  EXPECT_EQ(offload_cost(t, 30000.0, 1e7, a).penalty, 1.0);

  // R = 1e6, T_max = 2e-2: any chi < 2e-2 / 3.03e-2 works and local is
  // cheaper (E_o(1) = 4.74e-2 J > 3.84e-2 J): chi* = 0.
  TaskParams loose = t;
  loose.t_max_s = 2e-2;
  EXPECT_EQ(optimal_offload_ratio(loose, 30000.0, 1e6), 0.0);

  // R = 1e6, T_max = 3e-3: chi > 0.5 and chi < 3e-3 / 3.03e-2 = 0.099:
  // infeasible, so the latency-balancing ratio 6e-3 / (6e-3 + 3.03e-2).
  EXPECT_NEAR(optimal_offload_ratio(t, 30000.0, 1e6), 6e-3 / (6e-3 + 3.03e-2), 1e-12);

  // R = 0 and local alone meets the deadline: chi* = 0.
  EXPECT_EQ(optimal_offload_ratio(loose, 30000.0, 0.0), 0.0);

  // Very fast link and a loose deadline: everything offloaded, chi* = 1.
  EXPECT_EQ(optimal_offload_ratio(loose, 30000.0, 1e9), 1.0);
}

// U(chi) written out from DESIGN §1.3, independently of offload_cost().
double hand_utility(const TaskParams& t, double l, double r, double chi) {
  const double t_l = (1.0 - chi) * l * t.cycles_per_bit / t.f_local_hz;
  const double e_l = t.kappa * (1.0 - chi) * l * t.cycles_per_bit * t.f_local_hz * t.f_local_hz;
  double t_o = 0.0, e_o = 0.0;
  if (chi > 0.0) {
    if (r <= 0.0) return 0.0;
    t_o = chi * l * t.cycles_per_bit / t.f_server_hz + chi * l / r;
    e_o = t.tx_power_w * chi * l / r;
  }
  if (std::max(t_l, t_o) >= t.t_max_s) return 0.0;
  return l / (e_l + e_o);
}

double hand_latency(const TaskParams& t, double l, double r, double chi) {
  const double t_l = (1.0 - chi) * l * t.cycles_per_bit / t.f_local_hz;
  if (chi <= 0.0) return t_l;
  if (r <= 0.0) return std::numeric_limits<double>::infinity();
  return std::max(t_l, chi * l * t.cycles_per_bit / t.f_server_hz + chi * l / r);
}

TEST(OptimalRatio, MatchesBruteForceGrid) {
  constexpr int kCases = 300;
  constexpr int kGrid = 100000;  // step h = 1e-5
  constexpr double h = 1.0 / kGrid;
  Rng rng = make_stream(77, Stream::kExperiment, 9);
  int offload_cheaper = 0, local_cheaper = 0, infeasible = 0, zero_rate = 0, narrow = 0;
  for (int c = 0; c < kCases; ++c) {
    TaskParams t = paper_task();
    const double l = rng.uniform(1e4, 6e4);
    t.f_local_hz = rng.uniform(1e9, 5e9);
    t.tx_power_w = rng.uniform(0.1, 3.0);
    t.t_max_s = std::exp(rng.uniform(std::log(5e-4), std::log(2e-2)));
    const double r = rng.uniform() < 0.1 ? 0.0 : std::exp(rng.uniform(std::log(1e5), std::log(1e8)));
    SCOPED_TRACE(::testing::Message() << "case " << c << ": L=" << l << " f_l=" << t.f_local_hz
                                      << " p=" << t.tx_power_w << " T_max=" << t.t_max_s << " R=" << r);

    double best_u = 0.0, best_e = 0.0, min_latency = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= kGrid; ++i) {
      const double chi = i * h;
      const double u = hand_utility(t, l, r, chi);
      if (u > best_u) {
        best_u = u;
        best_e = l / u;
      }
      min_latency = std::min(min_latency, hand_latency(t, l, r, chi));
    }
    const double chi_star = optimal_offload_ratio(t, l, r);
    ASSERT_GE(chi_star, 0.0);
    ASSERT_LE(chi_star, 1.0);
    const double u_star = hand_utility(t, l, r, chi_star);
    const double e_l0 = t.kappa * l * t.cycles_per_bit * t.f_local_hz * t.f_local_hz;
    const double e_o1 = r > 0.0 ? t.tx_power_w * l / r : std::numeric_limits<double>::infinity();
    zero_rate += (r == 0.0);

    if (best_u > 0.0) {
      (e_o1 < e_l0 ? offload_cheaper : local_cheaper) += 1;
      EXPECT_GE(u_star, best_u * (1.0 - 1e-6));
      // E is linear in chi with slope |E_o(1) - E_l(0)|, and the true optimum
      // is within one grid step of a feasible grid point.
      if (std::isfinite(e_o1)) {
        const double slope = std::abs(e_o1 - e_l0);
        EXPECT_LE(u_star, l / (best_e - h * slope) * (1.0 + 1e-12));
      } else {
        EXPECT_LE(u_star, best_u * (1.0 + 1e-12));
      }
      // The solver's cost agrees with the library's own utility.
      EXPECT_NEAR(offload_cost(t, l, r, chi_star).utility, u_star, 1e-12 * u_star);
    } else {
      // Independent feasible interval (lo, hi) of DESIGN §1.3.
      const double lo = std::max(0.0, 1.0 - t.t_max_s * t.f_local_hz / (l * t.cycles_per_bit));
      const double hi =
          r > 0.0 ? std::min(1.0, t.t_max_s / (l * t.cycles_per_bit / t.f_server_hz + l / r)) : 0.0;
      if (hi > lo) {
        ++narrow;  // feasible but narrower than the grid: nothing to compare
        continue;
      }
      ++infeasible;
      EXPECT_EQ(u_star, 0.0);
      // Fallback: the latency-minimising ratio.
      if (r > 0.0) {
        EXPECT_LE(hand_latency(t, l, r, chi_star), min_latency * (1.0 + 1e-12));
      }
    }
  }
  // The random cases must cover every branch of the solver.
  EXPECT_GE(offload_cheaper, 20);
  EXPECT_GE(local_cheaper, 20);
  EXPECT_GE(infeasible, 20);
  EXPECT_GE(zero_rate, 10);
  EXPECT_LE(narrow, 3);
}

}  // namespace
}  // namespace airs::env
