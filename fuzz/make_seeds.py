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

# ---- fuzz_telemetry: capacity, latency, max_gap, then operations until the bytes run out.
# An operation is a byte: low 4 bits the kind (0-6 push, 7-11 at, 12-13 at_frame, 14 set_options,
# 15 clear), high 4 bits its mode (push: the time, query: which time).
def tel_header(capacity=16, latency=0.0, max_gap=0.5) -> bytes:
    return bytes([capacity]) + typ(latency, -0.5, 0.5) + typ(max_gap, 0, 2)


def push(dt=0.1, yaw=0.0, az=0.0, el=math.pi / 2, p=(0.0, 0.0, 0.0), alt=None, t=None, q=None,
         scale=None, time=None) -> bytes:
    """A sample dt after the newest (or at absolute time t; time=b'' → the next double), attitude
    from yaw (or the four numbers q, or the newest one's times scale)."""
    if t is not None:
        b = bytes([0 | 1 << 4]) + typ(t, -100, 100)
    elif time == "next":
        b = bytes([0 | 2 << 4])
    elif time == "signed" or dt < 0:
        b = bytes([0 | 3 << 4]) + (dt if isinstance(dt, bytes) else typ(dt, -0.3, 0.3))
    else:
        b = bytes([0]) + typ(dt, 0, 0.3)
    if q is not None:
        b += bytes([1]) + b"".join(v if isinstance(v, bytes) else typ(v, -1, 1) for v in q)
    elif scale is not None:
        b += bytes([2]) + typ(scale, -2, 2)
    else:
        b += bytes([0]) + typ(0.0, -math.pi, math.pi) + typ(0.0, -math.pi / 2, math.pi / 2) + typ(yaw, -math.pi, math.pi)
    b += typ(az, -math.pi, math.pi) + typ(el, -math.pi / 2, math.pi / 2)
    b += b"".join(v if isinstance(v, bytes) else typ(v, -100, 100) for v in p)
    b += flag(alt is not None) + (typ(alt, -100, 1000) if alt is not None else b"")
    return b


def push_raw(**fields) -> bytes:
    """A sample at dt = 0.1 after the newest (or at time t) whose fields are raw doubles
    (q = 4 numbers)."""
    q = fields.get("q", (1.0, 0.0, 0.0, 0.0))
    p = fields.get("p", (0.0, 0.0, 0.0))
    time = bytes([0 | 1 << 4]) + raw(fields["t"]) if "t" in fields else bytes([0]) + typ(0.1, 0, 0.3)
    return (time + bytes([1]) + b"".join(raw(v) for v in q)
            + raw(fields.get("az", 0.0)) + raw(fields.get("el", 0.0)) + b"".join(raw(v) for v in p)
            + (flag(True) + raw(fields["alt"]) if "alt" in fields else flag(False)))


def at(u=None, index=None, nudge=None, mid=None, t=None, t_raw=None, frame=False) -> bytes:
    """A query (at_frame when frame): at fraction u of [oldest, newest], at sample `index`, the
    next double above (nudge=True) or below it, between samples mid and mid+1, or at time t."""
    kind = 12 if frame else 7
    if t_raw is not None:
        return bytes([kind | 4 << 4]) + raw(t_raw)
    if index is not None and nudge is not None:
        return bytes([kind | 2 << 4, index, 1 if nudge else 0])
    if index is not None:
        return bytes([kind | 1 << 4, index])
    if mid is not None:
        return bytes([kind | 3 << 4, mid])
    if t is not None:
        return bytes([kind | 4 << 4]) + typ(t, -100, 100)
    return bytes([kind]) + typ(u if u is not None else 0.5, -0.2, 1.2)


def set_options(latency=0.0, max_gap=0.5, raw_gap=False) -> bytes:
    return bytes([14]) + typ(latency, -0.5, 0.5) + (raw(max_gap) if raw_gap else typ(max_gap, 0, 2))


def clear(t=0.0) -> bytes:
    return bytes([15]) + typ(t, -100, 100)


def flight(n, dt=0.1) -> bytes:
    """n samples: yawing, the gimbal panning, the UAV climbing and moving north-east."""
    return b"".join(push(dt, yaw=0.3 * k - 1.0, az=0.2 * k - 0.5, el=1.2 + 0.02 * k, p=(2.0 * k, 1.5 * k, -30 - k),
                         alt=100 + k) for k in range(n))


telemetry = {
    "interpolate": tel_header(16) + flight(6) + at(0.3) + at(0.77) + at(index=2) + at(index=3, nudge=True)
    + at(index=3, nudge=False) + at(mid=1) + at(0.0) + at(1.0),
    "gap": tel_header(16, max_gap=0.15) + flight(3) + push(0.25, p=(9, 9, -40)) + flight(2) + at(mid=2) + at(mid=1)
    + at(mid=3) + at(index=3),
    "stale": tel_header(8) + at(t=0.0) + flight(4) + at(-0.1) + at(1.1) + at(index=0, nudge=False)
    + at(index=3, nudge=True) + at(t=-50) + at(t=50),
    "wrap-around": tel_header(4) + flight(11) + at(0.1) + at(0.5) + at(0.9) + at(index=0) + at(mid=2),
    "azimuth-across-pi": tel_header(8) + push(0.1, az=3.0) + push(0.1, az=-3.0) + push(0.1, az=3.1) + at(mid=0)
    + at(0.25) + at(mid=1),
    "latency": tel_header(16, latency=0.12) + flight(8) + at(0.5, frame=True) + at(index=5, frame=True)
    + at(mid=2, frame=True) + at(1.0, frame=True) + at(0.0, frame=True),
    "bad-pushes": tel_header(8) + flight(2) + push(raw(0.0), time="signed") + push(-0.05) + push(q=(raw(0.0),) * 4)
    + push_raw(az=float("nan")) + push_raw(alt=float("inf")) + push_raw(q=(1e-13, 0, 0, 0))
    + push(t=-90) + push(time="next") + at(mid=1) + at(index=2),
    "short-arc": tel_header(8) + push(0.1, yaw=0.5) + push(0.1, scale=-1.0) + push(0.1, yaw=2.9)
    + push(0.1, yaw=-2.9) + at(mid=0) + at(mid=2) + at(0.4),
    "clear-and-options": tel_header(1) + flight(3) + clear(0.2) + flight(3) + set_options(-0.2, 1.0) + at(0.5, frame=True)
    + set_options(0.0, float("nan"), raw_gap=True) + at(mid=0) + set_options(0.0, -1.0, raw_gap=True) + at(mid=0)
    + at(index=1),
    # Regressions: at() used to return status ok with NaN or inf, push() to accept and store a zero
    # quaternion. huge-quaternion: |q|² overflowed, q/inf = 0 was stored; position-overflow,
    # azimuth-overflow: a + s·(b − a) with b − a = ±inf (samples of opposite signs near DBL_MAX).
    "regress-huge-quaternion": tel_header(2) + push_raw(q=(-1.7976931348623157e308, 0, 0, 0))
    + push_raw(q=(1e300, 1e300, 1e300, 1e300)) + at(index=0) + at(mid=0),
    "regress-position-overflow": tel_header(4, max_gap=1.0)
    + push_raw(p=(1.7e308, 0, -1.7e308), el=1.7e308, alt=-1.7e308)
    + push_raw(p=(-1.7e308, 1e308, 1.7e308), el=-1.7e308, alt=1.7e308) + at(mid=0) + at(0.3),
    # infinite-span: samples at ∓1.7e308 with max_gap = inf (or NaN: options are not enforced),
    # a query where t − t_k overflows too: s = inf/inf = NaN everywhere, status ok.
    "regress-infinite-span": tel_header(4) + set_options(0.0, float("inf"), raw_gap=True) + push_raw(t=-1.7e308)
    + push_raw(t=1.7e308) + at(t_raw=1e308) + set_options(0.0, float("nan"), raw_gap=True) + at(t_raw=1e308)
    + at(t_raw=-1e308),
    "regress-azimuth-overflow": tel_header(4, max_gap=1.0) + push_raw(az=-1.7976931348623157e308)
    + push_raw(az=1.7976931348623157e308) + at(mid=0) + at(0.9),
}


# ---- fuzz_tracker: flags, [options], frame, seed, seed, number of updates, updates.
# Frame: width, height (bytes, 0..96), type byte (0 grey, 9 BGR, 13 CV_16U, 29 CV_32F), pattern
# byte (0 checkerboard, 1 constant, 2 noise, 3 checkerboard + noise; +4 a non-contiguous view),
# square side (3 + byte), offset x, y, grey levels lo, hi, noise amplitude, noise seed.
CUSTOM_OPTIONS, TWIN = 1, 2
GREY, BGR, U16, F32 = 0, 9, 13, 29
CHECKER, CONSTANT, NOISE, NOISY_CHECKER, VIEW = 0, 1, 2, 3, 4
SILLY = [0, -1, -2, 1, 2, 3, 4, 6, 31, 32, 63, 64, 65, 99, 100, 101, 102, 1000, 1 << 16, -1000, 2**31 - 1, -2**31,
         2**31 - 2, -2**31 + 1]  # fuzz_tracker.cpp's kSilly


def tint(v, lo: int, hi: int) -> bytes:
    """An int option: lo..hi directly, anything else from the list of silly values."""
    return bytes([v - lo]) if lo <= v <= hi else bytes([232 + SILLY.index(v)])


def topt(seed_radius=10.0, corner_quality=0.01, corner_block_size=3, subpix_half_window=5, min_separation=2.0,
         window=21, max_level=2, max_motion=20.0, lk_iterations=30, lk_epsilon=0.01, min_eigen=1e-3,
         fb_threshold=0.5, predict=True, affine_refine=True, affine_iterations=10, rekey_deformation=0.1,
         template_size=25, min_quality=0.6, template_update_quality=0.85, template_update_fb=0.25,
         search_radius=32.0, reacquire_threshold=0.85, coast_damping=0.8) -> bytes:
    """TrackerOptions in read_options' order (bytes values are passed through: raw(...))."""
    def d(v, lo, hi):
        return v if isinstance(v, bytes) else typ(v, lo, hi)
    return (d(seed_radius, 0, 20) + d(corner_quality, 0, 0.2) + tint(corner_block_size, 2, 7)
            + tint(subpix_half_window, 1, 8) + d(min_separation, 0, 10) + tint(window, 3, 33) + tint(max_level, 0, 3)
            + d(max_motion, 0, 30) + tint(lk_iterations, 0, 40) + d(lk_epsilon, 0, 0.1) + d(min_eigen, 0, 0.01)
            + d(fb_threshold, 0, 2) + flag(predict) + flag(affine_refine) + tint(affine_iterations, 0, 20)
            + d(rekey_deformation, 0, 0.5) + tint(template_size, 5, 41) + d(min_quality, -1, 1)
            + d(template_update_quality, -1, 1) + d(template_update_fb, 0, 1) + d(search_radius, 0, 40)
            + d(reacquire_threshold, 0, 1) + d(coast_damping, 0, 1))


def frame(w=64, h=64, type=GREY, pattern=CHECKER, square=12, ox=0.0, oy=0.0, lo=40, hi=200, noise=0, seed=1) -> bytes:
    return bytes([w, h, type, pattern, square - 3]) + typ(ox, 0, 24) + typ(oy, 0, 24) + bytes([lo, hi, noise, seed])


def corner(i, j, jx=0.0, jy=0.0) -> bytes:
    """A seed near checkerboard corner (i, j), i.e. (ox + i·square + jx, oy + j·square + jy)."""
    return bytes([0, i, j]) + typ(jx, -3, 3) + typ(jy, -3, 3)


def at_px(x, y) -> bytes:
    return bytes([2]) + (x if isinstance(x, bytes) else typ(x, -20, 120)) + (y if isinstance(y, bytes) else typ(y, -20, 120))


def shift(dx=1.0, dy=0.5, empty=False) -> bytes:
    return bytes([0xF0 if empty else 0]) + typ(dx, -3, 3) + typ(dy, -3, 3)


def resize(w, h) -> bytes:
    return bytes([6, w, h])


def retype(t) -> bytes:
    return bytes([7, t])


def new_frame(**f) -> bytes:
    return bytes([8]) + frame(**f)


def reinit(dx, s1, s2) -> bytes:
    return bytes([9]) + typ(dx, -3, 3) + s1 + s2


def updates(*ops) -> bytes:
    return bytes([len(ops)]) + b"".join(ops)


tracker = {
    "checkerboard-3-frames": bytes([0]) + frame() + corner(1, 1) + corner(3, 2) + updates(shift(), shift(), shift()),
    "bgr-view-twin": bytes([TWIN]) + frame(type=BGR, pattern=CHECKER | VIEW, square=13, ox=2.3, oy=5.7)
    + corner(1, 1, 1.5, -2.0) + corner(2, 3) + updates(shift(0.7, -0.4), shift(-1.2, 0.9), shift(0.3, 0.3),
                                                        shift(1.5, 1.0)),
    "constant-image": bytes([0]) + frame(pattern=CONSTANT) + corner(1, 1) + corner(3, 2) + updates(shift(), shift()),
    "size-change": bytes([0]) + frame() + corner(1, 1) + corner(3, 2)
    + updates(shift(), resize(60, 64), resize(64, 64), shift()),
    "wrong-type-mid-track": bytes([0]) + frame() + corner(1, 1) + corner(3, 2)
    + updates(shift(), retype(U16), retype(F32), retype(GREY), shift()),
    "wrong-type-init": bytes([0]) + frame(type=F32) + corner(1, 1) + corner(3, 2) + updates(shift()),
    "empty-frames": bytes([0]) + frame() + corner(1, 1) + corner(3, 2)
    + updates(shift(empty=True), shift(), resize(0, 64), resize(64, 64), shift()),
    "noisy-checkerboard": bytes([TWIN]) + frame(type=BGR, pattern=NOISY_CHECKER, noise=25, square=14, ox=3.0)
    + corner(1, 1) + corner(2, 2) + updates(shift(2.5, -2.0), shift(2.5, -2.0), shift(-1.0, 1.0)),
    "occluded-and-reacquired": bytes([0]) + frame() + corner(1, 1) + corner(3, 2)
    + updates(shift(), new_frame(pattern=CONSTANT), new_frame(ox=1.0, oy=0.5), shift(0.5, 0.5)),
    "small-options": bytes([CUSTOM_OPTIONS]) + topt(seed_radius=6, subpix_half_window=3, window=11, max_level=1,
                                                    max_motion=8, predict=False, affine_refine=False, template_size=13)
    + frame(w=48, h=40, square=8, ox=1.0, oy=2.0) + corner(1, 1) + corner(3, 2) + updates(shift(), shift(), shift()),
    "silly-options": bytes([CUSTOM_OPTIONS]) + topt(window=4, max_level=-1) + frame() + corner(1, 1) + corner(3, 2)
    + updates(shift()),
    "nan-threshold": bytes([CUSTOM_OPTIONS]) + topt(min_eigen=raw(float("nan"))) + frame() + corner(1, 1)
    + corner(3, 2) + updates(shift()),
    # (bad_options since affine_iterations must be in [1, 100]: see regress-slow-affine-iterations)
    "huge-affine-iterations": bytes([CUSTOM_OPTIONS]) + topt(affine_iterations=2**31 - 1, rekey_deformation=0.0)
    + frame() + corner(1, 1) + corner(3, 2) + updates(shift(), shift(-2.0, 1.5), shift()),
    "bad-seeds-then-reinit": bytes([0]) + frame() + at_px(raw(float("nan")), 10) + corner(3, 2)
    + updates(reinit(0.0, at_px(-5, 10), corner(3, 2)), reinit(1.0, corner(1, 1), corner(3, 2)), shift()),
    "seeds-coincide": bytes([0]) + frame() + corner(1, 1) + corner(1, 1, 0.5, 0.5) + updates(shift()),
    # Regressions. regress-slow-affine-iterations.bin (libFuzzer's file, copied verbatim, not
    # written here): affine_iterations = 65536 was accepted, and an alignment that does not
    # converge ran that many times: a 13 s timeout for one input; the option is now validated.
    # regress-tiny-frame: cornerSubPix throws for a crop under 2·subpix_half_window + 5 px a side, so
    # init() on a frame that small reported internal_error (found on a 10×48 noise frame).
    "regress-tiny-frame": bytes([CUSTOM_OPTIONS]) + topt(seed_radius=2) + frame(w=14, h=14, square=5, lo=0, hi=255)
    + corner(1, 1) + corner(2, 2) + updates(shift(0.5, 0.0), shift(0.5, 0.0)),
}


def main() -> None:
    for name, seeds in (("fuzz_estimate", estimate), ("fuzz_camera", camera), ("fuzz_telemetry", telemetry),
                        ("fuzz_tracker", tracker)):
        d = HERE / "corpus" / name
        d.mkdir(parents=True, exist_ok=True)
        for stem, data in seeds.items():
            (d / f"{stem}.bin").write_bytes(data)
        print(f"{d}: {len(seeds)} seeds")


if __name__ == "__main__":
    main()
