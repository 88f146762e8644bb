#!/usr/bin/python3
"""Why labelled parts are not segmented: for every `raygrasp scan` output of a labelled scene (OSD
layout, as scripts/bench_osd.py and scripts/bench_clutter.py write them), each part the reference
scorer counts (>= 500 points) that no segment matches with IoU >= 0.5 is given one cause:
  merged:stacked  as merged:part, where one of the two parts rests on the other (its lowest 1 % of
                points are more than 15 mm above the table and within 15 mm of the other's highest
                1 %): an object on top of another joined to it
  merged:part   one segment holds most of the part and as much again of another labelled part
  merged:table  one segment holds most of the part and as much again of table/background points
  split         no segment holds half of it, the segments together do (cut in pieces)
  dropped:band  most of it lies below the 8 mm height band over the table (taken for the table)
  dropped:off   most of it is in segments listed off_table (outside the table's extent)
  dropped       most of it is in no segment (LCCP pieces under --min-object-points, none at all)
Segments are scored as osd-score.py does: each segment's partial.ply vertices snapped to the
nearest labelled scan point within 5 mm.

usage: scripts/seg_misses.py SCENE_DIR SCAN_OUT_DIR [--json FILE]
  SCENE_DIR holds the labelled PCDs (TAG.pcd), SCAN_OUT_DIR the scan outputs (TAG/summary.json);
  prints one line per missed part and, per scene size (nN_ prefix), the counts per cause and the
  false segments (IoU < 0.2 with every part, as osd-score.py).
Needs Debian's python3-numpy and python3-scipy, and pcdread.py of the shared tools (--tools).
"""
import argparse, collections, glob, json, os, sys

import numpy as np
from scipy.spatial import cKDTree

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def analyse(pcd, out, read_fields, read_ply_vertices, min_height=0.008):
    F = read_fields(pcd)
    P = np.stack([F["x"], F["y"], F["z"]], 1).astype(float)
    L = F["label"].astype(int)
    ok = np.isfinite(P).all(1)
    Pk, Lk = P[ok], L[ok]
    tree = cKDTree(Pk)
    s = json.load(open(os.path.join(out, "summary.json")))
    owner = np.full(len(Pk), -1)
    for o in s.get("objects", []):
        ply = os.path.join(out, "objects", str(o["id"]), "partial.ply")
        if not os.path.exists(ply):
            continue
        d, j = tree.query(read_ply_vertices(ply), distance_upper_bound=0.005)
        owner[np.unique(j[np.isfinite(d)])] = o["id"]
    sp = s.get("support_plane") or {}
    n = np.array(sp.get("normal", [0, 0, 1.0]))
    height = Pk @ n - sp.get("d", 0.0)
    off = s.get("off_table", [])
    parts = [l for l in np.unique(Lk) if l >= 20 and (Lk == l).sum() >= 500]
    misses = []
    for l in parts:
        inP = Lk == l
        size = int(inP.sum())
        ids, cnt = np.unique(owner[inP & (owner >= 0)], return_counts=True)
        best_iou, best = 0.0, None
        for sid, c in zip(ids, cnt):
            iou = c / ((owner == sid).sum() + size - c)
            if iou > best_iou:
                best_iou, best = iou, sid
        if best_iou >= 0.5:
            continue
        covered = cnt.sum() / size if len(cnt) else 0.0
        top = cnt.max() / size if len(cnt) else 0.0
        if top >= 0.5:
            sid = ids[np.argmax(cnt)]
            extra = Lk[(owner == sid) & ~inP]
            other = collections.Counter(int(x) for x in extra if x >= 20)
            table = int((extra < 20).sum())
            cause = "merged:part" if other and max(other.values()) >= table else "merged:table"
            if cause == "merged:part":
                o = max(other, key=other.get)
                ha, hb = height[inP], height[Lk == o]
                for up, down in ((ha, hb), (hb, ha)):
                    lo = np.percentile(up, 1)
                    if lo > 0.015 and abs(lo - np.percentile(down, 99)) < 0.015:
                        cause = "merged:stacked"
            detail = f"with {dict(other)} table={table}"
        elif covered >= 0.5:
            cause, detail = "split", f"pieces={dict(zip(ids.tolist(), cnt.tolist()))}"
        else:
            low = float((height[inP] < min_height).mean())
            c = Pk[inP].mean(0)
            near_off = any(np.linalg.norm(np.array(t["centroid"]) - c) < 0.05 for t in off)
            cause = "dropped:band" if low >= 0.5 else ("dropped:off" if near_off else "dropped")
            detail = f"covered={covered:.2f} below_band={low:.2f}"
        misses.append({"part": int(l), "points": size, "best_iou": round(float(best_iou), 3), "cause": cause,
                       "detail": detail})
    false = 0
    for sid in np.unique(owner[owner >= 0]):
        S = owner == sid
        best = max([(S & (Lk == l)).sum() / (S | (Lk == l)).sum() for l in parts] or [0.0])
        false += best < 0.2
    return len(parts), misses, int(false)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenes")
    ap.add_argument("outs")
    ap.add_argument("--tools", default=os.path.join(REPO, "../shared/tools"))
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    sys.path.insert(0, a.tools)
    from pcdread import read_fields
    import importlib.util
    spec = importlib.util.spec_from_file_location("osd_score", os.path.join(a.tools, "osd-score.py"))
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    by_size = collections.defaultdict(collections.Counter)
    parts_by_size = collections.Counter()
    false_by_size = collections.Counter()
    report = {}
    for out in sorted(glob.glob(os.path.join(a.outs, "*", "summary.json"))):
        tag = os.path.basename(os.path.dirname(out))
        pcd = os.path.join(a.scenes, tag + ".pcd")
        if not os.path.exists(pcd):
            continue
        size = tag.split("_")[0] if tag.startswith("n") and "_" in tag else "all"
        nparts, misses, false = analyse(pcd, os.path.dirname(out), read_fields, m.read_ply_vertices)
        parts_by_size[size] += nparts
        false_by_size[size] += false
        report[tag] = misses
        for x in misses:
            by_size[size][x["cause"]] += 1
            print(f"{tag:12s} part {x['part']} ({x['points']} pts) iou={x['best_iou']:.2f} {x['cause']:13s} {x['detail']}")
    for size in sorted(parts_by_size, key=lambda t: (len(t), t)):
        c = by_size[size]
        print(f"{size:5s} parts={parts_by_size[size]:4d} missed={sum(c.values()):3d} "
              f"false_segments={false_by_size[size]:3d} " +
              " ".join(f"{k}={v}" for k, v in sorted(c.items())))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(report, f, indent=1)


if __name__ == "__main__":
    main()
