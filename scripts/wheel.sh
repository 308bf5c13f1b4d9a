#!/usr/bin/env bash
# Builds the self-contained wheel (docs/wheel.md): relalt._core linked against the minimal static
# OpenCV of scripts/opencv-static.sh (cached), Eigen's headers at compile time only, then
# `auditwheel repair`. Usage: bash scripts/wheel.sh [PYTHON]   (default: python3; any CPython 3.9+).
# Prints the repaired wheel's path, its size and the tag `auditwheel show` gives; each step's time.
# Output: build/wheel/dist/ (as built) and build/wheel/repaired/ (what to install or publish).
#
# RELALT_WHEEL_BUILD_DIR=DIR: build the wheel from an existing CMake tree of relalt (scripts/test.sh
# passes build/test, configured with Debian's OpenCV 4.6) instead of its own: the tree's objects
# are linked once more, against the static OpenCV (python/CMakeLists.txt, _core_wheel), and nothing
# is compiled again. PYTHON must then be the interpreter that tree was configured with (with
# scikit-build-core and pybind11), and the tree's OpenCV headers must be the static OpenCV's:
# checked first.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PY="${1:-python3}"
command -v "$PY" >/dev/null || { echo "[wheel] no such interpreter: $PY" >&2; exit 1; }
OUT="$ROOT/build/wheel"
step() { local name="$1" t0=$SECONDS; shift; "$@"; echo "[wheel] $name: $((SECONDS - t0)) s" >&2; }

# The build venv (auditwheel, patchelf) is per interpreter, so versions can sit side by side.
tag="$("$PY" -c 'import sys; print(f"cp{sys.version_info[0]}{sys.version_info[1]}")')"
VENV="$OUT/venv-$tag"

opencv() { PREFIX="$(bash "$ROOT/scripts/opencv-static.sh")"; }
venv() {
  [ -x "$VENV/bin/python" ] || "$PY" -m venv "$VENV"
  "$VENV/bin/python" -m pip install -q --disable-pip-version-check --upgrade pip auditwheel patchelf \
    "scikit-build-core>=0.10" "pybind11>=3.0"
}
wheel() {
  rm -f "$OUT/dist/relalt-"*"-$tag-"*.whl
  if [ -n "${RELALT_WHEEL_BUILD_DIR:-}" ]; then
    # The tree's own options are kept (tests, benchmarks); pip's configure only adds the static OpenCV.
    "$PY" -m pip wheel -q --disable-pip-version-check --no-deps --no-build-isolation -w "$OUT/dist" "$ROOT" \
      -C build-dir="$RELALT_WHEEL_BUILD_DIR" -C install.components=python_wheel \
      -C cmake.define.RELALT_WHEEL_OPENCV_DIR="$PREFIX" \
      -C cmake.define.RELALT_BUILD_TESTS="$(cache_var RELALT_BUILD_TESTS)" \
      -C cmake.define.RELALT_BUILD_BENCH="$(cache_var RELALT_BUILD_BENCH)"
    return
  fi
  # Its own CMake build dir: the source install's (build/python-*) is configured for Debian's OpenCV.
  # No build isolation: the build venv has pyproject's build requirements, and a fixed pybind11
  # path lets a rebuild recompile only what changed.
  "$VENV/bin/python" -m pip wheel -q --disable-pip-version-check --no-deps --no-build-isolation -w "$OUT/dist" "$ROOT" \
    -C cmake.define.OpenCV_DIR="$PREFIX/lib/cmake/opencv4" -C "build-dir=$OUT/cmake-{wheel_tag}"
}
cache_var() { sed -n "s/^$1:[A-Z]*=//p" "$RELALT_WHEEL_BUILD_DIR/CMakeCache.txt"; }
# Objects compiled against one OpenCV and linked against another are sound only for the same
# headers: the tree's OpenCV must be the same release, and every header of the modules relalt
# uses byte-identical, except the two that list a build's modules and CPU features.
same_headers() {
  local tree_inc="" d
  [ -f "$RELALT_WHEEL_BUILD_DIR/CMakeCache.txt" ] || { echo "[wheel] $RELALT_WHEEL_BUILD_DIR is not a CMake tree" >&2; exit 1; }
  d="$(cache_var OpenCV_DIR)"
  for tree_inc in "$d/../../../include/opencv4" "/usr/include/opencv4" ""; do
    [ -f "$tree_inc/opencv2/core/version.hpp" ] && break
  done
  [ -n "$tree_inc" ] || { echo "[wheel] cannot find the headers of $RELALT_WHEEL_BUILD_DIR's OpenCV ($d)" >&2; exit 1; }
  local diffs
  diffs="$(cd "$PREFIX/include/opencv4" && find opencv2 -type f ! -name opencv_modules.hpp ! -name cv_cpu_config.h \
             -exec cmp -s {} "$tree_inc/{}" \; -o -print)"
  if [ -n "$diffs" ]; then
    echo "[wheel] the OpenCV headers of $RELALT_WHEEL_BUILD_DIR ($tree_inc) differ from the static OpenCV's:" >&2
    echo "$diffs" | head -n 10 >&2
    exit 1
  fi
  echo "[wheel] $tree_inc and the static OpenCV's headers are the same ($(find "$PREFIX/include/opencv4/opencv2" -type f | wc -l) files)" >&2
}
repair() {
  rm -f "$OUT/repaired/relalt-"*"-$tag-"*.whl
  # The venv's patchelf first: auditwheel needs >= 0.14.5, Debian 12 ships 0.14.3.
  PATH="$VENV/bin:$PATH" "$VENV/bin/auditwheel" repair -w "$OUT/repaired" "$OUT/dist/relalt-"*"-$tag-"*.whl >"$OUT/repair-$tag.log" 2>&1 \
    || { cat "$OUT/repair-$tag.log" >&2; exit 1; }
}

mkdir -p "$OUT"
step "static OpenCV" opencv
[ -z "${RELALT_WHEEL_BUILD_DIR:-}" ] || same_headers
step "build venv" venv
step "wheel build" wheel
step "auditwheel repair" repair
WHL="$(ls "$OUT/repaired/relalt-"*"-$tag-"*.whl)"
PLAT="$("$VENV/bin/auditwheel" show "$WHL" | tr -s ' \n' ' ' | grep -oE 'consistent with the following platform tag: "[^"]+"' | cut -d'"' -f2)"
echo "[wheel] size: $(du -k "$WHL" | cut -f1) KiB ($(stat -c %s "$WHL") bytes)"
echo "[wheel] auditwheel show: $PLAT"
echo "$WHL"
