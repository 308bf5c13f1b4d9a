"""Logs as autopilots write them, beside the ones relalt's tests write in today's layout: the PX4
ULogs of tests/data/logs (written by PX4 itself), ArduPilot DataFlash logs of earlier releases
(EKF2 only, EKF1 only with TimeMS, AHR2 and GPS without an EKF), and logs cut short or damaged in
the middle, in all three formats. The oracle is always the autopilot project's own reader:
pyulog, pymavlink's DFReader and mavutil — never relalt's writer alone."""

import hashlib
import lzma
import math
import os
import re

import numpy as np
import pytest

import relalt
from relalt import cli
from relalt.logs import LogError
from relalt.logs import common as C

import logwriters as lw  # tests/python (pytest pythonpath)

pyulog = pytest.importorskip("pyulog")
pytest.importorskip("pymavlink")
pymap3d = pytest.importorskip("pymap3d")

DATA = os.path.join(os.path.dirname(__file__), "..", "data", "logs")
REAL = {  # the SHA-256 of each .ulg (tests/data/logs/README.md)
    "sample_px4_events.ulg": "4b43a23a7b7f649004facba5c7835d800bbc8cc13e71cbc96678d971451e3d7e",
    "sample_logging_tagged_and_default_params.ulg": "32f564608d46caf5a4cbb1cb0cd0dc839fb9512b06c6d1384fb96ec3d6c9173d",
    "sample_appended_multiple.ulg": "daf30f3224303e39d5c97701e048e84ba04480797e369502331f45ab2e99a2b7",
}


@pytest.fixture(scope="module")
def real(tmp_path_factory):
    """The three PX4 ULogs, decompressed, unchanged (their SHA-256 checked)."""
    d = tmp_path_factory.mktemp("px4")
    out = {}
    for name, sha in REAL.items():
        with lzma.open(os.path.join(DATA, name + ".xz")) as f:
            data = f.read()
        assert hashlib.sha256(data).hexdigest() == sha
        (d / name).write_bytes(data)
        out[name] = str(d / name)
    return out


@pytest.fixture(scope="module")
def moving():
    return relalt.sim.Simulator(relalt.sim.scenario("paper-moving", frames=12, seed=2))


def _write(tmp_path, name, data):
    p = tmp_path / name
    p.write_bytes(data)
    return str(p)


# ---- PX4, real logs -------------------------------------------------------------------------------

def _pyulog_attitude(path):
    """pyulog's own vehicle_attitude (instance 0): sample times [s] and quaternions."""
    u = pyulog.ULog(path, ["vehicle_attitude"])
    d = [x for x in u.data_list if x.name == "vehicle_attitude" and x.multi_id == 0][0].data
    t = d["timestamp_sample"] if "timestamp_sample" in d and np.all(d["timestamp_sample"] > 0) else d["timestamp"]
    return t / 1e6, np.stack([d[f"q[{i}]"] for i in range(4)], axis=1).astype(float)


@pytest.mark.parametrize("name", sorted(REAL))
def test_every_real_px4_log_exports_with_pyulogs_attitude(real, name, tmp_path, capsys):
    path = real[name]
    out = tmp_path / "tel.csv"
    assert cli.main(["telemetry", path, "-o", str(out)]) == 0
    said = capsys.readouterr().out
    tel = relalt.logs.read(path)
    t, q = _pyulog_attitude(path)
    # Every exported row is one of pyulog's attitude samples, with its quaternion (sign aside).
    i = np.searchsorted(t, tel.t)
    assert np.array_equal(t[i], tel.t)
    assert np.allclose(C.dcm_from_quat(tel.quaternion), C.dcm_from_quat(q[i]), atol=1e-7)
    assert len(tel) >= 0.95 * len(t)  # nothing but NaN / repeated samples dropped
    cols = cli.read_telemetry_csv(str(out))
    assert np.array_equal(cols["t"], tel.t)
    # The position columns are empty exactly where the log's flags say the position is not valid.
    assert np.array_equal(np.isfinite(cols["north"]), tel.position_valid)
    if not tel.position_valid.all():
        assert "position valid in" in said or "no position:" in said


def test_real_px4_logs_position_validity_follows_the_flags(real):
    """sample_px4_events: valid from the first xy_valid & z_valid sample on; the other two never
    (no GPS fix): h needs none, and the reason is said."""
    for name, expect_any in (("sample_px4_events.ulg", True), ("sample_logging_tagged_and_default_params.ulg", False),
                             ("sample_appended_multiple.ulg", False)):
        tel = relalt.logs.read(real[name])
        u = pyulog.ULog(real[name], ["vehicle_local_position"])
        d = u.get_dataset("vehicle_local_position").data
        ok = (d["xy_valid"] != 0) & (d["z_valid"] != 0)
        assert tel.position_valid.any() == expect_any == ok.any()
        if not expect_any:
            assert "xy_valid" in tel.position_note and "h, its sigma" in tel.position_note
        else:
            tv = d["timestamp_sample"][ok] / 1e6 if "timestamp_sample" in d else d["timestamp"][ok] / 1e6
            assert tel.t[tel.position_valid][0] >= tv[0]
            # The origin is the log's ref_lat/ref_lon/ref_alt.
            assert tel.origin == pytest.approx((d["ref_lat"][ok][-1], d["ref_lon"][ok][-1], d["ref_alt"][ok][-1]))


def test_real_px4_log_altitude_from_the_gps_when_no_global_position(real):
    """sample_logging_tagged has no vehicle_global_position: the altitude is vehicle_gps_position's
    (3D fixes only, mm → m), as pyulog reads it."""
    tel = relalt.logs.read(real["sample_logging_tagged_and_default_params.ulg"])
    assert any("altitude: vehicle_gps_position.alt" in n for n in tel.notes)
    u = pyulog.ULog(real["sample_logging_tagged_and_default_params.ulg"], ["vehicle_gps_position"])
    d = u.get_dataset("vehicle_gps_position").data
    fix = d["fix_type"] >= 3
    alt = d["alt"][fix] / 1e3
    h = tel.altitude[np.isfinite(tel.altitude)]
    assert h.size and alt.min() - 1e-6 <= h.min() and h.max() <= alt.max() + 1e-6


def test_info_rates_and_spans_leave_out_unset_time_stamps(real):
    """A topic with a sample whose timestamp is 0 (never set: sample_px4_events'
    rtl_time_estimate) is listed with its count, its rate and span from the others."""
    from relalt.logs import info
    lines, _ = info.describe(real["sample_px4_events.ulg"], "ulog")
    row = [x for x in lines if x.split()[:1] == ["rtl_time_estimate"]][0].split()
    ts = pyulog.ULog(real["sample_px4_events.ulg"], ["rtl_time_estimate"]).get_dataset("rtl_time_estimate").data["timestamp"]
    set_ = ts[ts > 0] / 1e6
    assert (ts == 0).any() and int(row[1]) == len(ts)
    assert float(row[2]) == pytest.approx((len(set_) - 1) / (set_[-1] - set_[0]), abs=0.05)
    assert row[3] == f"{set_[0]:.3f}..{set_[-1]:.3f}"


def test_real_px4_log_cut_in_half_reads_up_to_the_cut(real, tmp_path):
    with open(real["sample_px4_events.ulg"], "rb") as f:
        data = f.read()
    cut = _write(tmp_path, "half.ulg", data[:len(data) // 2])
    tel = relalt.logs.read(cut)
    t, _ = _pyulog_attitude(cut)  # pyulog too reads up to the cut
    assert len(t) and tel.t[-1] == t[-1]
    note = [n for n in tel.notes if n.startswith("cut short")]
    assert len(note) == 1 and f"of {len(data) // 2}" in note[0] and "t = " in note[0]


# ---- PX4 variants written here ---------------------------------------------------------------------

def test_ulog_several_estimator_instances_the_selectors_primary(tmp_path, moving):
    """Two instances of vehicle_attitude (multi_id 0 and 1) and estimator_selector_status naming 1:
    instance 1 is used and the choice said; without the selector, instance 0."""
    f = lw.as_float32(lw.flight(moving))
    for with_selector, expect in ((True, 1), (False, 0)):
        w = lw.ULogWriter(start_us=int(f.t_us[0]) - 1000)
        w.topic("vehicle_attitude")
        w.topic_instance("vehicle_attitude", 1)
        w.topic("vehicle_local_position")
        if with_selector:
            w.topic("estimator_selector_status", [("uint64_t", "timestamp"), ("uint8_t", "primary_instance")])
            w.write("estimator_selector_status", int(f.t_us[0]), 1)
        tilted = lw.quat_mul(f.quaternion, [math.cos(0.05), math.sin(0.05), 0, 0])
        for i in range(len(f.t_us)):
            ts = int(f.t_us[i])
            w.write("vehicle_attitude", ts, ts, f.quaternion[i], [0.0] * 4, 0)
            w.write_instance("vehicle_attitude", 1, ts, ts, tilted[i], [0.0] * 4, 0)
            w.write("vehicle_local_position", ts, ts, *f.position[i], 37.0, True, True)
        tel = relalt.logs.read(_write(tmp_path, f"multi{with_selector}.ulg", w.bytes()))
        want = tilted if expect == 1 else f.quaternion
        assert np.allclose(C.dcm_from_quat(tel.quaternion), C.dcm_from_quat(want), atol=1e-6)
        assert any(f"multi_id {expect} used" in n for n in tel.notes)


def test_ulog_no_local_position_topic_still_gives_attitude(tmp_path, moving):
    f = lw.as_float32(lw.flight(moving))
    w = lw.ULogWriter(start_us=int(f.t_us[0]) - 1000)
    for i in range(len(f.t_us)):
        ts = int(f.t_us[i])
        w.write("vehicle_attitude", ts, ts, f.quaternion[i], [0.0] * 4, 0)
    tel = relalt.logs.read(_write(tmp_path, "att.ulg", w.bytes()))
    assert len(tel) == len(f.t_us) and not tel.position_valid.any()
    assert "no vehicle_local_position topic" in tel.position_note


def test_ulog_px4_1_14_sensor_gps_altitude_in_metres(tmp_path, moving):
    """PX4 1.14+: no vehicle_global_position, the GPS as sensor_gps with altitude_msl_m [m]
    (before: vehicle_gps_position.alt [mm]); only 3D fixes (fix_type >= 3) count."""
    f = lw.as_float32(lw.flight(moving))
    w = lw.ULogWriter(start_us=int(f.t_us[0]) - 1000)
    w.topic("sensor_gps", [("uint64_t", "timestamp"), ("uint64_t", "timestamp_sample"), ("double", "altitude_msl_m"),
                           ("uint8_t", "fix_type")])
    for i in range(len(f.t_us)):
        ts = int(f.t_us[i])
        w.write("vehicle_attitude", ts, ts, f.quaternion[i], [0.0] * 4, 0)
        w.write("vehicle_local_position", ts, ts, *f.position[i], 37.0, True, True)
        if i % 10 == 0:
            w.write("sensor_gps", ts, ts, 480.0 + i * 0.01, 3 if i >= 50 else 2)
    path = _write(tmp_path, "gps.ulg", w.bytes())
    tel = relalt.logs.read(path)
    d = pyulog.ULog(path, ["sensor_gps"]).get_dataset("sensor_gps").data
    fix = d["fix_type"] >= 3
    assert any(n.startswith("altitude: sensor_gps.altitude_msl_m (3D fixes)") for n in tel.notes)
    at = np.isin(tel.t, d["timestamp_sample"][fix] / 1e6)
    assert at.sum() == fix.sum()
    assert np.allclose(tel.altitude[at], d["altitude_msl_m"][fix], rtol=0, atol=1e-9)
    assert np.all(np.isnan(tel.altitude[tel.t < d["timestamp_sample"][fix][0] / 1e6]))  # no 3D fix yet


# ---- ArduPilot variants ---------------------------------------------------------------------------

def _dfreader(path, kind):
    """DFReader's messages of type `kind`, as dicts (what pymavlink reads)."""
    from pymavlink import DFReader
    r = DFReader.DFReader_binary(path)
    out = []
    try:
        while True:
            m = r.recv_match(type=[kind])
            if m is None:
                break
            out.append(m.to_dict())
    finally:
        r.close()
    return out


def _df_time(m):
    return m["TimeUS"] / 1e6 if "TimeUS" in m else m["TimeMS"] / 1e3


@pytest.mark.parametrize("variant, att, pos", [
    ("ekf2", "ATT", "NKF1"), ("ekf2c", "ATT", "NKF1"), ("ekf1", "ATT", "EKF1"), ("ahr2", "AHR2", "GPS"),
    ("gps", "ATT", "GPS"), ("pos", "ATT", "POS")])
def test_ardupilot_variants_read_as_dfreader_reads_them(tmp_path, moving, variant, att, pos, capfd):
    f = lw.flight(moving)
    path = _write(tmp_path, f"{variant}.bin", lw.dataflash_variant(f, variant))
    tel = relalt.logs.read(path)
    assert any(n.startswith(f"attitude: {att}.") for n in tel.notes)
    assert any(n.startswith(f"position: {pos}.") for n in tel.notes)
    ms = _dfreader(path, att)
    t = np.array([_df_time(m) for m in ms])
    q = C.quat_from_euler(*(np.radians([m[k] for m in ms]) for k in ("Roll", "Pitch", "Yaw")))
    assert np.array_equal(tel.t, t)
    assert np.allclose(C.dcm_from_quat(tel.quaternion), C.dcm_from_quat(q), atol=1e-12)
    ps = _dfreader(path, pos)
    if pos in ("GPS", "POS"):
        ps = [m for m in ps if m.get("Status", 3) >= 3]
        tp = np.array([_df_time(m) for m in ps])
        if variant in ("gps", "pos"):
            o = _dfreader(path, "ORGN")[0]
            origin = (o["Lat"], o["Lng"], o["Alt"])
        else:
            origin = (ps[0]["Lat"], ps[0]["Lng"], ps[0]["Alt"])
        ned = np.stack(pymap3d.geodetic2ned(*(np.array([m[k] for m in ps]) for k in ("Lat", "Lng", "Alt")), *origin), 1)
        assert tel.origin == pytest.approx(origin)
    else:
        if variant == "ekf2c":
            ps = [m for m in ps if m["C"] == 0]
        tp = np.array([_df_time(m) for m in ps])
        ned = np.array([[m["PN"], m["PE"], m["PD"]] for m in ps])
    i = np.flatnonzero(np.isin(tel.t, tp))
    assert i.size == len(tp)
    assert np.allclose(tel.position_ned[i], ned, rtol=0, atol=1e-6)
    if pos in ("NKF1", "EKF1"):
        assert np.max(np.abs(tel.position_ned - f.position)) < 1e-5  # the flight's own positions, float32
    else:  # a 10 Hz GPS, degrees to 1e-7 and cm: the flight's positions to ~2 cm where it fixed,
        # about ORGN (the flight's origin) or, without one, the first fix
        want = f.position[np.isin(f.t_us / 1e6, tp)] - (0 if variant in ("gps", "pos") else f.position[0])
        assert np.max(np.abs(tel.position_ned[i] - want)) < 0.03
    capfd.readouterr()


# ---- cut and damaged logs, all three formats -------------------------------------------------------

@pytest.fixture(scope="module")
def logs_of(moving):
    f32 = lw.as_float32(lw.flight(moving))
    ms = lw.as_float32(lw.flight(moving, tick_us=1000))
    return {".ulg": lw.ulog_of(f32), ".bin": lw.dataflash_of(lw.flight(moving))[0], ".tlog": lw.tlog_of(ms)}


def _oracle_attitude_times(path, ext):
    """The attitude sample times [s] the format's own reader gets from the file."""
    if ext == ".ulg":
        return _pyulog_attitude(path)[0]
    if ext == ".bin":
        return np.array([_df_time(m) for m in _dfreader(path, "ATT")])
    os.environ["MAVLINK20"] = "1"
    from pymavlink import mavutil
    mavutil.set_dialect("all")
    r = mavutil.mavlogfile(path, robust_parsing=True)
    t = []
    while True:
        m = r.recv_msg()
        if m is None:
            break
        if m.get_type() == "ATTITUDE":
            t.append(m.time_boot_ms / 1e3)
    r.close()
    return np.array(t)


def _boundaries(data, ext):
    """Byte offsets where messages start (after the definitions), found by each format's framing."""
    if ext == ".bin":
        from relalt.logs import binlog
        log = binlog.scan(data, ["ATT"])
        return [o for o in log.offsets[log.names()["ATT"]]]
    if ext == ".tlog":
        from relalt.logs import mavlog
        return [int(s) - 8 for s in mavlog.scan(data).start]
    # ULog: walk [size u16][type u8] from the end of the header
    out, o = [], 16
    while o + 3 <= len(data):
        size = int.from_bytes(data[o:o + 2], "little")
        if data[o + 2] == ord("D"):
            out.append(o)
        o += 3 + size
    return out


@pytest.mark.parametrize("ext", [".ulg", ".bin", ".tlog"])
@pytest.mark.parametrize("where", ["inside", "boundary"])
def test_a_cut_log_reads_up_to_the_cut(tmp_path, logs_of, ext, where, capfd):
    """Cut inside a message (a power-off: the last 17 bytes lost) or exactly at a message
    boundary: read up to there, as the format's own reader does; a cut inside is said in one
    note naming the byte."""
    data = logs_of[ext]
    if where == "inside":
        n = len(data) - 17
    else:
        b = _boundaries(data, ext)
        n = b[len(b) * 2 // 3]
    path = _write(tmp_path, "cut" + ext, data[:n])
    tel = relalt.logs.read(path)
    oracle = _oracle_attitude_times(path, ext)
    assert len(oracle) > 10
    assert tel.t[-1] == pytest.approx(oracle[-1], abs=1e-9)
    assert len(tel) == len(np.unique(oracle))
    cut = [x for x in tel.notes if x.startswith("cut short")]
    if where == "inside":  # the byte and the time, in each format
        assert len(cut) == 1 and f"of {n}" in cut[0], tel.notes
        t_said = float(re.search(r"\(t = ([0-9.]+) s\)", cut[0]).group(1))  # the last message's time
        assert abs(t_said - oracle[-1]) < 0.05
    else:
        assert cut == []  # a cut at a boundary cannot be told from a complete log
    capfd.readouterr()


@pytest.mark.parametrize("ext", [".ulg", ".bin", ".tlog"])
def test_a_damaged_message_mid_file_is_skipped_and_counted(tmp_path, logs_of, ext, capfd):
    """A stretch of a log overwritten mid-file: the messages after it are read (resynchronised),
    the damage is one note, and the attitude is what the format's own reader recovers."""
    data = bytearray(logs_of[ext])
    m = len(data) // 2
    data[m:m + 80] = b"\xff" * 80 if ext == ".ulg" else b"\x00" * 80  # longer than any message: a header is hit
    path = _write(tmp_path, "dmg" + ext, bytes(data))
    tel = relalt.logs.read(path)
    got = _oracle_attitude_times(path, ext)
    intact = _oracle_attitude_times(_write(tmp_path, "ok" + ext, logs_of[ext]), ext)
    assert any(n.startswith("damaged") for n in tel.notes), tel.notes
    assert tel.t[-1] == pytest.approx(intact[-1], abs=1e-9)  # read past the damage to the end
    assert len(tel) >= len(intact) - 2                        # at most the damaged messages lost
    if ext == ".ulg":  # pyulog stops at the damage: relalt has what it read, and the rest
        assert len(got) < len(tel) and np.all(np.isin(got, tel.t))
    else:  # DFReader and mavutil resynchronise too: the same samples, less any whose time goes
        # back (a message overlapping the damage, its time stamp partly overwritten)
        assert np.array_equal(tel.t, got[C.increasing(got)])
    capfd.readouterr()


@pytest.mark.parametrize("ext", [".ulg", ".bin", ".tlog"])
def test_a_log_cut_before_any_attitude_is_an_error(tmp_path, logs_of, ext):
    data = logs_of[ext]
    n = {".ulg": _boundaries(data, ext)[0] + 2, ".bin": 180, ".tlog": 30}[ext]  # before the first attitude
    with pytest.raises(LogError) as e:
        relalt.logs.read(_write(tmp_path, "early" + ext, data[:n]))
    assert "\n" not in str(e.value) and "early" + ext in str(e.value)


# ---- speed ----------------------------------------------------------------------------------------

def test_a_300_s_100_hz_log_reads_in_under_2_s(tmp_path):
    """DataFlash and tlog: 300 s of attitude, position, altitude and gimbal at 100 Hz (four
    message types, 120 000 messages). Generous bound for a busy CI machine: 2 s each."""
    import time
    n = 30_000
    i = np.arange(n)
    t_us = 100_000_000 + 10_000 * i
    f = lw.Flight(t_us, lw.quat_from_euler(0.01 * np.sin(i / 50), 0.02 + 0 * i, (i * 1e-3) % 3),
                  np.stack([0.01 * np.sin(i / 50), 0.02 + 0 * i, (i * 1e-3) % 3], 1), 0 * i + 0.1, 0 * i + 1.2,
                  np.stack([i * 1e-2, 0 * i + 2.0, 0 * i - 30.0], 1), 0 * i + 500.0, t_us[::100])
    paths = {".bin": _write(tmp_path, "long.bin", lw.dataflash_of(f, mount=True)[0]),
             ".tlog": _write(tmp_path, "long.tlog", lw.tlog_of(lw.as_float32(f), gimbal="earth"))}
    for ext, p in paths.items():
        t0 = time.perf_counter()
        tel = relalt.logs.read(p)
        dt = time.perf_counter() - t0
        assert len(tel) == n
        assert dt < 2.0, f"{ext}: {dt:.2f} s"


def _mavutil(path, kinds):
    os.environ["MAVLINK20"] = "1"
    from pymavlink import mavutil
    mavutil.set_dialect("all")
    r = mavutil.mavlogfile(path, robust_parsing=True)
    out = {k: [] for k in kinds}
    while True:
        m = r.recv_msg()
        if m is None:
            break
        if m.get_type() in out:
            out[m.get_type()].append(m)
    r.close()
    return out


def test_tlog_ardupilot_variant_global_position_mount_status_camera_feedback(tmp_path, moving):
    """An ArduPilot ground station's tlog: no LOCAL_POSITION_NED (GLOBAL_POSITION_INT and
    GPS_GLOBAL_ORIGIN), the gimbal as MOUNT_STATUS (centidegrees, no time field), captures as
    CAMERA_FEEDBACK; read as mavutil decodes them."""
    from pymavlink.dialects.v20 import ardupilotmega as apm
    f = lw.as_float32(lw.flight(moving, tick_us=1000))
    w = lw.TlogWriter()
    m = w.mav
    lat, lon, alt = pymap3d.ned2geodetic(f.position[:, 0], f.position[:, 1], f.position[:, 2], *lw.ORIGIN)
    recv = lambda us: 1_700_000_000_000_000 + int(us) + 20_000
    w.write(recv(f.t_us[0]), m.gps_global_origin_encode(int(round(lw.ORIGIN[0] * 1e7)), int(round(lw.ORIGIN[1] * 1e7)),
                                                        int(round(lw.ORIGIN[2] * 1000))))
    for i in range(len(f.t_us)):
        ms = int(f.t_us[i] // 1000)
        r, p, y = (float(v) for v in f.euler[i])
        w.write(recv(f.t_us[i]), m.attitude_encode(ms, r, p, y, 0.0, 0.0, 0.0))
        w.write(recv(f.t_us[i]), m.global_position_int_encode(ms, int(round(lat[i] * 1e7)), int(round(lon[i] * 1e7)),
                                                              int(round(alt[i] * 1000)), 0, 0, 0, 0, 0))
        # nadir, yaw 15 deg (ArduPilot's message: in its dialect, not in common)
        w.write(recv(f.t_us[i]), apm.MAVLink_mount_status_message(0, 0, -9000, 0, 1500, 0), component=154)
    for k, c in enumerate(f.capture_us):
        w.write(recv(c), apm.MAVLink_camera_feedback_message(int(c), 0, 0, k, 0, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0), component=100)
    path = _write(tmp_path, "ap.tlog", w.bytes())
    tel = relalt.logs.read(path)
    ref = _mavutil(path, ["GLOBAL_POSITION_INT", "CAMERA_FEEDBACK", "MOUNT_STATUS"])
    g = ref["GLOBAL_POSITION_INT"]
    ned = np.stack(pymap3d.geodetic2ned(np.array([x.lat for x in g]) / 1e7, np.array([x.lon for x in g]) / 1e7,
                                        np.array([x.alt for x in g]) / 1e3, *lw.ORIGIN), 1)
    assert tel.origin == pytest.approx(lw.ORIGIN, abs=1e-6)
    assert np.allclose(tel.position_ned, ned, rtol=0, atol=1e-6)
    assert np.allclose(tel.triggers, [x.time_usec / 1e6 for x in ref["CAMERA_FEEDBACK"]], rtol=0, atol=1e-9)
    # MOUNT_STATUS: pitch -90 deg in the earth frame: the optical axis straight down whatever the body does.
    cam = np.array([relalt.gimbal_from_body(a, e) @ relalt.body_from_ned_quaternion(*q)
                    for q, a, e in zip(tel.quaternion, tel.azimuth, tel.elevation)])
    axis = cam[:, 0, :]  # the optical axis in NED: straight down
    assert np.allclose(axis, [0, 0, 1], atol=1e-5)
    assert any("MOUNT_STATUS" in n for n in tel.notes) and any("CAMERA_FEEDBACK" in n for n in tel.notes)
    assert len(ref["MOUNT_STATUS"]) == len(f.t_us)


def test_tlog_of_mavlink_1_packets(tmp_path, moving):
    """An older ground station's tlog: MAVLink 1 packets (magic 0xFE, one-byte message id, no
    payload truncation), read as mavutil reads them."""
    from pymavlink.dialects.v10 import common as mavlink1
    f = lw.as_float32(lw.flight(moving, tick_us=1000))
    mav = mavlink1.MAVLink(None, srcSystem=1, srcComponent=1)
    out = bytearray()
    for i in range(len(f.t_us)):
        ms = int(f.t_us[i] // 1000)
        r, p, y = (float(v) for v in f.euler[i])
        for msg in (mav.attitude_encode(ms, r, p, y, 0.0, 0.0, 0.0),
                    mav.local_position_ned_encode(ms, *map(float, f.position[i]), 0.0, 0.0, 0.0)):
            out += (1_700_000_000_000_000 + int(f.t_us[i])).to_bytes(8, "big") + msg.pack(mav)
    path = _write(tmp_path, "v1.tlog", bytes(out))
    tel = relalt.logs.read(path)
    ref = _mavutil(path, ["ATTITUDE", "LOCAL_POSITION_NED"])
    assert len(ref["ATTITUDE"]) == len(tel) == len(f.t_us)
    q = C.quat_from_euler(*(np.array([getattr(m, k) for m in ref["ATTITUDE"]]) for k in ("roll", "pitch", "yaw")))
    assert np.allclose(C.dcm_from_quat(tel.quaternion), C.dcm_from_quat(q), atol=1e-12)
    assert np.allclose(tel.position_ned, [[m.x, m.y, m.z] for m in ref["LOCAL_POSITION_NED"]], rtol=0, atol=1e-12)


# ---- ArduPilot's mount log (MNT) ------------------------------------------------------------------

@pytest.fixture(scope="module")
def uav():
    """A UAV heading 57° east of north with a gimbal tracking the car: azimuth and elevation vary."""
    sc = relalt.sim.scenario("uav", frames=12, seed=3)
    sc.trajectory.yaw = 1.0
    return relalt.sim.Simulator(sc)


def _cameras(q, az, el):
    """C_cv of each row (relalt's core builders)."""
    return np.array([relalt.camera_from_gimbal() @ relalt.gimbal_from_body(a, e) @ relalt.body_from_ned_quaternion(*x)
                     for x, a, e in zip(q, az, el)])


def _mnt_oracle(path, instance, yaw="YawE"):
    """DFReader's MNT of one mount with an attitude: times [s] and the camera's C_cv from
    Roll/Pitch (earth frame) and YawE, or YawB turned by DFReader's ATT.Yaw at the same time."""
    ms = [m for m in _dfreader(path, "MNT") if m["I"] == instance and math.isfinite(m["Roll"])]
    t = np.array([m["TimeUS"] / 1e6 for m in ms])
    r, p, y = (np.radians([m[k] for m in ms]) for k in ("Roll", "Pitch", yaw))
    q = lw.quat_from_euler(r, p, y)
    if yaw == "YawB":
        att = {m["TimeUS"]: m["Yaw"] for m in _dfreader(path, "ATT")}
        heading = np.radians([att[m["TimeUS"]] for m in ms])
        q = lw.quat_mul(lw.quat_from_euler(0 * heading, 0 * heading, heading), q)
    return t, np.array([relalt.camera_from_gimbal() @ relalt.body_from_ned_quaternion(*x) for x in q])


@pytest.mark.parametrize("layout", ["Des", "D"])
@pytest.mark.parametrize("second", [None, "forward", "swap"])
def test_ardupilot_mnt_gives_the_cameras_attitude_as_dfreader_reads_it(tmp_path, uav, layout, second, capfd):
    """MNT in both of ArduPilot's layouts, one mount or two (I = 0, 1; pymavlink's MNT[0],
    MNT[1]), the gimbal reporting NaN until it has an attitude: the camera's attitude at every
    MNT time is DFReader's Roll/Pitch/YawE (or YawB turned by ATT.Yaw), of the mount that carries
    the camera; rows before the gimbal reports are left out; the choice is said."""
    f = lw.flight(uav)
    data, _ = lw.dataflash_mounts(f, layout, second=second, dead_first=4, every=2,
                                  mount_types=(6,) if second is None else (6, 6))
    path = _write(tmp_path, "mnt.bin", data)
    used = 1 if second == "swap" else 0
    if second is not None:
        assert {m["I"] for m in _dfreader(path, "MNT")} == {0, 1}
    for gimbal, yaw in (("auto", "YawE"), ("vehicle", "YawB")):
        tel = relalt.logs.read(path, gimbal=gimbal)
        t, want = _mnt_oracle(path, used, yaw)
        i = np.searchsorted(tel.t, t)
        assert np.array_equal(tel.t[i], t)  # a row at every MNT time of that mount
        assert np.max(np.abs(_cameras(tel.quaternion[i], tel.azimuth[i], tel.elevation[i]) - want)) < 1e-9
        assert tel.t[0] == t[0]  # nothing before the gimbal reports its attitude
        assert any(n.startswith(f"gimbal: MNT.Roll/Pitch/{yaw} ") for n in tel.notes), tel.notes
    said = [n for n in tel.notes if n.startswith("MNT:")]
    if second is None:
        assert said == []
    else:
        assert len(said) == 1 and f"the mount I = {used} (MNT{used + 1}_*) of I = 0, 1" in said[0]
        assert ("I = 0 reports no attitude" in said[0]) == (second == "swap")
        # --info lists each mount as a row of its own, as DFReader counts them.
        from relalt.logs import info
        lines, _ = info.describe(path, "dataflash")
        for k in (0, 1):
            row = [x for x in lines if x.strip().startswith(f"MNT (I = {k})")]
            assert len(row) == 1 and int(row[0].split()[4]) == sum(m["I"] == k for m in _dfreader(path, "MNT"))
    # At the MNT times the camera points where the simulator's gimbal pointed (ATT's centidegrees).
    cam = _cameras(tel.quaternion[i], tel.azimuth[i], tel.elevation[i])
    k = np.searchsorted(f.t, t)
    truth = _cameras(f.quaternion[k], f.azimuth[k], f.elevation[k])
    assert np.max(np.abs(cam - truth)) < 2e-4
    capfd.readouterr()


def test_ardupilot_mnt_of_a_servo_mount_is_said_to_be_a_demand(tmp_path, uav):
    """MNT1_TYPE 1 (servo; PARM): no feedback, MNT's angles are what the servos were sent."""
    data, _ = lw.dataflash_mounts(lw.flight(uav), mount_types=(1,))
    tel = relalt.logs.read(_write(tmp_path, "servo.bin", data))
    assert any(n.startswith("MNT1_TYPE = 1 (servo): MNT's angles are the demand") for n in tel.notes)
    data, _ = lw.dataflash_mounts(lw.flight(uav), mount_types=(6,))
    assert not any("_TYPE" in n for n in relalt.logs.read(_write(tmp_path, "gremsy.bin", data)).notes)


def test_ardupilot_mnt_without_any_attitude_is_said(tmp_path, uav):
    """Every MNT NaN (a mount configured that never answered): the fixed mount, and why."""
    f = lw.flight(uav)
    data, _ = lw.dataflash_mounts(f, dead_first=10 ** 6)
    tel = relalt.logs.read(_write(tmp_path, "dead.bin", data))
    assert len(tel) == len(f.t_us)
    assert any(n.startswith("MNT: no mount reports an attitude") for n in tel.notes)
    assert any(n.startswith("gimbal: none in the log: fixed mount") for n in tel.notes)


def test_tlog_two_gimbals_are_not_mixed(tmp_path, uav):
    """Two mounts on one ArduPilot autopilot: GIMBAL_DEVICE_ATTITUDE_STATUS from the same
    component with gimbal_device_id 1 and 2, interleaved. The first gimbal is used (as mavutil
    decodes its messages), the other not mixed in, and the choice said."""
    f = lw.as_float32(lw.flight(uav, tick_us=1000))
    w = lw.TlogWriter()
    m = w.mav
    qg = lw.quat_mul(lw.quat_from_euler(0 * f.euler[:, 2], 0 * f.euler[:, 2], -f.euler[:, 2]), f.gimbal_quaternion())
    recv = lambda us: 1_700_000_000_000_000 + int(us) + 20_000
    for i in range(len(f.t_us)):
        ms = int(f.t_us[i] // 1000)
        w.write(recv(f.t_us[i]), m.attitude_encode(ms, *(float(v) for v in f.euler[i]), 0.0, 0.0, 0.0))
        for dev, q in ((1, qg[i]), (2, [1.0, 0.0, 0.0, 0.0])):  # ArduPilot: YAW_IN_VEHICLE_FRAME, ROLL/PITCH_LOCK
            w.write(recv(f.t_us[i]), m.gimbal_device_attitude_status_encode(
                0, 0, ms, 32 | 4 | 8, [float(v) for v in q], float("nan"), float("nan"), float("nan"), 0,
                float("nan"), float("nan"), dev))
    path = _write(tmp_path, "two.tlog", w.bytes())
    tel = relalt.logs.read(path)
    ref = [x for x in _mavutil(path, ["GIMBAL_DEVICE_ATTITUDE_STATUS"])["GIMBAL_DEVICE_ATTITUDE_STATUS"]
           if x.gimbal_device_id == 1]
    att = {x.time_boot_ms: x for x in _mavutil(path, ["ATTITUDE"])["ATTITUDE"]}
    want = []
    for x in ref:
        yaw = att[x.time_boot_ms].yaw
        q = lw.quat_mul(lw.quat_from_euler(0.0, 0.0, yaw), np.array(x.q, dtype=float))
        want.append(relalt.camera_from_gimbal() @ relalt.body_from_ned_quaternion(*q))
    assert len(tel) == len(ref) == len(f.t_us)
    assert np.max(np.abs(_cameras(tel.quaternion, tel.azimuth, tel.elevation) - np.array(want))) < 1e-6
    assert any("from 2 gimbals" in n and "1/1 used" in n for n in tel.notes), tel.notes


def test_ardupilot_both_ekfs_the_one_att_aekf_names(tmp_path, moving):
    """EKF2 and EKF3 both running (NKF1 and XKF1 logged, XKF1 5 m off here): ATT.AEKF = 2 says
    the AHRS flies on EKF2, so NKF1 is the position, as DFReader reads it, and that is said;
    with AEKF = 3, XKF1."""
    f = lw.flight(moving)
    for aekf, want in ((2, "NKF1"), (3, "XKF1")):
        w = lw.DataFlashWriter()
        tid, form, cols = lw.ARDUPILOT_VARIANT_FORMATS["NKF1"]
        w.fmt(tid, "NKF1", form, cols)
        for i, ts in enumerate(f.t_us):
            r, p = (lw.centi(math.degrees(x)) for x in f.euler[i, :2])
            yaw = lw.centi(math.degrees(f.euler[i, 2]) % 360.0) % 36000
            pn, pe, pd = (float(v) for v in f.position[i])
            w.write("ATT", int(ts), 0, r, 0, p, 0, yaw, 0, 0, aekf)
            w.write("XKF1", int(ts), 0, r, p, yaw, 0.0, 0.0, 0.0, 0.0, pn + 5.0, pe, pd, 0, 0, 0, 0)
            w.write("NKF1", int(ts), 0, r, p, yaw, 0.0, 0.0, 0.0, 0.0, pn, pe, pd, 0, 0, 0, 0)
        path = _write(tmp_path, f"aekf{aekf}.bin", w.bytes())
        tel = relalt.logs.read(path)
        ref = np.array([[m["PN"], m["PE"], m["PD"]] for m in _dfreader(path, want)])
        assert np.allclose(tel.position_ned, ref, rtol=0, atol=1e-9)
        assert any(n.startswith(f"position: {want}.") for n in tel.notes)
        assert any("ATT.AEKF = 2" in n for n in tel.notes) == (aekf == 2)


def test_ardupilot_ekf_lane_switch_follows_the_primary_core(tmp_path, moving):
    """EKF3 with two cores (core 1's position 5 m off) switching lanes halfway: XKF4.PI (the
    primary core's index, logged by each core) says which core the vehicle used; the position is
    that core's at each time, as DFReader's XKF1 and XKF4 give it, and the switch is said."""
    f = lw.flight(moving)
    n = len(f.t_us)
    w = lw.DataFlashWriter()
    w.fmt(0x59, "XKF4", "QBcccccfffHBIHb", "TimeUS,C,SV,SP,SH,SM,SVT,errRP,OFN,OFE,FS,TS,SS,GPS,PI")
    for i, ts in enumerate(f.t_us):
        r, p = (lw.centi(math.degrees(x)) for x in f.euler[i, :2])
        yaw = lw.centi(math.degrees(f.euler[i, 2]) % 360.0) % 36000
        pn, pe, pd = (float(v) for v in f.position[i])
        w.write("ATT", int(ts), 0, r, 0, p, 0, yaw, 0, 0, 3)
        primary = 0 if i < n // 2 else 1
        for core in (0, 1):
            w.write("XKF1", int(ts) + core, core, r, p, yaw, 0.0, 0.0, 0.0, 0.0, pn + 5.0 * core, pe, pd, 0, 0, 0, 0)
            if i % 5 == 0:
                w.write("XKF4", int(ts) + core, core, 0, 0, 0, 0, 0, 0.0, 0.0, 0.0, 0, 0, 0, 0, primary)
    path = _write(tmp_path, "lanes.bin", w.bytes())
    tel = relalt.logs.read(path)
    status = _dfreader(path, "XKF4")
    t4 = np.array([m["TimeUS"] for m in status])
    pi = np.array([m["PI"] for m in status])
    want = []
    for m in _dfreader(path, "XKF1"):
        j = np.searchsorted(t4, m["TimeUS"], side="right") - 1
        if m["C"] == pi[max(j, 0)]:
            want.append((m["TimeUS"] / 1e6, m["PN"], m["PE"], m["PD"]))
    want = np.array(want)
    got = np.stack([np.interp(want[:, 0], tel.t, tel.position_ned[:, k]) for k in range(3)], 1)
    inside = (want[:, 0] >= tel.t[0]) & (want[:, 0] <= tel.t[-1])
    # at the oracle's own sample times (1 µs off the attitude's): its positions, both sides of the switch
    assert np.allclose(got[inside], want[inside, 1:], rtol=0, atol=0.05)
    assert tel.position_ned[0, 0] == pytest.approx(f.position[0, 0], abs=1e-4)
    assert tel.position_ned[-1, 0] == pytest.approx(f.position[-1, 0] + 5.0, abs=1e-4)
    assert any("primary core by XKF4.PI (C = 0, 1 of 2; 1 lane switch(es))" in x for x in tel.notes), tel.notes
