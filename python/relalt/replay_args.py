"""relalt.replay's RunOptions as a `relalt run` command line: add_arguments(parser) adds one option
per RunOptions field (--pixel-sigma for pixel_sigma, a flag for a bool field, the same defaults),
parser() is the `relalt run` parser, options(args) the RunOptions of what it parsed. relalt.cli's
`relalt run` and the `relalt batch` manifest (relalt.batch_manifest: a row and its ``options`` cell
are checked by this parser, so with `relalt run`'s messages) both use it; neither reads argparse's
internals. Imports no command line module but cli_common and cli_telemetry (the log options)."""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any, Dict, Tuple

from . import cli_telemetry as _logs_cli
from .cli_common import OneLineParser
from .replay import RunOptions
from .replay_io import TELEMETRY_DOC

#: `relalt run`'s one-line help in `relalt --help`, and the keywords of its parser.
HELP = "replay a real video with a telemetry CSV or a flight log"
PARSER: Dict[str, Any] = dict(epilog=TELEMETRY_DOC + "\n\n" + _logs_cli.LOG_DOC,
                              formatter_class=argparse.RawDescriptionHelpFormatter)


class _JoinMarkers(argparse.Action):
    """--marker repeated: the values joined by commas (one string, RunOptions.marker)."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any,
                 option_string: Any = None) -> None:
        old = getattr(namespace, self.dest, None)
        setattr(namespace, self.dest, f"{old},{values}" if old else values)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """`relalt run`'s options, one per RunOptions field, in its order."""
    p.add_argument("--video", required=True, help="video file (anything OpenCV reads) or a folder of images")
    p.add_argument("--telemetry", required=True,
                   help="telemetry CSV (columns below) or flight log (.ulg, .bin, .tlog)")
    p.add_argument("--intrinsics", required=True, help="OpenCV calibration YAML (camera_matrix, distortion_coefficients)")
    p.add_argument("--length", type=float, default=None, help="target length [m] (with --points)")
    p.add_argument("--points", default=None, help="u1,v1,u2,v2: the two target points in the first frame [px]")
    p.add_argument("--marker", default=None, action=_JoinMarkers,
                   help="DICT:ID:SIDE, e.g. apriltag_36h11:3:0.5: no clicks, the marker's four corners are found "
                        "(first frame that shows it) and found again in every frame, in a window around where "
                        "it is predicted (the whole frame when it is not there); SIDE is its black square [m]. "
                        "DICT:ID:SIDE@X,Y[,YAW] places it on a landing pad (its centre [m] and turn [deg] in the "
                        "pad frame: docs/markers.md, Landing pads); repeat --marker or separate markers with commas "
                        "for a pad of several (e.g. a big one for far, small ones for near): every marker is looked "
                        "for in every frame, all the corners found go into one fit, and the target (position, "
                        "filter) is the pad's origin; frames.csv's n_markers, markers_used, markers_found (bit m = "
                        "the m-th marker given) and n_corners say which were used")
    p.add_argument("--pad", default=None,
                   help="a pad file (JSON, or YAML with PyYAML): {\"dictionary\": ..., \"markers\": [{\"id\", \"side\", "
                        "\"x\", \"y\", \"yaw_deg\"}, ...]} (relalt.pads); with --marker, their markers together")
    p.add_argument("--redetect-every", type=int, default=1,
                   help="--marker, one marker: find it in every frame (1, the default: tracked corners only bridge a frame "
                        "where it is not found: column 'bridged'), or every N frames, tracked between (0: only "
                        "when lost)")
    p.add_argument("--min-p-value", type=float, default=1e-3,
                   help="--marker/--pad: frames whose chi-square p-value is below this are 'inconsistent' (no estimate)")
    p.add_argument("--refine", choices=("none", "corner", "blob"), default="none",
                   help="what the tracker does to --points: none (default: track them as given), corner (snap to a "
                        "Shi-Tomasi corner within 2 px, if unambiguous), blob (the centre of the dot or light under each)")
    p.add_argument("--latency", type=float, default=0.0,
                   help="camera latency: frame time − capture time [s] (with --frame-times trigger the frame time is "
                        "the trigger's: -0.03 for a camera exposing 30 ms after it)")
    p.add_argument("--fps", type=float, default=None, help="frame rate (needed for a folder of images)")
    p.add_argument("--t0", type=float, default=0.0, help="time stamp of the first frame on the telemetry clock [s] "
                   "(--frame-times fps)")
    p.add_argument("--start", type=float, default=None,
                   help="first frame to process, as a time from the video's first frame [s] (e.g. past black frames); "
                        "--points are then in that frame, and frames.csv keeps the video's frame numbers")
    p.add_argument("--end", type=float, default=None, help="stop before the frame at this time from the first frame [s]")
    p.add_argument("--out", default="relalt-run", help="output folder (default ./relalt-run)")
    p.add_argument("--lever-body", default="0,0,0", help="gimbal pivot from the telemetry position, body axes [m]")
    p.add_argument("--lever-gimbal", default="0,0,0", help="camera from the pivot, gimbal axes [m]")
    p.add_argument("--pixel-sigma", type=float, default=None,
                   help="tracked pixel σ [px], the same on every frame (default: each point's own covariance, frame "
                        "by frame, from the tracker's evidence: alignment residual, forward-backward error; frames.csv "
                        "has it as pixel_sigma1/2)")
    p.add_argument("--attitude-sigma", type=float, default=0.3, help="attitude σ per axis [deg] (default: %(default)s)")
    p.add_argument("--gimbal-sigma", type=float, default=0.1, help="gimbal angle σ [deg] (default: %(default)s)")
    p.add_argument("--position-sigma", type=float, default=0.5, help="position σ per axis [m] (default: %(default)s)")
    p.add_argument("--altitude-sigma", type=float, default=0.5, help="absolute altitude σ [m] (default: %(default)s)")
    p.add_argument("--accel-psd", type=float, default=0.05, help="target acceleration PSD of the filter [m²/s³] (default: %(default)s)")
    p.add_argument("--relative-accel-psd", type=float, default=2.0,
                   help="acceleration PSD of the filter of the target relative to the UAV, in a run without a "
                        "position (it holds the UAV's own manoeuvres) [m²/s³] (default: %(default)s)")
    p.add_argument("--no-plots", action="store_true", help="CSV only (no plots, no contact sheet)")
    p.add_argument("--scale-intrinsics", action="store_true",
                   help="the calibration was made at another image size of the same lens and field of view: scale it "
                        "to the video's (without this a size mismatch is an error)")
    p.add_argument("--geojson", action="store_true",
                   help="also write target.geojson: the target's track (latitude, longitude) for a map; needs a log "
                        "with a geodetic origin (PX4 ref_lat/ref_lon, ArduPilot ORGN/POS, MAVLink GPS_GLOBAL_ORIGIN)")
    p.add_argument("--overlay", action="store_true",
                   help="also write overlay.mp4 (MJPG .avi or PNG frames if that encoder is missing): every "
                        "frame with the points, their states, h +/- sigma and the status, at the input's frame rate")
    _logs_cli.add_log_arguments(p, run=True)


def parser() -> argparse.ArgumentParser:
    """The `relalt run` parser, as `relalt run` has it (prog "relalt run": its messages end
    "(see relalt run --help)")."""
    p = OneLineParser(prog="relalt run", **PARSER)
    add_arguments(p)
    return p


def options(args: argparse.Namespace) -> RunOptions:
    """The RunOptions of a parsed `relalt run` command line (its other attributes ignored)."""
    return RunOptions.from_namespace(args)


def columns() -> Dict[str, Tuple[str, bool]]:
    """Each option by the names a manifest column may give it (pixel_sigma and pixel-sigma):
    (its flag, whether it is a yes/no flag: a bool field)."""
    out: Dict[str, Tuple[str, bool]] = {}
    for f in dataclasses.fields(RunOptions):
        flag, is_flag = "--" + f.name.replace("_", "-"), f.type in (bool, "bool")
        out[f.name.replace("_", "-")] = out[f.name] = (flag, is_flag)
    return out
