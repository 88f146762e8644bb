#!/usr/bin/env bash
# make demo: the scan pipeline on the bundled real stereo scan of a mug, then the mesh planner on
# a bundled YCB object, with pictures. Results go to results/demo/.
set -uo pipefail
BUILD=${1:-build}
BIN="$BUILD/bin/raygrasp"
OUT=results/demo
mkdir -p "$OUT"

echo "demo: scan -> objects -> partial mesh -> occupancy -> completion -> grasps"
echo "      on datasets/scans/table_scene_mug_stereo_textured.pcd (parallel_jaw hand, the scan default)"
"$BIN" scan datasets/scans/table_scene_mug_stereo_textured.pcd --out "$OUT/mug_scene"
rc=$?
case $rc in
  0) echo "demo: grasps found: $OUT/mug_scene/summary.json, picture $OUT/mug_scene/scene.png" ;;
  1) echo "demo: the mug was segmented, meshed and completed ($OUT/mug_scene/objects/), but no candidate survived" \
          "the hand pose / collision filters (a known open problem, see README 'Status'); the scene picture is" \
          "$OUT/mug_scene/scene.png" ;;
  *) echo "demo: scan failed (exit $rc)"; exit $rc ;;
esac

echo "demo: mesh -> grasps on datasets/objects/mustard_bottle.obj (dlr4 four-finger hand, 200 candidates)"
"$BIN" plan datasets/objects/mustard_bottle.obj --hand dlr4 --candidates 200 \
  --out "$OUT/mustard_grasps.json" --render "$OUT/mustard.png" --scene-ply "$OUT/mustard_scene.ply" || exit $?
echo "demo: results in $OUT/: mustard_grasps.json (best grasp first, each a valid 'raygrasp quality' file)," \
     "mustard.png, mustard_scene.ply (MeshLab / Open3D), mug_scene/"
