#!/usr/bin/env bash
# Runs every libFuzzer target in BUILD/bin for SECONDS each, starting from a scratch copy of its
# seed corpus tests/fuzz_corpus/<reader>/ (the repo is never modified). Fails on the first crash;
# the crashing input is kept in results/fuzz/ — turn it into a regression test.
set -uo pipefail
BUILD=${1:-build-fuzz}
SECONDS_EACH=${2:-30}
mkdir -p results/fuzz
status=0
for f in "$BUILD"/bin/fuzz_*; do
  name=$(basename "$f"); reader=${name#fuzz_}
  work=$(mktemp -d)
  [ -d "tests/fuzz_corpus/$reader" ] && cp -r "tests/fuzz_corpus/$reader/." "$work/"
  echo "fuzz: $name for ${SECONDS_EACH}s ($(ls "$work" | wc -l) seeds)"
  # allocator_may_return_null: an absurd allocation throws std::bad_alloc (which the readers turn into
  # InputError, as in a normal build) instead of ASan aborting.
  if ! ASAN_OPTIONS=allocator_may_return_null=1:fast_unwind_on_malloc=0 "$f" "$work" -max_total_time="$SECONDS_EACH" -timeout=20 -rss_limit_mb=3000 \
       -artifact_prefix="results/fuzz/$name-" -print_final_stats=0 > "results/fuzz/$name.log" 2>&1; then
    echo "fuzz: $name FAILED — see results/fuzz/$name.log"; tail -40 "results/fuzz/$name.log"; status=1
  else
    grep -E "^#[0-9]+.*DONE|Done [0-9]+ runs" "results/fuzz/$name.log" | tail -1
  fi
  rm -rf "$work"
done
exit $status
