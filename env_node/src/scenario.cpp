#include "airs/env/scenario.hpp"

#include <cmath>
#include <sstream>

#include "airs/env/link.hpp"
#include "airs/env/random.hpp"

namespace airs::env {

namespace {
Eigen::VectorXd sqrt_gains(const Eigen::VectorXd& loss_db);
}  // namespace

std::uint64_t fading_counter(const ScenarioConfig& cfg, const Clock& clock);

std::uint64_t Clock::step_index(int short_per_long, int long_per_episode) const {
  const auto e = static_cast<std::uint64_t>(episode);
  const auto i = static_cast<std::uint64_t>(long_index);
  const auto j = static_cast<std::uint64_t>(short_index);
  return (e * static_cast<std::uint64_t>(long_per_episode) + i) *
             static_cast<std::uint64_t>(short_per_long) +
         j;
}

Scenario::Scenario(ScenarioConfig config) : config_(std::move(config)) {
  config_.finalize();
  const int k_ues = config_.num_ues;
  if (!config_.ue_positions.empty()) {
    ue_positions_ = config_.ue_positions;
  } else {
    Rng rng = make_stream(config_.seed, Stream::kUePlacement);
    const double half = config_.ue_area_side_m / 2.0;
    ue_positions_.reserve(static_cast<std::size_t>(k_ues));
    for (int k = 0; k < k_ues; ++k) {
      Vec3 p = config_.ue_area_center;
      p.x() += rng.uniform(-half, half);
      p.y() += rng.uniform(-half, half);
      ue_positions_.push_back(p);
    }
  }
  ap_antennas_ = ula_positions(config_.ap_position, config_.ap_antennas, config_.spacing_m);
  int nx = 0, nz = 0;
  upa_shape(config_.dirs_elements, nx, nz);
  dirs_elements_ = upa_xz_positions(config_.dirs_position, nx, nz, config_.spacing_m);
  los_ds_ = near_field_los(dirs_elements_, config_.dirs_position, ap_antennas_, config_.wavelength_m);

  pl_us_db_.resize(k_ues);
  pl_ud_db_.resize(k_ues);
  for (int k = 0; k < k_ues; ++k) {
    const Vec3& u = ue_positions_[static_cast<std::size_t>(k)];
    pl_us_db_[k] = path_loss_db(config_.path_loss_ue, (u - config_.ap_position).norm()) + config_.extra_loss_us_db;
    pl_ud_db_[k] = path_loss_db(config_.path_loss_ue, (u - config_.dirs_position).norm()) + config_.extra_loss_ud_db;
  }
  pl_ds_db_ = path_loss_db(config_.path_loss_irs, (config_.dirs_position - config_.ap_position).norm()) +
              config_.extra_loss_ds_db;
  pl_aj_db_ = path_loss_db(config_.path_loss_ue, (config_.aj_position - config_.ap_position).norm());
  tx_power_w_ = Eigen::Map<const Eigen::VectorXd>(config_.tx_power_w.data(), k_ues);
  sqrt_gain_us_ = sqrt_gains(pl_us_db_);
  sqrt_gain_ud_ = sqrt_gains(pl_ud_db_);
  dirs_coeff_.resize(static_cast<Eigen::Index>(config_.dirs_states.size()));
  for (std::size_t s = 0; s < config_.dirs_states.size(); ++s) {
    dirs_coeff_[static_cast<Eigen::Index>(s)] = std::polar(config_.dirs_states[s].amplitude, config_.dirs_states[s].phase_rad);
  }
}

TaskParams Scenario::task(int k) const {
  TaskParams t;
  t.cycles_per_bit = config_.cycles_per_bit;
  t.f_local_hz = config_.f_local_hz[static_cast<std::size_t>(k)];
  t.f_server_hz = config_.f_server_hz;
  t.kappa = config_.kappa;
  t.tx_power_w = config_.tx_power_w[static_cast<std::size_t>(k)];
  t.t_max_s = config_.t_max_s;
  return t;
}

AirsGeometry Scenario::airs_geometry(const Vec3& position) const {
  AirsGeometry a;
  a.position = position;
  const int n = config_.airs_elements;
  const int k_ues = config_.num_ues;
  const int m = config_.ap_antennas;
  const double lambda = config_.wavelength_m;
  const double d = config_.spacing_m;
  a.los_ua.resize(n, k_ues);
  a.path_loss_ua_db.resize(k_ues);
  for (int k = 0; k < k_ues; ++k) {
    const Vec3& u = ue_positions_[static_cast<std::size_t>(k)];
    a.los_ua.col(k) = steering_vector(n, direction_cosine_x(position, u), lambda, d);
    a.path_loss_ua_db[k] = path_loss_db(config_.path_loss_ue, (u - position).norm()) + config_.extra_loss_ua_db;
  }
  const VectorXc a_n = steering_vector(n, direction_cosine_x(position, config_.ap_position), lambda, d);
  const VectorXc a_m = steering_vector(m, direction_cosine_x(config_.ap_position, position), lambda, d);
  a.los_as = a_n * a_m.transpose();
  a.path_loss_as_db =
      path_loss_db(config_.path_loss_irs, (position - config_.ap_position).norm()) + config_.extra_loss_as_db;
  a.sqrt_gain_ua = sqrt_gains(a.path_loss_ua_db);
  return a;
}

State Scenario::initial_state() const {
  State st;
  st.airs = airs_geometry(config_.airs_initial_position);
  st.workload_bits = Eigen::VectorXd::Zero(config_.num_ues);
  st.prev_rate_bps = Eigen::VectorXd::Zero(config_.num_ues);
  return st;
}

void set_airs_position(const Scenario& sc, State& st, const Vec3& position) {
  st.airs = sc.airs_geometry(position);
}

namespace {

// h (rows x cols) <- per column k: sqrt(g_k) (a los[:, k] + b z), z ~ CN(0, 1),
// a = sqrt(K/(K+1)), b = sqrt(1/(K+1)); los may be null (Rayleigh, a = 0).
// Columns are drawn in order from one generator, column-major.
void draw_channel(Rng& rng, MatrixXc& h, Eigen::Index rows, Eigen::Index cols, const MatrixXc* los,
                  const Eigen::VectorXd& sqrt_gain, double k_factor) {
  h.resize(rows, cols);
  NormalGenerator gen(rng);
  const double a = los ? std::sqrt(k_factor / (k_factor + 1.0)) : 0.0;
  const double b = los ? std::sqrt(1.0 / (k_factor + 1.0)) : 1.0;
  for (Eigen::Index k = 0; k < cols; ++k) {
    const double g = sqrt_gain.size() == 1 ? sqrt_gain[0] : sqrt_gain[k];
    gen.fill(h.col(k).data(), static_cast<std::size_t>(rows), g * b, los ? los->col(k).data() : nullptr, g * a);
  }
}

Eigen::VectorXd sqrt_gains(const Eigen::VectorXd& loss_db) {
  Eigen::VectorXd g(loss_db.size());
  for (Eigen::Index i = 0; i < g.size(); ++i) g[i] = std::sqrt(db_to_gain(loss_db[i]));
  return g;
}

Eigen::VectorXd sqrt_gain(double loss_db) { return Eigen::VectorXd::Constant(1, std::sqrt(db_to_gain(loss_db))); }

}  // namespace

void begin_interval(const Scenario& sc, State& st) {
  const ScenarioConfig& cfg = sc.config();
  const int k_ues = cfg.num_ues;
  const int m = cfg.ap_antennas;
  const int nd = cfg.dirs_elements;
  const std::uint64_t t = st.clock.step_index(cfg.short_per_long, cfg.long_per_episode);
  const std::uint64_t f = fading_counter(cfg, st.clock);

  {
    Rng rng = make_stream(cfg.seed, Stream::kWorkload, t);
    st.workload_bits.resize(k_ues);
    for (int k = 0; k < k_ues; ++k) st.workload_bits[k] = rng.uniform(cfg.workload_min_bits, cfg.workload_max_bits);
  }
  {
    Rng rng = make_stream(cfg.seed, Stream::kFadingUS, f);
    draw_channel(rng, st.ch.h_us, m, k_ues, nullptr, sc.sqrt_gain_us(), 0.0);
  }
  draw_airs_channels(sc, st);

  if (cfg.jammer == JammerKind::kDirs) {
    Rng rng_ud = make_stream(cfg.seed, Stream::kFadingUD, f);
    draw_channel(rng_ud, st.ch.h_ud, nd, k_ues, nullptr, sc.sqrt_gain_ud(), 0.0);

    // One data slot of the DIRS: every element picks a state uniformly.
    Rng rng = make_stream(cfg.seed, Stream::kDirs, t);
    const auto n_states = static_cast<std::uint64_t>(cfg.dirs_states.size());
    st.dirs_state.resize(nd);
    st.dirs_coeff.resize(nd);
    if (n_states == 2) {
      for (int base = 0; base < nd; base += 64) {
        std::uint64_t bits = rng.next();
        for (int i = base; i < std::min(nd, base + 64); ++i, bits >>= 1) st.dirs_state[i] = static_cast<int>(bits & 1U);
      }
    } else {
      for (int i = 0; i < nd; ++i) st.dirs_state[i] = static_cast<int>(rng.below(n_states));
    }
    const VectorXc& coeff_of_state = sc.dirs_coefficients();
    for (int i = 0; i < nd; ++i) st.dirs_coeff[i] = coeff_of_state[st.dirs_state[i]];

    // H_DS column by column, each folded into h_D,k = H_DS^H Theta_D H_UD[:, k]
    // while it is still in cache: jam(j, k) = H_DS[:, j]^H (Theta_D H_UD[:, k]).
    // Theta_D H_UD in split real/imaginary form for the vectorised dot products.
    st.scratch_xr.resize(nd, k_ues);
    st.scratch_xi.resize(nd, k_ues);
    for (int k = 0; k < k_ues; ++k) {
      const double* c = reinterpret_cast<const double*>(st.dirs_coeff.data());
      const double* u = reinterpret_cast<const double*>(st.ch.h_ud.col(k).data());
      double* xr = st.scratch_xr.col(k).data();
      double* xi = st.scratch_xi.col(k).data();
#pragma omp simd
      for (int i = 0; i < nd; ++i) {
        xr[i] = c[2 * i] * u[2 * i] - c[2 * i + 1] * u[2 * i + 1];
        xi[i] = c[2 * i] * u[2 * i + 1] + c[2 * i + 1] * u[2 * i];
      }
    }
    Rng rng_ds = make_stream(cfg.seed, Stream::kFadingDS, f);
    NormalGenerator gen(rng_ds);
    const double g = std::sqrt(db_to_gain(sc.path_loss_ds_db()));
    const double a = g * std::sqrt(cfg.rician_k_ds / (cfg.rician_k_ds + 1.0));
    const double b = g * std::sqrt(1.0 / (cfg.rician_k_ds + 1.0));
    st.ch.h_ds.resize(nd, m);
    st.jam.resize(m, k_ues);
    for (int j = 0; j < m; ++j) {
      gen.fill(st.ch.h_ds.col(j).data(), static_cast<std::size_t>(nd), b, sc.los_ds().col(j).data(), a);
      const double* h = reinterpret_cast<const double*>(st.ch.h_ds.col(j).data());
      int k = 0;
      // Three UEs per pass: each element of the column is loaded once and six
      // independent sums keep the FMA units busy.
      for (; k + 3 <= k_ues; k += 3) {
        const double *xr0 = st.scratch_xr.col(k).data(), *xi0 = st.scratch_xi.col(k).data();
        const double *xr1 = st.scratch_xr.col(k + 1).data(), *xi1 = st.scratch_xi.col(k + 1).data();
        const double *xr2 = st.scratch_xr.col(k + 2).data(), *xi2 = st.scratch_xi.col(k + 2).data();
        double re0 = 0.0, im0 = 0.0, re1 = 0.0, im1 = 0.0, re2 = 0.0, im2 = 0.0;
#pragma omp simd reduction(+ : re0, im0, re1, im1, re2, im2)
        for (int i = 0; i < nd; ++i) {
          const double hr = h[2 * i], hi = h[2 * i + 1];  // conj(h) x
          re0 += hr * xr0[i] + hi * xi0[i];
          im0 += hr * xi0[i] - hi * xr0[i];
          re1 += hr * xr1[i] + hi * xi1[i];
          im1 += hr * xi1[i] - hi * xr1[i];
          re2 += hr * xr2[i] + hi * xi2[i];
          im2 += hr * xi2[i] - hi * xr2[i];
        }
        st.jam(j, k) = Complex(re0, im0);
        st.jam(j, k + 1) = Complex(re1, im1);
        st.jam(j, k + 2) = Complex(re2, im2);
      }
      for (; k < k_ues; ++k) {
        const double* xr = st.scratch_xr.col(k).data();
        const double* xi = st.scratch_xi.col(k).data();
        double re = 0.0, im = 0.0;
#pragma omp simd reduction(+ : re, im)
        for (int i = 0; i < nd; ++i) {
          re += h[2 * i] * xr[i] + h[2 * i + 1] * xi[i];
          im += h[2 * i] * xi[i] - h[2 * i + 1] * xr[i];
        }
        st.jam(j, k) = Complex(re, im);
      }
    }
  } else {
    st.ch.h_ud.resize(0, k_ues);
    st.ch.h_ds.resize(0, m);
    st.dirs_state.resize(0);
    st.dirs_coeff.resize(0);
    st.jam.resize(m, 0);
  }
  if (cfg.jammer == JammerKind::kActive) {
    Rng rng = make_stream(cfg.seed, Stream::kFadingAJ, f);
    st.ch.h_aj.resize(m);
    NormalGenerator(rng).fill(st.ch.h_aj.data(), static_cast<std::size_t>(m), std::sqrt(db_to_gain(sc.path_loss_aj_db())));
  } else {
    st.ch.h_aj.resize(0);
  }
}

std::uint64_t fading_counter(const ScenarioConfig& cfg, const Clock& clock) {
  switch (cfg.fading_coherence) {
    case FadingCoherence::kLongInterval:
      return static_cast<std::uint64_t>(clock.episode) * static_cast<std::uint64_t>(cfg.long_per_episode) +
             static_cast<std::uint64_t>(clock.long_index);
    case FadingCoherence::kEpisode:
      return static_cast<std::uint64_t>(clock.episode);
    case FadingCoherence::kShortInterval:
      break;
  }
  return clock.step_index(cfg.short_per_long, cfg.long_per_episode);
}

void draw_airs_channels(const Scenario& sc, State& st) {
  const ScenarioConfig& cfg = sc.config();
  const int k_ues = cfg.num_ues;
  const int m = cfg.ap_antennas;
  const int na = cfg.airs_elements;
  if (na == 0) {
    st.ch.h_ua.resize(0, k_ues);
    st.ch.h_as.resize(0, m);
    return;
  }
  const std::uint64_t f = fading_counter(cfg, st.clock);
  Rng rng_ua = make_stream(cfg.seed, Stream::kFadingUA, f);
  draw_channel(rng_ua, st.ch.h_ua, na, k_ues, &st.airs.los_ua, st.airs.sqrt_gain_ua, cfg.rician_k_ua);
  Rng rng_as = make_stream(cfg.seed, Stream::kFadingAS, f);
  draw_channel(rng_as, st.ch.h_as, na, m, &st.airs.los_as, sqrt_gain(st.airs.path_loss_as_db), cfg.rician_k_as);
}

void effective_channel(const State& st, const Eigen::VectorXd& airs_phase, MatrixXc& g) {
  g = st.ch.h_us;
  if (st.ch.h_ua.rows() == 0) return;
  VectorXc v(airs_phase.size());
  for (Eigen::Index n = 0; n < airs_phase.size(); ++n) v[n] = std::polar(1.0, airs_phase[n]);
  g.noalias() += st.ch.h_as.adjoint() * (v.asDiagonal() * st.ch.h_ua);
}

void evaluate(const Scenario& sc, const State& st, const ShortAction& action, Outcome& out) {
  const ScenarioConfig& cfg = sc.config();
  const int k_ues = cfg.num_ues;
  effective_channel(st, action.airs_phase, out.g);
  if (!zf_combiner(out.g, out.w)) {
    out.sinr = Eigen::VectorXd::Zero(k_ues);
  } else if (cfg.jammer == JammerKind::kActive) {
    sinr_active(out.w, out.g, st.ch.h_aj, cfg.aj_power_w, sc.tx_power_w(), cfg.noise_w, out.sinr);
  } else {
    sinr_dirs(out.w, out.g, st.jam, sc.tx_power_w(), cfg.noise_w, out.sinr);
  }
  for (Eigen::VectorXd* v : {&out.rate_bps, &out.t_local_s, &out.t_offload_s, &out.latency_s,
                             &out.energy_local_j, &out.energy_offload_j, &out.energy_j, &out.penalty,
                             &out.utility, &out.r_out}) {
    v->resize(k_ues);
  }
  out.reward = 0.0;
  for (int k = 0; k < k_ues; ++k) {
    const double rate = shannon_rate(cfg.bandwidth_hz, out.sinr[k]);
    const OffloadCost c = offload_cost(sc.task(k), st.workload_bits[k], rate, action.offload_ratio[k]);
    out.rate_bps[k] = rate;
    out.t_local_s[k] = c.t_local_s;
    out.t_offload_s[k] = c.t_offload_s;
    out.latency_s[k] = c.latency_s;
    out.energy_local_j[k] = c.energy_local_j;
    out.energy_offload_j[k] = c.energy_offload_j;
    out.energy_j[k] = c.energy_j;
    out.penalty[k] = c.penalty;
    out.utility[k] = c.utility;
    out.r_out[k] = rate_penalty(rate, cfg.r_min_bps);
    out.reward += cfg.lambda1 * c.utility + cfg.lambda2 * out.r_out[k];
  }
}

void advance(const Scenario& sc, State& st, const Outcome& out) {
  const ScenarioConfig& cfg = sc.config();
  st.prev_rate_bps = out.rate_bps;
  if (++st.clock.short_index == cfg.short_per_long) {
    st.clock.short_index = 0;
    if (++st.clock.long_index == cfg.long_per_episode) {
      st.clock.long_index = 0;
      ++st.clock.episode;
      st.prev_rate_bps.setZero();
    }
  }
}

std::string validate_short_action(const Scenario& sc, const ShortAction& action) {
  std::ostringstream why;
  if (action.offload_ratio.size() != sc.num_ues()) {
    why << "offload_ratio has " << action.offload_ratio.size() << " entries, expected " << sc.num_ues();
    return why.str();
  }
  if (action.airs_phase.size() != sc.airs_elements()) {
    why << "airs_phase has " << action.airs_phase.size() << " entries, expected " << sc.airs_elements();
    return why.str();
  }
  for (Eigen::Index k = 0; k < action.offload_ratio.size(); ++k) {
    const double r = action.offload_ratio[k];
    if (!std::isfinite(r) || r < 0.0 || r > 1.0) {
      why << "offload_ratio[" << k << "] = " << r << " is outside [0, 1]";
      return why.str();
    }
  }
  for (Eigen::Index n = 0; n < action.airs_phase.size(); ++n) {
    if (!std::isfinite(action.airs_phase[n])) {
      why << "airs_phase[" << n << "] is not finite";
      return why.str();
    }
  }
  return {};
}

}  // namespace airs::env
