#!/usr/bin/env bash
# Installs what relalt needs, only what is missing: Debian packages (apt) and a Python virtual
# environment at .venv. Sourced by demo.sh and test.sh, which say how much they need:
#   relalt_setup demo    the source install and `relalt demo`: compilers, Eigen, OpenCV, Python headers
#   relalt_setup quick   + GoogleTest, Google Benchmark and the real test data (opencv-doc, ViSP's images)
#   relalt_setup full    + Clang (ASan, libFuzzer), the ARM cross compilers and qemu, debootstrap
# relalt_apt PKG... installs just those (test.sh starts the static OpenCV build after the compilers).
# Exports ROOT and VENV_PY. Needs Python >= 3.11 (Debian 12's) for tomllib.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

APT_BUILD=(build-essential cmake ninja-build ccache pkg-config curl ca-certificates)
# libapriltag-dev: the AprilTag 3 library, the markers' full-frame search (src/apriltag_search.hpp).
APT_DEMO=("${APT_BUILD[@]}" libeigen3-dev libopencv-dev libopencv-contrib-dev libapriltag-dev)
# Debian's venv and headers only for a Python without them (a pyenv or python.org build has both).
APT_PYTHON=(python3-venv python3-dev)
APT_QUICK=("${APT_DEMO[@]}" libgtest-dev libbenchmark-dev opencv-doc visp-images-data)
APT_FULL=("${APT_QUICK[@]}" debootstrap clang libclang-rt-14-dev
          g++-aarch64-linux-gnu g++-arm-linux-gnueabihf qemu-user-static
          gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm)

_RELALT_APT_UPDATED=0
relalt_apt() {
  local missing=() p sudo=""
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -gt 0 ] || return 0
  echo "[setup] installing Debian packages: ${missing[*]}"
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  if [ "$_RELALT_APT_UPDATED" = 0 ]; then $sudo apt-get update -qq; _RELALT_APT_UPDATED=1; fi
  # --force-unsafe-io: dpkg skips an fsync per unpacked file (as Docker's Debian images do);
  # a fifth of the demo's install time on these machines. After a power loss during the install,
  # `apt-get install --reinstall` of the packages named above repairs it.
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
    -o Dpkg::Options::=--force-unsafe-io "${missing[@]}" >/dev/null
}

# True when PYTHON (default python3) can make a virtual environment with pip and has its C headers.
relalt_python_complete() {
  "${PYTHON:-python3}" -c 'import ensurepip, os, sysconfig, venv
assert os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h"))' 2>/dev/null
}

# The Python packages the build and EXTRAS (a comma list of pyproject's extras) need, read from
# pyproject.toml so that the versions are said in one place.
relalt_requirements() {
  "${VENV_PY:-$ROOT/.venv/bin/python}" - "$ROOT/pyproject.toml" "${1:-}" <<'PY'
import sys, tomllib
project = tomllib.load(open(sys.argv[1], "rb"))
reqs = project["build-system"]["requires"] + project["project"]["dependencies"]
for extra in filter(None, sys.argv[2].split(",")):
    reqs += project["project"]["optional-dependencies"][extra]
print("\n".join(reqs))
PY
}

# .venv with pip up to date and the requirements of EXTRAS installed.
relalt_venv() {
  local py="${PYTHON:-python3}"
  if [ ! -x "$ROOT/.venv/bin/python" ]; then
    "$py" -m venv "$ROOT/.venv"
    "$ROOT/.venv/bin/python" -m pip install -q --disable-pip-version-check --upgrade pip
  fi
  mapfile -t reqs < <(relalt_requirements "$1")
  # pip's resolve of an installed set costs ~1 s: skipped when the same list went in last time
  # (.venv/relalt-requirements; delete it to make pip look again).
  local stamp="$ROOT/.venv/relalt-requirements"
  if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "${reqs[*]}" ]; then return 0; fi
  "$ROOT/.venv/bin/python" -m pip install -q --disable-pip-version-check "${reqs[@]}"
  printf '%s' "${reqs[*]}" >"$stamp"
}

# relalt_setup demo|quick|full [EXTRAS]: the Debian packages, then .venv with the Python packages
# the build and EXTRAS need. With a complete Python, the venv's downloads and installs run beside
# apt's (on a fresh machine each takes tens of seconds, and they need different resources).
relalt_setup() {
  local pkgs=() bg=""
  case "$1" in
    demo) pkgs=("${APT_DEMO[@]}") ;;
    quick) pkgs=("${APT_QUICK[@]}") ;;
    full) pkgs=("${APT_FULL[@]}") ;;
    *) echo "relalt_setup: demo, quick or full, not '$1'" >&2; return 2 ;;
  esac
  VENV_PY="$ROOT/.venv/bin/python"
  export VENV_PY ROOT
  mkdir -p "$ROOT/build"
  [ -x "$VENV_PY" ] || echo "[setup] creating $ROOT/.venv"
  if relalt_python_complete; then
    # A virtual environment keeps pip away from Debian's externally managed Python.
    relalt_venv "${2:-}" >"$ROOT/build/venv-setup.log" 2>&1 &
    bg=$!
  else
    pkgs+=("${APT_PYTHON[@]}")
  fi
  relalt_apt "${pkgs[@]}"
  if [ -n "$bg" ]; then wait "$bg"; else relalt_venv "${2:-}" >"$ROOT/build/venv-setup.log" 2>&1; fi ||
    { echo "[setup] .venv failed; the end of build/venv-setup.log:" >&2; tail -n 30 "$ROOT/build/venv-setup.log" >&2; return 1; }
}
