"""The demo: simulated flights (relalt.sim) through a relalt.Pipeline, their per-frame columns beside
the truth, the accuracy figures and the targets they are held to. `relalt demo` (relalt.cli_demo)
runs it; below it: the per-frame loop (relalt.replay_loop), the CSV (relalt.replay_io) and the
figures (relalt.figures). Imports no command line module."""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Iterator, List, Optional, Tuple

import numpy as np

from . import _core
from . import sim as _sim
from .figures import write_plots
from .replay_io import write_csv
from .replay_loop import COLUMNS, TRUTH_COLUMNS, RunPictures, run_frames

DEFAULT_OUT = "relalt-demo"
PAPER_SCENARIOS = ("paper-stationary", "paper-moving")
SCENARIOS = tuple(_sim.scenario_names())  # the presets, named once: in the C++ sim (src/sim/presets.cpp)
# The same flights with an AprilTag (apriltag_36h11 id 0, side = the target length) for a target:
# found without a click, its four corners tracked, h from all six distances (estimate_shape).
MARKER = ("apriltag_36h11", 0)
MARKER_SCENARIOS = tuple(f"{n}-marker" for n in SCENARIOS)
DEMO_SCENARIOS = PAPER_SCENARIOS + ("paper-moving-marker",)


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
