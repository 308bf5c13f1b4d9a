"""ViSP's rendered castle (visp-images-data, ``mbt-depth/Castle-simu``): 40 frames, 640×480,
rendered by ViSP with the camera pose of every frame published (``CameraPose/Camera_NNN.txt``,
cMo: object → camera) and the intrinsics in ``Config/chateau.xml``. The camera circles the
model and closes in (0.5 → 0.15 m), so the tower's front face, seen almost frontally in the
first frame, is strongly foreshortened in the last, and the image moves up to 18 px a frame.

The points: the four corners of the dark window on the tower's front face, a 2 cm square. Their
reference is made without relalt: cv2.cornerSubPix in every frame (seeded by the front face's
plane from ``chateau_tower.cao`` through the published poses), triangulated from all 40 frames
with those poses (linear least squares), and projected back with cv2.projectPoints. That
reprojects onto the corners found in each frame within 0.14 px (median, 0.12–0.17 px per corner;
0.53 px at most): the render's own consistency, the floor of any figure here. The first frame's
reference, where a tracker starts, is 0.08–0.17 px from the corner found there.

A plain module beside the tests (`import castle`), used by tests/python/test_tracker_perspective.py
and bench/tracker_castle.py.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Dict, List, Tuple

import cv2
import numpy as np

import realdata as rd

CASTLE_DIR = "mbt-depth/Castle-simu"
FRAMES = 40
#: The window's corners in the first frame (approximate pixels; cornerSubPix refines them).
WINDOW_FIRST = {"top-left": (349.7, 196.5), "top-right": (377.3, 196.5),
                "bottom-left": (349.4, 222.5), "bottom-right": (376.4, 222.5)}
#: Every pair of the four corners: the square's sides and both diagonals.
PAIRS = [(a, b) for i, a in enumerate(WINDOW_FIRST) for b in list(WINDOW_FIRST)[i + 1:]]
_SUBPIX = ((5, 5), (-1, -1), (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 50, 1e-4))


@dataclass
class Castle:
    images: List[np.ndarray]
    K: np.ndarray
    reference: Dict[str, np.ndarray]   # corner → (40, 2) px: the triangulated corner projected
    found: Dict[str, np.ndarray]       # corner → (40, 2) px: cornerSubPix in each frame
    reprojection: np.ndarray           # (4, 40) px: |reference − found|


def _pose(folder: str, i: int) -> np.ndarray:
    return np.loadtxt(os.path.join(folder, "CameraPose", f"Camera_{i:03d}.txt"))


def _project(X: np.ndarray, T: np.ndarray, K: np.ndarray) -> np.ndarray:
    uv, _ = cv2.projectPoints(X.reshape(-1, 3), cv2.Rodrigues(T[:3, :3])[0], T[:3, 3], K, None)
    return uv.reshape(-1, 2)


def _subpix(img: np.ndarray, uv: np.ndarray) -> np.ndarray:
    return cv2.cornerSubPix(img, np.float32(uv).reshape(-1, 1, 2).copy(), *_SUBPIX).reshape(-1, 2).astype(float)


def _triangulate(uvs: np.ndarray, Ps: List[np.ndarray]) -> np.ndarray:
    A = []
    for (u, v), P in zip(uvs, Ps):
        A += [u * P[2] - P[0], v * P[2] - P[1]]
    X = np.linalg.svd(np.array(A))[2][-1]
    return X[:3] / X[3]


def load() -> Castle:
    folder = rd.data_path(rd.VISP, CASTLE_DIR, rd.VISP_PACKAGE)
    images = [rd.read_grey(os.path.join(folder, "Images", f"Image_{i:04d}.pgm")) for i in range(1, FRAMES + 1)]
    K = rd.read_visp_camera(os.path.join(folder, "Config", "chateau.xml"))
    poses = [_pose(folder, i) for i in range(1, FRAMES + 1)]
    Ps = [K @ T[:3, :] for T in poses]
    # The front face's plane (z of its four corners in the model), in object coordinates.
    tower = rd.read_cao_points(os.path.join(folder, "Models", "chateau_parts", "chateau_tower.cao"))
    z_front = float(np.mean(tower[:4, 2]))
    T0 = poses[0]
    R0, t0 = T0[:3, :3], T0[:3, 3]
    centre0 = -R0.T @ t0
    reference, found, reproj = {}, {}, []
    for name, uv0 in WINDOW_FIRST.items():
        first = _subpix(images[0], np.array(uv0))[0]
        ray = R0.T @ (np.linalg.inv(K) @ np.array([first[0], first[1], 1.0]))
        X0 = centre0 + (z_front - centre0[2]) / ray[2] * ray
        f = np.array([_subpix(img, _project(X0, T, K))[0] for img, T in zip(images, poses)])
        X = _triangulate(f, Ps)
        ref = np.array([_project(X, T, K)[0] for T in poses])
        reference[name], found[name] = ref, f
        reproj.append(np.linalg.norm(ref - f, axis=1))
    return Castle(images, K, reference, found, np.array(reproj))


def pair_reference(c: Castle, pair: Tuple[str, str]) -> np.ndarray:
    """(40, 2, 2): the pair's reference pixels per frame."""
    return np.stack([c.reference[pair[0]], c.reference[pair[1]]], axis=1)
