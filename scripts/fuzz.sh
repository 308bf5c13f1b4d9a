#!/usr/bin/env bash
# Fuzzing (docs/robustness.md): builds the libFuzzer harnesses of fuzz/ with Clang, ASan and UBSan
# into build/$FUZZ_PRESET (default the `fuzz` preset; CI uses `asan`, whose tree also holds the
# sanitized tests) and runs each one for SECONDS (default 20), starting from its
# committed seeds in fuzz/corpus/<harness>/ (which it never modifies). Fails on any crash,
# sanitizer report, leak, timeout or failed property, and keeps the input that did it in
# build/fuzz/artifacts/. Prints the executions per harness.
#   scripts/fuzz.sh [SECONDS] [HARNESS...]      e.g. scripts/fuzz.sh 3600 fuzz_estimate
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
SECS="${1:-20}"
shift || true
JOBS="${JOBS:-$(nproc)}"
PRESET="${FUZZ_PRESET:-fuzz}"
BUILD="$ROOT/build/$PRESET"

# Quiet when it works; the log's tail when configuring or building fails.
mkdir -p "$BUILD"
if ! { CC=clang CXX=clang++ cmake --preset "$PRESET" -G Ninja && cmake --build "$BUILD" -j "$JOBS"; } \
       >"$BUILD/build.log" 2>&1; then
  echo "[fuzz] building the harnesses FAILED ($BUILD/build.log):"
  grep -E -A3 'error|FAILED' "$BUILD/build.log" | head -n 60
  exit 1
fi
HARNESSES=("$@")
[ ${#HARNESSES[@]} -eq 0 ] && mapfile -t HARNESSES < "$BUILD/fuzz/fuzzers.txt"

WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
mkdir -p "$BUILD/artifacts"
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:abort_on_error=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
# One harness per core at a time (JOBS), each reported when it ends.
run_one() {
  local h="$1" log="$WORK/$1/log" execs rate cov
  mkdir -p "$WORK/$h/corpus"
  # New inputs go to the scratch corpus (first directory); the committed seeds are read only.
  if "$BUILD/fuzz/$h" -max_total_time="$SECS" -print_final_stats=1 -timeout=10 -rss_limit_mb=2048 \
       -detect_leaks=1 -artifact_prefix="$BUILD/artifacts/$h-" \
       "$WORK/$h/corpus" "$ROOT/fuzz/corpus/$h" >"$log" 2>&1; then
    execs="$(awk '/stat::number_of_executed_units/ {print $2}' "$log")"
    rate="$(awk '/stat::average_exec_per_sec/ {print $2}' "$log")"
    cov="$(grep -o 'cov: [0-9]*' "$log" | tail -1 || true)"
    echo "[fuzz] $h: $execs executions in ${SECS} s ($rate/s, $cov), no crash, no sanitizer report, no leak"
  else
    echo "[fuzz] $h FAILED; the input is in $BUILD/artifacts/ (replay: $BUILD/fuzz/$h <file>):"
    grep -v '^#' "$log" | tail -n 40
    return 1
  fi
}
for h in "${HARNESSES[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$JOBS" ]; do wait -n || true; done
  { rc=0; run_one "$h" || rc=1; echo "$rc" >"$WORK/$h.rc"; } &
done
wait
status=0
for h in "${HARNESSES[@]}"; do [ "$(cat "$WORK/$h.rc" 2>/dev/null)" = 0 ] || status=1; done
exit $status
