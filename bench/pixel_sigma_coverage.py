#!/usr/bin/env python3
"""Is σ_h calibrated? Per sequence, the share of frames with |h − h_ref| ≤ 2σ_h (the goal:
93–97 %) for `relalt run` with the tracker's own per-frame pixel covariance (no --pixel-sigma),
beside the fixed --pixel-sigma default (0.3 px), and beside plain cv2.calcOpticalFlowPyrLK from the
same clicks (its tracking error against the reference pixels, and its coverage with σ_h from 0.3 px).

Sequences (references independent of relalt's tracker):
- render seeds 1–3 ("fit") and 4–6 ("check"): tests/python/squares_render.py, two dark squares on
  a real photograph, exact projections and true attitude (telemetry noise-free, so
  --attitude-sigma 0 --gimbal-sigma 0: σ_h is the pixels' alone);
- ViSP cube/ (80 real frames), the three click pairs of tests/python/realdata.py, h from
  cv2.solvePnP on the 12 detected dots, attitude from the same PnP.

  .venv/bin/python bench/pixel_sigma_coverage.py [--frames 120] [--only render|cube]

--fit prints the TrackerOptions.pixel_sigma_scale that would give 95 % on the fit renders (the one
global factor; the other renders and the cube are the validation).
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import tempfile
from typing import Dict, List, Tuple

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests", "python"))  # the tests' helpers
import realdata as rd  # noqa: E402
import squares_render as sr  # noqa: E402

import relalt  # noqa: E402

FIXED = 0.3  # px: relalt run's --pixel-sigma before the tracker's covariance (and the Python default)
EXACT_ATTITUDE = ["--attitude-sigma", "0", "--gimbal-sigma", "0"]


def run_csv(video: str, telemetry: str, yml: str, length: float, clicks: np.ndarray, fps: float, out: str,
            extra: List[str]) -> Dict[str, np.ndarray]:
    rd.relalt_run(video, telemetry, yml, length, clicks, fps, out, extra)
    with open(os.path.join(out, "frames.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    def num(x: str) -> float:
        try:
            return float(x) if x else math.nan
        except ValueError:  # status_name
            return math.nan
    return {k: np.array([num(r[k]) for r in rows]) for k in rows[0]}


def coverage(h: np.ndarray, s: np.ndarray, ref: np.ndarray) -> Tuple[float, int, np.ndarray]:
    ok = np.isfinite(h) & np.isfinite(s) & (s > 0)
    z = np.abs(h[ok] - ref[ok]) / s[ok]
    return (float(np.mean(z <= 2.0)) if z.size else math.nan), int(ok.sum()), z


def lk_figures(images, clicks, ref_px, K, C_cv, length, h_ref) -> Tuple[float, float, float]:
    """Plain LK from the clicks: median and max tracking error [px], coverage with σ_h at 0.3 px."""
    lk = rd.lk_track(images, clicks)
    d = np.linalg.norm(lk - ref_px, axis=2)
    d = d[np.isfinite(d).all(axis=1)]
    h, s = np.full(len(images), math.nan), np.full(len(images), math.nan)
    for k, (px, C) in enumerate(zip(lk, C_cv)):
        if np.all(np.isfinite(px)):
            try:
                e = relalt.estimate(px, K, C, length, pixel_sigma=FIXED)
                h[k], s[k] = e.altitude, e.altitude_sigma
            except relalt.GeometryError:
                pass
    cov, _, _ = coverage(h, s, h_ref)
    return (float(np.median(d)) if d.size else math.nan, float(d.max()) if d.size else math.nan, cov)


def one(name: str, video, tel, yml, length, clicks, fps, images, ref_px, K, C_cv, h_ref, work, extra_cube=()):
    """Both runs and the LK baseline of one sequence; 'floor' is h from the reference pixels
    through the same formula and telemetry (the renders: the truth; the cube: the PnP h less the
    reference's own error), so |h − h_floor| is the tracked pixels' share of |Δh|."""
    h_floor = rd.estimate_h(ref_px, K, C_cv, length)
    own = run_csv(video, tel, yml, length, clicks, fps, os.path.join(work, name + "-own"), EXACT_ATTITUDE + list(extra_cube))
    fix = run_csv(video, tel, yml, length, clicks, fps, os.path.join(work, name + "-fixed"),
                  EXACT_ATTITUDE + ["--pixel-sigma", str(FIXED)] + list(extra_cube))
    c_own, n_own, z_own = coverage(own["altitude"], own["altitude_sigma"], h_ref)
    c_fix, n_fix, _ = coverage(fix["altitude"], fix["altitude_sigma"], h_ref)
    c_own_floor, _, _ = coverage(own["altitude"], own["altitude_sigma"], h_floor)
    c_fix_floor, _, _ = coverage(fix["altitude"], fix["altitude_sigma"], h_floor)
    uv = np.stack([own["u1"], own["v1"], own["u2"], own["v2"]], axis=1).reshape(-1, 2, 2)
    d = np.linalg.norm(uv - ref_px, axis=2)
    d = d[np.isfinite(own["altitude"])]
    lk_med, lk_max, lk_cov = lk_figures(images, clicks, ref_px, K, C_cv, length, h_ref)
    ps = np.r_[own.get("pixel_sigma1", np.array([])), own.get("pixel_sigma2", np.array([]))]
    ps = ps[np.isfinite(ps)]
    return {"name": name, "frames": len(h_ref), "n": n_own, "own": c_own, "fixed": c_fix, "n_fixed": n_fix,
            "own_floor": c_own_floor, "fixed_floor": c_fix_floor,
            "z": z_own, "track_med": float(np.median(d)) if d.size else math.nan,
            "track_max": float(d.max()) if d.size else math.nan, "lk_med": lk_med, "lk_max": lk_max,
            "lk_cov": lk_cov, "sigma_px": float(np.median(ps)) if ps.size else math.nan}


def renders(work: str, seeds, frames: int) -> List[dict]:
    out = []
    K = rd.intrinsics(sr.K)
    for s in seeds:
        seq = sr.sequence(os.path.join(work, f"render{s}"), frames=frames, seed=s)
        out.append(one(f"render{s}", seq.folder, seq.telemetry, seq.intrinsics_yaml, seq.length, seq.pixels[0], seq.fps,
                       seq.images, seq.pixels, K, seq.C_cv, seq.h, work))
    return out


def cube(work: str) -> List[dict]:
    seq = rd.cube_sequence(os.path.join(work, "cube"))
    K = rd.intrinsics(seq.K, seq.dist)
    out = []
    for name, pair in rd.CUBE_PAIRS.items():
        ref = seq.centres[:, list(pair)]
        out.append(one(f"cube-{name}", seq.folder, seq.telemetry, seq.intrinsics_yaml, seq.pair_length(pair), ref[0],
                       seq.fps, seq.images, ref, K, seq.C_cv, seq.h, work))
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--frames", type=int, default=120, help="frames per render (default: %(default)s)")
    p.add_argument("--only", choices=("render", "cube"), default=None)
    p.add_argument("--fit", action="store_true", help="print the pixel_sigma_scale that gives 95 %% on renders 1-3")
    p.add_argument("--out", default=None, help="working folder (default: a temporary one)")
    a = p.parse_args()
    tmp = None if a.out else tempfile.TemporaryDirectory(prefix="relalt-sigma-")  # removed at exit
    work = a.out or tmp.name
    rows: List[dict] = []
    if a.only in (None, "render"):
        rows += renders(work, (1, 2, 3, 4, 5, 6), a.frames)
    if a.only in (None, "cube"):
        rows += cube(work)
    print("coverage |h - h_ref| <= 2 sigma_h [% of the frames with h]; 'vs floor': against h from the reference "
          "pixels (the tracked pixels' share)")
    print(f"{'sequence':<16} {'h frames':>9} {'own sigma':>10} {'fixed 0.3':>10} {'own/fixed vs floor':>19} "
          f"{'px sigma':>9} {'relalt px med/max':>18} {'LK px med/max':>14} {'LK @0.3':>8}")
    for r in rows:
        role = " (fit)" if r["name"] in ("render1", "render2", "render3") else ""
        print(f"{r['name'] + role:<16} {r['n']:>4}/{r['frames']:<4} {100 * r['own']:>9.1f}% {100 * r['fixed']:>9.1f}% "
              f"{100 * r['own_floor']:>9.1f}/{100 * r['fixed_floor']:<5.1f}%   "
              f"{r['sigma_px']:>9.3f} {r['track_med']:>8.3f}/{r['track_max']:<8.3f} {r['lk_med']:>6.2f}/{r['lk_max']:<6.2f} "
              f"{100 * r['lk_cov']:>7.1f}%")
    if a.fit:
        z = np.concatenate([r["z"] for r in rows if r["name"] in ("render1", "render2", "render3")])
        if z.size:
            now = relalt.TrackerOptions().pixel_sigma_scale
            print(f"fit on renders 1-3 ({z.size} frames): pixel_sigma_scale {now:g} -> "
                  f"{now * np.quantile(z, 0.95) / 2.0:.3f} for 95 %")


if __name__ == "__main__":
    main()
