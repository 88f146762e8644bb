#!/usr/bin/env bash
# Runs every libFuzzer target in BUILD/bin from a scratch copy of its seed corpus
# tests/fuzz_corpus/<reader>/ (the repo is never modified), deterministically: a fixed -seed and a
# fixed number of inputs per target (-runs, below), so two runs of the same tree execute the same
# inputs and grow the same corpus (--check-determinism runs every target twice and compares; see
# FUZZ_ENV below for what that takes). -max_total_time only caps a slow machine: a capped run is a
# prefix of the same sequence, which was run in full here before the numbers were committed.
#
#   scripts/fuzz.sh [BUILD] [CAP_SECONDS]       the CI run (make fuzz)
#   FUZZ_RUNS=-1 scripts/fuzz.sh B 300          explore: each target for 300 s (local, not CI)
#   scripts/fuzz.sh --check-determinism [BUILD] every target twice, grown corpora compared
#   FUZZ_SCALE=25 ...                           a quarter of the inputs of every target
#
# Every target runs even after a failure; the script fails if any target crashed, hung, leaked,
# hit UB or ran out of memory. A failing input is kept in results/fuzz/ — add it to
# tests/fuzz_corpus/<reader>/ as regression_<what> (fuzz_corpus_test replays it in every build).
set -uo pipefail
check=0
if [ "${1:-}" = "--check-determinism" ]; then check=1; shift; fi
BUILD=${1:-build-asan}
CAP_SECONDS=${2:-90}
# The target's argv must be the same string everywhere (see FUZZ_ENV): the cap is written with a
# fixed width, so a different cap does not move the stack.
CAP_ARG=$(printf "%05d" "$CAP_SECONDS")
SEED=${FUZZ_SEED:-1}
SLOW_SECONDS=${FUZZ_SLOW_SECONDS:-10}  # one input slower than this is a finding (a near-hang)

# Inputs per target: about 30 s each on the 2-core development machine under load (ASan+UBSan,
# -O1). Calibrated 2026-12-14 (README "Reliability"); the mesh reader is slow per input (Assimp
# builds all its importers for every file).
declare -A RUNS=(
  [fuzz_grasp_json]=32000
  [fuzz_hand]=25000
  [fuzz_manifest]=150000
  [fuzz_mesh]=3000
  [fuzz_pcd]=11000
)

mkdir -p results/fuzz
shopt -s nullglob
targets=()
for f in "$BUILD"/bin/fuzz_*; do
  case "$f" in *_test) ;; *) targets+=("$f") ;; esac  # fuzz_corpus_test is a GoogleTest binary
done
[ ${#targets[@]} -gt 0 ] || { echo "fuzz: no fuzz_* targets in $BUILD/bin (build the 'fuzzers' target)"; exit 2; }

# One run of target $1 with log $2, its grown corpus kept in $3 (the caller removes it).
run_one() {
  local f=$1 log=$2 work=$3 name reader runs
  name=$(basename "$f"); reader=${name#fuzz_}
  runs=$(runs_of "$name")
  rm -rf "$work"; mkdir -p "$work"
  [ -d "tests/fuzz_corpus/$reader" ] && cp -r "tests/fuzz_corpus/$reader/." "$work/"
  # allocator_may_return_null: an absurd allocation throws std::bad_alloc (which the readers turn
  # into InputError, as in a normal build) instead of ASan aborting. -reload=0: never re-read the
  # corpus folder (a timed event). -timeout=600: libFuzzer's hang watchdog is a SIGALRM every
  # timeout/2 + 1 s, whose signal frame lands on the stack at an arbitrary point of an input and
  # changed later inputs; with 600 it never fires in a run of this length. Slow inputs are caught
  # from the final stats instead (slowest_unit_time_sec, see SLOW_SECONDS) and a real hang by the
  # outer timeout, which kills the target (the input is then the last one in the log's corpus).
  timeout -s KILL $(( CAP_SECONDS + 120 )) "${FUZZ_ENV[@]}" "$f" "$work" -seed="$SEED" -runs="$runs" -max_total_time="$CAP_ARG" -timeout=600 -rss_limit_mb=3000 \
    -reload=0 -verbosity=0 -artifact_prefix="results/fuzz/$name-" -print_final_stats=1 > "$log" 2>&1 || return 1
  local slow
  slow=$(grep -E "^stat::slowest_unit_time_sec" "$log" | awk '{print $2}')
  if [ "${slow:-0}" -gt "$SLOW_SECONDS" ]; then echo "fuzz: an input took ${slow} s (limit ${SLOW_SECONDS} s): a hang" >> "$log"; return 1; fi
}

runs_of() { local r=${FUZZ_RUNS:-${RUNS[$1]:-10000}}; [ "$r" -gt 0 ] && r=$(( r * ${FUZZ_SCALE:-100} / 100 )); echo "$r"; }

# libFuzzer's -seed alone does not make two runs equal here (checked: they drifted apart after a
# few thousand inputs). Its comparison tracing feeds operands into the mutations, and some of
# them depend on the process: an address (a stack pointer became a dictionary entry), bytes left
# on the stack by its own progress lines (whose exec/s and rss figures change from run to run;
# with -verbosity=0 the drift went away), and any path with a process id in it. So the runs get
# no address randomisation (setarch -R), the same argv and environment strings everywhere
# (env -i, relative paths: the same scratch folder name for both runs of a check, a fixed-width
# cap), no progress lines, and the harness writes its inputs to a fixed relative folder
# (fuzz/fuzz_targets.hpp).
FUZZ_ENV=(setarch "$(uname -m)" -R env -i PATH=/usr/bin:/bin LANG=C
  ASAN_OPTIONS=allocator_may_return_null=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  LSAN_OPTIONS=suppressions=scripts/sanitizers/lsan.supp:print_suppressions=0)

# What a run produced: its corpus (inputs are named by their SHA-1) and its unit counts.
fingerprint() {
  echo "corpus $(ls "$2" | sort | sha1sum | cut -c1-12), $(grep -E "^stat::new_units_added" "$1" | awk '{print $2}') new inputs"
}

status=0
for f in "${targets[@]}"; do
  name=$(basename "$f")
  runs=$(runs_of "$name")
  log="results/fuzz/$name.log"; work="results/fuzz/work-$name"
  t0=$(date +%s)
  echo "fuzz: $name: seed $SEED, $runs inputs (cap ${CAP_SECONDS}s), $(ls "tests/fuzz_corpus/${name#fuzz_}" 2>/dev/null | wc -l) seeds"
  if ! run_one "$f" "$log" "$work"; then
    echo "fuzz: $name FAILED — see $log"; tail -40 "$log"; status=1; rm -rf "$work"; continue
  fi
  t1=$(date +%s)
  done_runs=$(grep -E "^stat::number_of_executed_units" "$log" | awk '{print $2}')
  capped=""
  if [ "$runs" -gt 0 ] && [ "${done_runs:-0}" -lt "$runs" ]; then capped=" (capped by ${CAP_SECONDS}s: a prefix of the sequence)"; fi
  # Coverage of the grown corpus: one pass over it (-runs=0), which also replays every new input.
  cov=$("${FUZZ_ENV[@]}" "$f" "$work" -runs=0 -timeout=600 -rss_limit_mb=3000 2>&1 | grep -E "INITED" | grep -oE "cov: [0-9]+ ft: [0-9]+ corp: [0-9]+")
  print=$(fingerprint "$log" "$work")
  echo "fuzz: $name ok: ${done_runs:-?} inputs in $(( t1 - t0 )) s, $print, ${cov:-cov: ?}$capped"
  if [ $check = 1 ]; then
    first="results/fuzz/first-$name"
    rm -rf "$first"; mv "$work" "$first"
    if ! run_one "$f" "$log.again" "$work"; then
      echo "fuzz: $name FAILED on the second run — see $log.again"; status=1
    elif [ "$(fingerprint "$log.again" "$work")" = "$print" ] && diff -q <(ls "$first" | sort) <(ls "$work" | sort) > /dev/null; then
      echo "fuzz: $name deterministic: the second run grew the same corpus ($print)"
    else
      echo "fuzz: $name NOT deterministic: $print, then $(fingerprint "$log.again" "$work")"; status=1
    fi
    rm -rf "$first"
  fi
  rm -rf "$work"
done
exit $status
