#!/usr/bin/env python3
"""Agents killed again and again during a lockstep training run always come back.

usage: agent_kills_test.py --launch BIN --profiles XML --workdir DIR --domain N
                           [--runs R] [--kills K] [--seed S]

The launch file is the learning tests' (K = 2, M = 4, N_A = 16, 20 short
intervals per episode, TD3 and DQN training after 40 exploration steps) with
`restart: on-failure`. One run goes uninterrupted; then R runs each send SIGKILL
K times, to the short and the long agent in turn, at a random moment of a
random episode after exploration (each kill once the previous incarnation is
back and the run has moved on). Every run must complete with metrics
byte-identical to the uninterrupted one, each killed agent restarted exactly
as often as it was killed, the learner's ledger holding every transition
once, and no shared-memory file of the run left in /dev/shm.

A restarted agent used to take the dead one's shared-memory port numbers and
then never hear some peers (Fast DDS 2.9 resets a dead port without telling
the peers that still write to it): about 3 kills in 30 ended in a failed run.
Later, in CI, a restarted agent waited 60 s for weights: a writer had made the
live agent's shared-memory port anew while the agent listened on the old one
(at will with a 512 KiB segment). The default profile has no shared memory
since; the run logs' tails are printed with a failure, and the left-over check
counts only this test's domain (ctest runs two tests at once).
"""
import argparse
import fcntl
import os
import random
import shutil
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import learning_test  # noqa: E402
from faults_test import differs_or_miscounted, episodes_done, node_pid, restarts_of  # noqa: E402

EXPLORATION = 40
AGENTS = ("short_agent_node", "long_agent_node")
SHM_DIR = "/dev/shm"


def fail(msg):
    print("agent_kills_test: FAIL: " + msg, flush=True)
    sys.exit(1)


def write_launch(path, domain, episodes, kills):
    learning_test.write_launch(path, 17, domain, episodes, exploration=EXPLORATION)
    text = open(path).read()
    text = text.replace("  actors: 1\n", f"  actors: 1\n  restart: on-failure\n  max_restarts: {kills}\n"
                        "  stop_timeout_s: 20\n", 1)
    with open(path, "w") as f:
        f.write(text)


def steps_done(run_dir):
    """Steps whose outcome env_node has written (its steps CSV; flushed at least at each episode end)."""
    try:
        with open(os.path.join(run_dir, "metrics", "steps_actor0.csv")) as f:
            return max(0, sum(1 for _ in f) - 1)
    except OSError:
        return 0


def held(path):
    """Someone holds a lock on PATH (a Fast DDS lock file of a live participant)."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return False
    except OSError:
        return True
    finally:
        os.close(fd)


def port_of(name):
    """The port number of a Fast DDS port file name (fastrtps_port<N>, its _el/_sl lock, sem.<...>_mutex), or None."""
    base = name[len("sem."):] if name.startswith("sem.") else name
    if not base.startswith("fastrtps_port"):
        return None
    digits = base[len("fastrtps_port"):].split("_", 1)[0]
    return int(digits) if digits.isdigit() else None


def left_over_shm(before, domain, settle_s=3.0):
    """Fast DDS files in /dev/shm that appeared since `before` and belong to no live participant: a segment
    or port whose lock (<name>_el, or <name>_sl for a shared port) nobody holds, with its lock files and
    named mutex (sem.<name>_mutex), and data-sharing segments of writers whose process is gone (no running
    process has the low 16 bits of the pid their GUID holds). Ports of other domains are other tests' (ctest
    runs two at once); a segment or data-sharing file has no domain in its name, so one counts only if it is
    still there after `settle_s`: another run's launcher removes its dead nodes' files within milliseconds."""
    lo = 7400 + 250 * domain  # Fast DDS's default port mapping: 250 ports per domain
    deadline = time.time() + settle_s
    while True:
        left = []
        live16 = {int(p) & 0xFFFF for p in os.listdir("/proc") if p.isdigit()}
        for name in sorted(set(os.listdir(SHM_DIR)) - before):
            port = port_of(name)
            if port is not None and not lo <= port < lo + 250:
                continue
            if name.startswith("fast_datasharing_"):
                # A writer's data-sharing segment: its GUID prefix holds the low 16 bits of its process id.
                b = name[len("fast_datasharing_"):].split("_", 1)[0].split(".")
                if len(b) == 12 and (int(b[4], 16) | int(b[5], 16) << 8) not in live16:
                    left.append(name)
                continue
            base = name[len("sem."):] if name.startswith("sem.") else name
            if not base.startswith("fastrtps_"):
                continue
            for suffix in ("_mutex", "_el", "_sl"):
                if base.endswith(suffix):
                    base = base[:-len(suffix)]
                    break
            if not any(held(os.path.join(SHM_DIR, base + s)) for s in ("_el", "_sl")):
                left.append(name)
        if all(port_of(n) is not None for n in left) or time.time() > deadline:
            return left
        time.sleep(0.1)


def node_logs(run_dir, lines=12):
    """The last LINES lines of every node's log in RUN_DIR, and the node summaries: what a failed run waited for."""
    out = []
    logs = os.path.join(run_dir, "logs")
    for name in sorted(os.listdir(logs)) if os.path.isdir(logs) else []:
        with open(os.path.join(logs, name), errors="replace") as f:
            tail = f.read().splitlines()[-lines:]
        out.append(f"--- {name} (last {len(tail)} lines)\n" + "\n".join(tail))
    return "\n".join(out)


def killed_run(args, lf, run_dir, kills, episodes, rng, log_path):
    """Runs LF into RUN_DIR and kills the agents KILLS times; returns [(agent, episode, step at kill), ...]."""
    shutil.rmtree(run_dir, ignore_errors=True)
    env = dict(os.environ, SKIP_DEFAULT_XML="1")
    log = open(log_path, "w")
    launcher = subprocess.Popen([args.launch, lf, "--run-dir", run_dir, "--quiet"], env=env, stdout=log,
                                stderr=subprocess.STDOUT)
    first = EXPLORATION // learning_test.PER_EPISODE  # the first episode with TD3 acting
    # One kill per chosen episode, in order, the agents in turn.
    at_episodes = sorted(rng.sample(range(first, episodes - 1), kills))
    done = []
    try:
        previous = {}
        for n, episode in enumerate(at_episodes):
            agent = AGENTS[n % 2]
            deadline = time.time() + 120
            # The episode has begun, and the agent is a live incarnation other than one killed before.
            while True:
                if launcher.poll() is not None:
                    fail(f"the run ended (exit {launcher.returncode}) before kill {n + 1} of {kills}:\n"
                         f"{open(log_path).read()[-3000:]}")
                if time.time() > deadline:
                    fail(f"kill {n + 1}: no progress to episode {episode} with a live {agent} within 120 s:\n"
                         f"{open(log_path).read()[-3000:]}")
                pid = node_pid(agent, run_dir)
                if episodes_done(run_dir) >= episode and pid is not None and pid != previous.get(agent):
                    break
                time.sleep(0.005)
            time.sleep(rng.uniform(0.0, 0.08))  # a random step of that episode
            step = steps_done(run_dir)
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                fail(f"kill {n + 1}: {agent} (pid {pid}) was gone before the kill")
            previous[agent] = pid
            done.append((agent, episode, step))
        rc = launcher.wait(timeout=600)
    except subprocess.TimeoutExpired:
        launcher.kill()
        fail(f"the launcher did not finish within 600 s:\n{open(log_path).read()[-3000:]}")
    finally:
        if launcher.poll() is None:
            launcher.kill()
            launcher.wait()
        log.close()
    if rc != 0:
        fail(f"airs_launch exited {rc} after {len(done)} kills {done}:\n{open(log_path).read()[-4000:]}\n"
             f"{node_logs(run_dir)}")
    return done


def check_run(run_dir, whole, done, episodes):
    report = open(os.path.join(run_dir, "run.yaml")).read()
    if "status: ok" not in report:
        fail(f"{run_dir}/run.yaml does not say ok\n{report}")
    restarted = restarts_of(report)
    for name, count in restarted.items():
        want = sum(1 for agent, _, _ in done if agent == name)
        if count != want:
            fail(f"{run_dir}: {name} restarted {count} times, killed {want} times: {restarted}")
    wrong = differs_or_miscounted(whole, run_dir, episodes)
    if wrong:
        fail(f"{run_dir} ({len(done)} kills): {wrong}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--launch", required=True)
    ap.add_argument("--profiles", required=True)
    ap.add_argument("--workdir", required=True)
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--runs", type=int, default=2)
    ap.add_argument("--kills", type=int, default=20, help="kills per run, alternating between the two agents")
    ap.add_argument("--seed", type=int, default=None, help="of the kill schedule (default: drawn, and printed)")
    args = ap.parse_args()
    seed = args.seed if args.seed is not None else random.SystemRandom().randrange(1 << 30)
    print(f"agent_kills_test: kill schedule seed {seed} (--seed {seed} repeats it)", flush=True)
    rng = random.Random(seed)
    episodes = EXPLORATION // learning_test.PER_EPISODE + args.kills + 2
    shutil.rmtree(args.workdir, ignore_errors=True)
    os.makedirs(args.workdir)
    shutil.copy(args.profiles, os.path.join(args.workdir, "dds_profiles.xml"))
    lf = os.path.join(args.workdir, "kills.yaml")
    write_launch(lf, args.domain, episodes, args.kills)

    whole = os.path.join(args.workdir, "whole")
    t0 = time.time()
    learning_test.run_launch(args, lf, whole)
    whole_s = time.time() - t0
    per_agent = {a: 0 for a in AGENTS}
    for r in range(args.runs):
        before = set(os.listdir(SHM_DIR))
        run_dir = os.path.join(args.workdir, f"killed_{r}")
        t0 = time.time()
        done = killed_run(args, lf, run_dir, args.kills, episodes, rng, os.path.join(args.workdir, f"killed_{r}.log"))
        check_run(run_dir, whole, done, episodes)
        left = left_over_shm(before, args.domain)
        if left:
            fail(f"{run_dir}: {len(left)} shared-memory files of dead participants left in {SHM_DIR}: {left[:10]}")
        for agent, _, _ in done:
            per_agent[agent] += 1
        print(f"agent_kills_test: run {r + 1}: {len(done)} kills at (agent, episode, steps written) {done}; "
              f"completed in {time.time() - t0:.0f} s (uninterrupted: {whole_s:.0f} s), byte-identical, nothing left "
              f"in {SHM_DIR}", flush=True)
    print(f"agent_kills_test: OK {per_agent['short_agent_node']} kills of the short agent and "
          f"{per_agent['long_agent_node']} of the long agent over {args.runs} runs, every run byte-identical to the "
          f"uninterrupted one")


if __name__ == "__main__":
    main()
