"""PX4 ULog (.ulg) → Telemetry, read with pyulog.

Topics (PX4 1.10–1.15), times in µs since boot → s:

| quantity | topic.field | notes |
|---|---|---|
| attitude | vehicle_attitude.q[0..3], else estimator_attitude | Hamilton, body → NED: the project's q_vb as is |
| position | vehicle_local_position.x/y/z, else estimator_local_position | NED [m]; only where xy_valid and z_valid |
| NED origin | vehicle_local_position.ref_lat/ref_lon/ref_alt | where xy_global (and z_global) |
| absolute altitude | vehicle_global_position.alt, else vehicle_gps_position / sensor_gps (3D fix), else vehicle_air_data.baro_alt_meter | AMSL [m, up] |
| gimbal | gimbal_device_attitude_status.q, device_flags | earth or vehicle (heading) frame by the flags |
| capture times | camera_capture (result ≠ 0), else camera_trigger | .timestamp |

A topic logged by several instances (``multi_id``: one per estimator, with EKF2's multi-instance
mode) is read from the instance estimator_selector_status names as primary (the one PX4 used),
else instance 0; the choice is one of the notes. Each sample's time is its ``timestamp_sample``
(when the sensor data was taken) where the topic logs one, else ``timestamp`` (when it was
published: later, by the estimator's delay).

A log cut short (power lost while logging) is read up to the last complete message, and a
damaged message in the middle is skipped (pyulog resynchronises on the next valid header); both
are said in the notes, and only a log with nothing usable left is an error.
"""

from __future__ import annotations

import contextlib
import io
import os
from collections import Counter
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from .common import NADIR, LogError, Stream, Telemetry, assemble, gimbal_vehicle_frame, require, seconds, usable

TOPICS = ["vehicle_attitude", "estimator_attitude", "vehicle_local_position", "estimator_local_position",
          "vehicle_global_position", "vehicle_gps_position", "sensor_gps", "vehicle_air_data",
          "gimbal_device_attitude_status", "camera_capture", "camera_trigger", "estimator_selector_status"]

#: Topics with one instance per estimator: read from the selector's primary instance.
PER_ESTIMATOR = {"vehicle_attitude", "estimator_attitude", "vehicle_local_position", "estimator_local_position",
                 "vehicle_global_position"}


class _Watched:
    """The file object pyulog reads through, noting a read cut short by the end of the file
    (pyulog stops quietly there) and the byte where the last complete message ended."""

    def __init__(self, f: Any):
        self.f, self.short, self.cut_at, self.header_at = f, False, -1, 0

    def read(self, n: int = -1) -> bytes:
        at = self.f.tell()
        if n == 3:  # pyulog reads each message's 3-byte header, then its payload
            self.header_at = at
        b = self.f.read(n)
        # An empty header read is the clean end of the file; anything else short is a cut.
        if n is not None and n > 0 and len(b) < n and (len(b) or n != 3) and not self.short:
            self.short, self.cut_at = True, self.header_at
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


def load(path: str) -> Tuple[Any, List[str]]:
    """The pyulog.ULog of `path` with the topics used here, and the notes on a cut or damage;
    LogError for a file that is not a ULog."""
    pyulog = require("pyulog", "PX4 ULog files")
    name = os.path.basename(path)
    out = io.StringIO()
    with open(path, "rb") as f:
        w = _Watched(f)
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
                ulog = pyulog.ULog(w, TOPICS)
        except Exception as e:  # pyulog raises its own and struct/index errors on garbage
            raise LogError(f"{name}: not a readable ULog file ({str(e).splitlines()[0] if str(e) else type(e).__name__})") from None
    notes = []
    if w.short:
        notes.append(f"cut short: the file ends inside the message at byte {w.cut_at} of {os.path.getsize(path)} "
                     f"(t = {ulog.last_timestamp / 1e6:.3f} s): read up to there")
    if ulog.file_corruption:
        notes.append("damaged: pyulog skipped damaged messages (resynchronised on the next valid header)")
    return ulog, notes


def _pick(ulog: Any, topic: str, notes: List[str]) -> Optional[Dict[str, np.ndarray]]:
    """The data of `topic`: its only instance, or the primary estimator's (else instance 0)."""
    inst = {d.multi_id: d.data for d in ulog.data_list if d.name == topic}
    if not inst:
        return None
    if len(inst) == 1:
        return next(iter(inst.values()))
    chosen, why = min(inst), "instance 0 (lowest)"
    sel = [d.data for d in ulog.data_list if d.name == "estimator_selector_status"]
    if topic in PER_ESTIMATOR and sel and "primary_instance" in sel[0]:
        primary, _ = Counter(np.asarray(sel[0]["primary_instance"]).tolist()).most_common(1)[0]
        if primary in inst:
            chosen, why = int(primary), "the primary of estimator_selector_status"
    notes.append(f"{topic}: {len(inst)} instances (multi_id {', '.join(map(str, sorted(inst)))}): "
                 f"multi_id {chosen} used, {why}")
    return inst[chosen]


def _altitude(ulog: Any, path: str, notes: List[str]) -> Optional[Stream]:
    """The absolute altitude AMSL [m]: the estimator's global position, else the GPS (3D fixes),
    else the barometer."""
    d = _pick(ulog, "vehicle_global_position", notes)
    if d is not None and "alt" in d:
        return Stream.of(_times(d), np.asarray(d["alt"], dtype=float), "vehicle_global_position.alt")
    for topic in ("vehicle_gps_position", "sensor_gps"):
        d = _pick(ulog, topic, notes)
        if d is None:
            continue
        if "altitude_msl_m" in d:  # PX4 1.14+: metres
            alt, field = np.asarray(d["altitude_msl_m"], dtype=float), "altitude_msl_m"
        elif "alt" in d:  # before: int32 millimetres
            alt, field = np.asarray(d["alt"], dtype=float) / 1e3, "alt"
        else:
            continue
        fix = np.asarray(d["fix_type"]) >= 3 if "fix_type" in d else np.ones(len(alt), dtype=bool)
        if fix.any():
            return Stream.of(_times(d)[fix], alt[fix], f"{topic}.{field} (3D fixes)")
    d = _pick(ulog, "vehicle_air_data", notes)
    if d is not None and "baro_alt_meter" in d:
        return Stream.of(_times(d), np.asarray(d["baro_alt_meter"], dtype=float), "vehicle_air_data.baro_alt_meter")
    return None


def _position(ulog: Any, path: str, notes: List[str]) -> Tuple[Optional[Stream], str, Optional[Tuple[float, float, float]]]:
    """The valid local positions, why there are none (or some are missing), and the NED origin."""
    topic = "vehicle_local_position"
    d = _pick(ulog, topic, notes)
    if d is None:
        topic = "estimator_local_position"
        d = _pick(ulog, topic, notes)
    if d is None:
        return None, "the log has no vehicle_local_position topic", None
    missing = [f for f in ("x", "y", "z") if f not in d]
    if missing:
        return None, f"{topic} has no field {', '.join(missing)}", None
    x, y, z = (np.asarray(d[f], dtype=float) for f in ("x", "y", "z"))
    valid = np.ones(len(x), dtype=bool)
    flags = [f for f in ("xy_valid", "z_valid") if f in d]
    for flag in flags:
        valid &= np.asarray(d[flag]) != 0
    why = ""
    if not valid.all():
        why = (f"{topic}.{'/'.join(flags)} false in {int((~valid).sum())} of {len(valid)} samples "
               "(no GPS fix or no position aiding)")
    position = Stream.of(_times(d)[valid], np.stack([x, y, z], axis=1)[valid], f"{topic}.x/y/z")
    origin = None
    if all(f in d for f in ("ref_lat", "ref_lon", "ref_alt")):
        ref = np.stack([np.asarray(d[f], dtype=float) for f in ("ref_lat", "ref_lon", "ref_alt")], axis=1)
        ok = np.all(np.isfinite(ref), axis=1) & valid & ~np.all(ref[:, :2] == 0, axis=1)
        if "xy_global" in d:
            ok &= np.asarray(d["xy_global"]) != 0
        if ok.any():
            last = ref[ok][-1]
            origin = (float(last[0]), float(last[1]), float(last[2]))
            if len(np.unique(ref[ok], axis=0)) > 1:
                notes.append(f"{topic}: the origin (ref_lat/ref_lon/ref_alt) changed during the log: the last one is used")
    return position, why, origin


def read(path: str, gimbal: str = "auto", mount: Tuple[float, float] = NADIR) -> Telemetry:
    """The Telemetry of a ULog (module docstring). gimbal: 'auto' (the flags), 'vehicle' or
    'earth' (override the frame), 'fixed' (ignore the log's gimbal: `mount` (azimuth, elevation)
    [rad])."""
    ulog, notes = load(path)
    name = os.path.basename(path)

    topic = "vehicle_attitude"
    d = _pick(ulog, topic, notes)
    if d is None:
        topic = "estimator_attitude"
        d = _pick(ulog, topic, notes)
    if d is None:
        raise LogError(f"{name}: no attitude: the log has no vehicle_attitude topic"
                       + (" (it ends before any was logged)" if notes else ""))
    q = np.stack(_fields(d, topic, [f"q[{i}]" for i in range(4)], path), axis=1)
    attitude = Stream.of(_times(d), q, f"{topic}.q")
    if len(attitude.t) == 0:
        raise LogError(f"{name}: no attitude: every {topic}.q sample is invalid (NaN)")

    position, why, origin = _position(ulog, path, notes)
    altitude = _altitude(ulog, path, notes)

    g: Optional[Stream] = None
    vehicle_frame = None
    d = _pick(ulog, "gimbal_device_attitude_status", notes) if gimbal != "fixed" else None
    if d is not None:
        qg = np.stack(_fields(d, "gimbal_device_attitude_status", [f"q[{i}]" for i in range(4)], path), axis=1)
        flags = d.get("device_flags", np.zeros(len(qg), dtype=np.int64))
        t = _times(d)
        keep = usable(t, qg)
        g = Stream(t[keep], qg[keep], "gimbal_device_attitude_status.q")
        vehicle_frame = gimbal_vehicle_frame(np.asarray(flags)[keep], gimbal)

    triggers: Optional[Stream] = None
    d = _pick(ulog, "camera_capture", notes)
    if d is not None:
        ok = np.asarray(d["result"]) != 0 if "result" in d else np.ones(len(d["timestamp"]), dtype=bool)
        if (~ok).any():
            notes.append(f"{int((~ok).sum())} camera_capture message(s) with result 0 (failed) skipped")
        triggers = Stream.of(seconds(d["timestamp"])[ok], np.zeros(int(ok.sum())), "camera_capture")
    else:
        d = _pick(ulog, "camera_trigger", notes)
        if d is not None:
            triggers = Stream.of(seconds(d["timestamp"]), np.zeros(len(d["timestamp"])), "camera_trigger")
    return assemble(path, "ulog", attitude, position, altitude, g, vehicle_frame, mount, triggers, notes,
                    no_position=why, origin=origin)
