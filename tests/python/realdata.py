"""Real-footage accuracy harness: `relalt run`, a plain OpenCV LK baseline and the
floor (reference image points through the same formula), each against a reference h derived
without relalt's tracker, on data no one here made.

- ViSP ``cube/`` (80 real frames): the 12 white dots of the top face are found by threshold and
  grey moments (not by relalt), the camera is calibrated on them (cv2.calibrateCamera) and each
  frame's pose comes from cv2.solvePnP on all 12: attitude, position and the reference h.
- ViSP ``mbt/cube`` frame 0: the published intrinsics and pose; h of one face's edge.
- The paper's experiment, rendered here with cv2 only (not relalt.sim): a real aerial photo as
  the floor, cv2.warpPerspective with the exact homography, motion blur, noise, exposure drift,
  JPEG.

A plain module beside the tests (`import realdata`: pytest's pythonpath, pyproject.toml), used by
tests/python/test_real_footage.py and scripts/real_footage.py.
"""

from __future__ import annotations

import contextlib
import csv
import io
import itertools
import math
import os
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence, Tuple

import cv2
import numpy as np

import relalt
from relalt import cli

VISP_PACKAGE = "visp-images-data"
OPENCV_DOC_PACKAGE = "opencv-doc"
VISP = os.environ.get("RELALT_VISP_DATA_DIR", "/usr/share/visp-images-data/ViSP-images")
OPENCV_DATA = os.environ.get("RELALT_OPENCV_DATA_DIR", "/usr/share/doc/opencv-doc/examples/data")

#: C_cb of a fixed camera looking straight down from a level body: `relalt run`'s default gimbal
#: (azimuth 0, elevation π/2) with the default mount (docs/design.md, Conventions): image x = body y (east at
#: yaw 0), image y = −body x, optical axis = body z.
C_CB_NADIR = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])


def data_path(root: str, rel: str, package: str) -> str:
    """root/rel, or FileNotFoundError naming the Debian package that provides it."""
    p = os.path.join(root, rel)
    if not os.path.exists(p):
        raise FileNotFoundError(f"{p} is missing: install the Debian package {package} "
                                f"(apt-get install {package}; scripts/setup.sh lists it)")
    return p


def read_grey(path: str) -> np.ndarray:
    img = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    if img is None:
        raise FileNotFoundError(f"cannot read image {path}")
    return img


# ---- frames and files relalt run reads ----------------------------------------------------------

def plane_frame(R_co: np.ndarray, t_co: np.ndarray, origin_o: Sequence[float], normal_o: Sequence[float],
                x_o: Sequence[float]) -> Tuple[np.ndarray, np.ndarray, float]:
    """A NED-like frame v on a plane seen by a camera with pose x_c = R_co x_o + t_co: origin on
    the plane, z along the normal pointing away from the camera ("down", into the ground), x along
    x_o projected on the plane. Returns (C_cv, camera position in v, camera height above the plane)."""
    o = np.asarray(origin_o, float)
    z = np.asarray(normal_o, float) / np.linalg.norm(normal_o)
    cam_o = -R_co.T @ np.asarray(t_co, float).reshape(3)
    if z @ (cam_o - o) > 0:  # the camera must be on the −z side
        z = -z
    x = np.asarray(x_o, float) - (np.asarray(x_o, float) @ z) * z
    x /= np.linalg.norm(x)
    C_vo = np.stack([x, np.cross(z, x), z])
    p_v = C_vo @ (cam_o - o)
    return R_co @ C_vo.T, p_v, float(-p_v[2])


def quaternion_from_matrix(C: np.ndarray) -> np.ndarray:
    """Hamilton (w, x, y, z) of the rotation matrix C (for q_vb: C = C_vb), w >= 0."""
    w = math.sqrt(max(0.0, 1.0 + C[0, 0] + C[1, 1] + C[2, 2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1.0 + C[0, 0] - C[1, 1] - C[2, 2])) / 2, C[2, 1] - C[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1.0 - C[0, 0] + C[1, 1] - C[2, 2])) / 2, C[0, 2] - C[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1.0 - C[0, 0] - C[1, 1] + C[2, 2])) / 2, C[1, 0] - C[0, 1])
    q = np.array([w, x, y, z])
    return q / np.linalg.norm(q)


def write_telemetry_quaternion(path: str, times: np.ndarray, C_cv: np.ndarray, camera_ned: np.ndarray) -> None:
    """A fixed nadir-mount camera (relalt run's default gimbal): q_vb of C_bv = C_CB_NADIRᵀ C_cv."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", "qw", "qx", "qy", "qz", "north", "east", "down"])
        for t, C, p in zip(times, C_cv, camera_ned):
            q = quaternion_from_matrix((C_CB_NADIR.T @ C).T)
            w.writerow([repr(float(t)), *(repr(float(x)) for x in q), *(repr(float(x)) for x in p)])


def write_telemetry_euler(path: str, times: np.ndarray, euler: np.ndarray, camera_ned: np.ndarray) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", "roll", "pitch", "yaw", "north", "east", "down"])
        for t, e, p in zip(times, euler, camera_ned):
            w.writerow([repr(float(t)), *(repr(float(x)) for x in e), *(repr(float(x)) for x in p)])


def write_intrinsics(path: str, K: np.ndarray, dist: np.ndarray, size: Tuple[int, int]) -> None:
    """The OpenCV calibration YAML `relalt run --intrinsics` reads (written by cv2.FileStorage)."""
    fs = cv2.FileStorage(path, cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", int(size[0]))
    fs.write("image_height", int(size[1]))
    fs.write("camera_matrix", np.asarray(K, float))
    fs.write("distortion_coefficients", np.asarray(dist, float).reshape(1, -1))
    fs.release()


def intrinsics(K: np.ndarray, dist: Sequence[float] = (0, 0, 0, 0, 0)) -> "relalt.Intrinsics":
    d = list(np.asarray(dist, float).ravel()) + [0.0] * 5
    return relalt.Intrinsics(K[0, 0], K[1, 1], K[0, 2], K[1, 2], d[:5])


def project(K: np.ndarray, C_cv: np.ndarray, camera_ned: np.ndarray, points_ned: np.ndarray) -> np.ndarray:
    """Pinhole projection (N, 3) → (N, 2); cv2.projectPoints is the tests' oracle for it."""
    x = (K @ C_cv @ (np.asarray(points_ned, float) - camera_ned).T).T
    return x[:, :2] / x[:, 2:]


# ---- what is measured -----------------------------------------------------------------------------

@dataclass
class Figures:
    """Relative h error |Δh|/h over the frames with an estimate, and the tracked-point error [px]
    against the reference points (NaN when not tracked)."""
    frames: int
    estimated: int
    max: float
    median: float
    track_max: float = math.nan
    track_median: float = math.nan


def figures(h: np.ndarray, h_ref: np.ndarray, tracked: Optional[np.ndarray] = None,
            ref_points: Optional[np.ndarray] = None) -> Figures:
    err = np.abs(h - h_ref) / h_ref
    ok = np.isfinite(err)
    f = Figures(len(h), int(ok.sum()), float(err[ok].max()) if ok.any() else math.nan,
                float(np.median(err[ok])) if ok.any() else math.nan)
    if tracked is not None:
        d = np.linalg.norm(tracked - ref_points, axis=2).ravel()
        d = d[np.isfinite(d)]
        if d.size:
            f.track_max, f.track_median = float(d.max()), float(np.median(d))
    return f


def estimate_h(pixels: np.ndarray, K: "relalt.Intrinsics", C_cv: np.ndarray, length: float) -> np.ndarray:
    """relalt.estimate per frame on (N, 2, 2) pixels; NaN where a point is missing or it fails."""
    h = np.full(len(pixels), math.nan)
    for k, (px, C) in enumerate(zip(pixels, C_cv)):
        if np.all(np.isfinite(px)):
            try:
                h[k] = relalt.estimate(px, K, C, length).altitude
            except relalt.GeometryError:
                pass
    return h


def h_sensitivity(pixels: np.ndarray, K: "relalt.Intrinsics", C_cv: np.ndarray, length: float,
                  step: float = 0.01) -> np.ndarray:
    """|∂h/∂(u, v)| per point (2,) by central differences of relalt.estimate [m/px]."""
    J = np.zeros((2, 2))
    for i, j in itertools.product(range(2), range(2)):
        dp = np.zeros((2, 2))
        dp[i, j] = step
        J[i, j] = (relalt.estimate(pixels + dp, K, C_cv, length).altitude
                   - relalt.estimate(pixels - dp, K, C_cv, length).altitude) / (2 * step)
    return np.linalg.norm(J, axis=1)


def lk_track(images: Sequence[np.ndarray], points: np.ndarray) -> np.ndarray:
    """The plain baseline: full-frame cv2.calcOpticalFlowPyrLK (winSize 21, maxLevel 3) frame to
    frame from the clicks; (N, 2, 2), NaN from the frame a point is lost on."""
    out = np.full((len(images), 2, 2), math.nan)
    p = np.asarray(points, np.float32).reshape(-1, 1, 2)
    out[0] = p.reshape(2, 2)
    for k in range(1, len(images)):
        p, st, _ = cv2.calcOpticalFlowPyrLK(images[k - 1], images[k], p, None, winSize=(21, 21), maxLevel=3)
        if not st.all():
            break
        out[k] = p.reshape(2, 2)
    return out


def relalt_run(video: str, telemetry: str, intrinsics_yaml: str, length: float, points: np.ndarray,
               fps: float, out: str, extra: Sequence[str] = ()) -> Dict[str, np.ndarray]:
    """`relalt run` (in-process, the console script's main) → its frames.csv: 'altitude' (N,)
    and 'points' (N, 2, 2), NaN where a frame has none."""
    argv = ["run", "--video", video, "--telemetry", telemetry, "--intrinsics", intrinsics_yaml,
            "--length", repr(float(length)), "--points", ",".join(repr(float(x)) for x in np.ravel(points)),
            "--fps", repr(float(fps)), "--out", out, "--no-plots", *extra]
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        try:
            rc = cli.main(argv)
        except SystemExit as e:  # argparse: an option this relalt does not know
            rc = e.code
    if rc != 0:
        last = (stderr.getvalue().strip().splitlines() or [""])[-1]
        raise RuntimeError(f"relalt {' '.join(argv)}: exit {rc}: {last}")
    with open(os.path.join(out, "frames.csv"), newline="") as f:
        rows = list(csv.DictReader(f))

    def col(name: str) -> np.ndarray:
        return np.array([float(r[name]) if r[name] else math.nan for r in rows])

    h = col("altitude")
    uv = np.stack([col("u1"), col("v1"), col("u2"), col("v2")], axis=1).reshape(-1, 2, 2)
    uv[~np.isfinite(h)] = math.nan  # a point the pipeline did not measure is not a track
    return {"altitude": h, "points": uv}


# ---- 1. ViSP cube/: 12 dots on the border of a 4x4 grid -------------------------------------------

CUBE_DIR = "cube"
CUBE_FPS = 25.0  # not published; the telemetry is sampled at the frame times, so it does not matter
#: Grid coordinates of the 12 dots (spacing 1 length unit), row by row; frame 0 labels them with
#: x along +u and y along +v, so the grid's z = x × y points away from the camera: "down".
GRID = np.array([(i, j) for j in range(4) for i in range(4) if i in (0, 3) or j in (0, 3)], float)
#: Click pairs (indices into GRID): neighbours, the two ends of a side, a diagonal.
CUBE_PAIRS = {"adjacent": (0, 1), "side-ends": (0, 3), "diagonal": (0, 11)}


def bright_blobs(img: np.ndarray) -> np.ndarray:
    p = cv2.SimpleBlobDetector_Params()
    p.filterByColor, p.blobColor = True, 255
    p.filterByArea, p.minArea, p.maxArea = True, 6, 400
    p.filterByCircularity, p.minCircularity = True, 0.5
    p.filterByInertia = p.filterByConvexity = False
    return np.array([k.pt for k in cv2.SimpleBlobDetector_create(p).detect(img)], float).reshape(-1, 2)


def _label_border_grid(pts: np.ndarray) -> Tuple[Optional[np.ndarray], float]:
    """Orders 12 points as GRID via the homography of their largest hull quadrilateral; returns
    (ordered points or None, max residual [px])."""
    hull = cv2.convexHull(pts.astype(np.float32)).reshape(-1, 2).astype(float)
    if len(hull) < 4:
        return None, math.inf
    quad = max((hull[list(q)] for q in itertools.combinations(range(len(hull)), 4)),
               key=lambda q: cv2.contourArea(q.astype(np.float32)))
    corners = np.array([(0, 0), (3, 0), (3, 3), (0, 3)], np.float32)
    H = cv2.getPerspectiveTransform(corners, quad.astype(np.float32))
    pred = cv2.perspectiveTransform(GRID.reshape(-1, 1, 2), H).reshape(-1, 2)
    d = np.linalg.norm(pred[:, None] - pts[None], axis=2)
    idx = d.argmin(axis=1)
    if len(set(idx.tolist())) != len(GRID):
        return None, math.inf
    return pts[idx], float(d[np.arange(len(GRID)), idx].max())


def _canonical(ordered: np.ndarray) -> np.ndarray:
    """Of the 8 symmetric labellings of the square, the one with grid x along +u, y along +v."""
    lab = {(int(g[0]), int(g[1])): p for g, p in zip(GRID, ordered)}
    best, best_score = ordered, -math.inf
    for swap, fx, fy in itertools.product((False, True), repeat=3):
        new = {}
        for (x, y), p in lab.items():
            if swap:
                x, y = y, x
            new[(3 - x if fx else x, 3 - y if fy else y)] = p
        score = (new[(3, 0)] - new[(0, 0)])[0] + (new[(0, 3)] - new[(0, 0)])[1]
        if score > best_score:
            best, best_score = np.array([new[(int(g[0]), int(g[1]))] for g in GRID]), score
    return best


def find_dots_first(img: np.ndarray) -> np.ndarray:
    """The 12 dots in a frame where nothing else is known: of the bright blobs, the 12 nearest to
    some blob that fit the border grid best (a homography residual under 0.5 px)."""
    b = bright_blobs(img)
    best, best_res = None, math.inf
    for i in range(len(b)):
        near = b[np.argsort(np.linalg.norm(b - b[i], axis=1))[:len(GRID)]]
        if len(near) == len(GRID):
            ordered, res = _label_border_grid(near)
            if ordered is not None and res < best_res:
                best, best_res = ordered, res
    if best is None or best_res > 0.5:
        raise RuntimeError(f"the 12 dots of the border grid are not found (best residual {best_res:.2f} px)")
    return _canonical(best)


def dot_centre(img: np.ndarray, guess: np.ndarray, radius: float) -> np.ndarray:
    """A white dot's centre near `guess`: threshold halfway between the window's median (the dark
    face) and its brightest pixel, the connected component nearest the guess, then the centroid of
    (grey − dark) over that component grown by one pixel (so the dot's soft rim counts)."""
    r = int(math.ceil(radius))
    x0, y0 = int(round(guess[0])), int(round(guess[1]))
    if not (r <= x0 < img.shape[1] - r and r <= y0 < img.shape[0] - r):
        raise RuntimeError(f"dot near ({guess[0]:.1f}, {guess[1]:.1f}) is too close to the border")
    roi = img[y0 - r:y0 + r + 1, x0 - r:x0 + r + 1].astype(float)
    dark = float(np.median(roi))
    _, lab = cv2.connectedComponents((roi > 0.5 * (dark + roi.max())).astype(np.uint8))
    ys, xs = np.nonzero(lab)
    k = lab[ys, xs][np.argmin((xs + x0 - r - guess[0]) ** 2 + (ys + y0 - r - guess[1]) ** 2)]
    mask = cv2.dilate((lab == k).astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    w = np.clip(roi - dark, 0, None) * mask
    yy, xx = np.mgrid[0:roi.shape[0], 0:roi.shape[1]]
    return np.array([x0 - r + (w * xx).sum() / w.sum(), y0 - r + (w * yy).sum() / w.sum()])


def follow_dots(images: Sequence[np.ndarray]) -> np.ndarray:
    """The dot centres in every frame (N, 12, 2): found in frame 0, then each dot re-found near
    its constant-velocity prediction (two passes of dot_centre, the second from the first)."""
    pts = find_dots_first(images[0])
    prev = pts
    out = []
    for k, img in enumerate(images):
        guess = 2 * pts - prev if k > 1 else pts
        d = np.linalg.norm(pts[:, None] - pts[None], axis=2)
        radius = 0.45 * float(np.median(np.sort(d, axis=1)[:, 1]))  # < half the dot spacing
        c = np.array([dot_centre(img, g, radius) for g in guess])
        c = np.array([dot_centre(img, g, radius) for g in c])
        prev, pts = pts, c
        out.append(c)
    return np.array(out)


def grid_residual(centres: np.ndarray) -> np.ndarray:
    """Per frame, the max distance [px] of the dots from the best homography of the grid: small
    only if all 12 were found and labelled right."""
    res = []
    for c in centres:
        H, _ = cv2.findHomography(GRID, c)
        res.append(np.linalg.norm(cv2.perspectiveTransform(GRID.reshape(-1, 1, 2), H).reshape(-1, 2) - c,
                                  axis=1).max())
    return np.array(res)


@dataclass
class CubeSequence:
    folder: str              # the ViSP frames (relalt run --video)
    telemetry: str           # written: q_vb and the camera position per frame
    intrinsics_yaml: str     # written: the calibration below
    images: List[np.ndarray]
    centres: np.ndarray      # (N, 12, 2) detected dot centres [px]
    K: np.ndarray
    dist: np.ndarray
    calib_rms: float         # cv2.calibrateCamera's reprojection RMS [px]
    intrinsics_sigma: np.ndarray  # σ of fx, fy, cx, cy from calibrateCameraExtended [px]
    pnp_rms: np.ndarray      # (N,) per-frame solvePnP reprojection RMS [px]
    grid_residual: np.ndarray  # (N,) see grid_residual()
    C_cv: np.ndarray         # (N, 3, 3)
    camera_ned: np.ndarray   # (N, 3) in the dot plane's frame [grid units]
    h: np.ndarray            # (N,) reference: the PnP camera height above the dot plane [grid units]
    fps: float = CUBE_FPS

    def pair_length(self, pair: Tuple[int, int]) -> float:
        return float(np.linalg.norm(GRID[pair[0]] - GRID[pair[1]]))


#: Calibration model: pinhole with fx ≠ fy, no distortion. With distortion (k1; k1, k2) the RMS
#: drops only 0.0377 → 0.0369 px while k2 becomes meaningless (≈ 8): the 12 dots span a small
#: part of the image, so distortion is not observable; fixing fx = fy doubles the RMS.
CALIB_FLAGS = (cv2.CALIB_USE_INTRINSIC_GUESS | cv2.CALIB_ZERO_TANGENT_DIST | cv2.CALIB_FIX_K1
               | cv2.CALIB_FIX_K2 | cv2.CALIB_FIX_K3)


def cube_sequence(workdir: str) -> CubeSequence:
    """Detects, calibrates, solves each frame's pose and writes telemetry.csv + camera.yml in
    workdir for `relalt run` on the ViSP frames as they are."""
    folder = data_path(VISP, CUBE_DIR, VISP_PACKAGE)
    names = sorted(n for n in os.listdir(folder) if n.endswith(".pgm"))
    images = [read_grey(os.path.join(folder, n)) for n in names]
    centres = follow_dots(images)
    h_img, w_img = images[0].shape
    obj = np.c_[GRID, np.zeros(len(GRID))].astype(np.float32)
    K0 = np.array([[w_img, 0, (w_img - 1) / 2], [0, w_img, (h_img - 1) / 2], [0, 0, 1]], float)
    rms, K, dist, _, _, sd, _, _ = cv2.calibrateCameraExtended(
        [obj] * len(images), [c.astype(np.float32) for c in centres], (w_img, h_img), K0, np.zeros(5),
        flags=CALIB_FLAGS)
    C_cv, cam, hs, pnp_rms = [], [], [], []
    for c in centres:
        ok, rvec, tvec = cv2.solvePnP(obj, c, K, dist, flags=cv2.SOLVEPNP_ITERATIVE)
        if not ok:
            raise RuntimeError("solvePnP failed")
        proj, _ = cv2.projectPoints(obj, rvec, tvec, K, dist)
        pnp_rms.append(float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - c) ** 2, axis=1)))))
        R, _ = cv2.Rodrigues(rvec)
        C, p, h = plane_frame(R, tvec, (0, 0, 0), (0, 0, 1), (1, 0, 0))
        C_cv.append(C)
        cam.append(p)
        hs.append(h)
    os.makedirs(workdir, exist_ok=True)
    tel = os.path.join(workdir, "telemetry.csv")
    yml = os.path.join(workdir, "camera.yml")
    times = np.arange(len(images)) / CUBE_FPS
    write_telemetry_quaternion(tel, times, np.array(C_cv), np.array(cam))
    write_intrinsics(yml, K, dist, (w_img, h_img))
    return CubeSequence(folder, tel, yml, images, centres, K, dist.ravel(), float(rms),
                        np.asarray(sd).ravel()[:4], np.array(pnp_rms), grid_residual(centres),
                        np.array(C_cv), np.array(cam), np.array(hs))


#: What a tracker that follows the clicked dot may add to the click's own offset [px]: plain LK
#: on these frames stays within 0.96 px (max) and 0.25 px (median) of the detected centres.
TRACK_ALLOWANCE_MAX = 1.0
TRACK_ALLOWANCE_MEDIAN = 0.5


def cube_bound(seq: CubeSequence, pair: Tuple[int, int], clicks: np.ndarray) -> Figures:
    """The absolute bound on |Δh|/h (max, median over frames): per frame the floor's error plus,
    to first order, what moving each point by (its click offset + the tracking allowance) can
    cost, Σ |∂h/∂uv_i|·δ_i / h."""
    ref = seq.centres[:, list(pair)]
    length = seq.pair_length(pair)
    K = intrinsics(seq.K, seq.dist)
    offset = np.linalg.norm(clicks - ref[0], axis=1)
    floor_err = np.abs(estimate_h(ref, K, seq.C_cv, length) - seq.h) / seq.h
    sens = np.array([h_sensitivity(r, K, C, length) / h for r, C, h in zip(ref, seq.C_cv, seq.h)])
    n = len(seq.h)
    return Figures(n, n, float(np.max(floor_err + sens @ (offset + TRACK_ALLOWANCE_MAX))),
                   float(np.median(floor_err + sens @ (offset + TRACK_ALLOWANCE_MEDIAN))))


def cube_pair(seq: CubeSequence, pair: Tuple[int, int], rounded: bool, out: str,
              extra: Sequence[str] = ()) -> Dict[str, Figures]:
    """relalt run, the LK baseline, the floor and the bound (cube_bound) for one pair of dots
    clicked in frame 0 (at the detected sub-pixel centres, or rounded to the nearest pixel)."""
    ref = seq.centres[:, list(pair)]
    clicks = np.round(ref[0]) if rounded else ref[0]
    length = seq.pair_length(pair)
    K = intrinsics(seq.K, seq.dist)
    run = relalt_run(seq.folder, seq.telemetry, seq.intrinsics_yaml, length, clicks, seq.fps, out, extra)
    lk = lk_track(seq.images, clicks)
    return {
        "relalt": figures(run["altitude"], seq.h, run["points"], ref),
        "LK": figures(estimate_h(lk, K, seq.C_cv, length), seq.h, lk, ref),
        "floor": figures(estimate_h(ref, K, seq.C_cv, length), seq.h),
        "bound": cube_bound(seq, pair, clicks),
    }


# ---- 2. ViSP mbt/cube frame 0: published intrinsics and pose --------------------------------------

MBT_DIR = "mbt"
MBT_EDGE = 0.084  # m, the cube's edge (mbt/cube.cao)
#: Visible faces in frame 0 as (a point, the normal, an in-plane x direction) in cube coordinates.
MBT_FACES = {"top z=84mm": ((0, 0, MBT_EDGE), (0, 0, 1), (1, 0, 0)),
             "side y=0": ((0, 0, 0), (0, 1, 0), (1, 0, 0)),
             "side x=0": ((0, 0, 0), (1, 0, 0), (0, 1, 0))}
#: 84 mm edges between corners that are silhouette corners in frame 0 (well defined in the image).
MBT_PAIRS = {"top 5-6": ("top z=84mm", (5, 6)), "top 6-7": ("top z=84mm", (6, 7)),
             "side y=0 1-5": ("side y=0", (1, 5)), "side x=0 3-7": ("side x=0", (3, 7))}


def _numbers(path: str) -> List[float]:
    """Every number in a ViSP text file, comments (#) dropped."""
    out = []
    with open(path) as f:
        text = f.read()
    for line in text.splitlines():
        for tok in line.split("#")[0].split():
            try:
                out.append(float(tok))
            except ValueError:
                pass  # "V1" and the like
    return out


def read_visp_pose(path: str) -> Tuple[np.ndarray, np.ndarray]:
    """A ViSP pose vector file: t [m] then θu [rad] of cMo (object → camera) → (R_co, t_co)."""
    v = _numbers(path)
    if len(v) < 6:
        raise ValueError(f"{path}: a pose needs 6 numbers, got {len(v)}")
    R, _ = cv2.Rodrigues(np.array(v[3:6]))
    return R, np.array(v[:3])


def read_visp_camera(path: str) -> np.ndarray:
    """px, py, u0, v0 of a ViSP tracker XML (perspective model without distortion) → K."""
    import xml.etree.ElementTree as ET
    cam = ET.parse(path).getroot().find("camera")
    if cam is None:
        raise ValueError(f"{path}: no <camera>")
    g = {k: float(cam.findtext(k)) for k in ("px", "py", "u0", "v0")}
    return np.array([[g["px"], 0, g["u0"]], [0, g["py"], g["v0"]], [0, 0, 1]])


def read_cao_points(path: str) -> np.ndarray:
    """The 3D points block of a ViSP .cao model (after the 'V1' header): n, then n x, y, z rows."""
    v = _numbers(path)
    n = int(v[0])
    return np.array(v[1:1 + 3 * n]).reshape(n, 3)


@dataclass
class MbtFrame:
    image: np.ndarray
    K: np.ndarray
    R_co: np.ndarray
    t_co: np.ndarray
    corners: np.ndarray           # (8, 3) cube corners [m]
    projected: np.ndarray         # (8, 2) cv2.projectPoints with the published pose
    image_corners: np.ndarray     # (8, 2) cv2.cornerSubPix started at the projections


def mbt_frame0() -> MbtFrame:
    d = data_path(VISP, MBT_DIR, VISP_PACKAGE)
    img = read_grey(data_path(d, "cube/image0000.pgm", VISP_PACKAGE))
    K = read_visp_camera(os.path.join(d, "cube.xml"))
    R, t = read_visp_pose(os.path.join(d, "cube.0.pos"))
    X = read_cao_points(os.path.join(d, "cube.cao"))
    uv, _ = cv2.projectPoints(X, cv2.Rodrigues(R)[0], t, K, None)
    uv = uv.reshape(-1, 2)
    # An 11x11 window: smaller ones stall on the soft silhouette corners (corner 6 does not move).
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 50, 1e-4)
    img_c = cv2.cornerSubPix(img, uv.astype(np.float32).reshape(-1, 1, 2).copy(), (5, 5), (-1, -1), crit)
    return MbtFrame(img, K, R, t, X, uv, img_c.reshape(-1, 2).astype(float))


def mbt_pair(fr: MbtFrame, name: str) -> Dict[str, float]:
    """One 84 mm edge: the reference h (the published pose's camera distance to the face plane),
    relalt.estimate from the projected corners and from the image corners, how far the image
    corners are from the projections (δ [px]) and the first-order bound Σ |∂h/∂uv_i|·δ_i / h."""
    face, pair = MBT_PAIRS[name]
    C_cv, _, h_ref = plane_frame(fr.R_co, fr.t_co, *MBT_FACES[face])
    K = intrinsics(fr.K)
    proj, img = fr.projected[list(pair)], fr.image_corners[list(pair)]
    delta = np.linalg.norm(img - proj, axis=1)
    h_proj = relalt.estimate(proj, K, C_cv, MBT_EDGE).altitude
    h_img = relalt.estimate(img, K, C_cv, MBT_EDGE).altitude
    return {"h_ref": h_ref, "err_projected": abs(h_proj - h_ref) / h_ref, "err_image": abs(h_img - h_ref) / h_ref,
            "delta_max": float(delta.max()), "length_px": float(np.linalg.norm(proj[0] - proj[1])),
            "bound": float(h_sensitivity(proj, K, C_cv, MBT_EDGE) @ delta / h_ref)}


# ---- 3. the paper's experiment, rendered with cv2 only --------------------------------------------

PAPER_SIZE = (640, 480)                                  # (width, height)
PAPER_FX = (PAPER_SIZE[0] / 2) / math.tan(math.radians(30))  # a 60° HFOV webcam
PAPER_K = np.array([[PAPER_FX, 0, (PAPER_SIZE[0] - 1) / 2], [0, PAPER_FX, (PAPER_SIZE[1] - 1) / 2], [0, 0, 1]])
PAPER_FPS = 10.0
PAPER_FRAMES = 150
PAPER_LENGTH = 0.125                                     # m
PAPER_EXPOSURE = 0.030                                   # s
PAPER_SUBFRAMES = 8                                      # renders averaged over the exposure
PAPER_ATTITUDE_NOISE = math.radians(0.2)                 # telemetry σ per Euler angle
PAPER_PIXEL_NOISE = 2.0                                  # grey levels
PAPER_JPEG_QUALITY = 70
TEXEL = 0.001                                            # m: the floor texture's resolution
FLOOR_SIZE = (3200, 2400)                                # texels (east, south): 3.2 m x 2.4 m
#: The target: two 40 mm dark squares on a white A4 sheet; the points are their outer north
#: corners, (north, east) [m] on the floor (down = 0), 125 mm apart.
PAPER_POINTS_NED = np.array([[0.02, -0.0625, 0.0], [0.02, 0.0625, 0.0]])
PAPER_SQUARES = [((-0.02, 0.02), (-0.0625, -0.0225)), ((-0.02, 0.02), (0.0225, 0.0625))]  # (north, east) ranges
PAPER_SHEET = ((-0.105, 0.105), (-0.1485, 0.1485))


def body_from_ned(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """C_bv, 3-2-1 (paper Eq. 13), written out here so the render does not depend on relalt."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    Rx = np.array([[1, 0, 0], [0, cr, sr], [0, -sr, cr]])
    Ry = np.array([[cp, 0, -sp], [0, 1, 0], [sp, 0, cp]])
    Rz = np.array([[cy, sy, 0], [-sy, cy, 0], [0, 0, 1]])
    return Rx @ Ry @ Rz


# Texel (x, y) ↔ floor: east = E0 + TEXEL·x, north = N0 − TEXEL·y (texel centres, as OpenCV's pixels).
_E0 = -(FLOOR_SIZE[0] - 1) / 2 * TEXEL
_N0 = (FLOOR_SIZE[1] - 1) / 2 * TEXEL


def _paint(tex: np.ndarray, north: Tuple[float, float], east: Tuple[float, float], value: float) -> None:
    """A rectangle with exact area coverage at its edges (its corners land where they are meant to)."""
    xa, xb = (east[0] - _E0) / TEXEL, (east[1] - _E0) / TEXEL
    ya, yb = (_N0 - north[1]) / TEXEL, (_N0 - north[0]) / TEXEL
    xs = np.arange(int(math.floor(xa)), int(math.ceil(xb)) + 1)
    ys = np.arange(int(math.floor(ya)), int(math.ceil(yb)) + 1)
    cx = np.clip(np.minimum(xs + 0.5, xb) - np.maximum(xs - 0.5, xa), 0, 1)
    cy = np.clip(np.minimum(ys + 0.5, yb) - np.maximum(ys - 0.5, ya), 0, 1)
    cov = np.outer(cy, cx)
    win = tex[ys[0]:ys[-1] + 1, xs[0]:xs[-1] + 1]
    win[...] = win * (1 - cov) + value * cov


def floor_texture() -> np.ndarray:
    """aero1.jpg (a real aerial photo), mirror-tiled 2x2 and scaled to 3.2 m x 2.4 m (2.5 mm per
    photo pixel), grey 40..170; the A4 sheet (180) and the squares (35) on it; blurred σ = 1 mm
    (optics, so the warp does not alias the target's edges)."""
    a = read_grey(data_path(OPENCV_DATA, "aero1.jpg", OPENCV_DOC_PACKAGE)).astype(np.float32)
    a = np.block([[a, a[:, ::-1]], [a[::-1], a[::-1, ::-1]]])
    tex = 40 + 130 / 255 * cv2.resize(a, FLOOR_SIZE, interpolation=cv2.INTER_CUBIC)
    _paint(tex, *PAPER_SHEET, 180)
    for n, e in PAPER_SQUARES:
        _paint(tex, n, e, 35)
    tex = cv2.GaussianBlur(tex, (0, 0), 1.0)
    return np.clip(np.round(tex), 0, 255).astype(np.uint8)


def floor_homography(C_cv: np.ndarray, camera_ned: np.ndarray) -> np.ndarray:
    """Texel → pixel for the floor (down = 0): K C_cv (X − p_c) with X = (N0 − s y, E0 + s x, 0)."""
    p = camera_ned
    G = np.array([[0, -TEXEL, _N0 - p[0]], [TEXEL, 0, _E0 - p[1]], [0, 0, -p[2]]])
    return PAPER_K @ C_cv @ G


@dataclass
class PaperMotion:
    """A hand-held camera: height 1.0–1.6 m, ±6 cm sway with a 1 cm tremor, roll/pitch ±3.4°,
    yaw drifting 20° over the run; smooth sines with seeded phases."""
    phases: np.ndarray
    duration: float

    def at(self, t: float) -> Tuple[np.ndarray, np.ndarray]:
        """(roll, pitch, yaw) [rad] and the camera position NED [m] at time t."""
        ph, w = self.phases, 2 * math.pi
        deg = math.radians
        euler = np.array([
            deg(3.0) * math.sin(w * 0.23 * t + ph[0]) + deg(0.4) * math.sin(w * 1.7 * t + ph[1]),
            deg(3.0) * math.sin(w * 0.17 * t + ph[2]) + deg(0.4) * math.sin(w * 2.1 * t + ph[3]),
            deg(30.0) + deg(20.0) * t / self.duration + deg(2.0) * math.sin(w * 0.3 * t + ph[4]),
        ])
        height = 1.3 + 0.3 * math.sin(w * t / self.duration + ph[5]) + 0.01 * math.sin(w * 1.3 * t + ph[6])
        north = 0.06 * math.sin(w * 0.11 * t + ph[7]) + 0.01 * math.sin(w * 1.3 * t + ph[8])
        east = 0.05 * math.sin(w * 0.07 * t + ph[9]) + 0.01 * math.sin(w * 1.1 * t + ph[10])
        return euler, np.array([north, east, -height])


def camera_from_euler(euler: np.ndarray) -> np.ndarray:
    return C_CB_NADIR @ body_from_ned(*euler)


@dataclass
class PaperRender:
    folder: str                 # JPEG frames (relalt run --video)
    telemetry: str
    intrinsics_yaml: str
    images: List[np.ndarray]    # the frames as decoded from the JPEG files
    h: np.ndarray               # (N,) camera height above the floor at mid-exposure [m]
    pixels: np.ndarray          # (N, 2, 2) exact projections of the two points at mid-exposure
    euler: np.ndarray           # (N, 3) true mid-exposure attitude
    euler_telemetry: np.ndarray  # (N, 3) written to the telemetry: + 0.2° noise per angle
    C_cv: np.ndarray            # (N, 3, 3) true
    C_cv_telemetry: np.ndarray  # (N, 3, 3) what the telemetry says (0.2° noise per angle)
    camera_ned: np.ndarray      # (N, 3)
    fps: float = PAPER_FPS
    length: float = PAPER_LENGTH


def paper_render(workdir: str, frames: int = PAPER_FRAMES, seed: int = 7) -> PaperRender:
    """Renders the frames into workdir/frames/*.jpg and writes telemetry.csv and camera.yml."""
    rng = np.random.default_rng(seed)
    motion = PaperMotion(rng.uniform(0, 2 * math.pi, 11), frames / PAPER_FPS)
    tex = floor_texture()
    folder = os.path.join(workdir, "frames")
    os.makedirs(folder, exist_ok=True)
    n_t = motion.duration
    gain_ph, off_ph = rng.uniform(0, 2 * math.pi, 2)
    images, hs, pix, eul, eul_tel, Cs, Ctel, cams = [], [], [], [], [], [], [], []
    for k in range(frames):
        t = k / PAPER_FPS
        acc = np.zeros(PAPER_SIZE[::-1], np.float64)
        for i in range(PAPER_SUBFRAMES):  # motion blur: the exposure centred on t
            ts = t + PAPER_EXPOSURE * ((i + 0.5) / PAPER_SUBFRAMES - 0.5)
            e, p = motion.at(ts)
            acc += cv2.warpPerspective(tex, floor_homography(camera_from_euler(e), p), PAPER_SIZE,
                                       flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        gain = 1.0 + 0.3 * math.sin(2 * math.pi * t / (0.6 * n_t) + gain_ph)
        offset = 6.0 * math.sin(2 * math.pi * t / (0.4 * n_t) + off_ph)
        img = gain * acc / PAPER_SUBFRAMES + offset + rng.normal(0, PAPER_PIXEL_NOISE, acc.shape)
        ok, jpg = cv2.imencode(".jpg", np.clip(np.round(img), 0, 255).astype(np.uint8),
                               [cv2.IMWRITE_JPEG_QUALITY, PAPER_JPEG_QUALITY])
        path = os.path.join(folder, f"{k:05d}.jpg")
        with open(path, "wb") as f:
            f.write(jpg.tobytes())
        images.append(read_grey(path))
        e, p = motion.at(t)
        C = camera_from_euler(e)
        e_tel = e + rng.normal(0, PAPER_ATTITUDE_NOISE, 3)
        hs.append(-p[2])
        pix.append(project(PAPER_K, C, p, PAPER_POINTS_NED))
        eul.append(e)
        eul_tel.append(e_tel)
        Cs.append(C)
        Ctel.append(camera_from_euler(e_tel))
        cams.append(p)
    tel = os.path.join(workdir, "telemetry.csv")
    yml = os.path.join(workdir, "camera.yml")
    times = np.arange(frames) / PAPER_FPS
    write_telemetry_euler(tel, times, np.array(eul_tel), np.array(cams))
    write_intrinsics(yml, PAPER_K, np.zeros(5), PAPER_SIZE)
    return PaperRender(folder, tel, yml, images, np.array(hs), np.array(pix), np.array(eul), np.array(eul_tel),
                       np.array(Cs), np.array(Ctel), np.array(cams))


def paper_figures(r: PaperRender, out: str, extra: Sequence[str] = ()) -> Dict[str, Figures]:
    """relalt run (default options), the LK baseline and the floor (the exact projections with
    the telemetry's attitude: what attitude noise alone costs)."""
    K = intrinsics(PAPER_K)
    run = relalt_run(r.folder, r.telemetry, r.intrinsics_yaml, r.length, r.pixels[0], r.fps, out, extra)
    lk = lk_track(r.images, r.pixels[0])
    return {
        "relalt": figures(run["altitude"], r.h, run["points"], r.pixels),
        "LK": figures(estimate_h(lk, K, r.C_cv_telemetry, r.length), r.h, lk, r.pixels),
        "floor": figures(estimate_h(r.pixels, K, r.C_cv_telemetry, r.length), r.h),
    }
