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
# With --lags "0 1" each round runs the main job once per learning.policy_lag
# value (in that order, after the peer) and the "## Policy lag" section gets
# the medians per lag and their ratio to the first; --no-peer leaves the peer
# (and its section) out, --update-impl sets learning.update_impl.
# With --variants "A B" each round also runs the main job once per variant, a
# comma-separated list of section.key=value settings of the launch file (e.g.
# "learner.ingest=queue learner.ingest=listener"), and the section named by
# --section (default "Variants") gets the medians per variant and their ratio
# to the first.
#
#   bash scripts/bench_training.sh [--rounds 3] [--episodes 300] [--from 40] [--to 120]
#                                  [--hidden "64 128"] [--peer-steps 3000] [--blas-threads N] [--no-update-bench]
#                                  [--lags "0 1"] [--update-impl flat|reference|manual] [--no-peer]
#                                  [--variants "learner.ingest=queue learner.ingest=listener"] [--section NAME]
#   bash scripts/bench_training.sh --rounds 1 --episodes 50 --from 25 --to 50 --peer-steps 600   # a quick look
#   bash scripts/bench_training.sh --no-peer --no-update-bench --hidden 64 --update-impl manual --lags "0 1" \
#        --episodes 130 --from 40 --to 120    # the policy lag's effect on the steady rate
#
# Installs python3-torch and python3-numpy (Debian) for the peer if missing.
# Multi-process DDS: holds /tmp/airs-systest.lock while it runs, like the
# system tests, and uses its own DDS domain (--domain, default 91).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

cmdline=""  # the arguments as typed, for the report
for a in "$@"; do case "$a" in *" "*) cmdline+="\"$a\" " ;; *) cmdline+="$a " ;; esac; done
cmdline=${cmdline% }
rounds=3 episodes=300 from=40 to=120 hidden="64 128" peer_steps=3000 update_bench=1 domain=91 blas="" lags=0 impl="" run_peer=1
variants="-" section="Variants"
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
    --lags) lags=$2; shift 2 ;;            # learning.policy_lag values of the main job, each every round
    --update-impl) impl=$2; shift 2 ;;     # learning.update_impl of the main job (default: launch/local.yaml's)
    --no-peer) run_peer=0; shift ;;
    --variants) variants=$2; shift 2 ;;    # launch file settings section.key=value[,...], each every round
    --section) section=$2; shift 2 ;;      # heading of the variants' section in results/training_speed.md
    *) sed -n '2,/^set -euo/p' "$0" | sed 's/^# \{0,1\}//;$d' >&2; exit 2 ;;
  esac
done
[ "$to" -le "$episodes" ] && [ "$from" -lt "$to" ] || { echo "bench_training: need --from < --to <= --episodes" >&2; exit 2; }
[ "$run_peer" = 0 ] || [ -f "$peer" ] || { echo "bench_training: no peer at $peer (--peer FILE)" >&2; exit 2; }
for l in $lags; do [[ "$l" =~ ^[0-9]+$ ]] || { echo "bench_training: --lags takes non-negative integers" >&2; exit 2; }; done
for v in $variants; do
  [ "$v" = - ] || [[ "$v" =~ ^([a-z_]+\.[a-z_]+=[A-Za-z0-9_.-]+,?)+$ ]] || {
    echo "bench_training: --variants takes section.key=value[,section.key=value] words" >&2; exit 2; }
done

missing=()
[ "$run_peer" = 0 ] ||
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
cmake --build build -j2 --target airs_launch env_node short_agent_node long_agent_node learner \
  $([ "$update_bench" = 1 ] && echo update_bench) >/dev/null

work=$(mktemp -d /tmp/airs_bench_training.XXXXXX)
trap 'rm -rf "$work"' EXIT
# Sets `key: value` (two-space indent) in the launch file $1, or fails naming the key.
set_key() {
  sed -i -E "s/^(  $2: )[^ ]+/\1$3/" "$1"
  grep -qE "^  $2: $3( |$)" "$1" || { echo "bench_training: could not set $2 in local.yaml" >&2; exit 1; }
}
# Sets section.key=value pairs (comma-separated, "-": none) in the launch file
# $1: the key's line inside its top-level section, or a new line after the
# section's heading; fails naming a section the file lacks.
set_variant() {
  [ "$2" = - ] && return 0
  python3 - "$1" "$2" <<'PY'
import re, sys
path, pairs = sys.argv[1], sys.argv[2]
lines = open(path).read().split("\n")
for pair in pairs.split(","):
    dotted, value = pair.split("=", 1)
    sec, key = dotted.split(".", 1)
    try:
        start = lines.index(sec + ":")
    except ValueError:
        sys.exit(f"bench_training: no top-level '{sec}:' in {path}")
    end = next((i for i in range(start + 1, len(lines)) if re.match(r"^[A-Za-z_]", lines[i])), len(lines))
    at = next((i for i in range(start + 1, end) if re.match(rf"^  {re.escape(key)}:", lines[i])), None)
    if at is None:
        lines.insert(start + 1, f"  {key}: {value}")
    else:
        lines[at] = re.sub(rf"^(  {re.escape(key)}: )\S+", rf"\g<1>{value}", lines[at])
open(path, "w").write("\n".join(lines))
PY
}
# One launch directory per width, lag and variant: launch/ with the TD3 widths replaced.
for h in $hidden; do
  for l in $lags; do
   vi=0
   for v in $variants; do
    vi=$((vi + 1))
    d="$work/launch_${h}_${l}_$vi"
    mkdir -p "$d"
    cp launch/*.yaml launch/*.xml "$d/"
    sed -i -E "s/^(    (actor|critic)_hidden: )\[[0-9, ]+\]/\1[$h, $h]/" "$d/local.yaml"
    [ "$(grep -cE "^    (actor|critic)_hidden: \[$h, $h\]" "$d/local.yaml")" -eq 2 ] || {
      echo "bench_training: could not set the TD3 widths in local.yaml" >&2; exit 1; }
    [ -z "$blas" ] || set_key "$d/local.yaml" blas_threads "$blas"
    [ -z "$impl" ] || set_key "$d/local.yaml" update_impl "$impl"
    # learning.policy_lag is not in local.yaml (default 0): added after long_warmup_transitions.
    sed -i -E "s/^(  long_warmup_transitions: .*)$/\1\n  policy_lag: $l/" "$d/local.yaml"
    [ "$(grep -cE "^  policy_lag: $l$" "$d/local.yaml")" -eq 1 ] || {
      echo "bench_training: could not set learning.policy_lag in local.yaml" >&2; exit 1; }
    set_variant "$d/local.yaml" "$v"
   done
  done
done
first_dir="$work/launch_${hidden%% *}_${lags%% *}_1"
blas_used=$(sed -nE 's/^  blas_threads: ([0-9]+).*/\1/p' "$first_dir/local.yaml")
impl_used=$(sed -nE 's/^  update_impl: ([a-z]+).*/\1/p' "$first_dir/local.yaml")

commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
dirty=$(git status --porcelain --untracked-files=no 2>/dev/null | grep -q . && echo " (with uncommitted changes)" || true)
results="$work/results.tsv"
: >"$results"
exec 9>/tmp/airs-systest.lock
echo "bench_training: waiting for /tmp/airs-systest.lock" >&2
flock 9
load_before=$(cut -d' ' -f1-3 /proc/loadavg)
for r in $(seq 1 "$rounds"); do
  for h in $hidden; do
    if [ "$run_peer" = 1 ]; then
      out=$(/usr/bin/python3 "$peer" "$h" "$peer_steps")
      rate=$(sed -nE 's/.* ([0-9.]+) steps\/s.*/\1/p' <<<"$out")
      echo "round $r hidden $h: $out" >&2
      printf 'peer\t%s\t%s\t%s\t\t\t\n' "$r" "$h" "$rate" >>"$results"
    fi
    for l in $lags; do
    vi=0
    for v in $variants; do
    vi=$((vi + 1))
    run_dir="$work/run_${h}_${l}_${vi}_$r"
    ./build/tools/launch/airs_launch "$work/launch_${h}_${l}_$vi/local.yaml" --run-dir "$run_dir" --episodes "$episodes" \
      --domain "$domain" --quiet
    python3 - "$run_dir" "$from" "$to" "$r" "$h" "$l" "$v" >>"$results" <<'PY'
import glob, re, sys
run_dir, lo, hi, r, h, lag, variant = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4], sys.argv[5], sys.argv[6], sys.argv[7]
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
print(f"main\t{r}\t{h}\t{(hi - lo) * per_episode / dt:.1f}\t{wall:.1f}\t{lag}\t{variant}")
PY
    tail -1 "$results" | awk -F'\t' '{printf "round %s hidden %s lag %s variant %s: main job steady %s steps/s, training %s s\n", $2, $3, $6, $7, $4, $5}' >&2
    rm -rf "$run_dir"
    done
    done
  done
done
load_after=$(cut -d' ' -f1-3 /proc/loadavg)
bench_table=""
if [ "$update_bench" = 1 ]; then
  echo "bench_training: update benchmark" >&2
  bench_table=$(./build/bench/update_bench --config launch/local.yaml)
fi
flock -u 9

mkdir -p results
if [ "$run_peer" = 1 ]; then
python3 - "$results" "$commit$dirty" "$rounds" "$episodes" "$from" "$to" "$peer_steps" "$peer" "$blas_used" "${lags%% *}" \
  "${variants%% *}" >"$work/section.md" <<'PY'
import statistics, sys
results, commit, rounds, episodes, lo, hi, peer_steps, peer, blas, lag, variant = sys.argv[1:12]
rows = [l.rstrip("\n").split("\t") for l in open(results) if l.strip()]
widths = sorted({int(r[2]) for r in rows})
def vals(kind, h, col=3):
    return [float(r[col]) for r in rows
            if r[0] == kind and int(r[2]) == h and (kind == "peer" or (r[5] == lag and r[6] == variant))]
print("## Training throughput against the Python peer\n")
print(f"`bash scripts/bench_training.sh --rounds {rounds} --episodes {episodes} --from {lo} --to {hi} --peer-steps {peer_steps}` "
      f"on commit {commit}: alternately in one run, for each round and width, the peer "
      f"(`{peer.split('/')[-3]}/{peer.split('/')[-2]}/{peer.split('/')[-1]} H {peer_steps}`: numpy environment step and PyTorch TD3 with the "
      f"same sizes, one update per step, one thread) and the main job (launch/local.yaml with TD3 widths H and "
      f"learner.blas_threads {blas}, learning.policy_lag {lag}, lockstep, "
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
python3 scripts/md_section.py results/training_speed.md "## Training throughput against the Python peer" <"$work/section.md"
cat "$work/section.md"
fi

if [ "$(wc -w <<<"$lags")" -gt 1 ]; then
python3 - "$results" "$commit$dirty" "$rounds" "$episodes" "$from" "$to" "$blas_used" "$impl_used" "$lags" \
  "$load_before" "$load_after" "$(nproc)" "$cmdline" >"$work/lag.md" <<'PY'
import statistics, sys
results, commit, rounds, episodes, lo, hi, blas, impl, lags, load0, load1, cores, cmdline = sys.argv[1:14]
lags = lags.split()
rows = [l.rstrip("\n").split("\t") for l in open(results) if l.strip()]
main = [r for r in rows if r[0] == "main"]
widths = sorted({int(r[2]) for r in main})
print("## Policy lag\n")
print(f"`bash scripts/bench_training.sh {cmdline}` "
      f"on commit {commit}: the main job (launch/local.yaml, lockstep, learning.update_impl {impl}, learner.blas_threads {blas}) "
      f"with each learning.policy_lag in turn, every round; steady rate between episodes {lo} and {hi}, from the env's "
      f"per-episode log. Medians over {rounds} round(s), ratio to lag {lags[0]}. Load average (1, 5, 15 min) on {cores} "
      f"cores: {load0} before, {load1} after; the machine is shared, so compare only numbers of one run.\n")
print("| hidden | policy_lag | steady steps/s (median) | ratio | training time (s, env wall, median) | per round |")
print("|---|---|---|---|---|---|")
for h in widths:
    base = None
    for lag in lags:
        v = [float(r[3]) for r in main if int(r[2]) == h and r[5] == lag and r[6] == main[0][6]]
        w = [float(r[4]) for r in main if int(r[2]) == h and r[5] == lag and r[6] == main[0][6]]
        m = statistics.median(v)
        base = m if base is None else base
        print(f"| {h} | {lag} | {m:.0f} | **{m / base:.2f}x** | {statistics.median(w):.1f} | {', '.join(f'{x:.0f}' for x in v)} |")
PY
python3 scripts/md_section.py results/training_speed.md "## Policy lag" <"$work/lag.md"
cat "$work/lag.md"
fi

if [ "$(wc -w <<<"$variants")" -gt 1 ]; then
python3 - "$results" "$commit$dirty" "$rounds" "$from" "$to" "$blas_used" "$impl_used" "${lags%% *}" "$variants" \
  "$load_before" "$load_after" "$(nproc)" "$cmdline" "$section" >"$work/variants.md" <<'PY'
import statistics, sys
results, commit, rounds, lo, hi, blas, impl, lag, variants, load0, load1, cores, cmdline, section = sys.argv[1:15]
variants = variants.split()
rows = [l.rstrip("\n").split("\t") for l in open(results) if l.strip()]
main = [r for r in rows if r[0] == "main" and r[5] == lag]
widths = sorted({int(r[2]) for r in main})
print(f"## {section}\n")
print(f"`bash scripts/bench_training.sh {cmdline}` "
      f"on commit {commit}: the main job (launch/local.yaml, lockstep, learning.update_impl {impl}, learner.blas_threads {blas}, "
      f"learning.policy_lag {lag}) with each variant's settings in turn, every round; steady rate between episodes {lo} and "
      f"{hi}, from the env's per-episode log. Medians over {rounds} round(s), ratio to the first variant; per round, each "
      f"variant's rate over the first's in that round. Load average (1, 5, 15 min) on {cores} cores: {load0} before, "
      f"{load1} after; the machine is shared, so compare only numbers of one run.\n")
print("| hidden | variant | steady steps/s (median) | ratio | training time (s, env wall, median) | per round | per-round ratio (median) |")
print("|---|---|---|---|---|---|---|")
for h in widths:
    base, base_v = None, None
    for var in variants:
        v = [float(r[3]) for r in main if int(r[2]) == h and r[6] == var]
        w = [float(r[4]) for r in main if int(r[2]) == h and r[6] == var]
        m = statistics.median(v)
        if base is None:
            base, base_v = m, v
        pr = statistics.median([a / b for a, b in zip(v, base_v)])
        print(f"| {h} | {var} | {m:.0f} | **{m / base:.2f}x** | {statistics.median(w):.1f} | "
              f"{', '.join(f'{x:.0f}' for x in v)} | {pr:.2f}x |")
PY
python3 scripts/md_section.py results/training_speed.md "## $section" <"$work/variants.md"
cat "$work/variants.md"
fi
