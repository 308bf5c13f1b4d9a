"""Flight logs written by the tests, in each format's own layout, from a simulated flight.

- ULog: a small writer following the published format (docs.px4.io, "ULog File Format": the
  16-byte header, then messages [uint16 size][uint8 type][payload]: B flag bits, F formats,
  I info, A subscriptions, D data, O dropouts), with PX4's topic and field names; pyulog reads
  it back (tests/python/test_logs_ulog.py checks field by field).
- DataFlash: FMT messages (the self-description DFReader parses) and data messages with
  ArduPilot 4.x's formats, scaled integers where ArduPilot stores them (centidegrees).
- tlog: real MAVLink 2 packets from pymavlink's own encoder, each after the 8-byte big-endian
  receive time stamp a tlog carries.

`quantized(sim)` is the simulated telemetry as each format can hold it (float32, centidegrees,
integer µs/ms), so that a CSV of the same numbers is the log's exact counterpart.

A plain module, imported by path (pytest runs with --import-mode=importlib).
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

#: The autopilot had been up this long when the simulation's clock read 0 [s] (logs count from boot).
BOOT = 100.0

# ---- ULog -----------------------------------------------------------------------------------------

ULOG_MAGIC = b"ULog\x01\x12\x35"
ULOG_TYPES = {"int8_t": "b", "uint8_t": "B", "int16_t": "h", "uint16_t": "H", "int32_t": "i", "uint32_t": "I",
              "int64_t": "q", "uint64_t": "Q", "float": "f", "double": "d", "bool": "?", "char": "c"}

#: PX4's topics, the fields used here (timestamp first, as PX4 writes them).
PX4_FORMATS: Dict[str, List[Tuple[str, str]]] = {
    "vehicle_attitude": [("uint64_t", "timestamp"), ("uint64_t", "timestamp_sample"), ("float[4]", "q"),
                         ("float[4]", "delta_q_reset"), ("uint8_t", "quat_reset_counter")],
    "vehicle_local_position": [("uint64_t", "timestamp"), ("uint64_t", "timestamp_sample"), ("float", "x"),
                               ("float", "y"), ("float", "z"), ("float", "ref_alt"), ("bool", "xy_valid"),
                               ("bool", "z_valid")],
    "vehicle_global_position": [("uint64_t", "timestamp"), ("uint64_t", "timestamp_sample"), ("double", "lat"),
                                ("double", "lon"), ("float", "alt")],
    "vehicle_air_data": [("uint64_t", "timestamp"), ("uint64_t", "timestamp_sample"), ("float", "baro_alt_meter")],
    "gimbal_device_attitude_status": [("uint64_t", "timestamp"), ("uint16_t", "device_flags"), ("float[4]", "q"),
                                      ("float", "delta_yaw"), ("uint8_t", "gimbal_device_id")],
    "camera_capture": [("uint64_t", "timestamp"), ("uint64_t", "timestamp_utc"), ("uint32_t", "seq"),
                       ("double", "lat"), ("double", "lon"), ("float", "alt"), ("float[4]", "q"), ("int8_t", "result")],
    "camera_trigger": [("uint64_t", "timestamp"), ("uint64_t", "timestamp_utc"), ("uint32_t", "seq"),
                       ("bool", "feedback")],
}


def _ulog_struct(fields: Sequence[Tuple[str, str]]) -> struct.Struct:
    codes = []
    for typ, _ in fields:
        base, _, n = typ.partition("[")
        codes.append((n.rstrip("]") if n else "") + ULOG_TYPES[base])
    return struct.Struct("<" + "".join(codes))


class ULogWriter:
    """Builds a ULog in memory: formats and subscriptions first, then data in time order."""

    def __init__(self, start_us: int = 0):
        self.start_us = start_us
        self.defs = bytearray()
        self.subs = bytearray()
        self.data: List[Tuple[int, int, bytes]] = []  # (timestamp, order, message)
        self.ids: Dict[str, Tuple[int, struct.Struct]] = {}

    @staticmethod
    def _msg(kind: bytes, payload: bytes) -> bytes:
        return struct.pack("<HB", len(payload), kind[0]) + payload

    def info(self, key: str, value: str) -> None:
        k = f"char[{len(value)}] {key}".encode()
        self.defs += self._msg(b"I", bytes([len(k)]) + k + value.encode())

    def topic(self, name: str, fields: Optional[Sequence[Tuple[str, str]]] = None) -> None:
        fields = PX4_FORMATS[name] if fields is None else fields
        self.defs += self._msg(b"F", (name + ":" + "".join(f"{t} {n};" for t, n in fields)).encode())
        msg_id = len(self.ids)
        self.ids[name] = (msg_id, _ulog_struct(fields))
        self.subs += self._msg(b"A", struct.pack("<BH", 0, msg_id) + name.encode())

    def topic_instance(self, name: str, multi_id: int) -> None:
        """A further subscription of a topic already defined: instance `multi_id` (PX4 logs one
        per estimator in EKF2's multi-instance mode); written with write_instance."""
        _, st = self.ids[name]
        msg_id = len(self.ids)
        self.ids[f"{name}#{multi_id}"] = (msg_id, st)
        self.subs += self._msg(b"A", struct.pack("<BH", multi_id, msg_id) + name.encode())

    def write_instance(self, name: str, multi_id: int, *values) -> None:
        self.write(f"{name}#{multi_id}", *values)

    def write(self, name: str, *values) -> None:
        """One sample: values in the topic's field order (arrays flattened), timestamp first."""
        if name not in self.ids:
            self.topic(name)
        msg_id, st = self.ids[name]
        flat = []
        for v in values:
            flat.extend(v if isinstance(v, (list, tuple, np.ndarray)) else [v])
        self.data.append((int(flat[0]), len(self.data), self._msg(b"D", struct.pack("<H", msg_id) + st.pack(*flat))))

    def dropout(self, at_us: int, ms: int) -> None:
        self.data.append((at_us, len(self.data), self._msg(b"O", struct.pack("<H", ms))))

    def bytes(self) -> bytes:
        head = ULOG_MAGIC + bytes([1]) + struct.pack("<Q", self.start_us)
        flags = self._msg(b"B", bytes(16) + struct.pack("<3Q", 0, 0, 0))
        return head + flags + bytes(self.defs) + bytes(self.subs) + b"".join(m for _, _, m in sorted(self.data))


# ---- DataFlash ------------------------------------------------------------------------------------

DF_STRUCT = {"b": "b", "B": "B", "h": "h", "H": "H", "i": "i", "I": "I", "f": "f", "d": "d", "n": "4s",
             "N": "16s", "Z": "64s", "c": "h", "C": "H", "e": "i", "E": "I", "L": "i", "M": "B", "q": "q", "Q": "Q"}

#: ArduPilot 4.x formats (LogStructure.h), the ids are arbitrary.
ARDUPILOT_FORMATS = {
    "ATT": (0x41, "QccccCCCCB", "TimeUS,DesRoll,Roll,DesPitch,Pitch,DesYaw,Yaw,ErrRP,ErrYaw,AEKF"),
    "XKF1": (0x42, "QBccCfffffffccce", "TimeUS,C,Roll,Pitch,Yaw,VN,VE,VD,dPD,PN,PE,PD,GX,GY,GZ,OH"),
    "POS": (0x43, "QLLfff", "TimeUS,Lat,Lng,Alt,RelHomeAlt,RelOriginAlt"),
    "MNT": (0x44, "QBffffffff", "TimeUS,I,DesRoll,Roll,DesPitch,Pitch,DesYawB,YawB,DesYawE,YawE"),
    "CAM": (0x45, "QBHIHLLeeefff", "TimeUS,I,Img,GPSTime,GPSWeek,Lat,Lng,Alt,RelAlt,GPSAlt,R,P,Y"),
    "TRIG": (0x46, "QBHIHLLeeefff", "TimeUS,I,Img,GPSTime,GPSWeek,Lat,Lng,Alt,RelAlt,GPSAlt,R,P,Y"),
}


class DataFlashWriter:
    """FMT (the format of FMT itself first, as ArduPilot does), then messages as stored."""

    def __init__(self):
        self.buf = bytearray()
        self.structs: Dict[str, Tuple[int, struct.Struct]] = {}
        self.fmt(0x80, "FMT", "BBnNZ", "Type,Length,Name,Format,Columns")

    def fmt(self, type_id: int, name: str, fmt: str, cols: str) -> None:
        st = struct.Struct("<" + "".join(DF_STRUCT[c] for c in fmt))
        self.structs[name] = (type_id, st)
        body = struct.pack("<BB4s16s64s", type_id, 3 + st.size, name.encode(), fmt.encode(), cols.encode())
        self.buf += b"\xa3\x95\x80" + body

    def write(self, name: str, *stored) -> None:
        """A message with its stored values (scaled integers where the format says so)."""
        if name not in self.structs:
            self.fmt(ARDUPILOT_FORMATS[name][0], name, *ARDUPILOT_FORMATS[name][1:])
        type_id, st = self.structs[name]
        self.buf += bytes([0xA3, 0x95, type_id]) + st.pack(*stored)

    def bytes(self) -> bytes:
        return bytes(self.buf)


def centi(deg) -> int:
    """Degrees as ArduPilot stores a 'c' field: int16 centidegrees."""
    return int(round(deg * 100))


# ---- tlog -----------------------------------------------------------------------------------------

class TlogWriter:
    """MAVLink 2 packets from pymavlink's encoder, each after its 8-byte big-endian µs receive time."""

    def __init__(self, sysid: int = 1):
        from pymavlink.dialects.v20 import common as mavlink2
        self.mavlink = mavlink2
        self.mav = mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=1)
        self.records: List[Tuple[int, int, bytes]] = []

    def write(self, recv_us: int, msg, component: int = 1, system: Optional[int] = None) -> None:
        self.mav.srcComponent = component
        if system is not None:
            self.mav.srcSystem = system
        self.records.append((recv_us, len(self.records), struct.pack(">Q", recv_us) + msg.pack(self.mav)))

    def bytes(self) -> bytes:
        return b"".join(r for _, _, r in sorted(self.records))


# ---- a simulated flight as each log can hold it ---------------------------------------------------

def f32(x) -> np.ndarray:
    return np.asarray(x, dtype=np.float32).astype(np.float64)


def quat_from_euler(roll, pitch, yaw) -> np.ndarray:
    """q_z(yaw) ⊗ q_y(pitch) ⊗ q_x(roll), (w, x, y, z) — the tests' own copy (relalt's is tested against it)."""
    r, p, y = np.asarray(roll) / 2, np.asarray(pitch) / 2, np.asarray(yaw) / 2
    return np.stack([np.cos(y) * np.cos(p) * np.cos(r) + np.sin(y) * np.sin(p) * np.sin(r),
                     np.cos(y) * np.cos(p) * np.sin(r) - np.sin(y) * np.sin(p) * np.cos(r),
                     np.cos(y) * np.sin(p) * np.cos(r) + np.sin(y) * np.cos(p) * np.sin(r),
                     np.sin(y) * np.cos(p) * np.cos(r) - np.cos(y) * np.sin(p) * np.sin(r)], axis=-1)


def quat_mul(a, b) -> np.ndarray:
    aw, ax, ay, az = np.moveaxis(np.asarray(a, dtype=float), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, dtype=float), -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw], axis=-1)


@dataclass
class Flight:
    """Telemetry samples (times on the log's clock, [s]) and capture times, in the project's units."""

    t_us: np.ndarray            # (n,) integer µs
    quaternion: np.ndarray      # (n, 4) q_vb
    euler: np.ndarray           # (n, 3) roll, pitch, yaw [rad]
    azimuth: np.ndarray
    elevation: np.ndarray
    position: np.ndarray        # (n, 3) NED: what the pipeline takes as the camera's position
    altitude: np.ndarray        # (n,) [m, up]
    capture_us: np.ndarray      # (frames,) integer µs
    extra: Dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def t(self) -> np.ndarray:
        return self.t_us / 1e6

    def gimbal_quaternion(self) -> np.ndarray:
        """q_vg = q_vb ⊗ q_bg: the gimbal's attitude (x along the optical axis) in NED;
        C_gb(az, el) is the 3-2-1 matrix of (roll 0, pitch -el, yaw az)."""
        return quat_mul(self.quaternion, quat_from_euler(0 * self.azimuth, -self.elevation, self.azimuth))


def flight(sim, boot: float = BOOT, tick_us: int = 1) -> Flight:
    """The simulator's telemetry table and capture times on a clock `boot` s after boot, times
    rounded to `tick_us` (1 µs; 1000 for a tlog's milliseconds). Positions are the camera's (the
    telemetry CSV's convention with zero lever arms), as in tests/python/test_cli.py."""
    tel = sim.telemetry_table()
    t_us = np.round((np.asarray(tel.stamp) + boot) * 1e6 / tick_us).astype(np.int64) * tick_us
    cap = np.array([sim.capture_time(k) for k in range(len(sim))])
    return Flight(t_us=t_us, quaternion=np.asarray(tel.q_vb, dtype=float), euler=np.asarray(tel.euler, dtype=float),
                  azimuth=np.asarray(tel.gimbal_azimuth, dtype=float), elevation=np.asarray(tel.gimbal_elevation, dtype=float),
                  position=np.asarray(tel.camera_ned, dtype=float), altitude=np.asarray(tel.camera_altitude, dtype=float),
                  capture_us=np.round((cap + boot) * 1e6).astype(np.int64))


def as_float32(f: Flight) -> Flight:
    """What a ULog or a tlog holds: float32 quaternion, positions, altitude, angles."""
    q = f32(f.quaternion)
    return Flight(f.t_us, q, f32(f.euler), f32(f.azimuth), f32(f.elevation), f32(f.position), f32(f.altitude),
                  f.capture_us, dict(f.extra))


def write_telemetry_csv(path, f: Flight, euler: bool = False, gimbal: bool = True) -> None:
    """The project's telemetry CSV of the same numbers (repr: exact)."""
    att = ["roll", "pitch", "yaw"] if euler else ["qw", "qx", "qy", "qz"]
    cols = ["t", *att] + (["azimuth", "elevation"] if gimbal else []) + ["north", "east", "down", "altitude"]
    with open(path, "w") as out:
        out.write(",".join(cols) + "\n")
        for i in range(len(f.t_us)):
            a = f.euler[i] if euler else f.quaternion[i]
            g = [f.azimuth[i], f.elevation[i]] if gimbal else []
            out.write(",".join(repr(float(x)) for x in [f.t_us[i] / 1e6, *a, *g, *f.position[i], f.altitude[i]]) + "\n")


def ulog_of(f: Flight, gimbal: Optional[str] = None, publish_delay_us: int = 0,
            triggers: str = "camera_capture", skip: Optional[np.ndarray] = None,
            invalid: Optional[np.ndarray] = None) -> bytes:
    """A PX4 ULog of `f` (values rounded to float32 by the format). gimbal: None (no gimbal
    topic), 'earth' or 'vehicle' (gimbal_device_attitude_status in that frame, flagged as such
    with the MAVLink v2 flags). publish_delay_us: timestamp - timestamp_sample. skip: mask of
    samples not logged (a dropout); invalid: mask of local positions logged with xy_valid false."""
    w = ULogWriter(start_us=int(f.t_us[0]) - 1000)
    w.info("sys_name", "PX4")
    for name in ("vehicle_attitude", "vehicle_local_position", "vehicle_global_position"):
        w.topic(name)
    n = len(f.t_us)
    skip = np.zeros(n, dtype=bool) if skip is None else skip
    invalid = np.zeros(n, dtype=bool) if invalid is None else invalid
    qg = f.gimbal_quaternion() if gimbal else None
    if gimbal == "vehicle":
        qg = quat_mul(quat_from_euler(0 * f.euler[:, 2], 0 * f.euler[:, 2], -f.euler[:, 2]), qg)
    for i in range(n):
        if skip[i]:
            continue
        ts = int(f.t_us[i])
        w.write("vehicle_attitude", ts + publish_delay_us, ts, f.quaternion[i], [0.0] * 4, 0)
        w.write("vehicle_local_position", ts + publish_delay_us, ts, *f.position[i], 37.0,
                not invalid[i], not invalid[i])
        w.write("vehicle_global_position", ts + publish_delay_us, ts, 47.0, 8.0, f.altitude[i])
        if qg is not None:
            flags = 64 if gimbal == "earth" else 32  # GIMBAL_DEVICE_FLAGS_YAW_IN_EARTH/VEHICLE_FRAME
            w.write("gimbal_device_attitude_status", ts, flags, qg[i], float("nan"), 1)
    for k, c in enumerate(f.capture_us):
        if triggers == "camera_capture":
            w.write("camera_capture", int(c), 0, k, 47.0, 8.0, 0.0, [1.0, 0, 0, 0], 1)
        else:
            w.write("camera_trigger", int(c), 0, k, True)
    return w.bytes()


def _dataflash_held(f: Flight) -> Tuple[np.ndarray, np.ndarray, np.ndarray, Flight]:
    """ATT's stored roll, pitch, yaw (centidegrees; yaw in [0, 36000)) of `f`, and the flight as
    a DataFlash log holds it (that attitude, positions and altitude float32)."""
    roll = np.array([centi(math.degrees(x)) for x in f.euler[:, 0]])
    pitch = np.array([centi(math.degrees(x)) for x in f.euler[:, 1]])
    yaw = np.array([centi(math.degrees(x) % 360.0) % 36000 for x in f.euler[:, 2]])
    held_euler = np.radians(np.stack([roll * 0.01, pitch * 0.01, yaw * 0.01], axis=1))
    held = Flight(f.t_us, quat_from_euler(*held_euler.T), held_euler, f.azimuth, f.elevation, f32(f.position),
                  f32(f.altitude), f.capture_us)
    return roll, pitch, yaw, held


def dataflash_of(f: Flight, mount: bool = False, triggers: str = "CAM") -> Tuple[bytes, Flight]:
    """An ArduPilot DataFlash log of `f` and the flight as it holds it (attitude in centidegrees,
    yaw in [0, 360), positions float32). mount: MNT messages (earth-frame roll/pitch, YawB and
    YawE) from the gimbal's attitude."""
    w = DataFlashWriter()
    roll, pitch, yaw, held = _dataflash_held(f)
    mnt = _gimbal_euler(held) if mount else None
    for i in range(len(f.t_us)):
        ts = int(f.t_us[i])
        w.write("ATT", ts, 0, int(roll[i]), 0, int(pitch[i]), 0, int(yaw[i]), 0, 0, 3)
        w.write("XKF1", ts, 0, int(roll[i]), int(pitch[i]), int(yaw[i]), 0.0, 0.0, 0.0, 0.0,
                *held.position[i], 0, 0, 0, 0)
        w.write("POS", ts, 473977418, 85455939, held.altitude[i], 0.0, 0.0)
        if mnt is not None:
            e = mnt[i]
            w.write("MNT", ts, 0, 0.0, e[0], 0.0, e[1], 0.0, e[3], 0.0, e[2])
    for k, c in enumerate(f.capture_us):
        w.write(triggers, int(c), 0, k + 1, 0, 0, 473977418, 85455939, 0, 0, 0, 0.0, 0.0, 0.0)
    return w.bytes(), held


#: Formats of earlier ArduPilot releases, as their LogStructure.h had them (ids arbitrary):
#: ArduCopter 3.2 (TimeMS, EKF1), 3.5 (EKF2's NKF1 without a core field), 4.0 (NKF1 with C),
#: the DCM backup attitude AHR2, the GPS and the EKF origin.
ARDUPILOT_VARIANT_FORMATS = {
    "ATT_MS": (0x41, "IccccCCCC", "TimeMS,DesRoll,Roll,DesPitch,Pitch,DesYaw,Yaw,ErrRP,ErrYaw"),
    "EKF1": (0x47, "IccCffffffccc", "TimeMS,Roll,Pitch,Yaw,VN,VE,VD,PN,PE,PD,GX,GY,GZ"),
    "NKF1_35": (0x48, "QccCfffffffccce", "TimeUS,Roll,Pitch,Yaw,VN,VE,VD,dPD,PN,PE,PD,GX,GY,GZ,OH"),
    "NKF1": (0x48, "QBccCfffffffccce", "TimeUS,C,Roll,Pitch,Yaw,VN,VE,VD,dPD,PN,PE,PD,GX,GY,GZ,OH"),
    "AHR2": (0x49, "QccCfLLffff", "TimeUS,Roll,Pitch,Yaw,Alt,Lat,Lng,Q1,Q2,Q3,Q4"),
    "GPS": (0x4A, "QBBIHBcLLeffffB", "TimeUS,I,Status,GMS,GWk,NSats,HDop,Lat,Lng,Alt,Spd,GCrs,VZ,Yaw,U"),
    "ORGN": (0x4B, "QBLLe", "TimeUS,Type,Lat,Lng,Alt"),
}

#: Where the simulated flights are (the EKF origin), as ArduPilot's SITL puts them.
ORIGIN = (-35.3632621, 149.1652374, 584.09)


def dataflash_variant(f: Flight, variant: str) -> bytes:
    """A DataFlash log of `f` as an earlier ArduPilot writes it. variant: 'ekf2' (ATT, NKF1
    without C, POS, no XKF1: ArduPilot 3.5–3.7), 'ekf2c' (NKF1 with C, two cores, ArduPilot 4.0),
    'ekf1' (TimeMS, ATT and EKF1 only: ArduCopter 3.2), 'ahr2' (AHR2 for the attitude, POS and
    GPS for the position: no EKF at all), 'gps' (ATT and GPS only, with an ORGN), 'pos' (ATT, POS
    and ORGN: an EKF position logged only as latitude/longitude). Positions in the
    EKF messages are f's; POS/GPS carry f's position converted to latitude/longitude about
    ORIGIN by pymap3d (what the reader converts back)."""
    import pymap3d
    w = DataFlashWriter()

    def fmt(key: str) -> None:
        tid, form, cols = ARDUPILOT_VARIANT_FORMATS[key]
        w.fmt(tid, key.split("_")[0] if key != "NKF1_35" else "NKF1", form, cols)
        w.structs[key] = w.structs[key.split("_")[0] if key != "NKF1_35" else "NKF1"]

    roll = [centi(math.degrees(x)) for x in f.euler[:, 0]]
    pitch = [centi(math.degrees(x)) for x in f.euler[:, 1]]
    yaw = [centi(math.degrees(x) % 360.0) % 36000 for x in f.euler[:, 2]]
    lat, lon, alt = pymap3d.ned2geodetic(f.position[:, 0], f.position[:, 1], f.position[:, 2], *ORIGIN)
    keys = {"ekf2": ["NKF1_35"], "ekf2c": ["NKF1"], "ekf1": ["ATT_MS", "EKF1"], "ahr2": ["AHR2", "GPS"],
            "gps": ["GPS", "ORGN"], "pos": ["ORGN"]}[variant]
    for k in keys:
        fmt(k)
    if "ORGN" in keys:
        w.write("ORGN", int(f.t_us[0]) - 1000, 0, int(round(ORIGIN[0] * 1e7)), int(round(ORIGIN[1] * 1e7)),
                int(round(ORIGIN[2] * 100)))
    for i in range(len(f.t_us)):
        ts = int(f.t_us[i])
        pn, pe, pd = (float(v) for v in f.position[i])
        if variant == "ekf1":
            ms = ts // 1000
            w.write("ATT_MS", ms, 0, roll[i], 0, pitch[i], 0, yaw[i], 0, 0)
            w.write("EKF1", ms, roll[i], pitch[i], yaw[i], 0.0, 0.0, 0.0, pn, pe, pd, 0, 0, 0)
            continue
        if variant == "ahr2":
            w.write("AHR2", ts, roll[i], pitch[i], yaw[i], float(alt[i]), int(round(lat[i] * 1e7)),
                    int(round(lon[i] * 1e7)), 1.0, 0.0, 0.0, 0.0)
        else:
            w.write("ATT", ts, 0, roll[i], 0, pitch[i], 0, yaw[i], 0, 0, 3)
        if variant == "ekf2":
            w.write("NKF1_35", ts, roll[i], pitch[i], yaw[i], 0.0, 0.0, 0.0, 0.0, pn, pe, pd, 0, 0, 0, 0)
        elif variant == "ekf2c":
            for core in (0, 1):  # the second core's position is off by 5 m: the reader must take core 0
                w.write("NKF1", ts, core, roll[i], pitch[i], yaw[i], 0.0, 0.0, 0.0, 0.0, pn + 5.0 * core, pe, pd, 0, 0, 0, 0)
        if variant in ("ahr2", "gps") and i % 10 == 0:  # a 10 Hz GPS with a 3D fix (Status 3)
            w.write("GPS", ts, 0, 3, 0, 0, 12, 80, int(round(lat[i] * 1e7)), int(round(lon[i] * 1e7)),
                    int(round(alt[i] * 100)), 0.0, 0.0, 0.0, 0.0, 1)
        if variant in ("ekf2", "ekf2c", "pos"):
            w.write("POS", ts, int(round(lat[i] * 1e7)), int(round(lon[i] * 1e7)), float(alt[i]), 0.0, 0.0)
    return w.bytes()


def _gimbal_euler(f: Flight) -> np.ndarray:
    """(n, 4) degrees: the gimbal's earth-frame roll, pitch, yaw (YawE) and the yaw relative to
    the vehicle's heading (YawB), as ArduPilot's MNT logs them."""
    q = f.gimbal_quaternion()
    w, x, y, z = q.T
    roll = np.degrees(np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)))
    pitch = np.degrees(np.arcsin(np.clip(2 * (w * y - z * x), -1, 1)))
    yaw_e = np.degrees(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))
    yaw_b = (yaw_e - np.degrees(f.euler[:, 2]) + 180.0) % 360.0 - 180.0
    return np.stack([roll, pitch, yaw_e, yaw_b], axis=1)


def tlog_of(f: Flight, gimbal: Optional[str] = None, unix_triggers: bool = False, unix0_us: int = 1_700_000_000_000_000,
            intruder: bool = False) -> bytes:
    """A MAVLink tlog of `f` (times in ms: f must be on a millisecond grid; values float32;
    altitude in mm). unix_triggers: CAMERA_TRIGGER.time_usec in UNIX time (with SYSTEM_TIME
    messages relating it to time_boot_ms). intruder: a second vehicle (system 2) also sends
    ATTITUDE, fewer of them."""
    w = TlogWriter()
    m = w.mav
    qg = f.gimbal_quaternion() if gimbal else None
    if gimbal == "vehicle":
        qg = quat_mul(quat_from_euler(0 * f.euler[:, 2], 0 * f.euler[:, 2], -f.euler[:, 2]), qg)
    recv = lambda us: unix0_us + int(us) + 20_000  # the ground station hears it 20 ms later
    for i in range(len(f.t_us)):
        ms = int(f.t_us[i] // 1000)
        assert ms * 1000 == f.t_us[i], "a tlog's times are milliseconds"
        r, p, y = (float(v) for v in f.euler[i])
        w.write(recv(f.t_us[i]), m.attitude_encode(ms, r, p, y, 0.0, 0.0, 0.0), system=1)
        w.write(recv(f.t_us[i]), m.local_position_ned_encode(ms, *map(float, f.position[i]), 0.0, 0.0, 0.0))
        w.write(recv(f.t_us[i]), m.global_position_int_encode(ms, 473977418, 85455939, int(round(f.altitude[i] * 1000)),
                                                              0, 0, 0, 0, 0))
        if qg is not None:
            flags = 64 if gimbal == "earth" else 32
            w.write(recv(f.t_us[i]), m.gimbal_device_attitude_status_encode(
                0, 0, ms, flags, [float(v) for v in qg[i]], 0.0, 0.0, 0.0, 0, float("nan"), float("nan"), 0), component=154)
        if i % 50 == 0:
            w.write(recv(f.t_us[i]), m.system_time_encode(unix0_us + int(f.t_us[i]), ms))
        if intruder and i % 3 == 0:
            w.write(recv(f.t_us[i]), m.attitude_encode(ms, 0.5, 0.5, 0.5, 0.0, 0.0, 0.0), system=2)
            w.mav.srcSystem = 1
    for k, c in enumerate(f.capture_us):
        t = unix0_us + int(c) if unix_triggers else int(c)
        w.write(recv(c), m.camera_trigger_encode(t, k), component=100)
    return w.bytes()


# ---- ArduPilot's mount log ------------------------------------------------------------------------

#: MNT as AP_Mount/LogStructure.h has had it (format, columns, units, multipliers): the first
#: layout (Des* desired angles) and the later one (D* desired angles and the rangefinder's Dist).
#: One message per mount and time, I = 0 for the first mount (MNT1_* parameters), 1 for the
#: second; ArduPilot never wrote a separate MNT2 message. Roll and pitch are earth-frame (from
#: the horizon), YawB relative to the vehicle's heading, YawE = YawB + the vehicle's yaw wrapped to
#: ±180°, degrees; all NaN while the mount reports no attitude; desired yaw in the frame it is not
#: in, NaN. The units string's '#' marks the instance field, which pymavlink's DFReader reads
#: from FMTU (so it names the instances MNT[0], MNT[1]).
MNT_LAYOUTS = {
    "Des": ("QBffffffff", "TimeUS,I,DesRoll,Roll,DesPitch,Pitch,DesYawB,YawB,DesYawE,YawE", "s#dddddddd", "F---------"),
    "D": ("QBfffffffff", "TimeUS,I,DRoll,Roll,DPitch,Pitch,DYawB,YawB,DYawE,YawE,Dist", "s#ddddddddm", "F---------0"),
}
FMTU_FORMAT = (0x4C, "QBNN", "TimeUS,FmtType,UnitIds,MultIds")
PARM_FORMAT = (0x4D, "QNfB", "TimeUS,Name,Value,Default")


def dataflash_mounts(f: Flight, layout: str = "D", second: Optional[str] = None, dead_first: int = 0,
                     every: int = 1, mount_types: Tuple[int, ...] = (6,)) -> Tuple[bytes, Flight]:
    """A DataFlash log of `f` (ATT, XKF1, POS, CAM as dataflash_of) with ArduPilot's mount
    messages in `layout` (MNT_LAYOUTS) every `every` attitude samples: the gimbal carrying the
    camera is the first mount (I = 0), reporting no attitude (NaN) for its first `dead_first`
    messages. second: None, 'forward' (a second mount, I = 1, holding a camera level and straight
    ahead) or 'swap' (the gimbal is the second mount; the first, I = 0, never reports an
    attitude). mount_types: the MNTn_TYPE parameters logged (PARM; 6 = Gremsy, 1 = servo)."""
    fmt, cols, units, mults = MNT_LAYOUTS[layout]
    w = DataFlashWriter()
    tid = ARDUPILOT_FORMATS["MNT"][0]
    w.fmt(*FMTU_FORMAT[:1], "FMTU", *FMTU_FORMAT[1:])
    w.fmt(*PARM_FORMAT[:1], "PARM", *PARM_FORMAT[1:])
    w.fmt(tid, "MNT", fmt, cols)
    w.write("FMTU", 0, tid, units.encode(), mults.encode())
    for k, typ in enumerate(mount_types):
        w.write("PARM", 0, f"MNT{k + 1}_TYPE".encode(), float(typ), 0)
    roll, pitch, yaw, held = _dataflash_held(f)
    e = _gimbal_euler(held)
    nan = float("nan")
    n_mnt = 0
    for i in range(len(f.t_us)):
        ts = int(f.t_us[i])
        w.write("ATT", ts, 0, int(roll[i]), 0, int(pitch[i]), 0, int(yaw[i]), 0, 0, 3)
        w.write("XKF1", ts, 0, int(roll[i]), int(pitch[i]), int(yaw[i]), 0.0, 0.0, 0.0, 0.0,
                *held.position[i], 0, 0, 0, 0)
        w.write("POS", ts, 473977418, 85455939, held.altitude[i], 0.0, 0.0)
        if i % every:
            continue
        r, p, ye, yb = (float(v) for v in e[i])
        if n_mnt < dead_first:
            r = p = ye = yb = nan
        gimbal = [0.0, r, p, p, nan, yb, ye, ye]        # desired: the angles reached, yaw earth-frame
        vehicle_yaw = ((yaw[i] * 0.01 + 180.0) % 360.0) - 180.0
        forward = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, nan, vehicle_yaw]  # level, straight ahead
        dead = [nan] * 8
        mounts = {None: [gimbal], "forward": [gimbal, forward], "swap": [dead, gimbal]}[second]
        for inst, v in enumerate(mounts):
            w.write("MNT", ts, inst, v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], *([nan] if layout == "D" else []))
        n_mnt += 1
    for k, c in enumerate(f.capture_us):
        w.write("CAM", int(c), 0, k + 1, 0, 0, 473977418, 85455939, 0, 0, 0, 0.0, 0.0, 0.0)
    return w.bytes(), held
