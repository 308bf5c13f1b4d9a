#!/usr/bin/env python3
"""h from a square marker's corners: relalt vs PnP, against marker size and attitude noise.

Methods, all on the same detected corners (relalt.detect_markers, default refinement):
  shape     relalt.estimate_shape on the four corners (a square of side s), pixel σ PIXEL_SIGMA
            per coordinate and attitude_cov = σ_att² I (the σ the attitude was perturbed by)
  shape_ls  the same without a noise model: plain least squares over the six distances (the figure first quoted for it)
  ippe      cv2.solvePnP(SOLVEPNP_IPPE_SQUARE): h = the camera centre's distance to the marker plane
  iterative cv2.solvePnP(SOLVEPNP_ITERATIVE), h likewise
  two       relalt.estimate on corners 0 and 1 (one side), the same attitude
PnP uses no attitude; shape and two get the true attitude rotated by a seeded δθ ~ N(0, σ² I)
(NED axes, uncertainty.hpp's convention), σ in ATTITUDE_SIGMAS_DEG.

Rendered frames: an apriltag_36h11 marker (relalt.marker_bitmap) with a white quiet zone on a
real aerial photo (opencv-doc aero1.jpg) as the ground, seen by a 640x480 pinhole camera at
seeded poses (half near nadir, half oblique), rendered by cv2.warpPerspective 4x supersampled and
box-filtered down, blur σ 0.8 px, noise σ 2 grey levels. The truth (corners, h) is exact: the
homography of the rendered texture. The detections do not depend on σ_att, so each frame is
rendered and detected once and every σ_att reuses them.

Real photo: ViSP's AprilTag/AprilTag.pgm (12 tags of 53 mm, published poses), h vs the published
pose's height above each tag's plane; attitude = the published rotation (+ the same σ sweep).

    python bench/marker_comparison.py            # the full tables (about a minute)
    python bench/marker_comparison.py --quick    # a seconds-long smoke run (tests/python/test_marker_comparison.py)
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple

import cv2
import numpy as np

import relalt

VISP = os.environ.get("RELALT_VISP_DATA_DIR", "/usr/share/visp-images-data/ViSP-images")
OPENCV_DATA = os.environ.get("RELALT_OPENCV_DATA_DIR", "/usr/share/doc/opencv-doc/examples/data")

METHODS = ("shape", "shape_ls", "ippe", "iterative", "two")
SIZES_PX = (10, 20, 50, 100, 200)
ATTITUDE_SIGMAS_DEG = (0.0, 0.2, 0.5, 1.0, 2.0)
#: Per-coordinate corner σ given to estimate_shape: the detector's measured error on rendered
#: markers (docs/markers.md: 0.09 px mean, 0.36 px max corner distance).
PIXEL_SIGMA = 0.15
DICTIONARY, MARKER_ID = "apriltag_36h11", 7
#: attitude errors drawn per frame and σ (the estimators cost µs, a frame ~0.1 s to make)
ATTITUDE_DRAWS = 10
SIDE = 0.5  # [m]; h scales with it, the relative errors do not
W, H, F = 640, 480, 600.0
CAMERA = relalt.Intrinsics(F, F, (W - 1) / 2, (H - 1) / 2)
SS = 4  # supersampling factor

# ViSP's AprilTag photo: intrinsics from ViSP's testAprilTag.cpp (as docs/markers.md), tag side.
PHOTO_K = relalt.Intrinsics(615.1674805, 615.1675415, 312.1889954, 243.4373779)
PHOTO_SIDE = 0.053
PHOTO_SOURCES = ("relalt", "cv2", "published")  # where the corners come from (photo_corners)


# ---- geometry shared by the methods --------------------------------------------------------------

def square_points(side: float) -> np.ndarray:
    """The corners in OpenCV's order (top-left, top-right, bottom-right, bottom-left of the print)
    in the marker's plane, y up: IPPE_SQUARE's required layout; estimate_shape only uses the distances."""
    return 0.5 * side * np.array([[-1.0, 1.0], [1.0, 1.0], [1.0, -1.0], [-1.0, -1.0]])


def rotation_vector(theta: np.ndarray) -> np.ndarray:
    return cv2.Rodrigues(np.asarray(theta, float).reshape(3, 1))[0]


def perturbed(C_cv: np.ndarray, sigma_rad: float, rng: np.random.Generator) -> np.ndarray:
    """The attitude given to relalt: the truth rotated by δθ ~ N(0, σ² I) in NED axes
    (C_cv_true = C_cv · Exp(−[δθ]×), uncertainty.hpp)."""
    return C_cv @ rotation_vector(rng.normal(0.0, sigma_rad, 3))


def pnp_height(corners: np.ndarray, K: relalt.Intrinsics, side: float, flag: int) -> float:
    """The camera centre's distance to the marker plane from cv2.solvePnP: |n_c · t|, n_c = R e3."""
    obj = np.c_[square_points(side), np.zeros(4)]
    ok, rvec, tvec = cv2.solvePnP(obj, corners.reshape(4, 1, 2), K.camera_matrix, np.zeros(5), flags=flag)
    if not ok:
        return math.nan
    return abs(float(rotation_vector(rvec)[:, 2] @ tvec.reshape(3)))


def heights(corners: np.ndarray, K: relalt.Intrinsics, C_cv: np.ndarray, side: float,
            sigma_rad: float) -> Dict[str, float]:
    """h of every method from one frame's four corners; NaN where a method fails."""
    out = {"ippe": pnp_height(corners, K, side, cv2.SOLVEPNP_IPPE_SQUARE),
           "iterative": pnp_height(corners, K, side, cv2.SOLVEPNP_ITERATIVE)}
    for name, noise in (("shape", dict(pixel_sigma=PIXEL_SIGMA, attitude_cov=np.eye(3) * sigma_rad ** 2)),
                        ("shape_ls", {})):
        try:
            out[name] = relalt.estimate_shape(corners, K, C_cv, square_points(side), **noise).altitude
        except relalt.GeometryError:
            out[name] = math.nan
    try:
        out["two"] = relalt.estimate(corners[:2], K, C_cv, side).altitude
    except relalt.GeometryError:
        out["two"] = math.nan
    return out


# ---- rendered frames -------------------------------------------------------------------------------

@dataclass
class Frame:
    image: np.ndarray    # the window of the 640x480 frame around the marker (1.0 side + 16 px margin)
    offset: np.ndarray   # the window's top-left pixel in the frame
    corners: np.ndarray  # (4, 2) exact, frame pixels, OpenCV's order
    C_cv: np.ndarray
    h: float


def ground_texture(photo: str = "aero1.jpg") -> Tuple[np.ndarray, np.ndarray, float, np.ndarray]:
    """The ground, an opencv-doc photo (aero1.jpg; grey, 1024 px square, mirrored beyond), and a
    patch: the marker on a one-cell white quiet zone, pasted over it at the centre. Two images so
    that the ground can repeat without repeating the marker. Returns (ground, patch, metres per
    pixel of the patch, the marker's corners in patch pixels)."""
    path = os.path.join(OPENCV_DATA, photo)
    photo = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    if photo is None:
        raise FileNotFoundError(f"{path} is missing: install the Debian package opencv-doc")
    bits = relalt.marker_bitmap(DICTIONARY, MARKER_ID)
    cell = 16
    n = bits.shape[0] * cell
    ground = cv2.resize(photo, (1024, 1024), interpolation=cv2.INTER_AREA)
    patch = np.full((n + 2 * cell,) * 2, 235, np.uint8)  # quiet zone (white as paper, not 255)
    patch[cell:cell + n, cell:cell + n] = np.where(np.kron(bits, np.ones((cell, cell), np.uint8)) > 0, 235, 20)
    a, b = cell - 0.5, cell + n - 0.5  # the black border's outer edge, pixel centres at integers
    return ground, patch, SIDE / n, np.array([[a, a], [b, a], [b, b], [a, b]])


def texture_to_ground(m_per_px: float, size: int) -> np.ndarray:
    """Texture pixel (x, y) of a square texture centred on the origin -> ground (north, east, 1):
    x east, y south, so a nadir camera at heading 0 sees the print as printed (not mirrored)."""
    c = (size - 1) / 2
    return np.array([[0.0, -m_per_px, c * m_per_px], [m_per_px, 0.0, -c * m_per_px], [0.0, 0.0, 1.0]])


def camera_pose(rng: np.random.Generator, nadir: bool) -> np.ndarray:
    """C_cv of a camera whose optical axis is tilted from the vertical by ≤ 5° (nadir) or 30–50°
    (oblique), any heading and any roll about the axis."""
    tilt = math.radians(rng.uniform(0, 5) if nadir else rng.uniform(30, 50))
    az = rng.uniform(0, 2 * math.pi)
    z = np.array([math.sin(tilt) * math.cos(az), math.sin(tilt) * math.sin(az), math.cos(tilt)])  # NED
    x = np.cross(z, rng.normal(size=3))
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z])  # rows: camera axes in NED


def render(ground: np.ndarray, patch: np.ndarray, m_per_px: float, patch_corners: np.ndarray, size_px: float,
           rng: np.random.Generator, nadir: bool) -> Frame:
    """One frame of the marker (mean side ≈ size_px) seen from a seeded pose, and its exact truth."""
    K = CAMERA.camera_matrix
    C_cv = camera_pose(rng, nadir)
    # the marker's centre on a ray through a random pixel near the image centre
    uv0 = np.array([CAMERA.cx, CAMERA.cy]) + rng.uniform(-0.25, 0.25, 2) * (W - 2.5 * size_px, H - 2.5 * size_px)
    ray = C_cv.T @ np.linalg.solve(K, np.r_[uv0, 1.0])  # NED
    range_m = F * SIDE / size_px
    for _ in range(4):  # scale the range until the mean projected side is size_px
        p_c = -range_m * ray / np.linalg.norm(ray)
        Hg = K @ np.c_[C_cv[:, 0], C_cv[:, 1], -C_cv @ p_c]  # ground (n, e, 1) -> image
        Hp = Hg @ texture_to_ground(m_per_px, patch.shape[0])
        p = np.c_[patch_corners, np.ones(4)] @ Hp.T
        corners = p[:, :2] / p[:, 2:]
        side = np.linalg.norm(corners - np.roll(corners, -1, axis=0), axis=1).mean()
        range_m *= side / size_px
    # only the window that detect_near() searches is rendered (the rest of the frame is not used)
    lo = np.maximum(np.floor(corners.min(0) - side - 16), 0).astype(int)
    hi = np.minimum(np.ceil(corners.max(0) + side + 16), [W, H]).astype(int)
    w, h = hi - lo
    up = np.array([[SS, 0, (SS - 1) / 2 - SS * lo[0]], [0, SS, (SS - 1) / 2 - SS * lo[1]], [0, 0, 1.0]])
    # the ground photo at ~1.5 image px per texture px whatever the range: clutter at the marker's
    # scale, and few mirrorings (warpPerspective's border loop costs grow with them)
    ground_m_per_px = 1.5 * SIDE / size_px
    big = cv2.warpPerspective(ground, up @ Hg @ texture_to_ground(ground_m_per_px, ground.shape[0]), (SS * w, SS * h),
                              flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT_101)
    cv2.warpPerspective(patch, up @ Hp, (SS * w, SS * h), dst=big, flags=cv2.INTER_LINEAR,
                        borderMode=cv2.BORDER_TRANSPARENT)
    img = cv2.resize(big, (w, h), interpolation=cv2.INTER_AREA).astype(np.float32)
    img = cv2.GaussianBlur(img, (0, 0), 0.8) + rng.normal(0.0, 2.0, img.shape).astype(np.float32)
    return Frame(np.clip(img + 0.5, 0, 255).astype(np.uint8), lo, corners, C_cv, float(-p_c[2]))


def detect_near(f: Frame) -> Optional[np.ndarray]:
    """The marker's corners found by relalt.detect_markers (default refinement) in the window, as
    the pipeline re-detects around the tracked corners, in frame pixels; None if not found."""
    c = relalt.detect_markers(f.image, DICTIONARY).find(MARKER_ID)
    return None if c is None else c + f.offset


@dataclass
class Cell:
    """Relative errors |Δh|/h of one method over the frames of one (size, σ) cell."""
    errors: List[float] = field(default_factory=list)

    def median(self) -> float:
        return float(np.median(self.errors)) if self.errors else math.nan

    def p95(self) -> float:
        return float(np.percentile(self.errors, 95)) if self.errors else math.nan


@dataclass
class Rendered:
    found: Dict[int, float]                       # size -> fraction of frames with the marker found
    corner_err: Dict[int, float]                  # size -> mean corner error [px] of the found ones
    cells: Dict[Tuple[int, float, str], Cell]     # (size, σ deg, method)
    frames: int


def rendered_study(poses: int, seed: int = 11) -> Rendered:
    rng = np.random.default_rng(seed)
    scene = ground_texture()
    found, corner_err, cells = {}, {}, {}
    for size in SIZES_PX:
        hits, errs = 0, []
        for k in range(poses):
            f = render(*scene, size, rng, nadir=k % 2 == 0)
            corners = detect_near(f)
            for s_deg in ATTITUDE_SIGMAS_DEG:
                if corners is None:
                    continue
                for _ in range(ATTITUDE_DRAWS):  # at σ 0 too: every cell weighs the frames alike
                    C = perturbed(f.C_cv, math.radians(s_deg), rng)
                    hs = heights(corners, CAMERA, C, SIDE, math.radians(s_deg))
                    for m in METHODS:  # a method that fails on a found marker counts as infinitely wrong
                        e = abs(hs[m] - f.h) / f.h
                        cells.setdefault((size, s_deg, m), Cell()).errors.append(e if math.isfinite(e) else math.inf)
            if corners is not None:
                hits += 1
                errs.append(np.linalg.norm(corners - f.corners, axis=1).mean())
        found[size] = hits / poses
        corner_err[size] = float(np.mean(errs)) if errs else math.nan
    return Rendered(found, corner_err, cells, poses)


def crossover(r: Rendered, s_deg: float, a: str = "shape", b: str = "ippe") -> str:
    """Where b's median becomes better than a's along the sizes, in words."""
    wins = [r.cells[(s, s_deg, b)].median() < r.cells[(s, s_deg, a)].median()
            if (s, s_deg, a) in r.cells else None for s in SIZES_PX]
    known = [(s, w) for s, w in zip(SIZES_PX, wins) if w is not None]
    if all(not w for _, w in known):
        return f"{a} at every size"
    if all(w for _, w in known):
        return f"{b} at every size"
    first = next(i for i, (_, w) in enumerate(known) if w)
    if all(w for _, w in known[first:]):
        return f"{a} below {known[first][0]} px, {b} from {known[first][0]} px"
    return "mixed: " + ", ".join(f"{s} px {b if w else a}" for s, w in known)


# ---- the real photo ----------------------------------------------------------------------------------

def published_poses() -> Dict[int, Tuple[np.ndarray, np.ndarray]]:
    """ground_truth_pose.txt: "36h11_id:_8" then "tx ty tz θux θuy θuz" (ViSP's c_M_o, θu = a rotation vector)."""
    path = os.path.join(VISP, "AprilTag/ground_truth_pose.txt")
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path} is missing: install the Debian package visp-images-data")
    with open(path) as fh:
        lines = [s for s in fh.read().split("\n") if s.strip()]
    out = {}
    for i in range(0, len(lines), 2):
        v = np.array([float(x) for x in lines[i + 1].split()])
        out[int(lines[i].rsplit("_", 1)[1])] = (rotation_vector(v[3:]), v[:3])
    return out


def tag_attitude(R_co: np.ndarray, t_co: np.ndarray) -> Tuple[np.ndarray, float]:
    """C_cv of a NED-like frame on the tag's plane (z the normal pointing away from the camera) and
    the camera's height above the plane, |n·t|."""
    z_c = R_co[:, 2]
    flip = np.diag([1.0, -1.0, -1.0]) if z_c @ t_co < 0 else np.eye(3)  # z must point away from the camera
    return R_co @ flip, abs(float(z_c @ t_co))


def photo_corners(source: str, img: np.ndarray) -> Dict[int, np.ndarray]:
    """The tags' corners by: relalt.detect_markers's default (OpenCV's pixel convention); cv2.aruco
    with CORNER_REFINE_APRILTAG as OpenCV gives them (AprilTag's convention, pixel centres at +0.5:
    docs/markers.md; the figures first quoted for it); or the published ones (ground_truth_detection.txt, rows
    "v u", AprilTag's corner order), as published: in AprilTag's convention, like the published
    poses, which were computed from them (see docs/marker-comparison.md)."""
    if source == "published":
        with open(os.path.join(VISP, "AprilTag/ground_truth_detection.txt")) as fh:
            lines = [s for s in fh.read().split("\n") if s.strip()]
        out = {}
        for i in range(0, len(lines), 5):
            uv = np.array([[float(x) for x in lines[i + 1 + k].split()][::-1] for k in range(4)])
            out[int(lines[i].rsplit("_", 1)[1])] = uv[[(1 - k) % 4 for k in range(4)]]
        return out
    if source == "relalt":
        d = relalt.detect_markers(img, DICTIONARY)
        return {int(i): d.find(int(i)) for i in d.ids}
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_APRILTAG
    det = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11), params)
    corners, ids, _ = det.detectMarkers(img)
    return {int(i): c.reshape(4, 2).astype(float) for i, c in zip(ids.ravel(), corners)}


def photo_study(draws: int, seed: int = 12) -> Dict[Tuple[str, float, str], np.ndarray]:
    """(corner source, σ deg, method) -> relative errors over tags (× draws when σ > 0)."""
    path = os.path.join(VISP, "AprilTag/AprilTag.pgm")
    img = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    if img is None:
        raise FileNotFoundError(f"{path} is missing: install the Debian package visp-images-data")
    poses = published_poses()
    rng = np.random.default_rng(seed)
    out: Dict[Tuple[str, float, str], list] = {}
    for source in PHOTO_SOURCES:
        corners = photo_corners(source, img)
        for s_deg in ATTITUDE_SIGMAS_DEG:
            for tag, (R, t) in sorted(poses.items()):
                if tag not in corners:
                    raise RuntimeError(f"{source}: tag {tag} of the photo was not found")
                C_true, h = tag_attitude(R, t)
                for _ in range(draws):  # at σ 0 too (the same numbers), so every row weighs the tags alike
                    hs = heights(corners[tag], PHOTO_K, perturbed(C_true, math.radians(s_deg), rng), PHOTO_SIDE,
                                 math.radians(s_deg))
                    for m in METHODS:
                        out.setdefault((source, s_deg, m), []).append(abs(hs[m] - h) / h)
    return {k: np.array(v) for k, v in out.items()}


# ---- tables ------------------------------------------------------------------------------------------

def pct(x: float) -> str:
    return "—" if not math.isfinite(x) else (f"{100 * x:.2f}" if x < 1 else f"{100 * x:.0f}")


def print_rendered(r: Rendered) -> None:
    print(f"\nRendered frames: {r.frames} seeded poses per size (half nadir ≤ 5°, half oblique 30–50°), "
          f"{W}x{H}, f {F:.0f} px; |Δh|/h in %, median / 95th percentile")
    print("| size px | found | corner err px | σ att ° | " + " | ".join(METHODS) + " |")
    print("|---|---|---|---|" + "---|" * len(METHODS))
    for s in SIZES_PX:
        for s_deg in ATTITUDE_SIGMAS_DEG:
            row = [f"{r.cells[(s, s_deg, m)].median() * 100:.3g} / {r.cells[(s, s_deg, m)].p95() * 100:.3g}"
                   if (s, s_deg, m) in r.cells else "—" for m in METHODS]
            head = f"| {s} | {r.found[s]:.2f} | {r.corner_err[s]:.3f} |" if s_deg == 0 else "| | | |"
            print(f"{head} {s_deg:g} | " + " | ".join(row) + " |")
    print("\nWhere each method wins (median |Δh|/h, estimate_shape vs IPPE_SQUARE):")
    for s_deg in ATTITUDE_SIGMAS_DEG:
        print(f"  σ att {s_deg:g}°: {crossover(r, s_deg)}")


def print_photo(p: Dict[Tuple[str, float, str], np.ndarray]) -> None:
    print(f"\nReal photo (ViSP AprilTag.pgm, 12 tags of {PHOTO_SIDE * 1000:.0f} mm): |Δh|/h in %, median / max "
          "over the tags × attitude draws")
    print("| corners | σ att ° | " + " | ".join(METHODS) + " |")
    print("|---|---|" + "---|" * len(METHODS))
    names = {"relalt": "relalt default", "cv2": "cv2 APRILTAG (+0.5)", "published": "published (+0.5)"}
    for source in PHOTO_SOURCES:
        for s_deg in ATTITUDE_SIGMAS_DEG:
            e = [p[(source, s_deg, m)] for m in METHODS]
            print(f"| {names[source]} | {s_deg:g} | " + " | ".join(
                f"{100 * np.median(x):.3f} / {100 * x.max():.3f}" for x in e) + " |")


def main(argv: Optional[Sequence[str]] = None) -> Tuple[Rendered, Dict[Tuple[str, float, str], np.ndarray]]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="a seconds-long smoke run (few poses and draws)")
    ap.add_argument("--poses", type=int, default=None, help="rendered poses per size (default 100, quick 6)")
    args = ap.parse_args(argv)
    poses = args.poses or (6 if args.quick else 100)
    if poses < 2:
        ap.error("--poses must be >= 2 (one nadir and one oblique)")
    t0 = time.perf_counter()
    r = rendered_study(poses)
    print_rendered(r)
    p = photo_study(draws=5 if args.quick else 50)
    print_photo(p)
    print(f"\n{time.perf_counter() - t0:.1f} s; relalt {relalt.__version__}, OpenCV (cv2) {cv2.__version__}; "
          f"pixel σ given to estimate_shape {PIXEL_SIGMA} px")
    return r, p


if __name__ == "__main__":
    main()
    sys.exit(0)
