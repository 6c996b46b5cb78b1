#!/usr/bin/env bash
# run_fuzzer.sh HARNESS RUN_DIR SEED_GLOB...: one fuzz run of MMM_FUZZ_SECONDS (default 60).
# The corpus starts afresh in RUN_DIR/corpus from the seed files (libFuzzer adds what it finds there,
# never in the source tree); a crash, leak, timeout or sanitizer report leaves its input in RUN_DIR
# and fails the run (libFuzzer's exit code).
set -euo pipefail
harness=$1 run=$2
shift 2
rm -rf "$run"
mkdir -p "$run/corpus"
shopt -s nullglob
for glob in "$@"; do
  for f in $glob; do cp "$f" "$run/corpus/"; done
done
[ -n "$(ls -A "$run/corpus")" ] || { echo "run_fuzzer.sh: no seed files match $*" >&2; exit 1; }
seconds=${MMM_FUZZ_SECONDS:-60}
export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=1:detect_leaks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
# libFuzzer's own output goes to RUN_DIR/fuzz.log;
# the run prints one line of figures, and on a finding the log's end (the report, the input's name).
rc=0
"$harness" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=2048 -max_len=65536 \
  -print_final_stats=1 -artifact_prefix="$run/" "$run/corpus" > "$run/fuzz.log" 2>&1 || rc=$?
stat() { grep -a "^stat::$1:" "$run/fuzz.log" | awk '{print $2}'; }
echo "$(basename "$harness"): ${seconds} s, $(stat number_of_executed_units) inputs ($(stat average_exec_per_sec)/s)," \
  "$(ls "$run/corpus" | wc -l) in the corpus, peak RSS $(stat peak_rss_mb) MB, exit $rc"
if [ "$rc" -ne 0 ]; then
  tail -n 80 "$run/fuzz.log" >&2
  ls "$run"/crash-* "$run"/leak-* "$run"/timeout-* "$run"/oom-* 2>/dev/null >&2 || true
fi
exit "$rc"
