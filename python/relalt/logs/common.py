"""The telemetry table every log reader returns, the CSV writer, and the shared conversions.

Conventions (docs/design.md, Conventions; README "Telemetry from flight logs"): seconds on the log's own clock
(time since the autopilot booted), metres, radians; NED position; the attitude as the Hamilton
quaternion body → NED (w, x, y, z); the gimbal as azimuth/elevation relative to the body with
positive elevation down (+π/2 = nadir with a level body); the absolute altitude up, above the
datum the autopilot uses (AMSL), NaN where unknown.

A log's streams come at their own rates. The table has one row per attitude sample (the fastest
stream and the one h is most sensitive to); position, altitude and gimbal are interpolated at
those times (linear; the gimbal's quaternion by slerp). A row whose bracketing samples of a
stream are further apart than ``max_gap`` (or that lies outside the stream) is dropped for the
gimbal, and has a NaN position or altitude for those: h needs only attitude and gimbal, so a
flight without a valid position (no GPS fix) still gives h, and a gap in the attitude or gimbal
stays a gap that the pipeline reports (``telemetry_gap``) instead of being bridged.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np

#: The pipeline's default (TelemetryOptions::max_gap): samples further apart than this are a gap.
MAX_GAP = 0.5

#: The fixed mount when a log has no gimbal attitude: (azimuth, elevation) [rad], looking down.
NADIR = (0.0, math.pi / 2)

EXTRA_HINT = "pip install 'relalt[logs]'"


class LogError(ValueError):
    """A log that cannot be read or has no usable telemetry; the message is one line and starts
    with the file's name."""


def require(module: str, what: str):
    """Imports `module` (an optional dependency of the 'logs' extra) or raises ImportError with
    the one line that says how to install it."""
    import importlib
    try:
        return importlib.import_module(module)
    except ImportError:
        raise ImportError(f"reading {what} needs the '{module.split('.')[0]}' package: {EXTRA_HINT}") from None


@dataclass
class Telemetry:
    """A flight's telemetry in the project's conventions (see the module docstring)."""

    t: np.ndarray                      #: (n,) sample times [s], increasing
    quaternion: np.ndarray             #: (n, 4) q_vb (w, x, y, z), unit, w >= 0
    azimuth: np.ndarray                #: (n,) gimbal azimuth [rad]
    elevation: np.ndarray              #: (n,) gimbal elevation [rad], +pi/2 = nadir
    position_ned: np.ndarray           #: (n, 3) UAV position NED [m]; NaN rows: no valid position then
    altitude: Optional[np.ndarray] = None  #: (n,) absolute altitude [m, up], NaN = unknown; None: not logged
    triggers: np.ndarray = field(default_factory=lambda: np.zeros(0))  #: camera capture times [s]
    source: str = ""                   #: the file
    format: str = ""                   #: ulog, dataflash, tlog or csv
    notes: List[str] = field(default_factory=list)  #: which messages were used, what was dropped
    #: (lat [deg], lon [deg], alt [m AMSL]) of the NED origin, None: the log has no geodetic reference
    origin: Optional[Tuple[float, float, float]] = None
    #: why some or all rows have no position ("" when every row has one)
    position_note: str = ""

    def __len__(self) -> int:
        return len(self.t)

    def columns(self) -> Dict[str, np.ndarray]:
        """The dict relalt.cli.read_telemetry_csv returns (what `relalt run` feeds the pipeline)."""
        out = {"t": self.t, "quaternion": self.quaternion, "azimuth": self.azimuth,
               "elevation": self.elevation, "north": self.position_ned[:, 0],
               "east": self.position_ned[:, 1], "down": self.position_ned[:, 2]}
        if self.altitude is not None:
            out["altitude"] = self.altitude
        return out

    @property
    def position_valid(self) -> np.ndarray:
        """(n,) rows with a usable position (h needs none: attitude and gimbal are enough)."""
        return np.all(np.isfinite(self.position_ned), axis=1)

    def gaps(self, max_gap: float = MAX_GAP) -> List[Tuple[float, float]]:
        """(start, length) [s] of each spacing between rows longer than max_gap."""
        d = np.diff(self.t)
        return [(float(self.t[i]), float(d[i])) for i in np.flatnonzero(d > max_gap)]


# ---- CSV ------------------------------------------------------------------------------------------

def csv_header(tel: Telemetry, euler: bool = False) -> List[str]:
    att = ["roll", "pitch", "yaw"] if euler else ["qw", "qx", "qy", "qz"]
    return ["t", *att, "azimuth", "elevation", "north", "east", "down"] + (
        ["altitude"] if tel.altitude is not None else [])


def write_csv(path: str, tel: Telemetry, euler: bool = False) -> None:
    """The telemetry CSV `relalt run --telemetry` reads (README: columns), every number exact
    (repr round-trips a double); an unknown altitude is an empty cell. Written to a temporary
    file and renamed, so a failure leaves no half-written CSV."""
    att = euler_from_quaternion(tel.quaternion) if euler else tel.quaternion
    cols = [tel.t, *att.T, tel.azimuth, tel.elevation, *tel.position_ned.T]
    if tel.altitude is not None:
        cols.append(tel.altitude)
    tmp = f"{path}.tmp{os.getpid()}"
    try:
        with open(tmp, "w", newline="") as f:
            f.write(",".join(csv_header(tel, euler)) + "\n")
            for row in zip(*cols):
                f.write(",".join(repr(float(x)) if math.isfinite(x) else "" for x in row) + "\n")
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


# ---- time -----------------------------------------------------------------------------------------

def seconds(us) -> np.ndarray:
    """Integer microseconds (ULog, DataFlash, MAVLink time_usec) → seconds, correctly rounded."""
    return np.asarray(us, dtype=np.float64) / 1e6


def increasing(t: np.ndarray) -> np.ndarray:
    """Mask keeping the samples later than every earlier kept one (a log may repeat a time stamp
    or, after a reset, go back)."""
    t = np.asarray(t, dtype=float)
    if t.size == 0:
        return np.zeros(0, dtype=bool)
    prev = np.maximum.accumulate(t)
    keep = np.ones(t.size, dtype=bool)
    keep[1:] = t[1:] > prev[:-1]
    return keep


# ---- rotations (vectorized; tests/python/test_logs_common.py checks them against relalt._core) ---

def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a ⊗ b of (..., 4) arrays (w, x, y, z)."""
    aw, ax, ay, az = np.moveaxis(np.asarray(a, dtype=float), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, dtype=float), -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def normalized(q: np.ndarray) -> np.ndarray:
    """Unit quaternions with w >= 0 (q and -q are the same rotation: one sign for comparisons)."""
    q = np.asarray(q, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):  # a zero quaternion becomes NaN: callers drop it
        q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)


def quat_from_euler(roll, pitch, yaw) -> np.ndarray:
    """q_vb = q_z(yaw) ⊗ q_y(pitch) ⊗ q_x(roll) [rad], as relalt.quaternion_from_euler."""
    r, p, y = (np.asarray(v, dtype=float) / 2 for v in (roll, pitch, yaw))
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.stack([cy * cp * cr + sy * sp * sr, cy * cp * sr - sy * sp * cr,
                     cy * sp * cr + sy * cp * sr, sy * cp * cr - cy * sp * sr], axis=-1)


def quat_yaw(yaw) -> np.ndarray:
    """The rotation about NED down by `yaw` [rad]."""
    y = np.asarray(yaw, dtype=float) / 2
    z = np.zeros_like(y)
    return np.stack([np.cos(y), z, z, np.sin(y)], axis=-1)


def dcm_from_quat(q: np.ndarray) -> np.ndarray:
    """R(q): (..., 3, 3), rotating body vectors into NED for q = q_vb (C_vb = C_bvᵀ)."""
    w, x, y, z = np.moveaxis(normalized(q), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1)], axis=-2)


def quat_from_dcm(R: np.ndarray) -> np.ndarray:
    """The unit quaternion (w >= 0) of rotation matrices (..., 3, 3) (inverse of dcm_from_quat),
    from the largest of the four candidate components (no loss of precision near 180°)."""
    R = np.asarray(R, dtype=float)
    m00, m11, m22 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    cand = np.stack([1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22], axis=-1)
    k = np.argmax(cand, axis=-1)
    s = np.sqrt(np.maximum(np.take_along_axis(cand, k[..., None], -1)[..., 0], 1e-300)) * 2  # 4·|q_k|
    d21, d02, d10 = R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]
    s01, s02, s12 = R[..., 0, 1] + R[..., 1, 0], R[..., 0, 2] + R[..., 2, 0], R[..., 1, 2] + R[..., 2, 1]
    q = np.stack([
        np.stack([s / 4, d21 / s, d02 / s, d10 / s], -1),
        np.stack([d21 / s, s / 4, s01 / s, s02 / s], -1),
        np.stack([d02 / s, s01 / s, s / 4, s12 / s], -1),
        np.stack([d10 / s, s02 / s, s12 / s, s / 4], -1)], -2)
    return normalized(np.take_along_axis(q, k[..., None, None], -2)[..., 0, :])


def euler_from_quaternion(q: np.ndarray) -> np.ndarray:
    """(n, 3) roll, pitch, yaw [rad] (3-2-1; pitch in [-π/2, π/2]) of q_vb."""
    C = dcm_from_quat(q)  # C_vb; C_bv = Cᵀ
    pitch = np.arctan2(-C[..., 2, 0], np.hypot(C[..., 0, 0], C[..., 1, 0]))  # not asin: exact near ±90°
    roll = np.arctan2(C[..., 2, 1], C[..., 2, 2])
    yaw = np.arctan2(C[..., 1, 0], C[..., 0, 0])
    # At pitch ±90° only yaw ∓ roll is defined: roll 0, yaw from the body's y axis (horizontal then).
    lock = np.hypot(C[..., 2, 1], C[..., 2, 2]) < 1e-12
    roll = np.where(lock, 0.0, roll)
    yaw = np.where(lock, np.arctan2(-C[..., 0, 1], C[..., 1, 1]), yaw)
    return np.stack([roll, pitch, yaw], axis=-1)


def gimbal_from_body(azimuth, elevation) -> np.ndarray:
    """C_gb (..., 3, 3) as relalt.gimbal_from_body: azimuth about body z, then elevation (+ down)."""
    ca, sa = np.cos(azimuth), np.sin(azimuth)
    ce, se = np.cos(elevation), np.sin(elevation)
    z = np.zeros_like(ca)
    return np.stack([np.stack([ce * ca, ce * sa, se], -1), np.stack([-sa, ca, z], -1),
                     np.stack([-se * ca, -se * sa, ce], -1)], -2)


def pan_tilt(q_vb: np.ndarray, q_vg: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The gimbal's attitude q_vg (gimbal → NED, x along the optical axis) as the telemetry
    carries it: azimuth and elevation relative to the body, and the body attitude.

    The azimuth is that of the gimbal's y axis, which a pan-tilt gimbal keeps in the body's x-y
    plane — unlike the optical axis' azimuth, it stays defined looking straight down; the
    elevation is the optical axis' tilt from that azimuth (past nadir too). What a pan-tilt cannot express (a
    3-axis gimbal's roll relative to the body) is folded into the returned attitude, so that
    C_gb(azimuth, elevation) · C_bv is the gimbal's attitude exactly. Returns (q_vb', azimuth,
    elevation, folded angle [rad]): q_vb' is q_vb unchanged (to rounding) for a pan-tilt gimbal."""
    C_gv = np.swapaxes(dcm_from_quat(q_vg), -1, -2)
    C_gb = C_gv @ dcm_from_quat(q_vb)
    azimuth = np.arctan2(-C_gb[..., 1, 0], C_gb[..., 1, 1])
    elevation = np.arctan2(C_gb[..., 0, 2], C_gb[..., 0, 0] * np.cos(azimuth) + C_gb[..., 0, 1] * np.sin(azimuth))
    C_pt = gimbal_from_body(azimuth, elevation)
    C_bv = np.swapaxes(C_pt, -1, -2) @ C_gv
    folded = C_gb @ np.swapaxes(C_pt, -1, -2)
    angle = np.arccos(np.clip((np.trace(folded, axis1=-2, axis2=-1) - 1) / 2, -1.0, 1.0))
    return quat_from_dcm(np.swapaxes(C_bv, -1, -2)), azimuth, elevation, angle


# ---- resampling -----------------------------------------------------------------------------------

def _brackets(src_t: np.ndarray, t: np.ndarray, max_gap: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each t: index i with src_t[i] <= t <= src_t[i+1], the fraction s, and whether t is
    covered (inside the stream, bracketing samples at most max_gap apart; an exact hit counts)."""
    n = len(src_t)
    i = np.clip(np.searchsorted(src_t, t, side="right") - 1, 0, max(n - 2, 0))
    if n < 2:
        ok = (n == 1) & (t == (src_t[0] if n else np.nan))
        return i, np.zeros(len(t)), ok
    t0, t1 = src_t[i], src_t[i + 1]
    s = np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
    exact = (t == t0) | (t == t1)
    ok = (t >= src_t[0]) & (t <= src_t[-1]) & ((t1 - t0 <= max_gap) | exact)
    return i, s, ok


def resample_linear(src_t: np.ndarray, values: np.ndarray, t: np.ndarray,
                    max_gap: float = MAX_GAP) -> Tuple[np.ndarray, np.ndarray]:
    """values (m,) or (m, k) at times t by linear interpolation; and the covered mask."""
    v = np.asarray(values, dtype=float)
    i, s, ok = _brackets(src_t, t, max_gap)
    if len(src_t) < 2:
        out = np.broadcast_to(v[:1], (len(t),) + v.shape[1:]).copy() if len(src_t) else np.full((len(t),) + v.shape[1:], np.nan)
        return out, ok
    ss = s.reshape((-1,) + (1,) * (v.ndim - 1))
    out = np.where(ss == 0, v[i], np.where(ss == 1, v[i + 1], v[i] + ss * (v[i + 1] - v[i])))
    return out, ok


def resample_slerp(src_t: np.ndarray, q: np.ndarray, t: np.ndarray,
                   max_gap: float = MAX_GAP) -> Tuple[np.ndarray, np.ndarray]:
    """Quaternions (m, 4) at times t by slerp (shortest arc); and the covered mask."""
    q = normalized(q)
    i, s, ok = _brackets(src_t, t, max_gap)
    if len(src_t) < 2:
        out = np.broadcast_to(q[:1], (len(t), 4)).copy() if len(src_t) else np.full((len(t), 4), np.nan)
        return out, ok
    q0, q1 = q[i], q[i + 1]
    dot = np.sum(q0 * q1, axis=-1)
    q1 = np.where(dot[:, None] < 0, -q1, q1)
    dot = np.abs(dot)
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    small = theta < 1e-8
    sin_t = np.where(small, 1.0, np.sin(theta))
    w0 = np.where(small, 1 - s, np.sin((1 - s) * theta) / sin_t)
    w1 = np.where(small, s, np.sin(s * theta) / sin_t)
    out = normalized(w0[:, None] * q0 + w1[:, None] * q1)
    out = np.where((s == 0)[:, None], q0, np.where((s == 1)[:, None], normalized(q1), out))
    return out, ok


# ---- assembling a table ---------------------------------------------------------------------------

@dataclass
class Stream:
    """One logged quantity: times [s] and values, before alignment."""

    t: np.ndarray
    values: np.ndarray
    name: str  #: where it came from, e.g. "vehicle_local_position x/y/z"

    @classmethod
    def of(cls, t, values, name: str) -> "Stream":
        """The usable samples (usable()) of t and values."""
        t, v = np.asarray(t, dtype=float), np.asarray(values, dtype=float)
        keep = usable(t, v)
        return cls(t[keep], v[keep], name)


def usable(t: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Mask of the samples with finite values, each later than every earlier kept one."""
    if len(t) == 0:  # (reshape(0, -1) is an error)
        return np.zeros(0, dtype=bool)
    v = np.asarray(values, dtype=float).reshape(len(t), -1)
    finite = np.all(np.isfinite(v), axis=1)
    keep = np.zeros(len(t), dtype=bool)
    idx = np.flatnonzero(finite)
    keep[idx[increasing(np.asarray(t, dtype=float)[idx])]] = True
    return keep


def assemble(path: str, fmt: str, attitude: Optional[Stream], position: Optional[Stream],
             altitude: Optional[Stream], gimbal: Optional[Stream], gimbal_vehicle_frame: Optional[np.ndarray],
             mount: Tuple[float, float], triggers: Optional[Stream], notes: List[str],
             max_gap: float = MAX_GAP, no_position: str = "",
             origin: Optional[Tuple[float, float, float]] = None) -> Telemetry:
    """The Telemetry of a log's streams (module docstring). attitude: q_vb (m, 4); position: NED
    (m, 3) of the valid samples only (None or empty: no usable position; `no_position` says why);
    altitude: up (m,); gimbal: q (m, 4) of the gimbal's attitude, each row in the earth frame
    (gimbal → NED) or, where gimbal_vehicle_frame is True, relative to the vehicle's heading (PX4
    / MAVLink gimbal protocol v2: q_earth = q_yaw(vehicle yaw) ⊗ q_vehicle); None: the fixed
    `mount` (azimuth, elevation) [rad]. h needs only attitude and gimbal: a row without a
    position within max_gap keeps a NaN position instead of being dropped. Raises LogError when
    attitude is empty or nothing is left."""
    name = os.path.basename(path)
    notes = list(notes)
    if attitude is not None and len(attitude.t):
        unit = np.linalg.norm(attitude.values, axis=1) > 1e-6  # a zero quaternion (a damaged sample) is no attitude
        if not unit.all():
            notes.append(f"{int((~unit).sum())} zero attitude quaternion(s) dropped")
            attitude = Stream(attitude.t[unit], attitude.values[unit], attitude.name)
    if gimbal is not None and len(gimbal.t):
        unit = np.linalg.norm(gimbal.values, axis=1) > 1e-6
        if not unit.all():
            gimbal = Stream(gimbal.t[unit], gimbal.values[unit], gimbal.name)
            if gimbal_vehicle_frame is not None:
                gimbal_vehicle_frame = np.asarray(gimbal_vehicle_frame)[unit]
    if attitude is None or len(attitude.t) == 0:
        raise LogError(f"{name}: no attitude samples")
    t = attitude.t
    q = normalized(attitude.values)
    keep = np.ones(len(t), dtype=bool)
    used = [f"attitude: {attitude.name} ({len(t)} samples, {t[0]:.3f}..{t[-1]:.3f} s)"]
    if position is not None and len(position.t):
        pos, ok_p = resample_linear(position.t, position.values, t, max_gap)
        pos = np.where(ok_p[:, None], pos, np.nan)
        used.append(f"position: {position.name} ({len(position.t)} valid samples)")
    else:
        pos, ok_p = np.full((len(t), 3), np.nan), np.zeros(len(t), dtype=bool)
        used.append("position: none")
    alt = None
    if altitude is not None and len(altitude.t):
        alt, ok_a = resample_linear(altitude.t, altitude.values, t, max_gap)
        alt = np.where(ok_a, alt, np.nan)
        used.append(f"altitude: {altitude.name} ({len(altitude.t)} samples)")
    if gimbal is not None and len(gimbal.t):
        qg = normalized(gimbal.values)
        vf = np.zeros(len(qg), dtype=bool) if gimbal_vehicle_frame is None else np.asarray(gimbal_vehicle_frame, dtype=bool)
        if vf.any():
            # The vehicle frame turns with the vehicle's heading: the yaw of the attitude then.
            qa, _ = resample_slerp(t, q, gimbal.t, math.inf)
            qg = np.where(vf[:, None], quat_mul(quat_yaw(euler_from_quaternion(qa)[:, 2]), qg), qg)
        q_vg, ok_g = resample_slerp(gimbal.t, qg, t, max_gap)
        keep &= ok_g
        q, az, el, folded = pan_tilt(q, q_vg)
        frames = "earth frame" if not vf.any() else "vehicle frame" if vf.all() else "vehicle/earth frame"
        used.append(f"gimbal: {gimbal.name} ({len(gimbal.t)} samples, {frames})")
        worst = float(np.max(folded[keep])) if keep.any() else 0.0
        if worst > 1e-4:
            notes.append(f"the gimbal's attitude is not a pure pan-tilt of the body (up to {math.degrees(worst):.2f} deg, "
                         "a 3-axis gimbal's roll): folded into the attitude, so the camera's attitude stays exact")
    else:
        az = np.full(len(t), float(mount[0]))
        el = np.full(len(t), float(mount[1]))
        used.append(f"gimbal: none in the log: fixed mount azimuth {math.degrees(mount[0]):g} deg, "
                    f"elevation {math.degrees(mount[1]):g} deg")
    dropped = int((~keep).sum())
    if dropped:
        notes.append(f"{dropped} attitude sample(s) without gimbal within {max_gap:g} s dropped")
    if keep.sum() < 2:
        raise LogError(f"{name}: fewer than 2 samples have attitude"
                       f"{' and gimbal' if gimbal is not None and len(gimbal.t) else ''} together")
    ok_p = ok_p[keep]
    position_note = ""
    if not ok_p.all():
        spans = valid_spans(t[keep], ok_p)
        if not ok_p.any():
            position_note = (f"no position: {no_position or 'none within ' + format(max_gap, 'g') + ' s of any sample'}; "
                             "h, its sigma and the target relative to the camera need none")
        else:
            position_note = (f"position valid in {int(ok_p.sum())} of {len(ok_p)} samples "
                             f"({', '.join(f'{a:.3f}..{b:.3f} s' for a, b in spans[:4])}"
                             f"{', ...' if len(spans) > 4 else ''}){': ' + no_position if no_position else ''}")
        notes.append(position_note)
    trig = np.zeros(0) if triggers is None else triggers.t
    if triggers is not None:
        used.append(f"capture times: {triggers.name} ({len(trig)})")
    if origin is not None:
        used.append(f"origin of the NED frame: lat {origin[0]:.7f}, lon {origin[1]:.7f}, alt {origin[2]:.2f} m")
    return Telemetry(t=t[keep], quaternion=q[keep], azimuth=np.asarray(az, dtype=float)[keep],
                     elevation=np.asarray(el, dtype=float)[keep], position_ned=pos[keep],
                     altitude=None if alt is None else alt[keep], triggers=trig, source=path, format=fmt,
                     notes=used + notes, origin=origin, position_note=position_note)


def valid_spans(t: np.ndarray, ok: np.ndarray) -> List[Tuple[float, float]]:
    """(first, last) time of each run of True in ok."""
    ok = np.asarray(ok, dtype=bool)
    edges = np.diff(np.concatenate([[0], ok.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [(float(t[a]), float(t[b])) for a, b in zip(starts, ends)]


# ---- gimbal frames --------------------------------------------------------------------------------

#: How a log's gimbal attitude is taken: by its flags, forced to one frame, or ignored.
GIMBAL_CHOICES = ("auto", "vehicle", "earth", "fixed")

YAW_LOCK, YAW_IN_VEHICLE_FRAME, YAW_IN_EARTH_FRAME = 16, 32, 64  # GIMBAL_DEVICE_FLAGS_*


def gimbal_vehicle_frame(flags, choice: str = "auto") -> np.ndarray:
    """Per sample, whether a gimbal quaternion is relative to the vehicle's heading (True) or to
    north (False). MAVLink GIMBAL_DEVICE_ATTITUDE_STATUS (and PX4's uORB copy): YAW_IN_VEHICLE_FRAME
    or YAW_IN_EARTH_FRAME say it; with neither (older senders) YAW_LOCK means earth frame, its
    absence the vehicle frame. `choice` 'vehicle'/'earth' overrides the flags."""
    f = np.asarray(flags, dtype=np.int64)
    if choice == "vehicle":
        return np.ones(f.shape, dtype=bool)
    if choice == "earth":
        return np.zeros(f.shape, dtype=bool)
    vehicle = (f & YAW_IN_VEHICLE_FRAME) != 0
    earth = (f & YAW_IN_EARTH_FRAME) != 0
    legacy = ~(vehicle | earth)
    return vehicle | (legacy & ((f & YAW_LOCK) == 0))
