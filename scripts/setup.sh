#!/usr/bin/env bash
# Installs what relalt needs, only what is missing: Debian packages (apt) and a Python virtual
# environment at .venv with the package's Python dependencies. Sourced by demo.sh and test.sh.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

APT_PACKAGES=(build-essential cmake ninja-build pkg-config curl ca-certificates debootstrap libeigen3-dev libopencv-dev libopencv-contrib-dev libgtest-dev
              libbenchmark-dev opencv-doc visp-images-data clang libclang-rt-14-dev python3-venv python3-dev
              g++-aarch64-linux-gnu g++-arm-linux-gnueabihf qemu-user-static
              gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm)
missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "[setup] installing Debian packages: ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# A virtual environment keeps pip away from Debian's externally managed Python.
PY="${PYTHON:-python3}"
if [ ! -x "$ROOT/.venv/bin/python" ]; then
  echo "[setup] creating $ROOT/.venv"
  "$PY" -m venv "$ROOT/.venv"
fi
VENV_PY="$ROOT/.venv/bin/python"
"$VENV_PY" -m pip install -q --disable-pip-version-check --upgrade pip >/dev/null
export VENV_PY ROOT
