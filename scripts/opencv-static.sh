#!/usr/bin/env bash
# Builds the minimal static OpenCV that the self-contained wheel links (docs/wheel.md), once:
# the install is cached at ${RELALT_CACHE:-~/.cache/relalt}/opencv-<version>-<hash of this
# script>, so editing this file rebuilds it and nothing else does. Prints the install prefix (the
# OpenCV_DIR for CMake is <prefix>/lib/cmake/opencv4) as its last line; the log goes to stderr.
#
# Source: the OpenCV + contrib tree inside PyPI's opencv-contrib-python-headless sdist, the same
# 4.6.0 as Debian 12's libopencv-dev, so the tracker and markers behave as in a source install.
# Only the modules relalt links (and what aruco needs: calib3d, features2d, flann); -fPIC; zlib,
# libpng, libjpeg and libtiff built in (the image folders relalt reads: python/src/bind_io.cpp); nothing that OpenCV's CMake would download (IPP, ADE, ...).
# -O2, as Debian compiles its own libopencv (dpkg-buildflags), instead of CMake's -O3: a quarter
# less compile time on a machine with no cache, where this build is the longest job of the test
# command; the hot kernels are OpenCV's hand-vectorized ones (the CPU dispatch below) either way.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
CACHE="${RELALT_CACHE:-$HOME/.cache/relalt}"
JOBS="${RELALT_JOBS:-2}"

VERSION=4.6.0
SDIST=opencv-contrib-python-headless-4.6.0.66
SDIST_SHA256=6de67452f8fea8ac40e997dc158614ef25b8448d1e16977de242f0c4141fa2a0
MODULES=core,imgproc,imgcodecs,video,videoio,aruco
# The baseline is SSE3; these variants are compiled too and picked at run time (OpenCV's default,
# as in Debian's and PyPI's builds); docs/wheel.md measures their build cost. RELALT_OPENCV_DISPATCH
# overrides it ('' for none) and gets its own cache entry.
CPU_DISPATCH="${RELALT_OPENCV_DISPATCH-SSE4_1;SSE4_2;AVX;FMA3;AVX2;AVX512_SKX}"

HASH="$( (cat "${BASH_SOURCE[0]}"; echo "$CPU_DISPATCH") | sha256sum | cut -c1-12)"
PREFIX="$CACHE/opencv-$VERSION-$HASH"
log() { echo "[opencv] $*" >&2; }

# Every archive of the install must be one the linker can read: `nm` parses each member's ELF
# headers (a member whose bytes were rewritten in place fails here, not at the wheel's link).
EXPECTED=(libopencv_core.a libopencv_imgproc.a libopencv_imgcodecs.a libopencv_video.a
          libopencv_videoio.a libopencv_aruco.a libopencv_calib3d.a libopencv_features2d.a libopencv_flann.a)
check_install() {
  local a
  [ -f "$PREFIX/.complete" ] && [ -f "$PREFIX/lib/cmake/opencv4/OpenCVConfig.cmake" ] || { log "$PREFIX: incomplete install"; return 1; }
  for a in "${EXPECTED[@]}"; do [ -f "$PREFIX/lib/$a" ] || { log "$PREFIX: $a missing"; return 1; }; done
  while IFS= read -r a; do
    if ! ar t "$a" >/dev/null 2>&1 || ! nm -A "$a" >/dev/null 2>&1; then
      log "$a: malformed archive ($(nm -A "$a" 2>&1 >/dev/null | head -n 1))"
      return 1
    fi
  done < <(find "$PREFIX/lib" -name '*.a')
}

if [ -d "$PREFIX" ]; then
  if check_install; then
    log "cached: $PREFIX"
    echo "$PREFIX"
    exit 0
  fi
  log "the cached install is broken: removing it and building again"
  rm -rf "$PREFIX"
fi

# The sdist, checked against its pinned digest. The version's own JSON page is not served by
# every PyPI mirror; the project page with all releases is.
TARBALL="$CACHE/downloads/$SDIST.tar.gz"
mkdir -p "$CACHE/downloads"
if ! echo "$SDIST_SHA256  $TARBALL" | sha256sum -c --status 2>/dev/null; then
  log "downloading $SDIST.tar.gz (150 MB) from PyPI"
  url="$(curl -fsSL https://pypi.org/pypi/opencv-contrib-python-headless/json | python3 -c '
import json, sys, urllib.parse
base = "https://pypi.org/pypi/opencv-contrib-python-headless/json"
for f in json.load(sys.stdin)["releases"]["4.6.0.66"]:
    if f["packagetype"] == "sdist":
        print(urllib.parse.urljoin(base, f["url"]))')"
  curl -fsSL -o "$TARBALL.part" "$url"
  mv "$TARBALL.part" "$TARBALL"
  echo "$SDIST_SHA256  $TARBALL" | sha256sum -c --status || { log "checksum mismatch: $TARBALL"; exit 1; }
fi

# ccache, where installed, keeps the objects of an earlier build of the same sources (its cache is
# outside the clone: CCACHE_DIR, or ~/.cache/ccache).
LAUNCHER=()
command -v ccache >/dev/null && LAUNCHER=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)

# A build that was interrupted (this file unchanged: same hash) goes on where it stopped.
WORK="$CACHE/opencv-$VERSION-$HASH.build"
SRC="$WORK/$SDIST"
start=$SECONDS
if [ ! -f "$WORK/build/build.ninja" ]; then
  rm -rf "$WORK"
  mkdir -p "$WORK"
  log "extracting the sources"
  tar xzf "$TARBALL" -C "$WORK" "$SDIST/opencv" "$SDIST/opencv_contrib/modules/aruco"

  OFF=(IPP TBB OPENCL OPENCLAMDFFT OPENCLAMDBLAS VA VA_INTEL FFMPEG GSTREAMER V4L 1394 GTK QT OPENGL
       VTK CUDA OPENVX HALIDE VULKAN EIGEN LAPACK OPENMP ITT PROTOBUF ADE QUIRC GDAL GDCM OPENEXR
       WEBP JASPER OPENJPEG CAROTENE OBSENSOR GPHOTO2 MSMF DSHOW AVFOUNDATION)
  flags=()
  for w in "${OFF[@]}"; do flags+=("-DWITH_$w=OFF"); done

  log "configuring (modules $MODULES, dispatch '$CPU_DISPATCH')"
  cmake -S "$SRC/opencv" -B "$WORK/build" -G Ninja -Wno-dev \
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$PREFIX" "${LAUNCHER[@]}" \
    -DCMAKE_C_FLAGS_RELEASE="-O2 -DNDEBUG" -DCMAKE_CXX_FLAGS_RELEASE="-O2 -DNDEBUG" \
    -DBUILD_SHARED_LIBS=OFF -DCMAKE_POSITION_INDEPENDENT_CODE=ON \
    -DOPENCV_EXTRA_MODULES_PATH="$SRC/opencv_contrib/modules" -DBUILD_LIST="$MODULES" \
    -DCPU_DISPATCH="$CPU_DISPATCH" \
    -DBUILD_ZLIB=ON -DBUILD_PNG=ON -DBUILD_JPEG=ON -DBUILD_TIFF=ON -DWITH_PNG=ON -DWITH_JPEG=ON -DWITH_TIFF=ON \
    "${flags[@]}" \
    -DOPENCV_FORCE_3RDPARTY_BUILD=ON -DOPENCV_SKIP_PYTHON_LOADER=ON -DOPENCV_GENERATE_PKGCONFIG=OFF \
    -DBUILD_TESTS=OFF -DBUILD_PERF_TESTS=OFF -DBUILD_EXAMPLES=OFF -DBUILD_DOCS=OFF -DBUILD_JAVA=OFF \
    -DBUILD_opencv_apps=OFF -DBUILD_opencv_python3=OFF -DBUILD_opencv_python2=OFF \
    -DINSTALL_PYTHON_EXAMPLES=OFF -DINSTALL_C_EXAMPLES=OFF >"$WORK/configure.log" 2>&1 \
    || { tail -n 40 "$WORK/configure.log" >&2; exit 1; }
else
  log "resuming the interrupted build in $WORK"
fi
log "building with -j$JOBS (cold: see docs/wheel.md for the measured time)"
cmake --build "$WORK/build" -j "$JOBS" >>"$WORK/build.log" 2>&1 || { tail -n 40 "$WORK/build.log" >&2; exit 1; }
# Installed straight to its final prefix, so no file names another path (the archives embed it
# in OpenCV's build information); .complete, written last, marks an install that finished and
# passed check_install.
rm -rf "$PREFIX"
cmake --install "$WORK/build" >/dev/null
cp "$WORK/build/.ninja_log" "$PREFIX/ninja_log"  # per-file compile times (docs/wheel.md)
touch "$PREFIX/.complete"
check_install || { log "the fresh install fails its check"; exit 1; }
rm -rf "$WORK"
log "built in $((SECONDS - start)) s: $PREFIX"
echo "$PREFIX"
