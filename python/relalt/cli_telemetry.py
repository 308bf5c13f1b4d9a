"""``relalt telemetry LOG -o telemetry.csv [--plot]`` and the flight-log options of ``relalt run``.

``relalt telemetry`` exports a flight log (PX4 .ulg, ArduPilot .bin, MAVLink .tlog: relalt.logs)
to the telemetry CSV ``relalt run`` reads, so that it can be inspected, edited or fed to other
tools; ``--triggers`` writes the camera's capture times, ``--plot`` a quick look at attitude,
position and gimbal over time with the capture times marked.

``relalt run --telemetry`` takes a log or a CSV (by extension, or ``--telemetry-format``);
``--frame-times trigger`` stamps frame k with the (k + N)-th capture/trigger message of the log
(``--first-trigger N``), ``fps`` (the default) with ``--t0 + k/fps``.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
from dataclasses import dataclass
from typing import Any, Callable, Dict, Optional, Tuple

import numpy as np

from . import cli_help as _help
from .cli_common import _floats, _plt, _warn
from . import logs
from .logs import GIMBAL_CHOICES, MAX_GAP, LogError, Telemetry

DEG = math.pi / 180.0

LOG_DOC = """\
flight logs (pip install 'relalt[logs]'): PX4 .ulg (vehicle_attitude, vehicle_local_position,
vehicle_global_position or vehicle_air_data, gimbal_device_attitude_status, camera_capture or
camera_trigger), ArduPilot .bin (ATT, XKF1, POS, MNT, CAM or TRIG), MAVLink .tlog (ATTITUDE,
LOCAL_POSITION_NED, GLOBAL_POSITION_INT, GIMBAL_DEVICE_ATTITUDE_STATUS, CAMERA_TRIGGER); times
are the log's own (seconds since the autopilot booted). README: "Telemetry from flight logs"."""


def add_log_arguments(p: argparse.ArgumentParser, run: bool) -> None:
    """The options that say how to read a log (both commands) and, for run, the frame times."""
    p.add_argument("--telemetry-format", choices=("auto",) + logs.FORMATS, default="auto",
                   help="the telemetry file's format (default: by extension: .ulg, .bin, .tlog, .csv)")
    p.add_argument("--gimbal", choices=GIMBAL_CHOICES, default="auto",
                   help="a log's gimbal attitude: auto (in the frame its flags say), vehicle or earth (that frame "
                        "whatever the flags say), fixed (ignore it: --mount)")
    p.add_argument("--mount", default="0,90",
                   help="azimuth,elevation [deg] of a fixed camera, used when the telemetry has no gimbal angles "
                        "(default 0,90: looking straight down)")
    if run:
        p.add_argument("--frame-times", choices=("fps", "trigger"), default="fps",
                       help="fps: frame k at --t0 + k/fps (default); trigger: frame k at the time of the log's "
                            "(k + --first-trigger)-th camera capture/trigger message")
        p.add_argument("--first-trigger", type=int, default=0,
                       help="with --frame-times trigger: the trigger of frame 0 (0-based; skip test shots with N > 0; "
                            "N < 0: the video started -N frames before the first logged trigger)")


def _mount(text: str) -> Tuple[float, float]:
    az, el = _floats(text, 2, "--mount (azimuth,elevation [deg])")
    return az * DEG, el * DEG


def load(path: str, args: argparse.Namespace, read_csv: Callable[..., Dict[str, np.ndarray]]) -> Telemetry:
    """The telemetry of `path` (a log, or a CSV read by read_csv(path, mount)); LogError (one
    line, exit 2) for anything unusable, including a missing reader package."""
    mount = _mount(args.mount)
    fmt = logs.format_of(path, args.telemetry_format)
    if fmt == "csv":
        c = read_csv(path, mount=mount)
        tel = Telemetry(t=c["t"], quaternion=c["quaternion"], azimuth=c["azimuth"], elevation=c["elevation"],
                        position_ned=np.stack([c["north"], c["east"], c["down"]], axis=1),
                        altitude=c.get("altitude"), source=path, format="csv")
        ok = tel.position_valid
        if not ok.all():
            tel.position_note = (f"no position: {os.path.basename(path)} has no north, east, down"
                                 if not ok.any() else
                                 f"position in {int(ok.sum())} of {len(ok)} rows of {os.path.basename(path)}")
            tel.notes.append(tel.position_note)
        return tel
    try:
        return logs.read(path, fmt, args.gimbal, mount)
    except ImportError as e:
        raise LogError(str(e)) from None


def describe(tel: Telemetry) -> str:
    """One line: what the telemetry is."""
    rate = (len(tel) - 1) / (tel.t[-1] - tel.t[0]) if len(tel) > 1 and tel.t[-1] > tel.t[0] else math.nan
    trig = f", {len(tel.triggers)} capture times" if tel.format != "csv" else ""
    return (f"{os.path.basename(tel.source)} ({tel.format}): {len(tel)} samples, {tel.t[0]:.3f}..{tel.t[-1]:.3f} s "
            f"({rate:.1f} Hz){trig}")


def warn_gaps(tel: Telemetry, max_gap: float = MAX_GAP) -> None:
    g = tel.gaps(max_gap)
    if g:
        t, d = max(g, key=lambda x: x[1])
        _warn(f"the telemetry has {len(g)} gap(s) longer than {max_gap:g} s (the longest {d:.2f} s after t = {t:.3f} s): "
              "frames captured in them get no_telemetry")


# ---- frame times (relalt run) ---------------------------------------------------------------------

@dataclass
class FrameTimes:
    """Frame k's time stamp on the telemetry's clock (its capture time is that minus the latency)."""

    stamp: Callable[[int], float]
    fps: float      #: for the overlay video
    untimed: int    #: frames 0..untimed-1 precede the first logged trigger: no capture time


def frame_times(args: argparse.Namespace, tel: Telemetry, n: int, fps: Optional[float],
                exact: bool = True) -> FrameTimes:
    """--frame-times fps or trigger for a video of n frames (0: unknown) at `fps` (None: unknown).
    LogError for what cannot work (no overlap with the telemetry, fewer triggers than frames);
    a warning line for what leaves some frames without telemetry. exact False: n is what a
    video's header announces, which can be more than the file holds: fewer triggers than that is
    a warning, and an error only at a frame that has none."""
    latency = args.latency
    if args.frame_times == "fps":
        if not (fps and fps > 0):
            raise LogError("the frame rate is unknown (a folder of images, or a video without one): pass --fps")
        t0 = args.t0
        if n > 0:
            cap = t0 + np.arange(n) / fps - latency
            if cap[-1] < tel.t[0] or cap[0] > tel.t[-1]:
                raise LogError(f"the video's frames (capture times {cap[0]:.3f}..{cap[-1]:.3f} s) do not overlap the "
                               f"telemetry ({tel.t[0]:.3f}..{tel.t[-1]:.3f} s): check --t0, --fps, --latency")
            _warn_outside(cap, tel, "frame(s)")
        return FrameTimes(lambda k: t0 + k / fps, fps, 0)

    name = os.path.basename(tel.source)
    if tel.format == "csv":
        raise LogError("--frame-times trigger needs a flight log with camera capture/trigger messages (a telemetry "
                       "CSV has none): use --frame-times fps")
    trig, first = tel.triggers, args.first_trigger
    if len(trig) == 0:
        raise LogError(f"{name}: no camera capture/trigger messages: use --frame-times fps")
    if first >= len(trig):
        raise LogError(f"--first-trigger {first}: the log has {len(trig)} trigger(s)")
    have = len(trig) - first
    if n > have and exact:
        raise LogError(f"{n} frames but {have} trigger(s) from --first-trigger {first} on ({len(trig)} in {name}): "
                       "check --first-trigger, or use --frame-times fps")
    if n > have:
        _warn(f"the video's header announces {n} frames, {name} has {have} trigger(s) from --first-trigger {first} on: "
              "fine if the video holds no more (headers can overstate it), else the run stops at the first frame "
              "without one")
        n = have
    if n and n < have:
        _warn(f"{have - n} trigger(s) after the last frame are not used (frame k is trigger k + {first})")
    dt = float(np.median(np.diff(trig))) if len(trig) > 1 else 1.0 / (fps or 1.0)
    untimed = max(0, -first)
    if untimed:
        _warn(f"frames 0..{untimed - 1} precede the first logged trigger (--first-trigger {first}): no capture time, "
              "status no_telemetry")
    # Untimed frames get stamps before the telemetry (so: no_telemetry), in order before trigger 0.
    before = min(float(trig[0]), float(tel.t[0]) + latency) - 1.0

    def stamp(k: int) -> float:
        j = k + first
        if j < 0:
            return before + j * dt
        if j >= len(trig):
            raise LogError(f"frame {k} has no trigger ({len(trig)} in {name}, --first-trigger {first})")
        return float(trig[j])

    stop = len(trig) if n == 0 else first + n
    _warn_outside(trig[max(first, 0):stop] - latency, tel, "trigger(s)")
    return FrameTimes(stamp, fps if fps and fps > 0 else 1.0 / dt, untimed)


def _warn_outside(cap: np.ndarray, tel: Telemetry, what: str) -> None:
    early, late = int(np.sum(cap < tel.t[0])), int(np.sum(cap > tel.t[-1]))
    if early or late:
        _warn(f"{early} {what} captured before the telemetry starts ({tel.t[0]:.3f} s) and {late} after it ends "
              f"({tel.t[-1]:.3f} s): no_telemetry")


def clear_untimed(cols: Dict[str, np.ndarray], times: FrameTimes) -> None:
    """An untimed frame's stamp was a placeholder: its time columns say 'unknown'."""
    for c in ("time", "capture_time"):
        cols[c][:times.untimed] = np.nan


# ---- relalt telemetry -----------------------------------------------------------------------------

def add_parser(sub: Any) -> None:
    t = sub.add_parser("telemetry", help="export a flight log's telemetry to the CSV `relalt run` reads (and plot it)",
                       description=_help.plain(__doc__), epilog=LOG_DOC, formatter_class=argparse.RawDescriptionHelpFormatter)
    t.add_argument("log", help="flight log: .ulg, .bin, .tlog (or a telemetry .csv)")
    t.add_argument("-o", "--out", help="telemetry CSV to write (required unless --info)")
    t.add_argument("--info", action="store_true",
                   help="say what the log holds (topics/messages, rates, time spans) and what relalt would use from "
                        "it, with the position's validity over time; writes nothing")
    t.add_argument("--euler", action="store_true", help="attitude as roll, pitch, yaw [rad] instead of qw, qx, qy, qz")
    t.add_argument("--triggers", metavar="CSV", help="also write the camera's capture times: index, t [s]")
    t.add_argument("--plot", nargs="?", const="", metavar="PNG",
                   help="also plot attitude, position, gimbal and capture times (default: the CSV's name, .png)")
    add_log_arguments(t, run=False)


def cmd_telemetry(args: argparse.Namespace, read_csv: Callable[..., Dict[str, np.ndarray]]) -> int:
    if not os.path.isfile(args.log):
        raise LogError(f"{args.log}: a folder, not a telemetry file" if os.path.isdir(args.log)
                       else f"telemetry file not found: {args.log}")
    if args.info:
        return _info(args, read_csv)
    if not args.out:
        raise LogError("relalt telemetry: give -o CSV (or --info to only look at the log)")
    tel = load(args.log, args, read_csv)
    out_dir = os.path.dirname(os.path.abspath(args.out))
    if not os.path.isdir(out_dir):
        raise LogError(f"-o {args.out}: no such folder {out_dir}")
    for opt, path in (("-o", args.out), ("--triggers", args.triggers)):
        if path and os.path.isdir(path):
            raise LogError(f"{opt} {path}: a folder, not a CSV file")
    try:
        logs.write_csv(args.out, tel, euler=args.euler)
        written = [args.out]
        if args.triggers:
            _write_triggers(args.triggers, tel)
            written.append(args.triggers)
    except OSError as e:
        where = str(e.filename or args.out).rsplit(".tmp", 1)[0]  # (the CSVs are written to PATH.tmpPID, then renamed)
        raise LogError(f"{where}: cannot be written ({e.strerror or 'an I/O error'})") from None
    if args.plot is not None:
        png = args.plot or os.path.splitext(args.out)[0] + ".png"
        if plot(tel, png):
            written.append(png)
    print(f"relalt telemetry: {describe(tel)}")
    for note in tel.notes:
        print(f"  {note}")
    warn_gaps(tel)
    print(f"  -> {', '.join(written)}")
    return 0


def _info(args: argparse.Namespace, read_csv: Callable[..., Dict[str, np.ndarray]]) -> int:
    """--info: the log's contents, then what relalt would use (or the one line why it cannot)."""
    from .logs import info
    fmt = logs.format_of(args.log, args.telemetry_format)
    if fmt != "csv":
        try:
            lines, _ = info.describe(args.log, fmt)
        except ImportError as e:
            raise LogError(str(e)) from None
        print("\n".join(lines))
    try:
        tel = load(args.log, args, read_csv)
    except (LogError, ValueError) as e:
        print(f"relalt would refuse it: {str(e).splitlines()[0]}")
        return 2
    print(f"{describe(tel)}")
    print("\n".join(info.usage_lines(tel)))
    return 0


def _write_triggers(path: str, tel: Telemetry) -> None:
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["index", "t"])
        for i, t in enumerate(tel.triggers):
            w.writerow([i, repr(float(t))])
    os.replace(tmp, path)


def plot(tel: Telemetry, path: str) -> bool:
    """Attitude, position (and altitude), gimbal over time; capture times as ticks. False (and a
    line on stderr) without matplotlib."""
    plt = _plt()
    if plt is None:
        _warn("matplotlib is not installed (pip install 'relalt[cli]'): no plot")
        return False
    from .logs.common import euler_from_quaternion
    t = tel.t
    e = np.degrees(euler_from_quaternion(tel.quaternion))
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for i, name in enumerate(("roll", "pitch", "yaw")):
        axes[0].plot(t, e[:, i], lw=1, label=name)
    axes[0].set_ylabel("attitude [deg]")
    for i, name in enumerate(("north", "east", "down")):
        axes[1].plot(t, tel.position_ned[:, i], lw=1, label=name)
    if tel.altitude is not None and np.isfinite(tel.altitude).any():
        axes[1].plot(t, tel.altitude - np.nanmedian(tel.altitude), lw=1, ls="--",
                     label=f"altitude − {np.nanmedian(tel.altitude):.1f} m")
    axes[1].set_ylabel("position NED [m]")
    axes[2].plot(t, np.degrees(tel.azimuth), lw=1, label="azimuth")
    axes[2].plot(t, np.degrees(tel.elevation), lw=1, label="elevation (+ down)")
    axes[2].set_ylabel("gimbal [deg]")
    axes[2].set_xlabel("time [s] (the log's clock)")
    for ax in axes:
        for c in tel.triggers:
            ax.axvline(c, color="0.75", lw=0.5, zorder=0)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7)
    axes[0].set_title(f"{os.path.basename(tel.source)}: telemetry"
                      + (f", {len(tel.triggers)} capture times (grey)" if len(tel.triggers) else ""))
    fig.savefig(path, dpi=90, bbox_inches="tight")
    plt.close(fig)
    return True
