#!/usr/bin/env python3
"""End-to-end JSON Lines throughput of `raygrasp quality` against a GraspIt!-style peer.

One seeded JSON Lines file of random 4-contact grasps on a sphere (the bench_quality set's
distribution: mu 0.5, radius 5 cm, lambda = 1/radius) is written once; then, alternating in one
run, the processes below read it and print one result line per grasp to /dev/null:

  certified  raygrasp quality FILE --measure q1 --tolerance 1e-3 --threads 1
  peer       raygrasp quality FILE --measure q1 --linearized 8     (Qhull on 8-edge pyramids,
                                                                   uncertified: GraspIt!, Dex-Net)
  baseline   BASELINE quality FILE --measure q1 --tolerance 1e-3   (optional: another binary,
                                                                   e.g. the main branch's)

Per run it takes the child's CPU time (user + sys, from wait4) and the wall time, and prints the
medians per grasp and the peer / certified ratio. The peer is started as many times as asked
(--peer-repetitions, it is ~30x slower) and always on the same file.

Usage: scripts/bench_jsonl.py [--bin build/bin/raygrasp] [--grasps 2000] [--repetitions 5]
                              [--peer-repetitions 3] [--baseline PATH] [--file PATH]
"""
import argparse
import json
import math
import os
import random
import statistics
import subprocess
import sys
import tempfile
import time


def write_grasps(path, n, seed=2026):
    rng = random.Random(seed)
    radius = 0.05
    with open(path, "w") as f:
        for _ in range(n):
            contacts = []
            for _ in range(4):
                d = [rng.gauss(0.0, 1.0) for _ in range(3)]
                norm = math.sqrt(sum(x * x for x in d))
                d = [x / norm for x in d]
                contacts.append({"position": [radius * x for x in d], "normal": d})
            f.write(json.dumps({"friction": 0.5, "torque_scale": 1.0 / radius, "contacts": contacts},
                               separators=(",", ":")) + "\n")


def timed(cmd):
    """(cpu_s, wall_s) of one run of cmd with stdout to /dev/null; exit 0 or 1 expected."""
    with open(os.devnull, "w") as null:
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=null, stderr=subprocess.PIPE)
        _, status, usage = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
        err = p.stderr.read().decode(errors="replace")
        p.stderr.close()
    code = os.waitstatus_to_exitcode(status)
    if code not in (0, 1):
        sys.exit(f"bench_jsonl: {' '.join(cmd)} failed (exit {code}): {err.strip()}")
    return usage.ru_utime + usage.ru_stime, wall


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default="build/bin/raygrasp")
    ap.add_argument("--grasps", type=int, default=2000)
    ap.add_argument("--repetitions", type=int, default=5)
    ap.add_argument("--peer-repetitions", type=int, default=3)
    ap.add_argument("--baseline", default="")
    ap.add_argument("--file", default="")
    a = ap.parse_args()

    path = a.file or os.path.join(tempfile.gettempdir(), f"rg_bench_{a.grasps}.jsonl")
    if not a.file or not os.path.exists(path):
        write_grasps(path, a.grasps)
    n = sum(1 for line in open(path) if line.strip())

    runs = {"certified": [], "peer": [], "baseline": []}
    cmds = {
        "certified": [a.bin, "quality", path, "--measure", "q1", "--tolerance", "1e-3", "--threads", "1"],
        "peer": [a.bin, "quality", path, "--measure", "q1", "--linearized", "8"],
    }
    if a.baseline:
        cmds["baseline"] = [a.baseline, "quality", path, "--measure", "q1", "--tolerance", "1e-3"]
    for r in range(a.repetitions):
        for name in ("certified", "baseline", "peer"):
            if name not in cmds or (name == "peer" and r >= a.peer_repetitions):
                continue
            runs[name].append(timed(cmds[name]))
            print(f"bench_jsonl: {name} run {len(runs[name])}: {runs[name][-1][0] / n * 1e6:.1f} us/grasp CPU",
                  file=sys.stderr)

    def per_grasp(name, k):
        return statistics.median(x[k] for x in runs[name]) / n * 1e6

    print(f"file: {path} ({n} grasps, 4 contacts, q1, point contacts), load {os.getloadavg()[0]:.1f}")
    print(f"{'run':<10} {'CPU us/grasp':>13} {'wall us/grasp':>14}  (medians of runs)")
    for name in ("certified", "baseline", "peer"):
        if runs[name]:
            print(f"{name:<10} {per_grasp(name, 0):13.1f} {per_grasp(name, 1):14.1f}  ({len(runs[name])} runs)")
    print(f"peer / certified: {per_grasp('peer', 0) / per_grasp('certified', 0):.1f}x CPU, "
          f"{per_grasp('peer', 1) / per_grasp('certified', 1):.1f}x wall")
    if runs["baseline"]:
        print(f"peer / baseline:  {per_grasp('peer', 0) / per_grasp('baseline', 0):.1f}x CPU")


if __name__ == "__main__":
    main()
