#include "airs/env/link.hpp"

#include <cmath>

namespace airs::env {

bool zf_combiner(const MatrixXc& G, MatrixXc& W) {
  // Cholesky factor L of G^H G (lower triangle of l), then W = G (L L^H)^{-1}
  // column by column: W L^H = G forward, then W L = (that) backward. No heap
  // allocation once l and W have their sizes.
  const Eigen::Index k_ues = G.cols();
  thread_local MatrixXc l;
  l.resize(k_ues, k_ues);
  for (Eigen::Index j = 0; j < k_ues; ++j) {
    for (Eigen::Index i = j; i < k_ues; ++i) l(i, j) = G.col(i).dot(G.col(j));  // g_i^H g_j
  }
  for (Eigen::Index j = 0; j < k_ues; ++j) {
    double d = l(j, j).real();
    for (Eigen::Index p = 0; p < j; ++p) d -= std::norm(l(j, p));
    if (!(d > 0.0)) {
      W.setZero(G.rows(), k_ues);
      return false;
    }
    const double ljj = std::sqrt(d);
    l(j, j) = ljj;
    for (Eigen::Index i = j + 1; i < k_ues; ++i) {
      Complex s = l(i, j);
      for (Eigen::Index p = 0; p < j; ++p) s -= l(i, p) * std::conj(l(j, p));
      l(i, j) = s / ljj;
    }
  }
  W = G;
  for (Eigen::Index j = 0; j < k_ues; ++j) {  // W <- G L^{-H}
    for (Eigen::Index p = 0; p < j; ++p) W.col(j) -= std::conj(l(j, p)) * W.col(p);
    W.col(j) /= l(j, j).real();
  }
  for (Eigen::Index j = k_ues - 1; j >= 0; --j) {  // W <- W L^{-1}
    for (Eigen::Index p = j + 1; p < k_ues; ++p) W.col(j) -= l(p, j) * W.col(p);
    W.col(j) /= l(j, j).real();
  }
  return W.allFinite();
}

namespace {
// Gamma_k given the interference power at the output of w_k.
double sinr_of(const MatrixXc& W, const MatrixXc& G, Eigen::Index k, double interference,
               const Eigen::VectorXd& tx_power_w, double noise_w) {
  const double signal = tx_power_w[k] * std::norm(W.col(k).dot(G.col(k)));
  return signal / (interference + noise_w * W.col(k).squaredNorm());
}
}  // namespace

void sinr_dirs(const MatrixXc& W, const MatrixXc& G, const MatrixXc& jam,
               const Eigen::VectorXd& tx_power_w, double noise_w, Eigen::VectorXd& sinr) {
  const Eigen::Index k_ues = G.cols();
  sinr.resize(k_ues);
  for (Eigen::Index k = 0; k < k_ues; ++k) {
    double interference = 0.0;  // sum_i p_i |w_k^H h_D,i|^2
    for (Eigen::Index i = 0; i < jam.cols(); ++i) interference += tx_power_w[i] * std::norm(W.col(k).dot(jam.col(i)));
    sinr[k] = sinr_of(W, G, k, interference, tx_power_w, noise_w);
  }
}

void sinr_active(const MatrixXc& W, const MatrixXc& G, const VectorXc& hj, double pj_w,
                 const Eigen::VectorXd& tx_power_w, double noise_w, Eigen::VectorXd& sinr) {
  const Eigen::Index k_ues = G.cols();
  sinr.resize(k_ues);
  for (Eigen::Index k = 0; k < k_ues; ++k) {
    sinr[k] = sinr_of(W, G, k, pj_w * std::norm(W.col(k).dot(hj)), tx_power_w, noise_w);
  }
}

double shannon_rate(double bandwidth_hz, double sinr) { return bandwidth_hz * std::log2(1.0 + sinr); }

}  // namespace airs::env
