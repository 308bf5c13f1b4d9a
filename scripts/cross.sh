#!/usr/bin/env bash
# scripts/cross.sh ARCH... — the estimator for ARM Linux (docs/onboard.md), ARCH in
# aarch64, armhf. For each: cross-compile the estimator suite with Debian's g++-<triplet> and
# PX4's flags (RELALT_ESTIMATOR_ONLY, RELALT_WERROR: no OpenCV exists for the target here),
# install it, build examples/onboard against the install with find_package(relalt COMPONENTS
# estimator), run that and the whole suite under qemu-user (CTest's CMAKE_CROSSCOMPILING_EMULATOR),
# and compare estimator_vectors' output with the host's (HOST_VECTORS, a file written by the
# host's build: ULPs reported). Exits non-zero on any failure.
# Needs: g++-aarch64-linux-gnu, g++-arm-linux-gnueabihf, qemu-user-static, libeigen3-dev,
# libgtest-dev (its sources), cmake, ninja-build, python3.
# Env: JOBS (default nproc), HOST_VECTORS (optional), BUILD_ROOT (default build).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
JOBS="${JOBS:-$(nproc)}"
BUILD_ROOT="${BUILD_ROOT:-$ROOT/build}"
[ $# -gt 0 ] || set -- aarch64 armhf
for arch in "$@"; do
  case "$arch" in
    aarch64) triplet=aarch64-linux-gnu; qemu=qemu-aarch64-static ;;
    armhf) triplet=arm-linux-gnueabihf; qemu=qemu-arm-static ;;
    *) echo "cross.sh: unknown architecture '$arch' (aarch64, armhf)" >&2; exit 2 ;;
  esac
  for tool in "$triplet-g++" "$qemu"; do
    command -v "$tool" >/dev/null || { echo "cross.sh: $tool not found (scripts/setup.sh installs it)" >&2; exit 1; }
  done
  B="$BUILD_ROOT/$arch"
  TC="$ROOT/cmake/toolchains/$triplet.cmake"
  echo "[cross] $arch: build ($B)"
  # -O2 instead of CMake's -O3: less compile time; results are the same bits (no -ffast-math, no
  # contraction: GCC does not reorder floating-point arithmetic at either level).
  CONFIG=(-G Ninja --toolchain "$TC" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O2 -DNDEBUG")
  cmake -S "$ROOT" -B "$B" "${CONFIG[@]}" \
        -DRELALT_ESTIMATOR_ONLY=ON -DRELALT_WERROR=ON -DRELALT_HOST_VECTORS="${HOST_VECTORS:-}" \
        -DCMAKE_INSTALL_PREFIX="$B/install" >"$B.configure.log" 2>&1 || { cat "$B.configure.log"; exit 1; }
  cmake --build "$B" -j "$JOBS"
  cmake --install "$B" --component dev >/dev/null

  echo "[cross] $arch: examples/onboard against the install (find_package(relalt COMPONENTS estimator))"
  cmake -S "$ROOT/examples/onboard" -B "$B/onboard" "${CONFIG[@]}" -DCMAKE_PREFIX_PATH="$B/install" >/dev/null
  cmake --build "$B/onboard" >/dev/null
  "$qemu" -L "/usr/$triplet" "$B/onboard/relalt_onboard" | sed "s/^onboard:/onboard ($arch, emulated):/"
  # An estimator-only install says so when a project asks for all of relalt.
  probe="$B/probe"; mkdir -p "$probe"
  printf 'cmake_minimum_required(VERSION 3.18)\nproject(p LANGUAGES CXX)\nfind_package(relalt REQUIRED)\n' >"$probe/CMakeLists.txt"
  if cmake -S "$probe" -B "$probe/b" --toolchain "$TC" -DCMAKE_PREFIX_PATH="$B/install" >"$probe/log" 2>&1 ||
     ! grep -q "RELALT_ESTIMATOR_ONLY" "$probe/log"; then
    cat "$probe/log"; echo "[cross] $arch: find_package(relalt) on an estimator-only install did not fail clearly" >&2; exit 1
  fi

  echo "[cross] $arch: ctest under $qemu"
  (cd "$B" && ctest --output-on-failure -j "$JOBS" | tail -n 4)
  if [ -n "${HOST_VECTORS:-}" ]; then
    for v in estimator_vectors estimator_vectors_fma; do
      label="-ffp-contract=off, as built"; [ "$v" = estimator_vectors_fma ] && label="headers with -ffp-contract=fast"
      echo "[cross] $arch: $v ($label) against x86-64"
      (cd "$B" && ctest -R "^${v}_match_host\$" -V | grep '\[vectors\]')
    done
  fi
done
