"""Renders of the two dark squares on a real photograph (realdata.floor_texture: aero1.jpg, an A4
sheet, two 40 mm squares), rendered with cv2 only (not relalt.sim), with the exact projection of
every square corner as the truth:

- `still(k)`: one frame per seed, an independent random pose (for init()'s corner refinement);
- `sequence(n)`: a hand-held flight, 640x480: height 1.0–1.6 m, roll/pitch within ±4.6°, yaw
  within ±23° of its mean, a 5 px motion blur every 7th frame, exposure ±12 %, noise σ 3 grey
  levels, JPEG quality 80; telemetry with the true attitude.

A plain module beside the tests (`import squares_render`), used by tests/python/test_pixel_sigma.py,
bench/pixel_sigma_coverage.py and bench/corner_refusal.py.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import List, Optional

import cv2
import numpy as np

import realdata as rd

SIZE = rd.PAPER_SIZE
K = rd.PAPER_K
FPS = 10.0
NOISE = 3.0
JPEG = 80
BLUR_EVERY = 7
BLUR_PX = 5
#: The 8 corners of the two squares, NED [m] (down = 0): square 1 then square 2, each
#: (north, west), (north, east), (south, east), (south, west).
CORNERS_NED = np.array([[n, e, 0.0] for (n0, n1), (e0, e1) in rd.PAPER_SQUARES
                        for n, e in ((n1, e0), (n1, e1), (n0, e1), (n0, e0))])
#: The target of `sequence`: the two outer north corners, 125 mm apart (realdata.PAPER_POINTS_NED).
TARGET = (0, 5)
LENGTH = float(np.linalg.norm(CORNERS_NED[TARGET[0]] - CORNERS_NED[TARGET[1]]))

_TEX: Optional[np.ndarray] = None


def texture() -> np.ndarray:
    global _TEX
    if _TEX is None:
        _TEX = rd.floor_texture()
    return _TEX


def _camera(euler: np.ndarray) -> np.ndarray:
    return rd.camera_from_euler(euler)


def clean(C_cv: np.ndarray, cam: np.ndarray) -> np.ndarray:
    """The floor seen from (C_cv, cam), as `shot` renders it before blur, exposure, noise and JPEG
    (float)."""
    return cv2.warpPerspective(texture(), rd.floor_homography(C_cv, cam), SIZE, flags=cv2.INTER_LINEAR,
                               borderMode=cv2.BORDER_REPLICATE).astype(np.float64)


def shot(euler: np.ndarray, cam: np.ndarray, rng: np.random.Generator, gain: float, blur: bool) -> np.ndarray:
    """One frame: the floor seen from (euler, cam), blurred (5 px along a random direction) when
    asked, exposure gain, noise, JPEG; returned as decoded."""
    img = clean(_camera(euler), cam)
    if blur:
        a = rng.uniform(0, math.pi)
        k = np.zeros((BLUR_PX, BLUR_PX))
        c = BLUR_PX // 2
        for s in np.linspace(-c, c, 4 * BLUR_PX):  # a centred segment: no shift of the mid-exposure point
            k[int(round(c + s * math.sin(a))), int(round(c + s * math.cos(a)))] += 1
        img = cv2.filter2D(img, -1, k / k.sum(), borderType=cv2.BORDER_REPLICATE)
    img = gain * img + rng.normal(0, NOISE, img.shape)
    ok, jpg = cv2.imencode(".jpg", np.clip(np.round(img), 0, 255).astype(np.uint8), [cv2.IMWRITE_JPEG_QUALITY, JPEG])
    return cv2.imdecode(jpg, cv2.IMREAD_GRAYSCALE)


def still(seed: int) -> tuple:
    """(image, corners (8, 2) px): a random pose (height 1.0–1.6 m, roll/pitch ±4.6°, yaw ±180°),
    no blur."""
    rng = np.random.default_rng(seed)
    euler = np.array([math.radians(rng.uniform(-4.6, 4.6)), math.radians(rng.uniform(-4.6, 4.6)),
                      rng.uniform(-math.pi, math.pi)])
    cam = np.array([rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03), -rng.uniform(1.0, 1.6)])
    img = shot(euler, cam, rng, rng.uniform(0.88, 1.12), False)
    return img, rd.project(K, _camera(euler), cam, CORNERS_NED)


@dataclass
class Sequence:
    folder: str
    telemetry: str
    intrinsics_yaml: str
    images: List[np.ndarray]
    h: np.ndarray          # (N,) true height [m]
    corners: np.ndarray    # (N, 8, 2) exact projections [px]
    C_cv: np.ndarray       # (N, 3, 3)
    camera_ned: np.ndarray  # (N, 3)
    euler: np.ndarray      # (N, 3) true (roll, pitch, yaw) [rad], as in the telemetry
    fps: float = FPS
    length: float = LENGTH

    @property
    def pixels(self) -> np.ndarray:
        """(N, 2, 2): the target's two points."""
        return self.corners[:, list(TARGET)]


def sequence(workdir: str, frames: int = 120, seed: int = 1) -> Sequence:
    """Writes workdir/frames/*.jpg, telemetry.csv (true attitude and position) and camera.yml."""
    rng = np.random.default_rng(seed)
    ph = rng.uniform(0, 2 * math.pi, 8)
    yaw0 = rng.uniform(-math.pi, math.pi)
    folder = os.path.join(workdir, "frames")
    os.makedirs(folder, exist_ok=True)
    images, hs, cs, Cs, cams, eul = [], [], [], [], [], []
    T = frames / FPS
    w = 2 * math.pi
    for k in range(frames):
        t = k / FPS
        e = np.array([math.radians(4.6) * math.sin(w * 0.21 * t + ph[0]),
                      math.radians(4.6) * math.sin(w * 0.16 * t + ph[1]),
                      yaw0 + math.radians(23.0) * math.sin(w * t / T + ph[2])])
        p = np.array([0.04 * math.sin(w * 0.13 * t + ph[3]), 0.04 * math.sin(w * 0.09 * t + ph[4]),
                      -(1.3 + 0.3 * math.sin(w * 0.7 * t / T + ph[5]))])
        gain = 1.0 + 0.12 * math.sin(w * t / (0.5 * T) + ph[6])
        img = shot(e, p, rng, gain, k % BLUR_EVERY == BLUR_EVERY - 1)
        path = os.path.join(folder, f"{k:05d}.png")
        cv2.imwrite(path, img)
        C = _camera(e)
        images.append(img)
        hs.append(-p[2])
        cs.append(rd.project(K, C, p, CORNERS_NED))
        Cs.append(C)
        cams.append(p)
        eul.append(e)
    tel = os.path.join(workdir, "telemetry.csv")
    yml = os.path.join(workdir, "camera.yml")
    rd.write_telemetry_euler(tel, np.arange(frames) / FPS, np.array(eul), np.array(cams))
    rd.write_intrinsics(yml, K, np.zeros(5), SIZE)
    return Sequence(folder, tel, yml, images, np.array(hs), np.array(cs), np.array(Cs), np.array(cams), np.array(eul))
