#include "airs/env/scenario.hpp"

#include <algorithm>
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

// Elements per pass of add_conj_product: the split block of diag(c) u for
// three UEs (18 KiB) stays in L1 while every column of h streams past it.
constexpr Eigen::Index kProductBlock = 256;

// out(j, k) += sum_i conj(h(i, j)) c_i u(i, k), i.e. out += h^H diag(c) u,
// for h n x m, c n, u n x K. x = diag(c) u is formed block by block in split
// form and each complex product takes three real ones (Gauss): with
// P1 = sum hr xr, P2 = sum hi xi and P3 = sum (hr - hi)(xr + xi), the sum is
// (P1 + P2) + j (P3 - P1 + P2).
void add_conj_product(const MatrixXc& h, const Complex* c, const MatrixXc& u, MatrixXc& out) {
  const Eigen::Index n = h.rows(), m = h.cols(), k_ues = u.cols();
  alignas(64) double xr[3][kProductBlock];
  alignas(64) double xi[3][kProductBlock];
  alignas(64) double xs[3][kProductBlock];
  const double* cp = reinterpret_cast<const double*>(c);
  for (Eigen::Index i0 = 0; i0 < n; i0 += kProductBlock) {
    const Eigen::Index len = std::min(kProductBlock, n - i0);
    const double* cb = cp + 2 * i0;
    for (Eigen::Index k = 0; k < k_ues; k += 3) {
      const int nu = static_cast<int>(std::min<Eigen::Index>(3, k_ues - k));
      for (int t = 0; t < nu; ++t) {
        const double* ub = reinterpret_cast<const double*>(u.col(k + t).data()) + 2 * i0;
        double *r = xr[t], *q = xi[t], *sm = xs[t];
#pragma omp simd
        for (Eigen::Index i = 0; i < len; ++i) {
          const double re = cb[2 * i] * ub[2 * i] - cb[2 * i + 1] * ub[2 * i + 1];
          const double im = cb[2 * i] * ub[2 * i + 1] + cb[2 * i + 1] * ub[2 * i];
          r[i] = re;
          q[i] = im;
          sm[i] = re + im;
        }
      }
      if (nu == 3) {
        // Three UEs per pass: each element of h is loaded once for nine sums.
        const double *r0 = xr[0], *q0 = xi[0], *s0 = xs[0], *r1 = xr[1], *q1 = xi[1], *s1 = xs[1];
        const double *r2 = xr[2], *q2 = xi[2], *s2 = xs[2];
        for (Eigen::Index j = 0; j < m; ++j) {
          const double* hp = reinterpret_cast<const double*>(h.col(j).data()) + 2 * i0;
          double a0 = 0.0, b0 = 0.0, c0 = 0.0, a1 = 0.0, b1 = 0.0, c1 = 0.0, a2 = 0.0, b2 = 0.0, c2 = 0.0;
#pragma omp simd reduction(+ : a0, b0, c0, a1, b1, c1, a2, b2, c2)
          for (Eigen::Index i = 0; i < len; ++i) {
            const double hr = hp[2 * i], hi = hp[2 * i + 1], hd = hr - hi;
            a0 += hr * r0[i];
            b0 += hi * q0[i];
            c0 += hd * s0[i];
            a1 += hr * r1[i];
            b1 += hi * q1[i];
            c1 += hd * s1[i];
            a2 += hr * r2[i];
            b2 += hi * q2[i];
            c2 += hd * s2[i];
          }
          out(j, k) += Complex(a0 + b0, c0 - a0 + b0);
          out(j, k + 1) += Complex(a1 + b1, c1 - a1 + b1);
          out(j, k + 2) += Complex(a2 + b2, c2 - a2 + b2);
        }
        continue;
      }
      for (int t = 0; t < nu; ++t) {
        const double *r0 = xr[t], *q0 = xi[t], *s0 = xs[t];
        for (Eigen::Index j = 0; j < m; ++j) {
          const double* hp = reinterpret_cast<const double*>(h.col(j).data()) + 2 * i0;
          double a0 = 0.0, b0 = 0.0, c0 = 0.0;
#pragma omp simd reduction(+ : a0, b0, c0)
          for (Eigen::Index i = 0; i < len; ++i) {
            const double hr = hp[2 * i], hi = hp[2 * i + 1];
            a0 += hr * r0[i];
            b0 += hi * q0[i];
            c0 += (hr - hi) * s0[i];
          }
          out(j, k + t) += Complex(a0 + b0, c0 - a0 + b0);
        }
      }
    }
  }
}

// e^{j theta} for every theta, vectorised: theta = q pi/2 + r with |r| <= pi/4
// (Cody-Waite with two parts of pi/2, enough for |theta| <= 2^20), and the
// fdlibm polynomials for sin r and cos r: within a few 1e-16 of std::polar.
// Larger or non-finite angles go through std::polar itself.
void unit_phasors(const Eigen::VectorXd& theta, VectorXc& v) {
  constexpr double kTwoOverPi = 0.63661977236758134308;
  constexpr double kPio2Hi = 1.57079632679489655800e+00;  // pi/2 rounded to double
  constexpr double kPio2Lo = 6.12323399573676603587e-17;  // pi/2 - kPio2Hi
  constexpr double kMaxReduced = 1048576.0;
  constexpr double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03,
                   S3 = -1.98412698298579493134e-04, S4 = 2.75573137070700676789e-06,
                   S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
  constexpr double C1 = 4.16666666666666019037e-02, C2 = -1.38888888888741095749e-03,
                   C3 = 2.48015872894767294178e-05, C4 = -2.75573143513906633035e-07,
                   C5 = 2.08757232129817482790e-09, C6 = -1.13596475577881948265e-11;
  const Eigen::Index n = theta.size();
  v.resize(n);
  const double* x = theta.data();
  double* out = reinterpret_cast<double*>(v.data());
  int unreduced = 0;
#pragma omp simd reduction(+ : unreduced)
  for (Eigen::Index i = 0; i < n; ++i) {
    const bool ok = std::abs(x[i]) <= kMaxReduced;
    unreduced += ok ? 0 : 1;
    const double xi = ok ? x[i] : 0.0;
    const double q = std::nearbyint(xi * kTwoOverPi);
    const double r = std::fma(-q, kPio2Lo, std::fma(-q, kPio2Hi, xi));
    const double z = r * r;
    const double sr = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
    const double cr = 1.0 - 0.5 * z + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    const int quadrant = static_cast<int>(q) & 3;
    const bool swap = (quadrant & 1) != 0;
    const double sn = swap ? cr : sr;
    const double cs = swap ? sr : cr;
    out[2 * i] = (quadrant == 1 || quadrant == 2) ? -cs : cs;
    out[2 * i + 1] = (quadrant & 2) != 0 ? -sn : sn;
  }
  if (unreduced > 0) {
    for (Eigen::Index i = 0; i < n; ++i) {
      if (!(std::abs(x[i]) <= kMaxReduced)) v[i] = std::polar(1.0, x[i]);
    }
  }
}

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
    const VectorXc& coeff_of_state = sc.dirs_coefficients();
    if (n_states == 2) {
      // Bit b of draw w is element 64 w + b. The coefficient is a select, not
      // a branch: the states are coin flips.
      const double c0r = coeff_of_state[0].real(), c0i = coeff_of_state[0].imag();
      const double c1r = coeff_of_state[1].real(), c1i = coeff_of_state[1].imag();
      for (int base = 0; base < nd; base += 64) {
        const std::uint64_t bits = rng.next();
        int* state = st.dirs_state.data() + base;
        for (int half = 0; half < 2 && base + 32 * half < nd; ++half) {
          const auto word = static_cast<std::uint32_t>(bits >> (32 * half));
          const int len = std::min(32, nd - base - 32 * half);
          int* out = state + 32 * half;
#pragma omp simd
          for (int b = 0; b < len; ++b) out[b] = static_cast<int>((word >> b) & 1U);
        }
      }
      const int* state = st.dirs_state.data();
      double* coeff = reinterpret_cast<double*>(st.dirs_coeff.data());
#pragma omp simd
      for (int i = 0; i < nd; ++i) {
        const bool one = state[i] != 0;
        coeff[2 * i] = one ? c1r : c0r;
        coeff[2 * i + 1] = one ? c1i : c0i;
      }
    } else {
      for (int i = 0; i < nd; ++i) st.dirs_state[i] = static_cast<int>(rng.below(n_states));
      for (int i = 0; i < nd; ++i) st.dirs_coeff[i] = coeff_of_state[st.dirs_state[i]];
    }

    // h_D,k = H_DS^H Theta_D H_UD[:, k], once all of H_DS is drawn.
    Rng rng_ds = make_stream(cfg.seed, Stream::kFadingDS, f);
    NormalGenerator gen(rng_ds);
    const double g = std::sqrt(db_to_gain(sc.path_loss_ds_db()));
    const double a = g * std::sqrt(cfg.rician_k_ds / (cfg.rician_k_ds + 1.0));
    const double b = g * std::sqrt(1.0 / (cfg.rician_k_ds + 1.0));
    st.ch.h_ds.resize(nd, m);
    for (int j = 0; j < m; ++j) {
      gen.fill(st.ch.h_ds.col(j).data(), static_cast<std::size_t>(nd), b, sc.los_ds().col(j).data(), a);
    }
    st.jam.setZero(m, k_ues);
    add_conj_product(st.ch.h_ds, st.dirs_coeff.data(), st.ch.h_ud, st.jam);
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
  thread_local VectorXc v;  // per thread: callers may share one State read-only
  unit_phasors(airs_phase, v);
  add_conj_product(st.ch.h_as, v.data(), st.ch.h_ua, g);  // += H_AS^H Theta_A H_UA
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
