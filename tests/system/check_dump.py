#!/usr/bin/env python3
"""Independent re-implementation check of an `airs-mec-step/1` step dump.

Every quantity that DESIGN.md §1 makes derivable from the dump's own inputs
(positions, configuration, channel draws, phases, workloads, ratios) is
recomputed here with numpy, straight from the DESIGN equations and without
reference to the C++ sources, and compared with what the dump states.

Usage:
  check_dump.py [DUMP.json | -]                 check a dump file (or stdin)
  check_dump.py --run BINARY ARG...             run BINARY ARG... and check its stdout
  check_dump.py --selftest-corrupt --run ...    prove that corrupted copies are rejected

When the dump came from `--run` and the arguments contain no `--ratio`, the
ratios are the simulator's per-UE optimum and the grid optimality check runs
(force it with --check-optimum, suppress it with --no-check-optimum).  With
`--run`, the command-line options are also checked against the dump (seed,
AIRS position, --ratio, --theta zero, --step).

Also checked, loosely and statistically (one draw cannot prove a
distribution, but thousands of entries concentrate sharply): that each channel
is sqrt(g)(sqrt(k/(k+1)) Hlos + sqrt(1/(k+1)) Hnlos) with the dumped path loss
and LoS, bounds at 7 standard deviations.

Needs numpy (run it with an interpreter that has it; ctest picks one).

Exit status: 0 if everything agrees, 1 on any mismatch (each printed with the
quantity, the index, the dump's value and the recomputed value), 2 on usage
or input errors.
"""

import argparse
import json
import math
import subprocess
import sys
import time

import numpy as np

SCHEMA = "airs-mec-step/1"

# ---------------------------------------------------------------------------
# Tolerances.  Pure arithmetic on O(1)-conditioned data agrees to a few ulps;
# 1e-9 relative leaves six orders of magnitude of headroom while still
# catching any modelling difference (a 1e-6 change in any input moves the
# outputs far more than that).
RTOL = 1e-9
# LoS entries are unit-modulus complex numbers whose phase is 2*pi/lambda
# times a distance (up to a few hundred radians for a 128-element ULA); a
# phase computed in double carries an absolute error ~1e-13, so an absolute
# tolerance of 1e-9 on each complex entry is still very tight.
LOS_ATOL = 1e-9
# The zero-forcing inverse amplifies rounding by cond(G^H G); the tolerance
# on W and everything downstream of it is RTOL * max(1, cond / 1e3), i.e. it
# only loosens for ill-conditioned draws (cond > 1e3), and then in proportion.

# ϱ steps at T = T_max, and the optimiser parks T about 1e-9 relative below
# T_max; ϱ is taken from the dump only if the recomputed T is within this
# relative window of T_max (the recomputation itself is good to ~1e-15).
PENALTY_WINDOW = 1e-12
# Optimality of the ratio on a 1e-4 grid (relative to the dump's utility).
OPT_RTOL = 1e-6
OPT_GRID_STEP = 1e-4
# Loose statistical Rician sanity check (see check_rician_structure): bounds
# at >= 7 standard deviations of the sampling distribution, so a correct
# simulator fails with negligible probability, yet wrong path-loss scaling
# (e.g. 10^(-PL/20) in power), a LoS part that is not the dumped `los` matrix,
# or a missing LoS/NLoS weight is caught.
STAT_SIGMAS = 7.0


class Report:
    """Collects mismatches; prints the first few of each quantity."""

    MAX_PER_QUANTITY = 5

    def __init__(self, quiet=False):
        self.failures = []   # (quantity, index, dump value, recomputed value, note)
        self.checked = 0     # number of scalar comparisons made
        self.quiet = quiet
        self._per_q = {}
        self.worst = {}      # quantity -> largest |diff| / tolerance seen (passing or not)

    def fail(self, quantity, index, got, want, note=""):
        self.failures.append((quantity, index, got, want, note))
        n = self._per_q.get(quantity, 0) + 1
        self._per_q[quantity] = n
        if self.quiet:
            return
        if n <= self.MAX_PER_QUANTITY:
            msg = f"MISMATCH {quantity}[{index}]: dump={got!r} recomputed={want!r}"
            if note:
                msg += f" ({note})"
            print(msg, file=sys.stderr)
        elif n == self.MAX_PER_QUANTITY + 1:
            print(f"MISMATCH {quantity}: further mismatches not shown", file=sys.stderr)

    def ok(self):
        return not self.failures

    # -- comparison helpers -------------------------------------------------
    def close(self, quantity, got, want, rtol=RTOL, atol=0.0, note=""):
        """Element-wise |got - want| <= atol + rtol * max(|got|, |want|)."""
        g = np.asarray(got)
        w = np.asarray(want)
        if g.shape != w.shape:
            self.fail(quantity, "shape", g.shape, w.shape, note)
            return False
        gf = g.reshape(-1)
        wf = w.reshape(-1)
        self.checked += gf.size
        if gf.size == 0:
            return True
        with np.errstate(invalid="ignore", over="ignore"):
            diff = np.abs(gf - wf)
            tol = atol + rtol * np.maximum(np.abs(gf), np.abs(wf))
            inf = np.isinf(gf) | np.isinf(wf)
            nan = np.isnan(gf) | np.isnan(wf)
            # infinities (JSON null) must match exactly; NaN never matches
            bad = np.where(inf, gf != wf, diff > tol) | nan
            fin = ~(inf | nan)
            used = np.where(tol > 0, diff / np.where(tol > 0, tol, 1.0),
                            np.where(diff == 0, 0.0, np.inf))
        if np.any(fin):
            self.worst[quantity] = max(self.worst.get(quantity, 0.0), float(np.max(used[fin])))
        for i in np.flatnonzero(bad):
            extra = "NaN" if nan[i] else ("" if inf[i] else
                                          f"|diff|={diff[i]:.3e} tol={tol[i]:.3e}")
            self.fail(quantity, _idx(g.shape, int(i)), _py(gf[i]), _py(wf[i]),
                      " ".join(x for x in (note, extra) if x))
        return not np.any(bad)

    def true(self, quantity, index, cond, got, want, note=""):
        self.checked += 1
        if not cond:
            self.fail(quantity, index, got, want, note)
        return cond


def _idx(shape, flat):
    if len(shape) <= 1:
        return flat
    return ",".join(str(x) for x in np.unravel_index(flat, shape))


def _py(x):
    if isinstance(x, (complex, np.complexfloating)):
        return complex(x)
    if isinstance(x, (np.floating, float)):
        return float(x)
    if isinstance(x, np.integer):
        return int(x)
    return x


# ---------------------------------------------------------------------------
# Reading the dump

def real_vec(x):
    """A JSON list of numbers (null = +inf) as a float array."""
    return np.array([math.inf if v is None else float(v) for v in x], dtype=float)


def cmat(obj, shape=None):
    re = np.array(obj["re"], dtype=float)
    im = np.array(obj["im"], dtype=float)
    if re.ndim == 1:
        re = re[:, None]
        im = im[:, None]
    m = re + 1j * im
    if shape is not None and m.shape != tuple(shape):
        raise InputError(f"complex matrix has shape {m.shape}, expected {tuple(shape)}")
    return m


class InputError(Exception):
    pass


def need(d, *keys):
    cur = d
    path = []
    for k in keys:
        path.append(str(k))
        if not isinstance(cur, dict) or k not in cur:
            raise InputError("dump lacks key " + ".".join(path))
        cur = cur[k]
    return cur


# ---------------------------------------------------------------------------
# Model pieces, straight from DESIGN §1

def path_loss_db(d, intercept, slope):
    return intercept + slope * np.log10(d)


def steering(n_elems, u, lam, sp):
    """α_N(u)[n] = exp(-j 2π/λ · n · d · u), n = 0..N-1 (DESIGN §1.2, paper eq. 12)."""
    n = np.arange(n_elems, dtype=float)
    return np.exp(-1j * 2.0 * np.pi / lam * n * sp * u)


def dir_cos_x(frm, to):
    v = np.asarray(to, float) - np.asarray(frm, float)
    return v[0] / np.linalg.norm(v)


def upa_shape(n_d):
    """N_D = nx * nz, nz the largest divisor of N_D not above sqrt(N_D)."""
    nz = 1
    for c in range(1, int(math.isqrt(n_d)) + 1):
        if n_d % c == 0:
            nz = c
    return n_d // nz, nz


def dirs_los(dirs, ap, n_d, m, lam, sp):
    """Near-field DIRS→AP LoS, Hlos_DS[i,j] = exp(-j2π/λ (D_j^i - D_j))."""
    nx, nz = upa_shape(n_d)
    i = np.arange(n_d)
    r, c = i // nx, i % nx
    elem = np.zeros((n_d, 3))
    elem[:, 0] = dirs[0] + (c - (nx - 1) / 2.0) * sp
    elem[:, 1] = dirs[1]
    elem[:, 2] = dirs[2] + (r - (nz - 1) / 2.0) * sp
    ant = np.zeros((m, 3))
    ant[:, 0] = ap[0] + (np.arange(m) - (m - 1) / 2.0) * sp
    ant[:, 1] = ap[1]
    ant[:, 2] = ap[2]
    d_ij = np.linalg.norm(elem[:, None, :] - ant[None, :, :], axis=2)      # N_D x M
    d_j = np.linalg.norm(np.asarray(dirs, float)[None, :] - ant, axis=1)    # M
    return np.exp(-1j * 2.0 * np.pi / lam * (d_ij - d_j[None, :]))


def offload_costs(chi, L, eps, f_l, f_o, kappa, p, R, t_max):
    """DESIGN §1.3 for scalar or array chi; returns dict of arrays."""
    chi = np.asarray(chi, float)
    t_l = (1.0 - chi) * L * eps / f_l
    e_l = kappa * (1.0 - chi) * L * eps * f_l ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        tx_t = np.where(chi == 0.0, 0.0, chi * L / R) if R > 0 else np.where(chi == 0.0, 0.0, math.inf)
    t_o = chi * L * eps / f_o + tx_t
    e_o = p * tx_t
    t = np.maximum(t_l, t_o)
    e = e_l + e_o
    rho = np.where(t >= t_max, 0.0, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(rho > 0, rho * L / e, 0.0)
    return dict(t_l=t_l, e_l=e_l, t_o=t_o, e_o=e_o, t=t, e=e, rho=rho, u=u)


# ---------------------------------------------------------------------------
# The check

def check_dump(d, rep, check_optimum=False, run_args=None):
    if d.get("schema") != SCHEMA:
        rep.fail("schema", "-", d.get("schema"), SCHEMA)
        return {}
    cfg = need(d, "config")
    K, M, NA, ND = (int(need(cfg, k)) for k in ("K", "M", "N_A", "N_D"))
    lam = float(need(cfg, "wavelength_m"))
    sp = float(need(cfg, "spacing_m"))
    B = float(need(cfg, "bandwidth_hz"))
    sigma2 = float(need(cfg, "noise_w"))
    p = real_vec(need(cfg, "tx_power_w"))
    f_l = real_vec(need(cfg, "f_local_hz"))
    f_o = float(need(cfg, "f_server_hz"))
    eps = float(need(cfg, "cycles_per_bit"))
    kappa = float(need(cfg, "kappa"))
    t_max = float(need(cfg, "t_max_s"))
    r_min = float(need(cfg, "r_min_bps"))
    lam1 = float(need(cfg, "lambda1"))
    lam2 = float(need(cfg, "lambda2"))
    rk = need(cfg, "rician_k")
    states = [tuple(float(v) for v in s) for s in need(cfg, "dirs_states")]
    jammer = cfg.get("jammer", "dirs")
    for name, v in (("tx_power_w", p), ("f_local_hz", f_l)):
        rep.true("config." + name, "len", v.size == K, v.size, K)

    pos = need(d, "positions")
    ap = np.array(need(pos, "ap"), float)
    dirs = np.array(need(pos, "dirs"), float)
    airs = np.array(need(pos, "airs"), float)
    ues = np.array(need(pos, "ues"), float)
    rep.true("positions.ues", "shape", ues.shape == (K, 3), ues.shape, (K, 3))

    # --- path losses -------------------------------------------------------
    pl = need(d, "path_loss_db")
    d_us = np.linalg.norm(ues - ap, axis=1)
    d_ud = np.linalg.norm(ues - dirs, axis=1)
    d_ua = np.linalg.norm(ues - airs, axis=1)
    d_ds = np.linalg.norm(dirs - ap)
    d_as = np.linalg.norm(airs - ap)
    # Optional extra loss per link (blockage beyond the paper's model; 0 dB
    # reproduces DESIGN §1.1 exactly).
    extra = {k: float(cfg.get("extra_loss_db", {}).get(k, 0.0)) for k in ("US", "UD", "UA", "DS", "AS")}
    pl_ref = {
        "US": path_loss_db(d_us, 32.6, 30.0) + extra["US"],
        "UD": path_loss_db(d_ud, 32.6, 30.0) + extra["UD"],
        "UA": path_loss_db(d_ua, 32.6, 30.0) + extra["UA"],
        "DS": np.array([path_loss_db(d_ds, 35.6, 20.0) + extra["DS"]]),
        "AS": np.array([path_loss_db(d_as, 35.6, 20.0) + extra["AS"]]),
    }
    pl_got = {}
    for k, ref in pl_ref.items():
        v = need(pl, k)
        pl_got[k] = real_vec(v if isinstance(v, list) else [v])
        rep.close("path_loss_db." + k, pl_got[k], ref)

    # --- LoS matrices ------------------------------------------------------
    los = need(d, "los")
    los_ua = cmat(need(los, "H_UA"), (NA, K))
    los_as = cmat(need(los, "H_AS"), (NA, M))
    # With no DIRS in the scenario (jammer "active" or "none") the simulator
    # may leave the DIRS-sized arrays empty; they are checked whenever present.
    has_los_ds = jammer == "dirs" or len(need(los, "H_DS")["re"]) > 0
    los_ds = cmat(need(los, "H_DS"), (ND, M)) if has_los_ds else None
    ref_ua = np.stack([steering(NA, dir_cos_x(airs, ues[k]), lam, sp) for k in range(K)], axis=1)
    ref_as = np.outer(steering(NA, dir_cos_x(airs, ap), lam, sp),
                      steering(M, dir_cos_x(ap, airs), lam, sp))
    los_cases = [("los.H_UA", los_ua, ref_ua), ("los.H_AS", los_as, ref_as)]
    if has_los_ds:
        los_cases.append(("los.H_DS", los_ds, dirs_los(dirs, ap, ND, M, lam, sp)))
    for name, got, ref in los_cases:
        rep.close(name + " |.|", np.abs(got), np.ones(got.shape), rtol=0.0, atol=1e-12,
                  note="unit modulus")
        rep.close(name, got, ref, rtol=0.0, atol=LOS_ATOL)

    # --- channels ------------------------------------------------------------
    ch = need(d, "channels")
    H_US = cmat(need(ch, "H_US"), (M, K))
    H_UA = cmat(need(ch, "H_UA"), (NA, K))
    H_AS = cmat(need(ch, "H_AS"), (NA, M))
    mats = [("H_US", H_US), ("H_UA", H_UA), ("H_AS", H_AS)]
    has_dirs = jammer == "dirs" or len(need(ch, "H_UD")["re"]) > 0
    if has_dirs:
        H_UD = cmat(need(ch, "H_UD"), (ND, K))
        H_DS = cmat(need(ch, "H_DS"), (ND, M))
        mats += [("H_UD", H_UD), ("H_DS", H_DS)]
    else:
        H_UD = H_DS = None
    for name, h in mats:
        rep.true("channels." + name, "finite", bool(np.all(np.isfinite(h))), "non-finite", "finite")
    check_rician_structure(rep, pl_got, rk, los_ds, los_ua, los_as, H_US, H_UD, H_DS, H_UA, H_AS)

    # --- phases --------------------------------------------------------------
    theta = real_vec(need(d, "theta_A"))
    rep.true("theta_A", "len", theta.size == NA, theta.size, NA)
    for n in np.flatnonzero(~np.isfinite(theta)):
        rep.fail("theta_A", int(n), float(theta[n]), "finite")
    if jammer == "dirs":
        ph = real_vec(need(d, "dirs_phase"))
        am = real_vec(need(d, "dirs_amplitude"))
        rep.true("dirs_phase", "len", ph.size == ND, ph.size, ND)
        rep.true("dirs_amplitude", "len", am.size == ND, am.size, ND)
        st = np.array(states, float)
        for i in range(min(ph.size, am.size)):
            rep.checked += 1
            hit = np.any((np.abs(st[:, 0] - ph[i]) <= 1e-12) & (np.abs(st[:, 1] - am[i]) <= 1e-12))
            if not hit:
                rep.fail("dirs_state", i, [float(ph[i]), float(am[i])], states,
                         "(phase, amplitude) not in config.dirs_states")

    # --- effective channel, ZF combiner ---------------------------------------
    G = H_US + H_AS.conj().T @ (np.exp(1j * theta)[:, None] * H_UA)     # M x K
    GhG = G.conj().T @ G
    cond = float(np.linalg.cond(GhG))
    W_ref = G @ np.linalg.inv(GhG)
    ztol = RTOL * max(1.0, cond / 1e3)
    W = cmat(need(d, "W"), (M, K))
    # Compare W column by column relative to the column norm (entries of one
    # column share a scale; a tiny entry cannot be held to its own relative).
    for k in range(K):
        scale = np.linalg.norm(W_ref[:, k])
        rep.close(f"W[:,{k}]", W[:, k] / scale, W_ref[:, k] / scale, rtol=0.0, atol=ztol,
                  note=f"relative to ||w_k||, cond(G^H G)={cond:.3g}")
    WhG = W.conj().T @ G
    rep.close("W^H G", WhG, np.eye(K), rtol=0.0, atol=ztol, note="identity (dump W, recomputed G)")

    # --- interference --------------------------------------------------------
    if jammer == "dirs":
        theta_d = am * np.exp(1j * ph)
        h_D = H_DS.conj().T @ (theta_d[:, None] * H_UD)                     # M x K
        interf = np.array([np.sum(p * np.abs(W_ref[:, k].conj() @ h_D) ** 2) for k in range(K)])
    elif jammer == "active":
        h_J = cmat(need(ch, "h_J"))
        rep.true("channels.h_J", "shape", h_J.shape == (M, 1), h_J.shape, (M, 1))
        p_j = float(need(cfg, "aj_power_w"))
        interf = np.array([p_j * np.abs(W_ref[:, k].conj() @ h_J[:, 0]) ** 2 for k in range(K)])
        if "aj" in pos:
            # h_J is Rayleigh with the UE path-loss law (DESIGN §1.1); only the
            # positions are checkable, through a loose power bound over M entries.
            d_aj = np.linalg.norm(np.array(pos["aj"], float) - ap)
            g_aj = 10 ** (-path_loss_db(d_aj, 32.6, 30.0) / 10)
            pw = float(np.mean(np.abs(h_J[:, 0]) ** 2) / g_aj)
            lo, hi = _chi2_mean_bounds(M)
            rep.true("channels.h_J power/g", "mean", lo <= pw <= hi, pw, f"[{lo:.3g}, {hi:.3g}]",
                     "Rayleigh with UE law at positions.aj (loose statistical bound)")
    elif jammer == "none":
        interf = np.zeros(K)
    else:
        rep.fail("config.jammer", "-", jammer, "dirs|active|none")
        return {}

    res = need(d, "results")
    sig = np.array([p[k] * np.abs(W_ref[:, k].conj() @ G[:, k]) ** 2 for k in range(K)])
    noise = sigma2 * np.sum(np.abs(W_ref) ** 2, axis=0)
    sinr = sig / (interf + noise)
    rep.close("results.sinr", real_vec(need(res, "sinr")), sinr, rtol=ztol)
    rate = B * np.log2(1.0 + sinr)
    rep.close("results.rate_bps", real_vec(need(res, "rate_bps")), rate, rtol=ztol)

    # --- offloading ------------------------------------------------------------
    L = real_vec(need(d, "workload_bits"))
    chi = real_vec(need(d, "offload_ratio"))
    for k in range(K):
        rep.true("offload_ratio", k, 0.0 <= chi[k] <= 1.0, float(chi[k]), "[0,1]")
        rep.true("workload_bits", k, L[k] > 0 and np.isfinite(L[k]), float(L[k]), "> 0")
    got = {n: real_vec(need(res, n)) for n in
           ("t_local_s", "t_offload_s", "latency_s", "energy_local_j", "energy_offload_j",
            "energy_j", "penalty", "utility", "r_out")}
    ref = {n: np.zeros(K) for n in got}
    for k in range(K):
        c = offload_costs(chi[k], L[k], eps, f_l[k], f_o, kappa, p[k], rate[k], t_max)
        ref["t_local_s"][k] = c["t_l"]
        ref["t_offload_s"][k] = c["t_o"]
        ref["latency_s"][k] = c["t"]
        ref["energy_local_j"][k] = c["e_l"]
        ref["energy_offload_j"][k] = c["e_o"]
        ref["energy_j"][k] = c["e"]
        rho = float(c["rho"])
        # ϱ is a step at T = T_max: if the recomputed latency is within the
        # comparison tolerance of T_max, either side is acceptable, but U must
        # then be consistent with the dump's own ϱ.
        if abs(float(c["t"]) - t_max) <= PENALTY_WINDOW * t_max and got["penalty"][k] in (0.0, 1.0):
            rho = got["penalty"][k]
        ref["penalty"][k] = rho
        ref["utility"][k] = rho * L[k] / float(c["e"]) if rho > 0 else 0.0
        ref["r_out"][k] = 0.0 if rate[k] >= r_min else -(r_min - rate[k]) / r_min
    for n in ("t_local_s", "t_offload_s", "latency_s", "energy_local_j", "energy_offload_j",
              "energy_j", "utility"):
        rep.close("results." + n, got[n], ref[n], rtol=ztol)
    rep.close("results.penalty", got["penalty"], ref["penalty"], rtol=0.0, atol=0.0)
    # r_out is O(1) and dimensionless; near R = R_min it is a difference of two
    # nearly equal rates, so its error is absolute (≈ rate relative error).
    rep.close("results.r_out", got["r_out"], ref["r_out"], rtol=ztol, atol=ztol)
    reward = float(np.sum(lam1 * ref["utility"] + lam2 * ref["r_out"]))
    # The reward mixes O(1) terms of opposite sign: absolute tolerance ztol per term.
    rep.close("results.reward", np.array([float(need(res, "reward"))]), np.array([reward]),
              rtol=ztol, atol=ztol * K)

    # --- optimality of the default ratios ------------------------------------
    if check_optimum:
        grid = np.linspace(0.0, 1.0, int(round(1.0 / OPT_GRID_STEP)) + 1)
        rate_dump = real_vec(need(res, "rate_bps"))
        u_dump = got["utility"]
        for k in range(K):
            c = offload_costs(grid, L[k], eps, f_l[k], f_o, kappa, p[k], rate_dump[k], t_max)
            j = int(np.argmax(c["u"]))
            best = float(c["u"][j])
            rep.checked += 1
            if best > u_dump[k] * (1.0 + OPT_RTOL) + 1e-300:
                rep.fail("optimal ratio utility", k, float(u_dump[k]), best,
                         f"grid ratio {grid[j]:.4f} beats dump ratio {chi[k]!r} by "
                         f"{best / max(u_dump[k], 1e-300) - 1:.3e} relative")

    # --- command line vs. dump -------------------------------------------------
    if run_args is not None:
        check_cli(rep, d, run_args, theta, chi, airs)

    return dict(K=K, cond=cond, jammer=jammer)


def _chi2_mean_bounds(n_complex):
    """Bounds on the mean of n i.i.d. |CN(0,1)|^2 (Gamma(n, 1/n)) at ~STAT_SIGMAS.

    Uses the Wilson–Hilferty cube-root normal approximation of the chi-square
    with 2n degrees of freedom, which is accurate in the tails for n >= 10.
    """
    dof = 2.0 * n_complex
    a = 2.0 / (9.0 * dof)
    lo = dof * max(1e-6, 1.0 - a - STAT_SIGMAS * math.sqrt(a)) ** 3 / dof
    hi = dof * (1.0 - a + STAT_SIGMAS * math.sqrt(a)) ** 3 / dof
    return lo, hi


def check_rician_structure(rep, pl, rk, los_ds, los_ua, los_as, H_US, H_UD, H_DS, H_UA, H_AS):
    """Loose statistical check that each channel is sqrt(g)(a·Hlos + b·Hnlos).

    One draw cannot prove the distribution, but with hundreds to thousands of
    entries per matrix two statistics are sharply concentrated:
      c = <Hlos, H/sqrt(g)> / n  ->  sqrt(k/(k+1))  (std sqrt(1/(k+1)/n)),
      mean |H/sqrt(g) - c0·Hlos|^2  ->  1/(k+1)     (a scaled Gamma(n, 1/n)),
    and for Rayleigh links mean |H/sqrt(g)|^2 -> 1.  Bounds are ~7 sigma.
    """
    def g_of(db):
        return 10.0 ** (-np.asarray(db, float) / 10.0)

    def rician(name, H, Hlos, gcol, kf):
        n = H.size
        Hn = H / np.sqrt(gcol)
        c = np.vdot(Hlos, Hn) / n
        c0 = math.sqrt(kf / (kf + 1.0))
        sd = math.sqrt(1.0 / (kf + 1.0) / n)
        rep.true(f"channels.{name} LoS weight", "-", abs(c - c0) <= STAT_SIGMAS * sd,
                 complex(c), f"{c0:.4f} ± {STAT_SIGMAS * sd:.3g}",
                 "projection of H/sqrt(g) on dumped LoS (loose statistical bound)")
        resid = float(np.mean(np.abs(Hn - c0 * Hlos) ** 2)) * (kf + 1.0)
        lo, hi = _chi2_mean_bounds(n)
        rep.true(f"channels.{name} NLoS power", "-", lo <= resid <= hi, resid,
                 f"[{lo:.3g}, {hi:.3g}]", "(k+1)·mean|H/sqrt(g) - sqrt(k/(k+1))Hlos|^2")

    def rayleigh(name, H, gcol):
        pw = float(np.mean(np.abs(H / np.sqrt(gcol)) ** 2))
        lo, hi = _chi2_mean_bounds(H.size)
        rep.true(f"channels.{name} power/g", "-", lo <= pw <= hi, pw, f"[{lo:.3g}, {hi:.3g}]",
                 "Rayleigh, mean |H|^2/g (loose statistical bound)")

    rayleigh("H_US", H_US, g_of(pl["US"])[None, :])
    if H_UD is not None:
        rayleigh("H_UD", H_UD, g_of(pl["UD"])[None, :])
        rician("H_DS", H_DS, los_ds, g_of(pl["DS"][0]), float(rk["DS"]))
    rician("H_UA", H_UA, los_ua, g_of(pl["UA"])[None, :], float(rk["UA"]))
    rician("H_AS", H_AS, los_as, g_of(pl["AS"][0]), float(rk["AS"]))


def check_cli(rep, d, args, theta, chi, airs):
    def opt(name):
        for i, a in enumerate(args):
            if a == name and i + 1 < len(args):
                return args[i + 1]
            if a.startswith(name + "="):
                return a.split("=", 1)[1]
        return None

    s = opt("--seed")
    if s is not None:
        rep.true("seed", "-", int(d.get("seed", -1)) == int(s), d.get("seed"), int(s))
    a = opt("--airs")
    if a is not None:
        want = np.array([float(x) for x in a.split(",")])
        rep.close("positions.airs", airs, want, rtol=0.0, atol=1e-12, note="--airs")
    r = opt("--ratio")
    if r is not None:
        rep.close("offload_ratio", chi, np.full(chi.size, float(r)), rtol=0.0, atol=0.0,
                  note="--ratio")
    t = opt("--theta")
    if t == "zero":
        rep.close("theta_A", theta, np.zeros(theta.size), rtol=0.0, atol=0.0, note="--theta zero")
    st = opt("--step")
    if st is not None and "clock" in d and "step_index" in d["clock"]:
        rep.true("clock.step_index", "-", int(d["clock"]["step_index"]) == int(st),
                 d["clock"]["step_index"], int(st))


# ---------------------------------------------------------------------------
# Self-test: corrupted copies must be rejected

def corruptions(d, check_optimum=False):
    """(label, mutate, must) triples; mutate edits a deep copy in place; each copy
    must fail, and if `must` is set, that quantity must be among the failures."""
    K = int(d["config"]["K"])
    k = K - 1
    dirs = d["config"].get("jammer", "dirs") == "dirs"

    def rotate(mat, i, j, dphi):
        z = complex(mat["re"][i][j], mat["im"][i][j]) * complex(math.cos(dphi), math.sin(dphi))
        mat["re"][i][j], mat["im"][i][j] = z.real, z.imag

    def m_sinr(x): x["results"]["sinr"][0] *= 1.01
    def m_rate(x): x["results"]["rate_bps"][k] *= 1 + 1e-6
    def m_pl_ua(x): x["path_loss_db"]["UA"][1] += 0.01
    def m_pl_ds(x): x["path_loss_db"]["DS"] += 1e-6
    def m_los_ds(x): rotate(x["los"]["H_DS"], 700, 5, 1e-6)
    def m_los_as(x): rotate(x["los"]["H_AS"], 100, 11, 1e-6)
    def m_los_ua(x): rotate(x["los"]["H_UA"], 127, 2, 1e-6)
    def m_w(x): x["W"]["re"][3][0] *= 1 + 1e-6
    def m_theta(x): x["theta_A"][17] += 1e-3
    def m_hud(x):
        h = x["channels"]["H_UD"]
        h["re"][10][0] += 0.01 * math.hypot(h["re"][10][0], h["im"][10][0])
    def m_hds(x): rotate(x["channels"]["H_DS"], 3, 3, 0.05)
    def m_dirs_state(x):
        st = x["config"]["dirs_states"]
        i = 5
        same0 = abs(x["dirs_phase"][i] - st[0][0]) < 1e-12
        x["dirs_phase"][i] = st[1][0] if same0 else st[0][0]   # amplitude left as it was
    def m_energy(x): x["results"]["energy_j"][k] *= 1 + 1e-7
    def m_util(x): x["results"]["utility"][k] *= 1 + 1e-7
    def m_rout(x): x["results"]["r_out"][1] -= 1e-6
    def m_reward(x): x["results"]["reward"] += 1e-6
    def m_chi(x): x["offload_ratio"][0] = 1.2
    def m_L(x): x["workload_bits"][1] *= 1 + 1e-6
    def m_ue(x): x["positions"]["ues"][0][0] += 1e-3
    def m_penalty(x): x["results"]["penalty"][0] = 1.0 - x["results"]["penalty"][0]

    out = [
        ("results.sinr[0] * 1.01", m_sinr),
        (f"results.rate_bps[{k}] * (1 + 1e-6)", m_rate),
        ("path_loss_db.UA[1] + 0.01 dB", m_pl_ua),
        ("path_loss_db.DS + 1e-6 dB", m_pl_ds),
        ("los.H_AS[100,11] phase + 1e-6 rad", m_los_as),
        ("los.H_UA[127,2] phase + 1e-6 rad", m_los_ua),
        ("W[3,0].re * (1 + 1e-6)", m_w),
        ("theta_A[17] + 1e-3 rad", m_theta),
        (f"results.energy_j[{k}] * (1 + 1e-7)", m_energy),
        (f"results.utility[{k}] * (1 + 1e-7)", m_util),
        ("results.r_out[1] - 1e-6", m_rout),
        ("results.reward + 1e-6", m_reward),
        ("results.penalty[0] flipped", m_penalty),
        ("offload_ratio[0] = 1.2", m_chi),
        ("workload_bits[1] * (1 + 1e-6)", m_L),
        ("positions.ues[0].x + 1 mm", m_ue),
    ]
    if dirs:
        out += [
            ("los.H_DS[700,5] phase + 1e-6 rad", m_los_ds),
            ("channels.H_UD[10,0].re + 1% of |H|", m_hud),
            ("channels.H_DS[3,3] phase + 0.05 rad", m_hds),
            ("dirs state: phase of one, amplitude of the other", m_dirs_state),
        ]
    out = [(lab, f, None) for lab, f in out]

    # A sub-optimal ratio with every downstream result rewritten consistently:
    # only the optimality check can see it.
    res = d["results"]
    cand = [i for i in range(K) if res["utility"][i] > 0]
    if check_optimum and cand:
        i = cand[0]

        def m_subopt(x):
            c = x["config"]
            r = x["results"]
            chi = x["offload_ratio"][i]
            new = 0.5 * chi if chi > 0.02 else 0.5 * (1.0 + chi)
            L = x["workload_bits"][i]
            o = offload_costs(new, L, c["cycles_per_bit"], c["f_local_hz"][i], c["f_server_hz"],
                              c["kappa"], c["tx_power_w"][i], r["rate_bps"][i], c["t_max_s"])
            x["offload_ratio"][i] = new
            for key, ok in (("t_local_s", "t_l"), ("t_offload_s", "t_o"), ("latency_s", "t"),
                            ("energy_local_j", "e_l"), ("energy_offload_j", "e_o"),
                            ("energy_j", "e"), ("penalty", "rho")):
                r[key][i] = float(o[ok])
            r["reward"] += c["lambda1"] * (float(o["u"]) - r["utility"][i])
            r["utility"][i] = float(o["u"])

        out.append((f"offload_ratio[{i}] halved, results rewritten consistently", m_subopt,
                    "optimal ratio utility"))
    return out


def selftest_corrupt(d, check_optimum, run_args):
    blob = json.dumps(d)    # reparsing is much faster than deepcopy; floats round-trip exactly
    base = Report(quiet=False)
    check_dump(d, base, check_optimum, run_args)
    if not base.ok():
        print("selftest: the uncorrupted dump already fails; cannot test corruption", file=sys.stderr)
        return 1
    bad = 0
    cases = corruptions(d, check_optimum)
    for label, mutate, must in cases:
        x = json.loads(blob)
        mutate(x)
        r = Report(quiet=True)
        try:
            check_dump(x, r, check_optimum, None)
        except InputError as e:
            print(f"selftest: corruption '{label}' raised an input error instead of a mismatch: {e}",
                  file=sys.stderr)
            bad += 1
            continue
        qs = sorted({f[0] for f in r.failures})
        if r.ok():
            print(f"selftest: corruption '{label}' was NOT detected", file=sys.stderr)
            bad += 1
        elif must is not None and must not in qs:
            print(f"selftest: corruption '{label}' was rejected by {qs}, not by '{must}'",
                  file=sys.stderr)
            bad += 1
        else:
            print(f"selftest: '{label}' rejected by {', '.join(qs[:4])}{' ...' if len(qs) > 4 else ''}")
    n = len(cases)
    if bad:
        print(f"check_dump selftest FAILED: {bad} of {n} corruptions not detected", file=sys.stderr)
        return 1
    print(f"check_dump selftest OK: the clean dump passes, all {n} corrupted copies are rejected")
    return 0


# ---------------------------------------------------------------------------

def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dump", nargs="?", default="-", help="dump JSON file, or - for stdin")
    ap.add_argument("--run", nargs=argparse.REMAINDER, metavar="BINARY ARG",
                    help="run BINARY ARG... and check its standard output (must be last)")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--check-optimum", dest="opt", action="store_true", default=None,
                   help="check that the ratios are the per-UE optimum on a 1e-4 grid")
    g.add_argument("--no-check-optimum", dest="opt", action="store_false")
    ap.add_argument("-v", "--verbose", action="store_true",
                    help="print, per quantity, the largest |diff| / tolerance seen")
    ap.add_argument("--selftest-corrupt", action="store_true",
                    help="check the dump, then require that each of a set of corrupted copies fails")
    a = ap.parse_args(argv)

    t0 = time.monotonic()
    run_args = None
    try:
        if a.run:
            proc = subprocess.run(a.run, stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=60)
            if proc.returncode != 0:
                sys.stderr.write(proc.stderr.decode(errors="replace"))
                print(f"check_dump: {' '.join(a.run)} exited with {proc.returncode}", file=sys.stderr)
                return 2
            d = json.loads(proc.stdout)
            run_args = a.run[1:]
            src = " ".join(a.run[1:])
        elif a.dump == "-":
            d = json.load(sys.stdin)
            src = "stdin"
        else:
            with open(a.dump) as f:
                d = json.load(f)
            src = a.dump
    except (OSError, ValueError, subprocess.TimeoutExpired) as e:
        print(f"check_dump: cannot read the dump: {e}", file=sys.stderr)
        return 2

    check_opt = a.opt
    if check_opt is None:
        check_opt = run_args is not None and not any(x == "--ratio" or x.startswith("--ratio=")
                                                     for x in run_args)
    try:
        if a.selftest_corrupt:
            return selftest_corrupt(d, check_opt, run_args)
        rep = Report()
        info = check_dump(d, rep, check_opt, run_args)
    except InputError as e:
        print(f"check_dump: malformed dump: {e}", file=sys.stderr)
        return 2
    dt = time.monotonic() - t0
    if a.verbose:
        for q, w in sorted(rep.worst.items(), key=lambda kv: -kv[1]):
            print(f"  {q:40s} worst |diff|/tol = {w:.3g}")
    if not rep.ok():
        qs = sorted({f[0] for f in rep.failures})
        print(f"check_dump FAILED ({src}): {len(rep.failures)} mismatches in {len(qs)} quantities: "
              + ", ".join(qs), file=sys.stderr)
        return 1
    print(f"check_dump OK ({src}): {rep.checked} comparisons, jammer={info['jammer']}, "
          f"cond(G^H G)={info['cond']:.3g}, optimum check {'on' if check_opt else 'off'}, "
          f"{dt:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
