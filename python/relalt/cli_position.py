"""``relalt run`` on telemetry without a position everywhere (no GPS fix, an indoor or bench
flight, a log without a position topic).

h needs only the attitude, the gimbal and the pixels; the target's absolute position needs the
camera's, and so does the ground elevation here: an elevation is of a place, and without the
camera's horizontal position the run cannot say of which (the camera's altitude alone would give
a number, A_c − h, placed nowhere). So such a run is made in the camera's frame: the main pass (tracker and filter) gets a
zero position for every telemetry row, which gives h, σ_h, the target relative to the camera
and its velocity relative to the UAV on every frame. A second pass, points only (no images:
the tracked points of the main pass), gets the rows that have a position and fills the absolute
columns for the frames those cover; the others stay empty, and one line says why.
"""

from __future__ import annotations

from typing import Any, Callable, Dict, List, Tuple

import numpy as np

#: The per-frame columns that need the camera's position (frames.csv).
ABSOLUTE = ["north", "east", "down", "north_sigma", "east_sigma", "filtered_north", "filtered_east",
            "filtered_down", "raw_v_north", "raw_v_east", "filtered_v_north", "filtered_v_east",
            "filtered_v_down", "camera_north", "camera_east", "camera_down", "ground_raw", "ground_elevation",
            "ground_sigma"]
#: The target relative to the camera (NED) and its filtered velocity relative to the UAV.
RELATIVE = ["rel_north", "rel_east", "rel_down", "rel_v_north", "rel_v_east", "rel_v_down"]

#: Statuses of frames whose points were measured (the second pass replays those).
MEASURED = {"ok", "no_telemetry", "estimate_failed", "rejected", "inconsistent"}


class PointLog:
    """The observer that keeps each frame's tracked points for the second pass."""

    def __init__(self, status_name: Callable[[int], str]):
        self.status_name = status_name
        self.points: Dict[int, np.ndarray] = {}
        self.covs: Dict[int, np.ndarray] = {}  # two points: the pixel covariances the estimate used

    def observe(self, k: int, r: Any) -> None:
        if self.status_name(int(r.status)) in MEASURED:
            # A pad: every marker's corners (NaN: not found), as its process_points takes them.
            self.points[k] = np.asarray(r.pad_corners if r.n_pad_markers else r.shape_points, dtype=float).copy()
            if r.n_points == 2:
                self.covs[k] = np.asarray(r.pixel_cov, dtype=float).copy()


def add_relative(cols: Dict[str, np.ndarray], relative_frame: bool) -> None:
    """rel_*: the centroid minus the camera; rel_v_*: the filter's velocity in the camera's frame
    (only a run in that frame has it: with a position everywhere the filter is in NED)."""
    for a, b in (("north", "camera_north"), ("east", "camera_east"), ("down", "camera_down")):
        cols[f"rel_{a}"] = cols[a] - cols[b]
    for c in ("north", "east", "down"):
        cols[f"rel_v_{c}"] = cols[f"filtered_v_{c}"].copy() if relative_frame else np.full(len(cols["frame"]), np.nan)


def absolute_pass(make_pipe: Callable[[], Any], tel: Dict[str, np.ndarray], valid: np.ndarray,
                  stamps: List[float], points: PointLog, cols: Dict[str, np.ndarray],
                  result_row: Callable[..., Tuple[List[float], Any]], names: List[str]) -> int:
    """Replaces the ABSOLUTE columns of a run made in the camera's frame by those of a points-only
    pass with the rows that have a position (NaN where there is none). Returns the frames given
    an absolute position."""
    n = len(cols["frame"])
    for c in ABSOLUTE:
        cols[c] = np.full(n, np.nan)
    if not valid.any():
        return 0
    pipe = make_pipe()
    pipe.add_telemetry_table(tel["t"][valid], tel["quaternion"][valid], tel["azimuth"][valid], tel["elevation"][valid],
                             np.stack([tel["north"], tel["east"], tel["down"]], axis=1)[valid],
                             None if tel.get("altitude") is None else tel["altitude"][valid])
    prev = None
    idx = {c: names.index(c) for c in ABSOLUTE}
    done = 0
    for k in range(n):
        if k not in points.points:
            prev = None
            continue
        cov = points.covs.get(k)
        r = pipe.process_points(stamps[k], points.points[k]) if cov is None else \
            pipe.process_points(stamps[k], points.points[k], cov)
        row, prev = result_row(k, r, prev)
        if np.isfinite(row[idx["camera_north"]]):
            for c, i in idx.items():
                cols[c][k] = row[i]
            done += int(np.isfinite(row[idx["north"]]))
    return done
