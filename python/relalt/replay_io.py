"""A replay's files: the per-frame CSV it writes (write_csv) and the telemetry CSV it reads
(read_telemetry_csv, TELEMETRY_DOC). Below relalt.replay."""

from __future__ import annotations

import csv
import math
import os
from typing import Dict, List, Sequence, Tuple

import numpy as np

from . import _core
from .cli_common import CliError
from .logs.common import quat_from_euler


def write_csv(path: str, cols: Dict[str, np.ndarray], names: Sequence[str]) -> None:
    """The per-frame CSV; a 'status_name' column is the status' name (PipelineStatus) beside its number."""
    ints = {"frame", "status", "state1", "state2", "detected", "bridged", "n_markers", "markers_used", "markers_found",
            "n_corners"}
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
                if name in ints and np.isfinite(x):
                    row.append(str(int(x)))
                elif not np.isfinite(x):
                    row.append("")
                else:  # degrees of latitude/longitude need 12 digits for a millimetre
                    row.append(f"{x:.12g}" if name.endswith(("latitude", "longitude")) else f"{x:.9g}")
            w.writerow(row)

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
        raise CliError(f"{path}: a folder, not a telemetry file" if os.path.isdir(path)
                       else f"telemetry file not found: {path}")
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