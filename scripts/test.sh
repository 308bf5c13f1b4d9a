#!/usr/bin/env bash
# Quick start, command 2: set up and run every test.   scripts/test.sh [--quick]
#
#   build/test  Release (GCC): library, tests, benchmarks and relalt._core, compiled once: ctest;
#               `pip install .` reuses the tree (the source install, Debian's OpenCV); a consumer
#               project against the installed CMake package; the benchmarks' smoke run; the
#               onboard example; and the wheel's module, linked from the same objects against a
#               static OpenCV 4.6 (scripts/opencv-static.sh, built in the background while the
#               rest runs, cached outside the clone);
#   cross       the estimator for aarch64 and armhf, its suite under qemu-user (scripts/cross.sh),
#               and on a Cortex-M7 under qemu-system-arm (scripts/cortex-m7.sh);
#   build/asan  Clang, ASan + UBSan: the whole ctest suite again, and each libFuzzer harness for
#               FUZZ_SECONDS (default 20) from the same instrumented library;
#   the wheel   installed in a clean Debian 12 root (scripts/wheel-test.sh: no compiler, Eigen or
#               OpenCV; the root is made in the background), where the whole Python suite runs.
# The source install runs the Python tests whose subject is the install itself (test_linkage,
# test_overlay); the rest of the suite is the same code and runs once, against the wheel.
#
# --quick (the development loop): the Release build, ctest, and the whole Python suite against
# the source install; nothing else.
# RELALT_ASAN_PYTHON=1 also runs the Python suite against a GCC ASan build (build/asan-gcc).
#
# Every C++ build goes through ccache (its cache in ${RELALT_CACHE:-~/.cache/relalt}/ccache).
# Prints each step's time as it starts, a table of them at the end, then ctest's and pytest's
# summary lines. Logs of the background jobs: build/logs/.
set -euo pipefail
QUICK=0
case "${1:-}" in
  --quick) QUICK=1 ;;
  "") ;;
  *) echo "usage: scripts/test.sh [--quick]" >&2; exit 2 ;;
esac
T0=$SECONDS
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$ROOT"
JOBS="${JOBS:-$(nproc)}"
BUILD="$ROOT/build/test"
LOGS="$ROOT/build/logs"
CACHE="${RELALT_CACHE:-$HOME/.cache/relalt}"
mkdir -p "$LOGS"

export CCACHE_DIR="${CCACHE_DIR:-$CACHE/ccache}" CCACHE_BASEDIR="$ROOT" CCACHE_NOHASHDIR=1
export CCACHE_MAXSIZE="${CCACHE_MAXSIZE:-8G}"
export CMAKE_C_COMPILER_LAUNCHER=ccache CMAKE_CXX_COMPILER_LAUNCHER=ccache

# --- step times --------------------------------------------------------------------------------
STEP_NAMES=() STEP_TIMES=() STEP_T=$SECONDS STEP_CUR="" STEP_LAST="setup"
mmss() { printf '%d:%02d' $(($1 / 60)) $(($1 % 60)); }
# The CPU time the hypervisor gave to others ("steal", /proc/stat) since the start, in %: on a
# shared VM it makes every step slower, so the table says how much there was.
cpu_ticks() { awk '/^cpu /{t=0; for(i=2;i<=NF;i++) t+=$i; print t, $9}' /proc/stat; }
read -r CPU_T0 STEAL_T0 < <(cpu_ticks)
steal_pct() { local t s; read -r t s < <(cpu_ticks); echo $(( (s - STEAL_T0) * 100 / (t - CPU_T0 + 1) )); }
end_step() {
  [ -n "$STEP_CUR" ] || return 0
  STEP_NAMES+=("$STEP_CUR"); STEP_TIMES+=($((SECONDS - STEP_T))); STEP_CUR=""
}
step() {
  end_step
  STEP_CUR="$*"; STEP_LAST="$*"; STEP_T=$SECONDS
  echo "[test] ($(mmss $((SECONDS - T0)))) $*"
}
table() {
  local i
  echo "[test] step times (wall, $(nproc) cores):"
  for i in "${!STEP_NAMES[@]}"; do printf '    %7s  %s\n' "$(mmss "${STEP_TIMES[$i]}")" "${STEP_NAMES[$i]}"; done
  printf '    %7s  %s\n' "$(mmss $((SECONDS - T0)))" "total (CPU stolen by the hypervisor meanwhile: $(steal_pct) %)"
  # The work itself, whatever the machine's load: CPU time of every process this script waited for.
  # (`times` in this shell, not in a pipeline's subshell, which would have no children.)
  times >"$LOGS/times.txt"
  tail -n 1 "$LOGS/times.txt" | awk '{ split($1, u, "m"); split($2, s, "m")
    printf "    %7s  CPU time of the steps (user + sys), min\n", int(u[1] + s[1] + (u[2] + s[2]) / 60) }'
}
BG_PIDS=()
on_exit() {
  local rc=$?
  end_step
  local p; for p in "${BG_PIDS[@]}"; do kill -- "-$p" 2>/dev/null || kill "$p" 2>/dev/null || true; done
  if [ "$rc" != 0 ]; then
    table
    echo "[test] FAILED in: $STEP_LAST"
  fi
}
trap on_exit EXIT

# A job in the background at low priority (it takes the cores the steps leave idle), in its own
# process group; wait_bg NAME waits for it and shows its log's end if it failed.
declare -A BG=()
start_bg() {
  local name="$1"; shift
  set -m
  nice -n 10 "$@" >"$LOGS/$name.log" 2>&1 &
  set +m
  BG[$name]=$!; BG_PIDS+=($!)
  echo "[test] ($(mmss $((SECONDS - T0)))) started in the background: $name (build/logs/$name.log)"
}
wait_bg() {
  local name="$1" rc=0
  wait "${BG[$name]}" || rc=$?
  if [ "$rc" != 0 ]; then
    echo "[test] background job $name FAILED (rc $rc); the end of build/logs/$name.log:"
    tail -n 40 "$LOGS/$name.log"
    exit 1
  fi
}

# --- setup -------------------------------------------------------------------------------------
step "setup: Debian packages and .venv (scripts/setup.sh)"
if [ "$QUICK" = 0 ]; then
  # The static OpenCV needs only the compilers: it starts before the other packages are installed.
  relalt_apt "${APT_BUILD[@]}"
  start_bg opencv bash "$ROOT/scripts/opencv-static.sh"
  relalt_setup full
  start_bg root bash "$ROOT/scripts/wheel-test.sh" --prepare-root
else
  relalt_setup quick
fi
# The extension's build requirements, so that pip can reuse build/test (--no-build-isolation).
"$VENV_PY" -m pip install -q --disable-pip-version-check "scikit-build-core>=0.10" "pybind11>=3.0" \
    "pybind11-stubgen~=3.0.0" "numpy>=1.23"
PYBIND11_DIR="$("$VENV_PY" -c 'import pybind11; print(pybind11.get_cmake_dir())')"
ccache --zero-stats >/dev/null

# --- Release ------------------------------------------------------------------------------------
step "C++ build (Release: library, tests, benchmarks, relalt._core)"
cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DRELALT_BUILD_TESTS=ON \
      -DRELALT_BUILD_BENCH=ON -DRELALT_BUILD_PYTHON=ON -DPython_EXECUTABLE="$VENV_PY" \
      -Dpybind11_DIR="$PYBIND11_DIR" -DCMAKE_INSTALL_PREFIX="$BUILD/install" >/dev/null
cmake --build "$BUILD" -j "$JOBS"
echo "[test] ccache: $(ccache --print-stats | awk -F'\t' '$1=="direct_cache_hit"||$1=="preprocessed_cache_hit"{h+=$2} $1=="cache_miss"{m=$2} END{printf "%d hits, %d misses", h, m}')"

step "ctest (Release)"
(cd "$BUILD" && ctest --output-on-failure -j "$JOBS") >"$LOGS/ctest-release.log" 2>&1 || { tail -n 80 "$LOGS/ctest-release.log"; exit 1; }
tail -n 3 "$LOGS/ctest-release.log"

PIP_SOURCE=(-C build-dir="$BUILD" -C cmake.define.RELALT_BUILD_TESTS=ON -C cmake.define.RELALT_BUILD_BENCH=ON)
step "Python package from source (pip install ., reusing build/test)"
"$VENV_PY" -m pip install -q --disable-pip-version-check --no-build-isolation "${PIP_SOURCE[@]}" "$ROOT[test,cli,logs]"

if [ "$QUICK" = 1 ]; then
  step "pytest: the whole suite against the source install"
  "$VENV_PY" -m pytest -q -n "$JOBS" --dist loadfile "$ROOT/tests/python" >"$LOGS/pytest.log" 2>&1 || RC=$?
  grep -v "^$" "$LOGS/pytest.log" | sed -n '/short test summary/,$p' | head -n 60
  end_step; table
  grep -E "tests passed|tests failed" "$LOGS/ctest-release.log" | tail -n 1
  tail -n 1 "$LOGS/pytest.log"
  exit "${RC:-0}"
fi

step "pytest against the source install: the install-specific tests; Python benchmark smoke run"
"$VENV_PY" -m pytest -q -n "$JOBS" --dist loadfile "$ROOT/tests/python/test_linkage.py" "$ROOT/tests/python/test_overlay.py"
"$VENV_PY" "$ROOT/bench/bench_python.py" --smoke

step "installed CMake package: consumer project, benchmark smoke run, onboard example (OpenCV hidden)"
# --prefix: pip's configure (the step above) pointed the tree's install prefix at its wheel staging.
cmake --install "$BUILD" --component dev --prefix "$BUILD/install" >/dev/null
cmake -S "$ROOT/examples/consumer" -B "$BUILD/consumer" -G Ninja -DCMAKE_PREFIX_PATH="$BUILD/install" >/dev/null
cmake --build "$BUILD/consumer" >/dev/null
"$BUILD/consumer/relalt_consumer"
"$BUILD/consumer/relalt_consumer_overlay"
"$BUILD/consumer/relalt_consumer_markers"
"$BUILD/bench/relalt_bench" --benchmark_min_time=0.01 >/dev/null
cmake -S "$ROOT/examples/onboard" -B "$BUILD/onboard" -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_PREFIX_PATH="$BUILD/install" -DCMAKE_DISABLE_FIND_PACKAGE_OpenCV=ON >/dev/null
cmake --build "$BUILD/onboard" >/dev/null
"$BUILD/onboard/relalt_onboard"

# --- onboard builds ------------------------------------------------------------------------------
step "the estimator on aarch64 and armhf: cross builds, suite under qemu-user (scripts/cross.sh)"
"$BUILD/tests/cpp/estimator_vectors" >"$BUILD/estimator_vectors.txt"
HOST_VECTORS="$BUILD/estimator_vectors.txt" JOBS="$JOBS" bash "$ROOT/scripts/cross.sh" aarch64 armhf

step "the estimator on a Cortex-M7: size, stack, self-test under qemu-system-arm (scripts/cortex-m7.sh)"
JOBS="$JOBS" bash "$ROOT/scripts/cortex-m7.sh" >"$LOGS/cortex-m7.log" 2>&1 || { tail -n 60 "$LOGS/cortex-m7.log"; exit 1; }
grep -E "PASS|FAIL|flash|stack" "$LOGS/cortex-m7.log" | tail -n 8

# --- sanitizers ----------------------------------------------------------------------------------
step "C++ build under AddressSanitizer + UndefinedBehaviorSanitizer (Clang, asan preset, build/asan)"
cmake --preset asan -G Ninja >/dev/null
cmake --build "$ROOT/build/asan" -j "$JOBS"

step "ctest under ASan + UBSan"
ctest --preset asan -j "$JOBS" >"$LOGS/ctest-asan.log" 2>&1 || { tail -n 80 "$LOGS/ctest-asan.log"; exit 1; }
tail -n 3 "$LOGS/ctest-asan.log"

step "fuzzing: each libFuzzer harness for ${FUZZ_SECONDS:-20} s (scripts/fuzz.sh, build/asan)"
FUZZ_PRESET=asan JOBS="$JOBS" bash "$ROOT/scripts/fuzz.sh" "${FUZZ_SECONDS:-20}"

if [ "${RELALT_ASAN_PYTHON:-0}" = 1 ]; then
  step "pytest against a GCC ASan + UBSan build of relalt._core (asan-gcc preset, scripts/asan-pytest.sh)"
  cmake --preset asan-gcc -G Ninja -DRELALT_BUILD_PYTHON=ON -DPython_EXECUTABLE="$VENV_PY" \
        -Dpybind11_DIR="$PYBIND11_DIR" >/dev/null
  cmake --build "$ROOT/build/asan-gcc" -j "$JOBS"
  if VENV_PY="$VENV_PY" bash "$ROOT/scripts/asan-pytest.sh" >"$ROOT/build/asan-gcc/pytest.log" 2>&1; then
    echo "[test] under ASan + UBSan: $(tail -n 1 "$ROOT/build/asan-gcc/pytest.log")"
  else
    tail -n 60 "$ROOT/build/asan-gcc/pytest.log"
    exit 1
  fi
fi

# --- the wheel -----------------------------------------------------------------------------------
step "the wheel: waiting for the static OpenCV (background job opencv)"
wait_bg opencv
tail -n 2 "$LOGS/opencv.log" | head -n 1
step "the wheel (scripts/wheel.sh: build/test's objects linked against the static OpenCV, auditwheel)"
RELALT_WHEEL_BUILD_DIR="$BUILD" bash "$ROOT/scripts/wheel.sh" "$VENV_PY"

step "pytest: the whole suite against the wheel, in a clean Debian 12 root (scripts/wheel-test.sh)"
wait_bg root
JOBS="$JOBS" bash "$ROOT/scripts/wheel-test.sh" >"$LOGS/wheel-test.log" 2>&1 || RC=$?
grep -v "^$" "$LOGS/wheel-test.log" | sed -n '/short test summary/,$p' | head -n 60
grep -A12 "^\[wheel-test\] times:" "$LOGS/wheel-test.log" || true

end_step
table
grep -E "tests passed|tests failed" "$LOGS/ctest-release.log" | tail -n 1
tail -n 1 "$LOGS/wheel-test.log"
exit "${RC:-0}"
