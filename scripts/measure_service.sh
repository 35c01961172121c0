#!/usr/bin/env bash
# Measures the DDS service on this host: decision latency (state published ->
# action received at the env) over 10 000 steps with the model-based policy,
# over shared memory and over UDP loopback; lockstep steps/s over DDS against
# the same loop in one process (airs_inproc); peak RSS of every node.
# Writes results/service_speed.md. Usage: measure_service.sh [EPISODES]
set -euo pipefail
cd "$(dirname "$0")/.."
episodes=${1:-100}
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
learner: {replay_capacity: 1000}
YAML
}

write_launch "$work/shm.yaml" ""
write_launch "$work/udp.yaml" "--participant-profile, airs_participant_udp"
write_launch "$work/small.yaml" "" "scenario: {sizes: {ues: 2, ap_antennas: 4, airs_elements: 16, dirs_elements: 64}}"
write_launch "$work/spin.yaml" "" "" "spin_us: 300"
write_launch "$work/nice.yaml" "" "" "" "    - {name: learner, per_actor: false, nice: 10}"
write_launch "$work/nolearner.yaml" "" "" "" "" false
for t in shm spin udp small nice nolearner; do
  echo "measure_service: $t, $episodes episodes"
  ./build/tools/launch/airs_launch "$work/$t.yaml" --run-dir "$work/run_$t" --quiet
done
# The transport's own floor: the same state and action over the same QoS,
# answered at once by a process with no simulator and no policy.
for p in airs_participant airs_participant_udp; do
  ./build/bench/dds_ping --profiles launch/dds_profiles.xml --participant-profile "$p" --samples $((episodes * 100)) \
    --domain 37 | tee "$work/ping_$p.txt"
done
# Under DDS, the operating system's own: the same bytes between two processes over two pipes.
./build/bench/dds_ping --pipes --samples $((episodes * 100)) | tee "$work/ping_pipes.txt"
./build/experiments/airs_inproc --config "$work/shm.yaml" --run-dir "$work/run_inproc" --episodes "$episodes" >/dev/null
cmp -s "$work/run_shm/metrics/steps_actor0.csv" "$work/run_inproc/metrics/steps_actor0.csv" && same=yes || same=no

python3 - "$work" "$same" "$episodes" <<'PY'
import re, sys
work, same, episodes = sys.argv[1], sys.argv[2], int(sys.argv[3])
def env(t):
    s = open(f"{work}/run_{t}/env_node_0_summary.yaml").read()
    lat = dict(re.findall(r"(p50|p90|p99|max): ([0-9.]+)", re.search(r"decision_latency_us: \{([^}]*)\}", s).group(1)))
    agent = dict(re.findall(r"(p50|p99): ([0-9.]+)", re.search(r"agent_decide_us: \{([^}]*)\}", s).group(1)))
    lat = {k: float(v) for k, v in lat.items()}
    lat["agent_p50"] = float(agent["p50"])
    return float(re.search(r"steps_per_s: ([0-9.]+)", s).group(1)), lat
def rss(t):
    s = open(f"{work}/run_{t}/run.yaml").read()
    return re.findall(r"name: (\S+)\n\s+actor: (\S+)\n(?:.*\n)*?\s+peak_rss_kb: (\d+)", s)
inproc = float(re.search(r"steps_per_s: ([0-9.]+)", open(f"{work}/run_inproc/inproc_summary.yaml").read()).group(1))
lines = ["## Speed of the DDS service", "",
         f"`bash scripts/measure_service.sh` ({episodes} episodes = {episodes * 100} lockstep steps of the paper's scenario, "
         "model-based short policy, fixed AIRS, every node on this host). Decision latency is measured at the env: "
         "state written -> matching action taken by the env's reader.", "",
         "| transport | steps/s | latency p50 (us) | p90 | p99 | max | of which in the agent, p50 |", "|---|---|---|---|---|---|---|"]
for t, name in (("shm", "shared memory"), ("spin", "shared memory, env polls 300 us for the action (spin_us: 300)"),
                ("udp", "UDP loopback"),
                ("small", "shared memory, small state (K=2, M=4, N_A=16: 0.6 kB instead of 15 kB)"),
                ("nice", "shared memory, learner at nice 10 (launcher.nodes[].nice)"),
                ("nolearner", "shared memory, no learner (nothing stores the transitions)")):
    sps, lat = env(t)
    lines.append(f"| {name} | {sps:,.0f} | {lat['p50']:.1f} | {lat['p90']:.1f} | {lat['p99']:.1f} | {lat['max']:.1f} | {lat['agent_p50']:.1f} |")
for p, name in (("airs_participant", "transport floor, shared memory (`dds_ping`: same state, action and QoS; no simulator, no policy, no learner)"),
                ("airs_participant_udp", "transport floor, UDP loopback (`dds_ping`)"),
                ("pipes", "operating-system floor (`dds_ping --pipes`: the same bytes over two pipes between two processes, no DDS)")):
    t = open(f"{work}/ping_{p}.txt").read()
    q = dict(re.findall(r"(p50|p90|p99|max) ([0-9.]+)", t))
    lines.append(f"| {name} | - | {float(q['p50']):.1f} | {float(q['p90']):.1f} | {float(q['p99']):.1f} | {float(q['max']):.1f} | - |")
sps, _ = env("shm")
floor = float(dict(re.findall(r"(p50) ([0-9.]+)", open(f"{work}/ping_airs_participant.txt").read()))["p50"])
step_us = 1e6 / inproc
bound = 1e6 / (step_us + floor)
lines += ["", f"In one process (`airs_inproc`, same loop, same policies, no DDS): {inproc:,.0f} steps/s; over DDS "
          f"(shared memory) {sps:,.0f} steps/s, a ratio of {sps / inproc:.2f}. The DDS run's metrics file is "
          f"{'byte-identical' if same == 'yes' else 'NOT identical'} to the in-process one.", "",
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
