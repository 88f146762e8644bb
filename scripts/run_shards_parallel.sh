#!/usr/bin/env bash
# Runs a dataset manifest as N shards in parallel on one machine with GNU parallel, all shards
# writing into the same output folder (README "Dataset runs"). Each shard runs
#   raygrasp run MANIFEST --out OUT --shard K/N --threads 1      (K = 0 .. N-1)
# which is exactly the command line of the Slurm array job in the README. Items already done are
# skipped (--resume), so the script can simply be run again after an interruption.
#
# usage: scripts/run_shards_parallel.sh MANIFEST OUT [N (default: nproc)] [RAYGRASP_BIN]
# exit:  as one unsharded run: 0 ok, 1 nothing found, 2 bad input, 4 some items failed.
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: $0 MANIFEST OUT [N] [RAYGRASP_BIN]" >&2
  exit 2
fi
MANIFEST=$1
OUT=$2
N=${3:-$(nproc)}
BIN=${4:-$(dirname "$0")/../build/bin/raygrasp}
command -v parallel > /dev/null || { echo "$0: GNU parallel is not installed (Debian: apt-get install parallel)" >&2; exit 2; }
mkdir -p "$OUT"
JOBLOG=$(mktemp "${TMPDIR:-/tmp}/raygrasp_parallel.XXXXXX")
trap 'rm -f "$JOBLOG"' EXIT

# --halt never: one failing shard must not stop the others. Each shard's stdout line (its JSON
# report) is printed as the shard ends (--line-buffer keeps lines whole).
parallel --will-cite --halt never --line-buffer --jobs "$N" --joblog "$JOBLOG" \
  "$BIN" run "$MANIFEST" --out "$OUT" --shard {}/"$N" --threads 1 --resume ::: $(seq 0 $((N - 1))) || true

# The joblog's 7th column is each shard's exit value (8th: the signal that killed it). Combined
# like one unsharded run: a crash or bad input (anything but 0, 1, 4) wins, then 4 (some items
# failed), then 0 (some shard found grasps), else 1 (nothing found anywhere).
status=$(awk 'NR > 1 { v = ($8 != 0) ? 128 + $8 : $7; seen[v] = 1; if (v != 0 && v != 1 && v != 4 && v > other) other = v }
              END { if (other) print other; else if (4 in seen) print 4; else if (0 in seen) print 0; else print 1 }' "$JOBLOG")
echo "run_shards_parallel: $N shards done, exit status $status; table: $OUT/summary.csv" >&2
exit "$status"
