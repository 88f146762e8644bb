#!/usr/bin/env bash
# make demo: plan grasps for the mug in the bundled real stereo scan, and for a YCB banana mesh.
set -euo pipefail
BUILD=${1:-build}
BIN="$BUILD/bin/raygrasp"
OUT=results/demo
mkdir -p "$OUT"
echo "demo: scan -> objects -> grasps on datasets/scans/table_scene_mug_stereo_textured.pcd"
"$BIN" scan datasets/scans/table_scene_mug_stereo_textured.pcd --hand dlr4 --out "$OUT/mug_scene"
echo "demo: mesh -> grasps on datasets/objects/banana.obj"
"$BIN" plan datasets/objects/banana.obj --hand dlr4 --candidates 100 --out "$OUT/banana_grasps.json" --render "$OUT/banana.png"
echo "demo: results in $OUT/ (mug_scene/summary.json, mug_scene/scene.png, banana_grasps.json, banana.png)"
