#include "airs/env/optimizer.hpp"

#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

#include "airs/env/config.hpp"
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

PhaseObjective parse_phase_objective(const std::string& name, const std::string& key) {
  if (name == "channel_power") return PhaseObjective::kChannelPower;
  if (name == "zf_sum_rate") return PhaseObjective::kZfSumRate;
  throw ConfigError(key + ": expected channel_power or zf_sum_rate (got '" + name + "')");
}

const char* phase_objective_name(PhaseObjective objective) {
  return objective == PhaseObjective::kChannelPower ? "channel_power" : "zf_sum_rate";
}

namespace {

// Everything the ZF rate and its gradient need at one point.
struct ZfPoint {
  VectorXc v;        // e^{j theta}
  MatrixXc g;        // M x K
  Eigen::MatrixXcd b;  // (G^H G)^{-1}, K x K
  bool ok = false;
};

void zf_point(const PilotCsi& csi, const Eigen::VectorXd& theta, ZfPoint& p) {
  p.v.resize(theta.size());
  for (Eigen::Index n = 0; n < theta.size(); ++n) p.v[n] = std::polar(1.0, theta[n]);
  p.g = csi.h_us;
  p.g.noalias() += csi.h_as.adjoint() * (p.v.asDiagonal() * csi.h_ua);
  const Eigen::MatrixXcd a = p.g.adjoint() * p.g;
  Eigen::LLT<Eigen::MatrixXcd> llt(a);
  p.ok = llt.info() == Eigen::Success;
  if (p.ok) {
    p.b = llt.solve(Eigen::MatrixXcd::Identity(a.rows(), a.cols()));
    for (Eigen::Index k = 0; k < p.b.rows(); ++k) p.ok = p.ok && std::isfinite(p.b(k, k).real()) && p.b(k, k).real() > 0.0;
  }
}

double zf_value(const ZfPoint& p, const Eigen::VectorXd& snr) {
  if (!p.ok) return -std::numeric_limits<double>::infinity();
  double f = 0.0;
  for (Eigen::Index k = 0; k < p.b.rows(); ++k) f += std::log2(1.0 + snr[k] / p.b(k, k).real());
  return f;
}

}  // namespace

double zf_sum_rate(const PilotCsi& csi, const Eigen::VectorXd& airs_phase, const Eigen::VectorXd& snr) {
  ZfPoint p;
  zf_point(csi, airs_phase, p);
  return zf_value(p, snr);
}

namespace {

// zf_sum_rate_gradient at a point already factorised.
double gradient_at(const PilotCsi& csi, const ZfPoint& p, const Eigen::VectorXd& snr, Eigen::VectorXd& grad) {
  grad = Eigen::VectorXd::Zero(p.v.size());
  if (!p.ok) return -std::numeric_limits<double>::infinity();
  // d[B]_kk = -2 Re(w_k^H dG b_k) with w_k = G b_k and dG = H_AS^H diag(dv) H_UA,
  // dv_n = j v_n dtheta_n; d log2(1 + s/B)/dB = -s / (B (B + s) ln 2).
  const MatrixXc w = p.g * p.b;         // ZF combiner, M x K
  const MatrixXc a = csi.h_as * w;      // N_A x K
  const MatrixXc c = csi.h_ua * p.b;    // N_A x K
  const Eigen::Index k_ues = p.b.rows();
  VectorXc z = VectorXc::Zero(p.v.size());
  for (Eigen::Index k = 0; k < k_ues; ++k) {
    const double bkk = p.b(k, k).real();
    const double beta = snr[k] / (bkk * (bkk + snr[k]) * std::log(2.0));
    z.array() += beta * (a.col(k).conjugate().array() * c.col(k).array());
  }
  for (Eigen::Index n = 0; n < z.size(); ++n) grad[n] = -2.0 * std::imag(z[n] * p.v[n]);
  return zf_value(p, snr);
}

}  // namespace

double zf_sum_rate_gradient(const PilotCsi& csi, const Eigen::VectorXd& airs_phase, const Eigen::VectorXd& snr,
                            Eigen::VectorXd& grad) {
  ZfPoint p;
  zf_point(csi, airs_phase, p);
  return gradient_at(csi, p, snr, grad);
}

Eigen::VectorXd optimize_zf_rate_from(const PilotCsi& csi, const Eigen::VectorXd& snr,
                                      const std::vector<Eigen::VectorXd>& starts, const ZfRateOptions& options) {
  Eigen::VectorXd best;
  double f_best = -std::numeric_limits<double>::infinity();
  for (const Eigen::VectorXd& start : starts) {
    Eigen::VectorXd theta = start, grad, theta_prev, grad_prev;
    double f = zf_sum_rate_gradient(csi, theta, snr, grad);
    if (!std::isfinite(f)) continue;
    double step = 0.0;
    for (int it = 0; it < options.max_iterations; ++it) {
      const double gg = grad.squaredNorm();
      if (!(gg > 0.0)) break;
      if (it == 0) {
        step = 0.1 / grad.cwiseAbs().maxCoeff();  // the first step moves no phase by more than 0.1 rad
      } else {
        const Eigen::VectorXd s = theta - theta_prev, y = grad - grad_prev;
        const double sy = s.dot(y);
        if (sy != 0.0) step = std::abs(s.squaredNorm() / sy);  // Barzilai-Borwein
      }
      // Armijo backtracking: accept only a step that raises f.
      bool accepted = false;
      Eigen::VectorXd trial;
      ZfPoint at_trial;  // kept: the accepted trial's gradient needs its factorisation
      for (int bt = 0; bt < 30; ++bt) {
        trial = theta + step * grad;
        zf_point(csi, trial, at_trial);
        if (zf_value(at_trial, snr) >= f + 1e-4 * step * gg) {
          accepted = true;
          break;
        }
        step *= 0.25;
      }
      if (!accepted) break;
      theta_prev = theta;
      grad_prev = grad;
      theta = trial;
      const double f_old = f;
      f = gradient_at(csi, at_trial, snr, grad);
      if (f - f_old <= options.tolerance * std::abs(f)) break;
    }
    if (f > f_best) {
      f_best = f;
      best = theta;
    }
  }
  if (best.size() == 0 && !starts.empty()) best = starts.front();
  for (Eigen::Index n = 0; n < best.size(); ++n) {
    best[n] = std::fmod(best[n], 2.0 * M_PI);
    if (best[n] < 0.0) best[n] += 2.0 * M_PI;
  }
  return best;
}

Eigen::VectorXd optimize_airs_phases_zf(const State& st, const Eigen::VectorXd& snr, const ZfRateOptions& options) {
  const Eigen::Index na = st.ch.h_ua.rows();
  if (na == 0) return Eigen::VectorXd();
  const PilotCsi csi{st.ch.h_us, st.ch.h_ua, st.ch.h_as};
  // Ascent from the channel-power solution and from the best (by the ZF
  // objective) of the per-UE coherent alignments: the cascaded path of UE k
  // in phase with its direct path at AP antenna 0. Ascending from every
  // alignment costs K/2 times more for under 0.2% of rate (N_A = 128).
  std::vector<Eigen::VectorXd> starts{optimize_airs_phases(st)};
  Eigen::VectorXd coherent(na), best_coherent;
  double f_best = -std::numeric_limits<double>::infinity();
  for (Eigen::Index k = 0; k < st.ch.h_ua.cols(); ++k) {
    for (Eigen::Index n = 0; n < na; ++n) {
      coherent[n] = std::arg(st.ch.h_us(0, k)) + std::arg(st.ch.h_as(n, 0)) - std::arg(st.ch.h_ua(n, k));
    }
    const double f = zf_sum_rate(csi, coherent, snr);
    if (f > f_best || best_coherent.size() == 0) {
      f_best = f;
      best_coherent = coherent;
    }
  }
  starts.push_back(best_coherent);
  return optimize_zf_rate_from(csi, snr, starts, options);
}

Eigen::VectorXd optimize_airs_phases(const State& st, PhaseObjective objective, const Eigen::VectorXd& snr) {
  if (objective == PhaseObjective::kChannelPower) return optimize_airs_phases(st);
  return optimize_airs_phases_zf(st, snr);
}

Eigen::VectorXd optimize_airs_phases(const Scenario& sc, const State& st, PhaseObjective objective) {
  return optimize_airs_phases(st, objective, sc.tx_power_w() / sc.config().noise_w);
}

ShortAction model_based_action(const Scenario& sc, const State& st, Outcome* out, PhaseObjective objective) {
  ShortAction a;
  a.airs_phase = optimize_airs_phases(sc, st, objective);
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
