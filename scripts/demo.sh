#!/usr/bin/env bash
# Quick start, command 1: set up (only what the demo needs), install relalt from this clone, and
# run the main job (relalt demo). Arguments go to `relalt demo` (e.g. --scenario paper-moving).
# The package is rebuilt only when a source file changed since the last install (build/demo.stamp).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
relalt_setup demo cli
cd "$ROOT"
# ccache keeps the objects outside the clone, so a new clone or a cleaned tree builds in seconds.
export CCACHE_DIR="${CCACHE_DIR:-${RELALT_CACHE:-$HOME/.cache/relalt}/ccache}" CCACHE_BASEDIR="$ROOT" CCACHE_NOHASHDIR=1
export CMAKE_C_COMPILER_LAUNCHER=ccache CMAKE_CXX_COMPILER_LAUNCHER=ccache

# What the installed package was built from: every source file's name, size and time.
stamp() {
  find python/relalt python/src python/CMakeLists.txt python/make_stubs.py src include cmake CMakeLists.txt pyproject.toml \
    -type f -printf '%p %s %T@\n' | sort | sha256sum | cut -c1-16
}
mkdir -p build
want="$(stamp)"
if [ -x .venv/bin/relalt ] && [ "$(cat build/demo.stamp 2>/dev/null)" = "$want" ]; then
  echo "[demo] relalt is installed from these sources (build/demo.stamp)"
else
  echo "[demo] building and installing relalt into .venv (the C++ library and its Python module; log: build/demo-install.log)"
  # The build requirements are in the venv (relalt_setup: no isolated build env each time), and
  # the build directory is kept (build/python-*), so a rebuild compiles only what changed.
  # Progress: scikit-build-core's steps (***) and ninja's [done/total] lines; the rest to the log.
  set +e
  "$VENV_PY" -m pip install -v --disable-pip-version-check --no-build-isolation ".[cli]" 2>&1 |
    tee build/demo-install.log |
    grep --line-buffered -E '^\s*(\*\*\* |\[[0-9]+/[0-9]+\] )|^Successfully installed' |
    sed -u -E 's/^\s+//; s/^(\[[0-9]+\/[0-9]+\]) (Building|Linking) CXX (object|static library|shared module) ([^ ]*\/)?/\1 \2 /'
  rc="${PIPESTATUS[0]}"
  set -e
  if [ "$rc" != 0 ] || ! .venv/bin/python -c "import relalt._core" 2>/dev/null; then
    echo "[demo] the install failed; the end of build/demo-install.log:" >&2
    tail -n 40 build/demo-install.log >&2
    exit 1
  fi
  echo "$want" >build/demo.stamp
fi
exec "$ROOT/.venv/bin/relalt" demo "$@"
