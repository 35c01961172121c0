// Calibration of the jammed uplink to the paper's own reported operating
// points (airs_physics calibrate).
//
// The paper gives three firm SINR numbers and two more that any model must
// answer to (§V-A):
//   Fig. 5: at P = -2 dB the SINR with a 72-element AIRS is 4.3933, 258.90 %
//           above the DIRS-jammed system without AIRS (so 1.2241 without);
//           200 elements add a further 39.61 %.
//   Fig. 4: from 4 W to 20 W the SINR grows 2.79x under the 1024-element DIRS
//           and 4.56x under the active jammer at (200, 200, 0) m.
// Three declared knobs, each physical and each a key of the scenario, are
// fitted to the first three points; the path-loss laws and the geometry stay
// the paper's:
//   extra_loss_db.US  blockage of the UE-AP links (dB),
//   extra_loss_db.UD  blockage of the UE-DIRS links (dB),
//   noise_dbm         the noise floor, i.e. the transmit-power-to-noise ratio.
//
// Why the fit is cheap and exact. Without the AIRS, ZF on G = a H_US gives
// W = W0 / a, so with J0_k = sum_i |w0_k^H h_D,i|^2 and n0_k = ||w0_k||^2 at
// zero extra loss, Gamma_k(p) = 1 / (u J0_k + n n0_k / p) with
// u = 10^((US - UD)/10) and n = sigma^2 10^(US/10). The DIRS growth depends on
// q = n / u alone (monotone: bisection), then the no-AIRS level fixes u
// exactly, and the only knob left, US (with UD and the noise following from
// u and n), is found by bisection on the 72-element SINR, which rises with the
// blockage of the direct link. Every evaluation uses the same realisations
// (common random numbers). evaluate_points() re-computes every point from
// scratch through ScenarioConfig (the reference the fast path is tested
// against).
//
// Pure functions of their inputs; threads only inside run_realisations.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "airs/env/optimizer.hpp"
#include "airs/env/scenario.hpp"
#include "physics_config.hpp"

namespace airs::experiments {

struct Knobs {
  double extra_loss_us_db = 0.0;
  double extra_loss_ud_db = 0.0;
  double noise_dbm = -80.0;
};

// The base scenario with the knobs set (other extra losses unchanged).
airs::env::ScenarioConfig apply_knobs(const airs::env::ScenarioConfig& base, const Knobs& k);

// The model's value of every reported point at one knob set.
struct PointValues {
  double sinr_without_airs = 0.0;   // mean over UEs and realisations, linear
  double sinr_with_airs = 0.0;      // N_A = airs_elements, optimised phases
  double sinr_with_larger = 0.0;    // N_A = larger_airs_elements
  double larger_airs_gain = 0.0;    // sinr_with_larger / sinr_with_airs
  double dirs_growth = 0.0;         // mean SINR at power_hi / at power_lo, no AIRS
  double aj_growth = 0.0;           // the same under the active jammer (reference only; NaN from the fast path)
};

// Mean over the UEs of the DIRS-jammed SINR with zero-forcing on the
// effective channel of `airs_phase` (empty: no AIRS), equal power p_w per UE;
// 0 where G^H G is singular (as evaluate()). Used by the physics figures too.
double mean_jammed_sinr(const airs::env::State& st, const Eigen::VectorXd& airs_phase, double p_w, double noise_w);

// Reference: every point re-computed through apply_knobs and fresh Scenarios
// over realisations [first, first + n) (each realisation's first short
// interval, AIRS at base.airs_initial_position).
PointValues evaluate_points(const airs::env::ScenarioConfig& base, const Knobs& knobs, const CalibrationTargets& t,
                            int first, int n, int threads);

// One fit: the knobs, their model values and whether they respect the knob
// ranges (extra losses >= 0).
struct Fit {
  std::string label;        // what was fitted
  double dirs_growth_target = 0.0;
  airs::env::PhaseObjective objective = airs::env::PhaseObjective::kZfSumRate;
  Knobs knobs;
  PointValues values;
  bool feasible = false;    // every knob inside its range
  std::string note;         // why not, if not
};

// The fast fitter over realisations [first, first + n).
class Calibrator {
 public:
  Calibrator(const airs::env::ScenarioConfig& base, const CalibrationTargets& t, int first, int n, int threads);

  // Fits the no-AIRS level, the 72-element SINR and the given DIRS growth
  // with the given phase optimiser; then evaluates every point at the fit.
  Fit fit(double dirs_growth, airs::env::PhaseObjective objective, const std::string& label) const;

  // Fast-path value of the no-AIRS SINR at power p (W) for (u, n).
  double sinr_without_airs(double u, double n, double p_w) const;
  // Fast-path value of the mean SINR with `elements` AIRS elements.
  double sinr_with_airs(const Knobs& k, int elements, airs::env::PhaseObjective objective) const;

 private:
  airs::env::ScenarioConfig base_;
  CalibrationTargets t_;
  int first_, n_, threads_;
  Eigen::ArrayXXd j0_, n0_;  // realisation x UE, at zero extra loss
  std::vector<airs::env::State> small_, large_;  // AIRS states of the two sizes, zero extra loss
};

// Analytic readings of a growth g from p_lo to p_hi = 5 p_lo under a
// jamming term that grows with p (a DIRS, or a jammer whose power follows the
// UEs'): the noise-to-jamming ratio at p_lo that gives g.
double noise_to_jamming_for_growth(double g, double power_ratio);

// The calibrated launch file: scenario_from the base plus the fitted keys,
// each marked [calibrated] with the point it serves, and the base's physics
// section (so airs_physics runs on it).
std::string calibrated_yaml(const std::string& base_name, const YAML::Node& base_physics, const Fit& fit,
                            const CalibrationTargets& t, const std::string& provenance);

}  // namespace airs::experiments

namespace airs::experiments {

// airs_physics calibrate: fits, the family table, the held-out check; writes
// the calibrated launch file and <report_dir>/calibration.md. Returns 0.
struct CalibrationRun {
  airs::env::ScenarioConfig base;
  CalibrationTargets targets;
  YAML::Node* base_physics = nullptr;  // copied into the written file
  std::string base_file;               // as named in scenario_from (relative to the written file)
  std::string write_path;              // the calibrated launch file
  std::string report_dir;              // calibration.md goes here
  std::string provenance;              // commit / date line for the file header
  int threads = 2;
};
int run_calibration(const CalibrationRun& run);

}  // namespace airs::experiments
