#!/usr/bin/env bash
# make bench: every Google Benchmark target in BUILD/bin, 5 repetitions each, medians only.
# The machine may be shared and noisy: compare ratios within one run, quote medians.
# Results (JSON, one file per benchmark) go to results/bench/; a summary table is printed.
set -euo pipefail
BUILD=${1:-build}
REPS=${BENCH_REPETITIONS:-5}
OUT=results/bench
mkdir -p "$OUT"
shopt -s nullglob
benches=("$BUILD"/bin/bench_*)
if [ ${#benches[@]} -eq 0 ]; then
  echo "bench: no bench_* binaries in $BUILD/bin (configure with -DRAYGRASP_BENCHMARKS=ON)" >&2
  exit 2
fi
for b in "${benches[@]}"; do
  name=$(basename "$b")
  echo "bench: $name ($REPS repetitions, medians)" >&2
  tmp="$OUT/.$name.json.tmp"
  "$b" --benchmark_repetitions="$REPS" --benchmark_report_aggregates_only=true \
       --benchmark_out="$tmp" --benchmark_out_format=json \
       --benchmark_filter="${BENCH_FILTER:-.}" | grep -E "_median|^-|^Benchmark" || true
  mv "$tmp" "$OUT/$name.json"
done
echo "bench: JSON results in $OUT/" >&2
