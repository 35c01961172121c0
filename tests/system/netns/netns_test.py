#!/usr/bin/env python3
"""The service on two "hosts": two network namespaces joined by a veth pair.

usage: netns_test.py --launch BIN --build-dir DIR --source-dir DIR --workdir DIR --domain N [--security]

Host A (namespace airs_a_<pid>, 10.200.0.1/24) runs env_node; host B
(airs_b_<pid>, 10.200.0.2/24) runs airs_launch, the two agents and the learner.
The launcher starts env_node through a wrapper that enters namespace A (`ip
netns exec` keeps the pid, so the launcher supervises and signals it as usual).
Every participant uses launch/dds_profiles_multihost.xml with its placeholder
addresses replaced by the veth addresses: UDPv4 only, unicast discovery
through initial peers, no shared memory. Neither namespace has any other
interface than lo and its veth end, so nothing leaves the machine.

With --security the two-host run has `security: on` (certificates made by
scripts/security/make_certs.sh in WORKDIR/certs; docs/security.md).

The lockstep run must give byte-identical metrics (steps_actor0.csv,
episodes_actor0.csv) to the same launch file run on one host with the default
profiles (shared memory). The namespaces are removed on every exit.

Exit 77 (ctest SKIP_RETURN_CODE) when not root or `ip netns` is unavailable.
"""
import argparse
import filecmp
import os
import shutil
import subprocess
import sys
import time
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from systest import small_scenario  # noqa: E402

SKIP = 77
ADDR_A, ADDR_B = "10.200.0.1", "10.200.0.2"
PLACEHOLDER_A, PLACEHOLDER_B = "192.0.2.1", "192.0.2.2"

SEED = 17
LAUNCH = """launcher:
  domain: {domain}
  actors: 1
  mode: lockstep
  episodes: 3
  start_timeout_s: 60
  profiles: {profiles}
{security}  nodes:
    - {{name: env_node, per_actor: true{env_exe}}}
    - {{name: short_agent_node, per_actor: true}}
    - {{name: long_agent_node, per_actor: true}}
    - {{name: learner, per_actor: false}}
env_node: {{mode: lockstep, episodes: 3, action_timeout_s: 30, start_timeout_s: 60, require_learner: true}}
short_agent_node: {{policy: random}}
long_agent_node: {{policy: random}}
learner: {{}}
"""


def log(msg):
    print("netns_test: " + msg, flush=True)


def skip(msg):
    log("SKIP: " + msg)
    sys.exit(SKIP)


def fail(msg):
    log("FAIL: " + msg)
    sys.exit(1)


def sh(*cmd, check=True):
    res = subprocess.run(list(cmd), capture_output=True, text=True)
    if check and res.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {res.returncode}: {res.stderr.strip()}")
    return res


class Namespaces:
    """Two namespaces and a veth pair; removed by close() whatever happened."""

    def __init__(self):
        tag = str(os.getpid())
        self.a, self.b = f"airs_a_{tag}", f"airs_b_{tag}"
        self.veth_a, self.veth_b = f"airsa{tag}"[:15], f"airsb{tag}"[:15]
        self.created = []

    def __enter__(self):
        for ns in (self.a, self.b):
            sh("ip", "netns", "add", ns)
            self.created.append(ns)
        sh("ip", "link", "add", self.veth_a, "netns", self.a, "type", "veth", "peer", "name", self.veth_b, "netns", self.b)
        for ns, dev, addr in ((self.a, self.veth_a, ADDR_A), (self.b, self.veth_b, ADDR_B)):
            sh("ip", "-n", ns, "link", "set", "lo", "up")
            sh("ip", "-n", ns, "addr", "add", addr + "/24", "dev", dev)
            sh("ip", "-n", ns, "link", "set", dev, "up")
        # Fast DDS only uses running interfaces: wait for the carrier on both ends.
        deadline = time.monotonic() + 10
        while True:
            states = [sh("ip", "-n", ns, "-o", "link", "show", "dev", dev).stdout
                      for ns, dev in ((self.a, self.veth_a), (self.b, self.veth_b))]
            if all("LOWER_UP" in st and "state UP" in st for st in states):
                break
            if time.monotonic() > deadline:
                raise RuntimeError("the veth pair did not come up: " + " | ".join(states))
            time.sleep(0.05)
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def close(self):
        # Deleting a namespace kills nothing: any process still inside is ours
        # and ends with the launcher; the veth pair goes with the namespace.
        for ns in reversed(self.created):
            for pid in sh("ip", "netns", "pids", ns, check=False).stdout.split():
                try:
                    os.kill(int(pid), 9)
                except (ProcessLookupError, ValueError):
                    pass
            sh("ip", "netns", "delete", ns, check=False)
        self.created = []


def can_run():
    if os.geteuid() != 0:
        skip("needs root (network namespaces)")
    if shutil.which("ip") is None:
        skip("no ip command (iproute2)")
    probe = f"airs_probe_{os.getpid()}"
    if sh("ip", "netns", "add", probe, check=False).returncode != 0:
        skip("ip netns add is not permitted here")
    sh("ip", "netns", "delete", probe, check=False)


def run(cmd, env, timeout=300):
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    if res.returncode != 0:
        fail(f"{' '.join(cmd)} exited {res.returncode}\n{res.stdout[-3000:]}\n{res.stderr[-3000:]}")
    return res


def metrics(run_dir):
    return [os.path.join(run_dir, "metrics", f"{kind}_actor0.csv") for kind in ("steps", "episodes")]


def shm_clean():
    """Removes shared-memory segments left by killed participants (`fastdds shm clean`)."""
    if shutil.which("fastdds"):
        subprocess.run(["fastdds", "shm", "clean"], capture_output=True, text=True)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--launch", required=True, help="airs_launch")
    p.add_argument("--build-dir", required=True, help="build tree holding <node>/<node>")
    p.add_argument("--source-dir", required=True, help="project source tree (launch/ profiles)")
    p.add_argument("--workdir", required=True)
    p.add_argument("--domain", type=int, required=True)
    p.add_argument("--security", action="store_true", help="DDS-Security on in the two-host run")
    args = p.parse_args()
    can_run()
    shutil.rmtree(args.workdir, ignore_errors=True)
    os.makedirs(args.workdir)
    env = dict(os.environ, SKIP_DEFAULT_XML="1")
    w = args.workdir

    # Profiles: one host (as shipped) and two hosts (placeholders -> veth addresses).
    local_xml = os.path.join(w, "dds_profiles.xml")
    shutil.copy(os.path.join(args.source_dir, "launch", "dds_profiles.xml"), local_xml)
    multi = open(os.path.join(args.source_dir, "launch", "dds_profiles_multihost.xml")).read()
    if PLACEHOLDER_A not in multi or PLACEHOLDER_B not in multi:
        fail("dds_profiles_multihost.xml lacks the placeholder addresses")
    if "<type>SHM</type>" in multi:
        fail("dds_profiles_multihost.xml declares shared memory")
    multi_xml = os.path.join(w, "dds_profiles_netns.xml")
    with open(multi_xml, "w") as f:
        f.write(multi.replace(PLACEHOLDER_A, ADDR_A).replace(PLACEHOLDER_B, ADDR_B))

    # Reference: every node on this host, shared memory.
    local_lf = os.path.join(w, "local.yaml")
    with open(local_lf, "w") as f:
        f.write(small_scenario(SEED) + LAUNCH.format(domain=args.domain, profiles=local_xml, env_exe="", security=""))
    local_run = os.path.join(w, "run_local")
    run([args.launch, local_lf, "--run-dir", local_run, "--quiet"], env)

    security = ""
    if args.security:
        certs = os.path.join(w, "certs")
        run(["bash", os.path.join(args.source_dir, "scripts", "security", "make_certs.sh"), certs,
             f"{args.domain}-{args.domain}"], env)
        security = f"  security: on\n  certificates: {certs}\n"

    with Namespaces() as ns:
        wrapper = os.path.join(w, "env_node_in_a.sh")
        with open(wrapper, "w") as f:
            f.write("#!/bin/sh\n# env_node on host A (namespace %s); exec keeps the pid for the launcher.\n"
                    "exec ip netns exec %s %s \"$@\"\n" % (ns.a, ns.a, os.path.join(args.build_dir, "env_node", "env_node")))
        os.chmod(wrapper, 0o755)
        two_lf = os.path.join(w, "two_hosts.yaml")
        with open(two_lf, "w") as f:
            f.write(small_scenario(SEED) + LAUNCH.format(domain=args.domain, profiles=multi_xml, env_exe=", exe: " + wrapper, security=security))
        two_run = os.path.join(w, "run_two_hosts")
        log(f"env_node in {ns.a} ({ADDR_A}); launcher, agents and learner in {ns.b} ({ADDR_B})")
        run(["ip", "netns", "exec", ns.b, args.launch, two_lf, "--run-dir", two_run, "--quiet",
             "--build-dir", args.build_dir], env)

    for fa, fb in zip(metrics(local_run), metrics(two_run)):
        if not os.path.exists(fb):
            fail(f"the two-host run wrote no {fb}")
        if not filecmp.cmp(fa, fb, shallow=False):
            fail(f"two hosts and one host differ: {fa} vs {fb}")
    rows = sum(1 for _ in open(metrics(two_run)[0])) - 1
    if rows != 3 * 4 * 5:
        fail(f"expected 60 step rows, got {rows}")
    log(f"OK: {rows} steps over UDP between two namespaces{' with DDS-Security' if args.security else ''}, "
        "metrics byte-identical to the one-host run")


if __name__ == "__main__":
    try:
        main()
    finally:
        shm_clean()
