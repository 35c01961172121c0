"""What the Python system tests share: failures and skips, polling, the processes still alive, and the
YAML the tools write (read as text, one line at a time, because the tests must not trust a YAML library
to read what the tools were meant to write)."""
import os
import re
import subprocess
import sys
import time

SKIP = 77  # ctest's SKIP_RETURN_CODE for every system test


class Failure(Exception):
    pass


def check(cond, what):
    if not cond:
        raise Failure(what)


def skip(msg):
    print(f"SKIP: {msg}", flush=True)
    sys.exit(SKIP)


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
