#!/usr/bin/python3
"""Table-top benchmark over labelled OSD scenes: `raygrasp scan` on every scene, scored by the
reference scorer (osd-score.py: parts >= 500 points segmented with IoU >= 0.5, parts grasped,
false segments), with wall time and peak memory per run.

usage: scripts/bench_osd.py [--bin build/bin/raygrasp] [--baseline OTHER_BINARY]
           [--scenes ../shared/datasets/scans/osd] [--scorer ../shared/tools/osd-score.py]
           [--out results/bench_osd] [--repeat 1] [--unorganized | --voxel CELL_M | --moved] [--new-args "OPTIONS"]
           [--causes]
           [-- extra scan options...]

With --baseline, both binaries run on every scene in alternation (same machine state), so the
two columns are a same-run comparison. --new-args (one shell-quoted string) goes to --bin only, for
options the baseline does not know. With --unorganized each scene is scanned as it would be
stored after a crop or NaN filter (its finite points only, in a seeded random order, no image
structure) and scored against its labels as usual; with --voxel CELL_M as a voxel-downsampled
cloud (the centroid of each cell's points: scattered, no pixel grid), where only the grasped
parts score (a segment holds the centroids, not the labelled points); with --moved as moved into
a robot's base frame by a fixed rigid transform and written with VIEWPOINT at the identity (as
pcl::transformPointCloud leaves it: organized, sensor pose lost), the output mapped back to the
sensor frame before it is scored. With --causes, each part not grasped is listed with its cause
(part_causes; organized scans only). Needs Debian's
python3-numpy and python3-scipy (scorer).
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


def part_causes(scorer, scene, out):
    """Per labelled part (>= 500 points, as the scorer): the segment that matches it best, its
    completion and plan, and why it is not grasped: not segmented (best IoU < 0.5), no grasp (the
    planner's most frequent rejection), every grasp dropped (contacts seen through or off the seen
    silhouette), or the best grasp's contacts off the part (how the first one fails the scorer's
    test). min_width_mm is the narrowest horizontal width of the part's seen points (table plane)."""
    import numpy as np
    from scipy.spatial import cKDTree, ConvexHull
    from scipy.ndimage import binary_dilation
    sys.path.insert(0, os.path.dirname(os.path.abspath(scorer)))
    from pcdread import read_fields
    F = read_fields(scene)
    W, H = 640, 480
    P = np.stack([F["x"], F["y"], F["z"]], 1).astype(float)
    L = F["label"].astype(int)
    ok = np.isfinite(P).all(1)
    if len(P) != W * H or not os.path.exists(os.path.join(out, "summary.json")):
        return []
    idx = np.arange(len(P))
    fx, cx = np.linalg.lstsq(np.stack([P[ok, 0] / P[ok, 2], np.ones(ok.sum())], 1), (idx % W)[ok], rcond=None)[0]
    fy, cy = np.linalg.lstsq(np.stack([P[ok, 1] / P[ok, 2], np.ones(ok.sum())], 1), (idx // W)[ok], rcond=None)[0]
    depth = np.where(ok, P[:, 2], np.nan).reshape(H, W)
    parts = [l for l in np.unique(L[ok]) if l >= 20 and (L == l).sum() >= 500]
    tree = cKDTree(P[ok])
    lab_ok = L[ok]
    s = json.load(open(os.path.join(out, "summary.json")))
    if not s.get("support_plane"):
        return [{"part": int(l), "cause": "no table"} for l in parts]
    n = np.array(s["support_plane"]["normal"])
    a = np.cross(n, [1.0, 0, 0]); a /= np.linalg.norm(a); b = np.cross(n, a)
    import importlib.util
    spec = importlib.util.spec_from_file_location("osd_score", scorer)
    scorer_module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(scorer_module)
    segs = []
    for o in s.get("objects", []):
        ply = os.path.join(out, "objects", str(o["id"]), "partial.ply")
        S = set()
        if os.path.exists(ply):
            V = scorer_module.read_ply_vertices(ply)
            d, j = tree.query(V, distance_upper_bound=0.005)
            S = set(np.unique(j[np.isfinite(d)]).tolist())
        segs.append((o, S))

    def contact_test(x, t, mask):
        if t.query(x)[0] <= 0.010:
            return "on"
        uu, vv = int(round(fx * x[0] / x[2] + cx)), int(round(fy * x[1] / x[2] + cy))
        if not (0 <= uu < W and 0 <= vv < H and mask[vv, uu]):
            return "off_mask"
        dz = x[2] - np.nanmin(depth[max(0, vv - 3):vv + 4, max(0, uu - 3):uu + 4])
        return "behind" if -0.005 <= dz <= 0.15 else "depth_%+.0fmm" % (1e3 * dz)

    rows = []
    for l in parts:
        g = set(np.flatnonzero(lab_ok == l).tolist())
        pts = P[L == l]
        Q = np.stack([pts @ a, pts @ b], 1)
        wmin = 0.0
        try:
            V2 = Q[ConvexHull(Q).vertices]
            wmin = min(float(np.ptp(V2 @ (np.array([-e[1], e[0]]) / max(1e-12, np.linalg.norm(e))))) for e in
                       (np.roll(V2, -1, 0) - V2))
        except Exception:
            pass
        mask = binary_dilation((L == l).reshape(H, W), iterations=3)
        t = cKDTree(pts)
        best, bo = 0.0, None
        for o, S in segs:
            iou = len(S & g) / max(1, len(S | g))
            if iou > best:
                best, bo = iou, o
        grasped = any(o.get("grasps") and all(contact_test(np.array(c["position"]), t, mask) in ("on", "behind")
                                              for c in o["grasps"][0]["contacts"]) for o, _ in segs)
        r = {"part": int(l), "points": len(pts), "min_width_mm": round(1e3 * wmin), "iou": round(best, 2)}
        if bo is not None:
            c = bo.get("completion", {})
            st = bo.get("stats", {})
            rej = {k: v for k, v in st.get("rejected", {}).items() if v}
            r.update({"segment": bo["id"], "grasps": len(bo.get("grasps", [])),
                      "model": c.get("fallback") or (c.get("model") or {}).get("kind") or "seen",
                      "candidates": bo.get("candidates_used"), "rejected": rej,
                      "seen_through": bo.get("grasps_seen_through", 0),
                      "off_silhouette": bo.get("grasps_off_silhouette", 0)})
        if grasped:
            r["cause"] = "grasped"
        elif best < 0.5:
            r["cause"] = "not segmented"
        elif not bo.get("grasps"):
            if r["seen_through"] + r["off_silhouette"] > 0:
                r["cause"] = "grasps dropped (seen through / off silhouette)"
            else:
                top = max(r["rejected"].items(), key=lambda kv: kv[1]) if r["rejected"] else ("none", 0)
                r["cause"] = "no grasp: %s %d of %s" % (top[0], top[1], st.get("candidates"))
        else:
            tests = [contact_test(np.array(cc["position"]), t, mask) + ("(completed)" if cc.get("completed") else "")
                     for cc in bo["grasps"][0]["contacts"]]
            r["cause"] = "contacts off the part: " + " ".join(tests)
        rows.append(r)
    return rows


def unorganized_copy(scorer, scene, out_dir, voxel_m=0.0):
    """The scene's finite points in a seeded random order (or the centroids of their voxels) as an
    unorganized binary PCD."""
    import numpy as np
    sys.path.insert(0, os.path.dirname(os.path.abspath(scorer)))
    from pcdread import read_fields
    F = read_fields(scene)
    P = np.stack([F["x"], F["y"], F["z"]], 1).astype(np.float32)
    P = P[np.isfinite(P).all(1)]
    if voxel_m > 0:
        _, inv = np.unique(np.floor(P / voxel_m).astype(np.int64), axis=0, return_inverse=True)
        inv = inv.ravel()
        C = np.zeros((inv.max() + 1, 3))
        np.add.at(C, inv, P.astype(np.float64))
        P = (C / np.bincount(inv)[:, None]).astype(np.float32)
    P = P[np.random.RandomState(0).permutation(len(P))]
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, os.path.basename(scene))
    hdr = ("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
           f"WIDTH {len(P)}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {len(P)}\nDATA binary\n")
    with open(path, "wb") as f:
        f.write(hdr.encode() + P.tobytes())
    return path


# The base frame of --moved: the sensor 1.1 m up, turned about x and z (X_BS).
def moved_pose():
    import numpy as np
    c, s = np.cos(-2.2), np.sin(-2.2)
    Rx = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    c, s = np.cos(0.7), np.sin(0.7)
    Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    return Rz @ Rx, np.array([0.4, -0.1, 1.1])


def moved_copy(scorer, scene, out_dir):
    """The organized scene's points (NaNs in place, colour kept) in the base frame, VIEWPOINT identity."""
    import numpy as np
    sys.path.insert(0, os.path.dirname(os.path.abspath(scorer)))
    from pcdread import read_fields
    F = read_fields(scene)
    P = np.stack([F["x"], F["y"], F["z"]], 1).astype(np.float64)
    R, t = moved_pose()
    rec = np.zeros(len(P), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("rgba", "<u4")])
    Q = P @ R.T + t
    rec["x"], rec["y"], rec["z"] = Q[:, 0], Q[:, 1], Q[:, 2]
    rec["rgba"] = F["rgba"] if "rgba" in F else 0
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, os.path.basename(scene))
    with open(scene, "rb") as f:
        head = f.read(4096).decode("latin-1")
    width = int(re.search(r"\nWIDTH (\d+)", head).group(1)); height = int(re.search(r"\nHEIGHT (\d+)", head).group(1))
    hdr = ("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgba\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n"
           f"WIDTH {width}\nHEIGHT {height}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {len(P)}\nDATA binary\n")
    with open(path, "wb") as f:
        f.write(hdr.encode() + rec.tobytes())
    return path


def back_to_sensor(scorer, out, dst):
    """A --moved scan's segments (partial.ply vertices) and grasp contacts in the sensor frame."""
    import numpy as np
    sys.path.insert(0, os.path.dirname(os.path.abspath(scorer)))
    ns = {"__file__": os.path.abspath(scorer)}
    exec(open(scorer).read().split("def main")[0], ns)
    R, t = moved_pose()
    subprocess.run(["rm", "-rf", dst])
    if not os.path.exists(os.path.join(out, "summary.json")):
        return
    s = json.load(open(os.path.join(out, "summary.json")))
    for o in s.get("objects", []):
        for g in o.get("grasps", []):
            for c in g["contacts"]:
                c["position"] = ((np.asarray(c["position"]) - t) @ R).tolist()
        ply = os.path.join(out, "objects", str(o["id"]), "partial.ply")
        d = os.path.join(dst, "objects", str(o["id"]))
        os.makedirs(d, exist_ok=True)
        if not os.path.exists(ply):
            continue
        V = (ns["read_ply_vertices"](ply) - t) @ R
        with open(os.path.join(d, "partial.ply"), "w") as f:
            f.write(f"ply\nformat ascii 1.0\nelement vertex {len(V)}\nproperty float x\nproperty float y\n"
                    "property float z\nend_header\n" + "".join("%.7f %.7f %.7f\n" % tuple(p) for p in V))
    os.makedirs(dst, exist_ok=True)
    with open(os.path.join(dst, "summary.json"), "w") as f:
        json.dump(s, f)


def print_row(name, tag, r, width):
    """One scene's line: the scorer's counts, wall and peak RSS (`width`: the tag column)."""
    s = r["score"] or {}
    print(f"{name:5s} {tag:{width}s} rc={r['rc']} parts={s.get('gt_objects', '-')} segmented={s.get('segmented', '-')} "
          f"grasped={s.get('grasped', '-')} segments={s.get('segments', '-')} false={s.get('false_segments', '-')} "
          f"wall={r['wall_s']:.2f}s rss={r['rss_mb']:.0f}MB", flush=True)


def totals(S):
    """Sums over scored scenes: parts, segmented, grasped, segments, false segments."""
    return tuple(sum(s[k] for s in S) for k in ("gt_objects", "segmented", "grasped", "segments", "false_segments"))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(ROOT, "build/bin/raygrasp"))
    ap.add_argument("--baseline", default=None)
    ap.add_argument("--scenes", default=os.path.join(ROOT, "../shared/datasets/scans/osd"))
    ap.add_argument("--scorer", default=os.path.join(ROOT, "../shared/tools/osd-score.py"))
    ap.add_argument("--out", default=os.path.join(ROOT, "results/bench_osd"))
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--unorganized", action="store_true")
    ap.add_argument("--voxel", type=float, default=0.0)
    ap.add_argument("--moved", action="store_true")
    ap.add_argument("--new-args", default="", help="scan options for --bin only (one shell-quoted string)")
    ap.add_argument("--causes", action="store_true",
                    help="per labelled part, why it is not grasped (report.json rows' `parts`, printed per scene)")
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
        if a.moved:
            scan = moved_copy(a.scorer, scene, os.path.join(a.out, "moved"))
        elif a.unorganized or a.voxel > 0:
            scan = unorganized_copy(a.scorer, scene, os.path.join(a.out, "unorganized"), a.voxel)
        else:
            scan = scene
        for rep in range(a.repeat):
            for name, binary in (bins if rep % 2 == 0 else bins[::-1]):
                out = os.path.join(a.out, name, tag)
                subprocess.run(["rm", "-rf", out])
                extra = a.extra + (shlex.split(a.new_args) if name == "new" else [])
                rc, wall, rss, err = run_scan(binary, scan, out, extra)
                if rep == 0:
                    scored = out
                    if a.moved:
                        scored = out + "_sensor_frame"
                        back_to_sensor(a.scorer, out, scored)
                    rows[name].append({"scene": tag, "rc": rc, "walls": [], "rss": [],
                                       "score": score(a.scorer, scene, scored)})
                    if a.causes and scan == scene:
                        rows[name][-1]["parts"] = part_causes(a.scorer, scene, out)
                rows[name][-1]["walls"].append(wall)
                rows[name][-1]["rss"].append(rss)
        for name, _ in bins:
            r = rows[name][-1]
            r["wall_s"] = statistics.median(r["walls"])
            r["rss_mb"] = max(r["rss"])
            print_row(name, tag, r, 8)
            for p in r.get("parts", []):
                if p["cause"] != "grasped":
                    print(f"      part {p['part']} ({p['points']} points, {p['min_width_mm']} mm wide): {p['cause']}"
                          f" [segment {p.get('segment', '-')}, model {p.get('model', '-')}, "
                          f"{p.get('candidates', '-')} candidates]", flush=True)
    report = {}
    for name, _ in bins:
        R = rows[name]
        S = [r["score"] for r in R if r["score"]]
        parts, seg, gr, segs, false = totals(S)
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
