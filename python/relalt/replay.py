"""Replaying a flight from Python: ``replay(RunOptions(video=..., telemetry=..., intrinsics=...,
length=..., points=...))`` is ``relalt run --video ... --telemetry ... --intrinsics ... --length ...
--points ...``: the same checks, files and messages (RunOptions' fields are `relalt run`'s options by
their long names, with the same defaults); it returns a RunSummary. `relalt run` (relalt.cli) and
`relalt batch` (relalt.batch_task) call it. Below it: the per-frame loop (relalt.replay_loop), the
CSV files (relalt.replay_io), the figures (relalt.figures); it imports no command line module but
the commands' helpers (cli_common, cli_telemetry, cli_position, cli_geodesy, cli_run_io).

    from relalt.replay import RunOptions, replay
    summary = replay(RunOptions(video="flight.mp4", telemetry="flight.ulg", intrinsics="cam.yaml",
                                length=0.5, points="412,300,520,310", out="flight-run"))
"""

from __future__ import annotations

import math
import os
import re
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Iterator, List, Optional, Tuple

import numpy as np

from . import _core
from . import cli_geodesy as _geodesy
from .cli_common import CliError, _floats, _warn
from . import cli_position as _position
from . import pads as _pads
from . import cli_run_io as _run_io
from . import cli_telemetry as _logs_cli
from .figures import write_plots
from .replay_io import read_telemetry_csv, write_csv
from .replay_loop import COLUMNS, RunPictures, result_row, run_frames

DEG = math.pi / 180.0


@dataclass
class RunOptions:
    """`relalt run`'s options (`relalt run --help` says what each does), by their long names with
    '_' for '-', and with its defaults; video, telemetry and intrinsics are required."""

    video: str
    telemetry: str
    intrinsics: str
    length: Optional[float] = None
    points: Optional[str] = None             #: "u1,v1,u2,v2" [px]
    marker: Optional[str] = None             #: "DICT:ID:SIDE[@X,Y[,YAW]]", several comma-separated
    pad: Optional[str] = None                #: a pad file (relalt.pads)
    redetect_every: int = 1
    min_p_value: float = 1e-3
    refine: str = "none"                     #: none, corner, blob
    latency: float = 0.0
    fps: Optional[float] = None
    t0: float = 0.0
    start: Optional[float] = None
    end: Optional[float] = None
    out: str = "relalt-run"
    lever_body: str = "0,0,0"
    lever_gimbal: str = "0,0,0"
    pixel_sigma: Optional[float] = None      #: None: each point's own, from the tracker
    attitude_sigma: float = 0.3
    gimbal_sigma: float = 0.1
    position_sigma: float = 0.5
    altitude_sigma: float = 0.5
    accel_psd: float = 0.05
    relative_accel_psd: float = 2.0
    no_plots: bool = False
    scale_intrinsics: bool = False
    geojson: bool = False
    overlay: bool = False
    telemetry_format: str = "auto"           #: auto or one of relalt.logs.FORMATS
    gimbal: str = "auto"                     #: auto, vehicle, earth, fixed
    mount: str = "0,90"                      #: "azimuth,elevation" [deg]
    frame_times: str = "fps"                 #: fps, trigger
    first_trigger: int = 0

    @classmethod
    def from_namespace(cls, args: Any) -> "RunOptions":
        """The options of a parsed `relalt run` command line (its other attributes ignored)."""
        return cls(**{f: getattr(args, f) for f in cls.__dataclass_fields__})


@dataclass
class RunSummary:
    """What replay() did: exit_status 0, or EXIT_NO_ESTIMATE (it ran, no frame got an estimate)."""

    exit_status: int
    frames: int
    estimated: int                                          #: frames with an estimate of h
    statuses: Dict[str, int] = field(default_factory=dict)  #: frames per PipelineStatus name
    altitude_median: float = math.nan                       #: of h over the frames with one [m]
    out: str = ""                                           #: the output folder
    files: List[str] = field(default_factory=list)          #: what was written there, as printed


@dataclass
class PadTarget:
    """A pad of several markers (--marker repeated, or --pad): relalt.Pipeline's pad mode."""
    dictionary: str
    pad: Any                                 #: relalt.MarkerPad
    specs: List[Any]                         #: relalt.pads.PadMarkerSpec, in the pad's order

    def describe(self) -> str:
        return f"{self.dictionary} pad of {len(self.specs)} markers (" + ", ".join(
            f"id {m.id} {m.side:g} m at ({m.x:g}, {m.y:g})" for m in self.specs) + ")"


def _marker_target(marker: Optional[str], pad_file: Optional[str]) -> Tuple[Optional[str], Optional[PadTarget]]:
    """--marker / --pad: the DICT:ID:SIDE of parse_marker() for one marker (a pad of one: its
    corners tracked as a known shape), or the PadTarget of several (relalt.pads)."""
    if pad_file is None and marker is not None and "," not in marker and "@" not in marker:
        return marker, None  # the plain DICT:ID:SIDE, with parse_marker's messages
    try:
        dictionary, pad, specs = _pads.pad_from_args([marker] if marker else [], pad_file)
    except ValueError as e:
        raise CliError(str(e)) from None
    if len(specs) > 1:
        return None, PadTarget(dictionary, pad, specs)
    m = specs[0]
    if (m.x, m.y, m.yaw_deg) != (0.0, 0.0, 0.0):
        _warn("--marker: one marker's place on the pad does not change h; the target position is the marker's centre")
    return f"{m.dictionary}:{m.id}:{m.side!r}", None


def parse_marker(text: str) -> Tuple[str, int, float]:
    """--marker DICT:ID:SIDE, e.g. apriltag_36h11:3:0.5 (SIDE: the black square's side [m])."""
    parts = text.split(":")
    if len(parts) != 3:
        raise CliError(f"--marker must be DICT:ID:SIDE (e.g. apriltag_36h11:3:0.5), got {text!r}")
    name, id_text, side_text = parts
    if name.lower() not in _core.marker_dictionaries():
        raise CliError(f"--marker: unknown dictionary {name!r} (known: {', '.join(_core.marker_dictionaries())})")
    name = name.lower()
    try:
        marker_id, side = int(id_text), float(side_text)
    except ValueError:
        raise CliError(f"--marker: ID must be an integer and SIDE a number [m], got {id_text!r}, {side_text!r}") from None
    if not 0 <= marker_id < _core.marker_dictionary_size(name):
        raise CliError(f"--marker: id {marker_id} is not in {name} (0..{_core.marker_dictionary_size(name) - 1})")
    if not (side > 0 and math.isfinite(side)):
        raise CliError(f"--marker: SIDE must be > 0 [m], got {side_text!r}")
    return name, marker_id, side


#: px: without --pixel-sigma, the σ of a point the tracker gives no covariance for (the first
#: frame: a seed is the point as clicked, so its error is the click's).
FALLBACK_PIXEL_SIGMA = 0.3

#: relalt run's exit status when it ran but no frame got an estimate (frames.csv says why per frame).
EXIT_NO_ESTIMATE = 3


def _number(value: Optional[float], option: str, positive: bool = False) -> float:
    """A number option checked: finite (and > 0); the error names it and its value."""
    if value is None or not math.isfinite(value) or (positive and value <= 0):
        raise CliError(f"{option} {'(none)' if value is None else format(value, 'g')}: must be a "
                       f"{'positive ' if positive else ''}finite number")
    return float(value)


def _tracker_message(e: Exception) -> str:
    """The tracker's refusal for the CLI: points numbered from 1 as --points gives them, options
    by their command-line names, no Python-API hint."""
    msg = str(e).replace(" (TrackerError.result has the details)", "").replace("refine='none'", "--refine none")
    return re.sub(r"\bpoint (\d+) \(u=", lambda m: f"point {int(m.group(1)) + 1} (u=", msg)


def _start_end(args: Any, src: Any) -> Tuple[int, Optional[int]]:
    """--start/--end [s from the first frame] as frame numbers: the first frame processed and
    the one after the last (None: to the end)."""
    start, end = getattr(args, "start", None), getattr(args, "end", None)
    if start is None and end is None:
        return 0, None
    for name, v in (("--start", start), ("--end", end)):
        if v is not None and not (math.isfinite(v) and v >= 0):
            raise CliError(f"{name} {v}: must be a time >= 0 [s] from the first frame")
    if start is not None and end is not None and not end > start:
        raise CliError(f"--end {end:g} must be after --start {start:g}")
    fps = args.fps or src.fps
    if not (fps and fps > 0):
        raise CliError("--start/--end: the frame rate is unknown (a folder of images): pass --fps")
    skip = int(round((start or 0.0) * fps))
    stop = None if end is None else max(skip + 1, int(round(end * fps)))
    src.stop_at = stop
    return skip, stop


def replay(options: RunOptions) -> RunSummary:
    """Replays one flight as `relalt run` does (it is `relalt run`'s code: the same checks, files,
    lines on stdout and stderr); everything is checked before a frame is processed and the output
    folder is written as a temporary one, renamed into place at the end (cli_run_io). A bad input
    raises CliError (one line; `relalt run` exits 2); the summary's exit_status is 0, or
    EXIT_NO_ESTIMATE when the run finished but no frame got an estimate."""
    args = options  # the options by their `relalt run` names (args.video, args.points, ...)
    one, pad = _marker_target(args.marker, args.pad) if args.marker or args.pad else (None, None)
    marker = parse_marker(one) if one is not None else None
    if (marker is not None or pad is not None) and (args.points is not None or args.length is not None):
        raise CliError(f"{'--pad' if args.pad and not args.marker else '--marker'} finds the target itself: "
                       "give it without --points and --length")
    if marker is None and pad is None and (args.points is None or args.length is None):
        raise CliError("give --points and --length (two points of known distance), or --marker DICT:ID:SIDE")
    if marker is None and pad is None:
        _number(args.length, "--length", positive=True)
    pts = None if marker or pad else np.array(_floats(args.points, 4, "--points"), dtype=float).reshape(2, 2)
    if args.fps is not None:
        _number(args.fps, "--fps", positive=True)
    if args.pixel_sigma is not None and not (math.isfinite(args.pixel_sigma) and args.pixel_sigma >= 0):
        raise CliError(f"--pixel-sigma {args.pixel_sigma:g}: must be a finite number >= 0 [px]")
    _number(args.t0, "--t0")
    _number(args.latency, "--latency")
    if not os.path.exists(args.video):
        raise CliError(f"--video {args.video}: not found")
    if not os.path.isfile(args.intrinsics):
        raise CliError(f"--intrinsics {args.intrinsics}: not found")
    K = _core.read_intrinsics(args.intrinsics)
    if not os.path.isfile(args.telemetry):
        raise CliError(f"--telemetry {args.telemetry}: not found")
    lever_b = _floats(args.lever_body, 3, "--lever-body")
    lever_g = _floats(args.lever_gimbal, 3, "--lever-gimbal")
    log = _logs_cli.load(args.telemetry, args, read_telemetry_csv)
    tel = log.columns()
    try:
        src = _run_io.Video(_core, args.video)
        skip, stop = _start_end(args, src)
        first = src.read()
        for _ in range(skip):
            first = src.read() if first is not None else None
    except _run_io.RunError as e:
        raise CliError(str(e)) from None
    if first is None:
        if skip:
            raise CliError(f"--start: frame {skip}, but {args.video} has only {src.read_count} frames")
        raise CliError(f"--video {args.video}: no frames (a damaged video, or one OpenCV cannot decode)")
    h, w = first.shape
    try:
        K, cal_notes = _run_io.check_calibration(_core, K, args.intrinsics, (w, h), args.scale_intrinsics)
    except _run_io.RunError as e:
        raise CliError(str(e)) from None
    if pts is not None and not (0 <= pts[:, 0].min() and pts[:, 0].max() <= w - 1 and 0 <= pts[:, 1].min() and pts[:, 1].max() <= h - 1):
        raise CliError(f"--points {args.points}: outside the {w}x{h} image")
    if pts is not None and np.array_equal(pts[0], pts[1]):
        raise CliError(f"--points {args.points}: point 1 and point 2 are the same pixel")
    n = src.announced
    latency = args.latency
    # Frame k is stamped times.stamp(k) (t0 + k / fps, or its trigger); its capture time is that minus the latency.
    times = _logs_cli.frame_times(args, log, n, args.fps if args.fps else src.fps, exact=src.src.is_folder)
    fps = times.fps
    for note in cal_notes:
        _warn(note)
    _logs_cli.warn_gaps(log)
    target: Dict[str, Any] = {"length": args.length}
    if marker is not None:
        s_m = marker[2]
        # Corners in the detector's order (markers.hpp): top-left, top-right, bottom-right, bottom-left.
        target = {"shape": [[0, 0], [s_m, 0], [s_m, s_m], [0, s_m]], "redetect_every": args.redetect_every,
                  "min_p_value": args.min_p_value}
    if pad is not None:
        # Every marker found in every frame, all their corners in one fit; the target is the pad's origin.
        target = {"pad": pad.pad, "min_p_value": args.min_p_value}
    valid = log.position_valid
    relative_frame = not valid.all()  # cli_position: h on every frame, absolute where there is a position

    def make_pipe(relative: bool = False) -> Any:
        # Made in the camera's frame, the filter follows the target relative to the UAV, whose own
        # manoeuvres are in that motion: its q is --relative-accel-psd.
        # The tracker's per-frame covariance (FALLBACK_PIXEL_SIGMA without one); a pad's corners are
        # the detector's, none tracked: --pixel-sigma or FALLBACK_PIXEL_SIGMA.
        own = args.pixel_sigma is None and pad is None
        pipe = _core.Pipeline(K, tracker=_core.TrackerOptions(refine=args.refine),
                              latency=latency, lever_body=lever_b, lever_gimbal=lever_g,
                              pixel_sigma=FALLBACK_PIXEL_SIGMA if args.pixel_sigma is None else args.pixel_sigma,
                              pixel_sigma_from_tracker=own, attitude_sigma=args.attitude_sigma * DEG,
                              gimbal_sigma=args.gimbal_sigma * DEG, position_sigma=args.position_sigma,
                              altitude_sigma=args.altitude_sigma,
                              accel_psd=args.relative_accel_psd if relative else args.accel_psd,
                              relative_accel_psd=args.relative_accel_psd,
                              telemetry_capacity=max(2, len(tel["t"])), **target)
        if marker is not None:
            pipe.set_marker(marker[0], marker[1])
        if pad is not None:
            pipe.set_pad_detector(pad.dictionary)
        return pipe

    pipe = make_pipe(relative=relative_frame)
    ned = np.stack([tel["north"], tel["east"], tel["down"]], axis=1)
    pipe.add_telemetry_table(tel["t"], tel["quaternion"], tel["azimuth"], tel["elevation"],
                             np.zeros_like(ned) if relative_frame else ned, tel.get("altitude"))
    points = _position.PointLog(lambda s: _core.PipelineStatus(s).name)
    stamps: List[float] = []

    def all_frames() -> Iterator[Tuple[float, np.ndarray]]:
        stamps.append(times.stamp(skip))
        yield stamps[-1], first
        k = skip + 1
        while stop is None or k < stop:
            img = src.read()
            if img is None:
                return
            stamps.append(times.stamp(k))
            yield stamps[-1], img
            k += 1

    try:
        tmp, previous = _run_io.prepare_out(args.out)
    except _run_io.RunError as e:
        raise CliError(str(e)) from None
    try:
        todo = max(0, (min(n, stop) if stop is not None and n > 0 else n) - skip)
        summary = _run_into(tmp, args, log, tel, marker, pts, pipe, make_pipe, all_frames, points, stamps, times, fps,
                       todo, valid, relative_frame, src, skip, pad)
    except BaseException:
        _run_io.discard(tmp)
        raise
    _run_io.publish(tmp, args.out)
    if previous:
        print(f"  (the previous run in {args.out}/ was replaced: the folder holds only this run's files)")
    return summary


def _run_into(out: str, args: RunOptions, log: Any, tel: Dict[str, np.ndarray], marker: Any,
              pts: Optional[np.ndarray], pipe: Any, make_pipe: Callable[[], Any], all_frames: Callable[[], Any],
              points: Any, stamps: List[float], times: Any, fps: float, n: int, valid: np.ndarray,
              relative_frame: bool, src: Any, skip: int = 0, pad: Optional[PadTarget] = None) -> RunSummary:
    """The run proper, writing into `out` (the temporary folder cmd_run renames into place)."""
    pics = RunPictures(out, fps, pts, n if n > 0 else None, contact=not args.no_plots, overlay=args.overlay,
                       shown_as=args.out)
    t0 = time.perf_counter()
    start: Dict[str, Any] = {}

    def observe(k: int, img: np.ndarray, r: Any) -> None:
        if k == 0 and pts is not None:  # what the tracker made of --points
            start.update(refine_offsets=r.refine_offsets, trackability=r.trackability, points=r.points)
        if pts is None and r.detected:
            start.setdefault("first_detection", k)
            start["detections"] = start.get("detections", 0) + 1
        if relative_frame:
            points.observe(k, r)
        pics.observe(k, img, r)

    try:
        cols = run_frames(pipe, all_frames(), pts, n if n > 0 else None, os.path.basename(args.video), observe, skip)
    except _core_tracker_error() as e:
        raise CliError(f"cannot start tracking at --points {args.points}: {_tracker_message(e)}") from None
    seconds = time.perf_counter() - t0
    if marker is not None and "first_detection" not in start:
        raise CliError(f"marker {marker[0]}:{marker[1]} was not found in any of the {len(cols['frame'])} frames "
                       "(check the dictionary, the id and that the marker is at least ~15 px wide)")
    if pad is not None and "first_detection" not in start:
        raise CliError(f"no marker of the {pad.describe()} was found in any of the {len(cols['frame'])} frames "
                       "(check the dictionary, the ids and that a marker is at least ~15 px wide)")
    early = src.ended_early()
    if early:
        _warn(early)
    _position.add_relative(cols, relative_frame)
    located = int(np.isfinite(cols["north"]).sum())
    if relative_frame:
        located = _position.absolute_pass(make_pipe, tel, valid, stamps, points, cols, result_row, COLUMNS)
    _logs_cli.clear_untimed(cols, times)
    est = np.isfinite(cols["altitude"])
    if not est.any():
        bad = np.isfinite(cols["capture_time"]) & (cols["status"] == int(_core.PipelineStatus.no_telemetry))
        if bad.all():
            raise CliError("no frame has telemetry at its capture time: check --t0, --fps, --latency"
                           + (", --first-trigger" if args.frame_times == "trigger" else ""))
    geo = _geodesy.add_geodetic(cols, log.origin)
    names = COLUMNS[:4] + ["status_name"] + COLUMNS[4:] + _position.RELATIVE + (_geodesy.COLUMNS if geo else [])
    write_csv(os.path.join(out, "frames.csv"), cols, names)
    written = ["frames.csv"]
    if args.geojson:
        if geo:
            _geodesy.write_geojson(os.path.join(out, "target.geojson"), cols, os.path.basename(args.video))
            written.append("target.geojson")
        else:
            _warn(f"--geojson: no target track: {_geodesy.why_not(log, cols)}")
    if not args.no_plots and write_plots(out, cols, os.path.basename(os.path.normpath(args.video)), truth=False):
        written.append("*.png")
    written += [os.path.relpath(f, out) for f in pics.finish(cols)]
    statuses: Dict[str, int] = {}
    for s in cols["status"].astype(int):
        nm = _core.PipelineStatus(s).name
        statuses[nm] = statuses.get(nm, 0) + 1
    alt = cols["altitude"][est]
    print(f"relalt run: {len(cols['frame'])} frames in {seconds:.1f} s, {int(est.sum())} with an estimate "
          f"({', '.join(f'{k}: {v}' for k, v in sorted(statuses.items()))})")
    print(f"  telemetry: {_logs_cli.describe(log)}; frame times: {args.frame_times}")
    for note in log.notes:
        print(f"    {note}")
    if relative_frame:
        print(f"  target position and ground elevation (north, east, down, filtered_*, camera_*, ground_*): {located} of {int(est.sum())} frames "
              f"with an estimate; the others are empty: {log.position_note or 'no position at their capture time'}"
              "; h, sigma and the target relative to the camera (rel_*) are on every frame with an estimate")
    if marker is not None:
        p = cols["p_value"][est]
        print(f"  marker {marker[0]}:{marker[1]} ({marker[2]:g} m): found first in frame {start['first_detection']}, "
              f"detected {start['detections']} times; "
              + (f"chi2 p-value median {np.median(p):.3g} over the frames with an estimate" if p.size else
                 "no frame with an estimate: no chi2 p-value"))
    if pad is not None:
        print("  " + _pad_line(pad, cols, est, start["first_detection"]))
    for i in range(2 if pts is not None else 0):
        d = start["refine_offsets"][i]
        print(f"  point {i + 1}: given ({pts[i, 0]:.2f}, {pts[i, 1]:.2f}), tracked from ({start['points'][i, 0]:.2f}, "
              f"{start['points'][i, 1]:.2f}) (refine={args.refine}, moved {math.hypot(d[0], d[1]):.2f} px), "
              f"trackability {start['trackability'][i]:.3g}")
    if alt.size:
        print(f"  altitude h: median {np.median(alt):.3f} m, range {alt.min():.3f}..{alt.max():.3f} m, "
              f"median sigma {np.nanmedian(cols['altitude_sigma'][est]):.3f} m")
        g = cols["ground_elevation"][np.isfinite(cols["ground_elevation"])]
        if g.size:
            print(f"  ground elevation (filtered, last): {g[-1]:.3f} m")
    print(f"  -> {args.out}/ ({', '.join(written)})")
    if not est.any():
        top = max(statuses.items(), key=lambda kv: kv[1])[0]
        _warn(f"no frame got an estimate (most frames: {top}; frames.csv has each frame's status): "
              f"exit status {EXIT_NO_ESTIMATE}")
        return _summary(EXIT_NO_ESTIMATE, cols, est, statuses, args.out, written)
    return _summary(0, cols, est, statuses, args.out, written)


def _pad_line(pad: PadTarget, cols: Dict[str, np.ndarray], est: np.ndarray, first: int) -> str:
    """The summary's line of a pad run: which markers were used in how many frames, the p-values."""
    used = cols["markers_used"][est].astype(int)
    sets: Dict[int, int] = {}
    for u in used:
        sets[u] = sets.get(u, 0) + 1
    ids = [m.id for m in pad.specs]
    sets_text = ", ".join(f"ids {'+'.join(str(ids[i]) for i in range(len(ids)) if (u >> i) & 1)}: {n}"
                          for u, n in sorted(sets.items(), key=lambda kv: -kv[1]))
    p = cols["p_value"][est]
    changes = int(np.sum(np.diff(used) != 0)) if used.size > 1 else 0
    return (f"{pad.describe()}: target = the pad's origin; found first in frame {first}; frames with an estimate "
            f"by the markers in the fit: {sets_text or 'none'} ({changes} changes between frames with an estimate)"
            + (f"; chi2 p-value median {np.median(p):.3g}" if p.size else ""))


def _summary(status: int, cols: Dict[str, np.ndarray], est: np.ndarray, statuses: Dict[str, int], out: str,
             written: List[str]) -> RunSummary:
    alt = cols["altitude"][est]
    return RunSummary(exit_status=status, frames=len(cols["frame"]), estimated=int(est.sum()), statuses=statuses,
                      altitude_median=float(np.median(alt)) if alt.size else math.nan, out=out, files=written)


def _core_tracker_error() -> type:
    from ._errors import TrackerError
    return TrackerError