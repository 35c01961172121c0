#!/usr/bin/env python3
"""Another DDS vendor on the topics: airs_cyclone_peer (Eclipse Cyclone DDS) joins a lockstep run.

usage: interop_test.py --launch BIN --peer BIN --profiles XML --cyclone-config XML --workdir DIR --domain N

A lockstep training run (learned short and long policies, a reduced scenario) runs twice through
airs_launch: once alone, once with the Cyclone peer, which starts only after the run's env_node has
begun to wait for it (launcher.wait_for_readers: {airs/step_outcome: 2}, the learner and the peer).
Checked:
  - RUN_START waited for the peer;
  - the peer received every airs/step_outcome: its rows, computed from the samples' fields, equal
    the env's metrics/steps_actor0.csv byte for byte (the first step included);
  - it decoded airs/policy_weights of every policy, each with a valid CRC-32 and an airs-policy/2
    blob (safetensors): the newest of each, parsed here with json alone, is a whole network of
    its policy's kind whose tensors fill the file and whose layers chain;
  - its malformed samples (wrong contract version, NaN, wrong length) on airs/short_action,
    airs/short_state and airs/step_outcome were rejected and counted by kind by env_node, the
    short agent and the learner, and the run's metrics are byte-identical to the run without it
    (which also shows that wait_for_readers changes no result).
Standard library only.
"""
import argparse
import filecmp
import json
import math
import os
import re
import shutil
import struct
import subprocess
import sys
import time
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "system"))
from systest import small_scenario  # noqa: E402


LAUNCH = """launcher:
  domain: {domain}
  actors: 1
  mode: lockstep
  episodes: {episodes}
  start_timeout_s: 60
{wait}  nodes:
    - {{name: env_node, per_actor: true}}
    - {{name: short_agent_node, per_actor: true}}
    - {{name: long_agent_node, per_actor: true}}
    - {{name: learner, per_actor: false}}
env_node: {{mode: lockstep, episodes: {episodes}, action_timeout_s: 60, start_timeout_s: 60, require_learner: true}}
short_agent_node: {{policy: learned, phases: random}}
long_agent_node: {{policy: learned}}
learner: {{}}
learning:
  exploration_states: 40
  long_warmup_transitions: 8
  vae: {{epochs: 3}}
  td3: {{actor_hidden: [32, 32], critic_hidden: [32, 32], batch_size: 16}}
  dqn: {{hidden: [32, 32], batch_size: 16, epsilon: {{kind: linear, start: 1.0, end: 0.05, steps: 40}}}}
"""

EPISODES = 3
STEPS = EPISODES * 4 * 5
KINDS = ("contract", "non_finite", "size")
LATE_S = 2.0  # the peer starts this long after the other nodes are up


def fail(msg):
    print("interop_test: FAIL: " + msg)
    sys.exit(1)


def write_launch(path, domain, wait):
    with open(path, "w") as f:
        f.write(small_scenario(5))
        f.write(LAUNCH.format(domain=domain, episodes=EPISODES,
                              wait=f"  wait_for_readers: {{airs/step_outcome: {wait}}}\n" if wait else ""))


def metrics(run_dir):
    return [os.path.join(run_dir, "metrics", f"{kind}_actor0.csv") for kind in ("steps", "episodes")]


def rejected_by_kind(path):
    text = open(path).read()
    m = re.search(r"^rejected_by_kind: \{([^}]*)\}", text, re.M)
    if not m:
        fail(f"no rejected_by_kind in {path}:\n{text}")
    return {k.strip(): int(v) for k, v in (kv.split(":") for kv in m.group(1).split(","))}


def summaries(run_dir):
    return {node: rejected_by_kind(os.path.join(run_dir, f"{node}_summary.yaml"))
            for node in ("env_node_0", "short_agent_0", "learner")}


def read(path):
    return open(path).read() if os.path.exists(path) else ""


def run_id_of(run_dir):
    m = re.search(r"^run_id: (\d+)", open(os.path.join(run_dir, "run.yaml")).read(), re.M)
    return int(m.group(1)) if m else None


def launch(args, launch_file, run_dir):
    shutil.rmtree(run_dir, ignore_errors=True)
    cmd = [args.launch, launch_file, "--run-dir", run_dir, "--quiet"]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, SKIP_DEFAULT_XML="1"))


def finish(proc, what, timeout=180):
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        fail(f"{what} did not finish within {timeout} s\n{err[-3000:]}")
    if proc.returncode != 0:
        fail(f"{what} exited {proc.returncode}\n{out[-3000:]}\n{err[-3000:]}")
    return out, err


def check_policy_file(path, kind):
    """A published airs-policy/2 blob (docs/topics.md), read with json and struct only."""
    raw = open(path, "rb").read()
    n = struct.unpack_from("<Q", raw)[0]
    header = json.loads(raw[8:8 + n])
    meta = header.pop("__metadata__")
    if meta.get("format") != "airs-policy/2" or meta.get("kind") != kind:
        fail(f"{path}: metadata {meta}, expected format airs-policy/2 and kind {kind}")
    spans = sorted(tuple(t["data_offsets"]) for t in header.values())
    if spans[0][0] != 0 or spans[-1][1] != len(raw) - 8 - n or any(a[1] != b[0] for a, b in zip(spans, spans[1:])):
        fail(f"{path}: the tensors do not fill the data buffer back to back: {spans}")
    for name, t in header.items():
        if t["dtype"] != "F32" or 4 * math.prod(t["shape"]) != t["data_offsets"][1] - t["data_offsets"][0]:
            fail(f"{path}: tensor {name} {t} is not F32 of its shape")
    layers = sum(name.endswith(".weight") for name in header)
    shapes = [header[f"layers.{i}.weight"]["shape"] for i in range(layers)]
    if any(a[0] != b[1] for a, b in zip(shapes, shapes[1:])):
        fail(f"{path}: layers do not chain: {shapes}")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--launch", required=True)
    p.add_argument("--peer", required=True)
    p.add_argument("--profiles", required=True)
    p.add_argument("--cyclone-config", required=True)
    p.add_argument("--workdir", required=True)
    p.add_argument("--domain", type=int, required=True)
    p.add_argument("--inject", type=int, default=20, help="rounds of malformed samples")
    args = p.parse_args()
    os.makedirs(args.workdir, exist_ok=True)
    shutil.copy(args.profiles, os.path.join(args.workdir, "dds_profiles.xml"))

    # The run alone, without the key.
    lf_clean = os.path.join(args.workdir, "clean.yaml")
    write_launch(lf_clean, args.domain, wait=0)
    clean = os.path.join(args.workdir, "clean")
    finish(launch(args, lf_clean, clean), "the run without the peer")

    # The run first; the peer LATE_S after every other node is up, when the run would have started
    # without the key (it then ends before the peer or soon after): RUN_START must wait for the peer.
    lf = os.path.join(args.workdir, "interop.yaml")
    write_launch(lf, args.domain, wait=2)
    peer_dir = os.path.join(args.workdir, "peer")
    shutil.rmtree(peer_dir, ignore_errors=True)
    os.makedirs(peer_dir)
    run = os.path.join(args.workdir, "interop")
    t0 = time.monotonic()
    run_proc = launch(args, lf, run)
    # Every other node up (their stderr, unbuffered): without the key the run would start about now.
    up = {"learner.out": "waiting for 1 actor", "short_agent_node_0.out": "waiting for the environment",
          "long_agent_node_0.out": "waiting for the environment"}
    while not all(text in read(os.path.join(run, "logs", name)) for name, text in up.items()):
        if run_proc.poll() is not None or time.monotonic() - t0 > 50:
            fail(f"the nodes did not come up\n{run_proc.stderr.read()}")
        time.sleep(0.05)
    time.sleep(LATE_S)
    peer_env = dict(os.environ, CYCLONEDDS_URI="file://" + os.path.abspath(args.cyclone_config))
    peer_at = time.monotonic() - t0
    peer = subprocess.Popen([args.peer, "--domain", str(args.domain), "--steps", str(STEPS), "--out", peer_dir,
                             "--inject", str(args.inject), "--timeout", "60"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=peer_env)
    finish(run_proc, "the run with the Cyclone peer")
    peer_out, peer_err = finish(peer, "airs_cyclone_peer")
    m = re.search(r"all \d+ nodes ready after ([0-9.]+) s; RUN_START sent",
                  open(os.path.join(run, "logs", "airs_launch.log")).read())
    if not m or float(m.group(1)) < peer_at - 0.5:
        fail(f"RUN_START did not wait for the peer (started {peer_at:.1f} s into the run): "
             f"{m.group(0) if m else 'no RUN_START line'}")
    said = dict(line.split() for line in peer_out.splitlines() if line.strip())

    # Every outcome, field for field.
    if int(said["run_id"]) != run_id_of(run):
        fail(f"the peer followed run {said['run_id']}, the run was {run_id_of(run)}")
    if int(said["outcomes"]) != STEPS or int(said["seq_gaps"]) != 0:
        fail(f"the peer got {said['outcomes']} outcomes with {said['seq_gaps']} gaps in seq, expected {STEPS} in order")
    if not filecmp.cmp(os.path.join(peer_dir, "steps.csv"), metrics(run)[0], shallow=False):
        fail(f"the peer's rows differ from the env's metrics: {os.path.join(peer_dir, 'steps.csv')} vs {metrics(run)[0]}")

    # Policy weights: every policy, valid CRC and format.
    rows = [line.split(",") for line in open(os.path.join(peer_dir, "weights.csv")).read().splitlines()[1:]]
    bad = [r for r in rows if r[4] != "1" or r[5] != "1"]
    if bad or int(said["weights_bad"]) != 0:
        fail(f"weights with a bad CRC or blob: {bad}")
    policies = {r[0] for r in rows}
    if policies != {"short_actor", "short_encoder", "long"}:
        fail(f"the peer decoded weights of {sorted(policies)}, expected short_actor, short_encoder and long")
    for policy, kind in (("short_actor", "actor"), ("short_encoder", "encoder"), ("long", "q")):
        check_policy_file(os.path.join(peer_dir, policy + ".safetensors"), kind)

    # The malformed samples: rejected, counted by kind, and without effect.
    sent = {}
    for line in open(os.path.join(peer_dir, "injected.txt")):
        topic, kind, n = line.split()
        sent[(topic, kind)] = int(n)
    for (topic, kind), n in sent.items():
        if n != args.inject:
            fail(f"the peer sent {n} {kind} samples on {topic}, expected {args.inject}")
    for fa, fb in zip(metrics(clean), metrics(run)):
        if not filecmp.cmp(fa, fb, shallow=False):
            fail(f"the run with the peer differs from the run without it: {fa} vs {fb}")
    before, after = summaries(clean), summaries(run)
    for node, counts in before.items():
        if any(counts.values()):
            fail(f"{node} rejected samples in the run without the peer: {counts}")
    # Who reads what: env_node the actions and the short agent the states (both
    # best-effort, so at most what was sent); the learner the outcomes (reliable:
    # every one) and, training, the states.
    for node, topics, reliable in (("env_node_0", ["airs/short_action"], False),
                                   ("short_agent_0", ["airs/short_state"], False),
                                   ("learner", ["airs/step_outcome", "airs/short_state"], True)):
        for kind in KINDS:
            got, most = after[node][kind], sum(sent[(t, kind)] for t in topics)
            least = sent[(topics[0], kind)] if reliable else 1
            if not least <= got <= most:
                fail(f"{node} counted {got} '{kind}' rejections, expected {least} to {most}: {after[node]}")
    print(f"interop_test: OK Cyclone DDS peer: {said['outcomes']} outcomes equal to the env's metrics, "
          f"{said['weights']} weights samples of {sorted(policies)} with valid CRCs; rejected "
          + "; ".join(f"{n} {after[n]}" for n in after) + "; metrics byte-identical to the run without the peer")


if __name__ == "__main__":
    main()
