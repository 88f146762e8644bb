#!/usr/bin/env bash
# compare_outputs.sh REF_BIN NEW_BIN [WORK_DIR]
# Runs two raygrasp binaries on the bundled data (4 YCB meshes x 3 hands x 2 seeds with `plan`,
# and the bundled mug scan with `scan`) and compares every output file byte for byte after
# removing timing fields (keys named timing, *_s, *_ms, wall*, time*). Prints one line per
# difference and exits 1 if any; a behaviour-preserving change must print nothing.
set -euo pipefail
REF=${1:?usage: compare_outputs.sh REF_BIN NEW_BIN [WORK_DIR]}
NEW=${2:?usage: compare_outputs.sh REF_BIN NEW_BIN [WORK_DIR]}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
WORK=${3:-$(mktemp -d)}
mkdir -p "$WORK"
run() {  # run BIN OUT
  local bin=$1 out=$2
  mkdir -p "$out"
  for obj in banana mustard_bottle cracker_box tomato_soup_can; do
    for hand in dlr4 three_finger parallel_jaw; do
      for seed in 1 7; do
        "$bin" plan "$ROOT/datasets/objects/$obj.obj" --hand "$hand" --candidates 50 --seed "$seed" \
          --out "$out/plan_${obj}_${hand}_${seed}.json" >/dev/null 2>&1 || true
      done
    done
  done
  "$bin" scan "$ROOT/datasets/scans/table_scene_mug_stereo_textured.pcd" --no-picture --out "$out/mug" \
    >/dev/null 2>&1 || true
}
echo "compare_outputs: reference run" >&2
run "$REF" "$WORK/ref"
echo "compare_outputs: new run" >&2
run "$NEW" "$WORK/new"
python3 - "$WORK/ref" "$WORK/new" <<'PY'
import json, os, sys
ref, new = sys.argv[1], sys.argv[2]
def timing(k):
    return k == "timing" or k.endswith("_s") or k.endswith("_ms") or k.startswith("wall") or k.startswith("time")
def strip(o):
    if isinstance(o, dict):
        return {k: strip(v) for k, v in o.items() if not timing(k)}
    if isinstance(o, list):
        return [strip(v) for v in o]
    return o
def files(d):
    return sorted(os.path.relpath(os.path.join(r, f), d) for r, _, fs in os.walk(d) for f in fs)
bad = 0
a, b = files(ref), files(new)
for f in sorted(set(a) ^ set(b)):
    print("only in", "reference" if f in a else "new", f); bad += 1
for f in sorted(set(a) & set(b)):
    pa, pb = os.path.join(ref, f), os.path.join(new, f)
    if f.endswith(".json"):
        if strip(json.load(open(pa))) != strip(json.load(open(pb))):
            print("differs:", f); bad += 1
    elif open(pa, "rb").read() != open(pb, "rb").read():
        print("differs:", f); bad += 1
print(f"compare_outputs: {len(set(a) & set(b))} files compared, {bad} differences", file=sys.stderr)
sys.exit(1 if bad else 0)
PY
