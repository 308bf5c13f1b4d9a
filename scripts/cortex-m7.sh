#!/usr/bin/env bash
# scripts/cortex-m7.sh — relalt's estimator on a Cortex-M7: cross-build
# embedded/cortex-m7 with cmake/toolchains/cortex-m7.cmake into build/cortex-m7, report flash
# and worst-case stack per entry point, run the self-test under QEMU (mps2-an500, semihosting),
# check that a self-test with an injected fault fails, estimate cycles per call.
# Exits non-zero on any failure. Needs: gcc-arm-none-eabi, libnewlib-arm-none-eabi,
# libstdc++-arm-none-eabi-newlib, qemu-system-arm, libeigen3-dev, cmake, python3.
# Env: JOBS (default 2), BUILD (default build/cortex-m7), QEMU_TIMEOUT (default 60 s).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
BUILD=${BUILD:-$ROOT/build/cortex-m7}
JOBS=${JOBS:-2}
QEMU_TIMEOUT=${QEMU_TIMEOUT:-60}
M7=$ROOT/embedded/cortex-m7
for tool in arm-none-eabi-g++ arm-none-eabi-size arm-none-eabi-nm qemu-system-arm cmake python3; do
  command -v "$tool" >/dev/null || { echo "cortex-m7.sh: $tool not found" >&2; exit 1; }
done

mkdir -p "$BUILD"
echo "== build ($BUILD)"
# Never through ccache (which the caller may set in CMAKE_<LANG>_COMPILER_LAUNCHER): the stack
# report reads the call graphs (.ci) GCC writes beside each object, which a cache hit does not.
cmake -S "$M7" -B "$BUILD" --toolchain "$ROOT/cmake/toolchains/cortex-m7.cmake" \
  -DCMAKE_C_COMPILER_LAUNCHER= -DCMAKE_CXX_COMPILER_LAUNCHER= \
  -DCMAKE_BUILD_TYPE=MinSizeRel >"$BUILD/configure.log" 2>&1 || { cat "$BUILD/configure.log"; exit 1; }
cmake --build "$BUILD" -j "$JOBS"

echo "== PX4's rules at the symbol level (tests/cmake/check_symbols.cmake)"
mapfile -t OBJS < <(find "$BUILD/CMakeFiles/m7_estimator.dir" -name '*.o' -o -name '*.obj' | sort)
[ "${#OBJS[@]}" -ge 2 ] || { echo "no estimator objects under $BUILD" >&2; exit 1; }
cmake -DNM=arm-none-eabi-nm "-DFILES=$(IFS=';'; echo "${OBJS[*]}")" -P "$ROOT/tests/cmake/check_symbols.cmake"

echo "== size (whole images)"
arm-none-eabi-size "$BUILD"/selftest.elf "$BUILD"/bench.elf
echo "== largest functions in selftest.elf (nm --size-sort, bytes; per-entry totals below)"
arm-none-eabi-nm -C --size-sort -S "$BUILD"/selftest.elf | awk '$3 ~ /^[TtWw]$/' | tail -12 |
  while read -r _ size _ name; do printf '%7d %s\n' "$((16#$size))" "${name:0:110}"; done

echo "== worst-case stack and reachable code per entry point (stack_report.py)"
mapfile -t CI < <(find "$BUILD/CMakeFiles/m7_estimator.dir" -name '*.ci' | sort)
[ "${#CI[@]}" -ge 2 ] || { echo "no .ci call graphs under $BUILD" >&2; exit 1; }
STACK_OUT=$BUILD/stack_report.txt
# The 4 KB worst-case stack goal is enforced per entry point (--max-stack: the report exits 1
# and so does this script); the 32 KB code goal is for the union, reported in the summary.
python3 "$M7/stack_report.py" --elf "$BUILD/selftest.elf" "${CI[@]}" --max-stack 4096 \
  --entry 'relalt_m7::estimate(' --entry 'relalt_m7::estimate_with_uncertainty(' \
  --entry 'relalt::TargetFilter::update(double, Eigen::Matrix<double, 3, 1' | tee "$STACK_OUT"

run_qemu() {  # elf log
  timeout "$QEMU_TIMEOUT" qemu-system-arm -M mps2-an500 -cpu cortex-m7 -nographic -monitor none \
    -semihosting-config enable=on,target=native -kernel "$1" >"$2" 2>&1
}

echo "== self-test under QEMU (mps2-an500)"
set +e
run_qemu "$BUILD/selftest.elf" "$BUILD/selftest.log"; RC=$?
set -e
cat "$BUILD/selftest.log"
if [ "$RC" -ne 0 ] || ! grep -qx 'RESULT: PASS' "$BUILD/selftest.log"; then
  echo "cortex-m7.sh: self-test FAILED (qemu exit $RC; 124 = timeout, i.e. it did not run to the end)" >&2
  exit 1
fi

echo "== the self-test must be able to fail: RELALT_M7_INJECT_FAULT=1 (wrong sign of the expected h)"
set +e
run_qemu "$BUILD/selftest_fault.elf" "$BUILD/selftest_fault.log"; RCF=$?
set -e
grep '^FAIL\|^RESULT' "$BUILD/selftest_fault.log" || true
if [ "$RCF" -eq 0 ] || ! grep -qx 'RESULT: FAIL' "$BUILD/selftest_fault.log" ||
   ! grep -q '^FAIL estimate h = truth' "$BUILD/selftest_fault.log"; then
  echo "cortex-m7.sh: the fault-injected self-test did not fail as it must (qemu exit $RCF)" >&2
  exit 1
fi

echo "== instructions per call under QEMU, and a cycle estimate (cycles.py)"
python3 "$M7/cycles.py" --elf "$BUILD/bench.elf" --timeout "$QEMU_TIMEOUT" --trace "$BUILD/bench.trace" |
  tee "$BUILD/cycles.txt"

echo "== summary"
TEXT=$(arm-none-eabi-size -A "$BUILD/selftest.elf" | awk '$1 == ".text" { print $2 }')
awk -v text="$TEXT" '
  /^relalt_m7::estimate  / || /^relalt_m7::estimate_with_uncertainty / || /^relalt::TargetFilter::update / {
    printf "  %-40s stack %5d B (goal 4096: %s), code %6d B\n", $1, $2, ($2 <= 4096 ? "ok" : "OVER"), $3 }
  /^all entry points together/ { printf "  estimator code, 3 entry points:          %6d B (goal 32768: %s)\n", $NF, ($NF <= 32768 ? "ok" : "OVER") }
  END { printf "  selftest.elf .text (whole image):        %6d B\n", text }' "$STACK_OUT"
grep '^  ' "$BUILD/cycles.txt" | sed 's/^/ /' || true
grep '^# measured stack' "$BUILD/selftest.log" | sed 's/^# /  /'
echo "  self-test: $(grep '^SUMMARY' "$BUILD/selftest.log" | sed 's/SUMMARY: //') -> PASS; fault-injected variant fails as it must"
