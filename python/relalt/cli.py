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
import math
import os
import re
import sys
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Iterator, List, Optional, Sequence, Tuple

import numpy as np

from . import _core
from . import batch_cli as _batch_cli
from . import cli_frame as _frame_cli
from .cli_common import CliError, OneLineParser, _floats, _plt, _warn  # noqa: F401 (relalt.cli.CliError, as before)
from . import cli_help as _help
from . import cli_run_io as _run_io
from . import cli_telemetry as _logs_cli
from . import replay_args as _replay_args
from . import sim as _sim
# relalt run is relalt.replay's; these names stay importable from relalt.cli, as before.
from .figures import write_plots
from .replay import (DEG, EXIT_NO_ESTIMATE, RunOptions, _core_tracker_error, _number,  # noqa: F401
                     _run_into, _start_end, _tracker_message, parse_marker, replay)
from .replay_io import TELEMETRY_DOC, read_telemetry_csv, write_csv  # noqa: F401
from .replay_loop import COLUMNS, TRUTH_COLUMNS, Observer, RunPictures, _progress, result_row, run_frames  # noqa: F401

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



# ---- run: real video + telemetry CSV (relalt.replay) ---------------------------------------

def cmd_run(args: argparse.Namespace) -> int:
    """relalt run (module docstring): the parsed options, replayed by relalt.replay."""
    return replay(RunOptions.from_namespace(args)).exit_status


# ---- main -----------------------------------------------------------------------------------------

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
    r = sub.add_parser("run", help=_replay_args.HELP, **_replay_args.PARSER)
    _replay_args.add_arguments(r)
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
