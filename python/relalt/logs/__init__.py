"""relalt.logs — flight logs as telemetry: PX4 ULog (pyulog), ArduPilot DataFlash (binlog: read
here) and MAVLink tlog (mavlog: pymavlink's message definitions), in the project's conventions (relalt.logs.common; README "Telemetry from
flight logs" has the table of messages, units, frames and time bases).

    tel = relalt.logs.read("flight.ulg")          # Telemetry: t, quaternion, azimuth, elevation,
    tel.t, tel.quaternion, tel.triggers           # position_ned, altitude, triggers (capture times)
    relalt.logs.write_csv("telemetry.csv", tel)   # what `relalt run --telemetry` reads

pyulog, pymavlink and pymap3d are the optional extra ``relalt[logs]``; they are imported only
when a log needs them (ImportError naming the extra otherwise). A log without a valid position
still reads (NaN rows: h needs none); a log cut short or damaged mid-file reads up to the cut /
past the damage, and its notes say where.
"""

from __future__ import annotations

import os
from typing import Optional, Tuple

from .common import GIMBAL_CHOICES, MAX_GAP, NADIR, LogError, Telemetry, write_csv

#: File extension → format. csv is the project's own telemetry CSV (relalt.cli reads it).
EXTENSIONS = {".ulg": "ulog", ".bin": "dataflash", ".tlog": "tlog", ".csv": "csv"}
FORMATS = ("ulog", "dataflash", "tlog", "csv")


def format_of(path: str, given: Optional[str] = None) -> str:
    """The format of `path`: `given` unless None or 'auto', else by the extension (LogError for
    one not in EXTENSIONS)."""
    if given not in (None, "auto"):
        if given not in FORMATS:
            raise LogError(f"unknown telemetry format '{given}' (one of: {', '.join(FORMATS)})")
        return given
    ext = os.path.splitext(path)[1].lower()
    if ext not in EXTENSIONS:
        raise LogError(f"{os.path.basename(path)}: unknown telemetry file extension '{ext}' (known: "
                       f"{', '.join(f'{e} ({f})' for e, f in EXTENSIONS.items())}); or give --telemetry-format")
    return EXTENSIONS[ext]


def read(path: str, format: Optional[str] = None, gimbal: str = "auto",
         mount: Tuple[float, float] = NADIR) -> Telemetry:
    """A flight log's Telemetry. format: 'ulog', 'dataflash', 'tlog' or None (by extension).
    gimbal: 'auto' (the log's gimbal attitude in the frame its flags say), 'vehicle'/'earth'
    (that frame, whatever the flags), 'fixed' (ignore it); mount: (azimuth, elevation) [rad] of
    the camera when the log has no gimbal attitude (default: looking straight down). LogError
    (a ValueError) for a missing or unreadable log, or one without attitude."""
    if gimbal not in GIMBAL_CHOICES:
        raise ValueError(f"gimbal must be one of {', '.join(GIMBAL_CHOICES)}, got {gimbal!r}")
    fmt = format_of(path, format)
    if not os.path.isfile(path):
        raise LogError(f"{path}: a folder, not a telemetry file" if os.path.isdir(path)
                       else f"telemetry file not found: {path}")
    if os.path.getsize(path) == 0:
        raise LogError(f"{os.path.basename(path)}: an empty file")
    if fmt == "ulog":
        from . import ulog
        return ulog.read(path, gimbal, mount)
    if fmt == "dataflash":
        from . import dataflash
        return dataflash.read_dataflash(path, gimbal, mount)
    if fmt == "tlog":
        from . import dataflash
        return dataflash.read_tlog(path, gimbal, mount)
    raise LogError(f"{os.path.basename(path)}: a telemetry CSV is read by relalt.cli.read_telemetry_csv")


__all__ = ["EXTENSIONS", "FORMATS", "GIMBAL_CHOICES", "MAX_GAP", "NADIR", "LogError", "Telemetry",
           "format_of", "read", "write_csv"]
