// airs_physics: the physics figures of the paper that need no learning.
//
//   airs_physics all --config launch/paper.yaml --out results
//   airs_physics calibrate --config launch/paper.yaml --write launch/paper_calibrated.yaml
//
// Fig. 4: SINR vs transmit power under an active jammer and a DIRS.
// Fig. 5: SINR vs transmit power with and without the AIRS, and the AIRS's
//         SINR gain vs N_A under extra blockage of the UE-side links.
// Fig. 6: utility heat maps over AIRS positions with the model-based
//         optimiser (optimised phases, optimal ratios).
// calibrate: fits the scenario's blockage and noise knobs to the paper's
//         reported SINR points (calibrate.hpp) and writes the calibrated
//         launch file and calibration.md.
// Each writes CSVs, a gnuplot PNG and a markdown fragment <fig>.md that
// scripts/assemble_report.sh gathers into results/REPORT.md.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <yaml-cpp/yaml.h>

#include "airs/config/launch_file.hpp"
#include "airs/env/config.hpp"
#include "airs/env/link.hpp"
#include "airs/env/optimizer.hpp"
#include "airs/env/random.hpp"
#include "airs/env/scenario.hpp"
#include "calibrate.hpp"
#include "montecarlo.hpp"
#include "physics_config.hpp"

namespace fs = std::filesystem;
using namespace airs::env;
using airs::experiments::Estimate;
using airs::experiments::PhysicsConfig;
using airs::experiments::Progress;
using airs::experiments::estimate;
using airs::experiments::ratio_of_means;
using airs::experiments::run_realisations;

namespace {

struct Context {
  ScenarioConfig base;
  PhysicsConfig phys;
  fs::path out;
  fs::path plots;
  int threads = 2;
};

std::string fmt(double v, int prec = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", prec, v);
  return buf;
}

std::string fmt_ci(const Estimate& e, int prec = 3) { return fmt(e.mean, prec) + " ± " + fmt(e.ci95, prec); }

void run_gnuplot(const Context& ctx, const std::string& script) {
  const std::string cmd = "gnuplot -e \"outdir='" + ctx.out.string() + "'\" '" + (ctx.plots / script).string() + "'";
  if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "warning: gnuplot failed for %s\n", script.c_str());
}

// Equal power p for every UE.
Eigen::VectorXd equal_power(int k, double p) { return Eigen::VectorXd::Constant(k, p); }

// ---------------------------------------------------------------- Fig. 4
void fig4(const Context& ctx) {
  const PhysicsConfig& ph = ctx.phys;
  // Variants: active jammers, DIRS sizes, no jammer; no AIRS in this figure.
  struct Variant {
    std::string name, label;
    Scenario sc;
  };
  std::vector<Variant> variants;
  for (const Vec3& p : ph.fig4_aj_positions) {
    ScenarioConfig c = ctx.base;
    c.airs_elements = 0;
    c.jammer = JammerKind::kActive;
    c.aj_position = p;
    std::ostringstream name, label;
    name << "aj_" << p.x() << "_" << p.y() << "_" << p.z();
    label << "AJ at (" << p.x() << ", " << p.y() << ", " << p.z() << ") m, " << c.aj_power_w << " W";
    variants.push_back({name.str(), label.str(), Scenario(c)});
  }
  for (double nd : ph.fig4_dirs_elements) {
    ScenarioConfig c = ctx.base;
    c.airs_elements = 0;
    c.jammer = JammerKind::kDirs;
    c.dirs_elements = static_cast<int>(nd);
    variants.push_back({"dirs_" + std::to_string(c.dirs_elements), "DIRS, N_D = " + std::to_string(c.dirs_elements), Scenario(c)});
  }
  {
    ScenarioConfig c = ctx.base;
    c.airs_elements = 0;
    c.jammer = JammerKind::kNone;
    variants.push_back({"no_jammer", "no jammer", Scenario(c)});
  }
  const int nv = static_cast<int>(variants.size());
  const int np = static_cast<int>(ph.fig4_power_w.size());
  const int width = nv * np + 1;  // + the DIRS saturation limit of the largest DIRS
  const int last_dirs = nv - 2;
  Progress progress("fig4", ph.realisations);
  const Eigen::MatrixXd data = run_realisations(ph.realisations, width, ctx.threads, progress, [&](int r, Eigen::VectorXd& row) {
    for (int v = 0; v < nv; ++v) {
      const Scenario& sc = variants[static_cast<std::size_t>(v)].sc;
      State st = sc.initial_state();
      st.clock.episode = r;
      begin_interval(sc, st);
      MatrixXc w;
      zf_combiner(st.ch.h_us, w);
      Eigen::VectorXd sinr;
      for (int i = 0; i < np; ++i) {
        const Eigen::VectorXd p = equal_power(sc.num_ues(), ph.fig4_power_w[static_cast<std::size_t>(i)]);
        if (sc.config().jammer == JammerKind::kActive) {
          sinr_active(w, st.ch.h_us, st.ch.h_aj, sc.config().aj_power_w, p, sc.config().noise_w, sinr);
        } else {
          sinr_dirs(w, st.ch.h_us, st.jam, p, sc.config().noise_w, sinr);
        }
        row[v * np + i] = sinr.mean();
      }
      if (v == last_dirs) {
        // p -> infinity: Gamma_k -> 1 / sum_i |w_k^H h_D,i|^2.
        const MatrixXc leak = w.adjoint() * st.jam;
        row[width - 1] = (1.0 / leak.cwiseAbs2().rowwise().sum().array()).mean();
      }
    }
  });

  std::ofstream csv(ctx.out / "fig4_sinr_vs_power.csv");

  csv.precision(15);
  csv << "power_w";
  for (const Variant& v : variants) csv << "," << v.name << "_mean," << v.name << "_ci95";
  csv << ",dirs_limit_mean,dirs_limit_ci95\n";
  const Estimate limit = estimate(data.col(width - 1));
  for (int i = 0; i < np; ++i) {
    csv << ph.fig4_power_w[static_cast<std::size_t>(i)];
    for (int v = 0; v < nv; ++v) {
      const Estimate e = estimate(data.col(v * np + i));
      csv << "," << e.mean << "," << e.ci95;
    }
    csv << "," << limit.mean << "," << limit.ci95 << "\n";
  }
  csv.close();
  {
    std::ofstream labels(ctx.out / "fig4_labels.txt");
    for (const Variant& v : variants) labels << v.label << "\n";
    labels << "DIRS N_D = " << static_cast<int>(ph.fig4_dirs_elements.back()) << ": limit p -> inf\n";
  }
  run_gnuplot(ctx, "fig4.gp");

  std::ofstream md(ctx.out / "fig4.md");
  md << "## Fig. 4: SINR versus transmit power under active and DISCO jamming\n\n"
     << "Mean SINR over the K = " << ctx.base.num_ues << " UEs and " << ph.realisations
     << " realisations (95% CI), zero-forcing from pilot-phase CSI, no AIRS. The active jammer (AJ) radiates "
     << ctx.base.aj_power_w << " W (the paper gives no power). CSV: `fig4_sinr_vs_power.csv`.\n\n"
     << "![Fig. 4](fig4.png)\n\n"
     << "| attacker | SINR at " << ph.fig4_power_w.front() << " W | SINR at " << ph.fig4_power_w.back()
     << " W | ratio |\n|---|---|---|---|\n";
  for (int v = 0; v < nv; ++v) {
    const Eigen::VectorXd lo = data.col(v * np), hi = data.col(v * np + np - 1);
    md << "| " << variants[static_cast<std::size_t>(v)].label << " | " << fmt_ci(estimate(lo), 2) << " | "
       << fmt_ci(estimate(hi), 2) << " | " << fmt_ci(ratio_of_means(hi, lo), 3) << " |\n";
  }
  md << "\nWith DISCO jamming the SINR tends to 1 / Σ_i |w_k^H h_D,i|² as the power grows (the DIRS reflects the UEs' "
        "own signals, so signal and jamming scale together); for the largest DIRS that limit is "
     << fmt_ci(limit, 2) << ". Under an AJ the SINR is exactly linear in p, so its mean grows by the power ratio.\n\n"
     << "**Paper:** SINR grows 4.56x under the AJ at (200, 200, 0) m but only 2.79x under the 1024-element DIRS from 4 "
        "to 20 W. **Here:** the qualitative claim holds (power control helps against the AJ and saturates against the "
        "DIRS); the AJ factor is the power ratio itself (" << fmt(ph.fig4_power_w.back() / ph.fig4_power_w.front(), 2)
     << "x, exactly, in any model where the jamming does not depend on p), and the DIRS factor is set by how far "
        "the link is from the saturation limit at 4 W, which the paper's parameters do not pin down.\n\n";
}

// ---------------------------------------------------------------- Fig. 5
double mean_sinr_with_phases(const Scenario& sc, const State& st, const Eigen::VectorXd& phase, double p) {
  return airs::experiments::mean_jammed_sinr(st, phase, p, sc.config().noise_w);
}

// Phases by `objective` for transmit power p per UE (the ZF-rate optimiser
// depends on p / sigma^2; the channel-power one does not).
Eigen::VectorXd phases_at(const Scenario& sc, const State& st, PhaseObjective objective, double p) {
  return optimize_airs_phases(st, objective, Eigen::VectorXd::Constant(sc.num_ues(), p / sc.config().noise_w));
}

std::string optimizer_label(PhaseObjective o) {
  return o == PhaseObjective::kZfSumRate ? "ZF-rate phases" : "channel-power (MM) phases";
}

void fig5(const Context& ctx) {
  const PhysicsConfig& ph = ctx.phys;
  const PhaseObjective main_opt = ph.phase_optimizer;
  const PhaseObjective other_opt =
      main_opt == PhaseObjective::kZfSumRate ? PhaseObjective::kChannelPower : PhaseObjective::kZfSumRate;
  // (a) SINR vs power: no AIRS; each AIRS size with both optimisers; the
  // largest with random phases.
  struct Curve {
    std::string name, label;
    Scenario sc;
    bool random_phase;
    PhaseObjective objective;
  };
  std::vector<Curve> curves;
  {
    ScenarioConfig c = ctx.base;
    c.airs_elements = 0;
    curves.push_back({"no_airs", "W/O AIRS", Scenario(c), false, main_opt});
  }
  for (PhaseObjective o : {main_opt, other_opt}) {
    for (double na : ph.fig5_airs_elements) {
      ScenarioConfig c = ctx.base;
      c.airs_elements = static_cast<int>(na);
      curves.push_back({"airs_" + std::to_string(c.airs_elements) + "_" + phase_objective_name(o),
                        "AIRS N_A = " + std::to_string(c.airs_elements) + ", " + optimizer_label(o), Scenario(c), false, o});
    }
  }
  {
    ScenarioConfig c = ctx.base;
    c.airs_elements = static_cast<int>(ph.fig5_airs_elements.back());
    curves.push_back({"airs_" + std::to_string(c.airs_elements) + "_random",
                      "AIRS N_A = " + std::to_string(c.airs_elements) + ", random phases", Scenario(c), true, main_opt});
  }
  const int nc = static_cast<int>(curves.size());
  const int np = static_cast<int>(ph.fig5_power_dbw.size());
  Eigen::MatrixXd a;
  {
    Progress progress("fig5 SINR vs power", ph.realisations);
    a = run_realisations(ph.realisations, nc * np, ctx.threads, progress, [&](int r, Eigen::VectorXd& row) {
      for (int c = 0; c < nc; ++c) {
        const Curve& cv = curves[static_cast<std::size_t>(c)];
        State st = cv.sc.initial_state();
        st.clock.episode = r;
        begin_interval(cv.sc, st);
        Eigen::VectorXd phase;
        const bool has_airs = cv.sc.airs_elements() > 0;
        if (has_airs && cv.random_phase) {
          Rng rng = make_stream(cv.sc.config().seed, Stream::kExperiment, static_cast<std::uint64_t>(r));
          phase.resize(cv.sc.airs_elements());
          for (Eigen::Index n = 0; n < phase.size(); ++n) phase[n] = rng.uniform(0.0, 2.0 * M_PI);
        } else if (has_airs && cv.objective == PhaseObjective::kChannelPower) {
          phase = optimize_airs_phases(st);
        }
        for (int i = 0; i < np; ++i) {
          const double p = dbw_to_w(ph.fig5_power_dbw[static_cast<std::size_t>(i)]);
          if (has_airs && !cv.random_phase && cv.objective == PhaseObjective::kZfSumRate) phase = phases_at(cv.sc, st, cv.objective, p);
          row[c * np + i] = mean_sinr_with_phases(cv.sc, st, phase, p);
        }
      }
    });
  }
  {
    std::ofstream csv(ctx.out / "fig5_sinr_vs_power.csv");
    csv.precision(15);
    csv << "power_dbw";
    for (const Curve& c : curves) csv << "," << c.name << "_mean," << c.name << "_ci95";
    csv << "\n";
    for (int i = 0; i < np; ++i) {
      csv << ph.fig5_power_dbw[static_cast<std::size_t>(i)];
      for (int c = 0; c < nc; ++c) {
        const Estimate e = estimate(a.col(c * np + i));
        csv << "," << e.mean << "," << e.ci95;
      }
      csv << "\n";
    }
    std::ofstream labels(ctx.out / "fig5_labels.txt");
    for (const Curve& c : curves) labels << c.label << "\n";
  }

  // (b) SINR gain of the AIRS (MM phases) over no AIRS at the configured power,
  // vs N_A, with extra blockage B dB on the UE-AP and UE-DIRS links.
  const int nb = static_cast<int>(ph.fig5_gain_blockage_db.size());
  const int nn = static_cast<int>(ph.fig5_gain_airs_elements.size());
  std::vector<Scenario> without, with;
  for (double b : ph.fig5_gain_blockage_db) {
    ScenarioConfig c = ctx.base;
    c.extra_loss_us_db += b;
    c.extra_loss_ud_db += b;
    c.airs_elements = 0;
    without.emplace_back(c);
    for (double na : ph.fig5_gain_airs_elements) {
      c.airs_elements = static_cast<int>(na);
      with.emplace_back(c);
    }
  }
  const double p0 = ctx.base.tx_power_w.front();
  Eigen::MatrixXd b;
  {
    Progress progress("fig5 AIRS gain", ph.realisations);
    b = run_realisations(ph.realisations, nb * (nn + 1), ctx.threads, progress, [&](int r, Eigen::VectorXd& row) {
      for (int ib = 0; ib < nb; ++ib) {
        {
          const Scenario& sc = without[static_cast<std::size_t>(ib)];
          State st = sc.initial_state();
          st.clock.episode = r;
          begin_interval(sc, st);
          row[ib * (nn + 1)] = mean_sinr_with_phases(sc, st, Eigen::VectorXd(), p0);
        }
        for (int in = 0; in < nn; ++in) {
          const Scenario& sc = with[static_cast<std::size_t>(ib * nn + in)];
          State st = sc.initial_state();
          st.clock.episode = r;
          begin_interval(sc, st);
          row[ib * (nn + 1) + 1 + in] = mean_sinr_with_phases(sc, st, phases_at(sc, st, main_opt, p0), p0);
        }
      }
    });
  }
  std::vector<std::vector<Estimate>> gain(static_cast<std::size_t>(nb));
  {
    std::ofstream csv(ctx.out / "fig5_airs_gain.csv");
    csv.precision(15);
    csv << "airs_elements";
    for (double bd : ph.fig5_gain_blockage_db) csv << ",gain_pct_block" << bd << "_mean,gain_pct_block" << bd << "_ci95";
    csv << "\n";
    for (int ib = 0; ib < nb; ++ib) {
      for (int in = 0; in < nn; ++in) {
        Estimate e = ratio_of_means(b.col(ib * (nn + 1) + 1 + in), b.col(ib * (nn + 1)));
        e.mean = 100.0 * (e.mean - 1.0);
        e.ci95 *= 100.0;
        gain[static_cast<std::size_t>(ib)].push_back(e);
      }
    }
    for (int in = 0; in < nn; ++in) {
      csv << ph.fig5_gain_airs_elements[static_cast<std::size_t>(in)];
      for (int ib = 0; ib < nb; ++ib) {
        const Estimate& e = gain[static_cast<std::size_t>(ib)][static_cast<std::size_t>(in)];
        csv << "," << e.mean << "," << e.ci95;
      }
      csv << "\n";
    }
  }
  run_gnuplot(ctx, "fig5.gp");

  // Fragment.
  int i_paper = 0;  // power point closest to the paper's -2 dB
  for (int i = 0; i < np; ++i) {
    if (std::abs(ph.fig5_power_dbw[static_cast<std::size_t>(i)] + 2.0) <
        std::abs(ph.fig5_power_dbw[static_cast<std::size_t>(i_paper)] + 2.0)) {
      i_paper = i;
    }
  }
  const double p_paper = ph.fig5_power_dbw[static_cast<std::size_t>(i_paper)];
  std::ofstream md(ctx.out / "fig5.md");
  md << "## Fig. 5: the AIRS against DISCO jamming\n\n"
     << "Mean SINR over UEs and " << ph.realisations << " realisations with the DIRS (N_D = " << ctx.base.dirs_elements
     << ") attacking, AIRS at (" << ctx.base.airs_initial_position.x() << ", " << ctx.base.airs_initial_position.y() << ", "
     << ctx.base.airs_initial_position.z() << ") m. Phases: ZF-rate (gradient ascent on the zero-forcing sum rate from "
        "the pilot-phase CSI, optimised at each power), channel-power (MM on the total legitimate channel power, the "
        "first round's optimiser), or random. CSVs: `fig5_sinr_vs_power.csv`, `fig5_airs_gain.csv`.\n\n![Fig. 5](fig5.png)\n\n"
     << "| curve | SINR at " << p_paper << " dBW | change vs W/O AIRS |\n|---|---|---|\n";
  double change_small = 0.0, gain_larger = 0.0;  // main optimiser, smallest and largest AIRS
  for (int c = 0; c < nc; ++c) {
    const Eigen::VectorXd x = a.col(c * np + i_paper);
    Estimate rel = ratio_of_means(x, a.col(i_paper));
    md << "| " << curves[static_cast<std::size_t>(c)].label << " | " << fmt_ci(estimate(x), 3) << " | "
       << (c == 0 ? std::string("-") : (fmt(100.0 * (rel.mean - 1.0), 3) + "% ± " + fmt(100.0 * rel.ci95, 3) + "%")) << " |\n";
  }
  if (ph.fig5_airs_elements.size() >= 2) {
    const int c_small = 1, c_large = static_cast<int>(ph.fig5_airs_elements.size());
    change_small = ratio_of_means(a.col(c_small * np + i_paper), a.col(i_paper)).mean - 1.0;
    gain_larger = ratio_of_means(a.col(c_large * np + i_paper), a.col(c_small * np + i_paper)).mean - 1.0;
  }
  md << "\nSINR gain of the AIRS (" << optimizer_label(main_opt) << ") over no AIRS at p = " << fmt(10.0 * std::log10(p0), 1)
     << " dBW, when the UE-AP and UE-DIRS links suffer an extra blockage loss B on top of the scenario's (the AIRS "
        "links do not):\n\n| N_A |";
  for (double bd : ph.fig5_gain_blockage_db) md << " B = " << bd << " dB |";
  md << "\n|---|";
  for (int ib = 0; ib < nb; ++ib) md << "---|";
  md << "\n";
  for (int in = 0; in < nn; ++in) {
    md << "| " << ph.fig5_gain_airs_elements[static_cast<std::size_t>(in)] << " |";
    for (int ib = 0; ib < nb; ++ib) {
      const Estimate& e = gain[static_cast<std::size_t>(ib)][static_cast<std::size_t>(in)];
      md << " " << fmt(e.mean, 2) << "% ± " << fmt(e.ci95, 2) << "% |";
    }
    md << "\n";
  }
  // Analytic order of magnitude: cascaded vs direct power per AP antenna.
  const Scenario sc0(ctx.base);
  const AirsGeometry ag = sc0.airs_geometry(ctx.base.airs_initial_position);
  const double k_ua = ctx.base.rician_k_ua, k_as = ctx.base.rician_k_as;
  const double na0 = ctx.base.airs_elements;
  // The scenario's path losses include its extra losses.
  const double cascaded = na0 * na0 * db_to_gain(ag.path_loss_as_db) * db_to_gain(ag.path_loss_ua_db.mean()) *
                          (k_as / (k_as + 1.0)) * (k_ua / (k_ua + 1.0));
  const double direct = db_to_gain(sc0.path_loss_us_db().mean());
  const double ratio_db = 10.0 * std::log10(cascaded / direct);
  md << "\nLink budget: with perfectly aligned phases the cascaded path adds at most about N_A² g_AS g_UA (ι/(ι+1))² = "
     << cascaded << " of power per AP antenna (N_A = " << na0 << ", LoS parts only), against g_US = " << direct
     << " for the direct Rayleigh link (extra losses included): a ratio of " << fmt(ratio_db, 1) << " dB. ";
  if (ratio_db < -20.0) {
    md << "So far below the direct link, no phase design can move the SINR by more than a few per cent unless the "
          "direct links are blocked or the AIRS is far larger.";
  } else if (ratio_db > 3.0) {
    md << "The cascaded path is the stronger one, so the AIRS and its phases set the SINR.";
  } else {
    md << "The two paths are comparable, so the AIRS and its phases move the SINR.";
  }
  md << "\n\n**Paper:** with 72 AIRS elements at P = -2 dB the SINR is 4.3933, 258.90% above the DIRS-jammed system "
        "without AIRS; 200 elements add a further 39.61%. **Here:** with "
     << optimizer_label(main_opt) << " at " << p_paper << " dBW, N_A = " << ph.fig5_airs_elements.front() << " changes "
     << "the SINR by " << fmt(100.0 * change_small, 2) << "%, and N_A = " << ph.fig5_airs_elements.back() << " adds "
     << fmt(100.0 * gain_larger, 2) << "% more. ";
  if (std::abs(change_small) < 0.2) {
    md << "The paper's effect does not appear at this scenario's link budget.";
  } else {
    md << "The AIRS effect is of the paper's order; how close each number comes is in the calibration section.";
  }
  md << "\n\n";
}

// ---------------------------------------------------------------- Fig. 6
struct Plane {
  std::string name;             // "xy" or "yz"
  std::vector<Vec3> positions;  // grid points of the plane
  std::vector<std::pair<double, double>> coords;
};

std::vector<Plane> heat_planes(const ScenarioConfig& c, double altitude, double x_fixed) {
  const AirsGrid& g = c.grid;
  Plane xy{"xy", {}, {}}, yz{"yz", {}, {}};
  const double z = g.position(g.nearest_index({g.x_min_m, g.y_min_m, altitude})).z();
  const double x = g.position(g.nearest_index({x_fixed, g.y_min_m, g.z_min_m})).x();
  for (int iy = 0; iy < g.ny(); ++iy) {
    for (int ix = 0; ix < g.nx(); ++ix) {
      const Vec3 p{g.x_min_m + ix * g.step_m, g.y_min_m + iy * g.step_m, z};
      xy.positions.push_back(p);
      xy.coords.push_back({p.x(), p.y()});
    }
  }
  for (int iz = 0; iz < g.nz(); ++iz) {
    for (int iy = 0; iy < g.ny(); ++iy) {
      const Vec3 p{x, g.y_min_m + iy * g.step_m, g.z_min_m + iz * g.step_m};
      yz.positions.push_back(p);
      yz.coords.push_back({p.y(), p.z()});
    }
  }
  return {xy, yz};
}

void fig6(const Context& ctx) {
  const PhysicsConfig& ph = ctx.phys;
  const std::vector<Plane> planes = heat_planes(ctx.base, ph.fig6_xy_altitude_m, ph.fig6_yz_x_m);
  std::ofstream md(ctx.out / "fig6.md");
  double first_spread = 0.0;  // the first blockage row's largest spread (the scenario itself at B = 0)
  bool first_row = true;
  md << "## Fig. 6: utility over AIRS positions\n\n"
     << "Mean sum utility Σ_k U_k (bit/J) over " << ph.realisations
     << " realisations per position with the model-based optimiser at every position (MM phases; per-UE optimal "
        "ratios given the realised rates, i.e. genie-aided on this slot's DIRS configuration). The same fading, DIRS "
        "and workload draws are used at every position (common random numbers), so the spread between two "
        "positions is estimated far more precisely than the per-position intervals suggest (its own interval is in the "
        "table). Left: the (x, y) plane at z = "
     << planes[0].positions.front().z() << " m; right: the (y, z) plane at x = " << planes[1].positions.front().x()
     << " m. Rows: extra blockage of the UE-AP and UE-DIRS links.\n\n![Fig. 6](fig6.png)\n\n"
     << "| blockage | plane | best position (m) | best utility | worst utility | spread (best/worst - 1) |\n"
     << "|---|---|---|---|---|---|\n";
  for (double blockage : ph.fig6_blockage_db) {
    ScenarioConfig c = ctx.base;
    c.extra_loss_us_db += blockage;
    c.extra_loss_ud_db += blockage;
    const Scenario sc(c);
    for (const Plane& plane : planes) {
      const int n = static_cast<int>(plane.positions.size());
      Progress progress("fig6 " + plane.name + " blockage " + fmt(blockage, 0) + " dB", ph.realisations);
      const Eigen::MatrixXd u = run_realisations(ph.realisations, n, ctx.threads, progress, [&](int r, Eigen::VectorXd& row) {
        State st = sc.initial_state();
        st.clock.episode = r;
        begin_interval(sc, st);
        for (int i = 0; i < n; ++i) {
          set_airs_position(sc, st, plane.positions[static_cast<std::size_t>(i)]);
          draw_airs_channels(sc, st);
          Outcome out;
          model_based_action(sc, st, &out, ph.phase_optimizer);
          row[i] = out.utility.sum();
        }
      });
      const std::string file = "fig6_" + plane.name + "_block" + fmt(blockage, 0) + ".csv";
      std::ofstream csv(ctx.out / file);
      csv.precision(15);
      csv << (plane.name == "xy" ? "x_m,y_m" : "y_m,z_m") << ",utility_mean,utility_ci95\n";
      int best = 0, worst = 0;
      std::vector<Estimate> est;
      for (int i = 0; i < n; ++i) {
        est.push_back(estimate(u.col(i)));
        if (est.back().mean > est[static_cast<std::size_t>(best)].mean) best = i;
        if (est.back().mean < est[static_cast<std::size_t>(worst)].mean) worst = i;
      }
      for (int i = 0; i < n; ++i) {
        const auto& [a, b] = plane.coords[static_cast<std::size_t>(i)];
        csv << a << "," << b << "," << est[static_cast<std::size_t>(i)].mean << "," << est[static_cast<std::size_t>(i)].ci95 << "\n";
      }
      const Vec3& bp = plane.positions[static_cast<std::size_t>(best)];
      const Estimate spread = ratio_of_means(u.col(best), u.col(worst));
      if (first_row && std::isfinite(spread.mean)) first_spread = std::max(first_spread, spread.mean - 1.0);
      md << "| " << blockage << " dB | " << plane.name << " | (" << bp.x() << ", " << bp.y() << ", " << bp.z() << ") | "
         << fmt(est[static_cast<std::size_t>(best)].mean, 0) << " | " << fmt(est[static_cast<std::size_t>(worst)].mean, 0)
         << " | "
         << (est[static_cast<std::size_t>(worst)].mean > 0.0
                 ? fmt(100.0 * (spread.mean - 1.0), 3) + "% ± " + fmt(100.0 * spread.ci95, 3) + "%"
                 : std::string("unbounded (the worst position meets no deadline)"))
         << " |\n";
    }
    first_row = false;
  }
  {
    std::ofstream list(ctx.out / "fig6_blockages.txt");
    for (double b : ph.fig6_blockage_db) list << fmt(b, 0) << "\n";
  }
  run_gnuplot(ctx, "fig6.gp");
  md << "\n**Paper:** the utility shows clear, centralised high-utility regions in both planes, sensitive to altitude "
        "and lateral position. **Here:** at B = "
     << fmt(ph.fig6_blockage_db.empty() ? 0.0 : ph.fig6_blockage_db.front(), 0) << " dB the best position beats the worst by "
     << fmt(100.0 * first_spread, 1) << "%. ";
  if (first_spread < 0.05) {
    md << "The map is nearly flat, so the paper's claim does not hold at this scenario's link budget (Fig. 5: the AIRS "
          "path is far below the direct one); structure over position appears only when the direct links are blocked.";
  } else {
    md << "Position matters: the claim holds qualitatively in this scenario (the maps show where the peak lies).";
  }
  md << "\n\n";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"airs_physics: Monte-Carlo physics figures (Figs. 4-6) of the AIRS/DISCO-jamming study"};
  std::string config = "launch/paper.yaml";
  std::string out = "results";
  std::string plots;
  int realisations = 0;
  int threads = 2;
  std::string write = "launch/paper_calibrated.yaml";
  std::vector<std::string> figures;
  app.footer(
      "calibrate fits extra_loss_db.US, extra_loss_db.UD and noise_dbm of the --config scenario to the paper's "
      "reported SINR points (physics.calibration), writes --write (scenario_from the --config file plus the fitted "
      "keys) and <out>/calibration.md. Example:\n"
      "  airs_physics calibrate --config launch/paper.yaml --write launch/paper_calibrated.yaml --out results\n"
      "  airs_physics all --config launch/paper_calibrated.yaml --out results/calibrated");
  app.add_option("figures", figures, "fig4, fig5, fig6, all (the three) or calibrate")
      ->required()
      ->check(CLI::IsMember({"fig4", "fig5", "fig6", "all", "calibrate"}));
  app.add_option("--write", write, "calibrate: the calibrated launch file to write")->capture_default_str();
  app.add_option("--config", config, "Launch YAML with scenario: and physics: sections")->check(CLI::ExistingFile);
  app.add_option("--out", out, "Output directory for CSVs, PNGs and report fragments");
  app.add_option("--plots", plots, "Directory of the gnuplot scripts (default: next to the sources)");
  app.add_option("--realisations", realisations, "Override physics.realisations")->check(CLI::PositiveNumber);
  app.add_option("--threads", threads, "Worker threads")->check(CLI::Range(1, 64));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  try {
    Context ctx;
    ctx.base = load_scenario_file(config, kLaunchFileSections);
    ctx.phys = airs::experiments::parse_physics_config(
        airs::config::child_or_null(airs::config::resolve_launch_file(config), "physics"), ctx.base);
    if (realisations > 0) ctx.phys.realisations = realisations;
    ctx.out = out;
    ctx.plots = plots.empty() ? fs::path(AIRS_PLOTS_DIR) : fs::path(plots);
    ctx.threads = threads;
    fs::create_directories(ctx.out);
    const auto want = [&](const std::string& f) {
      return std::find(figures.begin(), figures.end(), f) != figures.end() ||
             std::find(figures.begin(), figures.end(), "all") != figures.end();
    };
    if (want("fig4")) fig4(ctx);
    if (want("fig5")) fig5(ctx);
    if (want("fig6")) fig6(ctx);
    if (std::find(figures.begin(), figures.end(), "calibrate") != figures.end()) {
      airs::experiments::CalibrationRun run;
      run.base = ctx.base;
      run.targets = ctx.phys.calibration;
      if (realisations > 0) run.targets.realisations = realisations;
      run.base_physics = &ctx.phys.section;
      const fs::path target = fs::absolute(write).lexically_normal();
      run.base_file = fs::absolute(config).lexically_normal().lexically_relative(target.parent_path()).string();
      run.write_path = write;
      run.report_dir = ctx.out.string();
      const char* prov = std::getenv("AIRS_PROVENANCE");
      run.provenance = prov ? prov : "from " + config;
      run.threads = threads;
      airs::experiments::run_calibration(run);
    }
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "airs_physics: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "airs_physics: %s\n", e.what());
    return 1;
  }
  return 0;
}
