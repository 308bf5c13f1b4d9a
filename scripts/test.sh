#!/usr/bin/env bash
# Quick start, command 2: set up and run every test. Three builds, each compiled once, and the
# estimator's onboard builds (aarch64, armhf under qemu-user; a Cortex-M7 under qemu-system-arm):
#   build/test  Release (GCC): library, tests, benchmarks and relalt._core; ctest, a consumer
#               project against the installed package, the benchmarks' smoke run; `pip install .`
#               reuses this tree (no second compile of the extension);
#   build/asan  Clang, ASan + UBSan: the whole ctest suite again and each libFuzzer harness for
#               FUZZ_SECONDS (default 20) from the same instrumented library;
#   the wheel   scripts/wheel.sh against a static OpenCV (cached outside the clone, built when
#               missing), installed by scripts/wheel-test.sh in a clean Debian 12 root (no compiler,
#               Eigen or OpenCV) where the whole Python suite runs against it.
# The source install (Debian's OpenCV) runs the Python tests whose subject is the install itself
# (test_linkage: which OpenCV is linked; test_overlay: the video codecs it has); the rest of the
# suite is the same code and runs once, against the wheel.
# RELALT_ASAN_PYTHON=1 also runs the Python suite against a GCC ASan build (build/asan-gcc).
# Prints each step's time; ends with ctest's and pytest's summaries.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$ROOT"
JOBS="${JOBS:-$(nproc)}"
BUILD="$ROOT/build/test"
T0=$SECONDS
step() { echo "[test] ($(( (SECONDS - T0) / 60 )) min $(( (SECONDS - T0) % 60 )) s) $*"; }

# The extension's build requirements, so that pip can reuse build/test (--no-build-isolation).
"$VENV_PY" -m pip install -q --disable-pip-version-check "scikit-build-core>=0.10" "pybind11>=3.0"
PYBIND11_DIR="$("$VENV_PY" -c 'import pybind11; print(pybind11.get_cmake_dir())')"

step "C++ build (Release: library, tests, benchmarks, relalt._core)"
cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DRELALT_BUILD_TESTS=ON \
      -DRELALT_BUILD_BENCH=ON -DRELALT_BUILD_PYTHON=ON -DPython_EXECUTABLE="$VENV_PY" \
      -Dpybind11_DIR="$PYBIND11_DIR" -DCMAKE_INSTALL_PREFIX="$BUILD/install" >/dev/null
cmake --build "$BUILD" -j "$JOBS"
cmake --install "$BUILD" --component dev >/dev/null

step "consumer project against the installed package (find_package(relalt))"
cmake -S "$ROOT/examples/consumer" -B "$BUILD/consumer" -G Ninja -DCMAKE_PREFIX_PATH="$BUILD/install" >/dev/null
cmake --build "$BUILD/consumer" >/dev/null
"$BUILD/consumer/relalt_consumer"
"$BUILD/consumer/relalt_consumer_overlay"
"$BUILD/consumer/relalt_consumer_markers"

step "benchmark smoke run"
"$BUILD/bench/relalt_bench" --benchmark_min_time=0.01 >/dev/null

step "onboard example on x86-64: find_package(relalt COMPONENTS estimator) with OpenCV hidden"
cmake -S "$ROOT/examples/onboard" -B "$BUILD/onboard" -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_PREFIX_PATH="$BUILD/install" -DCMAKE_DISABLE_FIND_PACKAGE_OpenCV=ON >/dev/null
cmake --build "$BUILD/onboard" >/dev/null
"$BUILD/onboard/relalt_onboard"

step "the estimator on aarch64 and armhf: cross builds, suite under qemu-user (scripts/cross.sh)"
"$BUILD/tests/cpp/estimator_vectors" >"$BUILD/estimator_vectors.txt"
HOST_VECTORS="$BUILD/estimator_vectors.txt" JOBS="$JOBS" bash "$ROOT/scripts/cross.sh" aarch64 armhf

step "the estimator on a Cortex-M7: size, stack, self-test under qemu-system-arm (scripts/cortex-m7.sh)"
JOBS="$JOBS" bash "$ROOT/scripts/cortex-m7.sh"

step "C++ under AddressSanitizer + UndefinedBehaviorSanitizer (Clang, asan preset, build/asan)"
cmake --preset asan -G Ninja >/dev/null
cmake --build "$ROOT/build/asan" -j "$JOBS"
ctest --preset asan -j "$JOBS"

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

step "Python package from source (pip install ., reusing build/test)"
"$VENV_PY" -m pip install -q --disable-pip-version-check --no-build-isolation \
  -C build-dir="$BUILD" -C cmake.define.RELALT_BUILD_TESTS=ON -C cmake.define.RELALT_BUILD_BENCH=ON \
  "$ROOT[test,cli,logs]"

step "Python benchmark smoke run"
"$VENV_PY" "$ROOT/bench/bench_python.py" --smoke

step "pytest against the source install: the install-specific tests"
"$VENV_PY" -m pytest -q -n "$JOBS" --dist loadfile "$ROOT/tests/python/test_linkage.py" "$ROOT/tests/python/test_overlay.py"

step "the wheel (scripts/wheel.sh: static OpenCV, cached in ${RELALT_CACHE:-$HOME/.cache/relalt})"
bash "$ROOT/scripts/wheel.sh" python3

step "ctest"
(cd "$BUILD" && ctest --output-on-failure -j "$JOBS")
step "pytest: the whole suite against the wheel, in a clean Debian 12 root (scripts/wheel-test.sh)"
JOBS="$JOBS" bash "$ROOT/scripts/wheel-test.sh"
