#!/usr/bin/env bash
# Runs every libFuzzer target in BUILD/bin for SECONDS each, starting from a scratch copy of its
# seed corpus tests/fuzz_corpus/<reader>/ (the repo is never modified). Every target runs even
# after a failure; the script fails if any target crashed, hung, leaked or hit UB. A crashing
# input is kept in results/fuzz/ — add it to tests/fuzz_corpus/<reader>/ and as a regression test.
set -uo pipefail
BUILD=${1:-build-asan}
SECONDS_EACH=${2:-30}
mkdir -p results/fuzz
shopt -s nullglob
targets=("$BUILD"/bin/fuzz_*)
[ ${#targets[@]} -gt 0 ] || { echo "fuzz: no fuzz_* targets in $BUILD/bin (build the 'fuzzers' target)"; exit 2; }
status=0
for f in "${targets[@]}"; do
  name=$(basename "$f"); reader=${name#fuzz_}
  work=$(mktemp -d)
  [ -d "tests/fuzz_corpus/$reader" ] && cp -r "tests/fuzz_corpus/$reader/." "$work/"
  echo "fuzz: $name for ${SECONDS_EACH}s ($(ls "$work" | wc -l) seeds)"
  # allocator_may_return_null: an absurd allocation throws std::bad_alloc (which the readers turn
  # into InputError, as in a normal build) instead of ASan aborting. -timeout: one input taking
  # longer than 20 s is a hang.
  if ! ASAN_OPTIONS=allocator_may_return_null=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
       LSAN_OPTIONS=suppressions="$PWD/scripts/sanitizers/lsan.supp":print_suppressions=0 \
       "$f" "$work" -max_total_time="$SECONDS_EACH" -timeout=20 -rss_limit_mb=3000 \
       -artifact_prefix="results/fuzz/$name-" -print_final_stats=1 > "results/fuzz/$name.log" 2>&1; then
    echo "fuzz: $name FAILED — see results/fuzz/$name.log"; tail -40 "results/fuzz/$name.log"; status=1
  else
    runs=$(grep -E "^stat::number_of_executed_units" "results/fuzz/$name.log" | awk '{print $2}')
    cov=$(grep -E "^#[0-9]+" "results/fuzz/$name.log" | tail -1 | grep -oE "cov: [0-9]+")
    echo "fuzz: $name ok: ${runs:-?} inputs, ${cov:-cov: ?}"
  fi
  rm -rf "$work"
done
exit $status
