#!/usr/bin/env bash
# Quick start, command 2: set up and run every test. C++: build, ctest, build a consumer project
# against the installed package; the whole ctest suite again under ASan + UBSan (build/asan; with
# RELALT_ASAN_PYTHON=1 the Python suite too); each fuzz harness for FUZZ_SECONDS (default 20;
# build/fuzz). Python: pip install, pytest. Ends with ctest's and pytest's summaries.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$ROOT"
JOBS="${JOBS:-$(nproc)}"
BUILD="$ROOT/build/test"

echo "[test] C++ build (Release, tests, benchmarks)"
cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DRELALT_BUILD_TESTS=ON \
      -DRELALT_BUILD_BENCH=$([ -f "$ROOT/bench/CMakeLists.txt" ] && echo ON || echo OFF) -DCMAKE_INSTALL_PREFIX="$BUILD/install" >/dev/null
cmake --build "$BUILD" -j "$JOBS"
cmake --install "$BUILD" --component dev >/dev/null

echo "[test] consumer project against the installed package (find_package(relalt))"
cmake -S "$ROOT/examples/consumer" -B "$BUILD/consumer" -G Ninja -DCMAKE_PREFIX_PATH="$BUILD/install" >/dev/null
cmake --build "$BUILD/consumer" >/dev/null
"$BUILD/consumer/relalt_consumer"
"$BUILD/consumer/relalt_consumer_overlay"
"$BUILD/consumer/relalt_consumer_markers"

if [ -x "$BUILD/bench/relalt_bench" ]; then
  echo "[test] benchmark smoke run"
  "$BUILD/bench/relalt_bench" --benchmark_min_time=0.01 >/dev/null
fi

# RELALT_ASAN_PYTHON=1 also builds relalt._core with the sanitizers and runs the Python suite
# against it (off by default: it about doubles the sanitizer build's time).
ASAN_PYTHON="${RELALT_ASAN_PYTHON:-0}"
echo "[test] C++ under AddressSanitizer + UndefinedBehaviorSanitizer (asan preset, build/asan)"
if [ "$ASAN_PYTHON" = 1 ]; then
  "$VENV_PY" -m pip install -q --disable-pip-version-check "pybind11>=3.0"
  cmake --preset asan -G Ninja -DRELALT_BUILD_PYTHON=ON -DPython_EXECUTABLE="$VENV_PY" \
        -Dpybind11_DIR="$("$VENV_PY" -c 'import pybind11; print(pybind11.get_cmake_dir())')" >/dev/null
else
  cmake --preset asan -G Ninja -DRELALT_BUILD_PYTHON=OFF >/dev/null
fi
cmake --build "$ROOT/build/asan" -j "$JOBS"
ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:abort_on_error=1" UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1" \
  ctest --preset asan -j "$JOBS"

echo "[test] fuzzing: each libFuzzer harness for ${FUZZ_SECONDS:-20} s (scripts/fuzz.sh, build/fuzz)"
JOBS="$JOBS" bash "$ROOT/scripts/fuzz.sh" "${FUZZ_SECONDS:-20}"

echo "[test] Python package"
"$VENV_PY" -m pip install -q --disable-pip-version-check "$ROOT[test,cli]"

echo "[test] Python benchmark smoke run"
"$VENV_PY" "$ROOT/bench/bench_python.py" --smoke
if [ "$ASAN_PYTHON" = 1 ]; then
  echo "[test] pytest against the ASan + UBSan build of relalt._core (scripts/asan-pytest.sh)"
  if VENV_PY="$VENV_PY" bash "$ROOT/scripts/asan-pytest.sh" >"$ROOT/build/asan/pytest.log" 2>&1; then
    echo "[test] under ASan + UBSan: $(tail -n 1 "$ROOT/build/asan/pytest.log")"
  else
    tail -n 60 "$ROOT/build/asan/pytest.log"
    exit 1
  fi
fi

echo "[test] ctest"
(cd "$BUILD" && ctest --output-on-failure -j "$JOBS")
echo "[test] pytest"
"$VENV_PY" -m pytest -q "$ROOT/tests/python"
