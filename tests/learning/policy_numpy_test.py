#!/usr/bin/env python3
"""The Python loader of docs/topics.md against the policies the learner exports.

usage: policy_numpy_test.py --export BIN --doc docs/topics.md --workdir DIR

BIN (policy_export) writes the actor, the encoder and both Q-networks exactly as the learner
publishes them (airs-policy/2, safetensors) and, for each, an input and the agents' C++ DenseNet
output on it. The documentation's loader (the ```python block that starts with "# airs-policy/2")
is run as written, with numpy; its forward pass must give the C++ outputs (float32, to 1e-5
relative), and the file's kind and sizes must be those of the metadata.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys

import numpy as np

KINDS = ("actor", "encoder", "q", "branching_q")


def fail(msg):
    print(f"policy_numpy_test: FAIL {msg}")
    sys.exit(1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--export", required=True)
    ap.add_argument("--doc", required=True)
    ap.add_argument("--workdir", required=True)
    args = ap.parse_args()
    blocks = re.findall(r"```python\n(# airs-policy/2.*?)```", open(args.doc).read(), re.S)
    if len(blocks) != 1:
        fail(f"{args.doc}: expected one ```python block starting with '# airs-policy/2', found {len(blocks)}")
    shutil.rmtree(args.workdir, ignore_errors=True)
    os.makedirs(args.workdir)
    subprocess.run([args.export, args.workdir], check=True)
    worst = 0.0
    for kind in KINDS:
        path = os.path.join(args.workdir, kind + ".safetensors")
        case = json.load(open(os.path.join(args.workdir, kind + ".json")))
        doc = {"path": path, "x": np.array(case["input"], dtype=np.float32)}
        exec(blocks[0], doc)  # the snippet as the reader would paste it: loads `path`, evaluates `x` into `y`
        meta, y = doc["meta"], doc["y"]
        if meta["kind"] != kind:
            fail(f"{path}: kind {meta['kind']!r}, expected {kind!r}")
        want = np.array(case["output"], dtype=np.float32)
        if y.dtype != np.float32 or y.shape != want.shape:
            fail(f"{kind}: output {y.dtype} {y.shape}, expected float32 {want.shape}")
        err = float(np.max(np.abs(y - want) / (np.abs(want) + 1e-3)))
        if err > 1e-5:
            fail(f"{kind}: numpy and the C++ DenseNet differ by {err:.3g} (relative)\n{y}\n{want}")
        worst = max(worst, err)
    print(f"policy_numpy_test: OK {len(KINDS)} exported policies; numpy within {worst:.2g} of the C++ DenseNet")


if __name__ == "__main__":
    main()
