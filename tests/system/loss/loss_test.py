#!/usr/bin/env python3
"""A lockstep run over UDP only with packet loss equals a loss-free run byte for byte.

usage: loss_test.py --launch BIN --shim LIB --profiles XML --workdir DIR --domain N [--percent P]

Both runs use a copy of the profiles in which the default participant
profile (airs_participant) has only the UDP loopback transport, no shared
memory (as the shipped default has). The lossy run preloads udp_loss_shim into the launcher and every node
(AIRS_TEST_UDP_DROP_PERCENT=P): each outgoing UDP datagram, data or control,
is dropped with probability P/100. The test checks that
  - the step and episode metrics of the two runs are byte-identical (60 steps),
  - every process of the lossy run went through the shim, with no transport
    other than UDP, and about P% of its datagrams were dropped,
  - the nodes repaired the losses that DDS does not (the agents and the env
    read states and actions best-effort): the env wrote states again and the
    agents answered a state they had answered already.
"""
import argparse
import filecmp
import os
import re
import shutil
import subprocess
import sys
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from systest import small_scenario  # noqa: E402

SEED = 23
LAUNCH = """launcher:
  domain: {domain}
  actors: 1
  mode: lockstep
  episodes: 3
  start_timeout_s: 120
  nodes:
    - {{name: env_node, per_actor: true}}
    - {{name: short_agent_node, per_actor: true}}
    - {{name: long_agent_node, per_actor: true}}
    - {{name: learner, per_actor: false}}
env_node: {{mode: lockstep, episodes: 3, action_timeout_s: 60, start_timeout_s: 120, require_learner: true}}
short_agent_node: {{policy: random}}
long_agent_node: {{policy: random}}
learner: {{}}
"""


def fail(msg):
    print("loss_test: FAIL: " + msg)
    sys.exit(1)


def udp_only_profiles(src, dst):
    text = open(src).read()
    m = re.search(r'<participant profile_name="airs_participant"[^>]*>.*?</participant>', text, re.S)
    if not m:
        fail(f"{src} has no airs_participant profile")
    part = m.group(0)
    udp = re.sub(r"\s*<transport_id>airs_shm</transport_id>", "", part)  # the default has none today
    if "airs_udp_loopback" not in udp or "<transport_id>" in udp.replace("<transport_id>airs_udp_loopback", ""):
        fail("airs_participant does not list airs_udp_loopback alone once shared memory is taken out")
    with open(dst, "w") as f:
        f.write(text.replace(part, udp))


def run(args, name, env_extra):
    d = os.path.join(args.workdir, name)
    os.makedirs(d)
    shutil.copy(os.path.join(args.workdir, "dds_profiles.xml"), os.path.join(d, "dds_profiles.xml"))
    lf = os.path.join(d, "launch.yaml")
    with open(lf, "w") as f:
        f.write(small_scenario(SEED) + LAUNCH.format(domain=args.domain))
    rd = os.path.join(d, "run")
    env = dict(os.environ, SKIP_DEFAULT_XML="1", **env_extra)
    res = subprocess.run([args.launch, lf, "--run-dir", rd, "--quiet"], capture_output=True, text=True, timeout=500, env=env)
    if res.returncode != 0:
        fail(f"{name} run exited {res.returncode}\n{res.stdout[-2000:]}\n{res.stderr[-3000:]}")
    return rd


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--launch", required=True)
    p.add_argument("--shim", required=True)
    p.add_argument("--profiles", required=True)
    p.add_argument("--workdir", required=True)
    p.add_argument("--domain", type=int, required=True)
    p.add_argument("--percent", type=int, default=10)
    args = p.parse_args()
    shutil.rmtree(args.workdir, ignore_errors=True)
    os.makedirs(args.workdir)
    udp_only_profiles(args.profiles, os.path.join(args.workdir, "dds_profiles.xml"))

    clean = run(args, "clean", {})
    drop_log = os.path.join(args.workdir, "drops.log")
    lossy = run(args, "lossy", {"LD_PRELOAD": os.path.abspath(args.shim), "AIRS_TEST_UDP_DROP_PERCENT": str(args.percent),
                                "AIRS_TEST_UDP_DROP_LOG": drop_log})

    if not os.path.exists(drop_log):
        fail("no process of the lossy run went through the loss shim")
    procs = [dict(zip(line.split()[1::2], map(int, line.split()[2::2]))) for line in open(drop_log) if line.strip()]
    if len(procs) < 5:
        fail(f"{len(procs)} processes went through the loss shim, expected the launcher and 4 nodes:\n{open(drop_log).read()}")
    if any(pr["non_udp"] for pr in procs):
        fail(f"a participant kept a transport other than UDP (loss would be bypassed):\n{open(drop_log).read()}")
    sent, dropped = sum(pr["sent"] for pr in procs), sum(pr["dropped"] for pr in procs)
    if sent < 500 or not (0.5 * args.percent <= 100.0 * dropped / sent <= 1.5 * args.percent):
        fail(f"{dropped} of {sent} datagrams dropped, expected about {args.percent}%")

    for kind in ("steps", "episodes"):
        fa = os.path.join(clean, "metrics", f"{kind}_actor0.csv")
        fb = os.path.join(lossy, "metrics", f"{kind}_actor0.csv")
        if not filecmp.cmp(fa, fb, shallow=False):
            fail(f"{args.percent}% UDP loss changed the results: {fa} vs {fb}")
    def counts(run, name, keys):
        text = open(os.path.join(run, name)).read()
        return sum(int(re.search(rf"^{k}: (\d+)", text, re.M).group(1)) for k in keys)
    resent = counts(lossy, "env_node_0_summary.yaml", ("short_states_resent", "long_states_resent"))
    answered = (counts(lossy, "short_agent_0_summary.yaml", ("answers_resent",)) +
                counts(lossy, "long_agent_0_summary.yaml", ("answers_resent",)))
    if resent == 0 or answered == 0:
        fail(f"at {args.percent}% loss the env wrote {resent} states again and the agents answered {answered} "
             "repeated states: lost states and actions were not repaired by the nodes")
    n = sum(1 for _ in open(os.path.join(lossy, "metrics", "steps_actor0.csv"))) - 1
    if n != 3 * 4 * 5:
        fail(f"expected 60 step rows, got {n}")
    print(f"loss_test: OK UDP only, {dropped} of {sent} datagrams dropped ({100.0 * dropped / sent:.1f}%) over "
          f"{len(procs)} processes; {resent} states written again, {answered} answers sent again; {n} steps and the "
          "episode metrics byte-identical to the loss-free run")


if __name__ == "__main__":
    main()
