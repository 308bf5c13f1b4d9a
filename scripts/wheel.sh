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
    "scikit-build-core>=0.10" "pybind11>=3.0" "pybind11-stubgen~=3.0.0" "numpy>=1.23"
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
# headers: every header of the static OpenCV must be, comments aside (Debian patches a few
# comments), the same as the one the tree compiled with, except the two that describe a build
# (cvconfig.h: which optional libraries; opencv_modules.hpp: which modules), which relalt's
# sources do not read.
same_headers() {
  [ -f "$RELALT_WHEEL_BUILD_DIR/build.ninja" ] || { echo "[wheel] $RELALT_WHEEL_BUILD_DIR is not a Ninja tree of relalt" >&2; exit 1; }
  local dirs f d found n=0 bad=()
  mapfile -t dirs < <(grep -o -- '-isystem [^ ]*opencv4[^ ]*' "$RELALT_WHEEL_BUILD_DIR/build.ninja" | cut -d' ' -f2 | sort -u)
  [ ${#dirs[@]} -gt 0 ] || { echo "[wheel] no OpenCV include directory in $RELALT_WHEEL_BUILD_DIR/build.ninja" >&2; exit 1; }
  strip() { g++ -fpreprocessed -dD -E -P -x c++ "$1" 2>/dev/null | grep -v '^[[:space:]]*$'; }
  while IFS= read -r f; do
    found=""
    for d in "${dirs[@]}"; do [ -f "$d/$f" ] && { found="$d/$f"; break; }; done
    if [ -z "$found" ] || ! cmp -s <(strip "$PREFIX/include/opencv4/$f") <(strip "$found"); then bad+=("$f"); fi
    n=$((n + 1))
  done < <(cd "$PREFIX/include/opencv4" && find opencv2 -type f ! -name cvconfig.h ! -name opencv_modules.hpp | sort)
  if [ ${#bad[@]} -gt 0 ]; then
    echo "[wheel] $RELALT_WHEEL_BUILD_DIR compiled against other OpenCV headers (${dirs[*]}) than the static OpenCV's: ${bad[*]:0:8}" >&2
    exit 1
  fi
  if grep -rqE '#include.*(cvconfig|opencv_modules)' "$ROOT/src" "$ROOT/python/src" "$ROOT/include"; then
    echo "[wheel] relalt's sources include cvconfig.h or opencv_modules.hpp: the wheel must be compiled on its own" >&2
    exit 1
  fi
  echo "[wheel] $RELALT_WHEEL_BUILD_DIR's OpenCV headers (${dirs[*]}) are the static OpenCV's ($n files, comments aside)" >&2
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
