#!/usr/bin/env bash
# Measures the DDS service on this host: decision latency (state published ->
# action received at the env) over 10 000 steps with the model-based policy,
# over shared memory and over UDP loopback; lockstep steps/s over DDS against
# the same loop in one process (airs_inproc); peak RSS of every node.
# Writes results/service_speed.md with the median of each figure over REPEATS
# rounds (each round runs every configuration once, so that a slow spell of
# the machine spreads over all of them). Usage: measure_service.sh [EPISODES] [REPEATS]
set -euo pipefail
cd "$(dirname "$0")/.."
episodes=${1:-100}
repeats=${2:-3}
root=$(pwd)
[ -x build/tools/launch/airs_launch ] && [ -x build/bench/dds_ping ] || bash scripts/build.sh
work=$(mktemp -d /tmp/airs_measure.XXXXXX)
trap 'rm -rf "$work"' EXIT
export SKIP_DEFAULT_XML=1

write_launch() {  # file, extra node args, extra scenario keys, extra env_node keys, learner entry, require_learner
  local learner="    - {name: learner, per_actor: false, args: [$2]}"
  [ $# -ge 5 ] && learner=$5
  cat > "$1" <<YAML
scenario_from: $root/launch/paper.yaml
${3:-}
launcher:
  domain: 37
  profiles: $root/launch/dds_profiles.xml
  nodes:
    - {name: env_node, args: [$2]}
    - {name: short_agent_node, args: [$2]}
    - {name: long_agent_node, args: [$2]}
$learner
env_node: {mode: lockstep, episodes: $episodes, require_learner: ${6:-true}${4:+, $4}}
short_agent_node: {policy: model_based}
long_agent_node: {policy: fixed}
learner: {}
YAML
}

# Shared memory is opt-in (launch/dds_profiles.xml says why); the rows below name their transport.
shm="--participant-profile, airs_participant_shm"
write_launch "$work/shm.yaml" "$shm"
write_launch "$work/udp.yaml" "--participant-profile, airs_participant_udp"
write_launch "$work/small.yaml" "$shm" "scenario: {sizes: {ues: 2, ap_antennas: 4, airs_elements: 16, dirs_elements: 64}}"
write_launch "$work/spin.yaml" "$shm" "" "spin_us: 300"
write_launch "$work/nolearner.yaml" "$shm" "" "" "" false
# The service as it was with reliable readers everywhere: airs_step redefined as RELIABLE.
python3 - "$root/launch/dds_profiles.xml" "$work/reliable_profiles.xml" <<'PY'
import re, sys
s = open(sys.argv[1]).read()
s, n = re.subn(r'(<data_reader profile_name="airs_step">.*?<reliability><kind>)BEST_EFFORT', r'\1RELIABLE', s, count=1, flags=re.S)
assert n == 1, "no airs_step reader profile"
open(sys.argv[2], "w").write(s)
PY
sed "s|profiles: $root/launch/dds_profiles.xml|profiles: $work/reliable_profiles.xml|" "$work/shm.yaml" > "$work/reliable.yaml"
# The learner at the env's and the agents' priority (it lowers its own when it only stores).
sed "s|^learner: {}|learner: {nice_when_storing: 0}|" "$work/shm.yaml" > "$work/nice0.yaml"
grep -q "nice_when_storing: 0" "$work/nice0.yaml"
same=yes
for r in $(seq 1 "$repeats"); do
  for t in shm spin udp small nice0 nolearner reliable; do
    echo "measure_service: round $r/$repeats, $t, $episodes episodes"
    ./build/tools/launch/airs_launch "$work/$t.yaml" --run-dir "$work/run_${t}_$r" --quiet
  done
  # The transport's own floor: the same state and action over the same QoS,
  # answered at once by a process with no simulator and no policy.
  for p in airs_participant_shm airs_participant_udp; do
    ./build/bench/dds_ping --profiles launch/dds_profiles.xml --participant-profile "$p" --samples $((episodes * 100)) \
      --domain 37 | tee "$work/ping_${p}_$r.txt"
  done
  # The same with reliable readers (airs_reliable) in place of the service's best-effort step readers.
  ./build/bench/dds_ping --profiles launch/dds_profiles.xml --participant-profile airs_participant_shm --reader-profile airs_reliable --samples $((episodes * 100)) \
    --domain 37 | tee "$work/ping_reliable_$r.txt"
  # Under DDS, the operating system's own: the same bytes between two processes over two pipes.
  ./build/bench/dds_ping --pipes --samples $((episodes * 100)) | tee "$work/ping_pipes_$r.txt"
  ./build/experiments/airs_inproc --config "$work/shm.yaml" --run-dir "$work/run_inproc_$r" --episodes "$episodes" >/dev/null
  cmp -s "$work/run_shm_$r/metrics/steps_actor0.csv" "$work/run_inproc_$r/metrics/steps_actor0.csv" || same=no
done

python3 - "$work" "$same" "$episodes" "$repeats" <<'PY'
import re, statistics, sys
work, same, episodes, repeats = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
def env_once(t, r):
    s = open(f"{work}/run_{t}_{r}/env_node_0_summary.yaml").read()
    lat = dict(re.findall(r"(p50|p90|p99|max): ([0-9.]+)", re.search(r"decision_latency_us: \{([^}]*)\}", s).group(1)))
    agent = dict(re.findall(r"(p50|p99): ([0-9.]+)", re.search(r"agent_decide_us: \{([^}]*)\}", s).group(1)))
    lat = {k: float(v) for k, v in lat.items()}
    lat["agent_p50"] = float(agent["p50"])
    return float(re.search(r"steps_per_s: ([0-9.]+)", s).group(1)), lat
def env(t):  # the median over the rounds of each figure
    runs = [env_once(t, r) for r in range(1, repeats + 1)]
    return (statistics.median(x[0] for x in runs), {k: statistics.median(x[1][k] for x in runs) for k in runs[0][1]})
def ping(p):
    qs = [dict(re.findall(r"(p50|p90|p99|max) ([0-9.]+)", open(f"{work}/ping_{p}_{r}.txt").read())) for r in range(1, repeats + 1)]
    return {k: statistics.median(float(q[k]) for q in qs) for k in qs[0]}
def rss(t):
    s = open(f"{work}/run_{t}_1/run.yaml").read()
    return re.findall(r"name: (\S+)\n\s+actor: (\S+)\n(?:.*\n)*?\s+peak_rss_kb: (\d+)", s)
inproc = statistics.median(float(re.search(r"steps_per_s: ([0-9.]+)", open(f"{work}/run_inproc_{r}/inproc_summary.yaml").read()).group(1))
                           for r in range(1, repeats + 1))
lines = ["## Speed of the DDS service", "",
         f"`bash scripts/measure_service.sh` ({episodes} episodes = {episodes * 100} lockstep steps of the paper's scenario, "
         "model-based short policy, fixed AIRS, every node on this host). Decision latency is measured at the env: "
         f"state written -> matching action taken by the env's reader. Each figure is the median over {repeats} rounds; "
         "a round runs every row once.", "",
         "| transport | steps/s | latency p50 (us) | p90 | p99 | max | of which in the agent, p50 |", "|---|---|---|---|---|---|---|"]
for t, name in (("shm", "shared memory"), ("spin", "shared memory, env polls 300 us for the action (spin_us: 300)"),
                ("udp", "UDP loopback"),
                ("small", "shared memory, small state (K=2, M=4, N_A=16: 0.6 kB instead of 15 kB)"),
                ("nice0", "shared memory, learner at the others' priority (learner.nice_when_storing: 0)"),
                ("nolearner", "shared memory, no learner (nothing stores the transitions)"),
                ("reliable", "shared memory, reliable readers on the step's path too (airs_step as RELIABLE)")):
    sps, lat = env(t)
    lines.append(f"| {name} | {sps:,.0f} | {lat['p50']:.1f} | {lat['p90']:.1f} | {lat['p99']:.1f} | {lat['max']:.1f} | {lat['agent_p50']:.1f} |")
for p, name in (("airs_participant_shm", "transport floor, shared memory (`dds_ping`: same state, action and QoS; no simulator, no policy, no learner)"),
                ("airs_participant_udp", "transport floor, UDP loopback (`dds_ping`)"),
                ("reliable", "the same floor with reliable readers (`dds_ping --reader-profile airs_reliable`), shared memory"),
                ("pipes", "operating-system floor (`dds_ping --pipes`: the same bytes over two pipes between two processes, no DDS)")):
    q = ping(p)
    lines.append(f"| {name} | - | {float(q['p50']):.1f} | {float(q['p90']):.1f} | {float(q['p99']):.1f} | {float(q['max']):.1f} | - |")
sps, _ = env("shm")
floor = ping("airs_participant_shm")["p50"]
step_us = 1e6 / inproc
bound = 1e6 / (step_us + floor)
lines += ["", f"In one process (`airs_inproc`, same loop, same policies, no DDS): {inproc:,.0f} steps/s; over DDS "
          f"(shared memory) {sps:,.0f} steps/s, a ratio of {sps / inproc:.2f}. The DDS run's metrics file is "
          f"{'byte-identical' if same == 'yes' else 'NOT identical'} to the in-process one. The in-process loop "
          f"stores no transitions; over DDS without a learner, the same work, {env('nolearner')[0]:,.0f} steps/s, a ratio "
          f"of {env('nolearner')[0] / inproc:.2f}.", "",
          f"A lockstep step over DDS does the in-process step's work ({step_us:.1f} us) and waits for one state -> "
          f"action round trip, which costs at least the transport floor ({floor:.1f} us p50): at most "
          f"{bound:,.0f} steps/s, a ratio of at most {bound / inproc:.2f}, with nothing else on the cores.", "",
          "| node | peak RSS (MB) |", "|---|---|"]
total = 0
for name, actor, kb in rss("shm"):
    total += int(kb)
    lines.append(f"| {name}{'' if actor in ('-', 'null', '~') else ' ' + actor} | {int(kb) / 1024:.1f} |")
lines.append(f"| total | {total / 1024:.1f} |")
import subprocess
lines.append("")
lines.append("Measured on commit " + subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip() + ".")
open("results/service_speed.md", "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
PY
