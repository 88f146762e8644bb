#!/usr/bin/python3
"""Table-top benchmark over labelled OSD scenes: `raygrasp scan` on every scene, scored by the
reference scorer (osd-score.py: parts >= 500 points segmented with IoU >= 0.5, parts grasped,
false segments), with wall time and peak memory per run.

usage: scripts/bench_osd.py [--bin build/bin/raygrasp] [--baseline OTHER_BINARY]
           [--scenes ../shared/datasets/scans/osd] [--scorer ../shared/tools/osd-score.py]
           [--out results/bench_osd] [--repeat 1] [--new-args "OPTIONS"] [-- extra scan options...]

With --baseline, both binaries run on every scene in alternation (same machine state), so the
two columns are a same-run comparison. --new-args (one shell-quoted string) goes to --bin only, for
options the baseline does not know. Needs Debian's python3-numpy and python3-scipy (scorer).
"""
import argparse, glob, json, os, re, shlex, statistics, subprocess, sys, time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run_scan(binary, scene, out, extra):
    cmd = ["/usr/bin/time", "-f", "%e %M", binary, "scan", scene, "--out", out] + extra
    t = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.time() - t
    last = p.stderr.strip().splitlines()[-1] if p.stderr.strip() else ""
    m = re.match(r"^([\d.]+) (\d+)$", last)
    rss_mb = int(m.group(2)) / 1024.0 if m else float("nan")
    return p.returncode, wall, rss_mb, p.stderr


def score(scorer, scene, out):
    if not os.path.exists(os.path.join(out, "summary.json")):
        return None
    p = subprocess.run(["/usr/bin/python3", scorer, scene, out], capture_output=True, text=True)
    if p.returncode != 0:
        sys.stderr.write(p.stderr)
        return None
    return json.loads(p.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(ROOT, "build/bin/raygrasp"))
    ap.add_argument("--baseline", default=None)
    ap.add_argument("--scenes", default=os.path.join(ROOT, "../shared/datasets/scans/osd"))
    ap.add_argument("--scorer", default=os.path.join(ROOT, "../shared/tools/osd-score.py"))
    ap.add_argument("--out", default=os.path.join(ROOT, "results/bench_osd"))
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--new-args", default="", help="scan options for --bin only (one shell-quoted string)")
    ap.add_argument("extra", nargs="*")
    a = ap.parse_args()
    scenes = sorted(glob.glob(os.path.join(a.scenes, "*.pcd")),
                    key=lambda s: int(re.sub(r"\D", "", os.path.basename(s)) or 0))
    if not scenes:
        sys.exit("bench_osd: no *.pcd in " + a.scenes)
    bins = [("new", a.bin)] + ([("base", a.baseline)] if a.baseline else [])
    rows = {name: [] for name, _ in bins}
    for scene in scenes:
        tag = os.path.splitext(os.path.basename(scene))[0]
        for rep in range(a.repeat):
            for name, binary in (bins if rep % 2 == 0 else bins[::-1]):
                out = os.path.join(a.out, name, tag)
                subprocess.run(["rm", "-rf", out])
                extra = a.extra + (shlex.split(a.new_args) if name == "new" else [])
                rc, wall, rss, err = run_scan(binary, scene, out, extra)
                if rep == 0:
                    rows[name].append({"scene": tag, "rc": rc, "walls": [], "rss": [],
                                       "score": score(a.scorer, scene, out)})
                rows[name][-1]["walls"].append(wall)
                rows[name][-1]["rss"].append(rss)
        for name, _ in bins:
            r = rows[name][-1]
            r["wall_s"] = statistics.median(r["walls"])
            r["rss_mb"] = max(r["rss"])
            s = r["score"] or {}
            print(f"{name:5s} {tag:8s} rc={r['rc']} parts={s.get('gt_objects', '-')} segmented={s.get('segmented', '-')} "
                  f"grasped={s.get('grasped', '-')} segments={s.get('segments', '-')} false={s.get('false_segments', '-')} "
                  f"wall={r['wall_s']:.2f}s rss={r['rss_mb']:.0f}MB", flush=True)
    report = {}
    for name, _ in bins:
        R = rows[name]
        S = [r["score"] for r in R if r["score"]]
        parts = sum(s["gt_objects"] for s in S)
        seg = sum(s["segmented"] for s in S)
        gr = sum(s["grasped"] for s in S)
        segs = sum(s["segments"] for s in S)
        false = sum(s["false_segments"] for s in S)
        report[name] = {
            "binary": dict(bins)[name], "scenes": len(R), "parts": parts,
            "segmented": seg, "segmented_pct": 100.0 * seg / max(1, parts),
            "grasped": gr, "grasped_pct": 100.0 * gr / max(1, parts),
            "segments": segs, "false_segments": false, "false_pct": 100.0 * false / max(1, segs),
            "median_scene_segmented_pct": statistics.median(100.0 * s["segmented"] / max(1, s["gt_objects"]) for s in S) if S else None,
            "median_wall_s": statistics.median(r["wall_s"] for r in R),
            "max_wall_s": max(r["wall_s"] for r in R),
            "median_rss_mb": statistics.median(r["rss_mb"] for r in R),
            "max_rss_mb": max(r["rss_mb"] for r in R),
            "rows": R,
        }
        print(f"{name}: parts {parts}, segmented {seg} ({report[name]['segmented_pct']:.1f} %), grasped {gr} "
              f"({report[name]['grasped_pct']:.1f} %), false segments {false} of {segs} ({report[name]['false_pct']:.1f} %), "
              f"median wall {report[name]['median_wall_s']:.2f} s (max {report[name]['max_wall_s']:.2f}), "
              f"peak RSS median {report[name]['median_rss_mb']:.0f} MB (max {report[name]['max_rss_mb']:.0f})")
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "report.json"), "w") as f:
        json.dump(report, f, indent=1)


if __name__ == "__main__":
    main()
