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
  0) echo "demo: grasps found: $OUT/mug_scene/summary.json (best first per object), picture $OUT/mug_scene/scene.png" ;;
  1) echo "demo: the scan ran but found no grasp on the mug (see $OUT/mug_scene/summary.json): this is a regression"; exit 1 ;;
  *) echo "demo: scan failed (exit $rc)"; exit $rc ;;
esac

echo "demo: mesh -> grasps on datasets/objects/mustard_bottle.obj (dlr4 four-finger hand, 200 candidates)"
"$BIN" plan datasets/objects/mustard_bottle.obj --hand dlr4 --candidates 200 \
  --out "$OUT/mustard_grasps.json" --render "$OUT/mustard.png" --scene-ply "$OUT/mustard_scene.ply" || exit $?
echo "demo: results in $OUT/: mustard_grasps.json (best grasp first, each a valid 'raygrasp quality' file)," \
     "mustard.png, mustard_scene.ply (MeshLab / Open3D), mug_scene/"
