// The uplink under attack: zero-forcing combining from pilot-phase CSI and the
// per-UE SINR with DIRS or active jamming (paper eqs. 5-8; DESIGN §1.1).
// Pure functions; thread-safe.
#pragma once

#include <Eigen/Core>

#include "airs/env/geometry.hpp"

namespace airs::env {

// W = G (G^H G)^{-1}, so W^H G = I (eq. 5). G is M x K with K <= M.
// Returns false (and leaves W zero) if G^H G is not positive definite.
bool zf_combiner(const MatrixXc& G, MatrixXc& W);

// Gamma_k = p_k |w_k^H g_k|^2 / (sum_i p_i |w_k^H j_i|^2 + sigma^2 ||w_k||^2)
// for DIRS jamming, with J = [h_D,1 ... h_D,K] (M x K), eq. 7.
// `jam` may have zero columns for no jamming.
void sinr_dirs(const MatrixXc& W, const MatrixXc& G, const MatrixXc& jam,
               const Eigen::VectorXd& tx_power_w, double noise_w, Eigen::VectorXd& sinr);

// The same with one active jammer of power pj and channel hj (M x 1) in
// place of the DIRS sum.
void sinr_active(const MatrixXc& W, const MatrixXc& G, const VectorXc& hj, double pj_w,
                 const Eigen::VectorXd& tx_power_w, double noise_w, Eigen::VectorXd& sinr);

// R_k = B log2(1 + Gamma_k), eq. 8.
double shannon_rate(double bandwidth_hz, double sinr);

}  // namespace airs::env
