#!/usr/bin/env python3
"""System test of airs_sweep (ctest label `system`): a miniature plan end to end.

    sweep_test.py --sweep BIN --plan mini_plan.yaml --workdir DIR --domain N

1. `airs_sweep run` of mini_plan.yaml (2 schemes x 2 AIRS sizes x 2 seeds of a
   tiny scenario, real nodes through airs_launch, two at a time on domains N
   and N+1): every run finished, plan.yaml and sweep.yaml complete.
2. `airs_sweep aggregate`: the CSVs have the expected rows and columns and
   finite values, the final values equal an independent computation from the
   runs' episode CSVs (mean of the last episodes, then mean and Student-t 95%
   CI over seeds), and the PNGs are PNGs.
3. The same `run` again: every run skipped (run ids unchanged).
4. One run's run.yaml deleted: only that run runs again.
5. The `interrupt` profile (long runs on domains N+2, N+3): SIGINT while both
   run, exit 130, both runs' run.yaml say interrupted, no process left.
Exit 0 pass, 1 fail. Standard library only.
"""
import argparse
import csv
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from systest import Failure, check, flow_runs, processes_mentioning, run, top_scalar, wait_for  # noqa: E402

T975 = {1: 12.706204736174698, 2: 4.302652729749464, 3: 3.182446305284263}
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    check(len(rows) >= 2, f"{path}: no data rows")
    return rows[0], rows[1:]


def run_ids(sweep_dir, runs):
    return {r["dir"]: top_scalar(os.path.join(sweep_dir, r["dir"], "run.yaml"), "run_id") for r in runs}


def episode_rows(path):
    try:
        with open(path) as f:
            return max(sum(1 for line in f if line.strip()) - 1, 0)
    except OSError:
        return 0


def phase_run(args, sweep_dir):
    rc, out = run([args.sweep, "run", args.plan, "--out", sweep_dir, "--domain", str(args.domain), "--jobs", "2",
                   "--progress-s", "2"], 300)
    check(rc == 0, f"airs_sweep run: exit {rc}")
    plan_runs = flow_runs(os.path.join(sweep_dir, "plan.yaml"))
    check(len(plan_runs) == 8, f"plan.yaml lists {len(plan_runs)} runs, expected 2 schemes x 2 values x 2 seeds = 8")
    dirs = {r["dir"] for r in plan_runs}
    for scheme in ("random", "model_based"):
        for value in (4, 8):
            for seed in (1, 2):
                check(f"{scheme}/N_A={value}/seed{seed}" in dirs, f"no run {scheme}/N_A={value}/seed{seed} in plan.yaml")
    status = flow_runs(os.path.join(sweep_dir, "sweep.yaml"))
    check([s["dir"] for s in status] == [r["dir"] for r in plan_runs], "sweep.yaml lists other runs than plan.yaml")
    check(all(s["status"] == "done" for s in status), "not every run done: " + str([s["status"] for s in status]))
    check(all(float(s["wall_s"]) > 0 for s in status), "a run without a wall time")
    check(top_scalar(os.path.join(sweep_dir, "sweep.yaml"), "state") == "done", "sweep.yaml state is not done")
    for r in plan_runs:
        d = os.path.join(sweep_dir, r["dir"])
        check(top_scalar(os.path.join(d, "run.yaml"), "exit_code") == "0", f"{d}/run.yaml: exit code not 0")
        check(os.path.isfile(d + ".yaml"), f"no derived launch file {d}.yaml")
        check(episode_rows(os.path.join(d, "metrics", "episodes_actor0.csv")) == 3, f"{d}: not 3 episodes")
        with open(os.path.join(d, "config.yaml")) as f:
            cfg = f.read()
        seed = r["seed"]
        check(re.search(r"^\s+seed: %s$" % seed, cfg, re.M), f"{d}/config.yaml: scenario.seed is not {seed}")
        check(re.search(r"^\s+airs_elements: %s$" % r["value"], cfg, re.M), f"{d}/config.yaml: N_A is not {r['value']}")
        policy = "random" if r["scheme"] == "random" else "model_based"
        check(re.search(r"^short_agent_node:\n(\s+.*\n)*?\s+policy: %s$" % policy, cfg, re.M),
              f"{d}/config.yaml: short_agent_node.policy is not {policy}")
    # Progress is a line every few seconds, not one per episode or step.
    progress = [l for l in out.splitlines() if "runs " in l and " done" in l and "ETA" in l]
    check(len(progress) <= 60, f"{len(progress)} progress lines")
    return plan_runs


def finite(cell, where):
    try:
        v = float(cell)
    except ValueError:
        raise Failure(f"{where}: '{cell}' is not a number")
    check(math.isfinite(v), f"{where}: {cell} is not finite")
    return v


def phase_aggregate(args, sweep_dir, res_dir, plan_runs):
    rc, _ = run([args.sweep, "aggregate", sweep_dir, "--out", res_dir], 120)
    check(rc == 0, f"airs_sweep aggregate: exit {rc}")
    schemes = ["random", "model_based"]
    with open(os.path.join(res_dir, "schemes.txt")) as f:
        check(f.read().split() == schemes, "schemes.txt")
    want_header = []
    for s in schemes:
        want_header += [f"{s}_mean", f"{s}_ci95", f"{s}_n"]
    for metric in ("reward", "mean_sum_energy_j", "mean_sum_utility"):
        for value in (4, 8):
            path = os.path.join(res_dir, f"curves_{metric}_N_A={value}.csv")
            header, rows = read_csv(path)
            check(header == ["episode"] + want_header, f"{path}: header {header}")
            check(len(rows) == 3, f"{path}: {len(rows)} rows, expected 3 episodes")
            for i, row in enumerate(rows):
                check(len(row) == len(header), f"{path}: row {i} has {len(row)} fields")
                vals = [finite(c, f"{path} row {i}") for c in row]
                check(vals[0] == i, f"{path}: row {i} is episode {vals[0]}")
                check(vals[3] == 2 and vals[6] == 2, f"{path}: row {i}: n is not 2 seeds")
                check(vals[2] >= 0 and vals[5] >= 0, f"{path}: negative CI")
        path = os.path.join(res_dir, f"final_{metric}.csv")
        header, rows = read_csv(path)
        check(header == ["N_A"] + want_header, f"{path}: header {header}")
        check([r[0] for r in rows] == ["4", "8"], f"{path}: values {[r[0] for r in rows]}")
        for i, row in enumerate(rows):
            check(len(row) == len(header), f"{path}: row {i} has {len(row)} fields")
            [finite(c, f"{path} row {i}") for c in row]
        # Independent check: per run the mean of its (3 <= 10) episodes, then over the 2 seeds.
        col = None
        for value_i, value in enumerate((4, 8)):
            for s_i, scheme in enumerate(schemes):
                per_run = []
                for r in plan_runs:
                    if r["scheme"] != scheme or r["value"] != str(value):
                        continue
                    h, data = read_csv(os.path.join(sweep_dir, r["dir"], "metrics", "episodes_actor0.csv"))
                    col = h.index(metric)
                    per_run.append(sum(float(x[col]) for x in data) / len(data))
                check(len(per_run) == 2, f"{scheme} N_A={value}: {len(per_run)} runs")
                mean = sum(per_run) / 2
                sd = math.sqrt(sum((x - mean) ** 2 for x in per_run) / 1)
                ci = T975[1] * sd / math.sqrt(2)
                got_mean = float(rows[value_i][1 + 3 * s_i])
                got_ci = float(rows[value_i][2 + 3 * s_i])
                tol = 1e-8 * max(1.0, abs(mean), abs(ci))
                check(abs(got_mean - mean) <= tol, f"{path}: {scheme} N_A={value} mean {got_mean}, expected {mean}")
                check(abs(got_ci - ci) <= tol, f"{path}: {scheme} N_A={value} ci95 {got_ci}, expected {ci}")
    header, rows = read_csv(os.path.join(res_dir, "summary.csv"))
    check(header == ["scheme", "N_A", "metric", "n", "mean", "ci95", "final_episodes"], f"summary.csv header {header}")
    check(len(rows) == 2 * 2 * len(read_csv(os.path.join(sweep_dir, plan_runs[0]["dir"], "metrics",
                                                     "episodes_actor0.csv"))[0][1:]), "summary.csv rows")
    for png in ("curves_N_A=4.png", "curves_N_A=8.png", "final.png"):
        path = os.path.join(res_dir, png)
        check(os.path.isfile(path), f"no {png}")
        with open(path, "rb") as f:
            data = f.read()
        check(data[:8] == PNG_MAGIC, f"{png} is not a PNG")
        check(len(data) > 5000, f"{png} is only {len(data)} bytes")


def phase_skip(args, sweep_dir, plan_runs):
    before = run_ids(sweep_dir, plan_runs)
    rc, _ = run([args.sweep, "run", args.plan, "--out", sweep_dir, "--domain", str(args.domain)], 120)
    check(rc == 0, f"second airs_sweep run: exit {rc}")
    status = flow_runs(os.path.join(sweep_dir, "sweep.yaml"))
    check(all(s["status"] == "skipped" for s in status), "rerun: not every run skipped: " + str([s["status"] for s in status]))
    check(run_ids(sweep_dir, plan_runs) == before, "rerun: a finished run was run again")
    return before


def phase_one_again(args, sweep_dir, plan_runs, before):
    victim = plan_runs[5]["dir"]
    os.remove(os.path.join(sweep_dir, victim, "run.yaml"))
    rc, _ = run([args.sweep, "run", args.plan, "--out", sweep_dir, "--domain", str(args.domain)], 120)
    check(rc == 0, f"third airs_sweep run: exit {rc}")
    status = {s["dir"]: s["status"] for s in flow_runs(os.path.join(sweep_dir, "sweep.yaml"))}
    for d, st in status.items():
        check(st == ("done" if d == victim else "skipped"), f"after deleting {victim}/run.yaml: {d} is {st}")
    after = run_ids(sweep_dir, plan_runs)
    for d in before:
        if d == victim:
            check(after[d] is not None and after[d] != before[d], f"{victim} did not run again")
        else:
            check(after[d] == before[d], f"{d} ran again")


def phase_interrupt(args, work):
    out = os.path.join(work, "interrupt")
    cmd = [args.sweep, "run", args.plan, "--profile", "interrupt", "--out", out, "--domain", str(args.domain + 2),
           "--progress-s", "1"]
    print("+ " + " ".join(cmd), flush=True)
    log = open(os.path.join(work, "interrupt.out"), "w")
    p = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
    try:
        def both_running():
            status = os.path.join(out, "sweep.yaml")
            if not os.path.isfile(status):
                return False
            runs = flow_runs(status)
            return len(runs) == 2 and all(
                r["status"] == "running" and episode_rows(os.path.join(out, r["dir"], "metrics", "episodes_actor0.csv")) >= 1
                for r in runs)
        wait_for(lambda: both_running() or p.poll() is not None, 60, "both runs to pass their first episode")
        check(p.poll() is None, f"airs_sweep exited ({p.returncode}) before the interrupt")
        p.send_signal(signal.SIGINT)
        rc = p.wait(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
        log.close()
    with open(os.path.join(work, "interrupt.out")) as f:
        sys.stdout.write(f.read())
    check(rc == 130, f"interrupted airs_sweep: exit {rc}, expected 130")
    check(top_scalar(os.path.join(out, "sweep.yaml"), "state") == "interrupted", "sweep.yaml state is not interrupted")
    for r in flow_runs(os.path.join(out, "sweep.yaml")):
        check(r["status"] == "interrupted", f"{r['dir']}: status {r['status']}")
        check(top_scalar(os.path.join(out, r["dir"], "run.yaml"), "status") == "interrupted",
              f"{r['dir']}/run.yaml does not say interrupted")
    wait_for(lambda: not processes_mentioning(out), 10, "the nodes of the interrupted runs to exit")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sweep", required=True)
    ap.add_argument("--plan", required=True)
    ap.add_argument("--workdir", required=True)
    ap.add_argument("--domain", type=int, required=True)
    args = ap.parse_args()
    work = os.path.abspath(args.workdir)
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    sweep_dir = os.path.join(work, "sweep")
    t0 = time.monotonic()
    try:
        plan_runs = phase_run(args, sweep_dir)
        print(f"run: {time.monotonic() - t0:.1f} s", flush=True)
        phase_aggregate(args, sweep_dir, os.path.join(work, "results"), plan_runs)
        before = phase_skip(args, sweep_dir, plan_runs)
        phase_one_again(args, sweep_dir, plan_runs, before)
        phase_interrupt(args, work)
    except (Failure, subprocess.TimeoutExpired) as e:
        print(f"FAIL: {e}", flush=True)
        for pid, _ in processes_mentioning(work):
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
        return 1
    print(f"PASS in {time.monotonic() - t0:.1f} s", flush=True)
    shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
