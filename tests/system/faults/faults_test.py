#!/usr/bin/env python3
"""Crash recovery: kill -9 one node in the middle of a lockstep training run.

usage: faults_test.py NODE --launch BIN --profiles XML --workdir DIR --domain N [--hang-on-restart [HUNG]]
                     [--policy-lag L]

NODE is env_node, short_agent_node, long_agent_node or learner. The launch file
has `restart: on-failure`. The test runs it once uninterrupted, then again and
sends SIGKILL to NODE once the first episodes are done. It checks that

  * the launcher restarted the node (an agent alone; env_node or the learner
    with every other node, from the learner's checkpoint) and the run completed;
  * the metrics files are byte-identical to the uninterrupted run's;
  * the learner's ledger holds every transition once (by sequence number: none
    missing, none duplicated).

With --hang-on-restart HUNG (default NODE), HUNG's first restart hangs before
it ever reports (a wrapper execs `sleep` instead of the node, once): the
launcher must kill that silent incarnation after restart_heartbeat_timeout_s and start HUNG
once more, so HUNG restarts one time more than it otherwise would, and the
checks above still hold. HUNG other than NODE is the case of a node that does
not come up in the full restart after env_node or the learner died.

--policy-lag L sets learning.policy_lag (default: none, lag 0): the restarted
nodes must then find the L versions before the newest again (the learner's
checkpoint, the weights topic's history).
"""
import argparse
import filecmp
import os
import shutil
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import learning_test  # noqa: E402  (the launch file of the learning tests)

EPISODES = 8
KILL_AFTER_EPISODES = 3


def fail(msg):
    print("faults_test: FAIL: " + msg)
    sys.exit(1)


def write_launch(path, domain, policy_lag=None):
    learning_test.write_launch(path, 13, domain, EPISODES, exploration=40, policy_lag=policy_lag)
    text = open(path).read()
    text = text.replace("  actors: 1\n", "  actors: 1\n  restart: on-failure\n  max_restarts: 2\n  stop_timeout_s: 20\n", 1)
    with open(path, "w") as f:
        f.write(text)


HANG_WRAPPER = """#!/bin/sh
# Start 2 of the node hangs without a heartbeat; every other start is the node.
n=$(cat "{count}" 2>/dev/null || echo 0)
n=$((n + 1))
echo "$n" > "{count}"
[ "$n" = 2 ] && exec sleep 3600
exec "{real}" "$@"
"""
HANG_TIMEOUT_S = 10  # below env_node's action_timeout_s and start_timeout_s (60): the launcher acts first


def write_hanging_launch(path, source, node, workdir, launch_bin):
    """SOURCE with NODE run through a wrapper whose second start hangs."""
    build_root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(launch_bin))))  # BUILD/tools/launch/airs_launch
    real = os.path.join(build_root, node, node)
    if not os.access(real, os.X_OK):
        fail(f"no executable {real}")
    count = os.path.join(workdir, "starts.txt")
    if os.path.exists(count):
        os.remove(count)
    wrapper = os.path.join(workdir, "hang_once.sh")
    with open(wrapper, "w") as f:
        f.write(HANG_WRAPPER.format(count=count, real=real))
    os.chmod(wrapper, 0o755)
    text = open(source).read()
    entry = "{name: " + node + ", per_actor: " + ("false" if node == "learner" else "true") + "}"
    if entry not in text:
        fail(f"no node entry {entry} in {source}")
    text = text.replace(entry, entry[:-1] + ", exe: " + wrapper + "}")
    if "  actors: 1\n" not in text:
        fail(f"no launcher actors key in {source}")
    text = text.replace("  actors: 1\n", f"  actors: 1\n  restart_heartbeat_timeout_s: {HANG_TIMEOUT_S}\n", 1)
    with open(path, "w") as f:
        f.write(text)


def node_pid(node, run_dir):
    """The pid of NODE's process of the run in RUN_DIR (argv[0] ends in /NODE)."""
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            argv = open(f"/proc/{entry}/cmdline", "rb").read().split(b"\0")
        except OSError:
            continue
        argv = [a.decode(errors="replace") for a in argv if a]
        if argv and argv[0].endswith("/" + node) and run_dir in argv:
            return int(entry)
    return None


def restarts_of(report):
    """{node name: restarts} from the text of a run.yaml."""
    restarted = {}
    for block in report.split("\n  - ")[1:]:
        name = block.split("name: ", 1)[1].split("\n", 1)[0].strip()
        restarted[name] = int(block.split("restarts: ", 1)[1].split("\n", 1)[0])
    return restarted


def differs_or_miscounted(whole, run_dir, episodes):
    """What is wrong with RUN_DIR against the uninterrupted run WHOLE of EPISODES episodes: metrics not
    byte-identical, or a learner ledger that lost or doubled a transition; None if nothing."""
    for fa, fb in zip(learning_test.metrics(whole), learning_test.metrics(run_dir)):
        if not filecmp.cmp(fa, fb, shallow=False):
            return f"the metrics differ from the uninterrupted run's: {fa} vs {fb}"
    summary = open(os.path.join(run_dir, "learner_summary.yaml")).read()
    total = episodes * learning_test.PER_EPISODE
    if f"short_transitions: {total}\n" not in summary or "duplicates: 0," not in summary or "missing: 0}" not in summary:
        return f"learner ledger or counts wrong\n{summary}"
    return None


def episodes_done(run_dir):
    path = os.path.join(run_dir, "metrics", "episodes_actor0.csv")
    try:
        return max(0, len(open(path).read().splitlines()) - 1)
    except OSError:
        return 0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("node", choices=["env_node", "short_agent_node", "long_agent_node", "learner"])
    ap.add_argument("--launch", required=True)
    ap.add_argument("--profiles", required=True)
    ap.add_argument("--workdir", required=True)
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--hang-on-restart", nargs="?", const="", default=None, metavar="HUNG")
    ap.add_argument("--policy-lag", type=int, default=None, help="learning.policy_lag of the run")
    args = ap.parse_args()
    hung = (args.hang_on_restart or args.node) if args.hang_on_restart is not None else None
    os.makedirs(args.workdir, exist_ok=True)
    shutil.copy(args.profiles, os.path.join(args.workdir, "dds_profiles.xml"))
    lf = os.path.join(args.workdir, "faults.yaml")
    write_launch(lf, args.domain, args.policy_lag)

    whole = os.path.join(args.workdir, "whole")
    learning_test.run_launch(args, lf, whole)

    killed = os.path.join(args.workdir, "killed")
    shutil.rmtree(killed, ignore_errors=True)
    if hung:
        hanging = os.path.join(args.workdir, "faults_hang.yaml")
        write_hanging_launch(hanging, lf, hung, args.workdir, args.launch)
        lf = hanging
    env = dict(os.environ, SKIP_DEFAULT_XML="1")
    log = open(os.path.join(args.workdir, "killed_launch.log"), "w")
    launcher = subprocess.Popen([args.launch, lf, "--run-dir", killed, "--quiet"], env=env, stdout=log,
                                stderr=subprocess.STDOUT)
    deadline = time.time() + 300
    while episodes_done(killed) < KILL_AFTER_EPISODES:
        if launcher.poll() is not None:
            fail(f"the run ended (exit {launcher.returncode}) before {KILL_AFTER_EPISODES} episodes were done")
        if time.time() > deadline:
            launcher.kill()
            fail("no progress within 300 s")
        time.sleep(0.01)
    pid = node_pid(args.node, killed)
    if pid is None:
        launcher.kill()
        fail(f"no {args.node} process of {killed}")
    os.kill(pid, signal.SIGKILL)
    at = episodes_done(killed)
    try:
        rc = launcher.wait(timeout=600)
    except subprocess.TimeoutExpired:
        launcher.kill()
        fail("the launcher did not finish within 600 s of the kill")
    log.close()
    launch_log = open(os.path.join(args.workdir, "killed_launch.log")).read()
    if rc != 0:
        fail(f"airs_launch exited {rc} after {args.node} was killed\n{launch_log}")

    # run.yaml: the killed node restarted once; an agent alone.
    report = open(os.path.join(killed, "run.yaml")).read()
    if "status: ok" not in report:
        fail(f"run.yaml does not say ok\n{report}")
    restarted = restarts_of(report)
    if hung and "no heartbeat within" not in report:
        fail(f"run.yaml does not say that the silent restart was killed\n{report}")
    stateless = args.node.endswith("_agent_node")
    for name, count in restarted.items():
        want = (1 if (name == args.node or not stateless) else 0) + (1 if name == hung else 0)
        if count != want:
            fail(f"{name} restarted {count} times, expected {want} after {args.node} was killed: {restarted}")
    if "signal 9" not in report:
        fail(f"run.yaml does not record the SIGKILL\n{report}")

    wrong = differs_or_miscounted(whole, killed, EPISODES)
    if wrong:
        fail(f"after {args.node} was killed: {wrong}")
    total = EPISODES * learning_test.PER_EPISODE
    print(f"faults_test: OK {args.node} killed (SIGKILL) after {at} episodes; restarted "
          f"{'(' + hung + ' hung on its restart and was killed after ' + str(HANG_TIMEOUT_S) + ' s) ' if hung else ''}"
          f"{'alone' if stateless else 'with every node from the checkpoint'}; {total} transitions, none lost or "
          f"counted twice; metrics byte-identical to the uninterrupted run")


if __name__ == "__main__":
    main()
