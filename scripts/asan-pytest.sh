#!/usr/bin/env bash
# Runs the Python test suite against the ASan + UBSan build of relalt._core in build/asan-gcc (built
# by scripts/test.sh with -DRELALT_BUILD_PYTHON=ON): the package's Python files, that _core and the
# stubs the build generated from it are staged in build/asan-gcc/python-pkg and put first on
# PYTHONPATH; the sanitizer runtime is preloaded into the (uninstrumented) interpreter. Leak
# detection is off here: CPython itself does not free everything at exit. Extra arguments go to pytest.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${ASAN_BUILD:-$ROOT/build/asan-gcc}"  # the asan-gcc preset (the asan preset is Clang)
VENV_PY="${VENV_PY:-$ROOT/.venv/bin/python}"
core="$(ls "$BUILD"/python/_core*.so 2>/dev/null | head -n 1 || true)"
if [ -z "$core" ]; then
  echo "no $BUILD/python/_core*.so: configure the asan preset with -DRELALT_BUILD_PYTHON=ON first" >&2
  exit 1
fi
CXX_USED="$(sed -n 's/^CMAKE_CXX_COMPILER:[A-Z]*=//p' "$BUILD/CMakeCache.txt")"
LIBASAN="$("$CXX_USED" -print-file-name=libasan.so)"
LIBSTDCXX="$("$CXX_USED" -print-file-name=libstdc++.so.6)"
if [ ! -f "$LIBASAN" ]; then
  echo "cannot find libasan.so for $CXX_USED (this step supports gcc builds)" >&2
  exit 1
fi
PKG="$BUILD/python-pkg"
rm -rf "$PKG"
mkdir -p "$PKG"
cp -r "$ROOT/python/relalt" "$PKG/"
cp "$core" "$PKG/relalt/"
# The type stubs the build generated from that module (python/CMakeLists.txt, make_stubs.py).
[ -f "$BUILD/python/stubs/relalt/_core/__init__.pyi" ] || { echo "no stubs in $BUILD/python/stubs: built with RELALT_PYTHON_STUBS=OFF?" >&2; exit 1; }
cp -r "$BUILD/python/stubs/relalt/_core" "$PKG/relalt/"
# libstdc++ is preloaded too: the interpreter does not link it, and ASan must intercept
# __cxa_throw (pybind11 reports errors by throwing).
LD_PRELOAD="$LIBASAN:$LIBSTDCXX" PYTHONMALLOC=malloc PYTHONPATH="$PKG" \
ASAN_OPTIONS="detect_leaks=0:halt_on_error=1:abort_on_error=1" \
UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1" \
  "$VENV_PY" -m pytest -q -p no:cacheprovider "$ROOT/tests/python" "$@"
