#include "calibrate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "airs/env/config.hpp"
#include "airs/env/link.hpp"
#include "montecarlo.hpp"

namespace airs::experiments {

using airs::env::MatrixXc;
using airs::env::PhaseObjective;
using airs::env::Scenario;
using airs::env::ScenarioConfig;
using airs::env::State;

ScenarioConfig apply_knobs(const ScenarioConfig& base, const Knobs& k) {
  ScenarioConfig c = base;
  c.extra_loss_us_db = k.extra_loss_us_db;
  c.extra_loss_ud_db = k.extra_loss_ud_db;
  c.noise_w = airs::env::dbm_to_w(k.noise_dbm);
  return c;
}

namespace {

State drawn(const Scenario& sc, int r) {
  State st = sc.initial_state();
  st.clock.episode = r;
  airs::env::begin_interval(sc, st);
  return st;
}

double mean_sinr(const MatrixXc& g, const MatrixXc& jam, double p_w, double noise_w, bool active = false,
                 const airs::env::VectorXc* hj = nullptr, double pj = 0.0) {
  MatrixXc w;
  if (!airs::env::zf_combiner(g, w)) return 0.0;
  Eigen::VectorXd sinr;
  const Eigen::VectorXd p = Eigen::VectorXd::Constant(g.cols(), p_w);
  if (active) {
    airs::env::sinr_active(w, g, *hj, pj, p, noise_w, sinr);
  } else {
    airs::env::sinr_dirs(w, g, jam, p, noise_w, sinr);
  }
  return sinr.mean();
}

Eigen::VectorXd phases_for(const State& st, double p_w, double noise_w, PhaseObjective objective) {
  return airs::env::optimize_airs_phases(st, objective, Eigen::VectorXd::Constant(st.ch.h_us.cols(), p_w / noise_w));
}

// Smallest x in [lo, hi] with f(x) >= target for an increasing f (bisection).
double bisect(const std::function<double(double)>& f, double target, double lo, double hi, int steps) {
  for (int i = 0; i < steps; ++i) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) >= target ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

double mean_jammed_sinr(const State& st, const Eigen::VectorXd& airs_phase, double p_w, double noise_w) {
  MatrixXc g;
  airs::env::effective_channel(st, airs_phase, g);
  return mean_sinr(g, st.jam, p_w, noise_w);
}

PointValues evaluate_points(const ScenarioConfig& base, const Knobs& knobs, const CalibrationTargets& t, int first,
                            int n, int threads) {
  ScenarioConfig c = apply_knobs(base, knobs);
  c.dirs_elements = t.dirs_elements;
  c.jammer = airs::env::JammerKind::kDirs;
  ScenarioConfig none = c;
  none.airs_elements = 0;
  ScenarioConfig aj = none;
  aj.jammer = airs::env::JammerKind::kActive;
  ScenarioConfig small = c, large = c;
  small.airs_elements = t.airs_elements;
  large.airs_elements = t.larger_airs_elements;
  const Scenario sc_none(none), sc_aj(aj), sc_small(small), sc_large(large);
  const double p0 = airs::env::dbw_to_w(t.power_dbw);
  const double noise = c.noise_w;
  // Columns: S0(p0), S0(lo), S0(hi), AJ(lo), AJ(hi), S_small(p0), S_large(p0).
  Eigen::MatrixXd rows(n, 7);
  parallel_for(n, threads, [&](int i) {
    const int r = first + i;
    const State s0 = drawn(sc_none, r);
    rows(i, 0) = mean_sinr(s0.ch.h_us, s0.jam, p0, noise);
    rows(i, 1) = mean_sinr(s0.ch.h_us, s0.jam, t.power_lo_w, noise);
    rows(i, 2) = mean_sinr(s0.ch.h_us, s0.jam, t.power_hi_w, noise);
    const State sa = drawn(sc_aj, r);
    rows(i, 3) = mean_sinr(sa.ch.h_us, sa.jam, t.power_lo_w, noise, true, &sa.ch.h_aj, aj.aj_power_w);
    rows(i, 4) = mean_sinr(sa.ch.h_us, sa.jam, t.power_hi_w, noise, true, &sa.ch.h_aj, aj.aj_power_w);
    const State ss = drawn(sc_small, r);
    rows(i, 5) = mean_jammed_sinr(ss, phases_for(ss, p0, noise, t.objective), p0, noise);
    const State sl = drawn(sc_large, r);
    rows(i, 6) = mean_jammed_sinr(sl, phases_for(sl, p0, noise, t.objective), p0, noise);
  });
  const Eigen::VectorXd m = rows.colwise().mean();
  PointValues v;
  v.sinr_without_airs = m[0];
  v.dirs_growth = m[2] / m[1];
  v.aj_growth = m[4] / m[3];
  v.sinr_with_airs = m[5];
  v.sinr_with_larger = m[6];
  v.larger_airs_gain = m[6] / m[5];
  return v;
}

Calibrator::Calibrator(const ScenarioConfig& base, const CalibrationTargets& t, int first, int n, int threads)
    : base_(base), t_(t), first_(first), n_(n), threads_(threads) {
  ScenarioConfig c = apply_knobs(base, Knobs{0.0, 0.0, -80.0});
  c.dirs_elements = t.dirs_elements;
  c.jammer = airs::env::JammerKind::kDirs;
  ScenarioConfig none = c, small = c, large = c;
  none.airs_elements = 0;
  small.airs_elements = t.airs_elements;
  large.airs_elements = t.larger_airs_elements;
  const Scenario sc_none(none), sc_small(small), sc_large(large);
  const int k_ues = c.num_ues;
  j0_.resize(n, k_ues);
  n0_.resize(n, k_ues);
  small_.resize(static_cast<std::size_t>(n));
  large_.resize(static_cast<std::size_t>(n));
  parallel_for(n, threads, [&](int i) {
    const State s0 = drawn(sc_none, first + i);
    MatrixXc w;
    if (!airs::env::zf_combiner(s0.ch.h_us, w)) throw std::runtime_error("calibrate: singular direct channel");
    for (int k = 0; k < k_ues; ++k) {
      j0_(i, k) = (w.col(k).adjoint() * s0.jam).cwiseAbs2().sum();  // sum_i |w0_k^H h_D,i|^2
      n0_(i, k) = w.col(k).squaredNorm();
    }
    small_[static_cast<std::size_t>(i)] = drawn(sc_small, first + i);
    large_[static_cast<std::size_t>(i)] = drawn(sc_large, first + i);
  });
}

double Calibrator::sinr_without_airs(double u, double n, double p_w) const {
  // Gamma_k = 1 / (u J0_k + n n0_k / p).
  return (1.0 / (u * j0_ + (n / p_w) * n0_).array()).mean();
}

double Calibrator::sinr_with_airs(const Knobs& k, int elements, PhaseObjective objective) const {
  const std::vector<State>& states = elements == t_.airs_elements ? small_ : large_;
  if (elements != t_.airs_elements && elements != t_.larger_airs_elements) {
    throw std::invalid_argument("calibrate: no states with " + std::to_string(elements) + " AIRS elements");
  }
  const double a_us = std::pow(10.0, -k.extra_loss_us_db / 20.0), a_ud = std::pow(10.0, -k.extra_loss_ud_db / 20.0);
  const double noise = airs::env::dbm_to_w(k.noise_dbm), p0 = airs::env::dbw_to_w(t_.power_dbw);
  Eigen::VectorXd out(n_);
  parallel_for(n_, threads_, [&](int i) {
    State st = states[static_cast<std::size_t>(i)];
    st.ch.h_us *= a_us;
    st.jam *= a_ud;  // h_D,k = H_DS^H Theta_D H_UD[:,k] scales with the UD amplitude
    out[i] = mean_jammed_sinr(st, phases_for(st, p0, noise, objective), p0, noise);
  });
  return out.mean();
}

Fit Calibrator::fit(double dirs_growth, PhaseObjective objective, const std::string& label) const {
  Fit f;
  f.label = label;
  f.dirs_growth_target = dirs_growth;
  f.objective = objective;
  const double p0 = airs::env::dbw_to_w(t_.power_dbw);
  // 1. q = n / u from the DIRS growth, which rises with q (bisection in log q).
  const auto growth = [&](double log_q) {
    const double q = std::exp(log_q);
    return sinr_without_airs(1.0, q, t_.power_hi_w) / sinr_without_airs(1.0, q, t_.power_lo_w);
  };
  // Bracket around the q at which noise and jamming are equal at power_lo.
  const double q_ref = j0_.mean() / n0_.mean() * t_.power_lo_w;
  const double log_q = bisect(growth, dirs_growth, std::log(q_ref * 1e-12), std::log(q_ref * 1e12), 100);
  const double q = std::exp(log_q);
  // 2. u from the no-AIRS level: S0 = mean 1 / (J0 + q n0 / p0) / u.
  const double u = sinr_without_airs(1.0, q, p0) / t_.sinr_without_airs;
  const double n = q * u;
  // 3. US from the AIRS point; UD and the noise follow from u and n.
  const auto knobs_at = [&](double us) {
    Knobs k;
    k.extra_loss_us_db = us;
    k.extra_loss_ud_db = us - 10.0 * std::log10(u);
    k.noise_dbm = 10.0 * std::log10(n * std::pow(10.0, -us / 10.0)) + 30.0;
    return k;
  };
  const auto with_airs = [&](double us) { return sinr_with_airs(knobs_at(us), t_.airs_elements, objective); };
  const double lo = 0.0, hi = 90.0;
  if (with_airs(hi) < t_.sinr_with_airs) {
    f.note = "the AIRS point is out of reach below " + std::to_string(static_cast<int>(hi)) + " dB of blockage";
    f.knobs = knobs_at(hi);
  } else if (with_airs(lo) > t_.sinr_with_airs) {
    f.note = "the AIRS point is exceeded with no blockage";
    f.knobs = knobs_at(lo);
  } else {
    f.knobs = knobs_at(bisect(with_airs, t_.sinr_with_airs, lo, hi, 14));
  }
  f.feasible = f.note.empty() && f.knobs.extra_loss_us_db >= 0.0 && f.knobs.extra_loss_ud_db >= 0.0;
  if (f.note.empty() && !f.feasible) f.note = "needs a negative extra loss on UE-DIRS (a gain)";
  // 4. Every point at the fit, by the fast path.
  const double us = f.knobs.extra_loss_us_db;
  const double n_fit = airs::env::dbm_to_w(f.knobs.noise_dbm) * std::pow(10.0, us / 10.0);
  const double u_fit = std::pow(10.0, (us - f.knobs.extra_loss_ud_db) / 10.0);
  f.values.sinr_without_airs = sinr_without_airs(u_fit, n_fit, p0);
  f.values.dirs_growth = sinr_without_airs(u_fit, n_fit, t_.power_hi_w) / sinr_without_airs(u_fit, n_fit, t_.power_lo_w);
  f.values.sinr_with_airs = sinr_with_airs(f.knobs, t_.airs_elements, objective);
  f.values.sinr_with_larger = sinr_with_airs(f.knobs, t_.larger_airs_elements, objective);
  f.values.larger_airs_gain = f.values.sinr_with_larger / f.values.sinr_with_airs;
  f.values.aj_growth = std::numeric_limits<double>::quiet_NaN();  // evaluate_points computes it
  return f;
}

double noise_to_jamming_for_growth(double g, double power_ratio) {
  // (1 + x) / (1 + x / ratio) = g  =>  x = (g - 1) / (1 - g / ratio).
  if (!(g > 1.0 && g < power_ratio)) return std::numeric_limits<double>::quiet_NaN();
  return (g - 1.0) / (1.0 - g / power_ratio);
}

std::string calibrated_yaml(const std::string& base_name, const YAML::Node& base_physics, const Fit& fit,
                            const CalibrationTargets& t, const std::string& provenance) {
  char buf[512];
  std::ostringstream y;
  y << "# The paper's scenario calibrated to the paper's own reported operating points.\n"
    << "# Written by `airs_physics calibrate` (" << provenance << "); do not edit by hand:\n"
    << "# run it again. Everything not below is " << base_name << "'s scenario (scenario_from).\n"
    << "# The three knobs are fitted to three reported points with common random numbers over\n"
    << "# " << t.realisations << " realisations, phases by the " << airs::env::phase_objective_name(fit.objective)
    << " optimiser; results/calibration.md gives\n"
    << "# every point's residual and the family of fits that come close.\n"
    << "scenario_from: " << base_name << "\n\n"
    << "scenario:\n  radio:\n";
  std::snprintf(buf, sizeof buf,
                "    noise_dbm: %.2f                 # [calibrated] Fig. 4: DIRS SINR growth %.2fx from %g to %g W "
                "(model %.3fx)\n",
                fit.knobs.noise_dbm, t.dirs_growth, t.power_lo_w, t.power_hi_w, fit.values.dirs_growth);
  y << buf;
  y << "    extra_loss_db:\n";
  std::snprintf(buf, sizeof buf,
                "      US: %.2f                      # [calibrated] Fig. 5: SINR %.4f with %d AIRS elements at %g dBW "
                "(model %.4f)\n",
                fit.knobs.extra_loss_us_db, t.sinr_with_airs, t.airs_elements, t.power_dbw, fit.values.sinr_with_airs);
  y << buf;
  std::snprintf(buf, sizeof buf,
                "      UD: %.2f                      # [calibrated] Fig. 5: SINR %.4f without AIRS at %g dBW (model "
                "%.4f)\n",
                fit.knobs.extra_loss_ud_db, t.sinr_without_airs, t.power_dbw, fit.values.sinr_without_airs);
  y << buf << "\n";
  if (base_physics && base_physics.IsMap()) {
    YAML::Node physics = YAML::Clone(base_physics);
    YAML::Emitter e;
    YAML::Node root;
    root["physics"] = physics;
    e << root;
    y << "# The physics figures on this scenario (" << base_name << "'s settings).\n" << e.c_str() << "\n";
  }
  return y.str();
}

}  // namespace airs::experiments

namespace airs::experiments {

namespace {

std::string f3(double v, int prec = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", prec, v);
  return buf;
}

std::string pct(double model, double paper) { return f3(100.0 * (model / paper - 1.0), 1) + "%"; }

}  // namespace

int run_calibration(const CalibrationRun& run) {
  const CalibrationTargets& t = run.targets;
  const int n = t.realisations;
  std::fprintf(stderr, "calibrate: drawing %d realisations (N_A = %d and %d)\n", n, t.airs_elements, t.larger_airs_elements);
  const Calibrator cal(run.base, t, 0, n, run.threads);
  std::vector<Fit> family;
  const auto add = [&](const Calibrator& c, double g, PhaseObjective obj, const std::string& label) {
    std::fprintf(stderr, "calibrate: fit %s\n", label.c_str());
    family.push_back(c.fit(g, obj, label));
    return family.back();
  };
  const Fit best = add(cal, t.dirs_growth, t.objective, "the three points");
  const PhaseObjective other =
      t.objective == PhaseObjective::kZfSumRate ? PhaseObjective::kChannelPower : PhaseObjective::kZfSumRate;
  add(cal, t.dirs_growth, other, std::string("the three points, ") + airs::env::phase_objective_name(other) + " phases");
  for (double g : t.family_dirs_growth) add(cal, g, t.objective, "DIRS growth " + f3(g, 2) + "x instead");
  // Stability: the same fit on each half of the realisations.
  std::vector<Fit> halves;
  for (int h = 0; h < 2; ++h) {
    std::fprintf(stderr, "calibrate: fit on half %d\n", h + 1);
    const Calibrator c(run.base, t, h * (n / 2), n / 2, run.threads);
    halves.push_back(c.fit(t.dirs_growth, t.objective, "half " + std::to_string(h + 1)));
  }
  // Held out: every point re-computed from scratch on realisations [n, 2n).
  std::fprintf(stderr, "calibrate: held-out check on realisations %d..%d\n", n, 2 * n - 1);
  const PointValues held = evaluate_points(run.base, best.knobs, t, n, n, run.threads);

  {
    std::ofstream y(run.write_path);
    if (!y) throw std::runtime_error("calibrate: cannot write " + run.write_path);
    y << calibrated_yaml(run.base_file, run.base_physics ? *run.base_physics : YAML::Node(), best, t, run.provenance);
    if (!y.flush()) throw std::runtime_error("calibrate: cannot write " + run.write_path);
  }

  const double ratio = t.power_hi_w / t.power_lo_w;
  std::ofstream md(std::filesystem::path(run.report_dir) / "calibration.md");
  md << "## Calibration: the scenario fitted to the paper's own operating points\n\n"
     << "`airs_physics calibrate` fits three declared knobs, each a key of the scenario, to the three firm SINR points "
        "the paper reports, keeping its path-loss laws and geometry: the blockage of the UE-AP links "
        "(`extra_loss_db.US`), of the UE-DIRS links (`extra_loss_db.UD`), and the noise floor (`noise_dbm`, i.e. the "
        "power-to-noise ratio). Mean SINR over the K UEs and "
     << n << " realisations (the same draws for every knob set), AIRS of " << t.airs_elements
     << " elements at the scenario's initial position, phases by the `" << airs::env::phase_objective_name(t.objective)
     << "` optimiser at the evaluated power. Without the AIRS the SINR is 1 / (u J0 + n n0 / p) in closed form, so "
        "the DIRS growth fixes the noise-to-jamming split, the no-AIRS level fixes the jamming, and one bisection on "
        "the UE-AP blockage fits the AIRS point. Written: `"
     << run.write_path << "`.\n\n"
     << "| knob | fitted | halves of the realisations |\n|---|---|---|\n"
     << "| extra_loss_db.US (dB) | " << f3(best.knobs.extra_loss_us_db, 2) << " | " << f3(halves[0].knobs.extra_loss_us_db, 2)
     << ", " << f3(halves[1].knobs.extra_loss_us_db, 2) << " |\n"
     << "| extra_loss_db.UD (dB) | " << f3(best.knobs.extra_loss_ud_db, 2) << " | " << f3(halves[0].knobs.extra_loss_ud_db, 2)
     << ", " << f3(halves[1].knobs.extra_loss_ud_db, 2) << " |\n"
     << "| noise_dbm | " << f3(best.knobs.noise_dbm, 2) << " | " << f3(halves[0].knobs.noise_dbm, 2) << ", "
     << f3(halves[1].knobs.noise_dbm, 2) << " |\n\n"
     << "Every point at the fit, on the fitted realisations and re-computed from scratch on " << n
     << " other realisations through the written scenario:\n\n"
     << "| point | paper | fit | held out | residual (held out) |\n|---|---|---|---|---|\n"
     << "| SINR without AIRS at " << t.power_dbw << " dBW (fitted) | " << f3(t.sinr_without_airs, 4) << " | "
     << f3(best.values.sinr_without_airs, 4) << " | " << f3(held.sinr_without_airs, 4) << " | "
     << pct(held.sinr_without_airs, t.sinr_without_airs) << " |\n"
     << "| SINR with " << t.airs_elements << " AIRS elements (fitted) | " << f3(t.sinr_with_airs, 4) << " | "
     << f3(best.values.sinr_with_airs, 4) << " | " << f3(held.sinr_with_airs, 4) << " | "
     << pct(held.sinr_with_airs, t.sinr_with_airs) << " |\n"
     << "| DIRS growth " << t.power_lo_w << " to " << t.power_hi_w << " W, N_D = " << t.dirs_elements << " (fitted) | "
     << f3(t.dirs_growth, 2) << "x | " << f3(best.values.dirs_growth, 3) << "x | " << f3(held.dirs_growth, 3) << "x | "
     << pct(held.dirs_growth, t.dirs_growth) << " |\n"
     << "| SINR gain " << t.airs_elements << " to " << t.larger_airs_elements << " elements (not fitted) | "
     << f3(t.larger_airs_gain, 4) << "x | " << f3(best.values.larger_airs_gain, 3) << "x | "
     << f3(held.larger_airs_gain, 3) << "x | " << pct(held.larger_airs_gain, t.larger_airs_gain) << " |\n"
     << "| active-jammer growth " << t.power_lo_w << " to " << t.power_hi_w << " W (not fitted) | " << f3(t.aj_growth, 2)
     << "x | - | " << f3(held.aj_growth, 3) << "x | " << pct(held.aj_growth, t.aj_growth) << " |\n\n"
     << "The family of fits: each row fits the no-AIRS level and the AIRS point exactly and the DIRS growth named in "
        "its first column (or uses the other phase optimiser); values by the fast path on the fitted realisations.\n\n"
     << "| fit | phases | DIRS growth | US (dB) | UD (dB) | noise (dBm) | SINR w/o AIRS | SINR " << t.airs_elements
     << " el. | gain to " << t.larger_airs_elements << " el. | in range |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Fit& f : family) {
    md << "| " << f.label << " | " << airs::env::phase_objective_name(f.objective) << " | " << f3(f.values.dirs_growth, 3)
       << "x | " << f3(f.knobs.extra_loss_us_db, 2) << " | " << f3(f.knobs.extra_loss_ud_db, 2) << " | "
       << f3(f.knobs.noise_dbm, 2) << " | " << f3(f.values.sinr_without_airs, 4) << " | " << f3(f.values.sinr_with_airs, 4)
       << " | " << f3(f.values.larger_airs_gain, 3) << "x | " << (f.feasible ? "yes" : "no: " + f.note) << " |\n";
  }
  double g_lo = 1e300, g_hi = -1e300;
  for (const Fit& f : family) {
    g_lo = std::min(g_lo, f.values.larger_airs_gain);
    g_hi = std::max(g_hi, f.values.larger_airs_gain);
  }
  const bool reachable = g_lo <= t.larger_airs_gain && t.larger_airs_gain <= g_hi;
  md << "\n**Are the paper's points consistent?**\n\n"
     << "- From " << t.airs_elements << " to " << t.larger_airs_elements << " elements the family gives "
     << f3(g_lo, 3) << "x to " << f3(g_hi, 3) << "x against the paper's " << f3(t.larger_airs_gain, 4) << "x: "
     << (reachable ? "reachable within the family, so the three fitted points and this one can hold together."
                   : "not reachable by any fit that holds the other points, so the paper's +" +
                         f3(100.0 * (t.larger_airs_gain - 1.0), 2) + "% cannot come from the same model with optimised phases.")
     << "\n"
     << "- Under an active jammer of fixed power the SINR is p / (P_J |w^H h_J|² + σ² ||w||²), exactly linear in p, so "
        "every average of it grows by the power ratio ("
     << f3(ratio, 2) << "x; measured " << f3(held.aj_growth, 3) << "x) whatever the knobs. The paper's " << f3(t.aj_growth, 2)
     << "x is below that bound: it implies either a jammer whose power follows the UEs' (then the noise-to-jamming "
        "ratio at "
     << t.power_lo_w << " W would be " << f3(noise_to_jamming_for_growth(t.aj_growth, ratio), 1)
     << "), or a sweep that ended at " << f3(t.power_lo_w * t.aj_growth, 2) << " W rather than " << t.power_hi_w
     << " W, or a plotted quantity that is not linear in p (a rate). No knob of this model can move it.\n"
     << "- The DIRS growth of " << f3(t.dirs_growth, 2) << "x corresponds, for a jamming term that grows with p, to a "
        "noise-to-jamming ratio of about "
     << f3(noise_to_jamming_for_growth(t.dirs_growth, ratio), 2) << " at " << t.power_lo_w
     << " W: at the paper's operating points the noise floor, not the DIRS, limits the SINR, which is why the "
        "power-to-noise ratio must be a knob.\n\n";
  std::fprintf(stderr, "calibrate: US %.2f dB, UD %.2f dB, noise %.2f dBm -> %s\n", best.knobs.extra_loss_us_db,
               best.knobs.extra_loss_ud_db, best.knobs.noise_dbm, run.write_path.c_str());
  return 0;
}

}  // namespace airs::experiments
