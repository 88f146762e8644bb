#!/usr/bin/python3
"""Held-out segmentation benchmark on synthetic cluttered table-tops (issue 16): `raygrasp synth`
renders K seeded scenes per scene size (objects drawn from a folder of meshes, placed touching or
up to 10 mm apart, boxes on any stable side, every second scene with one object stacked on a
box when one has a flat top to carry it; one organized Kinect-like view with depth noise),
`raygrasp scan` runs on each, and the reference scorer (osd-score.py, as scripts/bench_osd.py: parts >= 500 points segmented with
IoU >= 0.5, parts grasped, false segments) scores it against the rendered labels.

usage: scripts/bench_clutter.py [--bin build/bin/raygrasp] [--baseline OTHER_BINARY]
           [--objects ../shared/datasets/objects] [--sizes 3,6,10] [--scenes 5] [--seed 1]
           [--noise 0.0015] [--scorer ../shared/tools/osd-score.py] [--out results/bench_clutter]
           [--new-args "OPTIONS"] [-- extra scan options...]

The scenes are rendered by --bin (the same scenes for both binaries). With --baseline both
binaries scan every scene in alternation (same machine state): a same-run comparison. Meshes
that are not closed (an edge used by one triangle only: a see-through object) are skipped, with a
note. Per scene a progress line; per scene size and binary the totals and the medians over its
scenes (segmented %, grasped %, false segments, wall); report.json in --out. Needs Debian's
python3-numpy and python3-scipy (scorer).
"""
import argparse, collections, glob, json, os, shlex, statistics, subprocess, sys

ROOT = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, ROOT)
from bench_osd import print_row, run_scan, score, totals  # noqa: E402

REPO = os.path.dirname(ROOT)


def closed_mesh(path):
    """OBJ only: every edge shared by two triangles (other formats are taken as they are)."""
    if not path.lower().endswith(".obj"):
        return True
    edges = collections.Counter()
    with open(path) as f:
        for line in f:
            if not line.startswith("f "):
                continue
            v = [int(x.split("/")[0]) for x in line.split()[1:]]
            for i in range(len(v)):
                a, b = v[i], v[(i + 1) % len(v)]
                edges[(min(a, b), max(a, b))] += 1
    return bool(edges) and all(c >= 2 for c in edges.values())


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    shared = os.path.join(REPO, "../shared/datasets/objects")
    ap.add_argument("--bin", default=os.path.join(REPO, "build/bin/raygrasp"))
    ap.add_argument("--baseline", default=None, help="a second raygrasp binary, run in alternation")
    ap.add_argument("--objects", default=shared if os.path.isdir(shared) else os.path.join(REPO, "datasets/objects"),
                    help="folder of meshes (OBJ/PLY/STL/OFF, metres, z up)")
    ap.add_argument("--sizes", default="3,6,10", help="objects per scene, comma-separated")
    ap.add_argument("--scenes", type=int, default=5, help="scenes per size (K)")
    ap.add_argument("--seed", type=int, default=1, help="first scene seed")
    ap.add_argument("--noise", type=float, default=0.0015, help="depth noise sigma at 1 m (synth --noise)")
    ap.add_argument("--scorer", default=os.path.join(REPO, "../shared/tools/osd-score.py"))
    ap.add_argument("--out", default=os.path.join(REPO, "results/bench_clutter"))
    ap.add_argument("--new-args", default="", help="scan options for --bin only (one shell-quoted string)")
    ap.add_argument("extra", nargs="*", help="scan options for both binaries")
    a = ap.parse_args()
    sizes = [int(s) for s in a.sizes.split(",") if s]
    meshes = sorted(p for p in glob.glob(os.path.join(a.objects, "*"))
                    if os.path.splitext(p)[1].lower() in (".obj", ".ply", ".stl", ".off"))
    skipped = [m for m in meshes if not closed_mesh(m)]
    meshes = [m for m in meshes if m not in skipped]
    if skipped:
        print("bench_clutter: skipping open meshes: " + ", ".join(os.path.basename(m) for m in skipped), flush=True)
    if not meshes:
        sys.exit("bench_clutter: no closed meshes in " + a.objects)
    if not os.path.exists(a.scorer):
        sys.exit("bench_clutter: no scorer at " + a.scorer)
    bins = [("new", a.bin)] + ([("base", a.baseline)] if a.baseline else [])
    rows = {name: {n: [] for n in sizes} for name, _ in bins}
    scene_dir = os.path.join(a.out, "scenes")
    os.makedirs(scene_dir, exist_ok=True)
    turn = 0
    for n in sizes:
        for k in range(a.scenes):
            seed = a.seed + 1000 * n + k
            tag = f"n{n}_s{seed}"
            pcd = os.path.join(scene_dir, tag + ".pcd")
            cmd = [a.bin, "synth"] + meshes + ["--clutter", str(n), "--seed", str(seed), "--noise", str(a.noise),
                                               "--out", pcd] + (["--stack"] if k % 2 == 1 and n >= 2 else [])
            p = subprocess.run(cmd, capture_output=True, text=True)
            if p.returncode == 2 and "--stack" in cmd:  # no flat top in this draw: the scene unstacked
                cmd.remove("--stack")
                p = subprocess.run(cmd, capture_output=True, text=True)
            if p.returncode not in (0, 1):
                print(f"      {tag}: synth failed ({p.returncode}): {p.stderr.strip()}", flush=True)
                continue
            order = bins if turn % 2 == 0 else bins[::-1]
            turn += 1
            for name, binary in order:
                out = os.path.join(a.out, name, tag)
                subprocess.run(["rm", "-rf", out])
                extra = a.extra + (shlex.split(a.new_args) if name == "new" else [])
                rc, wall, rss, _ = run_scan(binary, pcd, out, extra)
                rows[name][n].append({"scene": tag, "rc": rc, "wall_s": wall, "rss_mb": rss,
                                      "score": score(a.scorer, pcd, out)})
            for name, _ in bins:
                print_row(name, tag, rows[name][n][-1], 10)
    report = {"meshes": meshes, "skipped_open_meshes": skipped, "noise": a.noise, "sizes": {}}
    med = lambda xs: statistics.median(xs) if xs else float("nan")
    print(f"{'objects':>7s} {'binary':6s} {'scenes':>6s} {'parts':>5s} {'segmented':>13s} {'grasped':>13s} "
          f"{'false':>9s} {'med seg%':>8s} {'med gr%':>7s} {'med false':>9s} {'med wall':>8s}")
    for n in sizes:
        report["sizes"][n] = {}
        for name, _ in bins:
            R = rows[name][n]
            S = [r["score"] for r in R if r["score"]]
            parts, seg, gr, segs, false = totals(S)
            e = {"binary": dict(bins)[name], "scenes": len(R), "scored": len(S), "parts": parts, "segmented": seg,
                 "grasped": gr, "segments": segs, "false_segments": false,
                 "median_segmented_pct": med([100.0 * s["segmented"] / max(1, s["gt_objects"]) for s in S]),
                 "median_grasped_pct": med([100.0 * s["grasped"] / max(1, s["gt_objects"]) for s in S]),
                 "median_false_segments": med([s["false_segments"] for s in S]),
                 "median_wall_s": med([r["wall_s"] for r in R]), "rows": R}
            report["sizes"][n][name] = e
            print(f"{n:7d} {name:6s} {len(R):6d} {parts:5d} {seg:5d} ({100.0 * seg / max(1, parts):4.1f}%) "
                  f"{gr:5d} ({100.0 * gr / max(1, parts):4.1f}%) {false:3d}/{segs:<5d} "
                  f"{e['median_segmented_pct']:8.1f} {e['median_grasped_pct']:7.1f} {e['median_false_segments']:9.1f} "
                  f"{e['median_wall_s']:7.2f}s")
    with open(os.path.join(a.out, "report.json"), "w") as f:
        json.dump(report, f, indent=1)


if __name__ == "__main__":
    main()
