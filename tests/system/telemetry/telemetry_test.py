#!/usr/bin/env python3
"""System test of airs_telemetry: an AP's measured telemetry drives the learner with no env_node.

usage: telemetry_test.py FORMAT --bridge BIN --learner BIN --profiles XML --workdir DIR --domain N

FORMAT is csv or jsonl. The test writes a telemetry file of plausible rows
(2 episodes of I = 4 long intervals of J = 5 short ones, K = 2, M = 4, N_A = 16)
with bad rows of every kind mixed in, runs a learner (model-based agents in
the launch file, so it only stores) and the bridge with --stop-at-end, and
checks that
  - the bridge rejected exactly the bad rows, by line number and by kind, and
    logged each with the file name and line;
  - the learner stored exactly the good step outcomes (40) and the complete
    long intervals (8), each once, and rejected nothing;
  - a --check-only pass (no DDS) reports the same lines;
  - bounded input (--check-only): a 48 MB line is rejected as too_long while the
    bridge's peak RSS stays below the line's size, and 200 000 bad lines give a
    summary of a few kB (counts per kind, the first 1000 line numbers, five
    examples per kind).
"""
import argparse
import json
import math
import os
import random
import re
import resource
import shutil
import subprocess
import sys

K, M, NA, J, I, EPISODES = 2, 4, 16, 5, 4, 2
BANDWIDTH_HZ = 2.0e6

LAUNCH = f"""scenario:
  seed: 5
  sizes: {{ues: {K}, ap_antennas: {M}, airs_elements: {NA}, dirs_elements: 64}}
  clock: {{short_per_long: {J}, long_per_episode: {I}}}
  airs:
    initial_position_m: [0, 190, 100]
short_agent_node: {{policy: model_based}}
long_agent_node: {{policy: random}}
learner: {{}}
"""

COLUMNS = ["episode", "long_index", "short_index", "workload_bits", "h_as", "h_ua", "prev_rate_bps", "airs_position_m",
           "airs_grid_index", "offload_ratio", "airs_phase", "sinr", "rate_bps", "latency_s", "energy_j", "utility", "r_out",
           "reward", "episode_end", "g_last"]


def fail(msg):
    print("telemetry_test: FAIL: " + msg)
    sys.exit(1)


def good_rows(rng):
    """Plausible measurements, one dict per short interval, in clock order."""
    rows = []
    for e in range(EPISODES):
        prev_rate = [0.0] * K
        for i in range(I):
            grid = rng.randrange(0, 40)
            pos = [-250.0 + 50.0 * (grid % 11), -160.0 + 50.0 * (grid // 11), 100.0]
            g_last = [0.0] * (2 * M * K) if i == 0 else [rng.gauss(0, 1e-4) for _ in range(2 * M * K)]
            for j in range(J):
                sinr = [rng.uniform(1.0, 200.0) for _ in range(K)]
                rate = [BANDWIDTH_HZ * math.log2(1 + s) for s in sinr]
                work = [rng.uniform(2e5, 6e5) for _ in range(K)]
                ratio = [rng.random() for _ in range(K)]
                lat = [rng.uniform(0.01, 0.2) for _ in range(K)]
                en = [rng.uniform(1e-3, 5e-2) for _ in range(K)]
                util = [w / x for w, x in zip(work, en)]
                r_out = [-rng.random() * 0.3 for _ in range(K)]
                row = {
                    "episode": e, "long_index": i, "short_index": j,
                    "workload_bits": work,
                    "h_as": [rng.gauss(0, 1e-3) for _ in range(2 * NA * M)],
                    "h_ua": [rng.gauss(0, 1e-3) for _ in range(2 * NA * K)],
                    "prev_rate_bps": prev_rate,
                    "airs_position_m": pos, "airs_grid_index": grid,
                    "offload_ratio": ratio,
                    "airs_phase": [rng.uniform(0, 2 * math.pi) for _ in range(NA)],
                    "sinr": sinr, "rate_bps": rate, "latency_s": lat, "energy_j": en, "utility": util, "r_out": r_out,
                    "reward": sum(1e-7 * u + r for u, r in zip(util, r_out)),
                    "episode_end": i == I - 1 and j == J - 1,
                }
                if j == 0:
                    row["g_last"] = g_last
                rows.append(row)
                prev_rate = rate
    return rows


def num(x):
    return repr(float(x)) if isinstance(x, float) else str(x)


def csv_line(row):
    cells = []
    for c in COLUMNS:
        v = row.get(c, [])
        if isinstance(v, bool):
            cells.append("1" if v else "0")
        elif isinstance(v, list):
            cells.append(";".join(num(x) for x in v))
        else:
            cells.append(num(v))
    return ",".join(cells)


def json_line(row):
    return json.dumps(row)


def bad_rows(fmt, good):
    """(kind, text) pairs, each made from a good row; inserted after good row index 3*n."""
    base = good[7]
    line = csv_line if fmt == "csv" else json_line
    out = []

    def variant(**kw):
        r = dict(base)
        r.update(kw)
        return r

    out.append(("range", line(variant(offload_ratio=[0.5, 1.5]))))
    out.append(("size", line(variant(workload_bits=base["workload_bits"] + [1e5]))))
    out.append(("size", line(variant(h_as=base["h_as"][:-1]))))
    out.append(("range", line(variant(r_out=[0.5, -0.1]))))
    out.append(("range", line(variant(airs_grid_index=100000))))
    out.append(("range", line(variant(long_index=I))))
    out.append(("order", None))  # a repeat of the good row before it (filled in below)
    # Far beyond the line limit the bridge derives from the scenario (about 80 kB here).
    out.append(("too_long", line(variant(h_as=base["h_as"] * 200))))
    if fmt == "csv":
        cells = csv_line(base).split(",")
        out.append(("fields", ",".join(cells[:-1])))
        out.append(("fields", csv_line(base) + ",7"))
        cells_nan = list(cells)
        cells_nan[COLUMNS.index("sinr")] = "nan;3.0"
        out.append(("non_finite", ",".join(cells_nan)))
        cells_txt = list(cells)
        cells_txt[COLUMNS.index("reward")] = "n/a"
        out.append(("number", ",".join(cells_txt)))
        cells_txt = list(cells)
        cells_txt[COLUMNS.index("short_index")] = "2.5"
        out.append(("number", ",".join(cells_txt)))
    else:
        r = dict(base)
        del r["reward"]
        out.append(("fields", json.dumps(r)))
        out.append(("fields", json.dumps(variant(extra=1))))
        # JSON has no NaN or infinity: both spellings are malformed JSON, as is a number beyond a double.
        out.append(("syntax", json.dumps(variant(reward=1.0)).replace('"reward": 1.0', '"reward": 1e999')))
        out.append(("syntax", json.dumps(variant(reward=1.0)).replace('"reward": 1.0', '"reward": NaN')))
        out.append(("number", json.dumps(variant(reward="n/a"))))
        out.append(("syntax", json.dumps(base)[:-20]))
    return out


def write_file(path, fmt, rng):
    good = good_rows(rng)
    bad = bad_rows(fmt, good)
    lines, expected = [], []  # expected: (line number, kind)
    lines.append("# measured telemetry of AP test-1 (generated)")
    if fmt == "csv":
        lines.append(",".join(COLUMNS))
    bad_iter = iter(bad)
    for n, row in enumerate(good):
        text = csv_line(row) if fmt == "csv" else json_line(row)
        lines.append(text)
        if n % 3 == 2 or n == len(good) - 1:
            item = next(bad_iter, None)
            if item is not None:
                kind, bad_text = item
                if bad_text is None:
                    bad_text = text  # the same clock as the row just accepted
                lines.append(bad_text)
                expected.append((len(lines), kind))
        if n == 20:
            lines.append("")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    if len(expected) != len(bad):
        fail("generator: not every bad row was placed")
    return len(good), expected


def read_summary(path):
    text = open(path).read()
    def get(key):
        m = re.search(rf"^{key}: (.*)$", text, re.M)
        if not m:
            fail(f"{path} has no '{key}'\n{text}")
        return m.group(1)
    kinds = {k.strip(): int(v) for k, v in (kv.split(":") for kv in get("rejected_by_kind").strip("{}").split(","))}
    lines = [int(x) for x in get("rejected_lines").strip("[]").split(",") if x.strip()]
    published = {k.strip(): int(v) for k, v in (kv.split(":") for kv in get("published").strip("{}").split(","))}
    return {"accepted": int(get("accepted")), "kinds": kinds, "lines": lines, "published": published,
            "long_incomplete": int(get("long_incomplete"))}


BIG_LINE_BYTES = 48 << 20
BAD_LINES = 200000


def check_bounded(args, launch, env, fmt):
    """A huge line and very many bad lines: the bridge's memory and its summary stay small."""
    path = os.path.join(args.workdir, f"bounded.{fmt}")
    with open(path, "w") as f:
        if fmt == "csv":
            f.write(",".join(COLUMNS) + "\n")
            chunk = "0.5;" * (1 << 18)
            f.write("0,0,0,1;2,")
        else:
            chunk = "0.5, " * (1 << 18)
            f.write('{"episode": 0, "h_as": [')
        for _ in range(BIG_LINE_BYTES // len(chunk) + 1):
            f.write(chunk)
        f.write("0\n")
        f.write(("x\n" if fmt == "csv" else "[\n") * BAD_LINES)
    summary = os.path.join(args.workdir, "bounded_summary.yaml")
    res = subprocess.run([args.bridge, "--config", launch, "--file", path, "--check-only", "--summary", summary],
                         capture_output=True, text=True, timeout=120, env=env)
    peak_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    os.remove(path)
    if res.returncode != 0:
        fail(f"--check-only of the huge file exited {res.returncode}\n{res.stderr[-3000:]}")
    if peak_kb * 1024 >= BIG_LINE_BYTES:
        fail(f"the bridge's peak RSS was {peak_kb} kB reading a {BIG_LINE_BYTES >> 20} MB line: it held the line")
    first = 2 if fmt == "csv" else 1
    rep = read_summary(summary)
    many = "fields" if fmt == "csv" else "syntax"
    if {k: v for k, v in rep["kinds"].items() if v} != {"too_long": 1, many: BAD_LINES}:
        fail(f"huge file: rejections by kind {rep['kinds']}, expected too_long 1 and {many} {BAD_LINES}")
    if rep["lines"][:2] != [first, first + 1] or len(rep["lines"]) != 1000:
        fail(f"huge file: the summary lists {len(rep['lines'])} lines starting {rep['lines'][:3]}, expected the first 1000")
    text = open(summary).read()
    if f"rejected_lines_not_listed: {BAD_LINES + 1 - 1000}\n" not in text:
        fail(f"huge file: the summary does not count the lines it leaves out\n{text[:2000]}")
    if text.count("{line: ") != 6 or f"- {{line: {first}, why: \"longer than" not in text:
        fail(f"huge file: expected five examples of {many} and one of too_long\n{text[:3000]}")
    if len(text) > 16384:
        fail(f"huge file: the summary has {len(text)} bytes")
    if not re.search(rf"bounded\.{fmt}:{first}: row rejected \(too_long\)", res.stderr):
        fail(f"huge file: the over-long line was not logged by file and line\n{res.stderr[-2000:]}")
    log_bytes = len(res.stderr)
    if log_bytes > 65536:
        fail(f"huge file: {log_bytes} bytes of log for {BAD_LINES} bad lines")
    return peak_kb, len(text)


def learner_counts(run_dir):
    text = open(os.path.join(run_dir, "learner_summary.yaml")).read()
    m = re.search(r"- actor: 0\n\s+step_outcomes: \{([^}]*)\}\n\s+long_outcomes: \{([^}]*)\}", text)
    if not m:
        fail(f"learner summary has no actor 0:\n{text}")
    parse = lambda s: {k.strip(): int(v) for k, v in (kv.split(":") for kv in s.split(","))}
    rej = int(re.search(r"^rejected: (\d+)", text, re.M).group(1))
    return parse(m.group(1)), parse(m.group(2)), rej


def check_report(tag, rep, n_good, expected):
    want_lines = [ln for ln, _ in expected]
    if rep["lines"] != want_lines:
        fail(f"{tag}: rejected lines {rep['lines']}, expected {want_lines}")
    want_kinds = {}
    for _, kind in expected:
        want_kinds[kind] = want_kinds.get(kind, 0) + 1
    got_kinds = {k: v for k, v in rep["kinds"].items() if v}
    if got_kinds != want_kinds:
        fail(f"{tag}: rejections by kind {got_kinds}, expected {want_kinds}")
    if rep["accepted"] != n_good:
        fail(f"{tag}: accepted {rep['accepted']} rows, expected {n_good}")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("format", choices=["csv", "jsonl"])
    p.add_argument("--bridge", required=True)
    p.add_argument("--learner", required=True)
    p.add_argument("--profiles", required=True)
    p.add_argument("--workdir", required=True)
    p.add_argument("--domain", type=int, required=True)
    args = p.parse_args()
    shutil.rmtree(args.workdir, ignore_errors=True)
    os.makedirs(args.workdir)
    shutil.copy(args.profiles, os.path.join(args.workdir, "dds_profiles.xml"))
    launch = os.path.join(args.workdir, "launch.yaml")
    with open(launch, "w") as f:
        f.write(LAUNCH)
    tel = os.path.join(args.workdir, f"ap_telemetry.{args.format}")
    n_good, expected = write_file(tel, args.format, random.Random(1234))
    n_long = EPISODES * I
    env = dict(os.environ, SKIP_DEFAULT_XML="1")
    run_id = str(4200 + args.domain)

    # The file alone, no DDS.
    check_sum = os.path.join(args.workdir, "check_only.yaml")
    res = subprocess.run([args.bridge, "--config", launch, "--file", tel, "--check-only", "--summary", check_sum],
                         capture_output=True, text=True, timeout=60, env=env)
    if res.returncode != 0:
        fail(f"--check-only exited {res.returncode}\n{res.stderr[-3000:]}")
    check_report("check-only", read_summary(check_sum), n_good, expected)
    peak_kb, summary_bytes = check_bounded(args, launch, env, args.format)

    # Bridge -> learner over DDS.
    rd = os.path.join(args.workdir, "run")
    common = ["--config", launch, "--run-dir", rd, "--domain", str(args.domain), "--run-id", run_id]
    learner = subprocess.Popen([args.learner, *common, "--actors", "1"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, env=env)
    try:
        bridge = subprocess.run([args.bridge, *common, "--actor", "0", "--file", tel, "--stop-at-end",
                                 "--wait-timeout-s", "60"], capture_output=True, text=True, timeout=180, env=env)
        l_out, l_err = learner.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        learner.kill()
        learner.communicate()
        fail("the bridge or the learner did not finish")
    if bridge.returncode != 0:
        fail(f"airs_telemetry exited {bridge.returncode}\n{bridge.stderr[-3000:]}")
    if learner.returncode != 0:
        fail(f"learner exited {learner.returncode}\n{l_err[-3000:]}")

    rep = read_summary(os.path.join(rd, "telemetry_summary.yaml"))
    check_report("bridge", rep, n_good, expected)
    name = os.path.basename(tel)
    for ln, kind in expected:
        if not re.search(rf"{re.escape(name)}:{ln}: row rejected \({kind}\)", bridge.stderr):
            fail(f"the bridge did not log line {ln} ({kind}) with the file name:\n{bridge.stderr[-3000:]}")
    if rep["published"]["step_outcome"] != n_good or rep["published"]["short_state"] != n_good:
        fail(f"bridge published {rep['published']}, expected {n_good} short states and step outcomes")
    if rep["published"]["long_outcome"] != n_long or rep["published"]["long_state"] != n_long or rep["long_incomplete"]:
        fail(f"bridge published {rep['published']} ({rep['long_incomplete']} incomplete), expected {n_long} long states/outcomes")

    short, long_, rejected = learner_counts(rd)
    if short["received"] != n_good or short["unique"] != n_good or short["duplicates"] or short["missing"]:
        fail(f"learner step ledger {short}, expected exactly the {n_good} good rows once each")
    if long_["received"] != n_long or long_["unique"] != n_long or long_["duplicates"] or long_["missing"]:
        fail(f"learner long ledger {long_}, expected {n_long} long outcomes once each")
    if rejected != 0:
        fail(f"the learner rejected {rejected} samples of the bridge")
    print(f"telemetry_test: OK {args.format}: {len(expected)} bad rows rejected by line and kind "
          f"{sorted(set(k for _, k in expected))}; the learner stored the {n_good} good step outcomes and {n_long} long outcomes; "
          f"a {BIG_LINE_BYTES >> 20} MB line and {BAD_LINES} bad lines: peak RSS {peak_kb} kB, summary {summary_bytes} bytes")


if __name__ == "__main__":
    main()
