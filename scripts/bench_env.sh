#!/usr/bin/env bash
# Benchmarks one simulator step against the cost of its Gaussian draws and
# writes results/bench_env.md (medians of repeated runs) and the raw JSON.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/bench/env_step_bench ] || bash scripts/build.sh
mkdir -p results
taskset -c 0 ./build/bench/env_step_bench --benchmark_repetitions=7 --benchmark_min_time=0.5 \
  --benchmark_format=json --benchmark_out=results/bench_env.json --benchmark_out_format=json >/dev/null
python3 - <<'PY'
import json, statistics
d = json.load(open("results/bench_env.json"))
med = {}
for b in d["benchmarks"]:
    if b.get("run_type") == "aggregate" and b.get("aggregate_name") == "median":
        med[b["run_name"]] = b["real_time"] * {"ns": 1e-3, "us": 1.0, "ms": 1e3}[b["time_unit"]]
sizes = sorted({k.split("/", 1)[1] for k in med})
ctx = d["context"]
lines = ["## Speed of the simulator step", "",
         "Median of 7 repetitions of Google Benchmark (`bash scripts/bench_env.sh`, pinned to one core) on "
         f"{ctx.get('num_cpus')} x {ctx.get('mhz_per_cpu')} MHz; M = 12 (16 for K = 15), N_A = 128, fresh fading, "
         "DIRS slot and workload every step. 'Gaussians only' draws the same number of CN(0,1) samples with the "
         "step's generator; 'std::normal' draws them with std::mt19937_64 and std::normal_distribution.", "",
         "| size | step (us) | steps/s | Gaussians only (us) | step / Gaussians | std::normal (us) | model-based action (us) |",
         "|---|---|---|---|---|---|---|"]
for s in sizes:
    step = med.get(f"BM_ShortStep/{s}"); g = med.get(f"BM_GaussiansOnly/{s}")
    std = med.get(f"BM_GaussiansStdLib/{s}"); mb = med.get(f"BM_ModelBasedAction/{s}")
    lines.append(f"| {s.replace('/', ', ').replace(':', ' = ')} | {step:.1f} | {1e6/step:,.0f} | {g:.1f} | {step/g:.2f} | {std:.1f} | {mb:.1f} |")
open("results/bench_env.md", "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
PY
