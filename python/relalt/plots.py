"""Pictures of what was tracked: a contact sheet and an overlay video.

When h looks wrong, the first question is "where were the two points?". These answer it:

* :func:`contact_sheet` — the first frame with the clicked and the tracked points and the
  offset between them, then evenly spaced frames with both points' crops magnified ×4 by
  nearest neighbour (a pixel is a pixel), each labelled with frame, status, states, h and σ_h.
* :func:`write_overlay` — every frame with both points, the segment, their states, h ± σ and
  the frame's status (why there is no estimate), as a video at the input's frame rate
  (mp4v, else MJPG, else a folder of PNGs).

Marks (BGR colours in :data:`COLOURS`): a clicked point is a magenta "+" cross; a tracked point
is a circle with its centre pixel set, coloured by its state — tracking green, reacquired
orange, lost red; the segment between them is cyan when the frame has an estimate, grey
otherwise. The drawing is relalt's C++ (OpenCV, ``relalt/overlay.hpp``), shared with
``relalt run`` / ``relalt demo``: neither cv2 nor matplotlib is needed.

``table`` is the per-frame columns of ``frames.csv`` (:func:`read_table`) or of
``relalt.cli.run_frames``: ``frame, time, status, u1, v1, u2, v2, state1, state2, altitude,
altitude_sigma``. ``clicks`` are the user's two points in the table's first frame (frame 0, or the
first one a run with --start processed), ``[[u1, v1], [u2, v2]]``.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _core

#: BGR colours of the marks: click, tracking, reacquired, lost, segment, segment_no_estimate,
#: outside (crop pixels beyond the frame).
COLOURS: Dict[str, Tuple[int, int, int]] = dict(_core.OVERLAY_COLOURS)
#: Frames in a contact sheet's grid (evenly spaced, the first and the last included).
CONTACT_FRAMES = 12
#: The overlay's codecs, tried in order (mp4v → .mp4, MJPG → .avi); then PNG frames.
VIDEO_CODECS: Tuple[str, ...] = ("mp4v", "MJPG")

Table = Mapping[str, np.ndarray]
Frames = Union[Mapping[int, np.ndarray], Sequence[np.ndarray]]
_NEED = ("frame", "status", "u1", "v1", "u2", "v2", "state1", "state2", "altitude", "altitude_sigma")


def contact_indices(n: int, count: int = CONTACT_FRAMES) -> List[int]:
    """`count` evenly spaced indices of 0..n-1, the first and the last included."""
    if n <= 0:
        return []
    return sorted({int(round(x)) for x in np.linspace(0, n - 1, min(int(count), n))})


def read_table(path: str) -> Dict[str, np.ndarray]:
    """The columns of a frames.csv as float arrays (empty cells are NaN)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"{path}: empty file")
    head = rows[0]
    cols = {}
    for i, h in enumerate(head):
        try:
            cols[h] = np.array([float(r[i]) if i < len(r) and r[i] != "" else math.nan for r in rows[1:]])
        except ValueError:  # a text column (status_name): not a number to plot
            continue
    _check_table(cols)
    return cols


def _check_table(table: Table) -> None:
    missing = [c for c in _NEED if c not in table]
    if missing:
        raise ValueError(f"table is missing column(s) {', '.join(missing)} (it is frames.csv's columns)")


def _row(table: Table, k: int) -> int:
    """The table row of frame k."""
    f = np.asarray(table["frame"])
    if 0 <= k < len(f) and f[k] == k:
        return k
    hit = np.nonzero(f == k)[0]
    if hit.size == 0:
        raise ValueError(f"table has no row for frame {k}")
    return int(hit[0])


def _status_name(s: float) -> str:
    return _core.PipelineStatus(int(s)).name


def _point_count(table: Table) -> int:
    """2, or 4 when the table has a marker's corners 3 and 4 (u3 .. v4 not all empty)."""
    return 4 if all(c in table for c in ("u3", "v3", "u4", "v4", "state3", "state4")) \
        and np.isfinite(np.asarray(table["u3"], dtype=float)).any() else 2


def _points_states(table: Table, i: int, n: int) -> Tuple[List[List[float]], List[float]]:
    """Row i's n points [[u, v], ...] and states (a state never known, as in an empty cell: lost)."""
    pts = [[table[f"u{j}"][i], table[f"v{j}"][i]] for j in range(1, n + 1)]
    states = [table[f"state{j}"][i] for j in range(1, n + 1)]
    return pts, [s if np.isfinite(s) else float(_core.PointState.lost) for s in states]


def _given_points(given: Tuple[Any, Any], k: int) -> Tuple[List[List[float]], List[float]]:
    """contact_sheet's points[k] as (points, states) lists, checked."""
    p = np.asarray(given[0], dtype=float)
    s = np.asarray(given[1], dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or s.shape != (p.shape[0],):
        raise ValueError(f"points[{k}] must be ((P, 2) pixels, (P,) states), got shapes {p.shape} and {s.shape}")
    return p.tolist(), s.tolist()


def _padded(both: Sequence[Tuple[List[List[float]], List[float]]]) -> Tuple[np.ndarray, np.ndarray]:
    """(N, P, 2) points and (N, P) states, frames with fewer points padded with lost NaN points."""
    n = max(len(p) for p, _ in both)
    lost = float(_core.PointState.lost)
    pts = np.full((len(both), n, 2), np.nan)
    states = np.full((len(both), n), lost)
    for i, (p, s) in enumerate(both):
        pts[i, :len(p)] = p
        states[i, :len(s)] = s
    return pts, states


def draw_row(image: np.ndarray, table: Table, k: int, clicks: Any = None) -> np.ndarray:
    """Frame k's picture (BGR (H, W, 3) uint8) annotated from the table's row for it: both points,
    or a marker's four corners when the table has them."""
    _check_table(table)
    i = _row(table, k)
    t = table["time"][i] if "time" in table else math.nan
    pts, states = _points_states(table, i, _point_count(table))
    return _core.draw_frame(image, pts, states, table["altitude"][i],
                            table["altitude_sigma"][i], _status_name(table["status"][i]), frame=int(k),
                            time=float(t), clicks=clicks)


def result_points(result: Any) -> Tuple[np.ndarray, np.ndarray]:
    """The points a PipelineResult's picture shows, (P, 2) pixels and (P,) states: the two, a known
    shape's N, or every found marker's corners of a pad (shape_points holds the first 8 only)."""
    shape = result.n_points > 2
    pts = result.shape_points if shape else result.points
    states = result.shape_states if shape else result.states
    found = list(result.markers_found) if result.n_pad_markers else []
    if found:
        pts = np.asarray(result.pad_corners)[found].reshape(-1, 2)
        states = [int(_core.PointState.tracking)] * len(pts)
    return np.array(pts, dtype=float), np.array([int(s) for s in states], dtype=float)


def draw_result(image: np.ndarray, result: Any, clicks: Any = None) -> np.ndarray:
    """A frame's picture annotated from its PipelineResult, with the reason for no estimate
    (relalt.status_text) written in full."""
    pts, states = result_points(result)
    return _core.draw_frame(image, pts, [int(s) for s in states], result.altitude,
                            result.altitude_sigma, _core.status_text(result), frame=int(result.frame),
                            time=float(result.time), clicks=clicks, has_estimate=bool(result.has_estimate),
                            outline=4 if result.n_pad_markers else 0)  # a pad: one outline per marker


def summary_notes(table: Table) -> List[str]:
    """Two lines for a contact sheet: frames and statuses; h median, range and σ."""
    _check_table(table)
    st = np.asarray(table["status"]).astype(int)
    counts: Dict[str, int] = {}
    for s in st:
        counts[_status_name(s)] = counts.get(_status_name(s), 0) + 1
    h, sh = np.asarray(table["altitude"]), np.asarray(table["altitude_sigma"])
    est = np.isfinite(h)
    lines = [f"{len(st)} frames, {int(est.sum())} with an estimate ("
             + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())) + ")"]
    if est.any():
        lines.append(f"h median {np.median(h[est]):.3f} m, range {h[est].min():.3f}..{h[est].max():.3f} m, "
                     f"median sigma {np.nanmedian(sh[est]):.3f} m")
    return lines


@dataclass
class ContactSheet:
    """A contact sheet and where things are on it (sheet pixels)."""

    image: np.ndarray  #: BGR (H, W, 3) uint8
    frames: List[int]  #: the frames of the panels, in order (the first is the header's)
    header: Tuple[int, int, int, int]  #: (x, y, w, h) of the first frame
    header_scale: float  #: < 1 when the first frame was shrunk to fit
    crops: List[Tuple[Tuple[int, int, int, int], Tuple[int, int, int, int]]]  #: per panel, P1's and P2's crop
    path: Optional[str] = None  #: the PNG written, if any


def contact_sheet(frames: Frames, table: Table, path: Optional[str] = None, clicks: Any = None,
                  count: int = CONTACT_FRAMES, columns: int = 4, crop_radius: int = 15, zoom: int = 4,
                  notes: Optional[Sequence[str]] = None,
                  points: Optional[Mapping[int, Tuple[Any, Any]]] = None) -> ContactSheet:
    """The contact sheet of a run: the first frame with the clicks (magenta crosses) and the
    tracked points (circles by state) and the offsets click → tracked written beside them and in
    a legend; then `count` evenly spaced frames, each with both points' (2·crop_radius+1)² px
    crops magnified ×zoom by nearest neighbour, labelled frame, status, states, h and σ_h.

    frames: all frames in order (a sequence of uint8 images), or {frame number: image} for some
    of them (e.g. those a FrameKeeper kept); the panels are evenly spaced among those given.
    notes: lines for the legend (default: summary_notes(table)). Writes a PNG to `path` if given.
    points: {frame number: ((P, 2) pixels, (P,) states)} drawn instead of the table's points for
    those frames, P <= 32 (a landing pad's corners: every one drawn, the first 8 cropped), e.g.
    result_points() of the frame's PipelineResult, kept during the run.
    """
    _check_table(table)
    keys = sorted(frames.keys()) if isinstance(frames, Mapping) else list(range(len(frames)))
    if not keys:
        raise ValueError("frames is empty")
    chosen = [keys[i] for i in contact_indices(len(keys), count)]
    first = int(np.asarray(table["frame"])[0])
    if clicks is not None and chosen[0] != first:
        raise ValueError(f"clicks belong to frame {first}, but frames starts at frame {chosen[0]}")
    rows = [_row(table, k) for k in chosen]
    n = _point_count(table)
    both = [_points_states(table, i, n) for i in rows]
    if points:
        both = [_given_points(points[k], k) if k in points else b for k, b in zip(chosen, both)]
    pts, states = _padded(both)
    times = np.array([table["time"][i] for i in rows], dtype=float) if "time" in table else None
    sheet, layout = _core.contact_sheet(
        [frames[k] for k in chosen], np.array(chosen, dtype=float), pts, states,
        np.array([table["altitude"][i] for i in rows], dtype=float),
        np.array([table["altitude_sigma"][i] for i in rows], dtype=float),
        [_status_name(table["status"][i]) for i in rows], clicks=clicks, times=times,
        notes=list(summary_notes(table) if notes is None else notes), columns=columns,
        crop_radius=crop_radius, zoom=zoom)
    if path is not None:
        _core.write_image(str(path), sheet)
    return ContactSheet(sheet, chosen, tuple(layout["header"]), float(layout["header_scale"]),
                        [tuple(c) for c in layout["crops"]], None if path is None else str(path))


class FrameKeeper:
    """Keeps copies of the frames a contact sheet needs during one pass over a video, so no
    second decode pass is needed: the contact_indices() of `total` frames, or — when the length
    is not known — every stride-th frame, the stride doubling to hold at most 2·count, plus the
    last frame."""

    def __init__(self, total: Optional[int], count: int = CONTACT_FRAMES):
        self.count = int(count)
        self._want = set(contact_indices(total, self.count)) if total and total > 0 else None
        self._stride = 1
        self._kept: Dict[int, np.ndarray] = {}
        self._last: Optional[Tuple[int, np.ndarray]] = None

    def offer(self, k: int, image: np.ndarray) -> None:
        # Copies: a frame source may reuse its buffer (relalt.sim does).
        if self._want is not None:
            if k in self._want:
                self._kept[k] = np.array(image, copy=True)
        elif k % self._stride == 0:
            self._kept[k] = np.array(image, copy=True)
            if len(self._kept) > 2 * self.count:
                self._stride *= 2
                self._kept = {i: v for i, v in self._kept.items() if i % self._stride == 0}
        if k not in self._kept:  # a video's frame count may be wrong: the last frame is kept anyway
            self._last = (k, np.array(image, copy=True))

    def holds(self, k: int) -> bool:
        """Frame k is among those kept so far (it may still be dropped for a later one)."""
        return k in self._kept or (self._last is not None and self._last[0] == k)

    @property
    def frames(self) -> Dict[int, np.ndarray]:
        """{frame number: image} of the frames kept."""
        out = dict(self._kept)
        if self._last is not None and self._last[0] > max(out, default=-1):
            out[self._last[0]] = self._last[1]
        return out


def open_overlay(stem: str, fps: float, size: Tuple[int, int],
                 codecs: Optional[Sequence[str]] = None) -> Any:
    """A relalt.OverlayWriter at `stem` (.mp4 / .avi, or the folder `stem`/ of PNGs) for frames of
    size (width, height) at `fps`."""
    return _core.OverlayWriter(str(stem), fps, size, codecs=tuple(VIDEO_CODECS if codecs is None else codecs))


def fallback_message(writer: Any, codecs: Optional[Sequence[str]] = None) -> Optional[str]:
    """One line when the overlay went to PNGs because no video encoder opened, else None."""
    if writer.output != "png_folder":
        return None
    tried = ", ".join(VIDEO_CODECS if codecs is None else codecs) or "none"
    return f"no video encoder opened (tried {tried}): the overlay is PNG frames in {writer.path}{os.sep}"


def write_overlay(frames: Iterable[np.ndarray], table: Table, stem: str, fps: float, clicks: Any = None,
                  codecs: Optional[Sequence[str]] = None) -> Any:
    """Writes every frame annotated from the table (draw_row) to an overlay video at `fps`;
    returns the closed relalt.OverlayWriter (.path, .codec, .output, .frames)."""
    _check_table(table)
    w = None
    for k, img in enumerate(frames):
        if w is None:
            w = open_overlay(stem, fps, (img.shape[1], img.shape[0]), codecs)
        w.write(draw_row(img, table, k, clicks if k == 0 else None))
    if w is None:
        raise ValueError("frames is empty")
    w.close()
    return w
