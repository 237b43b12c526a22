#!/usr/bin/env bash
# The bad-input sweep of issue 16 (docs/fuzzing.md): a few hundred bad inputs by class (corrupt and
# truncated files of every format the commands read, out-of-range and non-finite numbers in every
# numeric option and key, empty and degenerate data, bad paths) for every command, each run with a
# time and memory limit and classified: clean refusal, refusal not naming the file, out of memory,
# internal error, crash, hang, silent accept of an invalid input, accepted with or without a warning.
# The inputs are small and synthetic (a tiny `hepaflow phantom` and files written by
# scripts/bad_input_sweep.py); nothing comes from the shared data folder. Not run in CI.
#
#   scripts/bad_input_sweep.sh [OUTPUT_DIR]      default OUTPUT_DIR: build/bad-input-sweep
#     HEPAFLOW=build/app/hepaflow  JOBS=2  TIMEOUT_S=60  MEMORY_KB=4194304 (ulimit -v)  ONLY=solve,check
#
# Prints the summary tables (by input class, by command) and writes OUTPUT_DIR/cases.csv (one row per
# case: command, class, expectation, outcome, exit code, seconds, the error line, the command line).
# Exits 0 whatever it finds: it measures, the tests assert. 5-7 minutes on 2 cores (1127 cases).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

hepaflow=${HEPAFLOW:-build/app/hepaflow}
output=${1:-build/bad-input-sweep}
[[ -x "$hepaflow" ]] || { echo "bad_input_sweep: no $hepaflow; build it first (ninja -C build hepaflow)" >&2; exit 2; }
mkdir -p "$output"
work=$(mktemp -d "${TMPDIR:-/tmp}/hepaflow-sweep.XXXXXX")
trap 'rm -rf "$work"' EXIT
python3 scripts/bad_input_sweep.py "$hepaflow" "$work" --output "$output" --jobs "${JOBS:-2}" \
  --timeout "${TIMEOUT_S:-60}" --memory-kb "${MEMORY_KB:-4194304}" --only "${ONLY:-}" | tee "$output/summary.txt"
