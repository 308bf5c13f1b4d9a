"""The ``relalt`` command line.

``relalt demo``  runs simulated flights (relalt.sim) through relalt.Pipeline and writes, per
scenario, a per-frame CSV (estimates beside truth), PNG plots like the paper's Figs. 5-9 and a
summary table. With no arguments: the paper's two experiments (paper-stationary, paper-moving) and the
moving one with an AprilTag for a target (paper-moving-marker), into ./relalt-demo.

``relalt run``   replays a real video (or a folder of images) with a telemetry CSV or a flight log
(PX4 .ulg, ArduPilot .bin, MAVLink .tlog), the camera's OpenCV calibration YAML and the
target's length, and writes the same CSV and plots.

``relalt telemetry`` exports a flight log to that telemetry CSV (relalt.cli_telemetry).

``relalt batch`` replays many flights listed in a manifest on Dask (relalt.batch).

Both also write contact.png (where the points were: relalt.plots.contact_sheet) and, with
--overlay, overlay.mp4 (every frame annotated: relalt.plots), made during the main pass.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import re
import sys
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Iterable, Iterator, List, Optional, Sequence, Tuple

import numpy as np

from . import _core
from . import batch_cli as _batch_cli
from . import cli_frame as _frame_cli
from . import cli_geodesy as _geodesy
from .cli_common import CliError, _floats, _plt, _warn  # noqa: F401 (relalt.cli.CliError, as before)
from . import cli_help as _help
from . import cli_position as _position
from . import cli_run_io as _run_io
from . import cli_telemetry as _logs_cli
from . import plots as _plots
from . import sim as _sim
from .logs.common import quat_from_euler

DEFAULT_OUT = "relalt-demo"
PAPER_SCENARIOS = ("paper-stationary", "paper-moving")
SCENARIOS = tuple(_sim.scenario_names())  # the presets, named once: in the C++ sim (src/sim/presets.cpp)
# The same flights with an AprilTag (apriltag_36h11 id 0, side = the target length) for a target:
# found without a click, its four corners tracked, h from all six distances (estimate_shape).
MARKER = ("apriltag_36h11", 0)
MARKER_SCENARIOS = tuple(f"{n}-marker" for n in SCENARIOS)
DEMO_SCENARIOS = PAPER_SCENARIOS + ("paper-moving-marker",)
DEG = math.pi / 180.0


# ---- per-scenario pipeline options --------------------------------------------------------------

#: Filter tuning per scenario (the rest follows from the scenario's noise): a stationary target,
#: a slowly hand-moved one (~4 cm/s on a rough circle), a car (~10 m/s, gentle speed changes).
SCENARIO_FILTER: Dict[str, Dict[str, float]] = {
    "paper-stationary": dict(accel_psd=1e-6, ground_psd=1e-6),
    "paper-moving": dict(accel_psd=2e-5, ground_psd=1e-6),
    "uav": dict(accel_psd=0.3, ground_psd=1e-4),
}


def pipeline_options(sc: Any) -> Dict[str, Any]:
    """Pipeline keyword options for a simulated scenario: its latency, lever arms and noise σ,
    and the filter tuning of SCENARIO_FILTER."""
    opts: Dict[str, Any] = dict(
        latency=sc.timing.camera_latency,
        lever_body=tuple(sc.trajectory.lever_body),
        lever_gimbal=tuple(sc.trajectory.lever_gimbal),
        pixel_sigma=0.2,
        attitude_sigma=max(sc.noise.attitude, 1e-4),
        gimbal_sigma=sc.noise.gimbal,
        position_sigma=sc.noise.position,
        altitude_sigma=max(sc.noise.altitude, 1e-3),
    )
    opts.update(SCENARIO_FILTER.get(sc.name, {}))
    return opts


# ---- the per-frame loop -------------------------------------------------------------------------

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
        r.chi2, r.p_value, int(r.detected), *_more_points(r), int(r.bridged),
    ], prev


def _more_points(r: Any) -> List[float]:
    """u3, v3, u4, v4, state3, state4 of a known shape's points (NaN where it has fewer)."""
    out = [math.nan] * 6
    if r.n_points > 2:
        sp, ss = r.shape_points, r.shape_states
        for j in range(2, min(r.n_points, 4)):
            out[2 * (j - 2)], out[2 * (j - 2) + 1] = sp[j, 0], sp[j, 1]
            out[4 + j - 2] = int(ss[j])
    return out


def write_csv(path: str, cols: Dict[str, np.ndarray], names: Sequence[str]) -> None:
    """The per-frame CSV; a 'status_name' column is the status' name (PipelineStatus) beside its number."""
    ints = {"frame", "status", "state1", "state2", "detected", "bridged"}
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        n = len(cols[names[0]])
        for i in range(n):
            row = []
            for name in names:
                if name == "status_name":
                    row.append(_core.PipelineStatus(int(cols["status"][i])).name)
                    continue
                x = cols[name][i]
                if name in ints:
                    row.append(str(int(x)))
                elif not np.isfinite(x):
                    row.append("")
                else:  # degrees of latitude/longitude need 12 digits for a millimetre
                    row.append(f"{x:.12g}" if name.endswith(("latitude", "longitude")) else f"{x:.9g}")
            w.writerow(row)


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
        self.overlay = overlay
        self.writer: Any = None
        self.files: List[str] = []

    def observe(self, k: int, img: np.ndarray, r: Any) -> None:
        if self.keeper is not None:
            self.keeper.offer(k, img)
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
            _plots.contact_sheet(self.keeper.frames, cols, path, clicks=self.clicks)
            self.files.append(path)
        return self.files


# ---- demo ---------------------------------------------------------------------------------------

def _sim_frames(s: Any) -> Iterator[Tuple[float, np.ndarray]]:
    for f in s:
        yield f.stamp, f.image


def simulate(name: str, frames: Optional[int] = None, seed: int = 1,
             options: Optional[Dict[str, Any]] = None,
             pictures: Optional[Callable[[Any, np.ndarray, int], RunPictures]] = None
             ) -> Tuple[Any, Dict[str, np.ndarray], Optional[RunPictures]]:
    """Runs scenario `name` (relalt.sim preset, `frames` or its full length) through a Pipeline.
    pictures(scenario, seeds, frame count), if given, makes the RunPictures that sees the pass.
    Returns (scenario, columns with truth, the RunPictures or None). A name ending in "-marker" is
    that flight with the MARKER target: no seeds, the pipeline's marker detector finds it."""
    marker = name.endswith("-marker")
    base = name[: -len("-marker")] if marker else name
    sc = _sim.scenario(base, frames=None if frames is None else int(frames), seed=seed)
    if marker:
        sc = _sim.with_marker(sc, *MARKER)
    s = _sim.Simulator(sc)
    opts = pipeline_options(sc)
    if options:
        opts.update(options)
    tel = s.telemetry_table()
    opts.setdefault("telemetry_capacity", max(2048, len(tel)))  # a replay keeps the whole log
    if marker:
        side = sc.target.length
        # Re-detected every 5 frames: the detector's corners are better than tracked ones (paper-moving,
        # 150 frames: median |dh|/h 0.05 % detecting every frame, 0.11 % every 5, 0.23 % every 30).
        opts.setdefault("redetect_every", 5)
        pipe = _core.Pipeline(sc.camera.intrinsics, shape=[[0, 0], [side, 0], [side, side], [0, side]], **opts)
        pipe.set_marker(*MARKER)
    else:
        pipe = _core.Pipeline(sc.camera.intrinsics, sc.target.length, **opts)
    pipe.add_telemetry_table(tel.stamp, tel.q_vb, tel.gimbal_azimuth, tel.gimbal_elevation,
                             tel.uav_ned, tel.camera_altitude)
    truth0 = s.truth(0)
    # A careful user's sub-pixel click on the two physical points: the exact truth, so that the
    # demo measures tracking and estimation, not where a refinement would move a rounded click.
    seeds = None if marker else np.asarray(truth0.pixels, dtype=float)
    pics = pictures(sc, seeds, len(s)) if pictures is not None else None
    cols = run_frames(pipe, _sim_frames(s), seeds, len(s), name, None if pics is None else pics.observe)
    tt = s.truths()
    cols["true_altitude"] = np.asarray(tt.altitude)
    # The marker's centroid is its centre (the mean of its corners), not the midpoint of 0 and 1.
    cen = np.asarray(tt.corners_ned).mean(axis=1) if marker else np.asarray(tt.centroid_ned)
    cols["true_north"], cols["true_east"], cols["true_down"] = cen[:, 0], cen[:, 1], cen[:, 2]
    vel = np.asarray(tt.velocity_ned)
    cols["true_v_north"], cols["true_v_east"] = vel[:, 0], vel[:, 1]
    cols["true_ground_elevation"] = np.asarray(tt.ground_elevation)
    px = np.asarray(tt.pixels).reshape(-1, 4)
    cols["true_u1"], cols["true_v1"], cols["true_u2"], cols["true_v2"] = px.T
    return sc, cols, pics


@dataclass
class Metric:
    name: str
    value: float
    unit: str
    target: Optional[float] = None  # pass when value <= target

    @property
    def passed(self) -> Optional[bool]:
        return None if self.target is None else bool(np.isfinite(self.value) and self.value <= self.target)


@dataclass
class Summary:
    scenario: str
    frames: int
    estimated: int
    seconds: float
    metrics: List[Metric] = field(default_factory=list)
    note: str = ""  # the scenario's note (what it found installed), one line

    def get(self, name: str) -> Metric:
        for m in self.metrics:
            if m.name == name:
                return m
        raise KeyError(name)

    @property
    def passed(self) -> bool:
        return all(m.passed is not False for m in self.metrics)


def _nanmax(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(np.max(x)) if x.size else math.nan


def _rms(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(np.sqrt(np.mean(x * x))) if x.size else math.nan


def summarize(scenario: str, cols: Dict[str, np.ndarray], fps: float, seconds: float) -> Summary:
    """The demo's accuracy figures and the targets they are held to (a marker run: its flight's)."""
    name = scenario[: -len("-marker")] if scenario.endswith("-marker") else scenario
    n = len(cols["frame"])
    est = np.isfinite(cols["altitude"])
    s = Summary(scenario, n, int(est.sum()), seconds)
    alt_err = 100.0 * np.abs(cols["altitude"] - cols["true_altitude"]) / cols["true_altitude"]
    s.metrics.append(Metric("altitude error max", _nanmax(alt_err), "%",
                            2.0 if name in ("paper-stationary", "uav") else None))
    s.metrics.append(Metric("altitude error median", float(np.nanmedian(alt_err)) if est.any() else math.nan, "%"))
    dn = cols["north"] - cols["true_north"]
    de = cols["east"] - cols["true_east"]
    raw_xy = np.maximum(np.abs(dn), np.abs(de))
    fdn = cols["filtered_north"] - cols["true_north"]
    fde = cols["filtered_east"] - cols["true_east"]
    filt_xy = np.maximum(np.abs(fdn), np.abs(fde))
    scale, unit = (1000.0, "mm") if name.startswith("paper") else (1.0, "m")
    if name == "paper-stationary":
        mean_err = math.hypot(np.nanmean(dn[est]), np.nanmean(de[est])) if est.any() else math.nan
        s.metrics.append(Metric("error of the mean position", scale * mean_err, unit, 3.0))
    s.metrics.append(Metric("position error max |x|,|y| raw", scale * _nanmax(raw_xy), unit))
    s.metrics.append(Metric("position error max |x|,|y| filtered", scale * _nanmax(filt_xy), unit,
                            15.0 if name == "paper-moving" else None))
    s.metrics.append(Metric("position error RMS raw", scale * _rms(np.hypot(dn, de)), unit))
    s.metrics.append(Metric("position error RMS filtered", scale * _rms(np.hypot(fdn, fde)), unit))
    # Velocity after a 1 s warm-up of the filter (it starts at v = 0).
    warm = cols["capture_time"] >= cols["capture_time"][0] + 1.0
    vr = np.hypot(cols["raw_v_north"] - cols["true_v_north"], cols["raw_v_east"] - cols["true_v_east"])
    vf = np.hypot(cols["filtered_v_north"] - cols["true_v_north"], cols["filtered_v_east"] - cols["true_v_east"])
    both = warm & np.isfinite(vr) & np.isfinite(vf)
    vscale, vunit = (100.0, "cm/s") if name.startswith("paper") else (1.0, "m/s")
    rms_raw, rms_f = _rms(vr[both]), _rms(vf[both])
    s.metrics.append(Metric("velocity RMS raw (differencing)", vscale * rms_raw, vunit))
    s.metrics.append(Metric("velocity RMS filtered", vscale * rms_f, vunit))
    s.metrics.append(Metric("velocity RMS filtered / raw", rms_f / rms_raw if rms_raw > 0 else math.nan, "",
                            0.2 if name == "paper-moving" else None))
    if name == "uav":
        g = np.abs(cols["ground_elevation"] - cols["true_ground_elevation"])
        s.metrics.append(Metric("ground elevation error max (after 1 s)", _nanmax(g[warm]), "m", 1.0))
        s.metrics.append(Metric("ground elevation error, last frame", float(g[-1]), "m"))
    return s


def format_summary(s: Summary) -> str:
    lines = [f"{s.scenario}: {s.frames} frames, {s.estimated} with an estimate, {s.seconds:.1f} s"]
    if s.note:
        lines.append(f"  {s.note}")
    w = max(len(m.name) for m in s.metrics) + 2
    for m in s.metrics:
        verdict = ""
        if m.target is not None:
            verdict = f"  target <= {m.target:g} {m.unit}".rstrip() + ("  PASS" if m.passed else "  FAIL")
        val = "nan" if not np.isfinite(m.value) else f"{m.value:.3f}"
        lines.append(f"  {m.name:<{w}}{val:>10} {m.unit:<5}{verdict}")
    return "\n".join(lines)


def write_plots(out: str, cols: Dict[str, np.ndarray], title: str, truth: bool) -> List[str]:
    """top_view.png, altitude.png, velocity.png (and ground.png when known) in `out`."""
    plt = _plt()
    if plt is None:
        print("relalt: matplotlib is not installed (pip install 'relalt[cli]'): no plots", file=sys.stderr)
        return []
    files = []
    k = cols["frame"]

    fig, ax = plt.subplots(figsize=(6, 6))
    ax.plot(cols["camera_east"], cols["camera_north"], "-", color="0.6", lw=1, label="camera")
    if truth:
        ax.plot(cols["true_east"], cols["true_north"], "k-", lw=1.5, label="truth")
    ax.plot(cols["east"], cols["north"], ".", ms=3, color="tab:orange", label="estimate")
    ax.plot(cols["filtered_east"], cols["filtered_north"], "-", color="tab:blue", lw=1.2, label="filtered")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(f"{title}: top view")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    files.append(os.path.join(out, "top_view.png"))
    fig.savefig(files[-1], dpi=90, bbox_inches="tight")
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 3.5))
    if truth:
        ax.plot(k, cols["true_altitude"], "k-", lw=1.5, label="truth")
    h, sh = cols["altitude"], cols["altitude_sigma"]
    ax.fill_between(k, h - 2 * sh, h + 2 * sh, color="tab:orange", alpha=0.25, lw=0, label="±2σ")
    ax.plot(k, h, ".", ms=3, color="tab:orange", label="estimate")
    ax.set_xlabel("frame")
    ax.set_ylabel("relative altitude h [m]")
    ax.set_title(f"{title}: relative altitude")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    files.append(os.path.join(out, "altitude.png"))
    fig.savefig(files[-1], dpi=90, bbox_inches="tight")
    plt.close(fig)

    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for ax, comp in zip(axes, ("north", "east")):
        ax.plot(k, cols[f"raw_v_{comp}"], ".", ms=3, color="tab:orange", alpha=0.7, label="differencing")
        ax.plot(k, cols[f"filtered_v_{comp}"], "-", color="tab:blue", lw=1.2, label="filtered")
        if truth:
            ax.plot(k, cols[f"true_v_{comp}"], "k-", lw=1.2, label="truth")
        ax.set_ylabel(f"v {comp} [m/s]")
        ax.grid(True, alpha=0.3)
    axes[0].set_title(f"{title}: target velocity")
    axes[0].legend(loc="best", fontsize=8)
    axes[1].set_xlabel("frame")
    files.append(os.path.join(out, "velocity.png"))
    fig.savefig(files[-1], dpi=90, bbox_inches="tight")
    plt.close(fig)

    if np.isfinite(cols["ground_raw"]).any():
        fig, ax = plt.subplots(figsize=(8, 3.5))
        ax.plot(k, cols["ground_raw"], ".", ms=3, color="tab:orange", label="A_c − h")
        ax.plot(k, cols["ground_elevation"], "-", color="tab:blue", label="filtered")
        if truth:
            ax.plot(k, cols["true_ground_elevation"], "k-", label="truth")
        ax.set_xlabel("frame")
        ax.set_ylabel("ground elevation [m]")
        ax.set_title(f"{title}: ground elevation under the target")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
        files.append(os.path.join(out, "ground.png"))
        fig.savefig(files[-1], dpi=90, bbox_inches="tight")
        plt.close(fig)
    return files


def demo_scenario(name: str, out: str, frames: Optional[int] = None, seed: int = 1,
                  plots: bool = True, overlay: bool = False) -> Summary:
    """One scenario into out/name/: frames.csv, summary.txt; with `plots` the PNG plots and
    contact.png; with `overlay` overlay.mp4 (or .avi, or PNGs)."""
    d = os.path.join(out, name)
    os.makedirs(d, exist_ok=True)

    def pictures(sc: Any, seeds: np.ndarray, n: int) -> RunPictures:
        return RunPictures(d, sc.timing.fps, seeds, n, contact=plots, overlay=overlay)

    t0 = time.perf_counter()
    sc, cols, pics = simulate(name, frames, seed, pictures=pictures if (plots or overlay) else None)
    seconds = time.perf_counter() - t0
    write_csv(os.path.join(d, "frames.csv"), cols, COLUMNS + TRUTH_COLUMNS)
    if plots:
        write_plots(d, cols, name, truth=True)
    if pics is not None:
        pics.finish(cols)
    s = summarize(name, cols, sc.timing.fps, seconds)
    s.note = sc.note
    with open(os.path.join(d, "summary.txt"), "w") as f:
        f.write(format_summary(s) + "\n")
    return s


def cmd_demo(args: argparse.Namespace) -> int:
    names = [args.scenario] if args.scenario else list(DEMO_SCENARIOS)
    if args.frames is not None and args.frames < 2:
        raise CliError("--frames must be >= 2")
    t0 = time.perf_counter()
    ok = True
    for name in names:
        s = demo_scenario(name, args.out, args.frames, args.seed, plots=not args.no_plots, overlay=args.overlay)
        print(format_summary(s))
        extra = ", overlay" if args.overlay else ""
        print(f"  -> {os.path.join(args.out, name)}/ (frames.csv, *.png, contact.png{extra}, summary.txt)"
              if not args.no_plots else f"  -> {os.path.join(args.out, name)}/ (frames.csv{extra}, summary.txt)")
        ok &= s.passed
    print(f"relalt demo: {len(names)} scenario(s) in {time.perf_counter() - t0:.1f} s; "
          f"targets {'all met' if ok else 'NOT all met'}")
    return 0 if ok else 1


# ---- run: real video + telemetry CSV ---------------------------------------------------------

TELEMETRY_DOC = """\
telemetry CSV: a header row, then one row per sample, time stamps increasing. Columns (any order,
others ignored): t [s, the video's clock]; attitude as roll, pitch, yaw [rad, 3-2-1] or qw, qx,
qy, qz (Hamilton, body to NED); optional north, east, down [m, NED, the camera (or UAV with
--lever-body/--lever-gimbal); absent or empty cells: no position then, h is still measured];
optional azimuth, elevation [rad, gimbal, +elevation down;
default --mount, 0 and pi/2: a camera looking straight down]; optional altitude [m, up, absolute:
gives the ground elevation; an empty cell: unknown].

exit status: 0 done; 2 a bad input (one line, nothing written); 3 the run finished but no frame
got an estimate (frames.csv has each frame's status)."""


def read_telemetry_csv(path: str, mount: Tuple[float, float] = (0.0, math.pi / 2)) -> Dict[str, np.ndarray]:
    """The telemetry CSV's columns (TELEMETRY_DOC); `mount` (azimuth, elevation) [rad] where it has no
    gimbal columns."""
    if not os.path.isfile(path):
        raise CliError(f"telemetry file not found: {path}")
    with open(path, newline="") as f:
        reader = csv.reader(f)
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            raise CliError(f"{path}: empty file") from None
        rows = [r for r in reader if r and any(x.strip() for x in r)]
    idx = {h: i for i, h in enumerate(header)}
    if all(c in idx for c in ("qw", "qx", "qy", "qz")):
        att = ["qw", "qx", "qy", "qz"]
    elif all(c in idx for c in ("roll", "pitch", "yaw")):
        att = ["roll", "pitch", "yaw"]
    else:
        raise CliError(f"{path}: missing attitude columns: need roll, pitch, yaw or qw, qx, qy, qz "
                       f"(header: {', '.join(header)})")
    if "t" not in idx:
        raise CliError(f"{path}: missing column 't' (header: {', '.join(header)})")
    # h needs no position: north, east, down are optional (all three or none), an empty cell
    # is a row without one (no GPS fix then).
    pos = [c for c in ("north", "east", "down") if c in idx]
    if pos and len(pos) != 3:
        raise CliError(f"{path}: north, east, down come together: only {', '.join(pos)} (header: {', '.join(header)})")
    if not rows:
        raise CliError(f"{path}: no telemetry rows")
    opt = [c for c in ("azimuth", "elevation", "altitude") if c in idx]
    data: Dict[str, List[float]] = {c: [] for c in ["t"] + pos + att + opt}
    may_be_empty = {"altitude", "north", "east", "down"}
    for line, r in enumerate(rows, start=2):
        for c in data:
            i = idx[c]
            s = r[i].strip() if i < len(r) else ""
            if c in may_be_empty and not s:
                data[c].append(math.nan)
                continue
            try:
                x = float(s)
            except ValueError:
                raise CliError(f"{path} line {line}: column '{c}': {s!r} is not a number") from None
            if not math.isfinite(x):
                raise CliError(f"{path} line {line}: column '{c}' is not finite")
            data[c].append(x)
    out = {c: np.asarray(v, dtype=float) for c, v in data.items()}
    if np.any(np.diff(out["t"]) <= 0):
        i = int(np.argmax(np.diff(out["t"]) <= 0)) + 3
        raise CliError(f"{path} line {i}: column 't' must increase")
    n = len(out["t"])
    if att[0] == "roll":
        out["quaternion"] = quat_from_euler(out["roll"], out["pitch"], out["yaw"])
    else:
        q = np.stack([out["qw"], out["qx"], out["qy"], out["qz"]], axis=1)
        norm = np.linalg.norm(q, axis=1)
        if np.any(norm < 1e-9):
            raise CliError(f"{path}: a zero quaternion (line {int(np.argmax(norm < 1e-9)) + 2})")
        out["quaternion"] = q / norm[:, None]
    for c in ("north", "east", "down"):
        out.setdefault(c, np.full(n, math.nan))
    out.setdefault("azimuth", np.full(n, float(mount[0])))
    out.setdefault("elevation", np.full(n, float(mount[1])))
    return out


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


#: relalt run's exit status when it ran but no frame got an estimate (frames.csv says why per frame).
EXIT_NO_ESTIMATE = 3


def _number(value: Optional[float], option: str, positive: bool = False) -> float:
    """A number option checked: finite (and > 0); the error names it and its value."""
    if value is None or not math.isfinite(value) or (positive and value <= 0):
        raise CliError(f"{option} {'(none)' if value is None else format(value, 'g')}: must be a "
                       f"{'positive ' if positive else ''}finite number")
    return float(value)


def _tracker_message(e: Exception) -> str:
    """The tracker's refusal for the CLI: points numbered from 1 as --points gives them, no
    Python-API hint."""
    msg = str(e).replace(" (TrackerError.result has the details)", "")
    return re.sub(r"\bpoint (\d+) \(u=", lambda m: f"point {int(m.group(1)) + 1} (u=", msg)


def _start_end(args: argparse.Namespace, src: Any) -> Tuple[int, Optional[int]]:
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


def cmd_run(args: argparse.Namespace) -> int:
    """relalt run (module docstring); everything is checked before a frame is processed and the
    output folder is written as a temporary one, renamed into place at the end (cli_run_io)."""
    marker = parse_marker(args.marker) if args.marker else None
    if marker is not None and (args.points is not None or args.length is not None):
        raise CliError("--marker finds the target itself: give it without --points and --length")
    if marker is None and (args.points is None or args.length is None):
        raise CliError("give --points and --length (two points of known distance), or --marker DICT:ID:SIDE")
    if marker is None:
        _number(args.length, "--length", positive=True)
    pts = None if marker else np.array(_floats(args.points, 4, "--points"), dtype=float).reshape(2, 2)
    if args.fps is not None:
        _number(args.fps, "--fps", positive=True)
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
    valid = log.position_valid
    relative_frame = not valid.all()  # cli_position: h on every frame, absolute where there is a position

    def make_pipe(relative: bool = False) -> Any:
        # Made in the camera's frame, the filter follows the target relative to the UAV, whose own
        # manoeuvres are in that motion: its q is --relative-accel-psd.
        pipe = _core.Pipeline(K, tracker=_core.TrackerOptions(refine=args.refine),
                              latency=latency, lever_body=lever_b, lever_gimbal=lever_g,
                              pixel_sigma=args.pixel_sigma, attitude_sigma=args.attitude_sigma * DEG,
                              gimbal_sigma=args.gimbal_sigma * DEG, position_sigma=args.position_sigma,
                              altitude_sigma=args.altitude_sigma,
                              accel_psd=args.relative_accel_psd if relative else args.accel_psd,
                              relative_accel_psd=args.relative_accel_psd,
                              telemetry_capacity=max(2, len(tel["t"])), **target)
        if marker is not None:
            pipe.set_marker(marker[0], marker[1])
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
        rc = _run_into(tmp, args, log, tel, marker, pts, pipe, make_pipe, all_frames, points, stamps, times, fps,
                       todo, valid, relative_frame, src, skip)
    except BaseException:
        _run_io.discard(tmp)
        raise
    _run_io.publish(tmp, args.out)
    if previous:
        print(f"  (the previous run in {args.out}/ was replaced: the folder holds only this run's files)")
    return rc


def _run_into(out: str, args: argparse.Namespace, log: Any, tel: Dict[str, np.ndarray], marker: Any,
              pts: Optional[np.ndarray], pipe: Any, make_pipe: Callable[[], Any], all_frames: Callable[[], Any],
              points: Any, stamps: List[float], times: Any, fps: float, n: int, valid: np.ndarray,
              relative_frame: bool, src: Any, skip: int = 0) -> int:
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
        print(f"  target position (north, east, down, filtered_*, camera_*): {located} of {int(est.sum())} frames "
              f"with an estimate; the others are empty: {log.position_note or 'no position at their capture time'}"
              "; h, sigma and the target relative to the camera (rel_*) are on every frame with an estimate")
    if marker is not None:
        p = cols["p_value"][est]
        print(f"  marker {marker[0]}:{marker[1]} ({marker[2]:g} m): found first in frame {start['first_detection']}, "
              f"detected {start['detections']} times; "
              + (f"chi2 p-value median {np.median(p):.3g} over the frames with an estimate" if p.size else
                 "no frame with an estimate: no chi2 p-value"))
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
        return EXIT_NO_ESTIMATE
    return 0


def _core_tracker_error() -> type:
    from ._errors import TrackerError
    return TrackerError


# ---- main -----------------------------------------------------------------------------------------

class OneLineParser(argparse.ArgumentParser):
    """argparse whose complaints are one line (`relalt: error: …`, exit 2) naming the option,
    not a usage dump; the subcommands' parsers are of this class too."""

    def error(self, message: str) -> None:  # type: ignore[override]
        print(f"relalt: error: {message} (see {self.prog} --help)", file=sys.stderr)
        sys.exit(2)


def _negative_values(argv: Sequence[str]) -> List[str]:
    """`--points -5,10,20,30` as `--points=-5,10,20,30`: argparse takes a value starting with '-'
    that is not a plain number for an option, and refuses."""
    out: List[str] = []
    for tok in argv:
        if out and out[-1].startswith("--") and "=" not in out[-1] and re.match(r"^-[\d.]", tok):
            out[-1] = f"{out[-1]}={tok}"
        else:
            out.append(tok)
    return out


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="relalt", description=_help.plain(__doc__), formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=f"relalt {_core.__version__}")
    sub = p.add_subparsers(dest="command")
    d = sub.add_parser("demo", help="simulated flights through the pipeline: CSV, plots, summary")
    d.add_argument("--scenario", choices=SCENARIOS + MARKER_SCENARIOS,
                   help="one scenario (default: paper-stationary, paper-moving and paper-moving-marker, the "
                        "same flight with an AprilTag found without a click)")
    d.add_argument("--out", default=DEFAULT_OUT, help=f"output folder (default ./{DEFAULT_OUT})")
    d.add_argument("--frames", type=int, default=None, help="frames per scenario (default: the preset's)")
    d.add_argument("--seed", type=int, default=1, help="simulation seed (default 1)")
    d.add_argument("--no-plots", action="store_true", help="CSV and summary only (no plots, no contact sheet)")
    d.add_argument("--overlay", action="store_true",
                   help="also write overlay.mp4: every frame with the points, their states, h and the status")
    r = sub.add_parser("run", help="replay a real video with a telemetry CSV or a flight log",
                       epilog=TELEMETRY_DOC + "\n\n" + _logs_cli.LOG_DOC,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    r.add_argument("--video", required=True, help="video file (anything OpenCV reads) or a folder of images")
    r.add_argument("--telemetry", required=True,
                   help="telemetry CSV (columns below) or flight log (.ulg, .bin, .tlog)")
    r.add_argument("--intrinsics", required=True, help="OpenCV calibration YAML (camera_matrix, distortion_coefficients)")
    r.add_argument("--length", type=float, default=None, help="target length [m] (with --points)")
    r.add_argument("--points", default=None, help="u1,v1,u2,v2: the two target points in the first frame [px]")
    r.add_argument("--marker", default=None,
                   help="DICT:ID:SIDE, e.g. apriltag_36h11:3:0.5: no clicks, the marker's four corners are found "
                        "(first frame that shows it) and found again in every frame, in a window around where "
                        "it is predicted (the whole frame when it is not there); SIDE is its black square [m]")
    r.add_argument("--redetect-every", type=int, default=1,
                   help="--marker: find it in every frame (1, the default: tracked corners only bridge a frame "
                        "where it is not found: column 'bridged'), or every N frames, tracked between (0: only "
                        "when lost)")
    r.add_argument("--min-p-value", type=float, default=1e-3,
                   help="--marker: frames whose chi-square p-value is below this are 'inconsistent' (no estimate)")
    r.add_argument("--refine", choices=("none", "corner", "blob"), default="none",
                   help="what the tracker does to --points: none (default: track them as given), corner (snap to a "
                        "Shi-Tomasi corner within 2 px, if unambiguous), blob (the centre of the dot or light under each)")
    r.add_argument("--latency", type=float, default=0.0,
                   help="camera latency: frame time − capture time [s] (with --frame-times trigger the frame time is "
                        "the trigger's: -0.03 for a camera exposing 30 ms after it)")
    r.add_argument("--fps", type=float, default=None, help="frame rate (needed for a folder of images)")
    r.add_argument("--t0", type=float, default=0.0, help="time stamp of the first frame on the telemetry clock [s] "
                   "(--frame-times fps)")
    r.add_argument("--start", type=float, default=None,
                   help="first frame to process, as a time from the video's first frame [s] (e.g. past black frames); "
                        "--points are then in that frame, and frames.csv keeps the video's frame numbers")
    r.add_argument("--end", type=float, default=None, help="stop before the frame at this time from the first frame [s]")
    r.add_argument("--out", default="relalt-run", help="output folder (default ./relalt-run)")
    r.add_argument("--lever-body", default="0,0,0", help="gimbal pivot from the telemetry position, body axes [m]")
    r.add_argument("--lever-gimbal", default="0,0,0", help="camera from the pivot, gimbal axes [m]")
    r.add_argument("--pixel-sigma", type=float, default=0.3, help="tracked pixel σ [px] (default: %(default)s)")
    r.add_argument("--attitude-sigma", type=float, default=0.3, help="attitude σ per axis [deg] (default: %(default)s)")
    r.add_argument("--gimbal-sigma", type=float, default=0.1, help="gimbal angle σ [deg] (default: %(default)s)")
    r.add_argument("--position-sigma", type=float, default=0.5, help="position σ per axis [m] (default: %(default)s)")
    r.add_argument("--altitude-sigma", type=float, default=0.5, help="absolute altitude σ [m] (default: %(default)s)")
    r.add_argument("--accel-psd", type=float, default=0.05, help="target acceleration PSD of the filter [m²/s³] (default: %(default)s)")
    r.add_argument("--relative-accel-psd", type=float, default=2.0,
                   help="acceleration PSD of the filter of the target relative to the UAV, in a run without a "
                        "position (it holds the UAV's own manoeuvres) [m²/s³] (default: %(default)s)")
    r.add_argument("--no-plots", action="store_true", help="CSV only (no plots, no contact sheet)")
    r.add_argument("--scale-intrinsics", action="store_true",
                   help="the calibration was made at another image size of the same lens and field of view: scale it "
                        "to the video's (without this a size mismatch is an error)")
    r.add_argument("--geojson", action="store_true",
                   help="also write target.geojson: the target's track (latitude, longitude) for a map; needs a log "
                        "with a geodetic origin (PX4 ref_lat/ref_lon, ArduPilot ORGN/POS, MAVLink GPS_GLOBAL_ORIGIN)")
    r.add_argument("--overlay", action="store_true",
                   help="also write overlay.mp4 (MJPG .avi or PNG frames if that encoder is missing): every "
                        "frame with the points, their states, h +/- sigma and the status, at the input's frame rate")
    _logs_cli.add_log_arguments(r, run=True)
    _logs_cli.add_parser(sub)
    _batch_cli.add_parser(sub)
    _frame_cli.add_parser(sub)
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = build_parser()
    args = parser.parse_args(_negative_values(sys.argv[1:] if argv is None else list(argv)))
    if args.command is None:
        args = parser.parse_args(["demo"])
    try:
        if args.command == "demo":
            return cmd_demo(args)
        if args.command == "run":
            return cmd_run(args)
        if args.command == "telemetry":
            return _logs_cli.cmd_telemetry(args, read_telemetry_csv)
        if args.command == "batch":
            return _batch_cli.cmd_batch(args)
        if args.command == "frame":
            try:
                return _frame_cli.cmd_frame(args, _core, _run_io.Video, CliError)
            except _run_io.RunError as e:
                raise CliError(str(e)) from None
    except CliError as e:
        print(f"relalt: error: {e}", file=sys.stderr)
        return 2
    except (ValueError, OSError) as e:
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        print(f"relalt: error: {msg}", file=sys.stderr)
        return 2
    parser.error(f"unknown command {args.command}")
    return 2


if __name__ == "__main__":
    sys.exit(main())
