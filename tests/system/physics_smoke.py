#!/usr/bin/env python3
"""Runs airs_physics at a few realisations and checks its outputs.

usage: physics_smoke.py AIRS_PHYSICS CONFIG OUTDIR

Checks that every CSV has a header and numeric rows of one width, that the
confidence intervals are non-negative and finite, that the PNGs are PNGs, that
the markdown fragments exist, and two physical facts the figures rest on: the
active-jammer SINR grows by the power ratio, and the DIRS SINR stays below its
p -> infinity limit.
"""
import csv
import math
import re
import os
import shutil
import subprocess
import sys


def fail(msg):
    print("physics_smoke: FAIL: " + msg)
    sys.exit(1)


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        fail(f"{path}: no data rows")
    head, body = rows[0], rows[1:]
    for i, r in enumerate(body):
        if len(r) != len(head):
            fail(f"{path}:{i + 2}: {len(r)} fields, header has {len(head)}")
        for v in r:
            x = float(v)
            if not math.isfinite(x):
                fail(f"{path}:{i + 2}: non-finite value {v}")
    for j, h in enumerate(head):
        if h.endswith("_ci95"):
            if any(float(r[j]) < 0 for r in body):
                fail(f"{path}: negative CI in column {h}")
    return head, [[float(v) for v in r] for r in body]


def main():
    binary, config, out = sys.argv[1:4]
    calibrated = len(sys.argv) > 4 and sys.argv[4] == "calibrated"
    shutil.rmtree(out, ignore_errors=True)
    res = subprocess.run([binary, "all", "--config", config, "--out", out, "--realisations", "12"],
                         capture_output=True, text=True, timeout=280)
    if res.returncode != 0:
        fail(f"airs_physics exited {res.returncode}: {res.stderr[-2000:]}")
    for name in ["fig4_sinr_vs_power.csv", "fig5_sinr_vs_power.csv", "fig5_airs_gain.csv",
                 "fig6_xy_block0.csv", "fig6_yz_block0.csv", "fig6_xy_block20.csv", "fig6_yz_block20.csv"]:
        read_csv(os.path.join(out, name))
    for png in ["fig4.png", "fig5.png", "fig6.png"]:
        with open(os.path.join(out, png), "rb") as f:
            if f.read(8) != b"\x89PNG\r\n\x1a\n":
                fail(f"{png} is not a PNG")
    for md in ["fig4.md", "fig5.md", "fig6.md"]:
        text = open(os.path.join(out, md)).read()
        if "**Paper:**" not in text or "**Here:**" not in text:
            fail(f"{md} lacks the paper-versus-measured statement")

    head, rows = read_csv(os.path.join(out, "fig4_sinr_vs_power.csv"))
    col = {h: j for j, h in enumerate(head)}
    p_lo, p_hi = rows[0][0], rows[-1][0]
    aj = [h[:-5] for h in head if h.startswith("aj_") and h.endswith("_mean")]
    if not aj:
        fail("fig4 has no active-jammer curve")
    for a in aj:
        ratio = rows[-1][col[a + "_mean"]] / rows[0][col[a + "_mean"]]
        if abs(ratio - p_hi / p_lo) > 1e-9 * (p_hi / p_lo):
            fail(f"fig4 {a}: SINR ratio {ratio} != power ratio {p_hi / p_lo}")
    dirs = [h[:-5] for h in head if re.fullmatch(r"dirs_\d+_mean", h)]
    big = max(dirs, key=lambda h: int(h.split("_")[1]))
    for r in rows:
        if r[col[big + "_mean"]] >= r[col["dirs_limit_mean"]]:
            fail(f"fig4 {big}: SINR {r[col[big + '_mean']]} not below its saturation limit {r[col['dirs_limit_mean']]}")
    head, rows = read_csv(os.path.join(out, "fig5_sinr_vs_power.csv"))
    col = {h: j for j, h in enumerate(head)}
    at = min(range(len(rows)), key=lambda i: abs(rows[i][0] + 2.0))  # the paper's -2 dBW point
    small = [h for h in head if re.fullmatch(r"airs_\d+_zf_sum_rate_mean", h)]
    if not small:
        fail("fig5 has no ZF-rate AIRS curve")
    gain = rows[at][col[small[0]]] / rows[at][col["no_airs_mean"]]
    if calibrated and gain < 2.0:
        fail(f"fig5 calibrated: the AIRS lifts the SINR only {gain:.3f}x at {rows[at][0]} dBW (the fit: about 3.6x)")
    if not calibrated and gain > 1.05:
        fail(f"fig5 literal: the AIRS lifts the SINR {gain:.3f}x at {rows[at][0]} dBW, more than the link budget allows")
    print(f"physics_smoke: OK ({out}; AIRS gain at {rows[at][0]} dBW: {gain:.3f}x)")


if __name__ == "__main__":
    main()
