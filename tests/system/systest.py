"""What the Python system tests share: failures and skips, polling, the processes still alive, the small
scenario their launch files use, and the YAML the tools write (read as text, one line at a time, because the tests must not trust a YAML library
to read what the tools were meant to write)."""
import os
import re
import shutil
import subprocess
import sys
import time

SKIP = 77  # ctest's SKIP_RETURN_CODE for every system test


def small_scenario(seed, ap_antennas=4, radio=""):
    """The scenario section of the system tests' launch files: 2 UEs, `ap_antennas` AP antennas, a 16-element
    AIRS, a 64-element DIRS, 5 short intervals a long one and 4 long ones an episode (a run of a few episodes
    takes seconds). `radio`: the lines of a radio section, indented by four, or ""."""
    return (f"scenario:\n  seed: {seed}\n"
            f"  sizes: {{ues: 2, ap_antennas: {ap_antennas}, airs_elements: 16, dirs_elements: 64}}\n"
            "  clock: {short_per_long: 5, long_per_episode: 4}\n"
            + (f"  radio:\n{radio}" if radio else "")
            + "  airs:\n    initial_position_m: [0, 190, 100]\n")


class Failure(Exception):
    pass


def check(cond, what):
    if not cond:
        raise Failure(what)


def skip(msg):
    print(f"SKIP: {msg}", flush=True)
    sys.exit(SKIP)


def run_launch(launch, launch_file, run_dir, fail, extra=(), fresh=True, timeout=600):
    """airs_launch on `launch_file` into `run_dir` (emptied first unless not `fresh`), quiet, without the
    default Fast DDS XML; `fail(message)` with the command and the ends of its output unless it exits 0."""
    if fresh:
        shutil.rmtree(run_dir, ignore_errors=True)
    cmd = [launch, launch_file, "--run-dir", run_dir, "--quiet", *extra]
    env = dict(os.environ, SKIP_DEFAULT_XML="1")
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    if res.returncode != 0:
        fail(f"{' '.join(cmd)} exited {res.returncode}\n{res.stdout[-3000:]}\n{res.stderr[-3000:]}")
    return res


def wait_for(cond, timeout_s, what, step=0.1):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if cond():
            return
        time.sleep(step)
    raise Failure("timed out waiting for " + what)


def run(cmd, timeout, env=None):
    """Runs CMD, echoing it and its output; (exit code, output)."""
    print("+ " + " ".join(cmd), flush=True)
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=timeout, env=env)
    sys.stdout.write(p.stdout)
    return p.returncode, p.stdout


def processes_mentioning(text):
    """[(pid, command line)] of the live (not zombie) processes other than this one whose command line holds TEXT."""
    found = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit() or int(pid) == os.getpid():
            continue
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                cmd = f.read().replace(b"\0", b" ").decode(errors="replace")
            with open(f"/proc/{pid}/stat") as f:
                state = f.read().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if text in cmd and state != "Z":
            found.append((int(pid), cmd))
    return found


def flow_runs(path):
    """The `runs:` entries of plan.yaml / sweep.yaml (flow mappings, one a line) as dicts."""
    runs, in_runs = [], False
    with open(path) as f:
        for line in f:
            if line.startswith("runs:"):
                in_runs = True
                continue
            if in_runs:
                m = re.match(r"^\s+-\s+\{(.*)\}\s*$", line)
                if not m:
                    break
                entry = {}
                for k, v in re.findall(r"(\w+): ((?:[^,{}]|\{[^}]*\})+)", m.group(1)):
                    entry[k] = v.strip().strip("'\"")
                runs.append(entry)
    return runs


def top_scalar(path, key):
    """The value of the top-level KEY of the YAML file PATH, unquoted; None if absent."""
    with open(path) as f:
        for line in f:
            m = re.match(r"^%s:\s*(.*)$" % re.escape(key), line)
            if m:
                return m.group(1).strip().strip("'\"")
    return None
