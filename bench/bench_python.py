#!/usr/bin/env python3
"""Python-side benchmark of relalt.

1. relalt.estimate_batch against a plain-numpy vectorized implementation of the same equations
   (docs/design.md, The math; pinhole, zero distortion), on the same 10^5 varied frames; checks that they agree
   to 1e-9 relative, prints both times and the ratio (target: estimate_batch >= 20x faster).
2. The cost of one relalt.estimate call from Python (target: <= 2 us).

Times are the best of several runs (the least disturbed on a shared machine), wall clock and
CPU time of the process (both sides run on one core: numpy's operations here do not thread).
    python bench/bench_python.py            # the full run (10^5 frames)
    python bench/bench_python.py --smoke    # a tiny run for CI: checks agreement, prints times
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
import timeit

# One core, as the targets are stated: numpy's BLAS threads (used by matmul in the frame
# generator) would otherwise spin on the second core and compete with the timed code.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import relalt  # noqa: E402

DEG = math.pi / 180
FX, FY, CX, CY = 1400.0, 1402.0, 959.5, 539.5  # 1920 x 1080, as bench/bench_scenes.hpp


def camera_from_ned_np(roll, pitch, yaw, az, el):
    """C_cv = C_cg C_gb C_bv (paper Eqs. 10-13, OpenCV mount) for arrays of angles: (N, 3, 3)."""
    cf, sf, ct, st, cp, sp = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    C_bv = np.stack([
        np.stack([ct * cp, ct * sp, -st], -1),
        np.stack([sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct], -1),
        np.stack([cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct], -1)], -2)
    ca, sa, ce, se = np.cos(az), np.sin(az), np.cos(el), np.sin(el)
    z = np.zeros_like(az)
    C_gb = np.stack([
        np.stack([ce * ca, ce * sa, se], -1),
        np.stack([-sa, ca, z], -1),
        np.stack([-se * ca, -se * sa, ce], -1)], -2)
    C_cg = np.array([[0.0, 1, 0], [0, 0, 1], [1, 0, 0]])
    return C_cg @ C_gb @ C_bv


def make_frames(n: int, seed: int = 6):
    """n varied frames, as bench_scenes.hpp: pixels (n,2,2), C_cv (n,3,3), length (n,), camera (n,3),
    true altitude (n,)."""
    rng = np.random.default_rng(seed)
    out = []
    have = 0
    while have < n:
        m = 2 * (n - have) + 16
        C = camera_from_ned_np(rng.uniform(-30, 30, m) * DEG, rng.uniform(-30, 30, m) * DEG,
                               rng.uniform(-180, 180, m) * DEG, rng.uniform(-180, 180, m) * DEG,
                               rng.uniform(30, 90, m) * DEG)
        h = np.exp(rng.uniform(math.log(5), math.log(500), m))
        length = rng.uniform(0.5, 20, m)
        p_c = np.stack([rng.uniform(-1000, 1000, m), rng.uniform(-1000, 1000, m), -h - rng.uniform(0, 50, m)], -1)
        ray_c = np.stack([rng.uniform(-0.6, 0.6, m), rng.uniform(-0.35, 0.35, m), np.ones(m)], -1)
        ray_v = np.einsum("nji,nj->ni", C, ray_c)  # C_vc ray
        P = p_c + ray_v * (h / ray_v[:, 2])[:, None]
        th = rng.uniform(-np.pi, np.pi, m)
        Q = P + length[:, None] * np.stack([np.cos(th), np.sin(th), np.zeros(m)], -1)
        X = np.einsum("nij,npj->npi", C, np.stack([P, Q], 1) - p_c[:, None, :])  # camera axes
        px = np.stack([FX * X[..., 0] / X[..., 2] + CX, FY * X[..., 1] / X[..., 2] + CY], -1)
        keep = ((ray_v[:, 2] >= 0.1) & np.all(X[..., 2] > 0, axis=1)
                & np.all((px[..., 0] >= 0) & (px[..., 0] <= 1919) & (px[..., 1] >= 0) & (px[..., 1] <= 1079), axis=1)
                & (np.linalg.norm(px[:, 0] - px[:, 1], axis=-1) >= 2.0))
        out.append((px[keep], C[keep], length[keep], p_c[keep], h[keep]))
        have += int(keep.sum())
    cat = [np.ascontiguousarray(np.concatenate(parts)[:n]) for parts in zip(*out)]
    return tuple(cat)


def numpy_estimate(pixels, fx, fy, cx, cy, C_cv, length, camera_ned, min_cos=1e-6, min_sep=1e-10):
    """The math of docs/design.md in plain numpy over N frames (pinhole, no distortion, level ground):
    h = l/|a - b|, a = s/(s.d), d = C_cv e3, points p_c + h C_vc a. Returns (ok, altitude (N,),
    depths (N,2), points (N,2,3), centroid (N,3)), NaN where not ok."""
    x = (pixels[..., 0] - cx) / fx
    y = (pixels[..., 1] - cy) / fy
    s = np.stack([x, y, np.ones_like(x)], axis=-1)  # (N, 2, 3) bearings
    s /= np.linalg.norm(s, axis=-1, keepdims=True)
    d = C_cv[:, :, 2]  # C_cv e3: NED down in camera axes (N, 3)
    cos = np.einsum("npk,nk->np", s, d)  # cos alpha, cos beta (N, 2)
    a = s / cos[..., None]  # rays scaled to unit depth
    sep = np.linalg.norm(a[:, 0] - a[:, 1], axis=-1)
    ok = np.all(cos > min_cos, axis=1) & (sep > min_sep)
    h = np.where(ok, length / sep, np.nan)
    depths = h[:, None] / cos
    points = camera_ned[:, None, :] + h[:, None, None] * np.einsum("nki,npk->npi", C_cv, a)  # C_vc a
    centroid = points.mean(axis=1)
    return ok, h, depths, points, centroid


def best(fn, repeats):
    """(best wall-clock time, best CPU time of this process) over `repeats` runs [s]."""
    wall = cpu = math.inf
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall = min(wall, time.perf_counter() - w0)
        cpu = min(cpu, time.process_time() - c0)
    return wall, cpu


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--smoke", action="store_true", help="tiny run for CI (2000 frames, few repeats)")
    ap.add_argument("-n", type=int, default=100_000, help="frames in the batch (default 10^5)")
    ap.add_argument("--repeats", type=int, default=15, help="runs of each; the best counts")
    args = ap.parse_args(argv)
    n, repeats, calls = (2000, 2, 2000) if args.smoke else (args.n, args.repeats, 200_000)

    print(f"relalt {relalt.__version__}, numpy {np.__version__}, Python {platform.python_version()}, "
          f"{platform.machine()}")
    px, C, L, P, h_true = make_frames(n)
    K = relalt.Intrinsics(FX, FY, CX, CY)

    # Agreement first: same statuses (all ok here), values to 1e-9 relative.
    b = relalt.estimate_batch(px, K, C, L, P)
    ok, h, dep, pts, cen = numpy_estimate(px, FX, FY, CX, CY, C, L, P)
    assert np.array_equal(b.ok, ok) and ok.all(), "statuses differ"
    err = max(np.max(np.abs(b.altitude - h) / h),
              np.max(np.abs(b.depths - dep) / dep),
              np.max(np.abs(b.points_ned - pts).max(axis=(1, 2)) / h),
              np.max(np.abs(b.centroid_ned - cen).max(axis=1) / h))
    err_true = np.max(np.abs(b.altitude - h_true) / h_true)
    print(f"agreement: max relative difference estimate_batch vs numpy = {err:.2e} (must be <= 1e-9); "
          f"vs the true altitude = {err_true:.2e}")
    if not err <= 1e-9:
        print("FAIL: estimate_batch and the numpy reference disagree", file=sys.stderr)
        return 1

    (t_np, c_np) = best(lambda: numpy_estimate(px, FX, FY, CX, CY, C, L, P), repeats)
    (t_b, c_b) = best(lambda: relalt.estimate_batch(px, K, C, L, P), repeats)
    print(f"batch of {n} frames, best of {repeats}: numpy {t_np * 1e3:.3f} ms ({t_np / n * 1e9:.1f} ns/frame), "
          f"estimate_batch {t_b * 1e3:.3f} ms ({t_b / n * 1e9:.1f} ns/frame): "
          f"ratio {t_np / t_b:.1f}x wall clock; CPU time {c_np * 1e3:.3f} ms vs {c_b * 1e3:.3f} ms: "
          f"{c_np / c_b:.1f}x (target >= 20x)")

    # One estimate() call from Python, cycling through 1000 different frames.
    m = min(1000, n)
    frames = [(px[i], C[i], float(L[i]), P[i]) for i in range(m)]
    it = iter(range(1 << 62))

    def call_full():
        f = frames[next(it) % m]
        return relalt.estimate(f[0], K, f[1], f[2], f[3])

    def call_default():
        f = frames[next(it) % m]
        return relalt.estimate(f[0], K, f[1], f[2])

    def call_keyword():
        f = frames[next(it) % m]
        return relalt.estimate(f[0], K, f[1], f[2], camera_ned=f[3])

    def call_empty():  # the benchmark loop's own cost, subtracted
        f = frames[next(it) % m]
        return f

    per = {}
    for name, fn in (("empty", call_empty), ("full", call_full), ("default", call_default),
                     ("keyword", call_keyword)):
        per[name] = min(timeit.repeat(fn, number=calls // 5, repeat=5 if not args.smoke else 1)) / (calls // 5)
    t_full = per["full"] - per["empty"]
    t_def = per["default"] - per["empty"]
    t_kw = per["keyword"] - per["empty"]
    print(f"one relalt.estimate call: {t_full * 1e6:.3f} us with camera_ned, {t_def * 1e6:.3f} us with "
          f"the defaults, {t_kw * 1e6:.3f} us with camera_ned= as a keyword (target <= 2 us; loop "
          f"overhead {per['empty'] * 1e6:.3f} us subtracted); "
          f"estimate_batch per frame is {t_full / (t_b / n):.0f}x cheaper")
    return 0


if __name__ == "__main__":
    sys.exit(main())
