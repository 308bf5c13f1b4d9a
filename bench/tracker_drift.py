#!/usr/bin/env python3
"""Drift of the tracked points against the exact corners of tests/python/squares_render.py renders
(perspective, a 5 px motion blur every 7th frame, exposure ±12 %, noise, JPEG), relalt.Tracker
(default options) beside plain full-frame cv2.calcOpticalFlowPyrLK (winSize 21, maxLevel 3) from
the same exact frame-0 corners, with the error broken down by frame kind.

  .venv/bin/python bench/tracker_drift.py [--frames 120] [--seeds 1,2,3,4,5,6] [--quick]

Variants beside the default render: `blur9` (a 9 px blur every 7th frame), `blur3rd` (the 5 px
blur every 3rd frame), `inner` (the two squares' inner north corners, other surroundings).
Per method: mean / max error [px] over every measured point-frame after frame 0; then for
relalt the mean on sharp frames, on blurred ones, on the sharp frame right after a blurred one,
the mean error vector's length (bias) and the mean over the first and last third.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import tempfile
from typing import Dict, Iterator, List, Tuple

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests", "python"))  # the tests' helpers
import realdata as rd  # noqa: E402
import squares_render as sr  # noqa: E402

import relalt  # noqa: E402

#: name -> (blur px, blur every, target corners)
VARIANTS: Dict[str, Tuple[int, int, Tuple[int, int]]] = {
    "render": (sr.BLUR_PX, sr.BLUR_EVERY, sr.TARGET),
    "blur9": (9, sr.BLUR_EVERY, sr.TARGET),
    "blur3rd": (sr.BLUR_PX, 3, sr.TARGET),
    "inner": (sr.BLUR_PX, sr.BLUR_EVERY, (1, 4)),
}


@contextlib.contextmanager
def render_settings(blur_px: int, every: int) -> Iterator[None]:
    old = sr.BLUR_PX, sr.BLUR_EVERY
    sr.BLUR_PX, sr.BLUR_EVERY = blur_px, every
    try:
        yield
    finally:
        sr.BLUR_PX, sr.BLUR_EVERY = old


def relalt_track(images: List[np.ndarray], start: np.ndarray, **options) -> np.ndarray:
    """(N, 2, 2) tracked points, NaN where a point is not measured; options: TrackerOptions fields."""
    t = relalt.Tracker(**options)
    out = np.full((len(images), 2, 2), np.nan)
    r = t.init(images[0], start)
    out[0] = start
    for k, img in enumerate(images[1:], start=1):
        r = t.update(img)
        for i in range(2):
            if r.states[i] != relalt.PointState.lost:
                out[k, i] = r.points[i]
    return out


def errors(track: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """(N, 2) distance [px], NaN where not measured; frame 0 (the start) excluded by the caller."""
    return np.linalg.norm(track - truth, axis=2)


def stats(track: np.ndarray, truth: np.ndarray, blurred: np.ndarray) -> Dict[str, float]:
    d = errors(track, truth)[1:]
    b = blurred[1:]
    after = np.r_[False, blurred[:-1]][1:] & ~b
    ok = np.isfinite(d)
    n = len(d)
    thirds = [slice(0, n // 3), slice(n - n // 3, n)]
    e = (track - truth)[1:]
    def m(x):
        x = x[np.isfinite(x)]
        return float(x.mean()) if x.size else float("nan")
    return {"mean": m(d), "max": float(np.nanmax(d)) if ok.any() else float("nan"),
            "measured": float(ok.mean()), "sharp": m(d[~b & ~after]), "blurred": m(d[b]), "after": m(d[after]),
            "bias": float(np.nanmean([np.linalg.norm(np.nanmean(e[:, i], axis=0)) for i in range(2)])),
            "first": m(d[thirds[0]]), "last": m(d[thirds[1]])}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--frames", type=int, default=120)
    p.add_argument("--seeds", default="1,2,3,4,5,6")
    p.add_argument("--variants", default=",".join(VARIANTS))
    p.add_argument("--quick", action="store_true", help="seeds 1-3, the default render only")
    a = p.parse_args()
    seeds = [1, 2, 3] if a.quick else [int(s) for s in a.seeds.split(",")]
    variants = ["render"] if a.quick else a.variants.split(",")
    tmp = tempfile.TemporaryDirectory(prefix="relalt-drift-")  # the renders: ~20 MB a sequence, removed at exit
    work = tmp.name
    print(f"error vs the exact corners [px], frames 1..{a.frames - 1}; relalt.Tracker() default, "
          "LK = cv2.calcOpticalFlowPyrLK full frame from the same start")
    print(f"{'sequence':<14} {'relalt mean/max':>16} {'LK mean/max':>14} {'meas':>5} | relalt mean on: "
          f"{'sharp':>6} {'blur':>6} {'after':>6} {'bias':>6} {'1st/3':>6} {'3rd/3':>6}")
    tot: Dict[str, List[float]] = {}
    for v in variants:
        blur_px, every, target = VARIANTS[v]
        for s in seeds:
            with render_settings(blur_px, every):
                seq = sr.sequence(os.path.join(work, f"{v}{s}"), frames=a.frames, seed=s)
            truth = seq.corners[:, list(target)]
            blurred = np.arange(a.frames) % every == every - 1
            r = stats(relalt_track(seq.images, truth[0]), truth, blurred)
            lk = stats(rd.lk_track(seq.images, truth[0]), truth, blurred)
            for k, val in (("r_mean", r["mean"]), ("r_max", r["max"]), ("lk_mean", lk["mean"]), ("lk_max", lk["max"])):
                tot.setdefault(f"{v}:{k}", []).append(val)
            print(f"{v + str(s):<14} {r['mean']:>7.3f}/{r['max']:<8.3f} {lk['mean']:>6.3f}/{lk['max']:<7.3f} "
                  f"{100 * r['measured']:>4.0f}% |                 {r['sharp']:>6.3f} {r['blurred']:>6.3f} "
                  f"{r['after']:>6.3f} {r['bias']:>6.3f} {r['first']:>6.3f} {r['last']:>6.3f}")
    for v in variants:
        f = lambda k: float(np.mean(tot[f"{v}:{k}"]))  # noqa: E731
        g = lambda k: float(np.max(tot[f"{v}:{k}"]))  # noqa: E731
        print(f"{v + ' (all)':<14} {f('r_mean'):>7.3f}/{g('r_max'):<8.3f} {f('lk_mean'):>6.3f}/{g('lk_max'):<7.3f}  "
              f"(mean of the sequences' means / max of their maxima)")


if __name__ == "__main__":
    main()
