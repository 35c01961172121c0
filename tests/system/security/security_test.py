#!/usr/bin/env python3
"""DDS-Security of the service (docs/security.md), through the launcher.

usage: security_test.py CASE --launch BIN --probe BIN --make-certs SH --profiles XML --workdir DIR --domain N
                        [--episodes E]

The certificates are made afresh in WORKDIR/certs by scripts/security/make_certs.sh.

CASE is one of
  authorised       a lockstep run with `security: on` completes and gives byte-identical
                   metrics to the same run without security; prints (and writes to
                   WORKDIR/latency.yaml) env_node's decision latency with security off and on
  unauthenticated  during a secured run, a participant without security and one with an
                   identity of an untrusted CA (self-consistent documents of that CA) each
                   receive no sample and inject no action: env_node counts no extra sample, no
                   rejection, and the metrics equal a clean secured run's. Control: without
                   security the same probe hears the run.
  unauthorised     during a secured run, a participant with a valid identity but no
                   permissions cannot publish airs/short_action (its participant or its writer
                   cannot be created, or nothing it writes arrives), and one with the long
                   agent's identity (allowed airs/long_action) gets no airs/short_action writer;
                   metrics as above.
"""
import argparse
import filecmp
import os
import re
import shutil
import subprocess
import sys
import time

SCENARIO = """scenario:
  seed: {seed}
  sizes: {{ues: 2, ap_antennas: 4, airs_elements: 16, dirs_elements: 64}}
  clock: {{short_per_long: 5, long_per_episode: 4}}
  airs:
    initial_position_m: [0, 190, 100]
"""

LAUNCH = """launcher:
  domain: {domain}
  actors: 1
  mode: lockstep
  episodes: {episodes}
  start_timeout_s: 90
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
learner: {{replay_capacity: 2000}}
"""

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
        f.write(SCENARIO.format(seed=seed))
        f.write(LAUNCH.format(domain=args.domain, episodes=episodes or args.episodes, profiles=args.profiles,
                              security="on" if security else "off", certs=certs))
    return path


def env():
    return dict(os.environ, SKIP_DEFAULT_XML="1")


def run_launch(args, launch_file, run_dir, timeout=300):
    shutil.rmtree(run_dir, ignore_errors=True)
    cmd = [args.launch, launch_file, "--run-dir", run_dir, "--quiet"]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env())
    if res.returncode != 0:
        fail(f"{' '.join(cmd)} exited {res.returncode}\n{res.stdout[-3000:]}\n{res.stderr[-3000:]}")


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
    return {"steps": get("steps"), "received": get("received"), "rejected": get("rejected"),
            "p50": float(lat.group(1)), "p90": float(lat.group(2)), "p99": float(lat.group(3))}


def run_attacked(args, launch_file, run_dir, probes):
    """Runs the launcher; once the run id is known, starts each probe (name, profiles); returns their reports."""
    shutil.rmtree(run_dir, ignore_errors=True)
    launch = subprocess.Popen([args.launch, launch_file, "--run-dir", run_dir, "--quiet"], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True, env=env())
    started = []
    try:
        config = os.path.join(run_dir, "config.yaml")
        deadline = time.monotonic() + 30
        run_id = None
        while run_id is None and time.monotonic() < deadline and launch.poll() is None:
            if os.path.exists(config):
                m = re.search(r"\(run id (\d+)\)", open(config).read())
                run_id = m.group(1) if m else None
            time.sleep(0.05)
        if run_id is None:
            fail("the launcher wrote no run id")
        for name, profiles in probes:
            p = subprocess.Popen([args.probe, "--domain", str(args.domain), "--run-id", run_id, "--actor", "0",
                                  "--profiles", profiles, "--seconds", "600", "--ues", "2", "--airs-elements", "16"],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env())
            started.append((name, p))
        out, err = launch.communicate(timeout=300)
    finally:
        if launch.poll() is None:
            launch.terminate()
            launch.communicate(timeout=60)
        reports = {}
        for name, p in started:
            p.terminate()
            try:
                o, e = p.communicate(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
                o, e = p.communicate()
            reports[name] = (dict(line.split(" ", 1) for line in o.splitlines() if " " in line), e)
    if launch.returncode != 0:
        fail(f"the attacked run failed ({launch.returncode}):\n{err[-3000:]}")
    return reports


def count(report, key):
    return int(report.get(key, "0"))


def check_untouched(clean, attacked, what):
    same_metrics(clean, attacked, what)
    c, a = env_summary(clean), env_summary(attacked)
    if a["rejected"] != 0 or a["received"] != c["received"]:
        fail(f"{what}: env_node received {a['received']} samples ({a['rejected']} rejected), "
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
    r = run_attacked(args, write_launch(args, "open", False, certs), open_run, [("plain", args.profiles)])
    plain = r["plain"][0]
    if count(plain, "received_heartbeats") == 0 or count(plain, "sent_actions") == 0:
        fail(f"control: the probe heard nothing of an unsecured run: {plain} {r['plain'][1][-2000:]}")
    log(f"control, no security: the probe heard {plain['received_heartbeats']} heartbeats, "
        f"{plain['received_short_states']} short states")

    lf = write_launch(args, "secure", True, certs)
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
    lf = write_launch(args, "secure", True, certs)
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
        f"with the long agent's identity the airs/short_action writer was refused; "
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
    p.add_argument("--episodes", type=int, default=4)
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
