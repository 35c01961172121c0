// Model-based choices that need no learning: AIRS phases and exact per-UE
// offloading ratios. They drive the physics figures and become the Oracle.
// Pure functions; thread-safe.
//
// Two phase optimisers, both from the CSI the AP has after the pilot phase
// (H_US, H_UA, H_AS; the DIRS is silent then):
//  - PhaseObjective::kChannelPower: majorisation-minimisation of the total
//    legitimate channel power sum_k ||g_k||^2 (the first round's optimiser).
//    It ignores how zero-forcing splits that power between the UEs: the
//    AIRS-AP link is rank one, so piling power into one direction can lower
//    the ZF SINR.
//  - PhaseObjective::kZfSumRate: gradient ascent on the unit-modulus torus of
//    the zero-forcing sum rate sum_k log2(1 + snr_k / [(G^H G)^{-1}]_kk), the
//    rate each UE gets under ZF with noise only (snr_k = p_k / sigma^2). Started
//    from the channel-power solution and from the best per-UE coherent
//    alignment, every step accepted only if it raises the objective, so it is
//    never below the channel-power optimiser on the same objective.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "airs/env/scenario.hpp"

namespace airs::env {

enum class PhaseObjective { kChannelPower, kZfSumRate };

// "channel_power" | "zf_sum_rate"; throws ConfigError naming `key` otherwise.
PhaseObjective parse_phase_objective(const std::string& name, const std::string& key);
const char* phase_objective_name(PhaseObjective objective);

// Unit-modulus phases that (locally) maximise the total legitimate channel
// power sum_k ||g_k||^2 = sum_k ||h_US,k + H_AS^H diag(h_UA,k) v||^2 over
// v = e^{j theta}. The objective is a convex quadratic in v, so the
// linearisation at the current v is a lower bound that is tight there and
// v <- exp(j arg(Q v + c)) never decreases it. Runs from two starts (the MM step
// taken from v = 0, which aligns each element's cascaded path with the direct
// paths, and coherent combining for the UE with the strongest AIRS link) and
// returns the better local optimum.
Eigen::VectorXd optimize_airs_phases(const State& st, int iterations = 25);

// Objective of optimize_airs_phases for given phases.
double legitimate_channel_power(const State& st, const Eigen::VectorXd& airs_phase);

// The pilot-phase CSI the phase optimisers use.
struct PilotCsi {
  const MatrixXc& h_us;  // M x K
  const MatrixXc& h_ua;  // N_A x K
  const MatrixXc& h_as;  // N_A x M
};

struct ZfRateOptions {
  int max_iterations = 60;    // gradient steps per start
  double tolerance = 1e-9;    // stop when a step raises the objective by less than this (relative)
};

// sum_k log2(1 + snr_k / [(G^H G)^{-1}]_kk) with G = H_US + H_AS^H diag(e^{j theta}) H_UA:
// bit/s/Hz of zero-forcing with noise only. -infinity if G^H G is singular.
double zf_sum_rate(const PilotCsi& csi, const Eigen::VectorXd& airs_phase, const Eigen::VectorXd& snr);

// Its gradient with respect to the phases (analytic; rad^-1), written to `grad`.
// Returns the objective.
double zf_sum_rate_gradient(const PilotCsi& csi, const Eigen::VectorXd& airs_phase, const Eigen::VectorXd& snr,
                            Eigen::VectorXd& grad);

// Monotone gradient ascent (Barzilai-Borwein step, Armijo backtracking) from
// each of `starts`; returns the best end point. Never returns phases with a
// lower zf_sum_rate than the best start.
Eigen::VectorXd optimize_zf_rate_from(const PilotCsi& csi, const Eigen::VectorXd& snr,
                                      const std::vector<Eigen::VectorXd>& starts, const ZfRateOptions& options = {});

// optimize_zf_rate_from two starts: the channel-power solution and the best,
// by the ZF objective, of the K phase sets that align the cascaded path of UE
// k with its direct path at the AP's first antenna.
Eigen::VectorXd optimize_airs_phases_zf(const State& st, const Eigen::VectorXd& snr, const ZfRateOptions& options = {});

// Phases by the chosen objective; `snr` (p_k / sigma^2) is used by kZfSumRate only.
Eigen::VectorXd optimize_airs_phases(const State& st, PhaseObjective objective, const Eigen::VectorXd& snr);

// The same with snr_k = p_k / sigma^2 of the scenario.
Eigen::VectorXd optimize_airs_phases(const Scenario& sc, const State& st, PhaseObjective objective);

// The model-based short action: optimised phases, then for each UE the
// optimal ratio given its realised rate (genie-aided: the rate includes this
// slot's DIRS configuration, which no real AP knows in advance).
ShortAction model_based_action(const Scenario& sc, const State& st, Outcome* out = nullptr,
                               PhaseObjective objective = PhaseObjective::kZfSumRate);

}  // namespace airs::env
