#!/usr/bin/env python3
"""Markers for precision landing: which detector, what it costs per frame, how h does on a descent.

Three studies, every frame rendered with exact corners (the homography of the rendered texture)
over a real aerial photo (opencv-doc aero1.jpg) as the ground:

  choose   the detector configurations side by side on rendered apriltag_36h11 markers (16–200 px,
           0–60° oblique, blur, noise, JPEG, exposure) and on ViSP's real AprilTag photo (published
           corners): found, mean corner error, mean offset (du, dv), ms per call.
  speed    per-frame ms at 640×480 and 1920×1080: relalt.find_marker with the marker in view
           (a prediction: last corners moved by a few px) and without (full-frame search), beside
           cv2.aruco's defaults (pip's opencv, ArucoDetector()) and relalt.detect_markers' default
           on the same frames; mean corner error of each.
  descent  a 1280×720 nadir camera descending from 30 m to 3 m over a 0.5 m tag (200 frames,
           attitude wander, 0.3° attitude noise in the telemetry, blur, noise, JPEG): frames with
           h and |Δh|/h of relalt.Pipeline detecting every frame (redetect_every=1, find_marker)
           against detecting every 10th frame on the whole frame and tracking between.
  pad      the same camera descending from 25 m to 1.2 m over a landing pad: a 0.8 m marker beside
           the landing point and two of 0.15 m around it (relalt.PadTracker + relalt.estimate_pad,
           every visible corner in one fit), through the hand-over where the big marker leaves the
           frame: |Δh|/h per phase, the step of h at the frames where the markers used change
           against its neighbours', beside the big marker alone and one small marker alone.

    python bench/marker_landing.py              # every table (a few minutes)
    python bench/marker_landing.py --quick      # a smoke run (tests/python/test_marker_landing.py)
    python bench/marker_landing.py descent      # one study
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import cv2
import numpy as np

import relalt

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import apriltag3  # noqa: E402  (the AprilTag 3 C library, when installed)
import marker_comparison  # noqa: E402  (the same marker patch and ground mapping)
from marker_comparison import texture_to_ground  # noqa: E402

VISP = os.environ.get("RELALT_VISP_DATA_DIR", "/usr/share/visp-images-data/ViSP-images")
DICTIONARY, MARKER_ID, SIDE = marker_comparison.DICTIONARY, marker_comparison.MARKER_ID, marker_comparison.SIDE
SS = 4      # supersampling of the marker's window


# ---- the scene -------------------------------------------------------------------------------------

@dataclass
class Scene:
    ground: np.ndarray        # aero1.jpg, grey, 1024 px square
    patch: np.ndarray         # the marker on a one-cell white quiet zone
    patch_corners: np.ndarray  # the marker's outer corners in patch pixels (pixel centres at integers)
    m_per_px: float           # of the patch


def scene(ground_photo: str = "aero1.jpg") -> Scene:
    ground, patch, m_per_px, corners = marker_comparison.ground_texture(ground_photo)
    return Scene(ground, patch, corners, m_per_px)


@dataclass
class Look:
    """How a frame is spoiled after the exact render."""
    blur: float = 0.8       # Gaussian σ [px]
    noise: float = 2.0      # σ [grey levels]
    jpeg: int = 0           # quality, 0 = none
    gain: float = 1.0       # exposure
    offset: float = 0.0


def render(sc: Scene, K: np.ndarray, size: Tuple[int, int], C_cv: np.ndarray, p_c: np.ndarray, look: Look,
           rng: np.random.Generator, ground_m_per_px: float = 0.05) -> Tuple[np.ndarray, np.ndarray]:
    """A grey frame of the ground plane (down = 0) seen by camera C_cv at p_c (NED), with the marker
    centred on the origin, and the marker's exact corners [px]. The marker's window is rendered
    SS× supersampled, the rest of the frame (texture only, no truth) at 1×."""
    W, H = size
    Hg = K @ np.c_[C_cv[:, 0], C_cv[:, 1], -C_cv @ p_c]  # ground (n, e, 1) -> image
    Ht = Hg @ texture_to_ground(ground_m_per_px, sc.ground.shape[0])
    Hp = Hg @ texture_to_ground(sc.m_per_px, sc.patch.shape[0])
    p = np.c_[sc.patch_corners, np.ones(4)] @ Hp.T
    corners = p[:, :2] / p[:, 2:]
    img = cv2.warpPerspective(sc.ground, Ht, (W, H), flags=cv2.INTER_LINEAR,
                              borderMode=cv2.BORDER_REFLECT_101).astype(np.float32)
    side = np.linalg.norm(corners - np.roll(corners, -1, axis=0), axis=1).mean()
    lo = np.clip(np.floor(corners.min(0) - 0.5 * side - 8), 0, [W, H]).astype(int)
    hi = np.clip(np.ceil(corners.max(0) + 0.5 * side + 8), 0, [W, H]).astype(int)
    w, h = hi - lo
    if w > 0 and h > 0:
        up = np.array([[SS, 0, (SS - 1) / 2 - SS * lo[0]], [0, SS, (SS - 1) / 2 - SS * lo[1]], [0, 0, 1.0]])
        big = cv2.warpPerspective(sc.ground, up @ Ht, (SS * w, SS * h), flags=cv2.INTER_LINEAR,
                                  borderMode=cv2.BORDER_REFLECT_101)
        cv2.warpPerspective(sc.patch, up @ Hp, (SS * w, SS * h), dst=big, flags=cv2.INTER_LINEAR,
                            borderMode=cv2.BORDER_TRANSPARENT)
        img[lo[1]:hi[1], lo[0]:hi[0]] = cv2.resize(big, (w, h), interpolation=cv2.INTER_AREA)
    img = img * look.gain + look.offset
    if look.blur > 0:
        img = cv2.GaussianBlur(img, (0, 0), look.blur)
    img = np.clip(img + rng.normal(0.0, look.noise, img.shape).astype(np.float32) + 0.5, 0, 255).astype(np.uint8)
    if look.jpeg:
        img = cv2.imdecode(cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, look.jpeg])[1], cv2.IMREAD_GRAYSCALE)
    return img, corners


def intrinsics(size: Tuple[int, int], hfov_deg: float) -> np.ndarray:
    W, H = size
    f = (W / 2) / math.tan(math.radians(hfov_deg) / 2)
    return np.array([[f, 0, (W - 1) / 2], [0, f, (H - 1) / 2], [0, 0, 1.0]])


def oblique_pose(rng: np.random.Generator, tilt_deg: float) -> np.ndarray:
    """C_cv of a camera whose optical axis is tilted tilt_deg from the vertical, any heading and roll."""
    tilt = math.radians(tilt_deg)
    az = rng.uniform(0, 2 * math.pi)
    z = np.array([math.sin(tilt) * math.cos(az), math.sin(tilt) * math.sin(az), math.cos(tilt)])
    x = np.cross(z, rng.normal(size=3))
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z])


def posed_frame(sc: Scene, K: np.ndarray, size: Tuple[int, int], side_px: float, tilt_deg: float,
                look: Look, rng: np.random.Generator, spread: float = 0.3) -> Tuple[np.ndarray, np.ndarray]:
    """A frame showing the marker ~side_px a side at a seeded pose, somewhere near the image centre."""
    W, H = size
    C_cv = oblique_pose(rng, tilt_deg)
    uv0 = np.array([K[0, 2], K[1, 2]]) + rng.uniform(-spread, spread, 2) * np.maximum((W - 3 * side_px, H - 3 * side_px), 0)
    ray = C_cv.T @ np.linalg.solve(K, np.r_[uv0, 1.0])
    ray /= np.linalg.norm(ray)
    rng_m = K[0, 0] * SIDE / side_px
    for _ in range(4):  # scale the range until the mean projected side is side_px
        p_c = -rng_m * ray
        Hp = K @ np.c_[C_cv[:, 0], C_cv[:, 1], -C_cv @ p_c] @ texture_to_ground(sc.m_per_px, sc.patch.shape[0])
        p = np.c_[sc.patch_corners, np.ones(4)] @ Hp.T
        c = p[:, :2] / p[:, 2:]
        rng_m *= np.linalg.norm(c - np.roll(c, -1, axis=0), axis=1).mean() / side_px
    p_c = -rng_m * ray
    return render(sc, K, size, C_cv, p_c, look, rng, ground_m_per_px=1.5 * SIDE / side_px)


def random_look(rng: np.random.Generator) -> Look:
    return Look(blur=rng.uniform(0.5, 1.2), noise=rng.uniform(1.0, 3.0), jpeg=int(rng.choice([0, 80, 90])),
                gain=rng.uniform(0.6, 1.2), offset=rng.uniform(-10, 20))


# ---- detectors -------------------------------------------------------------------------------------

def cv2_default(refinement: Optional[int] = None) -> Callable[[np.ndarray], Optional[np.ndarray]]:
    """cv2.aruco's defaults (pip's opencv: another OpenCV than relalt's), corners of MARKER_ID;
    `refinement` a cv2.aruco.CORNER_REFINE_* instead of the default (none)."""
    params = cv2.aruco.DetectorParameters()
    if refinement is not None:
        params.cornerRefinementMethod = refinement
    det = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11), params)

    def run(img: np.ndarray, _pred: Optional[np.ndarray] = None) -> Optional[np.ndarray]:
        corners, ids, _ = det.detectMarkers(img)
        if ids is None:
            return None
        for c, i in zip(corners, ids.ravel()):
            if i == MARKER_ID:
                return c.reshape(4, 2).astype(float)
        return None
    return run


def relalt_detect(**kw) -> Callable[[np.ndarray, Optional[np.ndarray]], Optional[np.ndarray]]:
    def run(img: np.ndarray, _pred: Optional[np.ndarray] = None) -> Optional[np.ndarray]:
        return relalt.detect_markers(img, DICTIONARY, **kw).find(MARKER_ID)
    return run


def relalt_find(**kw) -> Callable[[np.ndarray, Optional[np.ndarray]], Optional[np.ndarray]]:
    def run(img: np.ndarray, pred: Optional[np.ndarray] = None) -> Optional[np.ndarray]:
        return relalt.find_marker(img, DICTIONARY, MARKER_ID, pred, **kw).corners
    return run


def relalt_find_absent(**kw) -> Callable[[np.ndarray, Optional[np.ndarray]], Optional[np.ndarray]]:
    """find_marker asked for an id that is not in the frame: the cost of a frame without the marker
    (never found: its row's found column is 0)."""
    def run(img: np.ndarray, pred: Optional[np.ndarray] = None) -> Optional[np.ndarray]:
        return relalt.find_marker(img, DICTIONARY, MARKER_ID + 1, pred, **kw).corners
    return run


def apriltag3_find(decimate: float = 2.0, refine: bool = False) -> Callable[[np.ndarray, Optional[np.ndarray]], Optional[np.ndarray]]:
    """The AprilTag 3 library on the whole frame (one thread); with `refine`, its corners are
    find_marker's prediction (the window search and edge refinement at full resolution), kept
    where the window search misses (as find_marker does after its own full-frame search)."""
    det = apriltag3.AprilTag3(APRILTAG3, decimate=decimate)
    window = relalt_find()

    def run(img: np.ndarray, _pred: Optional[np.ndarray] = None) -> Optional[np.ndarray]:
        got = det.detect(img).get(MARKER_ID)
        if not refine or got is None:
            return got
        refined = window(img, got)
        return got if refined is None else refined
    return run


APRILTAG3 = apriltag3.load()
#: Measured only where the library is installed (Debian's libapriltag3).
APRILTAG3_CONFIGS = [
    ("AprilTag 3 library, decimate 1 (whole frame)", apriltag3_find, dict(decimate=1.0), False),
    ("AprilTag 3 library, decimate 2 (whole frame)", apriltag3_find, dict(decimate=2.0), False),
    ("AprilTag 3 library decimate 2, then find_marker's window", apriltag3_find, dict(refine=True), False),
] if APRILTAG3 is not None else []

#: The configurations measured by `choose`: (name, detector, uses the prediction).
CONFIGS: List[Tuple[str, Callable[..., Callable], dict, bool]] = [
    ("cv2.aruco defaults (pip)", lambda: cv2_default(), {}, False),
    ("detect_markers apriltag (full res)", relalt_detect, {}, False),
    ("detect_markers apriltag, decimate 2", relalt_detect, dict(apriltag_decimate=2.0), False),
    ("detect_markers classic + subpix", relalt_detect, dict(refinement="subpix"), False),
    ("detect_markers classic + contour", relalt_detect, dict(refinement="contour"), False),
    ("detect_markers ArUco3 + contour", relalt_detect, dict(refinement="contour", aruco3=True), False),
    ("find_marker window, contour", relalt_find, dict(refinement="contour", large_side=1e5), True),
    ("find_marker window, subpix", relalt_find, dict(refinement="subpix", large_side=1e5), True),
    ("find_marker window 48 px, apriltag", relalt_find, dict(large_side=1e5), True),
    ("find_marker window 64 px, apriltag", relalt_find, dict(window_side=64.0, large_side=1e5), True),
    ("find_marker window 96 px, apriltag", relalt_find, dict(window_side=96.0, large_side=1e5), True),
    ("find_marker window 48 px, apriltag, no full-res refine", relalt_find,
     dict(refine_cell_fraction=0.0, large_side=1e5), True),
    ("find_marker window 48 px, subpix from 30 px, else apriltag (default)", relalt_find, {}, True),
] + APRILTAG3_CONFIGS


def predicted(corners: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A prediction as a tracker gives it: the truth moved by a few px (common) plus per-corner jitter."""
    side = np.linalg.norm(corners - np.roll(corners, -1, axis=0), axis=1).mean()
    return corners + rng.uniform(-1, 1, 2) * (0.1 * side + 3.0) + rng.normal(0, 0.5, (4, 2))


@dataclass
class Tally:
    found: int = 0
    tried: int = 0
    errors: List[np.ndarray] = field(default_factory=list)  # (4, 2) corner offsets of the found
    ms: List[float] = field(default_factory=list)

    def add(self, got: Optional[np.ndarray], truth: np.ndarray, ms: float) -> None:
        self.tried += 1
        self.ms.append(ms)
        if got is not None:
            self.found += 1
            self.errors.append(got - truth)

    def mean_error(self) -> float:
        return float(np.mean([np.linalg.norm(e, axis=1).mean() for e in self.errors])) if self.errors else math.nan

    def offset(self) -> np.ndarray:
        return np.mean(np.concatenate(self.errors), axis=0) if self.errors else np.full(2, math.nan)

    def row(self) -> str:
        du, dv = self.offset()
        return (f"{self.found}/{self.tried} | {self.mean_error():.3f} | ({du:+.2f}, {dv:+.2f}) | "
                f"{np.median(self.ms):.2f}")


def timed(run: Callable, img: np.ndarray, pred: Optional[np.ndarray]) -> Tuple[Optional[np.ndarray], float]:
    """The detector's result and its CPU time [ms] (all threads): the cost on one core, which the
    wall time on a shared machine is not (other processes' load inflated it 2-5× between runs)."""
    t0 = time.process_time()
    got = run(img, pred)
    return got, 1e3 * (time.process_time() - t0)


# ---- choose ----------------------------------------------------------------------------------------

CHOOSE_SIZES = (16, 20, 24, 30, 40, 60, 100, 200)
CHOOSE_TILTS = (0.0, 30.0, 45.0, 60.0)


def choose_study(poses: int, seed: int = 23) -> Dict[Tuple[str, str], Tally]:
    """(config, size class) -> Tally on rendered 640×480 frames, and (config, 'photo') on ViSP's photo."""
    rng = np.random.default_rng(seed)
    sc = scene()
    size = (640, 480)
    K = intrinsics(size, 60.0)
    runs = [(name, make(**kw) if kw else make(), pred) for name, make, kw, pred in CONFIGS]
    out: Dict[Tuple[str, str], Tally] = {}
    for s in CHOOSE_SIZES:
        for k in range(poses):
            img, truth = posed_frame(sc, K, size, s, CHOOSE_TILTS[k % len(CHOOSE_TILTS)], random_look(rng), rng)
            pr = predicted(truth, rng)
            cls = "16–24 px" if s < 30 else "≥ 30 px"
            for name, run, use_pred in runs:
                got, ms = timed(run, img, pr if use_pred else None)
                out.setdefault((name, cls), Tally()).add(got, truth, ms)
    photo = photo_truth()
    if photo is not None:
        img, tags = photo
        for name, run, use_pred in runs:
            for tag_id, truth in tags.items():
                got, ms = timed(photo_run(run, tag_id), img, predicted(truth, rng) if use_pred else None)
                out.setdefault((name, "photo"), Tally()).add(got, truth, ms)
    return out


def photo_truth() -> Optional[Tuple[np.ndarray, Dict[int, np.ndarray]]]:
    """ViSP's AprilTag photo and its published corners, in relalt's order and pixel convention
    (the published ones are the AprilTag library's: pixel centres at +0.5, counter-clockwise
    from the print's top-right; docs/markers.md)."""
    d = os.path.join(VISP, "AprilTag")
    img = cv2.imread(os.path.join(d, "AprilTag.pgm"), cv2.IMREAD_GRAYSCALE)
    path = os.path.join(d, "ground_truth_detection.txt")
    if img is None or not os.path.exists(path):
        return None
    with open(path) as fh:
        lines = [x for x in fh.read().split("\n") if x.strip()]
    tags: Dict[int, np.ndarray] = {}
    for i in range(0, len(lines), 5):  # "36h11_id:_8", then four rows "v u"
        uv = np.array([[float(x) for x in lines[i + 1 + k].split()][::-1] for k in range(4)]) - 0.5
        tags[int(lines[i].rsplit("_", 1)[1])] = uv[[(1 - k) % 4 for k in range(4)]]
    return img, tags


def photo_run(run: Callable, tag_id: int) -> Callable:
    """A detector of one of the photo's tags: MARKER_ID swapped for tag_id."""
    def go(img: np.ndarray, pred: Optional[np.ndarray]) -> Optional[np.ndarray]:
        global MARKER_ID
        keep, MARKER_ID = MARKER_ID, tag_id
        try:
            return run(img, pred)
        finally:
            MARKER_ID = keep
    return go


def print_choose(t: Dict[Tuple[str, str], Tally]) -> None:
    print("\n## Detector configurations: found | mean corner error px | mean offset (du, dv) px | median CPU ms per call\n")
    classes = ("16–24 px", "≥ 30 px", "photo")
    print("| configuration | " + " | ".join(f"{c}: found, err, offset, ms" for c in classes) + " |")
    print("|---|" + "---|" * len(classes))
    for name, *_ in CONFIGS:
        print(f"| {name} | " + " | ".join(t[(name, c)].row() if (name, c) in t else "—" for c in classes) + " |")


# ---- speed -----------------------------------------------------------------------------------------

SPEED_SIZES = ((640, 480), (1920, 1080))
SPEED_SIDES = (24, 40, 80, 160)


def speed_study(frames: int, seed: int = 24) -> Dict[Tuple[str, Tuple[int, int]], Tally]:
    rng = np.random.default_rng(seed)
    sc = scene()
    runs = [("find_marker, marker in view (predicted)", relalt_find(), True),
            ("find_marker, full-frame search (default)", relalt_find(), False),
            ("find_marker, full-frame search, one pass at contrast 30",
             relalt_find(full_frame_apriltag_first_contrast=0), False),
            ("find_marker, full-frame search, marker absent (another id asked for)", relalt_find_absent(), False),
            ("find_marker, full-frame search, OpenCV's", relalt_find(full_frame_apriltag_library=False), False),
            ("find_marker, full-frame search, OpenCV's scaled to ≤ 960 px",
             relalt_find(full_frame_apriltag_library=False, full_frame_max_side=960), False),
            ("detect_markers default", relalt_detect(), False),
            ("cv2.aruco defaults (pip)", cv2_default(), False)]
    runs += [(name, make(**kw), pred) for name, make, kw, pred in APRILTAG3_CONFIGS]
    out: Dict[Tuple[str, Tuple[int, int]], Tally] = {}
    for size in SPEED_SIZES:
        K = intrinsics(size, 70.0)
        for k in range(frames):
            img, truth = posed_frame(sc, K, size, SPEED_SIDES[k % len(SPEED_SIDES)], 20.0 * (k % 3), random_look(rng), rng)
            pr = predicted(truth, rng)
            for name, run, use_pred in runs:
                if name.startswith("detect_markers") and size[0] > 1000 and k >= 3:
                    continue  # ~0.5 s a frame: three are enough to show it
                got, ms = timed(run, img, pr if use_pred else None)
                out.setdefault((name, size), Tally()).add(got, truth, ms)
    return out


def print_speed(t: Dict[Tuple[str, Tuple[int, int]], Tally]) -> None:
    print("\n## Per-frame detection: found | mean corner error px | mean offset px | median CPU ms (p90)\n")
    print("| detector | " + " | ".join(f"{w}×{h}" for w, h in SPEED_SIZES) + " |")
    print("|---|" + "---|" * len(SPEED_SIZES))
    names = list(dict.fromkeys(n for n, _ in t))
    for name in names:
        cells = []
        for size in SPEED_SIZES:
            x = t.get((name, size))
            cells.append("—" if x is None else f"{x.row()} ({np.percentile(x.ms, 90):.2f})")
        print(f"| {name} | " + " | ".join(cells) + " |")


# ---- descent ---------------------------------------------------------------------------------------

DESCENT_SIZE = (1280, 720)
DESCENT_HFOV = 70.0
DESCENT_FRAMES = 200
DESCENT_FPS = 10.0
DESCENT_ATTITUDE_NOISE = math.radians(0.3)


@dataclass
class Descent:
    frames: List[np.ndarray]
    h: np.ndarray               # true camera height above the pad [m]
    side_px: np.ndarray         # the marker's mean side in each frame [px]
    euler_true: np.ndarray      # (n, 3) roll, pitch, yaw [rad]
    euler_told: np.ndarray      # what the telemetry says (the truth + noise)
    p_ned: np.ndarray           # camera positions


def wander(ph: np.ndarray, t: np.ndarray, h: np.ndarray, drift: float) -> Tuple[np.ndarray, ...]:
    """A hand-held flight's roll, pitch (≤ ~2.5°), yaw (0.3 rad + 0.05 rad/s) and north, east
    (drift·h about the pad) at times t, heights h, from six phases ph."""
    roll = math.radians(2.0) * np.sin(0.7 * t + ph[0]) + math.radians(0.5) * np.sin(2.3 * t + ph[1])
    pitch = math.radians(2.0) * np.sin(0.5 * t + ph[2]) + math.radians(0.5) * np.sin(1.9 * t + ph[3])
    yaw = 0.3 + 0.05 * t
    return roll, pitch, yaw, drift * h * np.sin(0.3 * t + ph[4]), drift * h * np.cos(0.4 * t + ph[5])


def descent(seed: int, frames: int = DESCENT_FRAMES, h_start: float = 30.0, h_end: float = 3.0,
            ground_photo: str = "aero1.jpg") -> Descent:
    """A nadir camera (fixed mount, looking down) descending h_start → h_end [m] over the pad with a
    hand-held wander of attitude (≤ ~3°) and position, mild blur, sensor noise, JPEG 85, over
    opencv-doc's `ground_photo`."""
    rng = np.random.default_rng(seed)
    sc = scene(ground_photo)
    K = intrinsics(DESCENT_SIZE, DESCENT_HFOV)
    t = np.arange(frames) / DESCENT_FPS
    h = h_start * (h_end / h_start) ** (np.arange(frames) / (frames - 1))  # constant relative descent rate
    roll, pitch, yaw, north, east = wander(rng.uniform(0, 2 * math.pi, 6), t, h, 0.15)
    out = Descent([], h, np.zeros(frames), np.c_[roll, pitch, yaw], np.zeros((frames, 3)), np.c_[north, east, -h])
    out.euler_told = out.euler_true + rng.normal(0, DESCENT_ATTITUDE_NOISE, (frames, 3))
    for k in range(frames):
        C_cv = relalt.camera_from_ned(roll[k], pitch[k], yaw[k], 0.0, math.pi / 2)
        img, c = render(sc, K, DESCENT_SIZE, C_cv, out.p_ned[k], Look(blur=0.7, noise=2.0, jpeg=85), rng,
                        ground_m_per_px=0.03)
        out.frames.append(img)
        out.side_px[k] = np.linalg.norm(c - np.roll(c, -1, axis=0), axis=1).mean()
    return out


def run_descent(d: Descent, redetect_every: int, search: bool,
                detector: Optional[Callable] = None) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """h of each frame from relalt.Pipeline (NaN where none), whether it was bridged, ms per frame.
    With `detector` (image → (4, 2) corners or None) its corners go to Pipeline.process_points: the
    same estimate, filter and IMU attitude, the corners from another detector."""
    K = intrinsics(DESCENT_SIZE, DESCENT_HFOV)
    s = SIDE
    pipe = relalt.Pipeline(relalt.Intrinsics(K[0, 0], K[1, 1], K[0, 2], K[1, 2]),
                           shape=[[0, 0], [s, 0], [s, s], [0, s]], redetect_every=redetect_every,
                           pixel_sigma=0.15, attitude_sigma=DESCENT_ATTITUDE_NOISE,
                           min_p_value=1e-3 if detector is None else 0.0)  # another detector's corners: every frame's h
    if detector is None:
        pipe.set_marker(DICTIONARY, MARKER_ID, search=search)
    n = len(d.frames)
    for k in range(n):
        pipe.add_telemetry(k / DESCENT_FPS, euler=d.euler_told[k], elevation=math.pi / 2, position_ned=d.p_ned[k])
    pipe.add_telemetry(n / DESCENT_FPS, euler=d.euler_told[-1], elevation=math.pi / 2, position_ned=d.p_ned[-1])
    h = np.full(n, math.nan)
    bridged = np.zeros(n, bool)
    ms = np.zeros(n)
    for k in range(n):
        t0 = time.process_time()
        if detector is not None:
            c = detector(d.frames[k])
            r = pipe.process_points(k / DESCENT_FPS, c) if c is not None else None
        else:
            r = pipe.process(k / DESCENT_FPS, d.frames[k]) if pipe.started else pipe.start_detect(k / DESCENT_FPS, d.frames[k])
        ms[k] = 1e3 * (time.process_time() - t0)
        if r is not None and r.has_estimate:
            h[k] = r.altitude
        bridged[k] = r is not None and r.bridged
    return h, bridged, ms


@dataclass
class DescentFigures:
    with_h: int
    frames: int
    median: float
    p95: float
    max: float
    small: float  # median while the marker is 16–30 px
    bridged: int
    ms: float

    def row(self) -> str:
        pct = lambda x: f"{100 * x:.2f} %"
        return (f"{self.with_h}/{self.frames} | {pct(self.median)} | {pct(self.p95)} | {pct(self.max)} | "
                f"{pct(self.small)} | {self.bridged} | {self.ms:.1f}")


def descent_figures(d: Descent, h: np.ndarray, bridged: np.ndarray, ms: np.ndarray) -> DescentFigures:
    ok = np.isfinite(h)
    e = np.abs(h[ok] - d.h[ok]) / d.h[ok]
    small = ok & (d.side_px >= 16) & (d.side_px <= 30)
    es = np.abs(h[small] - d.h[small]) / d.h[small]
    return DescentFigures(int(ok.sum()), len(h), float(np.median(e)), float(np.percentile(e, 95)), float(e.max()),
                          float(np.median(es)) if es.size else math.nan, int(bridged.sum()), float(np.median(ms)))


DESCENT_METHODS = (("relalt Pipeline, every frame (redetect_every=1, find_marker)", 1, True, None),
                   ("relalt Pipeline, detect_markers every 10th frame, tracked between", 10, False, None),
                   ("cv2.aruco defaults (pip) every frame → Pipeline.process_points", 1, False, cv2_default),
                   ("cv2.aruco, APRILTAG corner refinement (pip) every frame → Pipeline.process_points", 1, False,
                    lambda: cv2_default(cv2.aruco.CORNER_REFINE_APRILTAG)))


def descent_study(seeds: Sequence[int], frames: int = DESCENT_FRAMES,
                  ground_photo: str = "aero1.jpg") -> Dict[Tuple[str, int], DescentFigures]:
    out = {}
    for seed in seeds:
        d = descent(seed, frames, ground_photo=ground_photo)
        for name, every, search, baseline in DESCENT_METHODS:
            out[(name, seed)] = descent_figures(d, *run_descent(d, every, search, baseline() if baseline else None))
    return out


def print_descent(t: Dict[Tuple[str, int], DescentFigures], ground_photo: str = "aero1.jpg") -> None:
    print(f"\n## Landing descent, 1280×720, 30 m → 3 m, 0.5 m tag over {ground_photo}: |Δh|/h\n")
    print("| method | seed | frames with h | median | p95 | max | median, marker 16–30 px | bridged | CPU ms/frame |")
    print("|---|---|---|---|---|---|---|---|---|")
    for (name, seed), f in t.items():
        print(f"| {name} | {seed} | {f.row()} |")


# ---- pad: several markers through the hand-over from far to near ----------------------------------

PAD_H = (25.0, 1.2)          # descent [m]
PAD_FRAMES = 200
PAD_M_PER_PX = 0.003125      # the pad's texture: marker edges on texel edges
PAD_MAT = 2.6                # the white mat's side [m], centred on the pad origin
#: (id, side [m], x, y [m]) in the pad frame (pad.hpp): x towards the top of the prints (north at
#: yaw 0), y to their right. The big marker beside the landing point (the origin), two small ones
#: around it: near the ground the big one leaves the frame, the small ones stay.
PAD_MARKERS = ((0, 0.8, 0.0, 0.75), (1, 0.15, 0.2, -0.2), (2, 0.15, -0.2, -0.2))


@dataclass
class PadDescent:
    frames: List[np.ndarray]
    h: np.ndarray                 # true camera height above the pad [m]
    corners: np.ndarray           # (n, markers, 4, 2) exact corners [px]
    visible: np.ndarray           # (n, markers) all four corners in the frame
    side_px: np.ndarray           # (n, markers) mean side [px]
    euler_told: np.ndarray
    p_ned: np.ndarray


def pad_patch(markers: Sequence[Tuple[int, float, float, float]] = PAD_MARKERS) -> Tuple[np.ndarray, np.ndarray]:
    """The pad as a texture (marker_comparison.texture_to_ground's axes: column east, row south,
    centred on the pad origin): white 235 mat, markers black 20 / white 235 drawn cell by cell.
    Returns it and every marker's outer corners in texture pixels (pixel centres at integers),
    (markers, 4, 2), markers.hpp's order."""
    m = PAD_M_PER_PX
    n = int(round(PAD_MAT / m))
    c = (n - 1) / 2
    tex = np.full((n, n), 235, np.uint8)
    corners = []
    for mid, side, x, y in markers:
        bits = relalt.marker_bitmap(DICTIONARY, mid)
        k = bits.shape[0]
        cell = int(round(side / k / m))
        assert abs(cell * k * m - side) < 1e-9, "a marker's cells must be whole texels"
        r0, c0 = int(round(c - (x + side / 2) / m + 0.5)), int(round(c + (y - side / 2) / m + 0.5))
        tex[r0:r0 + k * cell, c0:c0 + k * cell] = np.where(np.kron(bits, np.ones((cell, cell), np.uint8)) > 0, 235, 20)
        a0, a1, b0, b1 = c0 - 0.5, c0 + k * cell - 0.5, r0 - 0.5, r0 + k * cell - 0.5
        corners.append([[a0, b0], [a1, b0], [a1, b1], [a0, b1]])
    return tex, np.array(corners)


def pad_descent(seed: int, frames: int = PAD_FRAMES, h_start: float = PAD_H[0], h_end: float = PAD_H[1],
                markers: Sequence[Tuple[int, float, float, float]] = PAD_MARKERS) -> PadDescent:
    """descent()'s camera (nadir, attitude wander, 0.3° attitude noise, blur, noise, JPEG 85) over
    the pad, heading 0.3 rad + 0.05 rad/s, down to h_end, wandering by 0.1·h around the landing point."""
    rng = np.random.default_rng(seed)
    ground = marker_comparison.ground_texture()[0]
    tex, tex_corners = pad_patch(markers)
    K = intrinsics(DESCENT_SIZE, DESCENT_HFOV)
    W, H = DESCENT_SIZE
    t = np.arange(frames) / DESCENT_FPS
    h = h_start * (h_end / h_start) ** (np.arange(frames) / (frames - 1))
    roll, pitch, yaw, north, east = wander(rng.uniform(0, 2 * math.pi, 6), t, h, 0.1)
    nm = len(markers)
    out = PadDescent([], h, np.zeros((frames, nm, 4, 2)), np.zeros((frames, nm), bool), np.zeros((frames, nm)),
                     np.c_[roll, pitch, yaw] + rng.normal(0, DESCENT_ATTITUDE_NOISE, (frames, 3)), np.c_[north, east, -h])
    sc = Scene(ground, tex, tex_corners.reshape(-1, 2)[[0, 1, 2, 3]], PAD_M_PER_PX)
    n_tex = tex.shape[0]
    outline = np.array([[-0.5, -0.5], [n_tex - 0.5, -0.5], [n_tex - 0.5, n_tex - 0.5], [-0.5, n_tex - 0.5]])
    sc.patch_corners = outline  # the supersampled window: around the whole mat
    for k in range(frames):
        C_cv = relalt.camera_from_ned(roll[k], pitch[k], yaw[k], 0.0, math.pi / 2)
        img, _ = render(sc, K, DESCENT_SIZE, C_cv, out.p_ned[k], Look(blur=0.7, noise=2.0, jpeg=85), rng,
                        ground_m_per_px=0.03)
        Hp = K @ np.c_[C_cv[:, 0], C_cv[:, 1], -C_cv @ out.p_ned[k]] @ texture_to_ground(PAD_M_PER_PX, n_tex)
        p = np.c_[tex_corners.reshape(-1, 2), np.ones(4 * nm)] @ Hp.T
        c = (p[:, :2] / p[:, 2:]).reshape(nm, 4, 2)
        out.corners[k] = c
        out.visible[k] = ((c[..., 0] >= 0) & (c[..., 0] <= W - 1) & (c[..., 1] >= 0) & (c[..., 1] <= H - 1)).all(axis=1)
        out.side_px[k] = np.linalg.norm(c - np.roll(c, -1, axis=1), axis=2).mean(axis=1)
        out.frames.append(img)
    return out


def run_pad(d: PadDescent, use: Sequence[int], markers: Sequence[Tuple[int, float, float, float]] = PAD_MARKERS):
    """h, σ_h and the markers used per frame (NaN / 0 where none) of relalt.PadTracker + estimate_pad
    over the markers `use` (indices into `markers`), the telemetry's attitude and position; CPU ms."""
    K = intrinsics(DESCENT_SIZE, DESCENT_HFOV)
    Ki = relalt.Intrinsics(K[0, 0], K[1, 1], K[0, 2], K[1, 2])
    pad = relalt.MarkerPad([(markers[i][0], markers[i][1], markers[i][2], markers[i][3]) for i in use])
    tracker = relalt.PadTracker(DICTIONARY, pad)
    n = len(d.frames)
    h, sigma, ms = np.full(n, math.nan), np.full(n, math.nan), np.zeros(n)
    used = np.zeros((n, len(use)), bool)
    err_px = []
    att_cov = np.eye(3) * DESCENT_ATTITUDE_NOISE ** 2
    for k in range(n):
        t0 = time.process_time()
        f = tracker.find(d.frames[k])
        if f.n_found:
            C_cv = relalt.camera_from_ned(*d.euler_told[k], 0.0, math.pi / 2)
            try:
                e = relalt.estimate_pad(pad, f.corners, Ki, C_cv, camera_ned=d.p_ned[k], pixel_sigma=0.15,
                                        attitude_cov=att_cov)
                h[k], sigma[k] = e.altitude, e.altitude_sigma
                used[k, e.markers_used] = True
            except ValueError:
                pass
        ms[k] = 1e3 * (time.process_time() - t0)
        for j, i in enumerate(use):
            if f.found[j]:
                err_px.append(np.linalg.norm(f.corners[j] - d.corners[k, i], axis=1).mean())
    return h, sigma, used, ms, np.array(err_px)


@dataclass
class PadFigures:
    name: str
    with_h: int
    frames: int
    phases: Dict[str, Tuple[int, int, float, float]]   # phase -> (frames with h, frames, median, p95 |Δh|/h)
    handover_step: float      # max |step| of h/h_true over the frames where the markers used change
    neighbour_p95: float      # p95 |step| over the 20 frames either side of them
    neighbour_rms: float
    corner_px: float
    z_rms: float              # rms((h − h_true)/σ_h)
    ms: float

    def row(self) -> str:
        pct = lambda x: "—" if not math.isfinite(x) else f"{100 * x:.2f} %"
        cells = [f"{a}/{b}, {pct(m)}, {pct(p)}" for a, b, m, p in self.phases.values()]
        return (f"{self.name} | {self.with_h}/{self.frames} | " + " | ".join(cells) +
                f" | {pct(self.handover_step)} | {pct(self.neighbour_p95)} | {self.z_rms:.2f} | {self.corner_px:.3f} | {self.ms:.1f}")


def pad_phases(d: PadDescent) -> Dict[str, np.ndarray]:
    """Far: the small markers under 16 px; between: both in view; near: the big one not all in the frame."""
    small = d.side_px[:, 1:].min(axis=1)
    near = ~d.visible[:, 0]
    far = (small < 16) & ~near
    return {"far (small < 16 px)": far, "both in view": ~far & ~near, "near (big one out of the frame)": near}


def pad_figures(name: str, d: PadDescent, h: np.ndarray, sigma: np.ndarray, used: np.ndarray, ms: np.ndarray,
                err_px: np.ndarray) -> PadFigures:
    ok = np.isfinite(h)
    rel = np.abs(h - d.h) / d.h
    phases = {}
    for pname, sel in pad_phases(d).items():
        e = rel[sel & ok]
        phases[pname] = (int((sel & ok).sum()), int(sel.sum()), float(np.median(e)) if e.size else math.nan,
                         float(np.percentile(e, 95)) if e.size else math.nan)
    # Steps of h/h_true between consecutive frames with h (the descent itself taken out).
    r = h / d.h - 1.0
    both = ok[1:] & ok[:-1]
    step = np.full(len(h), math.nan)
    step[1:][both] = np.abs(np.diff(r))[both]
    change = np.zeros(len(h), bool)
    change[1:] = both & (used[1:] != used[:-1]).any(axis=1)
    idx = np.flatnonzero(change)
    near = np.zeros(len(h), bool)
    for i in idx:
        near[max(0, i - 20):i + 21] = True
    near &= ~change & np.isfinite(step)
    return PadFigures(name, int(ok.sum()), len(h), phases,
                      float(np.nanmax(step[idx])) if idx.size else math.nan,
                      float(np.percentile(step[near], 95)) if near.any() else math.nan,
                      float(np.sqrt(np.mean(step[near] ** 2))) if near.any() else math.nan,
                      float(err_px.mean()) if err_px.size else math.nan,
                      float(np.sqrt(np.nanmean(((h - d.h) / sigma) ** 2))) if ok.any() else math.nan,
                      float(np.median(ms)))


PAD_RUNS = (("pad: all three markers", (0, 1, 2)), ("big marker only (0.8 m)", (0,)),
            ("one small marker only (0.15 m)", (1,)))


def pad_study(seeds: Sequence[int], frames: int = PAD_FRAMES) -> Dict[Tuple[str, int], PadFigures]:
    out = {}
    for seed in seeds:
        d = pad_descent(seed, frames)
        for name, use in PAD_RUNS:
            out[(name, seed)] = pad_figures(name, d, *run_pad(d, use))
    return out


def print_pad(t: Dict[Tuple[str, int], PadFigures]) -> None:
    print(f"\n## Landing pad, 1280×720, {PAD_H[0]:g} m → {PAD_H[1]:g} m: a 0.8 m marker beside the landing point, "
          "two of 0.15 m around it\n")
    phases = next(iter(t.values())).phases if t else {}
    print("| run | seed | frames with h | " + " | ".join(f"{p}: with h, median, p95 |Δh|/h" for p in phases) +
          " | hand-over step | neighbours' p95 step | rms(err/σ_h) | corner px | CPU ms/frame |")
    print("|---|---|---|" + "---|" * len(phases) + "---|---|---|---|---|")
    for (name, seed), f in t.items():
        row = f.row().split(" | ", 1)
        print(f"| {row[0]} | {seed} | {row[1]} |")


# ---- main ------------------------------------------------------------------------------------------

def machine() -> str:
    with open("/proc/cpuinfo") as f:
        cpu = next((l.split(":", 1)[1].strip() for l in f if l.startswith("model name")), "?")
    return f"{cpu}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}; OpenCV (relalt) {relalt._core.opencv_info().get('version', '?')}, cv2 (pip) {cv2.__version__}"


def main(argv: Optional[Sequence[str]] = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("study", nargs="*", choices=("choose", "speed", "descent", "pad"), default=[])
    ap.add_argument("--quick", action="store_true", help="a smoke run: few frames")
    ap.add_argument("--frames", type=int, default=None, help="speed: frames per size (default 24; --quick 4)")
    ap.add_argument("--poses", type=int, default=None, help="choose: poses per size (default 12; --quick 2)")
    ap.add_argument("--ground", default="aero1.jpg", help="descent: the opencv-doc photo under the marker (aero3.jpg: darker)")
    a = ap.parse_args(argv)
    studies = a.study or ["choose", "speed", "descent", "pad"]
    print(f"# marker_landing{' --quick' if a.quick else ''}: {machine()}")
    out = {}
    if "choose" in studies:
        out["choose"] = choose_study(a.poses or (2 if a.quick else 12))
        print_choose(out["choose"])
    if "speed" in studies:
        out["speed"] = speed_study(a.frames or (4 if a.quick else 24))
        print_speed(out["speed"])
    if "descent" in studies:
        out["descent"] = descent_study((1,) if a.quick else (1, 2, 3), 60 if a.quick else DESCENT_FRAMES, a.ground)
        print_descent(out["descent"], a.ground)
    if "pad" in studies:
        out["pad"] = pad_study((1,) if a.quick else (1, 2, 3), 60 if a.quick else PAD_FRAMES)
        print_pad(out["pad"])
    return out


if __name__ == "__main__":
    main()
