#include "airs/env/offload.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace airs::env {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kInside = 1e-9;  // how far inside an open deadline boundary
}  // namespace

OffloadCost offload_cost(const TaskParams& task, double workload_bits, double rate_bps,
                         double offload_ratio) {
  OffloadCost c;
  const double chi = offload_ratio;
  const double cycles = workload_bits * task.cycles_per_bit;
  c.t_local_s = (1.0 - chi) * cycles / task.f_local_hz;
  c.energy_local_j = task.kappa * (1.0 - chi) * cycles * task.f_local_hz * task.f_local_hz;
  if (chi <= 0.0) {
    c.t_offload_s = 0.0;
    c.energy_offload_j = 0.0;
  } else if (rate_bps <= 0.0) {
    c.t_offload_s = kInf;
    c.energy_offload_j = kInf;
  } else {
    const double offloaded_bits = chi * workload_bits;
    c.t_offload_s = chi * cycles / task.f_server_hz + offloaded_bits / rate_bps;
    c.energy_offload_j = task.tx_power_w * offloaded_bits / rate_bps;
  }
  c.latency_s = std::max(c.t_local_s, c.t_offload_s);
  c.energy_j = c.energy_local_j + c.energy_offload_j;
  c.penalty = c.latency_s >= task.t_max_s ? 0.0 : 1.0;
  c.utility = (c.penalty > 0.0 && c.energy_j > 0.0) ? workload_bits / c.energy_j : 0.0;
  return c;
}

double rate_penalty(double rate_bps, double r_min_bps) {
  if (rate_bps >= r_min_bps) return 0.0;
  if (rate_bps <= 0.0) return -1.0;
  return -(r_min_bps - rate_bps) / r_min_bps;
}

double optimal_offload_ratio(const TaskParams& task, double workload_bits, double rate_bps) {
  const double cycles = workload_bits * task.cycles_per_bit;
  const double local_time_full = cycles / task.f_local_hz;  // T_l at chi = 0
  // Deadline on the local part: (1 - chi) T_l(0) < T_max  <=>  chi > lo.
  const double lo = 1.0 - task.t_max_s / local_time_full;
  // Deadline on the offloaded part: chi * per_unit < T_max  <=>  chi < hi.
  double per_unit = kInf;
  if (rate_bps > 0.0) per_unit = cycles / task.f_server_hz + workload_bits / rate_bps;
  const double hi = task.t_max_s / per_unit;
  // Feasible set: (lo, hi) intersected with [0, 1]; ends at 0 or 1 are closed
  // when the deadline holds strictly there.
  const bool lo_closed = lo < 0.0;
  const bool hi_closed = hi > 1.0;
  const double a = lo_closed ? 0.0 : lo;
  const double b = hi_closed ? 1.0 : hi;
  const bool feasible = a < b;
  if (!feasible) {
    // No ratio meets the deadline: balance T_l and T_o.
    if (!(per_unit < kInf)) return 0.0;
    return std::clamp(local_time_full / (local_time_full + per_unit), 0.0, 1.0);
  }
  const double energy_local_full = task.kappa * cycles * task.f_local_hz * task.f_local_hz;
  const double energy_offload_full =
      rate_bps > 0.0 ? task.tx_power_w * workload_bits / rate_bps : kInf;
  const double step_in = std::min(kInside, 0.5 * (b - a));
  if (energy_offload_full < energy_local_full) {
    return hi_closed ? b : b - step_in;  // offload as much as the deadline allows
  }
  return lo_closed ? a : a + step_in;    // compute locally as much as allowed
}

}  // namespace airs::env
