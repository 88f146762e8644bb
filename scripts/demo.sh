#!/usr/bin/env bash
# make demo: the scan pipeline on the bundled real stereo scan of a mug, then the mesh planner on
# a bundled YCB object, with pictures. Results go to results/demo/.
set -uo pipefail
BUILD=${1:-build}
BIN="$BUILD/bin/raygrasp"
OUT=results/demo
mkdir -p "$OUT"

echo "demo: scan -> objects -> partial mesh -> occupancy -> completion -> grasps"
echo "      on datasets/scans/table_scene_mug_stereo_textured.pcd (dlr4 hand)"
"$BIN" scan datasets/scans/table_scene_mug_stereo_textured.pcd --hand dlr4 --out "$OUT/mug_scene"
rc=$?
case $rc in
  0) echo "demo: grasps found: $OUT/mug_scene/summary.json, picture $OUT/mug_scene/scene.png" ;;
  1) echo "demo: the mug was segmented, meshed and completed ($OUT/mug_scene/objects/), but no candidate survived" \
          "the hand pose / collision filters (a known open problem, see README 'Status')" ;;
  *) echo "demo: scan failed (exit $rc)"; exit $rc ;;
esac

echo "demo: mesh -> grasps on datasets/objects/tomato_soup_can.obj (parallel_jaw hand)"
"$BIN" plan datasets/objects/tomato_soup_can.obj --hand parallel_jaw --candidates 100 \
  --out "$OUT/soup_can_grasps.json" --render "$OUT/soup_can.png" || exit $?
echo "demo: results in $OUT/: soup_can_grasps.json (best grasp first, each a valid 'raygrasp quality' file)," \
     "soup_can.png, mug_scene/"
