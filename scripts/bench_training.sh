#!/usr/bin/env bash
# Training throughput of the main job against the Python loop a researcher
# would write (../shared/peers/peer_td3.py: numpy environment step and a
# standard PyTorch TD3, one update per step), measured alternately in one run
# so that the machine's drift hits both alike: for each round and each hidden
# width, the peer, then the main job (launch/local.yaml, lockstep, TD3 actor
# and critics of that width). The main job's steady rate is taken from the env
# node's per-episode log lines between episodes --from and --to (after the
# exploration phase and the VAE pre-training); the peer's is its printed
# steps/s. Reports the medians over rounds and their ratio, the main job's
# training time (the env's wall time), and the update benchmark
# (bench/update_bench.cpp: TD3 and DQN update times before and after the flat
# update, interleaved), into the "## Training throughput against the Python
# peer" section of results/training_speed.md (other sections are kept).
#
#   bash scripts/bench_training.sh [--rounds 3] [--episodes 300] [--from 40] [--to 120]
#                                  [--hidden "64 128"] [--peer-steps 3000] [--blas-threads N] [--no-update-bench]
#   bash scripts/bench_training.sh --rounds 1 --episodes 50 --from 25 --to 50 --peer-steps 600   # a quick look
#
# Installs python3-torch and python3-numpy (Debian) for the peer if missing.
# Multi-process DDS: holds /tmp/airs-systest.lock while it runs, like the
# system tests, and uses its own DDS domain (--domain, default 91).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

rounds=3 episodes=300 from=40 to=120 hidden="64 128" peer_steps=3000 update_bench=1 domain=91 blas=""
peer="$(cd .. && pwd)/shared/peers/peer_td3.py"
while [ $# -gt 0 ]; do
  case "$1" in
    --rounds) rounds=$2; shift 2 ;;
    --episodes) episodes=$2; shift 2 ;;
    --from) from=$2; shift 2 ;;
    --to) to=$2; shift 2 ;;
    --hidden) hidden=$2; shift 2 ;;
    --peer-steps) peer_steps=$2; shift 2 ;;
    --peer) peer=$2; shift 2 ;;
    --domain) domain=$2; shift 2 ;;
    --blas-threads) blas=$2; shift 2 ;;  # learner.blas_threads of the main job (default: launch/local.yaml's)
    --no-update-bench) update_bench=0; shift ;;
    *) sed -n '2,/^set -euo/p' "$0" | sed 's/^# \{0,1\}//;$d' >&2; exit 2 ;;
  esac
done
[ "$to" -le "$episodes" ] && [ "$from" -lt "$to" ] || { echo "bench_training: need --from < --to <= --episodes" >&2; exit 2; }
[ -f "$peer" ] || { echo "bench_training: no peer at $peer (--peer FILE)" >&2; exit 2; }

missing=()
for p in python3-torch python3-numpy; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "bench_training: installing ${missing[*]} (for the peer)"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q >/dev/null
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}" >/tmp/airs_bench_training_apt.log 2>&1 || {
    echo "bench_training: apt-get failed; see /tmp/airs_bench_training_apt.log" >&2; exit 1; }
fi

[ -d build ] || bash scripts/build.sh
cmake --build build -j2 --target airs_launch env_node short_agent_node long_agent_node learner update_bench >/dev/null

work=$(mktemp -d /tmp/airs_bench_training.XXXXXX)
trap 'rm -rf "$work"' EXIT
# One launch directory per width: launch/ with the TD3 widths replaced.
for h in $hidden; do
  mkdir -p "$work/launch_$h"
  cp launch/*.yaml launch/*.xml "$work/launch_$h/"
  sed -i -E "s/^(    (actor|critic)_hidden: )\[[0-9, ]+\]/\1[$h, $h]/" "$work/launch_$h/local.yaml"
  [ "$(grep -cE "^    (actor|critic)_hidden: \[$h, $h\]" "$work/launch_$h/local.yaml")" -eq 2 ] || {
    echo "bench_training: could not set the TD3 widths in local.yaml" >&2; exit 1; }
  if [ -n "$blas" ]; then
    sed -i -E "s/^(  blas_threads: )[0-9]+/\1$blas/" "$work/launch_$h/local.yaml"
    grep -qE "^  blas_threads: $blas( |$)" "$work/launch_$h/local.yaml" || {
      echo "bench_training: could not set learner.blas_threads in local.yaml" >&2; exit 1; }
  fi
done
blas_used=$(sed -nE 's/^  blas_threads: ([0-9]+).*/\1/p' "$work/launch_${hidden%% *}/local.yaml")

commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
dirty=$(git status --porcelain --untracked-files=no 2>/dev/null | grep -q . && echo " (with uncommitted changes)" || true)
results="$work/results.tsv"
: >"$results"
exec 9>/tmp/airs-systest.lock
echo "bench_training: waiting for /tmp/airs-systest.lock" >&2
flock 9
for r in $(seq 1 "$rounds"); do
  for h in $hidden; do
    out=$(/usr/bin/python3 "$peer" "$h" "$peer_steps")
    rate=$(sed -nE 's/.* ([0-9.]+) steps\/s.*/\1/p' <<<"$out")
    echo "round $r hidden $h: $out" >&2
    printf 'peer\t%s\t%s\t%s\t\n' "$r" "$h" "$rate" >>"$results"
    run_dir="$work/run_${h}_$r"
    ./build/tools/launch/airs_launch "$work/launch_$h/local.yaml" --run-dir "$run_dir" --episodes "$episodes" \
      --domain "$domain" --quiet
    python3 - "$run_dir" "$from" "$to" "$r" "$h" >>"$results" <<'PY'
import glob, re, sys
run_dir, lo, hi, r, h = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4], sys.argv[5]
t = {}
for path in glob.glob(f"{run_dir}/logs/env_node_0.log"):
    for line in open(path):
        m = re.match(r"^\[(\d+):(\d+):(\d+\.\d+)\].* episode (\d+)/\d+:", line)
        if m:
            t[int(m.group(4))] = int(m.group(1)) * 3600 + int(m.group(2)) * 60 + float(m.group(3))
summary = {}
for line in open(f"{run_dir}/env_node_0_summary.yaml"):
    m = re.match(r"^\s*([a-z_0-9]+):\s*(\S+)\s*$", line)
    if m:
        summary[m.group(1)] = m.group(2)
steps, wall = int(summary["steps"]), float(summary["wall_s"])
if lo not in t or hi not in t:
    sys.exit(f"bench_training: no log line of episode {lo} or {hi} in {run_dir}/logs/env_node_0.log")
per_episode = steps / max(t)
dt = (t[hi] - t[lo]) % 86400  # across midnight
print(f"main\t{r}\t{h}\t{(hi - lo) * per_episode / dt:.1f}\t{wall:.1f}")
PY
    tail -1 "$results" | awk -F'\t' '{printf "round %s hidden %s: main job steady %s steps/s, training %s s\n", $2, $3, $4, $5}' >&2
    rm -rf "$run_dir"
  done
done
bench_table=""
if [ "$update_bench" = 1 ]; then
  echo "bench_training: update benchmark" >&2
  bench_table=$(./build/bench/update_bench --config launch/local.yaml)
fi
flock -u 9

python3 - "$results" "$commit$dirty" "$rounds" "$episodes" "$from" "$to" "$peer_steps" "$peer" "$blas_used" >"$work/section.md" <<'PY'
import statistics, sys
results, commit, rounds, episodes, lo, hi, peer_steps, peer, blas = sys.argv[1:10]
rows = [l.rstrip("\n").split("\t") for l in open(results) if l.strip()]
widths = sorted({int(r[2]) for r in rows})
def vals(kind, h, col=3):
    return [float(r[col]) for r in rows if r[0] == kind and int(r[2]) == h]
print("## Training throughput against the Python peer\n")
print(f"`bash scripts/bench_training.sh --rounds {rounds} --episodes {episodes} --from {lo} --to {hi} --peer-steps {peer_steps}` "
      f"on commit {commit}: alternately in one run, for each round and width, the peer "
      f"(`{peer.split('/')[-3]}/{peer.split('/')[-2]}/{peer.split('/')[-1]} H {peer_steps}`: numpy environment step and PyTorch TD3 with the "
      f"same sizes, one update per step, one thread) and the main job (launch/local.yaml with TD3 widths H and "
      f"learner.blas_threads {blas}, lockstep, "
      f"{episodes} episodes; steady rate between episodes {lo} and {hi}, from the env's per-episode log). "
      f"Medians over {rounds} round(s); the machine is shared, so absolute rates drift, ratios taken in one run less.\n")
print("| hidden | peer steps/s | main job steady steps/s | ratio | main job training time (s, env wall) | per round (peer / main) |")
print("|---|---|---|---|---|---|")
for h in widths:
    p, m, w = vals("peer", h), vals("main", h), vals("main", h, 4)
    pm, mm = statistics.median(p), statistics.median(m)
    per = ", ".join(f"{a:.0f} / {b:.0f}" for a, b in zip(p, m))
    print(f"| {h} | {pm:.0f} | {mm:.0f} | **{mm / pm:.2f}x** | {statistics.median(w):.1f} | {per} |")
print()
print(f"Targets (issue 15): main job steady rate >= 5x the peer at hidden 64 and 128; the 300-episode main job under 60 s of training.")
PY
if [ -n "$bench_table" ]; then
  {
    echo
    echo "Update times (\`build/bench/update_bench\`, the same run, after the rounds above; main job sizes, batch 64):"
    echo
    echo "$bench_table"
  } >>"$work/section.md"
fi
mkdir -p results
python3 scripts/md_section.py results/training_speed.md "## Training throughput against the Python peer" <"$work/section.md"
cat "$work/section.md"
