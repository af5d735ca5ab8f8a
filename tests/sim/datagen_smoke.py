#!/usr/bin/env python3
"""End-to-end check of pace-datagen: a 12-world dataset, its manifest and bytes.

usage: datagen_smoke.py PACE_DATAGEN WORK_DIR
Checks: the manifest's link-diameter histogram is flat (12 worlds over 6 bins = 2 each), the splits are
disjoint and cover every world, every shard file exists with the recorded CRC-32 (zlib), a second run with
another thread count gives identical bytes, and the arrays (read with numpy) have the documented
shapes and Level-2 contains Level-1.
"""
import json
import os
import shutil
import subprocess
import sys
import zlib

import numpy as np


def check(condition, what=""):
    """A check that runs under python -O too (a bare assert would be stripped)."""
    if not condition:
        raise SystemExit(f"FAILED: {what}" if what != "" else "FAILED")


def run(exe, out, threads):
    cmd = [exe, "--worlds", "12", "--seed", "5", "--samples-per-world", "3", "--shard-size", "8",
           "--beams", "360", "--threads", str(threads), "--out", out]
    subprocess.run(cmd, check=True)


def tree(root):
    files = {}
    for d, _, names in os.walk(root):
        for n in names:
            p = os.path.join(d, n)
            with open(p, "rb") as f:
                files[os.path.relpath(p, root)] = f.read()
    return files


def main():
    exe, work = sys.argv[1], sys.argv[2]
    shutil.rmtree(work, ignore_errors=True)
    a, b = os.path.join(work, "a"), os.path.join(work, "b")
    run(exe, a, 2)
    run(exe, b, 1)
    with open(os.path.join(a, "manifest.json")) as f:
        m = json.load(f)
    hist = {}
    ids = []
    for name in ("train", "val", "test"):
        s = m["splits"][name]
        ids += s["world_ids"]
        for k, v in s["link_diameter_histogram"].items():
            hist[k] = hist.get(k, 0) + v
        check(s["worlds"] == len(s["world_ids"]), name)
    check(sorted(ids) == list(range(12)), ids)
    check(hist == {str(k): 2 for k in range(3, 9)}, hist)
    check(m["grid"]["width"] == 240 and m["grid"]["height"] == 240, "grid size in the manifest")
    for sh in m["shards"]:
        for name, info in sh["files"].items():
            with open(os.path.join(a, sh["dir"], name), "rb") as f:
                data = f.read()
            check("%08x" % zlib.crc32(data) == info["crc32"], (sh["dir"], name))
    check(tree(a) == tree(b), "different bytes for different thread counts")
    # The arrays, read back with numpy (a dependency: scripts/setup-deps.sh installs it).
    sh = m["shards"][0]
    d = os.path.join(a, sh["dir"])
    l1 = np.load(os.path.join(d, "level1.npy"))
    l2 = np.load(os.path.join(d, "level2.npy"))
    check(l1.dtype == np.int8 and l1.shape == (sh["samples"], 240, 240), f"level1 {l1.dtype} {l1.shape}")
    check(set(np.unique(l1)) <= {-1, 0, 1}, "level1 cell values")
    known = l1 != -1
    check((l2[known] == l1[known]).all(), "Level-2 contains Level-1")
    ins = np.load(os.path.join(d, "instructions.npy"))
    check(ins.shape == (sh["samples"], 3, 3) and ins.dtype == np.int8, f"instructions {ins.dtype} {ins.shape}")
    dist = np.load(os.path.join(d, "distance_m.npy"))
    check(np.isnan(dist[ins[:, :, 0] == 0]).all(), "empty instruction slots have NaN distance")
    check(np.load(os.path.join(d, "world.npy")).dtype == np.int32, "world.npy dtype")
    shutil.rmtree(work, ignore_errors=True)
    print("pace-datagen smoke test passed")


if __name__ == "__main__":
    main()
