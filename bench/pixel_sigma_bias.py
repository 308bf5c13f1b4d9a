#!/usr/bin/env python3
"""Why σ_h's coverage differs between sequences: the tracked points' error along the baseline
(the part that moves h), split into a per-sequence mean (a bias every frame of the sequence
shares) and the frame-to-frame scatter, beside the σ position_cov gives it.

Per sequence (the renders of tests/python/squares_render.py, seeds 1–6, and ViSP cube/'s three
click pairs, as in bench/pixel_sigma_coverage.py, but relalt.Tracker and relalt.estimate called
directly, the seed frame left out: its figures to a frame, in seconds):
- coverage: % of frames with |h − h_ref| ≤ 2σ_h, σ_h from position_cov;
- dl: the change of the points' separation along the baseline [px] (both points' error, outward
  positive): its mean, its standard deviation, lag-1 autocorrelation, and the median σ of dl;
- the frames outside 2σ_h (--frames-out).
--starts 0,2,5 seeds the tracker at those frames instead (the reference positions there) and
prints each point's mean outward error: a mean that changes with the seed frame is an error of
the seed frame's content that the key carries into every later frame.
Then the one global pixel_sigma_scale fitted for 95 % on renders 1–3 and the cube (pooled), and
each sequence's coverage with it (renders 4–6 are the check). The last line: with the renders'
between-sequence spread of the mean and their within-sequence
scatter, the per-sequence coverage a σ_h calibrated exactly on the marginal would give
(Monte Carlo, AR(1) scatter): what share of sequences lands in 93–97 %.

--clean-seed 105,130,222 instead tracks those renders (seeds of squares_render.sequence) twice,
from frame 0 as rendered and from frame 0 without its noise, exposure and JPEG (the same pose),
and prints the mean of dl over the run: what of a sequence's bias the seed frame's noise makes.

  .venv/bin/python bench/pixel_sigma_bias.py [--starts 0,2,5] [--frames-out] [--clean-seed 105,130,222]
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
from typing import Dict, List

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests", "python"))  # the tests' helpers
import realdata as rd  # noqa: E402
import squares_render as sr  # noqa: E402

import relalt  # noqa: E402


def track(images, ref_px, K, C_cv, length, h_ref, start: int, **options) -> Dict[str, np.ndarray]:
    """Per frame after `start` with both points measured: frame, z = |Δh|/σ_h, dl, σ_dl, each point's
    outward error, and each point's distance from the reference (err)."""
    t = relalt.Tracker(**options)
    t.init(images[start], ref_px[start])
    rows = []
    for k in range(start + 1, len(images)):
        r = t.update(images[k])
        C = np.array(r.position_cov)
        if not r.both_measured or not np.all(np.isfinite(C)):
            continue
        p = np.array(r.points)
        try:
            e = relalt.estimate(p, K, C_cv[k], length, pixel_cov=C)
        except relalt.GeometryError:
            continue
        d = (p[1] - p[0]) / np.linalg.norm(p[1] - p[0])
        err = p - ref_px[k]
        out0, out1 = -(err[0] @ d), err[1] @ d
        rows.append((k, abs(e.altitude - h_ref[k]) / e.altitude_sigma, out0 + out1,
                     math.sqrt(d @ (C[0] + C[1]) @ d), out0, out1, *np.linalg.norm(err, axis=1)))
    a = np.array(rows)
    return {"frame": a[:, 0].astype(int), "z": a[:, 1], "dl": a[:, 2], "sdl": a[:, 3], "out": a[:, 4:6],
            "err": a[:, 6:8]}


def sequences(work: str):
    K = rd.intrinsics(sr.K)
    for s in range(1, 7):
        q = sr.sequence(os.path.join(work, f"render{s}"), frames=120, seed=s)
        yield f"render{s}", q.images, q.pixels, K, q.C_cv, q.length, q.h
    c = rd.cube_sequence(os.path.join(work, "cube"))
    Kc = rd.intrinsics(c.K, c.dist)
    for name, pair in rd.CUBE_PAIRS.items():
        yield f"cube-{name}", c.images, c.centres[:, list(pair)], Kc, c.C_cv, c.pair_length(pair), c.h


def lag1(x: np.ndarray) -> float:
    r = x - x.mean()
    return float(r[1:] @ r[:-1] / (r @ r))


def calibrated_spread(sb: float, sn: float, ac: float, frames: int = 119, runs: int = 20000) -> np.ndarray:
    """Per-sequence coverage of |b + n| ≤ 2σ with σ² = sb² + sn² (exact on the marginal):
    b ~ N(0, sb²) per sequence, n an AR(1) series of sd sn and lag-1 correlation ac."""
    rng = np.random.default_rng(0)
    s = math.hypot(sb, sn)
    n = np.empty((runs, frames))
    n[:, 0] = rng.normal(0, sn, runs)
    for k in range(1, frames):
        n[:, k] = ac * n[:, k - 1] + rng.normal(0, sn * math.sqrt(1 - ac * ac), runs)
    b = rng.normal(0, sb, (runs, 1))
    return np.mean(np.abs(b + n) <= 2 * s, axis=1)


def clean_seed(seeds: List[int], work: str) -> None:
    print("render  mean dl [px] from frame 0 as rendered / without its noise, exposure and JPEG (frames 1-10 / all)")
    K = rd.intrinsics(sr.K)
    for s in seeds:
        q = sr.sequence(os.path.join(work, f"render{s}"), frames=120, seed=s)
        first = np.clip(np.round(sr.clean(q.C_cv[0], q.camera_ned[0])), 0, 255).astype(np.uint8)
        dl = []
        for f0 in (q.images[0], first):
            images = [f0] + q.images[1:]
            dl.append(track(images, q.pixels, K, q.C_cv, q.length, q.h, 0)["dl"])
        print(f"{s:<7} {dl[0][:10].mean():+.3f} / {dl[1][:10].mean():+.3f}   {dl[0].mean():+.3f} / {dl[1].mean():+.3f}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--starts", default="0", help="seed frames, comma-separated (default: %(default)s)")
    p.add_argument("--frames-out", action="store_true", help="list the frames outside 2 sigma_h (seed frame 0)")
    p.add_argument("--clean-seed", help="render seeds, comma-separated: the seed frame's noise (see above)")
    a = p.parse_args()
    starts = [int(s) for s in a.starts.split(",")]
    tmp = tempfile.TemporaryDirectory(prefix="relalt-sigma-bias-")  # the renders: ~20 MB a sequence, removed at exit
    work = tmp.name
    if a.clean_seed:
        clean_seed([int(s) for s in a.clean_seed.split(",")], work)
        return
    print(f"{'sequence':<15} {'cover':>6} {'mean dl':>8} {'sd dl':>6} {'lag-1':>6} {'med sd_dl':>9}   "
          "mean outward error of point 1 / point 2 [px] per seed frame")
    renders: List[tuple] = []
    seqs = list(sequences(work))
    fit_z = []
    for name, images, ref, K, C_cv, length, h in seqs:
        runs = {s: track(images, ref, K, C_cv, length, h, s) for s in starts}
        r = runs[starts[0]]
        cover, dl = 100 * np.mean(r["z"] <= 2), r["dl"]
        per_start = "  ".join(f"{s}: {m[0]:+.3f}/{m[1]:+.3f}" for s, m in ((s, runs[s]["out"].mean(axis=0)) for s in starts))
        print(f"{name:<15} {cover:>5.1f}% {dl.mean():>+8.3f} {dl.std():>6.3f} {lag1(dl):>6.2f} {np.median(r['sdl']):>9.3f}   {per_start}")
        if a.frames_out:
            for k, z, x, s in zip(r["frame"], r["z"], dl, r["sdl"]):
                if z > 2:
                    print(f"    frame {k:3d}: |dh|/sigma_h {z:.2f}, dl {x:+.3f} px, sigma_dl {s:.3f} px")
        if name.startswith("render"):
            renders.append((dl.mean(), dl.std(), lag1(dl)))
        if name in ("render1", "render2", "render3") or name.startswith("cube"):
            fit_z.append(r["z"])
    now = relalt.TrackerOptions().pixel_sigma_scale
    scale = now * float(np.quantile(np.concatenate(fit_z), 0.95)) / 2.0  # the floor unscaled: close, not exact
    covers = []
    for name, images, ref, K, C_cv, length, h in seqs:
        covers.append(f"{name} {100 * np.mean(track(images, ref, K, C_cv, length, h, 0, pixel_sigma_scale=scale)['z'] <= 2):.1f}")
    print(f"pixel_sigma_scale {now:g} -> {scale:.3f} (95 % pooled on renders 1-3 + cube): " + ", ".join(covers) + " %")
    m = np.array(renders)
    sb, sn, ac = float(m[:, 0].std(ddof=1)), float(np.sqrt(np.mean(m[:, 1] ** 2))), float(m[:, 2].mean())
    c = calibrated_spread(sb, sn, ac)
    print(f"renders: dl's mean varies by {sb:.3f} px (sd between sequences), its scatter within one is {sn:.3f} px "
          f"(lag-1 {ac:.2f}). A sigma_h exact on that marginal: pooled {100 * c.mean():.1f} %; per sequence "
          f"{100 * np.mean((c >= 0.93) & (c <= 0.97)):.0f} % of sequences in 93-97 %, {100 * np.mean(c < 0.93):.0f} % "
          f"below, {100 * np.mean(c > 0.97):.0f} % above (10/50/90 % quantiles "
          f"{', '.join(f'{100 * q:.1f}' for q in np.quantile(c, [0.1, 0.5, 0.9]))} %)")


if __name__ == "__main__":
    main()
