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


#: ULog message types (docs.px4.io, "ULog File Format"): a resynchronised stretch must be made of these.
_KINDS = set(b"BFIMPQAROLCSD")


def _data_sizes(raw: bytes, end: int) -> Dict[int, int]:
    """msg_id → size of the data messages ('D') seen from the first message to `end`: what a
    genuine data header after a damaged stretch must look like."""
    sizes: Dict[int, int] = {}
    o = 16
    while o + 3 <= end:
        size, kind = raw[o] | (raw[o + 1] << 8), raw[o + 2]
        if kind == 0x44 and o + 5 <= end:
            sizes.setdefault(raw[o + 3] | (raw[o + 4] << 8), size)
        o += 3 + size
    return sizes


def _resync(raw: bytes, start: int, sizes: Dict[int, int], chain: int = 4) -> int:
    """The first offset after `start` where `chain` messages in a row frame as genuine ones (data
    messages of a known id and size, or other ULog kinds) or reach the end; -1 if none."""
    n = len(raw)
    pos = raw.find(b"D", start + 3)
    while pos != -1:
        o = pos - 2
        ok, q = 0, o
        while ok < chain and q + 3 <= n:
            size, kind = raw[q] | (raw[q + 1] << 8), raw[q + 2]
            if kind == 0x44:
                if q + 5 > n or sizes.get(raw[q + 3] | (raw[q + 4] << 8)) != size:
                    break
            elif kind not in _KINDS or ok == 0:
                break
            q += 3 + size
            ok += 1
        if ok == chain or (ok and q == n):
            return o
        pos = raw.find(b"D", pos + 1)
    return -1


def _parse(pyulog: Any, raw: bytes, name: str) -> Tuple[Any, _Watched]:
    out = io.StringIO()
    w = _Watched(io.BytesIO(raw))
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
            ulog = pyulog.ULog(w, TOPICS)
    except Exception as e:  # pyulog raises its own and struct/index errors on garbage
        raise LogError(f"{name}: not a readable ULog file ({str(e).splitlines()[0] if str(e) else type(e).__name__})") from None
    return ulog, w


def load(path: str) -> Tuple[Any, List[str]]:
    """The pyulog.ULog of `path` with the topics used here, and the notes on a cut or damage;
    LogError for a file that is not a ULog.

    pyulog stops quietly at a message that runs past the end of the file: a cut, or a damaged
    size field mid-file. The file is searched past that point for messages that frame again; if
    some do, the damaged stretch is left out and the rest parsed too, else it was a cut."""
    pyulog = require("pyulog", "PX4 ULog files")
    name = os.path.basename(path)
    with open(path, "rb") as f:
        raw = f.read()
    size = len(raw)
    skipped, runs, first = 0, 0, -1
    ulog, w = _parse(pyulog, raw, name)
    while w.short and runs < 100:
        at = w.cut_at
        o = _resync(raw, at, _data_sizes(raw, at))
        if o < 0:
            break
        skipped, runs, first = skipped + o - at, runs + 1, first if first >= 0 else at + skipped
        raw = raw[:at] + raw[o:]
        ulog, w = _parse(pyulog, raw, name)
    notes = []
    if w.short:
        last = [d.data["timestamp"][-1] for d in ulog.data_list if len(d.data["timestamp"])]
        when = f" (t = {np.median(last) / 1e6:.3f} s)" if last else ""
        notes.append(f"cut short: the file ends inside the message at byte {w.cut_at + skipped} of {size}{when}: "
                     "read up to there")
    if runs:
        notes.append(f"damaged: {skipped} byte(s) that are not messages skipped in {runs} place(s), the first at byte "
                     f"{first} (resynchronised on the next messages that frame)")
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
        if valid.any():
            notes.append(f"{int((~valid).sum())} {topic} sample(s) not {'/'.join(flags)} dropped (positions between "
                         "valid ones at most 0.5 s apart are interpolated)")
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
