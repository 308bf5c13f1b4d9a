"""ArduPilot DataFlash (.bin) and MAVLink telemetry logs (.tlog) → Telemetry, read with pymavlink
(DFReader for DataFlash, mavutil.mavlogfile for tlogs).

DataFlash, times ``TimeUS`` [µs since boot] → s; angles in degrees (pymavlink applies the
format's scaling: ``c``/``C`` fields are centidegrees) → rad:

| quantity | message.field | notes |
|---|---|---|
| attitude | ATT.Roll/Pitch/Yaw | degrees, 3-2-1 Euler |
| position | XKF1.PN/PE/PD (EKF3; NKF1 for EKF2) | NED [m]; the lowest core ``C`` (the primary) |
| absolute altitude | POS.Alt | AMSL [m, up] |
| gimbal | MNT.Roll/Pitch (earth frame) and YawE (earth) or YawB (body) | degrees; instance 0 |
| capture times | CAM (the camera's feedback), else TRIG | .TimeUS |

tlog, times ``time_boot_ms`` [ms since boot] → s (the autopilot's clock, not the ground
station's receive time that precedes each message in the file):

| quantity | message.field | notes |
|---|---|---|
| attitude | ATTITUDE.roll/pitch/yaw | rad |
| position | LOCAL_POSITION_NED.x/y/z | NED [m] |
| absolute altitude | GLOBAL_POSITION_INT.alt | mm AMSL → m |
| gimbal | GIMBAL_DEVICE_ATTITUDE_STATUS.q, flags | earth or vehicle frame by the flags |
| capture times | CAMERA_TRIGGER.time_usec | µs since boot, or UNIX time (then mapped through SYSTEM_TIME) |

Only the messages of the vehicle that sends the most ATTITUDE are used (a tlog may hold several).
"""

from __future__ import annotations

import contextlib
import ctypes
import io
import math
import os
import sys
import tempfile
from collections import Counter, defaultdict
from typing import Any, Dict, Iterator, List, Optional, Tuple

import numpy as np

from .common import (NADIR, LogError, Stream, Telemetry, assemble, gimbal_vehicle_frame, quat_from_euler,
                     require, seconds, usable)

DEG = math.pi / 180.0

DATAFLASH_TYPES = ["ATT", "XKF1", "NKF1", "POS", "MNT", "CAM", "TRIG"]
TLOG_TYPES = {"ATTITUDE", "LOCAL_POSITION_NED", "GLOBAL_POSITION_INT", "GIMBAL_DEVICE_ATTITUDE_STATUS",
              "CAMERA_TRIGGER", "SYSTEM_TIME"}

#: A MAVLink time_usec above this is UNIX time, below it time since boot (MAVLink's own rule:
#: "the receiving end can infer the format by the magnitude"; 1e15 µs is 31.7 years).
UNIX_USEC = 1e15


@contextlib.contextmanager
def _captured() -> Iterator[io.StringIO]:
    """What is printed meanwhile, by Python or by C (pymavlink's Cython indexer prints what it
    skips straight to the process's stdout/stderr): read it after the block, show none of it."""
    buf = io.StringIO()
    sys.stdout.flush()
    sys.stderr.flush()
    libc = ctypes.CDLL(None)
    with tempfile.TemporaryFile() as tmp:
        saved = [os.dup(1), os.dup(2)]
        try:
            os.dup2(tmp.fileno(), 1)
            os.dup2(tmp.fileno(), 2)
            with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(buf):
                yield buf
        finally:
            libc.fflush(None)
            for fd, old in zip((1, 2), saved):
                os.dup2(old, fd)
                os.close(old)
            tmp.seek(0)
            buf.write(tmp.read().decode("utf-8", "replace"))


def _columns(msgs: List[Any], names: List[str]) -> Dict[str, np.ndarray]:
    return {n: np.array([getattr(m, n, math.nan) for m in msgs], dtype=float) for n in names}


def _first_instance(instance: np.ndarray) -> np.ndarray:
    """Mask of the lowest instance (EKF core, mount, camera) of a message; all when not logged."""
    ok = np.isfinite(instance)
    return ~ok | (instance == instance[ok].min()) if ok.any() else np.ones(len(instance), dtype=bool)


# ---- DataFlash ------------------------------------------------------------------------------------

def _dataflash_messages(path: str) -> Dict[str, List[Any]]:
    """The DATAFLASH_TYPES messages of a .bin; LogError if it is not DataFlash, truncated or
    corrupted. pymavlink prints what it skips instead of raising: its output is read here."""
    DFReader = require("pymavlink.DFReader", "ArduPilot DataFlash logs")
    name = os.path.basename(path)
    msgs: Dict[str, List[Any]] = defaultdict(list)
    try:
        with _captured() as out:
            r = DFReader.DFReader_binary(path)
            try:
                while True:
                    m = r.recv_match(type=DATAFLASH_TYPES)
                    if m is None:
                        break
                    msgs[m.get_type()].append(m)
                formats, offsets, size = r.formats, getattr(r, "offsets", []), r.data_len
            finally:
                r.close()
    except Exception as e:
        raise LogError(f"{name}: not a readable DataFlash log ({str(e).splitlines()[0] if str(e) else type(e).__name__})") from None
    said = out.getvalue()
    if len(formats) <= 1:
        raise LogError(f"{name}: not a DataFlash log (no FMT message)")
    if any(w in said for w in ("bad header", "Skipped", "unknown msg type", "Failed to parse", "bad msg")):
        raise LogError(f"{name}: corrupted: pymavlink: {said.strip().splitlines()[0]}")
    # DFReader stops quietly at a message cut by the end of the file.
    ends = [ofs[-1] + formats[t].len for t, ofs in enumerate(offsets) if ofs and t in formats]
    if ends and max(ends) > size:
        raise LogError(f"{name}: truncated: the file ends inside a message (a log cut short?)")
    return msgs


def read_dataflash(path: str, gimbal: str = "auto", mount: Tuple[float, float] = NADIR) -> Telemetry:
    """The Telemetry of an ArduPilot DataFlash log (module docstring); gimbal and mount as
    relalt.logs.ulog.read ('vehicle'/'earth' force MNT's yaw to YawB/YawE)."""
    msgs = _dataflash_messages(path)
    name = os.path.basename(path)
    notes: List[str] = []
    if not msgs["ATT"]:
        raise LogError(f"{name}: no attitude: the log has no ATT message")
    a = _columns(msgs["ATT"], ["TimeUS", "Roll", "Pitch", "Yaw"])
    attitude = Stream.of(seconds(a["TimeUS"]), quat_from_euler(a["Roll"] * DEG, a["Pitch"] * DEG, a["Yaw"] * DEG),
                         "ATT.Roll/Pitch/Yaw")

    kf = "XKF1" if msgs["XKF1"] else "NKF1"
    if not msgs[kf]:
        raise LogError(f"{name}: no position: the log has no XKF1 (or NKF1) message")
    p = _columns(msgs[kf], ["TimeUS", "C", "PN", "PE", "PD"])
    core = _first_instance(p["C"])
    cores = len(set(p["C"][np.isfinite(p["C"])]))
    if cores > 1:
        notes.append(f"{kf}: the primary core (C = {int(p['C'][core][0])}) of {cores}")
    position = Stream.of(seconds(p["TimeUS"][core]), np.stack([p["PN"], p["PE"], p["PD"]], axis=1)[core],
                         f"{kf}.PN/PE/PD")

    altitude = None
    if msgs["POS"]:
        h = _columns(msgs["POS"], ["TimeUS", "Alt"])
        altitude = Stream.of(seconds(h["TimeUS"]), h["Alt"], "POS.Alt")

    g, vehicle_frame = None, None
    if gimbal != "fixed" and msgs["MNT"]:
        m = _columns(msgs["MNT"], ["TimeUS", "I", "Roll", "Pitch", "YawE", "YawB"])
        inst = _first_instance(m["I"])
        earth = np.isfinite(m["YawE"]) if gimbal == "auto" else np.full(len(m["YawE"]), gimbal == "earth")
        yaw = np.where(earth, m["YawE"], m["YawB"])
        q = quat_from_euler(m["Roll"] * DEG, m["Pitch"] * DEG, yaw * DEG)
        t = seconds(m["TimeUS"])
        keep = usable(t, q) & inst
        if keep.any():
            g = Stream(t[keep], q[keep], "MNT.Roll/Pitch/" + ("YawE" if earth[keep].all() else
                                                                "YawB" if not earth[keep].any() else "YawE|YawB"))
            vehicle_frame = ~earth[keep]
        else:
            notes.append("MNT has no finite attitude: no gimbal")

    triggers = None
    for kind in ("CAM", "TRIG"):
        if msgs[kind]:
            c = _columns(msgs[kind], ["TimeUS", "I"])
            inst = _first_instance(c["I"])
            triggers = Stream.of(seconds(c["TimeUS"][inst]), np.zeros(int(inst.sum())), kind)
            break
    return assemble(path, "dataflash", attitude, position, altitude, g, vehicle_frame, mount, triggers, notes)


# ---- tlog -----------------------------------------------------------------------------------------

def _tlog_messages(path: str) -> List[Any]:
    """The TLOG_TYPES messages of a tlog, in file order; LogError if it holds corrupted packets
    or ends inside one."""
    mavutil = require("pymavlink.mavutil", "MAVLink tlogs")
    name = os.path.basename(path)
    # MAVLink 2 parsing (it reads MAVLink 1 packets too); pymavlink switches the same way itself
    # when it meets a MAVLink 2 packet first.
    os.environ["MAVLINK20"] = "1"
    if not mavutil.mavlink.__name__.startswith("pymavlink.dialects.v20."):
        mavutil.set_dialect("all")
    msgs: List[Any] = []
    bad = 0
    try:
        with _captured():
            # mavlogfile, not mavlink_connection: that one would *run* a file whose path contains /bin/.
            f = mavutil.mavlogfile(path, robust_parsing=True)
            try:
                while True:
                    m = f.recv_msg()
                    if m is None:
                        break
                    kind = m.get_type()
                    if kind == "BAD_DATA":
                        bad += 1
                    elif kind in TLOG_TYPES:
                        msgs.append(m)
                leftover = f.mav.buf_len()  # the start of a packet the file ends in
            finally:
                f.close()
    except Exception as e:
        raise LogError(f"{name}: not a readable tlog ({str(e).splitlines()[0] if str(e) else type(e).__name__})") from None
    if bad:
        raise LogError(f"{name}: corrupted: {bad} damaged MAVLink packet(s)")
    if leftover:
        raise LogError(f"{name}: truncated: the file ends inside a MAVLink packet (a log cut short?)")
    return msgs


def read_tlog(path: str, gimbal: str = "auto", mount: Tuple[float, float] = NADIR) -> Telemetry:
    """The Telemetry of a MAVLink tlog (module docstring); gimbal and mount as relalt.logs.ulog.read."""
    name = os.path.basename(path)
    all_msgs = _tlog_messages(path)
    att_src = Counter((m.get_srcSystem(), m.get_srcComponent()) for m in all_msgs if m.get_type() == "ATTITUDE")
    if not att_src:
        raise LogError(f"{name}: no attitude: the log has no ATTITUDE message")
    (sysid, compid), _ = att_src.most_common(1)[0]
    notes: List[str] = [f"vehicle: MAVLink system {sysid}"] if len({s for s, _ in att_src}) > 1 else []
    by: Dict[str, List[Any]] = defaultdict(list)
    for m in all_msgs:
        # The gimbal and the camera are other components of the same system.
        if m.get_srcSystem() == sysid and (m.get_srcComponent() == compid or m.get_type() in (
                "GIMBAL_DEVICE_ATTITUDE_STATUS", "CAMERA_TRIGGER")):
            by[m.get_type()].append(m)

    a = _columns(by["ATTITUDE"], ["time_boot_ms", "roll", "pitch", "yaw"])
    attitude = Stream.of(a["time_boot_ms"] / 1e3, quat_from_euler(a["roll"], a["pitch"], a["yaw"]),
                         "ATTITUDE.roll/pitch/yaw")
    if not by["LOCAL_POSITION_NED"]:
        raise LogError(f"{name}: no position: the log has no LOCAL_POSITION_NED message")
    p = _columns(by["LOCAL_POSITION_NED"], ["time_boot_ms", "x", "y", "z"])
    position = Stream.of(p["time_boot_ms"] / 1e3, np.stack([p["x"], p["y"], p["z"]], axis=1), "LOCAL_POSITION_NED.x/y/z")
    altitude = None
    if by["GLOBAL_POSITION_INT"]:
        h = _columns(by["GLOBAL_POSITION_INT"], ["time_boot_ms", "alt"])
        altitude = Stream.of(h["time_boot_ms"] / 1e3, h["alt"] / 1e3, "GLOBAL_POSITION_INT.alt")

    g, vehicle_frame = None, None
    if gimbal != "fixed" and by["GIMBAL_DEVICE_ATTITUDE_STATUS"]:
        ms = by["GIMBAL_DEVICE_ATTITUDE_STATUS"]
        t = np.array([m.time_boot_ms for m in ms], dtype=float) / 1e3
        q = np.array([list(m.q) for m in ms], dtype=float)
        keep = usable(t, q)
        g = Stream(t[keep], q[keep], "GIMBAL_DEVICE_ATTITUDE_STATUS.q")
        vehicle_frame = gimbal_vehicle_frame(np.array([m.flags for m in ms])[keep], gimbal)

    triggers = None
    if by["CAMERA_TRIGGER"]:
        us = np.array([m.time_usec for m in by["CAMERA_TRIGGER"]], dtype=np.float64)
        if np.any(us > UNIX_USEC):
            st = [m for m in by["SYSTEM_TIME"] if m.time_unix_usec > UNIX_USEC]
            if not st:
                raise LogError(f"{name}: CAMERA_TRIGGER.time_usec is UNIX time and no SYSTEM_TIME relates it "
                               "to the autopilot's clock (time_boot_ms)")
            offset = float(np.median([m.time_unix_usec - 1000.0 * m.time_boot_ms for m in st]))
            us = np.where(us > UNIX_USEC, us - offset, us)
            notes.append(f"CAMERA_TRIGGER in UNIX time, mapped to boot time by SYSTEM_TIME ({len(st)} messages)")
        triggers = Stream.of(seconds(us), np.zeros(len(us)), "CAMERA_TRIGGER.time_usec")
    return assemble(path, "tlog", attitude, position, altitude, g, vehicle_frame, mount, triggers, notes)
