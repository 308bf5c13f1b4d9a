#!/usr/bin/env python3
"""Occlusions on opencv-doc's vtest.avi from clicks other than the tests': relalt.Tracker
(default options) beside plain full-frame cv2.calcOpticalFlowPyrLK, on every pair of the four
traffic cones and on pairs of static corners of the plaza's ground and buildings.

  .venv/bin/python bench/occlusion_clicks.py [--pairs 12] [--seed 1] [--clicks X1,Y1,X2,Y2 ...]
  .venv/bin/python bench/occlusion_clicks.py --video tree.avi --pairs 20

With --video tree.avi (a fixed camera through a window at a tree in the wind, light changing, a
hand in front of it at the end) there are no cones, only random pairs of static corners.

The camera is fixed, so a point's truth is its click in every frame, and whether it is visible
is decided without any tracker (tests/python/occlusion.py: its first-frame patch matches within
±2 px). Corners come from cv2.goodFeaturesToTrack on frame 0; a corner visible at its click in
fewer than 60 % of the frames is on something that moves (a pedestrian) and is left out, since
the fixed-camera truth does not hold for it. Per pair: right (visible and measured within 2 px,
or hidden and not measured), point-frames measured more than 2 px off (on something else), the
worst such distance, and visible point-frames not measured.
"""

from __future__ import annotations

import argparse
import itertools
import os
import sys
from typing import Dict, List

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests", "python"))  # the tests' references
import occlusion as oc  # noqa: E402

CONES = oc.VTEST_ALL_CONES


def pair_name(c: np.ndarray) -> str:
    return f"({c[0, 0]:.0f},{c[0, 1]:.0f})-({c[1, 0]:.0f},{c[1, 1]:.0f})"


def row(name: str, frames: List[np.ndarray], clicks: np.ndarray) -> Dict[str, Dict[str, float]]:
    vis = oc.visible(frames, clicks)
    r = oc.fixed_camera_figures(oc.relalt_track(frames, clicks), clicks, vis)
    lk = oc.fixed_camera_figures(oc.lk_track(frames, clicks), clicks, vis)
    print(f"{name:<28} {100 * r['visible']:>5.1f}% | {100 * r['right']:>6.1f}% {r['elsewhere']:>5d} "
          f"{r['worst_px']:>6.1f} {r['lost_visible']:>5d} | {100 * lk['right']:>6.1f}% {lk['elsewhere']:>5d}",
          flush=True)
    return {"relalt": r, "lk": lk}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--pairs", type=int, default=12, help="pairs of static corners (beside the 6 cone pairs)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--clicks", nargs="*", default=[], metavar="X1,Y1,X2,Y2",
                   help="further pairs of static points (frame-0 pixels)")
    p.add_argument("--video", choices=["vtest.avi", "tree.avi"], default="vtest.avi",
                   help="opencv-doc's footage (tree.avi: no cones, corners 20 px apart)")
    a = p.parse_args()
    vtest = a.video == "vtest.avi"
    frames = oc.vtest_frames() if vtest else oc.tree_frames()
    g, moving = oc.static_corners(frames, 30 if vtest else 20)
    print(f"{len(g)} static corners, {len(moving)} left out as moving: "
          + ", ".join(f"({x:.0f}, {y:.0f})" for x, y in moving))
    print(f"{'pair (frame-0 pixels)':<28} {'vis':>6} | relalt: {'right':>6} {'off':>5} {'worst':>6} "
          f"{'lost':>5} | LK: {'right':>6} {'off':>5}")
    rows = []
    for i, j in itertools.combinations(range(len(CONES)) if vtest else [], 2):
        c = CONES[[i, j]]
        rows.append(row(f"cones {i + 1}-{j + 1}", frames, c))
    rng = np.random.default_rng(a.seed)
    for _ in range(a.pairs):
        i, j = rng.choice(len(g), 2, replace=False)
        rows.append(row(pair_name(g[[i, j]]), frames, g[[i, j]]))
    for text in a.clicks:
        c = np.array([float(v) for v in text.split(",")]).reshape(2, 2)
        rows.append(row(pair_name(c), frames, c))
    for m in ("relalt", "lk"):
        right = np.mean([r[m]["right"] for r in rows])
        off = sum(r[m]["elsewhere"] for r in rows)
        bad = sum(r[m]["elsewhere"] > 0 for r in rows)
        print(f"{m:<7} mean right {100 * right:.1f} %, {off} point-frames measured > 2 px off, in {bad} of {len(rows)} pairs")


if __name__ == "__main__":
    main()
