// Model-based choices that need no learning: AIRS phases by
// majorisation-minimisation and exact per-UE offloading ratios. They drive
// the physics figures and become the Oracle. Pure functions; thread-safe.
#pragma once

#include <Eigen/Core>

#include "airs/env/scenario.hpp"

namespace airs::env {

// Unit-modulus phases that (locally) maximise the total legitimate channel
// power sum_k ||g_k||^2 = sum_k ||h_US,k + H_AS^H diag(h_UA,k) v||^2 over
// v = e^{j theta}. The objective is a convex quadratic in v, so the
// linearisation at the current v is a lower bound that is tight there and
// v <- exp(j arg(Q v + c)) never decreases it. Uses only CSI the AP has after
// the pilot phase (the DIRS is silent then). Runs from two starts (the MM step
// taken from v = 0, which aligns each element's cascaded path with the direct
// paths, and coherent combining for the UE with the strongest AIRS link) and
// returns the better local optimum.
Eigen::VectorXd optimize_airs_phases(const State& st, int iterations = 25);

// Objective of optimize_airs_phases for given phases.
double legitimate_channel_power(const State& st, const Eigen::VectorXd& airs_phase);

// The model-based short action: optimised phases, then for each UE the
// optimal ratio given its realised rate (genie-aided: the rate includes this
// slot's DIRS configuration, which no real AP knows in advance).
ShortAction model_based_action(const Scenario& sc, const State& st, Outcome* out = nullptr);

}  // namespace airs::env
