#!/usr/bin/env python3
"""System tests of airs_launch (ctest label `system`).

    launch_test.py CASE --launcher BIN --fake FAKE_NODE --source SRC --build BUILD --domain N

Each case writes its launch files into a fresh temporary directory (removed
afterwards), runs the launcher on its own DDS domain and checks the exit
code, the messages, run.yaml and that no node process outlives the launcher.
Exit 0 pass, 1 fail, 77 skip. Standard library only.
"""
import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from systest import SKIP, Failure, check, processes_mentioning  # noqa: E402



def read_run_yaml(path):
    """The top-level scalars and the node entries of run.yaml (block style, as airs_launch writes it)."""
    top, nodes, section = {}, [], None
    with open(path) as f:
        for line in f:
            line = line.rstrip("\n")
            if not line or line.lstrip().startswith("#"):
                continue
            m = re.match(r"^(\w+):\s*(.*)$", line)
            if m:
                section = m.group(1)
                if m.group(2):
                    top[section] = m.group(2).strip("'\"")
                continue
            m = re.match(r"^\s*(-\s+)?(\w+):\s*(.*)$", line)
            if m and section == "nodes":
                if m.group(1):
                    nodes.append({})
                nodes[-1][m.group(2)] = m.group(3).strip("'\"")
            elif m and section == "total":
                top["total." + m.group(2)] = m.group(3)
    return top, nodes


def assert_no_leftovers(run_dir):
    left = processes_mentioning(run_dir)
    for pid, _ in left:
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass
    check(not left, f"processes left behind: {left}")


class Case:
    def __init__(self, args, tmp):
        self.a = args
        self.tmp = tmp
        self.profiles = os.path.join(args.source, "launch", "dds_profiles.xml")
        self.paper = os.path.join(args.source, "launch", "paper.yaml")

    def write(self, name, text):
        path = os.path.join(self.tmp, name)
        with open(path, "w") as f:
            f.write(text)
        return path

    def launch_file(self, nodes, launcher_extra="", sections="", clock=(4, 5), start_timeout=20):
        """A launch file on the paper's scenario with a short clock (J, I) and fake nodes."""
        entries = "\n".join("    - " + n for n in nodes)
        return self.write(
            "launch.yaml",
            f"""scenario_from: {self.paper}
scenario:
  clock: {{short_per_long: {clock[0]}, long_per_episode: {clock[1]}}}
launcher:
  domain: {self.a.domain}
  actors: 1
  episodes: 1
  start_timeout_s: {start_timeout}
  profiles: {self.profiles}
{launcher_extra}  nodes:
{entries}
env_node:
  episodes: 3
{sections}""",
        )

    def fake(self, name, role="peer", per_actor=True, extra=(), nice=None):
        args = ["--name", name, "--role", role, *extra]
        return (f"{{name: {name}, exe: {self.a.fake}, per_actor: {'true' if per_actor else 'false'}, "
                f"{'' if nice is None else f'nice: {nice}, '}args: [{', '.join(args)}]}}")

    def run(self, launch, *extra, timeout=60):
        cmd = [self.a.launcher, launch, *extra]
        t0 = time.monotonic()
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=timeout)
        dt = time.monotonic() - t0
        sys.stdout.write(f"$ {' '.join(cmd)}\n-> exit {p.returncode} after {dt:.1f} s\n{p.stdout}{p.stderr}\n")
        return p, dt


# ---------------------------------------------------------------------------
def case_help(c):
    p, _ = c.run("--help")
    check(p.returncode == 0, "--help must exit 0")
    for word in ("launcher:", "RUN_START", "RUN_STOP", "run.yaml", "--episodes", "--actors", "--domain", "--mode",
                 "--quiet", "per_actor", "scenario_from", "130"):
        check(word in p.stdout, f"--help does not mention {word}")


def case_bad_key(c):
    launch = c.launch_file([c.fake("env_node", "env")], launcher_extra="  domian: 3\n")
    p, _ = c.run(launch, "--run-dir", os.path.join(c.tmp, "run"))
    check(p.returncode == 2, "an unknown launcher key must exit 2")
    check("launcher.domian: unknown key" in p.stderr, "the error must name launcher.domian")
    errors = [l for l in p.stderr.splitlines() if "error" in l]
    check(len(errors) == 1, f"expected one error line, got {errors}")
    # An unknown key in a node entry and an unknown top-level section.
    launch = c.launch_file(["{name: env_node, per_actr: true}"])
    p, _ = c.run(launch, "--run-dir", os.path.join(c.tmp, "run2"))
    check(p.returncode == 2 and "launcher.nodes[0].per_actr: unknown key" in p.stderr, "node entry key not named")
    launch = c.launch_file([c.fake("env_node", "env")], sections="env_nod: {}\n")
    p, _ = c.run(launch, "--run-dir", os.path.join(c.tmp, "run3"))
    check(p.returncode == 2 and "env_nod: unknown section" in p.stderr, "unknown section not named")
    # A bad value in the scenario fails in the launcher, naming the key.
    launch = c.launch_file([c.fake("env_node", "env")], clock=(0, 5))
    p, _ = c.run(launch, "--run-dir", os.path.join(c.tmp, "run4"))
    check(p.returncode == 2 and "scenario.clock.short_per_long" in p.stderr, "bad scenario value not named")
    # Every section is parsed by its node's (or airs_physics's) parser before anything starts:
    # exit 2 naming the key, at once, and nothing left behind (no run directory).
    table = [  # (sections appended to the launch file, key path in the message)
        ("learning: {exploration_states: -1}\n", "learning.exploration_states"),
        ("short_agent_node: {policy: clever}\n", "short_agent_node.policy"),
        ("long_agent_node: {policy: learned, sed: 3}\n", "long_agent_node.sed"),
        ("learner: {checkpoint_every_episodes: -1}\n", "learner.checkpoint_every_episodes"),
        ("physics: {fig4: {dirs_elements: [1e8]}}\n", "physics.fig4.dirs_elements"),
        ("physics: {realisations: 1, realisations: 2}\n", "physics.realisations"),
        ("learning: {td3: {gamma: 2}}\n", "learning.td3.gamma"),
        ("learner: {nice_when_storing: 3, nice_when_storing: 4}\n", "learner.nice_when_storing"),
    ]
    for i, (sections, key) in enumerate(table):
        run = os.path.join(c.tmp, f"bad_section_{i}")
        p, dt = c.run(c.launch_file([c.fake("env_node", "env")], sections=sections), "--run-dir", run)
        check(p.returncode == 2 and key in p.stderr, f"{key}: expected exit 2 naming it, got {p.returncode}")
        check("bad conversion" not in p.stderr, "a yaml-cpp message reached the user")
        check(not os.path.exists(run), f"{key}: a refused launch file must leave no run directory")
        check(dt < 10, "a refused launch file must fail at once")
    # A null in the launcher section is no default, and a key given twice is no choice.
    p, _ = c.run(c.launch_file([c.fake("env_node", "env")], launcher_extra="  episodes: ~\n"), "--run-dir",
                 os.path.join(c.tmp, "run5"))
    check(p.returncode == 2 and "launcher.episodes" in p.stderr and "given twice" in p.stderr, "duplicate launcher key")
    text = open(c.launch_file([c.fake("env_node", "env")])).read().replace("  episodes: 1\n", "  episodes: ~\n")
    p, _ = c.run(c.write("null.yaml", text), "--run-dir", os.path.join(c.tmp, "run6"))
    check(p.returncode == 2 and "launcher.episodes: must not be null" in p.stderr, "null launcher value")
    check(not os.path.exists(os.path.join(c.tmp, "run6")), "no run directory for a null value")


def case_dry_run_local(c):
    run = os.path.join(c.tmp, "run")
    p, _ = c.run(os.path.join(c.a.source, "launch", "local.yaml"), "--dry-run", "--run-dir", run, "--episodes", "1",
                 "--mode", "async", "--actors", "2", "--domain", str(c.a.domain))
    check(p.returncode == 0, "dry run of local.yaml must exit 0")
    with open(os.path.join(run, "config.yaml")) as f:
        cfg = f.read()
    check(re.search(r"^scenario:\n  seed: 1\n", cfg, re.M), "scenario_from not inlined")
    check("scenario_from" not in cfg, "scenario_from left in the resolved copy")
    env = cfg[cfg.index("\nenv_node:"):]
    check(re.search(r"^  mode: async$", env, re.M) and re.search(r"^  episodes: 1$", env, re.M),
          "env_node.mode / episodes not overridden")
    check(re.search(r"^  action_timeout_s: 30$", env, re.M), "env_node keys not copied through")
    cmds = p.stdout.splitlines()
    check(len(cmds) == 7, f"expected 3 nodes x 2 actors + 1 learner, got {len(cmds)} commands")
    check(sum("--actor 1 " in l for l in cmds) == 3, "per-actor nodes not started for actor 1")
    learner = [l for l in cmds if "/learner/learner " in l]
    check(len(learner) == 1 and "--actors 2" in learner[0] and "--actor " not in learner[0], "learner command wrong")
    check(all("--wait-start" in l and f"--domain {c.a.domain} " in l and "/launch/dds_profiles.xml" in l for l in cmds),
          "standard node options missing")
    check(any(re.search(r"/env_node/env_node serve --config ", l) for l in cmds), "env_node serve missing")
    env_node = os.path.join(c.a.build, "env_node", "env_node")
    if os.access(env_node, os.X_OK):
        d = subprocess.run([env_node, "dump", "--config", os.path.join(run, "config.yaml"), "--indent", "-1"],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=60)
        check(d.returncode == 0 and d.stdout.startswith('{"schema":"airs-mec-step/1"'),
              f"env_node cannot read the resolved config: {d.stderr}")


def case_node_fails(c):
    # An executable that fails at once.
    launch = c.launch_file(["{name: env_node, exe: /bin/false}", c.fake("short_agent_node")])
    run = os.path.join(c.tmp, "run")
    p, dt = c.run(launch, "--run-dir", run)
    check(p.returncode == 1, "a failing node must make the launcher exit 1")
    check(re.search(r"^airs_launch: env_node \(actor 0\) failed: exit code 1; see .*/logs/env_node_0\.out$",
                    p.stderr, re.M), "the failure line must name the node, its exit code and log")
    check(dt < 20, "the launcher must fail fast")
    assert_no_leftovers(run)
    top, nodes = read_run_yaml(os.path.join(run, "run.yaml"))
    check(top.get("status") == "failed" and top.get("exit_code") == "1", "run.yaml status")
    # A node that fails after RUN_START with exit code 4: the tail of its log is shown.
    launch = c.launch_file([c.fake("env_node", "env", extra=["--step-ms", "50"]),
                            c.fake("short_agent_node", extra=["--fail-after-start", "4"])])
    run = os.path.join(c.tmp, "run2")
    p, dt = c.run(launch, "--run-dir", run)
    check(p.returncode == 1, "exit 1 when a node fails after start")
    check("airs_launch: short_agent_node (actor 0) failed: exit code 4; see " in p.stderr, "failure line (exit 4)")
    check("| fake failure line 12" in p.stderr and "| fake failure line 2\n" not in p.stderr,
          "the last ~10 lines of the log must follow")
    assert_no_leftovers(run)
    top, nodes = read_run_yaml(os.path.join(run, "run.yaml"))
    env = [n for n in nodes if n["name"] == "env_node"][0]
    check(env["exit"] != "still running", "env_node must have been stopped")
    # Exit code 2 is a node rejecting its configuration: restart: on-failure does not retry it.
    launch = c.launch_file([c.fake("env_node", "env", extra=["--step-ms", "50"]),
                            c.fake("short_agent_node", extra=["--fail-after-start", "2"])],
                           launcher_extra="  restart: on-failure\n")
    run = os.path.join(c.tmp, "run3")
    p, dt = c.run(launch, "--run-dir", run)
    check(p.returncode == 1 and "exit code 2 is a configuration error: not restarted" in p.stderr,
          "a node exiting 2 must fail the run without a restart")
    top, _ = read_run_yaml(os.path.join(run, "run.yaml"))
    check(top.get("total.restarts") == "0", f"no restart expected, run.yaml says {top.get('total.restarts')}")
    assert_no_leftovers(run)
    # A node whose run state cannot be written (ENOSPC, here /dev/full) exits 3, a deterministic
    # failure: not restarted either. A node exiting 4 under the same policy is (the control).
    # The env's 20 steps of 500 ms outlast the restart: with 50 ms steps (1 s) a restarted
    # agent that took longer than that to come up on a loaded host (seen: 2 runs in 4, at a
    # load of 16 on 2 cores) never saw RUN_START again, and the run ended well without its
    # second failure. Either way the run ends at the agent's failure, not the env's end.
    for name, extra, restarted in (("run4", ["--full-disk-after-start"], False),
                                   ("run5", ["--fail-after-start", "4"], True)):
        launch = c.launch_file([c.fake("env_node", "env", extra=["--step-ms", "500"]),
                                c.fake("short_agent_node", extra=extra)],
                               launcher_extra="  restart: on-failure\n  max_restarts: 1\n")
        run = os.path.join(c.tmp, name)
        p, dt = c.run(launch, "--run-dir", run)
        check(p.returncode == 1, f"{name}: exit 1 expected")
        top, _ = read_run_yaml(os.path.join(run, "run.yaml"))
        if restarted:
            check(top.get("total.restarts") == "1", f"{name}: exit 4 must be restarted once, run.yaml says "
                  f"{top.get('total.restarts')}")
        else:
            check("No space left on device" in p.stderr and
                  "exit code 3 is run state it cannot use or write (a corrupt file, a full disk): not restarted"
                  in p.stderr, "a node failing with ENOSPC must exit 3 and fail the run without a restart")
            check(top.get("total.restarts") == "0", f"{name}: no restart expected, run.yaml says "
                  f"{top.get('total.restarts')}")
        assert_no_leftovers(run)


def check_stacks(run, log_stem, stderr):
    """The launcher saved the hung node's thread stacks before killing it (with gdb, when it is on PATH)."""
    path = os.path.join(run, "logs", log_stem + ".stacks.txt")
    if shutil.which("gdb") is None:
        check("no stacks (gdb is not on PATH)" in stderr, "without gdb the launcher must say there are no stacks")
        return
    check(("stacks in " + path) in stderr, "the launcher must name the stacks file")
    with open(path) as f:
        text = f.read()
    check(re.search(r"Thread \d+ .*LWP", text) and "main" in text, "the stacks must show the node's threads")


def case_failed_hangs(c):
    """A node that reports 'failed' and never exits (its exit held by a deadlock) is killed kill_timeout_s later."""
    launch = c.launch_file([c.fake("env_node", "env", extra=["--step-ms", "50"]),
                            c.fake("short_agent_node", extra=["--fail-and-hang-after-start"])],
                           launcher_extra="  kill_timeout_s: 1\n")
    run = os.path.join(c.tmp, "run")
    p, dt = c.run(launch, "--run-dir", run, timeout=60)
    check(p.returncode == 1, "a node that failed and hangs must fail the run (exit 1)")
    check("short_agent_node (actor 0): reported 'failed' and had not exited 1 s later (killed by the launcher)"
          in p.stderr, "the launcher must say why it killed the node")
    check(dt < 20, "the launcher must not wait for the hung node")
    check_stacks(run, "short_agent_node_0", p.stderr)
    assert_no_leftovers(run)


def case_fake_run(c):
    """A complete run on fake nodes: 2 actors, 1 episode of 4 x 5, a learner once."""
    launch = c.launch_file([c.fake("env_node", "env"), c.fake("short_agent_node"),
                            c.fake("learner", per_actor=False, nice=7)])
    run = os.path.join(c.tmp, "run")
    p, _ = c.run(launch, "--run-dir", run, "--actors", "2")
    check(p.returncode == 0, "a complete run must exit 0")
    top, nodes = read_run_yaml(os.path.join(run, "run.yaml"))
    check(top["status"] == "ok", "run.yaml status ok")
    check(top["actors"] == "2" and top["episodes"] == "1", "actors / episodes in run.yaml")
    check(top["total_steps"] == "40" and top["expected_steps"] == "40", "2 actors x 1 episode x 20 steps")
    check(int(top["run_id"]) > 0 and top["domain"] == str(c.a.domain), "run id / domain")
    for key in ("start_time", "end_time", "wall_s", "steps_per_s", "total.peak_rss_kb"):
        check(key in top, f"run.yaml lacks {key}")
    check(len(nodes) == 5, "2 env + 2 agents + 1 learner")
    for n in nodes:
        check(n["exit"] == "exit code 0" and n["stopped_by"] == "itself", f"node {n} did not exit 0 by itself")
        check(int(n["peak_rss_kb"]) > 1000, f"peak RSS of {n['name']} not recorded")
        check(os.path.isfile(n["log"]), f"missing log {n['log']}")
    check(sum(int(n["peak_rss_kb"]) for n in nodes) == int(top["total.peak_rss_kb"]), "RSS total")
    learner = [n for n in nodes if n["name"] == "learner"][0]
    check(learner["actor"] in ("~", "null", ""), "the learner has no actor")
    with open(os.path.join(run, "logs", "learner.out")) as f:
        check("stopped" in f.read(), "the learner must have been stopped by RUN_STOP")
    for a in (0, 1):
        with open(os.path.join(run, f"fake_env_node_{a}.steps")) as f:
            check(f.read().strip() == "20", "env_node.episodes from the launcher (1) must win over the file's 3")
    check(os.path.isfile(os.path.join(run, "logs", "airs_launch.log")), "launcher log")
    # launcher.nodes[].nice: the learner runs 7 below the launcher, the others at its niceness.
    own = os.getpriority(os.PRIO_PROCESS, 0)
    for name, want in (("learner_0", min(own + 7, 19)), ("env_node_0", own), ("env_node_1", own), ("short_agent_node_1", own)):
        with open(os.path.join(run, f"fake_{name}.nice")) as f:
            got = int(f.read())
        check(got == want, f"{name} started at niceness {got}, expected {want}")
    assert_no_leftovers(run)


def case_start_timeout(c):
    launch = c.launch_file([c.fake("env_node", "env"), c.fake("long_agent_node", extra=["--never-ready"])],
                           start_timeout=3)
    run = os.path.join(c.tmp, "run")
    p, dt = c.run(launch, "--run-dir", run)
    check(p.returncode == 1, "a node never ready must fail the run")
    check(re.search(r"not ready within 3 s: long_agent_node \(actor 0\)", p.stderr), "the unready node must be named")
    check(dt < 15, "bounded by start_timeout_s")
    assert_no_leftovers(run)


def case_wait_for_readers(c):
    """launcher.wait_for_readers: read strictly (exit 2, key path named), written to config.yaml only when
    given, and with the real nodes a reader count never reached fails the start (exit 1), naming the key."""
    env = c.fake("env_node", "env")
    table = [  # (the key's value, the text the one error line must contain)
        ("{airs/policy_weights: 1}", "launcher.wait_for_readers.airs/policy_weights: not a topic env_node writes"),
        ("{airs/step_outcom: 1}", "launcher.wait_for_readers.airs/step_outcom: not a topic env_node writes"),
        ("{airs/step_outcome: 0}", "launcher.wait_for_readers.airs/step_outcome: expected 1 to 1000 readers"),
        ("{airs/step_outcome: two}", "launcher.wait_for_readers.airs/step_outcome: expected an integer"),
        ("{airs/step_outcome: ~}", "launcher.wait_for_readers.airs/step_outcome: must not be null"),
        ("{airs/step_outcome: 1, airs/step_outcome: 2}", "launcher.wait_for_readers.airs/step_outcome: given twice"),
        ("[airs/step_outcome]", "launcher.wait_for_readers: expected a mapping"),
        ("~", "launcher.wait_for_readers: expected a mapping"),
    ]
    for i, (value, text) in enumerate(table):
        run = os.path.join(c.tmp, f"bad_wait_{i}")
        p, _ = c.run(c.launch_file([env], launcher_extra=f"  wait_for_readers: {value}\n"), "--run-dir", run)
        check(p.returncode == 2 and text in p.stderr, f"wait_for_readers: {value}: expected exit 2 with '{text}'")
        check(not os.path.exists(run), f"wait_for_readers: {value}: a refused launch file must leave no run directory")
    p, _ = c.run(c.launch_file([c.fake("learner", per_actor=False)],
                               launcher_extra="  wait_for_readers: {airs/step_outcome: 1}\n"),
                 "--run-dir", os.path.join(c.tmp, "no_env"))
    check(p.returncode == 2 and "launcher.wait_for_readers: no env_node in launcher.nodes" in p.stderr,
          "wait_for_readers without an env_node must be refused")
    # Given: in config.yaml; absent: not there at all (config.yaml of local.yaml unchanged).
    for value, want in (("  wait_for_readers: {airs/step_outcome: 2, airs/long_state: 3}\n",
                         "wait_for_readers: {airs/long_state: 3, airs/step_outcome: 2}"), ("", None)):
        run = os.path.join(c.tmp, f"dry_{len(value)}")
        p, _ = c.run(c.launch_file([env], launcher_extra=value), "--dry-run", "--run-dir", run)
        check(p.returncode == 0, "dry run must exit 0")
        text = "".join(l for l in open(os.path.join(run, "config.yaml")) if not l.startswith("#"))
        check((want in text) if want else ("wait_for_readers" not in text), f"config.yaml: {want or 'no key'} expected")
    missing = real_nodes_missing(c)
    if missing:
        print(f"SKIP (the real-node part): not built yet: {', '.join(missing)}")
        return 0
    # The real env_node waits for a second step-outcome reader that never comes.
    text = open(local_small(c)).read().replace("  start_timeout_s: 60 ", "  start_timeout_s: 6 ")
    text = text.replace("\nlauncher:\n", "\nlauncher:\n  wait_for_readers: {airs/step_outcome: 2}\n", 1)
    run = os.path.join(c.tmp, "never")
    p, dt = c.run(c.write("never.yaml", text), "--run-dir", run, "--episodes", "1", "--domain", str(c.a.domain))
    check(p.returncode == 1, "a reader count never reached must fail the start with exit 1")
    check("launcher.wait_for_readers" in p.stderr and "env_node" in p.stderr, "the failure must name the key and env_node")
    check(not os.path.exists(os.path.join(run, "metrics", "steps_actor0.csv")) or
          len(open(os.path.join(run, "metrics", "steps_actor0.csv")).read().splitlines()) <= 1, "no step may have run")
    check(dt < 30, "bounded by start_timeout_s")
    log = open(os.path.join(run, "logs", "env_node_0.out")).read()
    check("launcher.wait_for_readers" in log, "env_node's log must name what it waits for")
    assert_no_leftovers(run)


def case_stop_escalation(c):
    """A node that ignores RUN_STOP and SIGTERM is killed; the run then fails."""
    launch = c.launch_file([c.fake("env_node", "env"), c.fake("learner", per_actor=False,
                                                            extra=["--ignore-stop", "--ignore-term"])],
                           launcher_extra="  stop_timeout_s: 1\n  kill_timeout_s: 1\n")
    run = os.path.join(c.tmp, "run")
    p, dt = c.run(launch, "--run-dir", run)
    check(p.returncode == 1, "a node needing SIGKILL fails the run")
    check(re.search(r"airs_launch: learner failed: signal 9", p.stderr), "the killed learner must be named")
    check(dt < 20, "escalation must be bounded")
    top, nodes = read_run_yaml(os.path.join(run, "run.yaml"))
    learner = [n for n in nodes if n["name"] == "learner"][0]
    check(learner["stopped_by"] == "SIGKILL", "stopped_by SIGKILL")
    check_stacks(run, "learner", p.stderr)
    assert_no_leftovers(run)


def sockets_of(pid):
    found = set()
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            target = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue  # closed meanwhile
        if target.startswith("socket:"):
            found.add(target)
    return found


def check_no_inherited_sockets(launcher_pid):
    """No node holds one of the launcher's sockets (its DDS ports): a child keeps only stdin/out/err."""
    with open(f"/proc/{launcher_pid}/task/{launcher_pid}/children") as f:
        children = [int(x) for x in f.read().split()]
    check(children, "the launcher has node processes")
    mine = sockets_of(launcher_pid)
    check(mine, "the launcher has sockets (its DDS participant)")
    for child in children:
        shared = mine & sockets_of(child)
        check(not shared, f"node pid {child} holds {len(shared)} of the launcher's sockets")


def run_and_interrupt(c, launch, run, extra=(), max_stop_s=8.0):
    """Starts the launcher, sends SIGINT once it reports running, checks that everything stops."""
    cmd = [c.a.launcher, launch, "--run-dir", run, *extra]
    err_path = os.path.join(c.tmp, "launcher.err")
    with open(err_path, "w") as err:
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err)
    deadline = time.monotonic() + 40
    while time.monotonic() < deadline and proc.poll() is None:
        with open(err_path) as f:
            if "RUN_START sent, running" in f.read():
                break
        time.sleep(0.1)
    check(proc.poll() is None, "the launcher ended before running")
    time.sleep(1.0)
    check_no_inherited_sockets(proc.pid)
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    try:
        rc = proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise Failure("the launcher did not stop within 20 s of SIGINT")
    dt = time.monotonic() - t0
    with open(err_path) as f:
        sys.stdout.write(f"$ {' '.join(cmd)} (SIGINT after running)\n-> exit {rc} after {dt:.1f} s\n{f.read()}\n")
    check(rc == 130, "SIGINT must make the launcher exit 130")
    check(dt < max_stop_s, f"everything must stop within {max_stop_s} s")
    assert_no_leftovers(run)
    top, nodes = read_run_yaml(os.path.join(run, "run.yaml"))
    check(top["status"] == "interrupted" and top["exit_code"] == "130", "run.yaml status interrupted")
    check(all(n["exit"] not in ("still running", "not started") for n in nodes), "every node reaped")
    for n in nodes:
        try:
            os.kill(int(n["pid"]), 0)
            raise Failure(f"node pid {n['pid']} still exists")
        except ProcessLookupError:
            pass
    return nodes


def case_sigint(c):
    """SIGINT during a long run of fake nodes: exit 130, every node gone within seconds."""
    launch = c.launch_file([c.fake("env_node", "env", extra=["--step-ms", "20"]), c.fake("short_agent_node"),
                            c.fake("learner", per_actor=False)])
    nodes = run_and_interrupt(c, launch, os.path.join(c.tmp, "run"), ["--episodes", "1000"], max_stop_s=4.0)
    check(all(n["exit"] == "exit code 0" for n in nodes), "nodes that handle SIGTERM exit 0")


def real_nodes_missing(c):
    return [n for n in ("env_node", "short_agent_node", "long_agent_node", "learner")
            if not os.access(os.path.join(c.a.build, n, n), os.X_OK)]


def local_small(c, clock=(5, 4)):
    """launch/local.yaml with its node sections, on a short clock, profiles given absolutely."""
    with open(os.path.join(c.a.source, "launch", "local.yaml")) as f:
        local = f.read()
    local = local.replace("scenario_from: paper.yaml", f"scenario_from: {c.paper}\nscenario:\n  clock: "
                          f"{{short_per_long: {clock[0]}, long_per_episode: {clock[1]}}}")
    local = local.replace("\nlauncher:\n", f"\nlauncher:\n  profiles: {c.profiles}\n", 1)
    return c.write("local_small.yaml", local)


def case_sigint_real(c):
    """SIGINT during a long run of the real nodes: exit 130, no process left (skipped until built)."""
    missing = real_nodes_missing(c)
    if missing:
        print(f"SKIP: not built yet: {', '.join(missing)}")
        return SKIP
    # kill_timeout_s (5 s) bounds the stop even for a node slow to handle SIGTERM.
    run_and_interrupt(c, local_small(c), os.path.join(c.tmp, "run"),
                      ["--episodes", "1000", "--domain", str(c.a.domain)], max_stop_s=9.0)


def case_e2e_local(c):
    """The real nodes: launch/local.yaml's node set, one episode, on a short clock."""
    missing = real_nodes_missing(c)
    if missing:
        print(f"SKIP: not built yet: {', '.join(missing)}")
        return SKIP
    launch = local_small(c)
    run = os.path.join(c.tmp, "run")
    p, dt = c.run(launch, "--run-dir", run, "--episodes", "1", "--domain", str(c.a.domain), timeout=120)
    check(p.returncode == 0, "the end-to-end run must exit 0")
    check(os.path.isfile(os.path.join(run, "run.yaml")), "run.yaml written")
    steps = os.path.join(run, "metrics", "steps_actor0.csv")
    check(os.path.isfile(steps), "metrics/steps_actor0.csv written")
    with open(steps) as f:
        rows = f.read().strip().splitlines()
    check(len(rows) == 1 + 20, f"expected a header and 20 steps, got {len(rows)} lines")
    top, nodes = read_run_yaml(os.path.join(run, "run.yaml"))
    check(top["status"] == "ok" and top["total_steps"] == "20", "run.yaml status / steps")
    check(all(n["exit"] == "exit code 0" for n in nodes), "every node exits 0")
    assert_no_leftovers(run)


CASES = {name[5:]: fn for name, fn in globals().items() if name.startswith("case_")}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("case", choices=sorted(CASES))
    ap.add_argument("--launcher", required=True)
    ap.add_argument("--fake", required=True)
    ap.add_argument("--source", required=True)
    ap.add_argument("--build", required=True)
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--keep", action="store_true", help="keep the temporary directory")
    a = ap.parse_args()
    os.environ.setdefault("SKIP_DEFAULT_XML", "1")
    tmp = tempfile.mkdtemp(prefix=f"airs_launch_{a.case}_")
    try:
        rc = CASES[a.case](Case(a, tmp)) or 0
        print("PASS" if rc == 0 else "SKIP")
        return rc
    except Failure as e:
        print(f"FAIL: {e}")
        return 1
    finally:
        if a.keep:
            print(f"kept {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
