#!/usr/bin/env python3
"""Writes the committed seed corpora fuzz/corpus/<harness>/ (deterministic; rerun after changing
an input layout). Each seed is a readable scene in the byte encoding of fuzz/fuzz_input.hpp:
a scalar is a selector byte and a payload (typical: 0 + u16 in [lo, hi]; special: 160 + index;
raw: 200 + 8 bytes little-endian). Regression inputs found by fuzzing are kept next to the seeds
as regress-*.bin (libFuzzer's own crash files, copied verbatim)."""

from __future__ import annotations

import math
import pathlib
import struct

HERE = pathlib.Path(__file__).resolve().parent


def typ(v: float, lo: float, hi: float) -> bytes:
    u = max(0, min(65535, round((v - lo) / (hi - lo) * 65535)))
    return bytes([0]) + struct.pack("<H", u)


def raw(v: float) -> bytes:
    return bytes([200]) + struct.pack("<d", v)


def flag(b: bool) -> bytes:
    return bytes([1 if b else 0])


# ---- fuzz_estimate: flags, K, rotation, [normal], [camera], [options], length, uv1, uv2, [scene]
def K(fx=1000.0, fy=1000.0, cx=640.0, cy=360.0, dist=None) -> bytes:
    b = typ(fx, 50, 5000) + typ(fy, 50, 5000) + typ(cx, 0, 4000) + typ(cy, 0, 3000)
    if dist is not None:
        k1, k2, p1, p2, k3 = dist
        b += typ(k1, -0.6, 0.6) + typ(k2, -0.3, 0.3) + typ(p1, -0.01, 0.01) + typ(p2, -0.01, 0.01) + typ(k3, -0.3, 0.3)
    return b


def angles(roll=0.0, pitch=0.0, yaw=0.0, az=0.0, el=math.pi / 2, paper=False) -> bytes:
    return (typ(roll, -math.pi, math.pi) + typ(pitch, -math.pi / 2, math.pi / 2) + typ(yaw, -math.pi, math.pi)
            + typ(az, -math.pi, math.pi) + typ(el, -math.pi / 2, math.pi / 2) + flag(paper))


def pixels(u1, v1, u2, v2) -> bytes:
    return typ(u1, -1000, 5000) + typ(v1, -1000, 4000) + typ(u2, -1000, 5000) + typ(v2, -1000, 4000)


def scene(h, a, b, theta) -> bytes:
    return typ(h, 0.5, 2000) + typ(a, -3000, 3000) + typ(b, -3000, 3000) + typ(theta, -math.pi, math.pi)


DISTORTED, SCENE, NORMAL, OPTIONS, CAMERA = 1, 8, 16, 32, 64
ROT_ANGLES, ROT_QUAT, ROT_PERTURBED, ROT_RAW = 0, 2, 4, 6

estimate = {
    "nadir-default": bytes([0]),
    "oblique-distorted-scene": bytes([DISTORTED | SCENE | CAMERA | ROT_ANGLES])
    + K(1400, 1402, 959.5, 539.5, (-0.08, 0.03, 0.0005, -0.0004, -0.005)) + angles(0.1, -0.05, 2.0, 0.3, 1.1)
    + typ(30, -1e4, 1e4) + typ(-20, -1e4, 1e4) + typ(-120, -1e4, 1e4) + typ(2.5, 0.01, 100)
    + pixels(0, 0, 0, 0) + scene(120, 40, -15, 0.7),
    "tilted-plane-scene": bytes([SCENE | NORMAL | ROT_ANGLES]) + K() + angles(0.0, 0.0, 0.5, 0.0, 1.3)
    + typ(0.2, -1, 1) + typ(-0.3, -1, 1) + typ(1, -1, 1) + typ(4.0, 0.01, 100) + pixels(0, 0, 0, 0)
    + scene(25, 3, -2, 0.9),
    "quaternion": bytes([ROT_QUAT]) + K() + typ(0.9, -1, 1) + typ(0.1, -1, 1) + typ(-0.2, -1, 1) + typ(0.3, -1, 1),
    "rotation-near-tolerance": bytes([ROT_PERTURBED]) + K() + typ(0.1, -1, 1) + typ(0.2, -1, 1)
    + typ(1.0, -math.pi, math.pi) + typ(1.4, 0, math.pi / 2) + typ(3e-7, 0, 4e-6) + typ(1, -1, 1),
    "raw-matrix": bytes([ROT_RAW]) + K() + b"".join(typ(v, -1, 1) for v in (1, 0, 0, 0, 1, 0, 0, 0.5, 1)),
    "options-min-cos-0": bytes([OPTIONS]) + K() + angles(el=0.2) + raw(0.0) + raw(0.0) + raw(1e-6)
    + typ(1.0, 0.01, 100) + pixels(600, 700, 700, 900),
    "forward-horizon": bytes([0]) + K() + angles(el=0.0) + typ(1.0, 0.01, 100) + pixels(600, 300, 700, 500),
    # Regressions: results out of range used to come back as status ok with 0, a subnormal or inf
    # (camera-overflow: the midpoint of two representable points overflowed).
    "regress-subnormal-length": bytes([0]) + K() + angles() + raw(3.6669631284840653e-317),
    "regress-zero-altitude": bytes([0]) + K() + angles() + raw(5e-324) + raw(-1000) + raw(360) + raw(5000)
    + raw(360),
    "regress-length-overflow": bytes([0]) + K() + angles() + raw(1.7e308) + raw(600) + raw(300) + raw(600.01)
    + raw(300),
    "regress-camera-overflow": bytes([CAMERA]) + K() + angles() + raw(1.7e308) + raw(1.7e308) + raw(1.7e308),
}

# ---- fuzz_camera: flags, fx, fy, cx, cy, [k1, k2, [p1, p2], k3], uv, r², X
def KC(fx=800.0, fy=800.0, cx=320.0, cy=240.0) -> bytes:
    return typ(fx, 50, 5000) + typ(fy, 50, 5000) + typ(cx, 0, 4000) + typ(cy, 0, 3000)


def uv(u, v) -> bytes:
    return typ(u, -2000, 6000) + typ(v, -2000, 5000)


def X(x, y, z) -> bytes:
    return typ(x, -2, 2) + typ(y, -2, 2) + typ(z, -0.5, 3)


camera = {
    "pinhole": bytes([0]) + KC() + uv(100, 50) + typ(1.0, 0, 4) + X(0.3, -0.2, 1.0),
    "radial-default": bytes([1]),
    "tangential": bytes([3]) + KC(1400, 1402, 959.5, 539.5) + typ(-0.08, -0.6, 0.6) + typ(0.03, -0.3, 0.3)
    + typ(0.0005, -0.02, 0.02) + typ(-0.0004, -0.02, 0.02) + typ(-0.005, -0.3, 0.3) + uv(1900, 30),
    "barrel-beyond-fold": bytes([1]) + KC(500, 500, 320, 240) + typ(-0.4, -0.6, 0.6) + typ(0, -0.3, 0.3)
    + typ(0, -0.3, 0.3) + uv(320 + 500 * 0.62, 240) + typ(2.0, 0, 4) + X(1.2, 0.1, 1.0),
    "far-pixel": bytes([0]) + KC() + raw(1e200) + raw(-1e200),
}


def main() -> None:
    for name, seeds in (("fuzz_estimate", estimate), ("fuzz_camera", camera)):
        d = HERE / "corpus" / name
        d.mkdir(parents=True, exist_ok=True)
        for stem, data in seeds.items():
            (d / f"{stem}.bin").write_bytes(data)
        print(f"{d}: {len(seeds)} seeds")


if __name__ == "__main__":
    main()
