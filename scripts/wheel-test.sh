#!/usr/bin/env bash
# Tests the self-contained wheel where it will be used (docs/wheel.md): a Debian 12 minbase root
# with only python3 + python3-venv (no compiler, no -dev package, no OpenCV, no Eigen), the repaired
# wheel pip-installed there with its test, cli and logs extras, `ldd` of relalt._core, then the
# whole Python suite against the installed wheel. Usage: bash scripts/wheel-test.sh (builds the
# wheel with scripts/wheel.sh first when there is none). Ends with pytest's summary line.
# `--prepare-root`: only make the cached root tarball (if missing) and stop (test.sh runs this in the
# background while it builds).
#
# The root is cached as a tarball in ${RELALT_CACHE:-~/.cache/relalt}; the host's pip cache is
# shared into it. Read-only inside it: the test files (tests/, bench/, README.md, pyproject.toml:
# not the package's sources, python/) and the test data (opencv-doc, visp-images-data: data only).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
CACHE="${RELALT_CACHE:-$HOME/.cache/relalt}"
MIRROR="${RELALT_DEBIAN_MIRROR:-http://deb.debian.org/debian}"
SUITE=bookworm
PACKAGES=python3,python3-venv
DATA=(/usr/share/doc/opencv-doc/examples/data /usr/share/visp-images-data)
# debootstrap, chroot and mount need root: as setup.sh does for apt, go through sudo when not root.
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "[wheel-test] needs root (debootstrap, chroot, mount), and there is no sudo" >&2; exit 1; }
  exec sudo -E HOME="$HOME" bash "${BASH_SOURCE[0]}" "$@"
fi

declare -a TIMES=()
step() {
  local name="$1" t0=$SECONDS; shift
  echo "[wheel-test] $name" >&2
  "$@"
  TIMES+=("$(printf '%-28s %5d s' "$name" $((SECONDS - t0)))")
}
fail() { echo "[wheel-test] FAIL: $*" >&2; exit 1; }

PREPARE_ONLY=0
[ "${1:-}" = --prepare-root ] && PREPARE_ONLY=1

# --- the root: debootstrap once, then a fresh copy per run ---------------------------------------
# Uncompressed: gzip alone took a minute of one core, and the disk has space.
TARBALL="$CACHE/debian-$SUITE-minbase-$(echo "$SUITE $PACKAGES" | sha256sum | cut -c1-12).tar"
make_root_tarball() {
  command -v debootstrap >/dev/null || DEBIAN_FRONTEND=noninteractive apt-get install -y -qq debootstrap >/dev/null
  local tmp="$CACHE/debootstrap.$$"
  rm -rf "$CACHE"/debootstrap.[0-9]*  # left by a run that was stopped
  debootstrap --variant=minbase --include="$PACKAGES" "$SUITE" "$tmp" "$MIRROR" >"$CACHE/debootstrap.log" 2>&1 \
    || { tail -n 20 "$CACHE/debootstrap.log" >&2; rm -rf "$tmp"; fail "debootstrap"; }
  rm -rf "$tmp"/var/cache/apt/archives/*.deb "$tmp"/var/lib/apt/lists/*
  tar cf "$TARBALL.part" -C "$tmp" . && mv "$TARBALL.part" "$TARBALL"
  rm -rf "$tmp"
}
mkdir -p "$CACHE"
[ -f "$TARBALL" ] || step "root creation (debootstrap)" make_root_tarball
if [ "$PREPARE_ONLY" = 1 ]; then echo "[wheel-test] root: $TARBALL" >&2; exit 0; fi


# --- the wheel (the root's python3 is 3.11: cp311) ----------------------------------------------
WHL=""
find_wheel() { WHL="$(ls -t "$ROOT"/build/wheel/repaired/relalt-*-cp311-*manylinux*.whl 2>/dev/null | head -n 1 || true)"; }
build_wheel() { bash "$ROOT/scripts/wheel.sh" python3 >&2; }
find_wheel
[ -n "$WHL" ] || { step "wheel (scripts/wheel.sh)" build_wheel; find_wheel; }
[ -n "$WHL" ] || fail "scripts/wheel.sh made no cp311 manylinux wheel"
echo "[wheel-test] wheel: $WHL" >&2

R="$(mktemp -d "${TMPDIR:-/tmp}/relalt-root.XXXXXX")"
MOUNTS=()
cleanup() {
  local i
  for ((i = ${#MOUNTS[@]} - 1; i >= 0; i--)); do
    umount "${MOUNTS[$i]}" 2>/dev/null || umount -l "${MOUNTS[$i]}" 2>/dev/null || true
  done
  # Only after every mount is gone: never delete through a bind mount into the host.
  if ! grep -q " $R" /proc/mounts; then rm -rf "$R"; else echo "[wheel-test] left $R (still mounted)" >&2; fi
}
trap cleanup EXIT
bind() {  # bind SRC DST [ro]
  local dst="$R$2"
  if [ -d "$1" ]; then mkdir -p "$dst"; else mkdir -p "$(dirname "$dst")"; touch "$dst"; fi
  mount --bind "$1" "$dst"
  MOUNTS+=("$dst")
  [ "${3:-}" != ro ] || mount -o remount,bind,ro "$dst"
}
# pip inside the root trusts what the host's pip trusts (a network may re-sign TLS with its own CA)
# and uses the host's index when one is set.
ROOT_ENV=(HOME=/root LANG=C.UTF-8 PATH=/usr/local/bin:/usr/bin:/bin)
HOST_CA="${PIP_CERT:-/etc/ssl/certs/ca-certificates.crt}"
[ ! -f "$HOST_CA" ] || ROOT_ENV+=(PIP_CERT=/etc/ssl/host-ca.crt)
[ -z "${PIP_INDEX_URL:-}" ] || ROOT_ENV+=(PIP_INDEX_URL="$PIP_INDEX_URL")
in_root() { chroot "$R" /usr/bin/env -i "${ROOT_ENV[@]}" "$@"; }

unpack() { tar xf "$TARBALL" -C "$R"; }
step "root unpack" unpack

# What the root must not have: it stands for a user's machine without the build dependencies.
check_root() {
  local found
  found="$(find "$R" -xdev -name 'libopencv*' | head -n 5)"
  [ -z "$found" ] || fail "OpenCV inside the root: $found"
  [ ! -e "$R/usr/include/eigen3" ] || fail "Eigen inside the root"
  for c in cc gcc g++ c++ clang; do
    if in_root sh -c "command -v $c" >/dev/null; then fail "a compiler inside the root: $c"; fi
  done
  found="$(in_root dpkg-query -W -f '${Package}\n' | grep -E -- '-dev(:|$)' || true)"
  [ -z "$found" ] || fail "-dev packages inside the root: $found"
  echo "[wheel-test] root: $(in_root python3 --version), no OpenCV, no Eigen, no compiler, no -dev package" >&2
}
check_root

mount -t proc proc "$R/proc"; MOUNTS+=("$R/proc")
bind /dev /dev
cp /etc/resolv.conf "$R/etc/resolv.conf"
PIP_CACHE="$(python3 -m pip cache dir 2>/dev/null || echo "$HOME/.cache/pip")"
mkdir -p "$PIP_CACHE"
bind "$PIP_CACHE" /root/.cache/pip
bind "$(dirname "$WHL")" /wheels ro
[ ! -f "$HOST_CA" ] || bind "$HOST_CA" /etc/ssl/host-ca.crt ro
for p in tests bench examples README.md pyproject.toml; do bind "$ROOT/$p" "/src/$p" ro; done
for d in "${DATA[@]}"; do [ -d "$d" ] && bind "$d" "$d" ro; done

install_wheel() {
  in_root python3 -m venv /opt/venv
  in_root /opt/venv/bin/pip install -q --disable-pip-version-check "/wheels/$(basename "$WHL")[test,cli,logs]"
}
step "pip install in root" install_wheel

check_ldd() {
  local so out
  so="$(in_root /opt/venv/bin/python -c 'import relalt._core as c; print(c.__file__)')"
  case "$so" in /opt/venv/lib/*) ;; *) fail "relalt._core is not the installed one: $so" ;; esac
  out="$(in_root ldd "$so")"
  echo "[wheel-test] ldd $so:" >&2
  echo "$out" | sed 's/^/    /' >&2
  ! echo "$out" | grep -q "not found" || fail "unresolved libraries in ldd"
  ! echo "$out" | grep -q "libopencv" || fail "relalt._core needs a shared OpenCV library"
}
step "ldd of relalt._core" check_ldd

LOG="$R/tmp/pytest.log"
run_pytest() {
  # The tests run from /tmp so nothing but the installed package can be imported as relalt;
  # -p no:cacheprovider: the test tree is read-only.
  # -n: both cores (pytest-xdist, in the test extra), one test file per worker.
  in_root sh -c "cd /tmp && exec /opt/venv/bin/python -m pytest -q -p no:cacheprovider -n ${JOBS:-$(nproc)} --dist loadfile /src/tests/python" \
    >"$LOG" 2>&1 || RC=$?
  cp "$LOG" "$ROOT/build/wheel/pytest-root.log"  # kept: the root is removed on exit
  tail -n 40 "$LOG" | grep -v "^$" | sed -n '/short test summary/,$p' >&2 || true
}
RC=0
step "pytest in root" run_pytest
echo "[wheel-test] times:" >&2
printf '    %s\n' "${TIMES[@]}" >&2
tail -n 1 "$LOG"
exit "$RC"
