#!/usr/bin/env python3
"""Compare estimator_vectors' output on this architecture with the host's (x86-64) file.

  compare_vectors.py --host HOST.txt [--rel-tol 1e-9] -- COMMAND...   (COMMAND prints the vectors,
                                                                      e.g. qemu-aarch64-static ...)
Every line is "name index value" (value a C99 hex float). Statuses must be equal; numbers must
agree to --rel-tol relative to max(|a|, |b|, 1e-300) (the estimator tests' tolerance), NaN only
where the host has NaN. Prints, per quantity, how many values are bit-identical and the largest
difference in ULPs, then exits 1 if anything is out of tolerance.
"""
import argparse
import math
import struct
import subprocess
import sys


def ordered(x: float) -> int:
    """The double's bits as an integer that is monotonic in x (so a - b counts ULPs)."""
    i = struct.unpack("<q", struct.pack("<d", x))[0]
    return i if i >= 0 else -(i & 0x7FFFFFFFFFFFFFFF)


def parse(text: str):
    out = []
    for line in text.splitlines():
        name, idx, val = line.split()
        out.append((name, int(idx), float.fromhex(val) if "nan" not in val else math.nan))
    return out


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--host", required=True)
    ap.add_argument("--rel-tol", type=float, default=1e-9)
    ap.add_argument("command", nargs="+")
    a = ap.parse_args()
    host = parse(open(a.host).read())
    run = subprocess.run(a.command, capture_output=True, text=True, timeout=600)
    if run.returncode != 0:
        print(f"{a.command[0]} failed ({run.returncode}):\n{run.stderr}")
        return 1
    here = parse(run.stdout)
    if len(here) != len(host) or any(h[:2] != t[:2] for h, t in zip(host, here)):
        print(f"different layouts: {len(here)} values here, {len(host)} on the host")
        return 1
    stats = {}  # name -> [count, identical, max ulp, max rel]
    bad = []
    for (name, idx, hv), (_, _, tv) in zip(host, here):
        s = stats.setdefault(name, [0, 0, 0, 0.0])
        s[0] += 1
        if math.isnan(hv) or math.isnan(tv):
            if not (math.isnan(hv) and math.isnan(tv)):
                bad.append(f"{name}[{idx}]: host {hv!r}, here {tv!r}")
            else:
                s[1] += 1
            continue
        if hv == tv:
            s[1] += 1
            continue
        ulp = abs(ordered(hv) - ordered(tv))
        rel = abs(hv - tv) / max(abs(hv), abs(tv), 1e-300)
        s[2], s[3] = max(s[2], ulp), max(s[3], rel)
        if "status" in name or rel > a.rel_tol:
            bad.append(f"{name}[{idx}]: host {hv!r}, here {tv!r} ({ulp} ULP, rel {rel:.3g})")
    total = sum(s[0] for s in stats.values())
    same = sum(s[1] for s in stats.values())
    print(f"[vectors] {same} of {total} values bit-identical to the host's")
    for name, (n, ident, ulp, rel) in stats.items():
        print(f"[vectors]   {name:14s} {ident:5d}/{n:<5d} identical, max {ulp} ULP, max rel {rel:.3g}")
    for b in bad[:20]:
        print("[vectors] OUT OF TOLERANCE", b)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
