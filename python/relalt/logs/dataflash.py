"""ArduPilot DataFlash (.bin) and MAVLink telemetry logs (.tlog) → Telemetry, read by the
vectorised readers relalt.logs.binlog and relalt.logs.mavlog (pymavlink's message layouts; its
own DFReader and mavlogfile are the tests' oracle).

DataFlash, times ``TimeUS`` [µs since boot] (``TimeMS`` [ms] before ArduPilot 3.3) → s; angles
in degrees (the format's scaling: ``c``/``C`` fields are centidegrees) → rad. Of each role the
first message the log has is used, and the choice is in the notes:

| quantity | message.field | notes |
|---|---|---|
| attitude | ATT.Roll/Pitch/Yaw, else AHR2 | degrees, 3-2-1 Euler |
| position | XKF1.PN/PE/PD (EKF3), else NKF1 (EKF2; first when ATT.AEKF says EKF2 is flown on), else EKF1 (the first EKF), else POS/GPS Lat/Lng/Alt | NED [m]; the primary core ``C`` (XKF4/NKF4.PI, else the lowest); geodetic fixes converted to NED (pymap3d) about the origin |
| NED origin | ORGN (Type 0: the EKF origin), else the first POS/GPS fix | lat, lon [deg], alt AMSL [m] |
| absolute altitude | POS.Alt, else GPS.Alt (3D fixes) | AMSL [m, up] |
| gimbal | MNT.Roll/Pitch (earth frame) and YawE (earth) or YawB (relative to the heading) | degrees; the first mount (I) that reports an attitude; MNTn_TYPE (PARM) said |
| capture times | CAM (the camera's feedback), else TRIG | .TimeUS |

tlog, times ``time_boot_ms`` [ms since boot] → s (the autopilot's clock, not the ground
station's receive time that precedes each message in the file):

| quantity | message.field | notes |
|---|---|---|
| attitude | ATTITUDE.roll/pitch/yaw | rad |
| position | LOCAL_POSITION_NED.x/y/z, else GLOBAL_POSITION_INT.lat/lon/alt | NED [m] |
| NED origin | GPS_GLOBAL_ORIGIN, else the first GLOBAL_POSITION_INT | |
| absolute altitude | GLOBAL_POSITION_INT.alt | mm AMSL → m |
| gimbal | GIMBAL_DEVICE_ATTITUDE_STATUS.q, flags, else MOUNT_STATUS | earth or vehicle frame by the flags; MOUNT_STATUS (centidegrees, yaw relative to the vehicle) is timed by its reception |
| capture times | CAMERA_FEEDBACK, else CAMERA_TRIGGER .time_usec | µs since boot, or UNIX time (then mapped through SYSTEM_TIME) |

Only the messages of the vehicle that sends the most ATTITUDE are used (a tlog may hold several).

ArduPilot logs every mount as MNT (AP_Mount/LogStructure.h), the instance in its ``I`` field (0
for the MNT1_* parameters, 1 for MNT2_*; pymavlink shows them as MNT[0], MNT[1]); there is no
MNT2 message. Both of its layouts read: DesRoll/DesPitch/DesYawB/DesYawE, and the later
DRoll/.../Dist. Roll, pitch and both yaws are NaN while a mount reports no attitude; a mount
without one in the whole log is passed over for the next.
"""

from __future__ import annotations

import math
import os
from collections import Counter
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from .common import (NADIR, LogError, Stream, Telemetry, assemble, gimbal_vehicle_frame, quat_from_euler,
                     require, seconds, usable)

DEG = math.pi / 180.0

#: A MAVLink time_usec above this is UNIX time, below it time since boot (MAVLink's own rule:
#: "the receiving end can infer the format by the magnitude"; 1e15 µs is 31.7 years).
UNIX_USEC = 1e15


def _first_instance(instance: np.ndarray) -> np.ndarray:
    """Mask of the lowest instance (EKF core, mount, camera) of a message; all when not logged."""
    ok = np.isfinite(instance)
    return ~ok | (instance == instance[ok].min()) if ok.any() else np.ones(len(instance), dtype=bool)


# ---- DataFlash ------------------------------------------------------------------------------------

#: The message types read, by role (first present wins): attitude, EKF position (NED), geodetic
#: position (POS, else GPS with a 3D fix), NED origin, gimbal, capture times.
DF_ATTITUDE = ("ATT", "AHR2")
DF_EKF = ("XKF1", "NKF1", "EKF1")
DF_GEODETIC = ("POS", "GPS")
DF_TYPES = list(DF_ATTITUDE + DF_EKF + DF_GEODETIC) + ["XKF4", "NKF4", "ORGN", "MNT", "PARM", "CAM", "TRIG"]

#: MNTn_TYPE values whose MNT angles are the demand sent to the mount, not a measurement
#: (AP_Mount: servo and brushless PWM mounts have no attitude feedback).
MOUNT_WITHOUT_FEEDBACK = {1: "servo", 7: "brushless PWM"}


def _time(c: Dict[str, np.ndarray]) -> Optional[np.ndarray]:
    """Seconds since boot: TimeUS (ArduPilot 3.3+) or TimeMS (before)."""
    if "TimeUS" in c:
        return seconds(c["TimeUS"])
    if "TimeMS" in c:
        return c["TimeMS"] / 1e3
    return None


def scan_dataflash(path: str, types: Optional[List[str]] = None) -> Tuple[Any, List[str]]:
    """The BinLog of a .bin (binlog.scan) and the notes on where it is cut or damaged; LogError if
    it is not DataFlash."""
    from . import binlog
    name = os.path.basename(path)
    with open(path, "rb") as f:
        raw = f.read()
    log = binlog.scan(raw, DF_TYPES if types is None else types)
    if len(log.formats) <= 1:
        raise LogError(f"{name}: not a DataFlash log (no FMT message)")
    notes: List[str] = []
    if log.cut_at >= 0:
        notes.append(f"cut short: the file ends inside the message at byte {log.cut_at} of {len(raw)}"
                     f"{_last_time(log)}: read up to there")
    if log.skipped_bytes:
        notes.append(f"damaged: {log.skipped_bytes} byte(s) that are not messages skipped in {log.skipped_runs} place(s), "
                     f"the first at byte {log.first_skip} (resynchronised on the next message header)")
    return log, notes


def _last_time(log: Any) -> str:
    last = -np.inf
    for t, offs in log.offsets.items():
        if offs:
            c = log.columns(log.formats[t].name, ["TimeUS", "TimeMS"])
            tt = _time(c) if c else None
            if tt is not None and len(tt):
                last = max(last, float(tt[-1]))
    return f" (t = {last:.3f} s)" if np.isfinite(last) else ""


def _first_of(log: Any, names: Tuple[str, ...], cols: List[str]) -> Tuple[Optional[str], Optional[Dict[str, np.ndarray]]]:
    for n in names:
        c = log.columns(n)
        if c is not None and _time(c) is not None and all(x in c for x in cols):
            return n, c
    return None, None


def _ned_of_geodetic(lat: np.ndarray, lon: np.ndarray, alt: np.ndarray,
                     origin: Tuple[float, float, float]) -> np.ndarray:
    pymap3d = require("pymap3d", "positions from latitude/longitude")
    n, e, d = pymap3d.geodetic2ned(lat, lon, alt, *origin)
    return np.stack([n, e, d], axis=1)


def read_dataflash(path: str, gimbal: str = "auto", mount: Tuple[float, float] = NADIR) -> Telemetry:
    """The Telemetry of an ArduPilot DataFlash log (module docstring); gimbal and mount as
    relalt.logs.ulog.read ('vehicle'/'earth' force MNT's yaw to YawB/YawE)."""
    log, notes = scan_dataflash(path)
    name = os.path.basename(path)

    kind, a = _first_of(log, DF_ATTITUDE, ["Roll", "Pitch", "Yaw"])
    if a is None:
        raise LogError(f"{name}: no attitude: the log has no ATT message (nor AHR2)"
                       + (" (it ends before any was logged)" if log.cut_at >= 0 else ""))
    attitude = Stream.of(_time(a), quat_from_euler(a["Roll"] * DEG, a["Pitch"] * DEG, a["Yaw"] * DEG),
                         f"{kind}.Roll/Pitch/Yaw")

    origin = None
    o = log.columns("ORGN", ["Type", "Lat", "Lng", "Alt"])
    if o is not None and all(k in o for k in ("Lat", "Lng", "Alt")):
        ekf = o["Type"] == 0 if "Type" in o else np.ones(len(o["Lat"]), dtype=bool)
        if ekf.any():
            i = int(np.flatnonzero(ekf)[-1])
            origin = (float(o["Lat"][i]), float(o["Lng"][i]), float(o["Alt"][i]))

    position, why = None, ""
    order = DF_EKF
    if "AEKF" in a and len(a["AEKF"]):  # ATT.AEKF: the EKF the AHRS flies on (2: EKF2, 3: EKF3)
        kinds, counts = np.unique(a["AEKF"], return_counts=True)
        if int(kinds[np.argmax(counts)]) == 2 and log.columns("NKF1", ["TimeUS"]) is not None:
            order = ("NKF1", "XKF1", "EKF1")
            if log.columns("XKF1", ["TimeUS"]) is not None:
                notes.append("ATT.AEKF = 2: the position of EKF2 (NKF1), the one flown on, not EKF3's XKF1")
    kf, p = _first_of(log, order, ["PN", "PE", "PD"])
    if p is not None:
        core = _primary_core(log, kf, p, notes)
        position = Stream.of(_time(p)[core], np.stack([p["PN"], p["PE"], p["PD"]], axis=1)[core], f"{kf}.PN/PE/PD")
    else:
        geo, g = _first_of(log, DF_GEODETIC, ["Lat", "Lng", "Alt"])
        fix = np.ones(0, dtype=bool)
        if g is not None:
            fix = (g["Status"] >= 3) if "Status" in g else np.ones(len(g["Lat"]), dtype=bool)
            fix &= (g["Lat"] != 0) | (g["Lng"] != 0)
        if g is not None and fix.any():
            if origin is None:
                i = int(np.flatnonzero(fix)[0])
                origin = (float(g["Lat"][i]), float(g["Lng"][i]), float(g["Alt"][i]))
                notes.append(f"no ORGN: the NED origin is the first {geo} fix")
            ned = _ned_of_geodetic(g["Lat"][fix], g["Lng"][fix], g["Alt"][fix], origin)
            position = Stream.of(_time(g)[fix], ned, f"{geo}.Lat/Lng/Alt (no EKF position: converted to NED)")
        else:
            why = "the log has no XKF1, NKF1, EKF1, POS or GPS with a 3D fix"

    altitude = None
    geo, h = _first_of(log, DF_GEODETIC, ["Alt"])
    if h is not None:
        ok = (h["Status"] >= 3) if "Status" in h else np.ones(len(h["Alt"]), dtype=bool)
        if ok.any():
            altitude = Stream.of(_time(h)[ok], h["Alt"][ok], f"{geo}.Alt")

    g, vehicle_frame = (None, None) if gimbal == "fixed" else _mount(log, gimbal, notes)

    triggers = None
    for kind in ("CAM", "TRIG"):
        c = log.columns(kind)
        if c is not None and _time(c) is not None:
            inst = _first_instance(c["I"]) if "I" in c else np.ones(len(_time(c)), dtype=bool)
            triggers = Stream.of(_time(c)[inst], np.zeros(int(inst.sum())), kind)
            break
    return assemble(path, "dataflash", attitude, position, altitude, g, vehicle_frame, mount, triggers, notes,
                    no_position=why, origin=origin)


def _primary_core(log: Any, kf: str, p: Dict[str, np.ndarray], notes: List[str]) -> np.ndarray:
    """Mask of the EKF messages `p` (XKF1, NKF1) of the core the EKF used at each time: its
    XKF4/NKF4 PI (the primary core's index, logged by every core) when logged, else the lowest
    core (the primary unless the EKF switched lanes)."""
    if "C" not in p:
        return np.ones(len(p["PN"]), dtype=bool)
    c = p["C"]
    cores = sorted({int(x) for x in c[np.isfinite(c)]})
    status = log.columns({"XKF1": "XKF4", "NKF1": "NKF4"}.get(kf, ""), ["TimeUS", "PI"])
    if len(cores) > 1 and status is not None and "PI" in status and "TimeUS" in status and len(status["PI"]):
        t4 = seconds(status["TimeUS"])
        order = np.argsort(t4, kind="stable")
        t4, pi = t4[order], status["PI"][order]
        j = np.searchsorted(t4, _time(p), side="right") - 1
        primary = pi[np.maximum(j, 0)]  # (before the first status message: its primary)
        changes = int(np.count_nonzero(np.diff(pi) != 0))
        used = sorted({int(x) for x in primary if x in cores})
        notes.append(f"{kf}: the primary core by {kf[:3]}4.PI (C = {', '.join(map(str, used))} of {len(cores)}"
                     + (f"; {changes} lane switch(es))" if changes else ")"))
        return c == primary
    if len(cores) > 1:
        notes.append(f"{kf}: the primary core (C = {cores[0]}) of {len(cores)}")
    return _first_instance(c)


def _mount(log: Any, gimbal: str, notes: List[str]) -> Tuple[Optional[Stream], Optional[np.ndarray]]:
    """The camera gimbal's attitude from ArduPilot's MNT messages (module docstring): the first
    mount instance that reports one; None when none does (the fixed mount is used then)."""
    m = log.columns("MNT")
    if m is None or _time(m) is None or not all(k in m for k in ("Roll", "Pitch")):
        return None, None
    t = _time(m)
    nn = len(t)
    inst = m["I"] if "I" in m else np.zeros(nn)
    yaw_e = m.get("YawE", np.full(nn, np.nan))
    yaw_b = m.get("YawB", np.full(nn, np.nan))
    reported = np.isfinite(m["Roll"]) & np.isfinite(m["Pitch"]) & (np.isfinite(yaw_e) | np.isfinite(yaw_b))
    every = sorted({int(i) for i in inst[np.isfinite(inst)]})
    having = sorted({int(i) for i in inst[reported]})
    if not having:
        notes.append(f"MNT: no mount reports an attitude (Roll/Pitch NaN in all {nn} messages): no gimbal")
        return None, None
    use = having[0]
    if len(every) > 1:
        silent = [i for i in every if i not in having]
        notes.append(f"MNT: the mount I = {use} (MNT{use + 1}_*) of I = {', '.join(map(str, every))}"
                     + (f"; I = {', '.join(map(str, silent))} reports no attitude" if silent else ""))
    mtype = _param(log, f"MNT{use + 1}_TYPE")
    if mtype is not None and int(mtype) in MOUNT_WITHOUT_FEEDBACK:
        notes.append(f"MNT{use + 1}_TYPE = {int(mtype)} ({MOUNT_WITHOUT_FEEDBACK[int(mtype)]}): MNT's angles are the "
                     "demand sent to the mount, not a measurement of where it points")
    sel = inst == use  # (before usable(): the instances share time stamps)
    t, yaw_e, yaw_b = t[sel], yaw_e[sel], yaw_b[sel]
    earth = np.isfinite(yaw_e) if gimbal == "auto" else np.full(len(t), gimbal == "earth")
    yaw = np.where(earth, yaw_e, yaw_b)
    q = quat_from_euler(m["Roll"][sel] * DEG, m["Pitch"][sel] * DEG, yaw * DEG)
    keep = usable(t, q)
    if not keep.any():
        notes.append(f"MNT: the mount I = {use} has no {'YawE' if gimbal == 'earth' else 'YawB'}: no gimbal")
        return None, None
    name = "MNT.Roll/Pitch/" + ("YawE" if earth[keep].all() else "YawB" if not earth[keep].any() else "YawE|YawB")
    return Stream(t[keep], q[keep], name), ~earth[keep]


def _param(log: Any, name: str) -> Optional[float]:
    """The last value of parameter `name` in the log's PARM messages; None if not logged."""
    names = log.strings("PARM", "Name")
    if not names:
        return None
    vals = log.columns("PARM", ["Value"])
    hits = [i for i, n in enumerate(names) if n == name]
    return float(vals["Value"][hits[-1]]) if hits and vals is not None else None


# ---- tlog -----------------------------------------------------------------------------------------

def scan_tlog(path: str) -> Tuple[Any, Any, List[str]]:
    """The TLog of a .tlog (mavlog.scan), pymavlink's dialect, and the notes on a cut or damage;
    LogError if nothing in it frames as MAVLink."""
    from . import mavlog
    mav = mavlog.dialect()
    name = os.path.basename(path)
    with open(path, "rb") as f:
        raw = f.read()
    log = mavlog.scan(raw)
    if len(log.start) == 0:
        raise LogError(f"{name}: not a tlog (no MAVLink packet in it)")
    notes: List[str] = []
    if log.cut_at >= 0:
        notes.append(f"cut short: the file ends inside the packet at byte {log.cut_at} of {len(raw)}: read up to there")
    if log.skipped_bytes:
        notes.append(f"damaged: {log.skipped_bytes} byte(s) that are not packets skipped in {log.skipped_runs} place(s), "
                     f"the first at byte {log.first_skip} (resynchronised on the next packet)")
    return log, mav, notes


def _boot_of_receive(att: Dict[str, np.ndarray]) -> float:
    """receive time [µs] − boot time [µs] of the vehicle's ATTITUDE: maps a message without a
    time field (MOUNT_STATUS) to the autopilot's clock (to the link's latency)."""
    return float(np.median(att["recv_us"] - 1000.0 * att["time_boot_ms"]))


def _one_gimbal(gd: Dict[str, np.ndarray], notes: List[str]) -> Dict[str, np.ndarray]:
    """GIMBAL_DEVICE_ATTITUDE_STATUS of one gimbal: a vehicle with two mounts sends both, from
    the same component (ArduPilot: gimbal_device_id 1 and 2) or from two. The gimbal with the
    most messages (ties: the lowest gimbal_device_id, then component) is used, and said."""
    dev = np.asarray(gd.get("gimbal_device_id", np.zeros(len(gd["compid"]))), dtype=np.int64)
    count = Counter(zip(gd["compid"].tolist(), dev.tolist()))
    if len(count) == 1:
        return gd
    (comp, d), _ = min(count.items(), key=lambda kv: (-kv[1], kv[0][1], kv[0][0]))
    sel = (gd["compid"] == comp) & (dev == d)
    notes.append(f"GIMBAL_DEVICE_ATTITUDE_STATUS from {len(count)} gimbals (component/gimbal_device_id "
                 f"{', '.join(f'{c}/{i}' for c, i in sorted(count))}): {comp}/{d} used")
    return {k: v[sel] for k, v in gd.items()}


def read_tlog(path: str, gimbal: str = "auto", mount: Tuple[float, float] = NADIR) -> Telemetry:
    """The Telemetry of a MAVLink tlog (module docstring); gimbal and mount as relalt.logs.ulog.read."""
    name = os.path.basename(path)
    log, mav, notes = scan_tlog(path)
    all_att = log.messages("ATTITUDE", mav)
    if all_att is None:
        framed = 1.0 - log.skipped_bytes / max(os.path.getsize(path), 1)
        if framed < 0.5:
            raise LogError(f"{name}: not a tlog: {100 * (1 - framed):.0f} % of it does not frame as MAVLink packets")
        raise LogError(f"{name}: no attitude: the log has no ATTITUDE message"
                       + (" (it ends before any was logged)" if log.cut_at >= 0 else ""))
    if log.cut_at >= 0:  # the cut's note says when, as the other formats' do
        last = float(all_att["time_boot_ms"].max()) / 1e3
        notes[:] = [n.replace(": read up to there", f" (t = {last:.3f} s): read up to there", 1)
                    if n.startswith("cut short") else n for n in notes]
    src = Counter(zip(all_att["sysid"].tolist(), all_att["compid"].tolist()))
    (sysid, compid), _ = src.most_common(1)[0]
    if len({s for s, _ in src}) > 1:
        notes.append(f"vehicle: MAVLink system {sysid}")

    def get(kind: str, any_component: bool = False) -> Optional[Dict[str, np.ndarray]]:
        # The gimbal and the camera are other components of the same system.
        m = log.messages(kind, mav, sysid)
        if m is None or any_component:
            return m
        sel = m["compid"] == compid
        return {k: v[sel] for k, v in m.items()} if sel.any() else None

    a = get("ATTITUDE")
    attitude = Stream.of(a["time_boot_ms"] / 1e3, quat_from_euler(a["roll"], a["pitch"], a["yaw"]),
                         "ATTITUDE.roll/pitch/yaw")
    origin = None
    o = get("GPS_GLOBAL_ORIGIN", any_component=True)
    if o is not None:
        origin = (float(o["latitude"][-1]) / 1e7, float(o["longitude"][-1]) / 1e7, float(o["altitude"][-1]) / 1e3)
    position, why = None, ""
    p = get("LOCAL_POSITION_NED")
    gp = get("GLOBAL_POSITION_INT")
    if p is not None:
        position = Stream.of(p["time_boot_ms"] / 1e3, np.stack([p["x"], p["y"], p["z"]], axis=1), "LOCAL_POSITION_NED.x/y/z")
    elif gp is not None and np.any((gp["lat"] != 0) | (gp["lon"] != 0)):
        fix = (gp["lat"] != 0) | (gp["lon"] != 0)
        lat, lon, alt = gp["lat"][fix] / 1e7, gp["lon"][fix] / 1e7, gp["alt"][fix] / 1e3
        if origin is None:
            origin = (float(lat[0]), float(lon[0]), float(alt[0]))
            notes.append("no GPS_GLOBAL_ORIGIN: the NED origin is the first GLOBAL_POSITION_INT")
        position = Stream.of(gp["time_boot_ms"][fix] / 1e3, _ned_of_geodetic(lat, lon, alt, origin),
                             "GLOBAL_POSITION_INT.lat/lon/alt (no LOCAL_POSITION_NED: converted to NED)")
    else:
        why = "the log has no LOCAL_POSITION_NED or GLOBAL_POSITION_INT with a fix"
    altitude = None
    if gp is not None:
        altitude = Stream.of(gp["time_boot_ms"] / 1e3, gp["alt"] / 1e3, "GLOBAL_POSITION_INT.alt")

    g, vehicle_frame = None, None
    gd = get("GIMBAL_DEVICE_ATTITUDE_STATUS", any_component=True) if gimbal != "fixed" else None
    ms = get("MOUNT_STATUS", any_component=True) if gimbal != "fixed" else None
    if gd is not None:
        gd = _one_gimbal(gd, notes)
        t = gd["time_boot_ms"] / 1e3
        q = np.asarray(gd["q"], dtype=float)
        keep = usable(t, q)
        g = Stream(t[keep], q[keep], "GIMBAL_DEVICE_ATTITUDE_STATUS.q")
        vehicle_frame = gimbal_vehicle_frame(gd["flags"][keep], gimbal)
    elif ms is not None:
        # ArduPilot's MOUNT_STATUS: pitch (a), roll (b) in the earth frame, yaw (c) relative to the
        # vehicle, centidegrees; no time of its own: its receive time on the autopilot's clock.
        t = (ms["recv_us"] - _boot_of_receive(a)) / 1e6
        q = quat_from_euler(ms["pointing_b"] / 100.0 * DEG, ms["pointing_a"] / 100.0 * DEG, ms["pointing_c"] / 100.0 * DEG)
        keep = usable(t, q)
        g = Stream(t[keep], q[keep], "MOUNT_STATUS.pointing_a/b/c (timed by reception)")
        vehicle_frame = np.full(int(keep.sum()), gimbal != "earth")

    triggers = None
    for kind in ("CAMERA_FEEDBACK", "CAMERA_TRIGGER"):
        c = get(kind, any_component=True)
        if c is None:
            continue
        us = c["time_usec"].astype(np.float64)
        if np.any(us > UNIX_USEC):
            st = get("SYSTEM_TIME", any_component=True)
            st_ok = st is not None and np.any(st["time_unix_usec"] > UNIX_USEC)
            if not st_ok:
                raise LogError(f"{name}: {kind}.time_usec is UNIX time and no SYSTEM_TIME relates it "
                               "to the autopilot's clock (time_boot_ms)")
            sel = st["time_unix_usec"] > UNIX_USEC
            offset = float(np.median(st["time_unix_usec"][sel].astype(np.float64) - 1000.0 * st["time_boot_ms"][sel]))
            us = np.where(us > UNIX_USEC, us - offset, us)
            notes.append(f"{kind} in UNIX time, mapped to boot time by SYSTEM_TIME ({int(sel.sum())} messages)")
        triggers = Stream.of(seconds(us), np.zeros(len(us)), f"{kind}.time_usec")
        break
    if log.bad_crc:
        notes.append("damaged: " + ", ".join(f"{v} {k}" for k, v in log.bad_crc.items()) + " packet(s) with a bad CRC skipped")
    return assemble(path, "tlog", attitude, position, altitude, g, vehicle_frame, mount, triggers, notes,
                    no_position=why, origin=origin)
