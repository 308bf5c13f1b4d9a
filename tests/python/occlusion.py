"""Occlusion footage no one here made, with references built without relalt's tracker:

- opencv-doc ``vtest.avi`` (fixed camera over a plaza, 795 frames at 768x576): two traffic cones
  that pedestrians walk in front of. The camera does not move, so each cone's true position is
  its click in every frame; whether it is visible is decided by matching its first-frame patch
  (21x21, cv2.matchTemplate, TM_CCOEFF_NORMED) within ±2 px in each frame: visible where the
  peak reaches 0.8 (~91 % of the frames for both cones).

A plain module, imported by tests/python/test_occlusion.py (pytest pythonpath).
"""

from __future__ import annotations

import math
import os
from typing import Dict, List, Sequence, Tuple

import cv2
import numpy as np

import relalt

OPENCV_DATA = os.environ.get("RELALT_OPENCV_DATA_DIR", "/usr/share/doc/opencv-doc/examples/data")
VISP = os.environ.get("RELALT_VISP_DATA_DIR", "/usr/share/visp-images-data/ViSP-images")

#: The two leftmost traffic cones' centres in vtest.avi's frame 0 (centroids of their orange
#: pixels, hue 5–25, saturation and value > 150, rounded to the pixel).
VTEST_CONES = np.array([[42.0, 183.0], [169.0, 196.0]])
#: All four traffic cones in frame 0: VTEST_CONES, then the two on the right (centroids of the
#: orange pixels, as above, within 15 px across and 20 px up and down of each: a red disc splits
#: their orange; rounded to the pixel).
VTEST_ALL_CONES = np.array([[42.0, 183.0], [169.0, 196.0], [298.0, 199.0], [445.0, 195.0]])
#: A cone counts as visible where its first-frame patch matches at least this well.
VISIBLE_NCC = 0.8
#: px: a measured point farther than this from its cone is on something else.
RIGHT_PX = 2.0


def _need(path: str, package: str) -> str:
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path} is missing: install the Debian package {package}")
    return path


def video_frames(name: str, at_least: int) -> List[np.ndarray]:
    """The grey frames of opencv-doc's examples/data/<name> (at least `at_least` of them)."""
    cap = cv2.VideoCapture(_need(os.path.join(OPENCV_DATA, name), "opencv-doc"))
    frames = []
    while True:
        ok, f = cap.read()
        if not ok:
            break
        frames.append(cv2.cvtColor(f, cv2.COLOR_BGR2GRAY))
    cap.release()
    if len(frames) < at_least:
        raise RuntimeError(f"{name}: only {len(frames)} frames decoded")
    return frames


def vtest_frames() -> List[np.ndarray]:
    return video_frames("vtest.avi", 700)


def tree_frames() -> List[np.ndarray]:
    """opencv-doc ``tree.avi`` (68 frames at 320x240): a fixed camera looking through a window at
    a tree; the leaves move in the wind, the light changes, and a hand comes in front of the
    right half in the last frames."""
    return video_frames("tree.avi", 60)


def static_corners(frames: Sequence[np.ndarray], distance: int, fraction: float = 0.6) -> Tuple[np.ndarray, np.ndarray]:
    """cv2.goodFeaturesToTrack's corners of frame 0 (up to 60, quality 0.05, `distance` px apart,
    20 px from the border), rounded: those visible at their click (`visible`) in at least
    `fraction` of the frames, and the others (on something that moves, or hidden most of the
    time), for which a fixed camera's truth does not hold."""
    g = cv2.goodFeaturesToTrack(frames[0], 60, 0.05, distance).reshape(-1, 2)
    h, w = frames[0].shape
    g = np.round(g[(g[:, 0] >= 20) & (g[:, 0] < w - 20) & (g[:, 1] >= 20) & (g[:, 1] < h - 20)])
    static = visible(frames, g).mean(axis=0) >= fraction
    return g[static], g[~static]


def visible(frames: Sequence[np.ndarray], clicks: np.ndarray, half: int = 10, slack: int = 2) -> np.ndarray:
    """(N, P) bool: the click's first-frame patch matches frame k within ±slack px (≥ VISIBLE_NCC)."""
    out = np.zeros((len(frames), len(clicks)), bool)
    for j, (x, y) in enumerate(np.round(clicks).astype(int)):
        t = frames[0][y - half:y + half + 1, x - half:x + half + 1]
        r = half + slack
        for k, f in enumerate(frames):
            out[k, j] = cv2.matchTemplate(f[y - r:y + r + 1, x - r:x + r + 1], t, cv2.TM_CCOEFF_NORMED).max() >= VISIBLE_NCC
    return out


def relalt_track(frames: Sequence[np.ndarray], clicks: np.ndarray, **options) -> np.ndarray:
    """relalt.Tracker from the clicks: (N, 2, 2), NaN where a point is not measured (lost)."""
    t = relalt.Tracker(**options)
    r = t.init(frames[0], clicks)
    if r.status != relalt.TrackStatus.ok:
        raise RuntimeError(f"init: {r.status}")
    out = np.full((len(frames), 2, 2), math.nan)
    out[0] = r.points
    for k in range(1, len(frames)):
        r = t.update(frames[k])
        for i in range(2):
            if r.states[i] != relalt.PointState.lost:
                out[k, i] = r.points[i]
    return out


def lk_track(frames: Sequence[np.ndarray], clicks: np.ndarray) -> np.ndarray:
    """Plain full-frame cv2.calcOpticalFlowPyrLK (winSize 21, maxLevel 3) from the clicks, each
    point on its own: NaN from the frame its status says lost (it has no re-acquisition)."""
    out = np.full((len(frames), 2, 2), math.nan)
    out[0] = clicks
    p = np.asarray(clicks, np.float32).reshape(-1, 1, 2)
    alive = np.ones(2, bool)
    for k in range(1, len(frames)):
        q, st, _ = cv2.calcOpticalFlowPyrLK(frames[k - 1], frames[k], p, None, winSize=(21, 21), maxLevel=3)
        alive &= st.ravel() == 1
        p = q
        out[k][alive] = q.reshape(2, 2)[alive]
    return out


def fixed_camera_figures(track: np.ndarray, truth: np.ndarray, vis: np.ndarray) -> Dict[str, float]:
    """Point-frames of a fixed camera (truth: the same pixel in every frame). right: visible and
    measured within RIGHT_PX, or not visible and not measured; elsewhere: measured farther than
    RIGHT_PX (on another object); hidden_measured: measured while not visible (within RIGHT_PX:
    held through the occluder)."""
    measured = np.isfinite(track[..., 0])
    d = np.linalg.norm(track - truth[None], axis=2)
    near = measured & (d <= RIGHT_PX)
    right = np.where(vis, near, ~measured)
    return {"right": float(right.mean()), "visible": float(vis.mean()),
            "elsewhere": int(np.sum(measured & (d > RIGHT_PX))),
            "hidden_measured": int(np.sum(measured & ~vis)),
            "lost_visible": int(np.sum(~measured & vis)),
            "worst_px": float(np.nanmax(np.where(measured, d, np.nan)))}

