#!/usr/bin/env bash
# Builds the self-contained wheel (docs/wheel.md): relalt._core linked against the minimal static
# OpenCV of scripts/opencv-static.sh (cached), Eigen's headers at compile time only, then
# `auditwheel repair`. Usage: bash scripts/wheel.sh [PYTHON]   (default: python3; any CPython 3.9+).
# Prints the repaired wheel's path, its size and the tag `auditwheel show` gives; each step's time.
# Output: build/wheel/dist/ (as built) and build/wheel/repaired/ (what to install or publish).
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
  # Its own CMake build dir: the source install's (build/python-*) is configured for Debian's OpenCV.
  # No build isolation: the build venv has pyproject's build requirements, and a fixed pybind11
  # path lets a rebuild recompile only what changed.
  "$VENV/bin/python" -m pip wheel -q --disable-pip-version-check --no-deps --no-build-isolation -w "$OUT/dist" "$ROOT" \
    -C cmake.define.OpenCV_DIR="$PREFIX/lib/cmake/opencv4" -C "build-dir=$OUT/cmake-{wheel_tag}"
}
repair() {
  rm -f "$OUT/repaired/relalt-"*"-$tag-"*.whl
  # The venv's patchelf first: auditwheel needs >= 0.14.5, Debian 12 ships 0.14.3.
  PATH="$VENV/bin:$PATH" "$VENV/bin/auditwheel" repair -w "$OUT/repaired" "$OUT/dist/relalt-"*"-$tag-"*.whl >"$OUT/repair-$tag.log" 2>&1 \
    || { cat "$OUT/repair-$tag.log" >&2; exit 1; }
}

mkdir -p "$OUT"
step "static OpenCV" opencv
step "build venv" venv
step "wheel build" wheel
step "auditwheel repair" repair
WHL="$(ls "$OUT/repaired/relalt-"*"-$tag-"*.whl)"
PLAT="$("$VENV/bin/auditwheel" show "$WHL" | tr -s ' \n' ' ' | grep -oE 'consistent with the following platform tag: "[^"]+"' | cut -d'"' -f2)"
echo "[wheel] size: $(du -k "$WHL" | cut -f1) KiB ($(stat -c %s "$WHL") bytes)"
echo "[wheel] auditwheel show: $PLAT"
echo "$WHL"
