#!/usr/bin/env python3
"""DDS-Security of the service (docs/security.md), through the launcher.

usage: security_test.py CASE --launch BIN --probe BIN --make-certs SH --profiles XML --workdir DIR --domain N
                        [--episodes E] [--attack-episodes A] [--attack-window-s S]

The certificates are made afresh in WORKDIR/certs by scripts/security/make_certs.sh.

CASE is one of
  authorised       a lockstep run (E episodes) with `security: on` completes and gives
                   byte-identical metrics to the same run without security; prints (and writes
                   to WORKDIR/latency.yaml) env_node's decision latency with security off and on
  unauthenticated  during a secured run, a participant without security and one with an
                   identity of an untrusted CA (self-consistent documents of that CA) each
                   receive no sample and inject no action: env_node counts no extra sample, no
                   rejection, and the metrics equal a clean secured run's. Control: without
                   security the same probe, started the same way, hears the run.
  unauthorised     during a secured run, a participant with a valid identity but no
                   permissions cannot publish airs/short_action (its participant or its writer
                   cannot be created, or nothing it writes arrives), and one with the long
                   agent's identity (allowed airs/long_action) gets no airs/short_action writer;
                   metrics as above.

The attacked runs (A episodes, and their clean twins) start the probes once the run is
going (env_node has written its first episode, so every node has passed discovery and
authentication and RUN_START is out) and require that episodes kept completing for at
least S seconds after every probe was armed: the probes attack the run itself.

Nothing is started twice: a secured start-up that stalls fails the test (Fast DDS 2.9.1's
matching race that used to stall one now and then is serialised by every node,
common/src/fastdds_security_race.cpp; docs/security.md). Each run's nodes report in their
logs how many of their DDS-Security endpoint matchings overlapped another (the race the
serialisation took away); the test prints the totals.
"""
import argparse
import filecmp
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from systest import small_scenario  # noqa: E402


# The learner checkpoints only at the end: after every episode (its default) a long
# run spends its stop timeout on fsyncs when the disk is busy.
LAUNCH = """launcher:
  domain: {domain}
  actors: 1
  mode: lockstep
  episodes: {episodes}
  start_timeout_s: {start_timeout_s}
  profiles: {profiles}
  security: {security}
  certificates: {certs}
  nodes:
    - {{name: env_node, per_actor: true}}
    - {{name: short_agent_node, per_actor: true}}
    - {{name: long_agent_node, per_actor: true}}
    - {{name: learner, per_actor: false}}
env_node: {{mode: lockstep, episodes: {episodes}, action_timeout_s: 30, start_timeout_s: 90, require_learner: true}}
short_agent_node: {{policy: model_based}}
long_agent_node: {{policy: random}}
learner: {{checkpoint_every_episodes: 0}}
"""

# The launcher's start-up deadline (its default): a secured start takes a few seconds.
# env_node's own deadline is longer, so the launcher is the one that reports a stall.
START_TIMEOUT_S = 60

SECURITY_PROPS = [
    ("dds.sec.auth.plugin", "builtin.PKI-DH"),
    ("dds.sec.auth.builtin.PKI-DH.identity_ca", "{ca}"),
    ("dds.sec.auth.builtin.PKI-DH.identity_certificate", "{identity}.pem"),
    ("dds.sec.auth.builtin.PKI-DH.private_key", "{identity}.key"),
    ("dds.sec.access.plugin", "builtin.Access-Permissions"),
    ("dds.sec.access.builtin.Access-Permissions.permissions_ca", "{ca}"),
    ("dds.sec.access.builtin.Access-Permissions.governance", "{docs}governance.p7s"),
    ("dds.sec.access.builtin.Access-Permissions.permissions", "{docs}permissions.p7s"),
    ("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"),
]


def log(msg):
    print("security_test: " + msg, flush=True)


def fail(msg):
    log("FAIL: " + msg)
    sys.exit(1)


def make_certs(args):
    certs = os.path.join(args.workdir, "certs")
    shutil.rmtree(certs, ignore_errors=True)
    res = subprocess.run(["bash", args.make_certs, certs, f"{args.domain}-{args.domain}"], capture_output=True, text=True)
    if res.returncode != 0:
        fail(f"make_certs.sh failed:\n{res.stdout}\n{res.stderr}")
    return certs


def probe_profiles(args, certs, identity, ca="ca.pem", docs=""):
    """The plain profiles plus DDS-Security properties for `identity` (what the launcher writes for a node)."""
    base = open(args.profiles).read()
    props = "".join(
        f"<property><name>{k}</name><value>{v.format(ca='file://' + os.path.join(certs, ca), identity='file://' + os.path.join(certs, identity), docs='file://' + os.path.join(certs, docs))}</value></property>"
        for k, v in SECURITY_PROPS)
    out = os.path.join(args.workdir, f"probe_{identity}.xml")
    with open(out, "w") as f:
        f.write(base.replace("<rtps>", "<rtps><propertiesPolicy><properties>" + props + "</properties></propertiesPolicy>"))
    return out


def write_launch(args, name, security, certs, seed=31, episodes=None):
    path = os.path.join(args.workdir, name + ".yaml")
    with open(path, "w") as f:
        f.write(small_scenario(seed))
        f.write(LAUNCH.format(domain=args.domain, episodes=episodes or args.episodes, profiles=args.profiles,
                              security="on" if security else "off", certs=certs, start_timeout_s=START_TIMEOUT_S))
    return path


def env():
    return dict(os.environ, SKIP_DEFAULT_XML="1")


def check_launch_exit(cmd, rc, out, err):
    if rc != 0:
        fail(f"{' '.join(cmd)} exited {rc}\n{out[-3000:]}\n{err[-3000:]}")


OVERLAPS = re.compile(r": (\d+) of (\d+) DDS-Security endpoint matchings overlapped another and were serialised "
                      r"\((\d+) went on unserialised after a wait\)$", re.M)


def matching_overlaps(run_dir):
    """(overlapping, all, unserialised) DDS-Security endpoint matchings the run's nodes reported
    (common/src/fastdds_security_race.cpp)."""
    overlaps = calls = unserialised = 0
    logs = os.path.join(run_dir, "logs")
    for name in os.listdir(logs) if os.path.isdir(logs) else []:
        if name.endswith(".out"):
            for m in OVERLAPS.finditer(open(os.path.join(logs, name), errors="replace").read()):
                overlaps += int(m.group(1))
                calls += int(m.group(2))
                unserialised += int(m.group(3))
    return overlaps, calls, unserialised


def launch_cmd(args, launch_file, run_dir):
    return [args.launch, launch_file, "--run-dir", run_dir, "--quiet"]


def run_launch(args, launch_file, run_dir, timeout=300):
    shutil.rmtree(run_dir, ignore_errors=True)
    cmd = launch_cmd(args, launch_file, run_dir)
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env())
    check_launch_exit(cmd, res.returncode, res.stdout, res.stderr)
    report_overlaps(run_dir)


def report_overlaps(run_dir):
    overlaps, _, unserialised = matching_overlaps(run_dir)
    if overlaps:
        log(f"{os.path.basename(run_dir)}: {overlaps} DDS-Security endpoint matchings of its nodes overlapped "
            f"another (serialised; each was a chance of a stalled start-up before; {unserialised} went on "
            f"unserialised after a wait)")


def episodes_done(run_dir):
    """Episodes env_node has completed: it flushes its metrics at the end of each."""
    try:
        with open(os.path.join(run_dir, "metrics", "episodes_actor0.csv")) as f:
            return max(0, f.read().count("\n") - 1)
    except OSError:
        return 0


def metrics(run_dir):
    return [os.path.join(run_dir, "metrics", f"{kind}_actor0.csv") for kind in ("steps", "episodes")]


def same_metrics(a, b, what):
    for fa, fb in zip(metrics(a), metrics(b)):
        if not os.path.exists(fb):
            fail(f"{what}: no {fb}")
        if not filecmp.cmp(fa, fb, shallow=False):
            fail(f"{what}: {fa} and {fb} differ")


def env_summary(run_dir):
    text = open(os.path.join(run_dir, "env_node_0_summary.yaml")).read()
    get = lambda key: int(re.search(rf"^{key}: (\d+)", text, re.M).group(1))
    lat = re.search(r"^decision_latency_us: \{p50: ([0-9.e+-]+), p90: ([0-9.e+-]+), p99: ([0-9.e+-]+)", text, re.M)
    # A second answer to a state written again (late, not attacked) is
    # received too: it is counted as a repeat, and not as the attack's.
    return {"steps": get("steps"), "received": get("received") - get("repeated_answers"), "rejected": get("rejected"),
            "p50": float(lat.group(1)), "p90": float(lat.group(2)), "p99": float(lat.group(3))}


class Probe:
    """A security_probe process; its stdout and stderr go to WORKDIR/RUN_probe_NAME.out/.err."""

    def __init__(self, args, run, name, profiles, run_id):
        self.name = name
        self.out_path = os.path.join(args.workdir, f"{run}_probe_{name}.out")
        self.err_path = os.path.join(args.workdir, f"{run}_probe_{name}.err")
        with open(self.out_path, "w") as out, open(self.err_path, "w") as err:
            self.proc = subprocess.Popen([args.probe, "--domain", str(args.domain), "--run-id", run_id, "--actor", "0",
                                          "--profiles", profiles, "--seconds", "600", "--ues", "2",
                                          "--airs-elements", "16"], stdout=out, stderr=err, text=True, env=env())

    def lines(self):
        with open(self.out_path) as f:
            return f.read().splitlines()

    def settled(self):
        """Armed (listening and injecting), or gone (its participant was refused)."""
        return "armed" in self.lines() or self.proc.poll() is not None

    def stop(self):
        """Stops it; returns its report ({key: value}) and its stderr."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        report = dict(line.split(" ", 1) for line in self.lines() if " " in line)
        report["armed"] = "yes" if "armed" in self.lines() else "no"
        return report, open(self.err_path).read()


def run_attacked(args, launch_file, run_dir, probes):
    """Runs the launcher; once the run is going, starts each probe (name, profiles); returns their reports."""
    shutil.rmtree(run_dir, ignore_errors=True)
    cmd = launch_cmd(args, launch_file, run_dir)
    started, unarmed, window = [], False, None
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        launch = subprocess.Popen(cmd, stdout=out, stderr=err, text=True, env=env())
        try:
            # Going: env_node has completed an episode, so RUN_START is out and every node
            # has passed discovery and authentication.
            deadline = time.monotonic() + START_TIMEOUT_S + 60
            while episodes_done(run_dir) == 0 and launch.poll() is None:
                if time.monotonic() > deadline:
                    fail(f"the run did not get going within {START_TIMEOUT_S + 60} s")
                time.sleep(0.05)
            if launch.poll() is None:
                m = re.search(r"\(run id (\d+)\)", open(os.path.join(run_dir, "config.yaml")).read())
                if not m:
                    fail("the launcher wrote no run id")
                started = [Probe(args, os.path.basename(run_dir), name, profiles, m.group(1)) for name, profiles in probes]
                deadline = time.monotonic() + 60
                while not all(p.settled() for p in started) and launch.poll() is None:
                    if time.monotonic() > deadline:
                        fail("the probes were not armed within 60 s: " +
                             ", ".join(f"{p.name}: {p.lines()}" for p in started))
                    time.sleep(0.02)
                unarmed = not all(p.settled() for p in started)
                # From the moment every probe is armed: how long episodes kept completing.
                armed_at, armed_episodes = time.monotonic(), episodes_done(run_dir)
                last_at, last_episodes = armed_at, armed_episodes
                while launch.poll() is None:
                    if time.monotonic() > armed_at + 300:
                        fail("the attacked run did not end within 300 s")
                    n = episodes_done(run_dir)
                    if n > last_episodes:
                        last_at, last_episodes = time.monotonic(), n
                    time.sleep(0.02)
                window = (last_at - armed_at, last_episodes - armed_episodes, last_episodes)
        finally:
            if launch.poll() is None:
                launch.terminate()
                launch.wait(timeout=60)
            reports = {p.name: p.stop() for p in started}
        out.seek(0)
        err.seek(0)
        check_launch_exit(cmd, launch.returncode, out.read(), err.read())
    if not started or unarmed:
        fail(f"the run ended before every probe was armed: raise --attack-episodes ({reports})")
    seconds, during, total = window
    if seconds < args.attack_window_s:
        fail(f"episodes went on for only {seconds:.1f} s ({during} episodes) after the probes were armed; "
             f"at least {args.attack_window_s} s needed: raise --attack-episodes")
    log(f"{os.path.basename(run_dir)}: every probe was armed during the last {during} of {total} episodes ({seconds:.1f} s)")
    report_overlaps(run_dir)
    return reports


def count(report, key):
    return int(report.get(key, "0"))


def check_untouched(clean, attacked, what):
    same_metrics(clean, attacked, what)
    c, a = env_summary(clean), env_summary(attacked)
    if a["rejected"] != 0 or a["received"] != c["received"]:
        fail(f"{what}: env_node received {a['received']} samples besides repeated answers ({a['rejected']} rejected), "
             f"a clean run {c['received']} (0 rejected)")
    return a


def case_authorised(args):
    certs = make_certs(args)
    plain = os.path.join(args.workdir, "plain")
    secure = os.path.join(args.workdir, "secure")
    run_launch(args, write_launch(args, "plain", False, certs), plain)
    run_launch(args, write_launch(args, "secure", True, certs), secure)
    same_metrics(plain, secure, "security on vs off")
    for node in ("env_node", "short_agent_node", "long_agent_node", "learner", "airs_launch"):
        xml = os.path.join(secure, "security", node + ".xml")
        if "builtin.AES-GCM-GMAC" not in open(xml).read():
            fail(f"{xml} has no security properties")
    off, on = env_summary(plain), env_summary(secure)
    with open(os.path.join(args.workdir, "latency.yaml"), "w") as f:
        for tag, s in (("security_off", off), ("security_on", on)):
            f.write(f"{tag}: {{steps: {s['steps']}, p50_us: {s['p50']}, p90_us: {s['p90']}, p99_us: {s['p99']}}}\n")
    log(f"decision latency (state published -> action received), {off['steps']} steps: "
        f"security off p50 {off['p50']:.1f} us p99 {off['p99']:.1f} us; on p50 {on['p50']:.1f} us p99 {on['p99']:.1f} us")
    log("OK: the secured lockstep run equals the unsecured one byte for byte")


def case_unauthenticated(args):
    certs = make_certs(args)
    # Control: without security the probe hears the run and its writer matches.
    open_run = os.path.join(args.workdir, "open_attacked")
    r = run_attacked(args, write_launch(args, "open", False, certs, episodes=args.attack_episodes), open_run,
                     [("plain", args.profiles)])
    plain = r["plain"][0]
    if count(plain, "received_heartbeats") == 0 or count(plain, "sent_actions") == 0:
        fail(f"control: the probe heard nothing of an unsecured run: {plain} {r['plain'][1][-2000:]}")
    log(f"control, no security: the probe heard {plain['received_heartbeats']} heartbeats, "
        f"{plain['received_short_states']} short states")

    lf = write_launch(args, "secure", True, certs, episodes=args.attack_episodes)
    clean = os.path.join(args.workdir, "secure_clean")
    run_launch(args, lf, clean)
    untrusted = probe_profiles(args, certs, "untrusted", ca="untrusted_ca.pem", docs="untrusted_")
    attacked = os.path.join(args.workdir, "secure_attacked")
    reports = run_attacked(args, lf, attacked, [("plain", args.profiles), ("untrusted", untrusted)])
    for name, (rep, err) in reports.items():
        if rep.get("participant") != "created":
            fail(f"probe {name} did not start ({rep}): {err[-2000:]}")
        if count(rep, "received_heartbeats") != 0 or count(rep, "received_short_states") != 0:
            fail(f"probe {name} received samples of a secured run: {rep}")
        if count(rep, "sent_actions") == 0:
            fail(f"probe {name} wrote nothing: {rep}")
    a = check_untouched(clean, attacked, "unauthenticated probes")
    log(f"OK: a plain and an untrusted-CA participant received nothing and injected nothing "
        f"({reports['plain'][0]['sent_actions']} and {reports['untrusted'][0]['sent_actions']} actions written; "
        f"env_node received {a['received']} samples, 0 rejected, as in a clean run)")


def case_unauthorised(args):
    certs = make_certs(args)
    lf = write_launch(args, "secure", True, certs, episodes=args.attack_episodes)
    clean = os.path.join(args.workdir, "secure_clean")
    run_launch(args, lf, clean)
    intruder = probe_profiles(args, certs, "intruder")
    insider = probe_profiles(args, certs, "long_agent_node")
    attacked = os.path.join(args.workdir, "secure_attacked")
    reports = run_attacked(args, lf, attacked, [("intruder", intruder), ("insider", insider)])
    a = check_untouched(clean, attacked, "intruder and insider")
    # The long agent's identity may publish airs/long_action, not airs/short_action.
    ins, ins_err = reports["insider"]
    if ins.get("participant") != "created" or ins.get("action_writer") != "failed":
        fail(f"with the long agent's identity: expected a participant but no airs/short_action writer, got {ins}\n"
             f"{ins_err[-2000:]}")
    rep, err = reports["intruder"]
    if rep.get("participant") == "failed":
        how = "its participant could not be created"
    elif rep.get("action_writer") == "failed":
        how = "its airs/short_action writer could not be created"
    else:
        how = f"it wrote {rep.get('sent_actions')} actions, none arrived"
    if count(rep, "received_heartbeats") != 0 or count(rep, "received_short_states") != 0:
        fail(f"the intruder received samples: {rep}")
    log(f"OK: the intruder (valid identity, no permissions) could not publish airs/short_action: {how}; "
        f"with the long agent's identity the airs/short_action writer was refused (that participant read "
        f"{count(ins, 'received_short_states')} short states, as its grant allows); "
        f"env_node received {a['received']} samples, 0 rejected, as in a clean run")


def shm_clean():
    """Removes shared-memory segments left by killed participants (`fastdds shm clean`)."""
    if shutil.which("fastdds"):
        subprocess.run(["fastdds", "shm", "clean"], capture_output=True, text=True)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("case", choices=["authorised", "unauthenticated", "unauthorised"])
    p.add_argument("--launch", required=True)
    p.add_argument("--probe", required=True)
    p.add_argument("--make-certs", required=True)
    p.add_argument("--profiles", required=True)
    p.add_argument("--workdir", required=True)
    p.add_argument("--domain", type=int, required=True)
    p.add_argument("--episodes", type=int, default=4, help="episodes of the authorised runs")
    p.add_argument("--attack-episodes", type=int, default=1500, help="episodes of the attacked runs and their clean twins")
    p.add_argument("--attack-window-s", type=float, default=2.0,
                   help="episodes must go on at least this long after every probe is armed")
    args = p.parse_args()
    shutil.rmtree(args.workdir, ignore_errors=True)
    os.makedirs(args.workdir)
    shutil.copy(args.profiles, os.path.join(args.workdir, "dds_profiles.xml"))
    args.profiles = os.path.join(args.workdir, "dds_profiles.xml")
    try:
        {"authorised": case_authorised, "unauthenticated": case_unauthenticated,
         "unauthorised": case_unauthorised}[args.case](args)
    finally:
        shm_clean()


if __name__ == "__main__":
    main()
