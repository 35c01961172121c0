#!/usr/bin/env bash
# Benchmarks one simulator step against the cost of its Gaussian draws and
# writes results/bench_env.md and the raw JSON of every run.
# The machine's speed drifts (shared virtual cores), so the step and its
# Gaussians are measured back to back in each of RUNS invocations and the
# report gives medians of the times and of the per-invocation ratios.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-9}
[ -x build/bench/env_step_bench ] || bash scripts/build.sh
mkdir -p results/bench_env
for r in $(seq 1 "$runs"); do
  taskset -c 0 ./build/bench/env_step_bench --benchmark_min_time=0.3 \
    --benchmark_format=json --benchmark_out="results/bench_env/run$r.json" --benchmark_out_format=json >/dev/null
done
python3 - "$runs" <<'PY'
import json, statistics, sys
runs = int(sys.argv[1])
per = {}
ctx = None
for r in range(1, runs + 1):
    d = json.load(open(f"results/bench_env/run{r}.json"))
    ctx = d["context"]
    t = {b["name"]: b["real_time"] * {"ns": 1e-3, "us": 1.0, "ms": 1e3}[b["time_unit"]] for b in d["benchmarks"]}
    for name, v in t.items():
        per.setdefault(name, []).append(v)
    for s in {n.split("/", 1)[1] for n in t if n.startswith("BM_ShortStep/")}:
        per.setdefault(f"ratio/{s}", []).append(t[f"BM_ShortStep/{s}"] / t[f"BM_GaussiansOnly/{s}"])
med = {k: statistics.median(v) for k, v in per.items()}
sizes = sorted({k.split("/", 1)[1] for k in per if k.startswith("BM_ShortStep/")}, key=lambda s: int(s.split("/")[0].split(":")[1]))
lines = ["## Speed of the simulator step", "",
         f"`bash scripts/bench_env.sh`: {runs} invocations of Google Benchmark pinned to one core "
         f"({ctx.get('num_cpus')} x {ctx.get('mhz_per_cpu')} MHz), medians over invocations. M = 12 (16 for K = 15, "
         "since zero-forcing needs M >= K), N_A = 128; every step draws fresh fading on all five links, a DIRS slot and "
         "the workloads. 'Gaussians only' draws the same number of CN(0, 1) samples with the step's generator; "
         "'std::normal' draws them with std::mt19937_64 and std::normal_distribution; the ratio is taken within each "
         "invocation, then the median is reported with its range. 'begin_interval' and 'evaluate' are the two parts of "
         "the step timed alone (the draws with the jamming channels; effective channel, zero-forcing, SINR and costs).", "",
         "| size | step (us) | steps/s | Gaussians only (us) | step / Gaussians (median, range) | begin_interval (us) | evaluate (us) | std::normal (us) | model-based action (us) |",
         "|---|---|---|---|---|---|---|---|---|"]
for s in sizes:
    st, g = med[f"BM_ShortStep/{s}"], med[f"BM_GaussiansOnly/{s}"]
    rs = per[f"ratio/{s}"]
    lines.append(f"| {s.replace('/', ', ').replace(':', ' = ')} | {st:.1f} | {1e6 / st:,.0f} | {g:.1f} | "
                 f"{med['ratio/' + s]:.2f} ({min(rs):.2f}-{max(rs):.2f}) | {med['BM_BeginInterval/' + s]:.1f} | "
                 f"{med['BM_Evaluate/' + s]:.1f} | {med['BM_GaussiansStdLib/' + s]:.1f} | "
                 f"{med['BM_ModelBasedAction/' + s]:.1f} |")
import subprocess
lines.append("")
lines.append("Measured on commit " + subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip() + ".")
open("results/bench_env.md", "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
PY
