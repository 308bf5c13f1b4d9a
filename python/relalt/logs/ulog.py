"""PX4 ULog (.ulg) → Telemetry, read with pyulog.

Topics (instance 0 of each), times in µs since boot → s:

| quantity | topic.field | notes |
|---|---|---|
| attitude | vehicle_attitude.q[0..3] | Hamilton, body → NED: the project's q_vb as is |
| position | vehicle_local_position.x/y/z | NED [m]; samples without xy_valid and z_valid dropped |
| absolute altitude | vehicle_global_position.alt, else vehicle_air_data.baro_alt_meter | AMSL [m, up] |
| gimbal | gimbal_device_attitude_status.q, device_flags | earth or vehicle (heading) frame by the flags |
| capture times | camera_capture (result ≠ 0), else camera_trigger | .timestamp |

Each sample's time is its ``timestamp_sample`` (when the sensor data was taken) where the
topic logs one, else ``timestamp`` (when it was published: later, by the estimator's delay).
"""

from __future__ import annotations

import contextlib
import io
import os
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from .common import NADIR, LogError, Stream, Telemetry, assemble, gimbal_vehicle_frame, require, seconds, usable

TOPICS = ["vehicle_attitude", "vehicle_local_position", "vehicle_global_position", "vehicle_air_data",
          "gimbal_device_attitude_status", "camera_capture", "camera_trigger"]


class _Watched:
    """The file object pyulog reads through, noting a read cut short by the end of the file
    (pyulog stops quietly there: a truncated log would look complete)."""

    def __init__(self, f: Any):
        self.f, self.short = f, False

    def read(self, n: int = -1) -> bytes:
        b = self.f.read(n)
        if n is not None and n > 0 and 0 < len(b) < n:
            self.short = True
        return b

    def seek(self, *a: Any) -> int:
        return self.f.seek(*a)

    def tell(self) -> int:
        return self.f.tell()

    def close(self) -> None:
        self.f.close()


def _times(d: Dict[str, np.ndarray]) -> np.ndarray:
    ts = d.get("timestamp_sample")
    if ts is not None and len(ts) and np.all(ts > 0):
        return seconds(ts)
    return seconds(d["timestamp"])


def _fields(d: Dict[str, np.ndarray], topic: str, names: List[str], path: str) -> List[np.ndarray]:
    missing = [n for n in names if n not in d]
    if missing:
        raise LogError(f"{os.path.basename(path)}: {topic} has no field {', '.join(missing)}")
    return [np.asarray(d[n]) for n in names]


def load(path: str) -> Any:
    """The pyulog.ULog of `path` with the topics used here; LogError for a file that is not a
    ULog, truncated (ends inside a message) or corrupted."""
    pyulog = require("pyulog", "PX4 ULog files")
    name = os.path.basename(path)
    out = io.StringIO()
    with open(path, "rb") as f:
        w = _Watched(f)
        try:
            with contextlib.redirect_stdout(out):
                ulog = pyulog.ULog(w, TOPICS)
        except Exception as e:  # pyulog raises its own and struct/index errors on garbage
            raise LogError(f"{name}: not a readable ULog file ({str(e).splitlines()[0] if str(e) else type(e).__name__})") from None
    if w.short:
        raise LogError(f"{name}: truncated or corrupted: the file ends inside a message (after t = "
                       f"{ulog.last_timestamp / 1e6:.3f} s; a log cut short?)")
    if ulog.file_corruption:
        raise LogError(f"{name}: corrupted: pyulog found damaged messages")
    return ulog


def read(path: str, gimbal: str = "auto", mount: Tuple[float, float] = NADIR) -> Telemetry:
    """The Telemetry of a ULog (module docstring). gimbal: 'auto' (the flags), 'vehicle' or
    'earth' (override the frame), 'fixed' (ignore the log's gimbal: `mount` (azimuth, elevation)
    [rad])."""
    ulog = load(path)
    name = os.path.basename(path)
    data = {d.name: d.data for d in ulog.data_list if d.multi_id == 0}
    notes: List[str] = []

    if "vehicle_attitude" not in data:
        raise LogError(f"{name}: no attitude: the log has no vehicle_attitude topic")
    d = data["vehicle_attitude"]
    q = np.stack(_fields(d, "vehicle_attitude", [f"q[{i}]" for i in range(4)], path), axis=1)
    attitude = Stream.of(_times(d), q, "vehicle_attitude.q")

    if "vehicle_local_position" not in data:
        raise LogError(f"{name}: no position: the log has no vehicle_local_position topic")
    d = data["vehicle_local_position"]
    x, y, z = _fields(d, "vehicle_local_position", ["x", "y", "z"], path)
    valid = np.ones(len(x), dtype=bool)
    for flag in ("xy_valid", "z_valid"):
        if flag in d:
            valid &= np.asarray(d[flag]) != 0
    if (~valid).any():
        notes.append(f"{int((~valid).sum())} vehicle_local_position sample(s) not xy_valid/z_valid dropped")
    position = Stream.of(_times(d)[valid], np.stack([x, y, z], axis=1)[valid], "vehicle_local_position.x/y/z")
    if len(position.t) == 0:
        raise LogError(f"{name}: no valid position: every vehicle_local_position sample lacks xy_valid/z_valid")

    altitude: Optional[Stream] = None
    if "vehicle_global_position" in data:
        d = data["vehicle_global_position"]
        altitude = Stream.of(_times(d), _fields(d, "vehicle_global_position", ["alt"], path)[0],
                             "vehicle_global_position.alt")
    elif "vehicle_air_data" in data:
        d = data["vehicle_air_data"]
        altitude = Stream.of(_times(d), _fields(d, "vehicle_air_data", ["baro_alt_meter"], path)[0],
                             "vehicle_air_data.baro_alt_meter")

    g: Optional[Stream] = None
    vehicle_frame = None
    if gimbal != "fixed" and "gimbal_device_attitude_status" in data:
        d = data["gimbal_device_attitude_status"]
        qg = np.stack(_fields(d, "gimbal_device_attitude_status", [f"q[{i}]" for i in range(4)], path), axis=1)
        flags = d.get("device_flags", np.zeros(len(qg), dtype=np.int64))
        t = _times(d)
        keep = usable(t, qg)
        g = Stream(t[keep], qg[keep], "gimbal_device_attitude_status.q")
        vehicle_frame = gimbal_vehicle_frame(np.asarray(flags)[keep], gimbal)

    triggers: Optional[Stream] = None
    if "camera_capture" in data:
        d = data["camera_capture"]
        ok = np.asarray(d["result"]) != 0 if "result" in d else np.ones(len(d["timestamp"]), dtype=bool)
        if (~ok).any():
            notes.append(f"{int((~ok).sum())} camera_capture message(s) with result 0 (failed) skipped")
        triggers = Stream.of(seconds(d["timestamp"])[ok], np.zeros(int(ok.sum())), "camera_capture")
    elif "camera_trigger" in data:
        d = data["camera_trigger"]
        triggers = Stream.of(seconds(d["timestamp"]), np.zeros(len(d["timestamp"])), "camera_trigger")
    return assemble(path, "ulog", attitude, position, altitude, g, vehicle_frame, mount, triggers, notes)
