"""The per-frame loop of a replay (relalt.replay, the demo): frames through a relalt.Pipeline
into the columns of frames.csv (COLUMNS), and the pictures made during that pass (contact.png,
overlay.*: RunPictures). Below relalt.replay; imports no command line module but cli_common."""

from __future__ import annotations

import math
import os
import sys
from typing import Any, Callable, Dict, Iterable, List, Optional, Sequence, Tuple

import numpy as np

from . import plots as _plots
from .cli_common import _warn

COLUMNS = [
    "frame", "time", "capture_time", "status", "u1", "v1", "u2", "v2", "state1", "state2",
    "altitude", "altitude_sigma", "north", "east", "down", "north_sigma", "east_sigma",
    "filtered_north", "filtered_east", "filtered_down",
    "raw_v_north", "raw_v_east", "filtered_v_north", "filtered_v_east", "filtered_v_down",
    "ground_raw", "ground_elevation", "ground_sigma", "camera_north", "camera_east", "camera_down",
    "chi2", "p_value", "detected",
    # A marker's corners 3 and 4 (empty for two points), and whether tracked corners bridged a
    # frame the detector missed (redetect_every 1).
    "u3", "v3", "u4", "v4", "state3", "state4", "bridged",
    # Two points: the σ of each pixel the estimate used, along its worst direction (the tracker's
    # per-frame covariance, or --pixel-sigma).
    "pixel_sigma1", "pixel_sigma2",
    # A pad of several markers (empty otherwise): the markers in this frame's fit (their count, and
    # a bitmask: bit m = the pad's m-th marker as given), those found, and the corners in the fit.
    # u1..v4 are then the first four corners in the fit.
    "n_markers", "markers_used", "markers_found", "n_corners",
]
TRUTH_COLUMNS = [
    "true_altitude", "true_north", "true_east", "true_down", "true_v_north", "true_v_east",
    "true_ground_elevation", "true_u1", "true_v1", "true_u2", "true_v2",
]


def _progress(total: Optional[int], desc: str, unit: str = "frame") -> Any:
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is in the cli extra
        return None
    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, leave=False,
                disable=not sys.stderr.isatty())


Observer = Callable[[int, np.ndarray, Any], None]


def run_frames(pipe: Any, frames: Iterable[Tuple[float, np.ndarray]], seeds: Optional[np.ndarray],
               total: Optional[int], desc: str, observe: Optional[Observer] = None,
               first_index: int = 0) -> Dict[str, np.ndarray]:
    """Feeds (stamp, image) pairs through the pipeline (the first starts the tracker at seeds;
    seeds None: the pipeline's detector finds the target, in the first frame that shows it);
    returns the per-frame columns (COLUMNS) as arrays. observe(k, image, result), if given, sees
    every frame after the pipeline (it only reads: the numbers do not depend on it). The
    'frame' column counts from first_index (the video's frame number of the first frame)."""
    rows: List[List[float]] = []
    bar = _progress(total, desc)
    prev: Optional[Tuple[float, np.ndarray]] = None
    try:
        for k, (t, img) in enumerate(frames):
            if seeds is None:
                r = pipe.process(t, img) if pipe.started else pipe.start_detect(t, img)
            else:
                r = pipe.start(t, img, seeds) if k == 0 else pipe.process(t, img)
            if observe is not None:
                observe(k, img, r)
            row, prev = result_row(first_index + k, r, prev)
            rows.append(row)
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    a = np.array(rows, dtype=float).reshape(-1, len(COLUMNS))
    return {name: a[:, i] for i, name in enumerate(COLUMNS)}


def result_row(k: int, r: Any, prev: Optional[Tuple[float, np.ndarray]]) -> Tuple[List[float], Any]:
    """Frame k's COLUMNS from its PipelineResult, and the (capture time, centroid) that the next
    frame's raw velocity differences against (None after a frame without an estimate)."""
    c = r.centroid_ned
    raw_v = (math.nan, math.nan)
    if r.has_estimate:
        if prev is not None and r.capture_time > prev[0]:
            dv = (c[:2] - prev[1]) / (r.capture_time - prev[0])
            raw_v = (dv[0], dv[1])
        prev = (r.capture_time, c[:2].copy())
    else:
        prev = None
    cov = r.centroid_cov
    p, v, cam, uv = r.position_ned, r.velocity_ned, r.camera_ned, r.points
    return [
        k, r.time, r.capture_time, int(r.status), uv[0, 0], uv[0, 1], uv[1, 0], uv[1, 1],
        int(r.states[0]), int(r.states[1]), r.altitude, r.altitude_sigma, c[0], c[1], c[2],
        math.sqrt(cov[0, 0]) if r.has_estimate else math.nan,
        math.sqrt(cov[1, 1]) if r.has_estimate else math.nan,
        p[0], p[1], p[2], raw_v[0], raw_v[1], v[0], v[1], v[2],
        r.ground_raw, r.ground_elevation, r.ground_sigma, cam[0], cam[1], cam[2],
        r.chi2, r.p_value, int(r.detected), *_more_points(r), int(r.bridged), *_pixel_sigmas(r),
        *_pad_columns(r),
    ], prev


def _pad_columns(r: Any) -> List[float]:
    """n_markers, markers_used, markers_found, n_corners of a pad's frame (NaN for other targets)."""
    if not r.n_pad_markers:
        return [math.nan] * 4
    mask = lambda idx: float(sum(1 << i for i in idx))
    return [float(r.n_markers_used), mask(r.markers_used), mask(r.markers_found), float(r.n_points)]


def _pixel_sigmas(r: Any) -> List[float]:
    """pixel_sigma1, pixel_sigma2: the square root of the largest eigenvalue of each pixel
    covariance the estimate used (NaN without an estimate)."""
    if not r.has_estimate or r.n_points != 2:
        return [math.nan, math.nan]
    return [math.sqrt(max(0.0, float(np.linalg.eigvalsh(c)[-1]))) if np.all(np.isfinite(c)) else math.nan
            for c in r.pixel_cov]


def _more_points(r: Any) -> List[float]:
    """u3, v3, u4, v4, state3, state4 of a known shape's points (NaN where it has fewer)."""
    out = [math.nan] * 6
    if r.n_points > 2:
        sp, ss = r.shape_points, r.shape_states
        for j in range(2, min(r.n_points, 4)):
            out[2 * (j - 2)], out[2 * (j - 2) + 1] = sp[j, 0], sp[j, 1]
            out[4 + j - 2] = int(ss[j])
    return out

class RunPictures:
    """contact.png and overlay.* of one run, both made during the main pass (no second decode
    pass: the run's progress bar covers them). The contact sheet's frames are kept as they go by
    (plots.FrameKeeper); the overlay is written frame by frame. Problems are one line each on
    stderr, and the rest is still written."""

    def __init__(self, out: str, fps: float, clicks: np.ndarray, total: Optional[int], contact: bool,
                 overlay: bool, codecs: Optional[Sequence[str]] = None, shown_as: Optional[str] = None):
        self.out, self.fps, self.codecs = out, fps, codecs
        self.shown_as = shown_as  # the folder `out` becomes (relalt run writes into a temporary one)
        self.clicks = None if clicks is None else np.asarray(clicks, dtype=float)
        self.keeper = _plots.FrameKeeper(total) if contact else None
        # A pad's frames have more corners than frames.csv's u1..v4: every found marker's, as the
        # overlay draws them, for the frames the contact sheet may show (by their place in the run).
        self.pad_points: Dict[int, Tuple[np.ndarray, np.ndarray]] = {}
        self.overlay = overlay
        self.writer: Any = None
        self.files: List[str] = []

    def observe(self, k: int, img: np.ndarray, r: Any) -> None:
        if self.keeper is not None:
            self.keeper.offer(k, img)
            if r.n_pad_markers and self.keeper.holds(k):
                self.pad_points[k] = _plots.result_points(r)
                if len(self.pad_points) > 4 * self.keeper.count + 2:  # the frames dropped since
                    self.pad_points = {i: v for i, v in self.pad_points.items() if self.keeper.holds(i)}
        if not self.overlay:
            return
        if self.writer is None:
            if k != 0:
                return
            try:
                self.writer = _plots.open_overlay(os.path.join(self.out, "overlay"), self.fps,
                                                  (img.shape[1], img.shape[0]), self.codecs)
            except ValueError as e:
                self._warn(f"no overlay: {e}")
                self.overlay = False
                return
        try:
            self.writer.write(_plots.draw_result(img, r, self.clicks if k == 0 else None))
        except ValueError as e:  # e.g. a folder whose images change size: keep what was written
            self._warn(f"the overlay stops at frame {k}: {e}")
            self.overlay = False

    def _warn(self, msg: str) -> None:
        _warn(msg.replace(self.out.rstrip(os.sep), self.shown_as.rstrip(os.sep)) if self.shown_as else msg)

    def finish(self, cols: Dict[str, np.ndarray]) -> List[str]:
        """Closes the overlay, writes contact.png; returns the files written."""
        if self.writer is not None:
            self.writer.close()
            msg = _plots.fallback_message(self.writer, self.codecs)
            if msg:
                self._warn(msg)
            self.files.append(self.writer.path + (os.sep if self.writer.output == "png_folder" else ""))
        if self.keeper is not None and self.keeper.frames:
            path = os.path.join(self.out, "contact.png")
            # Kept by their place in the run; the table numbers them as the video does (--start).
            kept = self.keeper.frames
            frames = {int(cols["frame"][k]): img for k, img in kept.items()}
            points = {int(cols["frame"][k]): self.pad_points[k] for k in kept if k in self.pad_points}
            _plots.contact_sheet(frames, cols, path, clicks=self.clicks, points=points or None)
            self.files.append(path)
        return self.files