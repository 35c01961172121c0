#include "airs/env/link.hpp"

#include <cmath>

#include <Eigen/Cholesky>

namespace airs::env {

bool zf_combiner(const MatrixXc& G, MatrixXc& W) {
  const MatrixXc gram = G.adjoint() * G;
  Eigen::LLT<MatrixXc> llt(gram);
  if (llt.info() != Eigen::Success) {
    W.setZero(G.rows(), G.cols());
    return false;
  }
  // W = G (G^H G)^{-1}  <=>  W^H = (G^H G)^{-1} G^H.
  W = llt.solve(G.adjoint()).adjoint();
  return W.allFinite();
}

namespace {
void sinr_common(const MatrixXc& W, const MatrixXc& G, const Eigen::VectorXd& interference,
                 const Eigen::VectorXd& tx_power_w, double noise_w, Eigen::VectorXd& sinr) {
  const Eigen::Index k_ues = G.cols();
  sinr.resize(k_ues);
  for (Eigen::Index k = 0; k < k_ues; ++k) {
    const double signal = tx_power_w[k] * std::norm(W.col(k).dot(G.col(k)));
    const double denom = interference[k] + noise_w * W.col(k).squaredNorm();
    sinr[k] = signal / denom;
  }
}
}  // namespace

void sinr_dirs(const MatrixXc& W, const MatrixXc& G, const MatrixXc& jam,
               const Eigen::VectorXd& tx_power_w, double noise_w, Eigen::VectorXd& sinr) {
  const Eigen::Index k_ues = G.cols();
  Eigen::VectorXd interference = Eigen::VectorXd::Zero(k_ues);
  if (jam.cols() > 0) {
    // Entry (k, i) = w_k^H h_D,i.
    const MatrixXc leak = W.adjoint() * jam;
    for (Eigen::Index k = 0; k < k_ues; ++k) {
      double s = 0.0;
      for (Eigen::Index i = 0; i < jam.cols(); ++i) s += tx_power_w[i] * std::norm(leak(k, i));
      interference[k] = s;
    }
  }
  sinr_common(W, G, interference, tx_power_w, noise_w, sinr);
}

void sinr_active(const MatrixXc& W, const MatrixXc& G, const VectorXc& hj, double pj_w,
                 const Eigen::VectorXd& tx_power_w, double noise_w, Eigen::VectorXd& sinr) {
  const Eigen::Index k_ues = G.cols();
  Eigen::VectorXd interference(k_ues);
  for (Eigen::Index k = 0; k < k_ues; ++k) interference[k] = pj_w * std::norm(W.col(k).dot(hj));
  sinr_common(W, G, interference, tx_power_w, noise_w, sinr);
}

double shannon_rate(double bandwidth_hz, double sinr) { return bandwidth_hz * std::log2(1.0 + sinr); }

}  // namespace airs::env
