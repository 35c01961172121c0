#!/usr/bin/env python3
"""System tests of learning through the DDS nodes (airs_launch, learned agents).

usage: learning_test.py CASE --launch BIN --profiles XML --workdir DIR --domain N [--update-impl IMPL]
                        [--participant-profile NAME] [--rogue BIN]

CASE is one of
  determinism  lockstep training twice with one seed gives byte-identical metrics, a
               different seed differs, and every action after the exploration phase was
               taken with the weights of exactly the transitions before it
  resume       a run stopped after some episodes and resumed (airs_launch --resume) gives
               byte-identical metrics to an uninterrupted run of the same length
  refuse       airs_launch --resume refuses what is not the same run or not intact (another seed,
               bandwidth, exploration_states, --mode, --actors; an edited checkpoint manifest,
               a flipped byte in learner.ckpt or the VAE state store, a truncated metrics file):
               exit 2, one line naming the key or file, the run directory byte-identical; a
               second launcher cannot enter a run directory in use; the intact run resumes
  publish      with learning.publish_every: 7, lockstep training twice with one seed, the
               second run stopped after 3 episodes and resumed, and taking samples in on
               the listeners' threads (the first: learner.ingest queue), gives byte-identical metrics,
               and every action after the exploration phase was taken with the newest weights
               published (after every 7th transition and each episode's last) up to its step
  lag          with learning.policy_lag: 1, lockstep training twice with one seed, the second
               run stopped after 3 episodes and resumed (the restarted learner publishes the
               lagging versions again), gives byte-identical metrics, different from the same
               seed's run with lag 0; every action after the exploration phase was taken with
               the weights of exactly the transitions up to the one before the previous step
               (version t - 1), the one state after it explored
  bad_weights  a rogue participant answers every weights sample the learner publishes with three
               the agents must refuse (zeroed tensors labelled airs-mlp/1 on the sample, zeroed
               tensors whose blob metadata names airs-policy/9, a truncated blob; each with a
               correct CRC-32, rogue_publisher --weights): both agents count and log the
               refusals, keep the learner's weights, and the run's metrics equal a clean run's
  learns       on a reduced scenario (K=2, N_A=16, N_D=64), DDADSO and the Random AIRS scheme
               (random AIRS position and phases, TD3 on the ratios) trained through the nodes
               each more than double the utility of their exploration phase (uniform random
               actions), for two seeds; the DDADSO - Random AIRS difference is printed

--update-impl sets learning.update_impl in every run (determinism_manual: the
determinism case with the hand-written TD3 update, run by separate processes,
so at other heap and library addresses). --participant-profile makes another
participant profile the default (determinism_shm: the determinism case over
the opt-in shared-memory profile).
"""
import argparse
import csv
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
  actors: 1
  mode: lockstep
  episodes: {episodes}
  start_timeout_s: 60
  nodes:
    - {{name: env_node, per_actor: true}}
    - {{name: short_agent_node, per_actor: true}}
    - {{name: long_agent_node, per_actor: true}}
    - {{name: learner, per_actor: false}}
env_node: {{mode: lockstep, episodes: {episodes}, action_timeout_s: 60, start_timeout_s: 60, require_learner: true}}
short_agent_node: {{policy: learned, phases: random}}
long_agent_node: {{policy: {long_policy}}}
learner: {{checkpoint_every_episodes: 1, checkpoint_min_interval_s: 0}}
learning:
  learn_phases: {learn_phases}
  exploration_states: {exploration}
  long_warmup_transitions: 8
  vae: {{epochs: 3}}
  td3: {{actor_hidden: [32, 32], critic_hidden: [32, 32], batch_size: 16, actor_lr: {actor_lr}, critic_lr: {critic_lr}}}
  dqn: {{hidden: [32, 32], batch_size: 16, epsilon: {{kind: linear, start: 1.0, end: 0.05, steps: {eps_steps}}}}}
"""

PER_EPISODE = 20  # 4 long intervals of 5 short ones
UPDATE_IMPL = ""  # learning.update_impl of every launch file (--update-impl); empty: the default
BLOCKED = float(os.environ.get("AIRS_TEST_BLOCKED_DB", "0"))


def fail(msg):
    print("learning_test: FAIL: " + msg)
    sys.exit(1)


def write_launch(path, seed, domain, episodes, exploration=40, long_policy="learned", learn_phases="true", blocked=0,
                 actor_lr=1e-4, critic_lr=2e-5, eps_steps=40, m=4, policy_lag=None, publish_every=None, ingest=None):
    launch = LAUNCH.format(domain=domain, episodes=episodes, exploration=exploration, long_policy=long_policy,
                           learn_phases=learn_phases, actor_lr=actor_lr, critic_lr=critic_lr, eps_steps=eps_steps)
    if ingest is not None:
        launch = launch.replace("checkpoint_min_interval_s: 0}", f"checkpoint_min_interval_s: 0, ingest: {ingest}}}")
        assert f"ingest: {ingest}" in launch
    with open(path, "w") as f:
        f.write(small_scenario(seed, m, radio=f"    extra_loss_db: {{US: {blocked}, UD: 0, DS: 0, UA: 0, AS: 0}}\n"))
        f.write(launch)
        if UPDATE_IMPL:  # the last section is learning:
            f.write(f"  update_impl: {UPDATE_IMPL}\n")
        if policy_lag is not None:
            f.write(f"  policy_lag: {policy_lag}\n")
        if publish_every is not None:
            f.write(f"  publish_every: {publish_every}\n")


def check_ledgers(run_dirs, transitions):
    """Each run's learner took every short transition once: none missing, none twice."""
    for run in run_dirs:
        summary = open(os.path.join(run, "learner_summary.yaml")).read()
        if f"short_transitions: {transitions}\n" not in summary or "duplicates: 0," not in summary or \
                "missing: 0}" not in summary:
            fail(f"{run}: learner ledger or counts wrong\n{summary}")


def run_launch(args, launch_file, run_dir, extra=(), fresh=True, timeout=600):
    return systest.run_launch(args.launch, launch_file, run_dir, fail, extra, fresh, timeout)


def metrics(run_dir):
    return [os.path.join(run_dir, "metrics", f"{kind}_actor0.csv") for kind in ("steps", "episodes")]


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def case_determinism(args):
    episodes, exploration = 4, 40
    runs = []
    for tag, seed in (("a", 5), ("b", 5), ("c", 6)):
        lf = os.path.join(args.workdir, f"det_{tag}.yaml")
        write_launch(lf, seed, args.domain, episodes, exploration)
        rd = os.path.join(args.workdir, f"det_{tag}")
        run_launch(args, lf, rd)
        runs.append(rd)
    for fa, fb in zip(metrics(runs[0]), metrics(runs[1])):
        if not filecmp.cmp(fa, fb, shallow=False):
            fail(f"same seed, different metrics: {fa} vs {fb}")
    if filecmp.cmp(metrics(runs[0])[0], metrics(runs[2])[0], shallow=False):
        fail("different seeds gave identical step metrics")
    steps = rows(metrics(runs[0])[0])
    if len(steps) != episodes * PER_EPISODE:
        fail(f"expected {episodes * PER_EPISODE} step rows, got {len(steps)}")
    # Lockstep: step t acts with the weights of transitions 0 .. t-1 (version t)
    # once exploration is over, and explores (version 0) before.
    for t, r in enumerate(steps):
        want = t if t >= exploration else 0
        if int(r["policy_version"]) != want:
            fail(f"step {t}: policy_version {r['policy_version']}, expected {want}")
    summary = open(os.path.join(runs[0], "learner_summary.yaml")).read()
    for key, want in (("short_transitions", episodes * PER_EPISODE), ("long_transitions", episodes * 4)):
        if f"{key}: {want}\n" not in summary:
            fail(f"learner_summary.yaml: expected {key}: {want}\n{summary}")
    if "encoder_trained: true" not in summary:
        fail("the VAE was not pre-trained")
    print(f"learning_test: OK determinism ({len(steps)} steps byte-identical for seed 5, different for seed 6; "
          f"versions follow the lockstep schedule)")


def case_bad_weights(args):
    if not args.rogue:
        fail("bad_weights needs --rogue (rogue_publisher)")
    episodes, exploration = 3, 40
    lf = os.path.join(args.workdir, "bad_weights.yaml")
    write_launch(lf, 9, args.domain, episodes, exploration)
    clean = os.path.join(args.workdir, "bad_weights_clean")
    run_launch(args, lf, clean)
    attacked = os.path.join(args.workdir, "bad_weights_attacked")
    shutil.rmtree(attacked, ignore_errors=True)
    env = dict(os.environ, SKIP_DEFAULT_XML="1")
    rogue = subprocess.Popen([args.rogue, "--weights", "--domain", str(args.domain), "--run-id", "0",
                              "--profiles", os.path.join(args.workdir, "dds_profiles.xml"), "--seconds", "300"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        run_launch(args, lf, attacked, fresh=False)
    finally:
        rogue.terminate()
        r_out, r_err = rogue.communicate(timeout=30)
    sent = dict(line.split() for line in r_out.split("\n") if line.strip())
    if any(int(sent.get(k, 0)) == 0 for k in ("genuine", "sample_label", "blob_label", "malformed")):
        fail(f"the rogue did not answer the learner's weights with every kind: {sent}\n{r_err[-2000:]}")
    for fa, fb in zip(metrics(clean), metrics(attacked)):
        if not filecmp.cmp(fa, fb, shallow=False):
            fail(f"refused weights changed the run: {fa} vs {fb}")
    steps = rows(metrics(attacked)[0])
    if len(steps) != episodes * PER_EPISODE or int(steps[-1]["policy_version"]) != episodes * PER_EPISODE - 1:
        fail(f"the attacked run did not go on to its end with the learner's weights ({len(steps)} steps)")
    refused = {}
    for node in ("short_agent", "long_agent"):
        summary = open(os.path.join(attacked, f"{node}_0_summary.yaml")).read()
        found = re.search(r"rejected_by_kind: \{[^}]*range: (\d+)", summary)
        refused[node] = int(found.group(1)) if found else 0
        log = open(os.path.join(attacked, "logs", f"{node}_0.log")).read()
        if refused[node] < 3 or "dropped a sample on airs/policy_weights (range)" not in log:
            fail(f"{node}: refused weights not counted or not logged\n{summary}")
    # The short agent receives the rogue's answers to the encoder and every
    # actor version, the long agent to every DQN version: at least the
    # sample-label ones are refused (and counted) by each.
    print(f"learning_test: OK bad_weights (rogue sent {sent}; refused: {refused}; "
          f"{len(steps)} steps byte-identical to the clean run)")


def case_slow_pretrain(args):
    # The encoder's pre-training outlasts env_node.action_timeout_s (1 s): the
    # states that wait for it have training_timeout_s, so the run goes on.
    episodes, exploration = 12, 200
    lf = os.path.join(args.workdir, "slow_pretrain.yaml")
    write_launch(lf, 7, args.domain, episodes, exploration)
    text = open(lf).read().replace("action_timeout_s: 60", "action_timeout_s: 1").replace("epochs: 3", "epochs: 600")
    open(lf, "w").write(text)
    rd = os.path.join(args.workdir, "slow_pretrain")
    run_launch(args, lf, rd)
    found = re.search(r"^  vae_pretrain_s: ([0-9.eE+-]+)$", open(os.path.join(rd, "learner_summary.yaml")).read(), re.M)
    if not found:
        fail("learner_summary.yaml has no vae_pretrain_s")
    pretrain_s = float(found.group(1))
    if pretrain_s <= 1.0:
        fail(f"pre-training took {pretrain_s:.2f} s, not longer than action_timeout_s: the case tests nothing")
    steps = rows(metrics(rd)[0])
    if len(steps) != episodes * PER_EPISODE:
        fail(f"expected {episodes * PER_EPISODE} step rows, got {len(steps)}")
    print(f"learning_test: OK slow_pretrain (pre-training {pretrain_s:.1f} s against action_timeout_s 1 s; "
          f"{len(steps)} steps)")


def case_lag(args):
    # Resumed after episode 3 (step 60): its first states ask for versions
    # 59 (short) and 11 (long) that only the restarted learner's history has.
    episodes, exploration, first = 4, 40, 3
    runs = {}
    for tag, lag in (("a", 1), ("zero", 0)):
        lf = os.path.join(args.workdir, f"lag_{tag}.yaml")
        write_launch(lf, 5, args.domain, episodes, exploration, policy_lag=lag)
        rd = os.path.join(args.workdir, f"lag_{tag}")
        run_launch(args, lf, rd)
        runs[tag] = rd
    split = os.path.join(args.workdir, "lag_split")
    lf = os.path.join(args.workdir, "lag_a.yaml")
    run_launch(args, lf, split, extra=("--episodes", str(first)))
    run_launch(args, lf, split, extra=("--episodes", str(episodes), "--resume"), fresh=False)
    # The split run is a second run of the same seed (other processes) and a resumed one.
    for fa, fb in zip(metrics(runs["a"]), metrics(split)):
        if not filecmp.cmp(fa, fb, shallow=False):
            fail(f"policy_lag 1, same seed, different metrics (the second run stopped and resumed): {fa} vs {fb}")
    if filecmp.cmp(metrics(runs["a"])[0], metrics(runs["zero"])[0], shallow=False):
        fail("policy_lag 1 and 0 gave identical step metrics")
    steps = rows(metrics(runs["a"])[0])
    if len(steps) != episodes * PER_EPISODE:
        fail(f"expected {episodes * PER_EPISODE} step rows, got {len(steps)}")
    # Step t acts with the weights of transitions 0 .. t-2 (version t - 1) once
    # those exist, and explores (version 0) before: one state more than lag 0.
    for t, r in enumerate(steps):
        want = t - 1 if t - 1 >= exploration else 0
        if int(r["policy_version"]) != want:
            fail(f"policy_lag 1, step {t}: policy_version {r['policy_version']}, expected {want}")
    check_ledgers((runs["a"], split), episodes * PER_EPISODE)
    print(f"learning_test: OK lag ({len(steps)} steps with policy_lag 1 byte-identical in a second run, stopped and resumed, "
          f"different from lag 0; versions follow the lagged schedule)")


def case_publish(args):
    # learning.publish_every 7 with episodes of 20 steps (4 long intervals):
    # short actor versions 40 (after pre-training), 42, 49, 56, 60, 63, 70, 77,
    # 80; the resumed run starts at step 60 and long step 12, which only the
    # episode rule publishes.
    # The whole run takes samples in through the queue, the stopped and
    # resumed one on the listeners' threads (learner.ingest): the metrics must
    # not tell them apart.
    episodes, exploration, first, every = 4, 40, 3, 7
    lf = os.path.join(args.workdir, "publish.yaml")
    write_launch(lf, 5, args.domain, episodes, exploration, publish_every=every, ingest="queue")
    whole = os.path.join(args.workdir, "publish_whole")
    run_launch(args, lf, whole)
    lf = os.path.join(args.workdir, "publish_listener.yaml")
    write_launch(lf, 5, args.domain, episodes, exploration, publish_every=every, ingest="listener")
    split = os.path.join(args.workdir, "publish_split")
    run_launch(args, lf, split, extra=("--episodes", str(first)))
    run_launch(args, lf, split, extra=("--episodes", str(episodes), "--resume"), fresh=False)
    for fa, fb in zip(metrics(whole), metrics(split)):
        if not filecmp.cmp(fa, fb, shallow=False):
            fail(f"publish_every {every}, same seed, different metrics (the second run stopped and resumed): {fa} vs {fb}")
    steps = rows(metrics(whole)[0])
    if len(steps) != episodes * PER_EPISODE:
        fail(f"expected {episodes * PER_EPISODE} step rows, got {len(steps)}")
    published = [exploration] + [c for c in range(exploration + 1, episodes * PER_EPISODE + 1)
                                 if c % every == 0 or c % PER_EPISODE == 0]
    for t, r in enumerate(steps):
        want = max([v for v in published if v <= t], default=0)
        if int(r["policy_version"]) != want:
            fail(f"publish_every {every}, step {t}: policy_version {r['policy_version']}, expected {want}")
    check_ledgers((whole, split), episodes * PER_EPISODE)
    print(f"learning_test: OK publish ({len(steps)} steps with publish_every {every} byte-identical in a second run, "
          f"stopped and resumed; versions follow the schedule of every {every}th transition and each episode's last)")


def case_resume(args):
    total, first = 5, 2
    lf = os.path.join(args.workdir, "resume.yaml")
    write_launch(lf, 9, args.domain, total, exploration=30)
    whole = os.path.join(args.workdir, "whole")
    run_launch(args, lf, whole)
    split = os.path.join(args.workdir, "split")
    run_launch(args, lf, split, extra=("--episodes", str(first)))
    ckpt = os.path.join(split, "checkpoints", "learner.yaml")
    if f"episodes_done: {first}" not in open(ckpt).read():
        fail(f"{ckpt} does not hold {first} episodes")
    run_launch(args, lf, split, extra=("--episodes", str(total), "--resume"), fresh=False)
    for fa, fb in zip(metrics(whole), metrics(split)):
        if not filecmp.cmp(fa, fb, shallow=False):
            fail(f"resumed run differs from the uninterrupted one: {fa} vs {fb}")
    check_ledgers((whole, split), total * PER_EPISODE)
    n = len(rows(metrics(whole)[0]))
    print(f"learning_test: OK resume ({first} + {total - first} episodes = {n} steps, byte-identical to an "
          f"uninterrupted run; no transition lost or counted twice)")


def snapshot(run_dir):
    """Every file of the run directory with its bytes, and every directory."""
    out = {}
    for root, dirs, files in os.walk(run_dir):
        for d in dirs:
            out[os.path.relpath(os.path.join(root, d), run_dir) + "/"] = None
        for f in files:
            path = os.path.join(root, f)
            with open(path, "rb") as fh:
                out[os.path.relpath(path, run_dir)] = fh.read()
    return out


def lock_held(run_dir):
    import fcntl
    fd = os.open(run_dir, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        fcntl.flock(fd, fcntl.LOCK_UN)
        return False
    except BlockingIOError:
        return True
    finally:
        os.close(fd)


def case_refuse(args):
    total, first = 4, 2
    lf = os.path.join(args.workdir, "refuse.yaml")
    write_launch(lf, 9, args.domain, total, exploration=30)
    rd = os.path.join(args.workdir, "refuse")
    run_launch(args, lf, rd, extra=("--episodes", str(first)))

    def variant(name, text_from, text_to):
        path = os.path.join(args.workdir, f"refuse_{name}.yaml")
        text = open(lf).read()
        if text_from not in text:
            fail(f"the launch file has no '{text_from}'")
        with open(path, "w") as f:
            f.write(text.replace(text_from, text_to))
        return path

    def edit(rel, change):
        def apply():
            path = os.path.join(rd, rel)
            with open(path, "rb") as f:
                data = f.read()
            with open(path, "wb") as f:
                f.write(change(data))
        return apply

    def flip(data, at):
        at = at % len(data)
        return data[:at] + bytes([data[at] ^ 0x10]) + data[at + 1:]

    # (what, launch file, extra arguments, change to the run directory, expected line)
    cases = [
        ("another seed", variant("seed", "seed: 9", "seed: 10"), (), None,
         "differs from the run's at scenario.seed (9 in the run, 10 now)"),
        ("another bandwidth", variant("bw", "  radio:\n", "  radio:\n    bandwidth_hz: 1.0e6\n"), (), None,
         "differs from the run's at scenario.radio.bandwidth_hz (absent in the run, 1.0e6 now)"),
        ("another exploration_states", variant("expl", "exploration_states: 30", "exploration_states: 500"), (), None,
         "differs from the run's at learning.exploration_states (30 in the run, 500 now)"),
        ("--mode async", lf, ("--mode", "async"), None, "the run is lockstep, not async"),
        ("--actors 2", lf, ("--actors", "2"), None, "the run has 1 actor, not 2"),
        ("episodes_done edited", lf, (), edit("checkpoints/learner.yaml",
                                              lambda d: d.replace(b"episodes_done: 2", b"episodes_done: 1")),
         "learner.yaml: checksum mismatch"),
        ("a byte of learner.ckpt flipped", lf, (), edit("checkpoints/learner.ckpt", lambda d: flip(d, len(d) // 2)),
         "learner.ckpt: checksum mismatch"),
        ("a byte of the VAE state store flipped", lf, (), edit("learner/vae_states.f32", lambda d: flip(d, 1001)),
         "vae_states.f32: checksum mismatch"),
        ("the steps file cut", lf, (), edit("metrics/steps_actor0.csv",
                                            lambda d: b"".join(d.splitlines(keepends=True)[:-5])),
         "steps_actor0.csv: 35 complete rows, the checkpoint needs 40 (truncated)"),
        ("nothing left to run", lf, ("--episodes", str(first)), None,
         "the checkpoint already holds 2 episodes per actor (asked for 2"),
    ]
    env = dict(os.environ, SKIP_DEFAULT_XML="1")
    pristine = snapshot(rd)
    for what, launch_file, extra, change, expected in cases:
        if change:
            change()
        before = snapshot(rd)
        episodes = () if "--episodes" in extra else ("--episodes", str(total))
        cmd = [args.launch, launch_file, "--run-dir", rd, "--quiet", "--resume", *episodes, *extra]
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=120, env=env)
        errors = [line for line in res.stderr.splitlines() if "[error]" in line]
        if res.returncode != 2 or len(errors) != 1 or expected not in errors[0]:
            fail(f"{what}: expected exit 2 and one line with '{expected}', got exit {res.returncode}:\n{res.stderr}")
        if snapshot(rd) != before:
            fail(f"{what}: the refused resume changed the run directory")
        # Undo the change for the next case.
        for rel, data in pristine.items():
            if data is not None and before.get(rel) != data:
                with open(os.path.join(rd, rel), "wb") as f:
                    f.write(data)
        print(f"learning_test: refused {what}: {errors[0].split('] ', 3)[-1]}")
    if snapshot(rd) != pristine:
        fail("the run directory was not restored between the cases")

    # The intact run resumes; a second launcher meanwhile is kept out.
    cmd = [args.launch, lf, "--run-dir", rd, "--quiet", "--resume", "--episodes", str(total)]
    first_launcher = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        for _ in range(600):
            if lock_held(rd) or first_launcher.poll() is not None:
                break
            time.sleep(0.01)
        if first_launcher.poll() is not None:
            fail(f"the intact resume ended before the second launcher could try: {first_launcher.communicate()[1]}")
        second = subprocess.run(cmd, capture_output=True, text=True, timeout=60, env=env)
        if second.returncode != 2 or "is in use by another airs_launch" not in second.stderr:
            fail(f"a second launcher in the same run directory: exit {second.returncode}\n{second.stderr}")
        _, err = first_launcher.communicate(timeout=600)
    finally:
        if first_launcher.poll() is None:
            first_launcher.kill()
    if first_launcher.returncode != 0:
        fail(f"the intact run did not resume (exit {first_launcher.returncode}):\n{err[-3000:]}")
    n = len(rows(metrics(rd)[0]))
    summary = open(os.path.join(rd, "learner_summary.yaml")).read()
    if n != total * PER_EPISODE or "duplicates: 0," not in summary or "missing: 0}" not in summary:
        fail(f"the resumed run has {n} step rows (expected {total * PER_EPISODE}) or a wrong ledger\n{summary}")
    print(f"learning_test: OK {len(cases)} kinds of resume refused (exit 2, the run directory byte-identical), "
          f"a second launcher kept out, the intact run resumed to {n} steps")


def mean_last(run_dir, column, last):
    eps = rows(metrics(run_dir)[1])
    vals = [float(r[column]) for r in eps[-last:]]
    return sum(vals) / len(vals)


def case_learns(args):
    episodes, last, first = 60, 15, 10
    for seed in (21, 22):
        out = {}
        for scheme, long_policy, learn_phases in (("ddadso", "learned", "true"), ("random_airs", "random", "false")):
            lf = os.path.join(args.workdir, f"{scheme}_{seed}.yaml")
            write_launch(lf, seed, args.domain, episodes, exploration=first * PER_EPISODE, long_policy=long_policy,
                         learn_phases=learn_phases, blocked=BLOCKED, actor_lr=1e-3, critic_lr=1e-3, eps_steps=120, m=12)
            rd = os.path.join(args.workdir, f"{scheme}_{seed}")
            run_launch(args, lf, rd)
            eps = rows(metrics(rd)[1])
            explored = sum(float(r["mean_sum_utility"]) for r in eps[:first]) / first
            out[scheme] = (explored, mean_last(rd, "mean_sum_utility", last))
        (d0, d), (r0, r) = out["ddadso"], out["random_airs"]
        print(f"learning_test: seed {seed}: mean sum utility, first {first} episodes (uniform random actions) -> "
              f"last {last} of {episodes}: DDADSO {d0:.4g} -> {d:.4g} bit/J, Random AIRS {r0:.4g} -> {r:.4g} bit/J; "
              f"DDADSO vs Random AIRS {100.0 * (d / r - 1.0):+.1f}%")
        if not d > 2.0 * d0:
            fail(f"seed {seed}: DDADSO did not learn: {d:.4g} bit/J after training vs {d0:.4g} exploring")
        if not r > 2.0 * r0:
            fail(f"seed {seed}: Random AIRS's TD3 did not learn: {r:.4g} bit/J after training vs {r0:.4g} exploring")
    print("learning_test: OK both schemes more than double their exploration utility for both seeds")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("case", choices=["determinism", "slow_pretrain", "lag", "publish", "resume", "refuse", "learns",
                                    "bad_weights"])
    ap.add_argument("--launch", required=True)
    ap.add_argument("--profiles", required=True)
    ap.add_argument("--workdir", required=True)
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--update-impl", default="", help="learning.update_impl for every run (default: the default)")
    ap.add_argument("--rogue", default="", help="rogue_publisher (bad_weights)")
    ap.add_argument("--participant-profile", default="",
                    help="make this participant profile of --profiles the default one (e.g. airs_participant_shm)")
    args = ap.parse_args()
    global UPDATE_IMPL
    UPDATE_IMPL = args.update_impl
    os.makedirs(args.workdir, exist_ok=True)
    text = open(args.profiles).read()
    if args.participant_profile:
        mark = ' is_default_profile="true"'
        tag = f'<participant profile_name="{args.participant_profile}">'
        if text.count(mark) != 1 or tag not in text:
            fail(f"{args.profiles}: no single default participant profile, or no {args.participant_profile}")
        text = text.replace(mark, "").replace(tag, tag[:-1] + mark + ">")
    with open(os.path.join(args.workdir, "dds_profiles.xml"), "w") as f:
        f.write(text)
    {"determinism": case_determinism, "slow_pretrain": case_slow_pretrain,
     "lag": case_lag, "publish": case_publish, "resume": case_resume, "refuse": case_refuse, "learns": case_learns,
     "bad_weights": case_bad_weights}[args.case](args)


if __name__ == "__main__":
    main()
