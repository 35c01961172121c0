#!/usr/bin/env bash
# Speed and size of a full DDADSO training run over DDS (launch/local.yaml,
# every node on this host): steps/s, where the wall time goes (environment,
# policy selection, TD3/DQN updates, VAE pre-training, weight publication,
# checkpoints, and the rest: DDS hand-offs and waiting), the TD3 and DQN
# update times, the policy selection time and the peak RSS of every node.
# Writes its section of results/training_speed.md (the others are kept) and
# results/training_speed.json, and keeps the run directory.
#
#   bash scripts/measure_training.sh [EPISODES]    (default 300, the main job)
set -euo pipefail
cd "$(dirname "$0")/.."
episodes=${1:-300}
[ -x build/tools/launch/airs_launch ] || bash scripts/build.sh
run_dir="runs/$(date -u +%Y%m%dT%H%M%SZ)_training_speed"
t0=$(date +%s.%N)
./build/tools/launch/airs_launch launch/local.yaml --run-dir "$run_dir" --episodes "$episodes" --quiet
t1=$(date +%s.%N)
commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
dirty=$(git status --porcelain --untracked-files=no 2>/dev/null | grep -q . && echo " (with uncommitted changes)" || true)
python3 - "$run_dir" "$episodes" "$t0" "$t1" "$commit$dirty" <<'PY'
import json, re, resource, subprocess, sys
run_dir, episodes, t0, t1, commit = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4]), sys.argv[5]
# The learner's floor: the executable with LibTorch and every library it needs loaded and
# initialised (`learner --help` exits before any participant, file or tensor). The first child
# of this script, so RUSAGE_CHILDREN's ru_maxrss is its peak RSS.
subprocess.run(["build/learner/learner", "--help"], stdout=subprocess.DEVNULL, check=True)
floor_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
libraries = len([l for l in subprocess.run(["ldd", "build/learner/learner"], capture_output=True, text=True).stdout.splitlines()
                 if "=>" in l])

def scalars(path):
    out = {}
    for line in open(path):
        m = re.match(r"^\s*([a-z_0-9]+):\s*(.*)$", line)
        if m:
            out[m.group(1)] = m.group(2).strip()
    return out

def flow(text):  # "{p50: 1, p99: 2}" -> dict
    return {k: float(v) for k, v in re.findall(r"([a-z0-9_]+):\s*([-0-9.eE+]+)", text)}

env = scalars(f"{run_dir}/env_node_0_summary.yaml")
agent = scalars(f"{run_dir}/short_agent_0_summary.yaml")
learner = scalars(f"{run_dir}/learner_summary.yaml")
steps = int(env["steps"])
wall = float(env["wall_s"])
sel = flow(agent["policy_selection_us"])
wait = flow(agent["weights_wait_us"])
lat = flow(env["decision_latency_us"])
update_s = float(learner["update_ms_mean"]) * (int(learner["short_updates"]) + int(learner["long_updates"])) / 1000.0
parts = [
    ("environment (simulate, build and write samples)", float(env["env_compute_us_mean"]) * steps / 1e6),
    ("policy selection in the agent (VAE encoding + actor)", sel["p50"] * steps / 1e6),
    ("TD3 and DQN updates", update_s),
    ("VAE pre-training", float(learner["vae_pretrain_s"])),
    ("weight export for publication", float(learner["publish_ms_total"]) / 1000.0),
    ("checkpoints", float(learner["checkpoint_ms_total"]) / 1000.0),
]
rest = wall - sum(p[1] for p in parts)
parts.append(("the rest: DDS hand-offs, wake-ups, feature building", rest))
rss = {}
node = None
for line in open(f"{run_dir}/run.yaml"):
    m = re.match(r"^\s*- name: (\S+)", line)
    if m:
        node = m.group(1)
    m = re.match(r"^\s*peak_rss_kb: (\d+)", line)
    if m and node:
        rss[node] = max(rss.get(node, 0), int(m.group(1)))
        node = None
total_rss = sum(rss.values())
res = {
    "commit": commit, "episodes": episodes, "steps": steps, "env_wall_s": wall, "launcher_wall_s": t1 - t0,
    "steps_per_s": steps / wall, "split_s": {k: v for k, v in parts},
    "td3_update_ms_median": float(learner["td3_update_ms_median"]),
    "dqn_update_ms_median": float(learner["dqn_update_ms_median"]),
    "policy_selection_us": sel, "weights_wait_us": wait, "decision_latency_us": lat,
    "peak_rss_kb": rss, "peak_rss_total_kb": total_rss, "learner_floor_rss_kb": floor_kb, "learner_libraries": libraries,
    "vae_loss_first_epoch": float(learner["vae_loss_first_epoch"]), "vae_loss_last_epoch": float(learner["vae_loss_last_epoch"]),
}
json.dump(res, open("results/training_speed.json", "w"), indent=2)
import io
with io.StringIO() as f:
    f.write("## Speed and size of DDADSO training over DDS\n\n")
    f.write(f"`bash scripts/measure_training.sh {episodes}` on commit {commit}: launch/local.yaml (paper scenario, K = 3, "
            f"M = 12, N_A = 128, N_D = 1024), {episodes} episodes of 100 short intervals, lockstep, every node on this "
            f"2-core host, one TD3 update per short transition and one DQN update per long one.\n\n")
    f.write(f"- {steps} steps in {wall:.1f} s: **{steps / wall:.0f} steps/s** (launcher wall time {t1 - t0:.1f} s with "
            f"start-up and shutdown).\n")
    f.write(f"- TD3 update (batch 64, two critics, hidden 64): median **{res['td3_update_ms_median']:.2f} ms**; DQN update "
            f"(hidden 128, 847 actions): median {res['dqn_update_ms_median']:.2f} ms.\n")
    f.write(f"- Policy selection in the short agent (state received to action written, VAE encoding and actor on Eigen, "
            f"no LibTorch): p50 **{sel['p50']:.0f} us**, p99 {sel['p99']:.0f} us (target <= 200 us; the paper reports "
            f"1.42 ms). In lockstep the agent also waits for the weights of the previous transition: p50 "
            f"{wait['p50'] / 1000:.2f} ms, which is the learner's update, not the policy.\n")
    f.write(f"- Decision latency seen by the env (state published to action received, including that wait): p50 "
            f"{lat['p50'] / 1000:.2f} ms, p99 {lat['p99'] / 1000:.2f} ms.\n\n")
    f.write("| where the env's wall time goes | s | share |\n|---|---|---|\n")
    for k, v in parts:
        f.write(f"| {k} | {v:.1f} | {100 * v / wall:.1f}% |\n")
    f.write("\n| node | peak RSS (MB) |\n|---|---|\n")
    for k, v in rss.items():
        f.write(f"| {k} | {v / 1024:.0f}{' (target <= 200)' if k == 'learner' else ''} |\n")
    f.write(f"| **total** | **{total_rss / 1024:.0f}** (target <= 300; the paper reports 1256) |\n\n")
    f.write(f"The learner's floor: `learner --help`, which loads the executable with LibTorch and the {libraries} shared "
            f"libraries it needs and runs their initialisers, then exits before any participant, file or tensor, peaks "
            f"at {floor_kb / 1024:.0f} MB. What the learner adds to that in this run is {(rss.get('learner', 0) - floor_kb) / 1024:.0f} MB "
            f"(DDS participant, networks, the trainer's rings, VAE pre-training, checkpoints).\n\n")
    f.write(f"VAE pre-training (ELBO per sample, normalised units) went from {res['vae_loss_first_epoch']:.1f} in its first "
            f"epoch to {res['vae_loss_last_epoch']:.1f} in its last.\n")
    section = f.getvalue()
# Only this section of the file is replaced (scripts/bench_training.sh writes another).
subprocess.run(["python3", "scripts/md_section.py", "results/training_speed.md",
                "## Speed and size of DDADSO training over DDS"], input=section, text=True, check=True)
print(section)
PY
echo "measure_training: run directory $run_dir"
