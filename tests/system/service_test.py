#!/usr/bin/env python3
"""System tests of the DDS service, run through the launcher (airs_launch).

usage: service_test.py CASE --launch BIN --rogue BIN --profiles XML --workdir DIR --domain N

CASE is one of
  lockstep_determinism  the same seed twice gives byte-identical metrics; another seed differs
  async_actors          four env/agent pairs feed one learner in async mode; by sequence
                        numbers the learner got every transition exactly once
  rogue                 a rogue participant injects malformed samples during a run; every node
                        counts them as rejected and the run's metrics equal a clean run's
  inproc_equivalence    the DDS lockstep run equals, byte for byte, the same loop run in one
                        process without DDS (airs_inproc)
"""
import argparse
import filecmp
import os
import re
import shutil
import subprocess
import sys
import time
import systest
from systest import small_scenario


LAUNCH = """launcher:
  domain: {domain}
  actors: {actors}
  mode: {mode}
  episodes: {episodes}
  start_timeout_s: 60
  nodes:
    - {{name: env_node, per_actor: true}}
    - {{name: short_agent_node, per_actor: true}}
    - {{name: long_agent_node, per_actor: true}}
    - {{name: learner, per_actor: false}}
env_node: {{mode: {mode}, episodes: {episodes}, action_timeout_s: 30, start_timeout_s: 60, require_learner: true}}
short_agent_node: {{policy: {short_policy}}}
long_agent_node: {{policy: random}}
learner: {{}}
"""


def fail(msg):
    print("service_test: FAIL: " + msg)
    sys.exit(1)


def write_launch(path, seed, domain, actors=1, mode="lockstep", episodes=3, short_policy="random"):
    with open(path, "w") as f:
        f.write(small_scenario(seed))
        f.write(LAUNCH.format(domain=domain, actors=actors, mode=mode, episodes=episodes, short_policy=short_policy))


def run_launch(args, launch_file, run_dir, extra=(), timeout=240):
    return systest.run_launch(args.launch, launch_file, run_dir, fail, extra, timeout=timeout)


def read_yaml_ints(path):
    """The few flat 'key: number' and '{k: v, ...}' entries these tests read."""
    text = open(path).read()
    return text


def summary_counts(run_dir):
    text = open(os.path.join(run_dir, "learner_summary.yaml")).read()
    actors = {}
    for m in re.finditer(r"- actor: (\d+)\n\s+step_outcomes: \{([^}]*)\}\n\s+long_outcomes: \{([^}]*)\}", text):
        def parse(s):
            return {k.strip(): int(v) for k, v in (kv.split(":") for kv in s.split(","))}
        actors[int(m.group(1))] = (parse(m.group(2)), parse(m.group(3)))
    rej = int(re.search(r"^rejected: (\d+)", text, re.M).group(1))
    return actors, rej


def env_summary(run_dir, actor):
    text = open(os.path.join(run_dir, f"env_node_{actor}_summary.yaml")).read()
    steps = int(re.search(r"^steps: (\d+)", text, re.M).group(1))
    rej = int(re.search(r"^rejected: (\d+)", text, re.M).group(1))
    return steps, rej, text


def metrics(run_dir, actor):
    return [os.path.join(run_dir, "metrics", f"{kind}_actor{actor}.csv") for kind in ("steps", "episodes")]


def case_lockstep_determinism(args):
    runs = []
    for tag, seed in (("a", 11), ("b", 11), ("c", 12)):
        lf = os.path.join(args.workdir, f"det_{tag}.yaml")
        write_launch(lf, seed, args.domain, short_policy="random")
        rd = os.path.join(args.workdir, f"det_{tag}")
        run_launch(args, lf, rd)
        runs.append(rd)
    for fa, fb in zip(metrics(runs[0], 0), metrics(runs[1], 0)):
        if not filecmp.cmp(fa, fb, shallow=False):
            fail(f"same seed, different metrics: {fa} vs {fb}")
    if filecmp.cmp(metrics(runs[0], 0)[0], metrics(runs[2], 0)[0], shallow=False):
        fail("different seeds gave identical step metrics")
    n = sum(1 for _ in open(metrics(runs[0], 0)[0])) - 1
    if n != 3 * 4 * 5:
        fail(f"expected 60 step rows, got {n}")
    print(f"service_test: OK lockstep determinism ({n} steps, byte-identical for seed 11, different for seed 12)")


def case_async_actors(args):
    lf = os.path.join(args.workdir, "async.yaml")
    actors, episodes = 4, 3
    write_launch(lf, 21, args.domain, actors=actors, mode="async", episodes=episodes)
    rd = os.path.join(args.workdir, "async")
    run_launch(args, lf, rd)
    counts, rejected = summary_counts(rd)
    if sorted(counts) != list(range(actors)):
        fail(f"learner saw actors {sorted(counts)}, expected 0..{actors - 1}")
    per_actor = episodes * 4 * 5
    for a in range(actors):
        steps, _, _ = env_summary(rd, a)
        short, long_ = counts[a]
        if steps != per_actor:
            fail(f"actor {a}: env ran {steps} steps, expected {per_actor}")
        if short["unique"] != steps or short["max_seq"] != steps or short["missing"] != 0 or short["duplicates"] != 0:
            fail(f"actor {a}: learner step ledger {short} does not match {steps} transitions once each")
        if long_["unique"] != episodes * 4 or long_["missing"] != 0 or long_["duplicates"] != 0:
            fail(f"actor {a}: learner long ledger {long_}")
    print(f"service_test: OK async, {actors} actors x {per_actor} transitions, none lost, none duplicated")


def case_rogue(args):
    lf = os.path.join(args.workdir, "rogue.yaml")
    write_launch(lf, 31, args.domain, episodes=4, short_policy="model_based")
    clean = os.path.join(args.workdir, "rogue_clean")
    run_launch(args, lf, clean)
    attacked = os.path.join(args.workdir, "rogue_attacked")
    shutil.rmtree(attacked, ignore_errors=True)
    env = dict(os.environ, SKIP_DEFAULT_XML="1")
    rogue = subprocess.Popen([args.rogue, "--domain", str(args.domain), "--run-id", "0", "--actor", "0",
                              "--profiles", args.profiles, "--seconds", "20", "--ues", "2", "--antennas", "4",
                              "--airs-elements", "16"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    # The rogue learns the run id from heartbeats; slow the run down enough
    # for it to hit every kind of sample while the run is live.
    write_launch(lf, 31, args.domain, episodes=4, short_policy="model_based")
    launch = subprocess.Popen([args.launch, lf, "--run-dir", attacked, "--quiet"], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True, env=env)
    out, err = launch.communicate(timeout=240)
    rogue.terminate()
    r_out, _ = rogue.communicate(timeout=30)
    if launch.returncode != 0:
        fail(f"attacked run failed ({launch.returncode}):\n{err[-3000:]}")
    for fa, fb in zip(metrics(clean, 0), metrics(attacked, 0)):
        if not filecmp.cmp(fa, fb, shallow=False):
            fail(f"rogue samples changed the results: {fa} vs {fb}")
    _, env_rej, env_text = env_summary(attacked, 0)
    _, learner_rej = summary_counts(attacked)
    agent_text = open(os.path.join(attacked, "short_agent_0_summary.yaml")).read()
    agent_rej = int(re.search(r"^rejected: (\d+)", agent_text, re.M).group(1))
    sent = dict(line.split() for line in r_out.split("\n") if line.strip())
    if int(sent.get("action_size", 0)) == 0:
        fail(f"the rogue sent nothing: {r_out}")
    if env_rej == 0 or learner_rej == 0 or agent_rej == 0:
        fail(f"rejections not counted: env {env_rej}, learner {learner_rej}, short agent {agent_rej}\n{env_text}")
    for kind in ("size", "non_finite", "range", "contract"):
        if re.search(rf"{kind}: 0\b", env_text):
            fail(f"env counted no '{kind}' rejections:\n{env_text}")
    print(f"service_test: OK rogue: env rejected {env_rej}, learner {learner_rej}, short agent {agent_rej}; "
          f"metrics identical to the clean run (rogue sent {sent})")


def case_inproc_equivalence(args):
    lf = os.path.join(args.workdir, "equiv.yaml")
    write_launch(lf, 41, args.domain, episodes=3, short_policy="model_based")
    rd = os.path.join(args.workdir, "equiv_dds")
    run_launch(args, lf, rd)
    ref = os.path.join(args.workdir, "equiv_inproc")
    shutil.rmtree(ref, ignore_errors=True)
    res = subprocess.run([args.inproc, "--config", lf, "--run-dir", ref], capture_output=True, text=True, timeout=120)
    if res.returncode != 0:
        fail(f"airs_inproc failed: {res.stderr}")
    for fa, fb in zip(metrics(rd, 0), metrics(ref, 0)):
        if not filecmp.cmp(fa, fb, shallow=False):
            fail(f"DDS run and in-process loop differ: {fa} vs {fb}")
    print("service_test: OK the DDS lockstep run equals the in-process loop byte for byte")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("case")
    p.add_argument("--launch", required=True)
    p.add_argument("--rogue", required=True)
    p.add_argument("--inproc", default="")
    p.add_argument("--profiles", required=True)
    p.add_argument("--workdir", required=True)
    p.add_argument("--domain", type=int, required=True)
    args = p.parse_args()
    os.makedirs(args.workdir, exist_ok=True)
    # Profiles next to the launch files, where nodes look for them.
    shutil.copy(args.profiles, os.path.join(args.workdir, "dds_profiles.xml"))
    args.profiles = os.path.join(args.workdir, "dds_profiles.xml")
    {"lockstep_determinism": case_lockstep_determinism, "async_actors": case_async_actors,
     "rogue": case_rogue, "inproc_equivalence": case_inproc_equivalence}[args.case](args)


if __name__ == "__main__":
    main()
