#include "airs/env/optimizer.hpp"

#include <cmath>

#include "airs/env/link.hpp"

namespace airs::env {

namespace {

Eigen::VectorXd phases_of(const VectorXc& x) {
  Eigen::VectorXd p(x.size());
  for (Eigen::Index n = 0; n < x.size(); ++n) {
    double a = std::arg(x[n]);
    if (a < 0.0) a += 2.0 * M_PI;
    p[n] = a;
  }
  return p;
}

// G(v) = H_US + H_AS^H diag(v) H_UA.
MatrixXc channel_of(const State& st, const VectorXc& v) {
  MatrixXc g = st.ch.h_us;
  g.noalias() += st.ch.h_as.adjoint() * (v.asDiagonal() * st.ch.h_ua);
  return g;
}

// Q v + c = sum_k conj(h_UA,k) .* (H_AS g_k(v)).
VectorXc ascent_direction(const State& st, const MatrixXc& g) {
  const MatrixXc t = st.ch.h_as * g;  // N_A x K
  return (st.ch.h_ua.conjugate().array() * t.array()).rowwise().sum().matrix();
}

VectorXc run_mm(const State& st, VectorXc v, int iterations) {
  for (int it = 0; it < iterations; ++it) {
    const VectorXc d = ascent_direction(st, channel_of(st, v));
    for (Eigen::Index n = 0; n < v.size(); ++n) {
      if (std::abs(d[n]) > 0.0) v[n] = d[n] / std::abs(d[n]);
    }
  }
  return v;
}

}  // namespace

double legitimate_channel_power(const State& st, const Eigen::VectorXd& airs_phase) {
  MatrixXc g;
  effective_channel(st, airs_phase, g);
  return g.squaredNorm();
}

Eigen::VectorXd optimize_airs_phases(const State& st, int iterations) {
  const Eigen::Index na = st.ch.h_ua.rows();
  if (na == 0) return Eigen::VectorXd();
  // Start 1: the MM step from v = 0, which aligns every element's cascaded
  // path with the direct paths.
  VectorXc v1 = ascent_direction(st, st.ch.h_us);
  for (Eigen::Index n = 0; n < na; ++n) v1[n] = std::abs(v1[n]) > 0.0 ? v1[n] / std::abs(v1[n]) : Complex(1.0);
  // Start 2: coherent combining for the UE with the strongest AIRS link,
  // through the AIRS-AP path of the first AP antenna.
  Eigen::Index best = 0;
  st.ch.h_ua.colwise().squaredNorm().maxCoeff(&best);
  VectorXc v2(na);
  for (Eigen::Index n = 0; n < na; ++n) {
    v2[n] = std::polar(1.0, std::arg(st.ch.h_as(n, 0)) - std::arg(st.ch.h_ua(n, best)));
  }
  const Eigen::VectorXd p1 = phases_of(run_mm(st, v1, iterations));
  const Eigen::VectorXd p2 = phases_of(run_mm(st, v2, iterations));
  return legitimate_channel_power(st, p1) >= legitimate_channel_power(st, p2) ? p1 : p2;
}

ShortAction model_based_action(const Scenario& sc, const State& st, Outcome* out) {
  ShortAction a;
  a.airs_phase = optimize_airs_phases(st);
  a.offload_ratio = Eigen::VectorXd::Zero(sc.num_ues());
  Outcome tmp;
  Outcome& o = out ? *out : tmp;
  evaluate(sc, st, a, o);  // rates do not depend on the ratios
  for (int k = 0; k < sc.num_ues(); ++k) {
    a.offload_ratio[k] = optimal_offload_ratio(sc.task(k), st.workload_bits[k], o.rate_bps[k]);
  }
  evaluate(sc, st, a, o);
  return a;
}

}  // namespace airs::env
