#!/usr/bin/env python3
"""System tests of airs_record, airs_replay and airs_monitor against the real
service, run through the launcher. Python standard library only (sqlite3).

usage: record_test.py CASE --launch BIN --record BIN --replay BIN --monitor BIN
                      --learner BIN --source DIR --workdir DIR --domain N

CASE is one of
  lockstep_counts  a one-episode lockstep run of launch/local.yaml with the recorder as a node
                   of the launch file: the file is well formed (WAL, the documented tables),
                   every topic's count equals what the env published, every payload decodes
                   as CDR with this run's header and seq 1..n (a state written again, and its
                   second answer, recorded as copies and counted), the step outcomes' rewards equal
                   the env's metrics file, and metadata.yaml agrees with the database
  sigkill          the recorder is killed with SIGKILL mid-run: the file opens, passes
                   SQLite's integrity check, holds at least the rows committed before the kill
                   as a gap-free prefix of every topic (a state written again, or an answer sent
                   again, counted once), and --reindex writes its metadata.yaml
  replay_learner   the step and long outcomes of a recorded run replayed --fast into a fresh
                   learner give an intake (the sequence ledgers and the per-actor content
                   digests in checkpoints/learner.ckpt) equal to the original learner's
  monitor          against a running service: `echo` prints JSON lines of this run's samples
                   (summarised and --full), `hz` prints rates and latencies, `list` shows the
                   contract's topics with their publishers
"""
import argparse
import json
import os
import re
import shutil
import signal
import sqlite3
import struct
import subprocess
import sys
import time
import zlib

TOPICS = ["airs/long_state", "airs/long_action", "airs/short_state", "airs/short_action", "airs/step_outcome",
          "airs/long_outcome", "airs/policy_weights", "airs/run_control", "airs/heartbeat"]
DATA_TOPICS = TOPICS[:6]
TYPES = {t: "airs::msg::" + "".join(w.capitalize() for w in t.split("/")[1].split("_")) for t in TOPICS}
# The recorder is ready only once the env's, the agents' and the launcher's writers are matched.
WAIT_TOPICS = "long_state,long_action,short_state,short_action,step_outcome,long_outcome,run_control"


def fail(msg):
    print("record_test: FAIL: " + msg)
    sys.exit(1)


def env():
    return dict(os.environ, SKIP_DEFAULT_XML="1")


def contract_version(source):
    text = open(os.path.join(source, "idl", "airs_mec.idl")).read()
    return int(re.search(r"AIRS_CONTRACT_VERSION\s*=\s*(\d+)", text).group(1))


# The model-based agents: a learner that only stores (no training), whatever local.yaml's agents are.
NOT_LEARNED = {"short_agent_node": {"policy": "model_based"}, "long_agent_node": {"policy": "fixed"}}


def write_launch(args, name, recorder_args=None, sections=None):
    """launch/local.yaml with an absolute scenario_from and, optionally, airs_record as a node
    and other values for some keys of its node sections ({section: {key: value}})."""
    text = open(os.path.join(args.source, "launch", "local.yaml")).read()
    for section, values in (sections or {}).items():
        for key, value in values.items():
            text, n = re.subn(rf"(?m)^({section}:\n(?:(?:[ #].*)?\n)*?  {key}:)[ \t]*[^ \t\n#]+",
                              rf"\g<1> {value}", text)
            if n != 1:
                fail(f"launch/local.yaml has no {section}.{key} to set")
    paper = os.path.join(args.source, "launch", "paper.yaml")
    text, n = re.subn(r"(?m)^scenario_from:\s*\S+", "scenario_from: " + paper, text)
    if n != 1:
        fail("launch/local.yaml has no 'scenario_from:' line")
    if recorder_args is not None:
        entry = ("    - {name: airs_record, per_actor: false, exe: %s, args: [%s]}\n"
                 % (args.record, ", ".join(json.dumps(a) for a in recorder_args)))
        text, n = re.subn(r"(?m)^(    - \{name: learner[^\n]*\n)", lambda m: m.group(1) + entry, text)
        if n != 1:
            fail("launch/local.yaml has no learner node entry to put the recorder after")
    path = os.path.join(args.workdir, name)
    with open(path, "w") as f:
        f.write(text)
    return path


def launch_cmd(args, launch_file, run_dir, episodes):
    return [args.launch, launch_file, "--episodes", str(episodes), "--domain", str(args.domain),
            "--run-dir", run_dir, "--quiet"]


def run_launch(args, launch_file, run_dir, episodes, timeout=240):
    shutil.rmtree(run_dir, ignore_errors=True)
    cmd = launch_cmd(args, launch_file, run_dir, episodes)
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env())
    if res.returncode != 0:
        fail(f"{' '.join(cmd)} exited {res.returncode}\n{res.stderr[-3000:]}")
    return res


def run_id_of(run_dir):
    return int(re.search(r"^run_id: (\d+)", open(os.path.join(run_dir, "run.yaml")).read(), re.M).group(1))


def yaml_int(path, key):
    return int(re.search(rf"^{key}: (\d+)", open(path).read(), re.M).group(1))


def scenario_clock(run_dir):
    text = open(os.path.join(run_dir, "config.yaml")).read()
    j = int(re.search(r"short_per_long: (\d+)", text).group(1))
    i = int(re.search(r"long_per_episode: (\d+)", text).group(1))
    return j, i


class Cdr:
    """XCDR1 little-endian reader; alignment counts from the end of the 4-byte encapsulation."""

    def __init__(self, data):
        if len(data) < 4 or data[0] != 0 or data[1] != 1:
            raise ValueError(f"not a CDR_LE payload (encapsulation {data[:4].hex()})")
        self.b, self.p = data, 4

    def _get(self, fmt, size):
        self.p += (-(self.p - 4)) % size
        v = struct.unpack_from("<" + fmt, self.b, self.p)[0]
        self.p += size
        return v

    def u32(self): return self._get("I", 4)
    def i32(self): return self._get("i", 4)
    def u64(self): return self._get("Q", 8)
    def f64(self): return self._get("d", 8)
    def boolean(self): return self._get("?", 1)

    def seq(self, fmt, size):
        n = self.u32()
        return [self._get(fmt, size) for _ in range(n)]

    def header(self):
        return {"contract_version": self.u32(), "run_id": self.u64(), "actor_id": self.u32(), "episode": self.i32(),
                "long_index": self.i32(), "short_index": self.i32(), "seq": self.u64(), "stamp_ns": self.u64()}


def decode_step_outcome(data):
    c = Cdr(data)
    o = {"header": c.header(), "num_ues": c.u32(), "ap_antennas": c.u32(), "airs_elements": c.u32()}
    o["workload_bits"] = c.seq("d", 8)
    o["h_as"] = c.seq("f", 4)
    o["h_ua"] = c.seq("f", 4)
    o["prev_rate_bps"] = c.seq("d", 8)
    o["airs_position_m"] = [c.f64() for _ in range(3)]
    o["airs_grid_index"] = c.i32()
    o["offload_ratio"] = c.seq("d", 8)
    o["airs_phase"] = c.seq("d", 8)
    o["policy_version"] = c.u64()
    for k in ("sinr", "rate_bps", "latency_s", "energy_j", "utility", "r_out"):
        o[k] = c.seq("d", 8)
    o["reward"] = c.f64()
    o["episode_end"] = c.boolean()
    if c.p != len(data):
        raise ValueError(f"StepOutcome payload has {len(data) - c.p} trailing bytes")
    return o


def open_db(path, readonly=False):
    if readonly:
        return sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=5)
    return sqlite3.connect(path, timeout=5)


def check_layout(db):
    cols = lambda t: [r[1] for r in db.execute(f"PRAGMA table_info({t})")]
    if cols("topics") != ["id", "name", "type", "serialization_format", "offered_qos_profiles"]:
        fail(f"topics columns {cols('topics')}")
    if cols("messages") != ["id", "topic_id", "timestamp", "source_timestamp", "data", "crc32"]:
        fail(f"messages columns {cols('messages')}")
    ok = db.execute("PRAGMA integrity_check").fetchone()[0]
    if ok != "ok":
        fail(f"integrity_check: {ok}")


def topic_rows(db):
    return {name: (tid, typ, fmt, qos) for tid, name, typ, fmt, qos in
            db.execute("SELECT id, name, type, serialization_format, offered_qos_profiles FROM topics")}


def headers_by_topic(db):
    out = {}
    for name, data in db.execute("SELECT t.name, m.data FROM messages m JOIN topics t ON t.id = m.topic_id "
                                 "ORDER BY m.timestamp, m.id"):
        out.setdefault(name, []).append(Cdr(data).header())
    return out


def metadata_counts(path):
    text = open(path).read()
    counts = {m.group(1): int(m.group(2)) for m in
              re.finditer(r"name: (\S+)\n(?:.*\n)*?\s+message_count: (\d+)", text)}
    return text, counts


def shm_clean():
    if shutil.which("fastdds"):
        subprocess.run(["fastdds", "shm", "clean"], capture_output=True, timeout=30)


# ---- (a) ---------------------------------------------------------------------

def case_lockstep_counts(args):
    lf = write_launch(args, "counts.yaml", ["--wait-topics", WAIT_TOPICS])
    rd = os.path.join(args.workdir, "counts")
    run_launch(args, lf, rd, episodes=1)
    rid = run_id_of(rd)
    version = contract_version(args.source)
    steps = yaml_int(os.path.join(rd, "env_node_0_summary.yaml"), "steps")
    j, i = scenario_clock(rd)
    if steps != j * i:
        fail(f"env ran {steps} steps, expected one episode of {i} x {j}")
    rec = os.path.join(rd, "recording")
    db_path = os.path.join(rec, "recording.db3")
    if not os.path.isfile(db_path):
        fail(f"no recording at {db_path}")
    db = open_db(db_path)
    check_layout(db)
    mode = db.execute("PRAGMA journal_mode").fetchone()[0]
    if mode != "wal":
        fail(f"journal_mode {mode}, expected wal")
    topics = topic_rows(db)
    if sorted(topics) != sorted(TOPICS):
        fail(f"topics table {sorted(topics)}")
    for name, (_, typ, fmt, qos) in topics.items():
        if typ != TYPES[name] or fmt != "cdr" or "reliability:" not in qos:
            fail(f"topic row of {name}: type {typ}, format {fmt}, qos {qos!r}")

    headers = headers_by_topic(db)
    want = {"airs/short_state": steps, "airs/short_action": steps, "airs/step_outcome": steps,
            "airs/long_state": i, "airs/long_action": i, "airs/long_outcome": i}
    # A state whose answer is late is written again, and an agent answers a
    # state it has answered again: the recording holds every copy.
    again = {"airs/short_state": yaml_int(os.path.join(rd, "env_node_0_summary.yaml"), "short_states_resent"),
             "airs/long_state": yaml_int(os.path.join(rd, "env_node_0_summary.yaml"), "long_states_resent"),
             "airs/short_action": yaml_int(os.path.join(rd, "short_agent_0_summary.yaml"), "answers_resent"),
             "airs/long_action": yaml_int(os.path.join(rd, "long_agent_0_summary.yaml"), "answers_resent")}
    for name, n in want.items():
        got = headers.get(name, [])
        if len(got) != n + again.get(name, 0):
            fail(f"{name}: {len(got)} messages recorded, the env published {n} (and {again.get(name, 0)} copies)")
        seqs = [h["seq"] for h in got]
        if list(dict.fromkeys(seqs)) != list(range(1, n + 1)):
            fail(f"{name}: seqs in receive order {seqs[:10]}..., expected 1..{n}")
        for h in got:
            if h["contract_version"] != version or h["run_id"] != rid or h["actor_id"] != 0:
                fail(f"{name}: header {h} is not of run {rid}, actor 0, contract {version}")
    nodes = {m.group(1) for m in re.finditer(r"- name: (\S+)", open(os.path.join(rd, "run.yaml")).read())}
    if not headers.get("airs/heartbeat"):
        fail("no heartbeats recorded")
    if any(h["run_id"] != rid for h in headers["airs/heartbeat"]):
        fail("a heartbeat of another run was recorded")
    commands = [struct.unpack_from("<I", d, 4 + 48)[0] for (d,) in db.execute(
        "SELECT data FROM messages WHERE topic_id = ?", (topics["airs/run_control"][0],))]
    if 0 not in commands:
        fail(f"RUN_START not recorded (run_control commands {commands})")

    # The payloads are the env's samples: rewards equal its metrics file bit for bit.
    rewards = []
    for (data,) in db.execute("SELECT data FROM messages WHERE topic_id = ? ORDER BY timestamp, id",
                              (topics["airs/step_outcome"][0],)):
        o = decode_step_outcome(data)
        k, m, na = o["num_ues"], o["ap_antennas"], o["airs_elements"]
        if len(o["h_as"]) != 2 * na * m or len(o["h_ua"]) != 2 * na * k or len(o["sinr"]) != k:
            fail(f"step outcome sizes: K {k}, M {m}, N_A {na}, h_as {len(o['h_as'])}, h_ua {len(o['h_ua'])}")
        rewards.append(o["reward"])
    with open(os.path.join(rd, "metrics", "steps_actor0.csv")) as f:
        head = f.readline().strip().split(",")
        col = head.index("reward")
        csv_rewards = [float(line.split(",")[col]) for line in f if line.strip()]
    if rewards != csv_rewards:
        bad = next(n for n, (a, b) in enumerate(zip(rewards, csv_rewards + [None] * len(rewards))) if a != b)
        fail(f"step {bad}: recorded reward {rewards[bad]} != metrics {csv_rewards[bad] if bad < len(csv_rewards) else None}")

    # metadata.yaml agrees with the database.
    text, counts = metadata_counts(os.path.join(rec, "metadata.yaml"))
    sql = {name: n for name, n in db.execute(
        "SELECT t.name, COUNT(m.id) FROM topics t LEFT JOIN messages m ON m.topic_id = t.id GROUP BY t.id")}
    if counts != sql:
        fail(f"metadata.yaml counts {counts} != database {sql}")
    t0, t1, total = db.execute("SELECT MIN(timestamp), MAX(timestamp), COUNT(*) FROM messages").fetchone()
    for key, value in (("finalized", "true"), ("run_id", str(rid)), ("contract_version", str(version)),
                       ("message_count", str(total))):
        if not re.search(rf"^  {key}: {value}$", text, re.M):
            fail(f"metadata.yaml: expected '{key}: {value}'\n{text[:600]}")
    if f"duration: {{nanoseconds: {t1 - t0}}}" not in text:
        fail(f"metadata.yaml duration is not {t1 - t0} ns")
    if "airs_record" not in nodes:
        fail(f"run.yaml does not list the recorder: {nodes}")
    size = os.path.getsize(db_path)
    print(f"record_test: OK {steps} steps recorded: {sum(sql.values())} messages, "
          f"{size / 1e6:.2f} MB ({size / steps / 1e3:.1f} kB per step), counts {sql}")


# ---- (b) ---------------------------------------------------------------------

def case_sigkill(args):
    lf = write_launch(args, "sigkill.yaml")
    rd = os.path.join(args.workdir, "sigkill_run")
    rec = os.path.join(args.workdir, "sigkill_rec")
    shutil.rmtree(rd, ignore_errors=True)
    shutil.rmtree(rec, ignore_errors=True)
    db_path = os.path.join(rec, "recording.db3")
    recorder = subprocess.Popen([args.record, "-o", rec, "--domain", str(args.domain), "--profiles", args.profiles,
                                 "--batch-ms", "50"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                                env=env())
    launch = None
    try:
        deadline = time.time() + 30
        while not os.path.exists(db_path):
            if recorder.poll() is not None or time.time() > deadline:
                fail(f"the recorder did not create {db_path}: {recorder.stderr.read()}")
            time.sleep(0.05)
        launch = subprocess.Popen(launch_cmd(args, lf, rd, episodes=200), stdout=subprocess.DEVNULL,
                                  stderr=subprocess.PIPE, text=True, env=env())
        # Kill once some batches are committed and the run is going on.
        seen, deadline = 0, time.time() + 120
        while seen < 300:
            if time.time() > deadline or launch.poll() is not None:
                fail(f"the run did not get going (committed rows {seen}, launcher rc {launch.poll()})")
            try:
                seen = open_db(db_path, readonly=True).execute("SELECT COUNT(*) FROM messages").fetchone()[0]
            except sqlite3.Error:
                pass
            time.sleep(0.05)
        os.kill(recorder.pid, signal.SIGKILL)
        recorder.wait(timeout=30)
        if recorder.returncode != -signal.SIGKILL:
            fail(f"the recorder exited {recorder.returncode} before the kill")
        running = launch.poll() is None
    finally:
        if recorder.poll() is None:
            recorder.kill()
        if launch is not None and launch.poll() is None:
            launch.send_signal(signal.SIGINT)
            try:
                launch.wait(timeout=60)
            except subprocess.TimeoutExpired:
                launch.kill()
        shm_clean()

    db = open_db(db_path)
    check_layout(db)
    total = db.execute("SELECT COUNT(*) FROM messages").fetchone()[0]
    if total < seen:
        fail(f"{total} rows after the kill, {seen} were committed before it")
    version = contract_version(args.source)
    headers = headers_by_topic(db)
    for name in DATA_TOPICS:
        # A state whose answer was late is written again (and its answer
        # repeated): copies are recorded too, and collapse to one seq.
        seqs = list(dict.fromkeys(h["seq"] for h in headers.get(name, [])))
        if seqs != list(range(1, len(seqs) + 1)):
            fail(f"{name}: recorded seqs are not a gap-free prefix: {seqs[:5]}... ({len(seqs)} distinct)")
        if any(h["contract_version"] != version for h in headers.get(name, [])):
            fail(f"{name}: a payload with another contract version")
    if len(headers.get("airs/step_outcome", [])) == 0:
        fail("no step outcome survived the kill")
    meta = os.path.join(rec, "metadata.yaml")
    if "finalized: false" not in open(meta).read():
        fail("the provisional metadata.yaml of a killed recorder claims to be finalized")
    res = subprocess.run([args.record, "--reindex", rec], capture_output=True, text=True, timeout=60, env=env())
    if res.returncode != 0:
        fail(f"--reindex exited {res.returncode}: {res.stderr}")
    text, counts = metadata_counts(meta)
    sql = {name: n for name, n in db.execute(
        "SELECT t.name, COUNT(m.id) FROM topics t LEFT JOIN messages m ON m.topic_id = t.id GROUP BY t.id")}
    if counts != sql or not re.search(rf"^  message_count: {total}$", text, re.M):
        fail(f"reindexed metadata.yaml counts {counts} != database {sql}")
    print(f"record_test: OK killed with SIGKILL after {seen} committed rows: the file has {total} rows, "
          f"integrity ok, gap-free per topic; run still going at the kill: {running}")


# ---- (c) ---------------------------------------------------------------------

class Reader:
    def __init__(self, b, p=0):
        self.b, self.p = b, p

    def take(self, fmt):
        v = struct.unpack_from("<" + fmt, self.b, self.p)
        self.p += struct.calcsize("<" + fmt)
        return v[0] if len(v) == 1 else v

    def vec(self, fmt):
        n = self.take("Q")
        size = struct.calcsize("<" + fmt)
        if self.p + n * size > len(self.b):
            raise ValueError("vector runs past the end")
        v = self.b[self.p:self.p + n * size]
        self.p += n * size
        return n, bytes(v)


def parse_intake(section):
    """The learner's intake: the step ledger, the long ledger and per actor the digests of the step
    and long outcomes it took (learner/src/ledger.cpp); returns it and the bytes it took."""
    r = Reader(section)
    out = {}
    for name in ("step_ledger", "long_ledger"):
        ledger = {}
        for _ in range(r.take("Q")):
            actor = r.take("I")
            ledger[actor] = {"received": r.take("Q"), "duplicates": r.take("Q"), "seen": r.vec("B")}
        out[name] = ledger
    digest = {}
    for _ in range(r.take("Q")):
        actor = r.take("I")
        digest[actor] = {"step_outcomes": r.take("Q"), "long_outcomes": r.take("Q")}
    out["digest"] = digest
    return out, r.p


def read_checkpoint(path):
    """learner/src/checkpoint.cpp's file: magic AIRSCKP2, u64 n, payload, crc32; the payload is a u64
    length, the intake and the trainer's state (not compared)."""
    b = open(path, "rb").read()
    if b[:8] != b"AIRSCKP2":
        fail(f"{path}: magic {b[:8]!r}")
    n = struct.unpack_from("<Q", b, 8)[0]
    payload = b[16:16 + n]
    if len(payload) != n or struct.unpack_from("<I", b, 16 + n)[0] != zlib.crc32(payload):
        fail(f"{path}: truncated or bad CRC")
    m = struct.unpack_from("<Q", payload, 0)[0] if len(payload) >= 8 else len(payload)
    try:
        state, used = parse_intake(payload[8:8 + m])
    except (ValueError, struct.error) as e:
        fail(f"{path}: the intake does not parse ({e})")
    if used != m:
        fail(f"{path}: the intake has {m - used} bytes left over")
    return state


def unique_steps(state, actor):
    n, bits = state["step_ledger"].get(actor, {}).get("seen", (0, b""))
    return sum(bits[1:])


def case_replay_learner(args):
    # The intake is what is compared: the agents need not learn.
    lf = write_launch(args, "replay.yaml", ["--wait-topics", WAIT_TOPICS], sections=NOT_LEARNED)
    rd = os.path.join(args.workdir, "replay_orig")
    run_launch(args, lf, rd, episodes=2)
    rid = run_id_of(rd)
    steps = yaml_int(os.path.join(rd, "env_node_0_summary.yaml"), "steps")
    original = read_checkpoint(os.path.join(rd, "checkpoints", "learner.ckpt"))

    fresh = os.path.join(args.workdir, "replay_fresh")
    shutil.rmtree(fresh, ignore_errors=True)
    learner = subprocess.Popen([args.learner, "--config", os.path.join(rd, "config.yaml"), "--run-dir", fresh,
                                "--domain", str(args.domain), "--run-id", str(rid), "--actors", "1",
                                "--profiles", args.profiles], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                               text=True, env=env())
    try:
        res = subprocess.run([args.replay, os.path.join(rd, "recording"), "--fast", "--topics",
                              "airs/step_outcome,airs/long_outcome", "--wait-readers", "1", "--domain",
                              str(args.domain), "--profiles", args.profiles], capture_output=True, text=True,
                             timeout=180, env=env())
        if res.returncode != 0:
            fail(f"airs_replay exited {res.returncode}: {res.stderr[-2000:]}")
        learner.send_signal(signal.SIGTERM)
        _, err = learner.communicate(timeout=60)
        if learner.returncode != 0:
            fail(f"the fresh learner exited {learner.returncode}: {err[-2000:]}")
    finally:
        if learner.poll() is None:
            learner.kill()
        shm_clean()
    replayed = read_checkpoint(os.path.join(fresh, "checkpoints", "learner.ckpt"))
    if unique_steps(original, 0) != steps:
        fail(f"the original learner took {unique_steps(original, 0)} step outcomes, the env ran {steps}")
    if not original["digest"].get(0, {}).get("step_outcomes"):
        fail("the original learner's checkpoint has no digest of its step outcomes")
    for part in ("step_ledger", "long_ledger", "digest"):
        if replayed[part] != original[part]:
            a, b = original[part], replayed[part]
            diff = [(actor, k) for actor in set(a) | set(b) for k in set(a.get(actor, {})) | set(b.get(actor, {}))
                    if a.get(actor, {}).get(k) != b.get(actor, {}).get(k)]
            fail(f"{part} of the replayed learner differs from the original's at {sorted(diff)}")
    checked, flipped_row = check_crcs(args, os.path.join(rd, "recording"))
    print(f"record_test: OK the replay of {steps} step outcomes into a fresh learner gives the original "
          f"learner's ledgers and content digests ({res.stderr.strip().splitlines()[-1]}); the CRCs of all {checked} "
          f"messages match the documented formula, and one flipped bit in message {flipped_row} stops airs_replay")


def check_crcs(args, recording):
    """Every row's crc32 is docs/recording.md's formula; a copy with one bit flipped in a step outcome's
    payload is refused by airs_replay before it publishes anything."""
    db = sqlite3.connect(os.path.join(recording, "recording.db3"))
    n = 0
    for topic_id, ts, src, data, crc in db.execute("SELECT topic_id, timestamp, source_timestamp, data, crc32 FROM messages"):
        if zlib.crc32(struct.pack("<qqq", topic_id, ts, src), zlib.crc32(data)) != crc:
            fail(f"a message's crc32 {crc} is not the documented CRC of its row")
        n += 1
    row, = db.execute("SELECT m.id FROM messages m JOIN topics t ON t.id = m.topic_id WHERE t.name = 'airs/step_outcome' "
                      "ORDER BY m.id LIMIT 1 OFFSET 10").fetchone()
    db.close()
    bad = os.path.join(args.workdir, "recording_flipped")
    shutil.rmtree(bad, ignore_errors=True)
    shutil.copytree(recording, bad)
    db = sqlite3.connect(os.path.join(bad, "recording.db3"))
    data = bytearray(db.execute("SELECT data FROM messages WHERE id = ?", (row,)).fetchone()[0])
    data[len(data) // 2] ^= 0x04
    db.execute("UPDATE messages SET data = ? WHERE id = ?", (bytes(data), row))
    db.commit()
    if db.execute("PRAGMA integrity_check").fetchone()[0] != "ok":
        fail("the flipped copy does not pass SQLite's integrity check (the test means a flip SQLite cannot see)")
    db.close()
    res = subprocess.run([args.replay, bad, "--fast", "--wait-readers", "0", "--domain", str(args.domain),
                          "--profiles", args.profiles], capture_output=True, text=True, timeout=120, env=env())
    want = f"message {row} (topic id"
    if res.returncode != 1 or want not in res.stderr or "fails its CRC" not in res.stderr or "replaying" in res.stderr:
        fail(f"airs_replay of a recording with a flipped bit exited {res.returncode} (want 1, naming message {row}, "
             f"before replaying):\n{res.stderr[-2000:]}")
    shutil.rmtree(bad, ignore_errors=True)
    return n, row


# ---- (d) ---------------------------------------------------------------------

def monitor(args, *cmd, timeout=120):
    full = [args.monitor, *cmd, "--domain", str(args.domain), "--profiles", args.profiles]
    try:
        res = subprocess.run(full, capture_output=True, text=True, timeout=timeout, env=env())
    except subprocess.TimeoutExpired:
        fail(f"{' '.join(full)} printed nothing within {timeout} s: the service stopped stepping")
    if res.returncode != 0:
        fail(f"{' '.join(full)} exited {res.returncode}: {res.stderr[-2000:]}")
    return res.stdout


def json_lines(text, what):
    try:
        return [json.loads(line) for line in text.splitlines() if line.strip()]
    except json.JSONDecodeError as e:
        fail(f"{what}: not JSON lines ({e}):\n{text[:1000]}")


def case_monitor(args):
    # A long run: the learner checkpoints only at the end.
    lf = write_launch(args, "monitor.yaml", sections=dict(
        NOT_LEARNED, learner={"checkpoint_every_episodes": 0}))
    rd = os.path.join(args.workdir, "monitor_run")
    shutil.rmtree(rd, ignore_errors=True)
    launch = subprocess.Popen(launch_cmd(args, lf, rd, episodes=100000), stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, text=True, env=env())
    version = contract_version(args.source)
    try:
        # echo waits for samples, so it also waits for the run to start.
        outs = json_lines(monitor(args, "echo", "airs/step_outcome", "--count", "5"), "echo")
        if len(outs) != 5:
            fail(f"echo --count 5 printed {len(outs)} lines")
        rid = outs[0]["header"]["run_id"]
        seqs = [o["header"]["seq"] for o in outs]
        if any(b <= a for a, b in zip(seqs, seqs[1:])) or any(o["header"]["run_id"] != rid for o in outs):
            fail(f"echo: seqs {seqs} not increasing or mixed runs")
        o = outs[0]
        k, m, na = o["num_ues"], o["ap_antennas"], o["airs_elements"]
        if o["header"]["contract_version"] != version or not isinstance(o["reward"], float):
            fail(f"echo: bad sample {o}")
        if not isinstance(o["h_as"], dict) or o["h_as"]["len"] != 2 * na * m or len(o["sinr"]) != k:
            fail(f"echo: h_as should be summarised with len {2 * na * m}: {o['h_as']}")
        # Monitors come and go while the service runs, each a participant of
        # its own: the service must go on stepping (with reliable monitors,
        # Fast DDS 2.9.1 deadlocked env_node within one to five of these).
        last = seqs[-1]
        for cycle in range(4):
            again = json_lines(monitor(args, "echo", "airs/step_outcome", "--count", "5", timeout=30), "echo again")
            if len(again) != 5 or again[0]["header"]["seq"] <= last:
                fail(f"echo #{cycle + 2}: the service stopped stepping after a monitor left "
                     f"(seq {again[0]['header']['seq'] if again else None} after {last})")
            last = again[-1]["header"]["seq"]
        full = json_lines(monitor(args, "echo", "step_outcome", "--count", "1", "--full"), "echo --full")[0]
        if len(full["h_as"]) != 2 * na * m or len(full["h_ua"]) != 2 * na * k or len(full["airs_phase"]) != na:
            fail("echo --full: sequences not printed in full")
        hb = json_lines(monitor(args, "echo", "heartbeat", "--count", "3"), "echo heartbeat")
        if len(hb) != 3 or any(h["header"]["run_id"] != rid or not h["node"] for h in hb):
            fail(f"echo heartbeat: {hb}")

        rates = json_lines(monitor(args, "hz", "airs/step_outcome", "--duration", "3.5", "--json"), "hz --json")
        live = [r for r in rates if r.get("new")]
        if not live or any(r["topic"] != "airs/step_outcome" for r in rates):
            fail(f"hz printed no rate: {rates}")
        if not all(r["rate_hz"] > 0 and r["window"] >= 2 and r["latency_us"]["mean"] > 0 for r in live):
            fail(f"hz: rates or latencies missing: {live}")
        text = monitor(args, "hz", "short_state", "--duration", "2.5")
        if not re.search(r"^airs/short_state: [0-9.]+ Hz, latency mean [0-9.]+ us", text, re.M):
            fail(f"hz (text) printed no rate line:\n{text}")

        listed = {r["topic"]: r for r in json_lines(monitor(args, "list", "--duration", "2", "--json"), "list")}
        for t in DATA_TOPICS + ["airs/run_control", "airs/heartbeat"]:
            if t not in listed or listed[t]["type"] != TYPES[t] or listed[t]["publishers"] < 1:
                fail(f"list: {t} missing or without a publisher: {listed.get(t)}")
        if ("actor_0" not in listed["airs/step_outcome"]["partitions"] or listed["airs/step_outcome"]["subscribers"] < 1
                or listed["airs/heartbeat"]["publishers"] < 4):
            fail(f"list: partitions or heartbeat publishers wrong: {listed}")
        if launch.poll() is not None:
            fail(f"the service stopped before the monitors were done (rc {launch.returncode})")
    finally:
        if launch.poll() is None:
            launch.send_signal(signal.SIGINT)
            try:
                launch.wait(timeout=60)
            except subprocess.TimeoutExpired:
                launch.kill()
        shm_clean()
    print(f"record_test: OK monitor: echo {len(outs)} step outcomes of run {rid}, hz {live[-1]['rate_hz']:.0f} Hz "
          f"(latency mean {live[-1]['latency_us']['mean']:.0f} us), list {len(listed)} topics")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("case")
    for opt in ("--launch", "--record", "--replay", "--monitor", "--learner", "--source", "--workdir"):
        p.add_argument(opt, required=True)
    p.add_argument("--domain", type=int, required=True)
    args = p.parse_args()
    os.makedirs(args.workdir, exist_ok=True)
    # The profiles next to the generated launch files, where the nodes look for them.
    args.profiles = os.path.join(args.workdir, "dds_profiles.xml")
    shutil.copy(os.path.join(args.source, "launch", "dds_profiles.xml"), args.profiles)
    {"lockstep_counts": case_lockstep_counts, "sigkill": case_sigkill, "replay_learner": case_replay_learner,
     "monitor": case_monitor}[args.case](args)


if __name__ == "__main__":
    main()
