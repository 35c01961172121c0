// Partial computation offloading: latency, energy, utility and the rate
// penalty (paper eqs. 13-16, 17-18; DESIGN §1.3). Pure functions of one UE's
// task, rate and offloading ratio; thread-safe.
#pragma once

namespace airs::env {

struct TaskParams {
  double cycles_per_bit = 800.0;  // epsilon
  double f_local_hz = 4e9;        // f_l
  double f_server_hz = 8e10;      // f_o
  double kappa = 1e-28;           // J per cycle per Hz^2
  double tx_power_w = 1.0;        // p
  double t_max_s = 3e-3;          // T_max
};

struct OffloadCost {
  double t_local_s = 0.0;         // T_l, eq. 13
  double t_offload_s = 0.0;       // T_o, eq. 15 (infinite if rate is 0 and ratio > 0)
  double latency_s = 0.0;         // T = max(T_l, T_o)
  double energy_local_j = 0.0;    // E_l, eq. 14
  double energy_offload_j = 0.0;  // E_o, eq. 16
  double energy_j = 0.0;          // E = E_l + E_o
  double penalty = 0.0;           // varrho: 1 if T < T_max, else 0
  double utility = 0.0;           // U = varrho L / E, bit/J
};

OffloadCost offload_cost(const TaskParams& task, double workload_bits, double rate_bps,
                         double offload_ratio);

// R_out of eq. 18 as the normalised shortfall: 0 if R >= R_min, else
// -(R_min - R) / R_min (so -1 at R = 0).
double rate_penalty(double rate_bps, double r_min_bps);

// The offloading ratio in [0, 1] that maximises U for a known rate. E is
// linear in the ratio and the deadline admits an interval of ratios, so the
// optimum sits at the end of that interval with the lower energy, moved
// inside by 1e-9 where the end itself misses the deadline. When no ratio
// meets the deadline the utility is 0 for all of them and the ratio that
// balances T_l and T_o (the smallest latency) is returned.
double optimal_offload_ratio(const TaskParams& task, double workload_bits, double rate_bps);

}  // namespace airs::env
