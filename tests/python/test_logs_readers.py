"""The log readers on logs written here (tests/python/logwriters.py) from simulated flights with
exact truth: each gives the telemetry the CSV path gives for the same numbers (to 1e-9), and the
simulator's within what the format can hold; each convention trap; each bad input."""

import math

import numpy as np
import pytest

import relalt
from relalt import cli
from relalt.logs import LogError
from relalt.logs import common as C

import logwriters as lw  # tests/python (pytest pythonpath)

pytest.importorskip("pyulog")
pytest.importorskip("pymavlink")


@pytest.fixture(scope="module")
def moving():
    """The paper's moving-target flight: a nadir webcam, yaw wandering ±60°, 100 Hz telemetry."""
    return relalt.sim.Simulator(relalt.sim.scenario("paper-moving", frames=12, seed=2))


@pytest.fixture(scope="module")
def uav():
    """A UAV heading 57° east of north with a gimbal tracking the car: azimuth and elevation vary."""
    sc = relalt.sim.scenario("uav", frames=12, seed=3)
    sc.trajectory.yaw = 1.0
    return relalt.sim.Simulator(sc)


def _write(tmp_path, name, data):
    p = tmp_path / name
    p.write_bytes(data)
    return str(p)


def _csv_path(tmp_path, f, gimbal=True, euler=False):
    p = tmp_path / "same.csv"
    lw.write_telemetry_csv(p, f, euler=euler, gimbal=gimbal)
    return cli.read_telemetry_csv(str(p))


def _camera(q, az, el):
    """C_cv per row, by relalt's own builders."""
    return np.array([relalt.camera_from_gimbal() @ relalt.gimbal_from_body(a, e) @ relalt.body_from_ned_quaternion(*qi)
                     for qi, a, e in zip(q, az, el)])


def assert_same_telemetry(tel, cols, atol=1e-9):
    """A reader's Telemetry and the CSV reader's columns: the same samples, the same numbers."""
    assert np.allclose(tel.t, cols["t"], rtol=0, atol=atol)
    assert np.allclose(C.dcm_from_quat(tel.quaternion), C.dcm_from_quat(cols["quaternion"]), atol=atol)
    assert np.allclose(tel.azimuth, cols["azimuth"], atol=atol)
    assert np.allclose(tel.elevation, cols["elevation"], atol=atol)
    assert np.allclose(tel.position_ned, np.stack([cols["north"], cols["east"], cols["down"]], 1), rtol=0, atol=atol)
    assert np.allclose(tel.altitude, cols["altitude"], rtol=0, atol=atol)


# ---- ULog -----------------------------------------------------------------------------------------

def test_pyulog_reads_the_ulog_writer_back(tmp_path, moving):
    pyulog = pytest.importorskip("pyulog")
    f = lw.as_float32(lw.flight(moving))
    path = _write(tmp_path, "f.ulg", lw.ulog_of(f, gimbal="earth"))
    u = pyulog.ULog(path)
    assert not u.file_corruption
    d = u.get_dataset("vehicle_attitude").data
    assert np.array_equal(d["timestamp_sample"], f.t_us)
    for i in range(4):
        assert np.array_equal(d[f"q[{i}]"].astype(float), f.quaternion[:, i])
    p = u.get_dataset("vehicle_local_position").data
    assert np.array_equal(np.stack([p["x"], p["y"], p["z"]], 1).astype(float), f.position)
    assert u.get_dataset("gimbal_device_attitude_status").data["device_flags"][0] == 64
    assert np.array_equal(u.get_dataset("camera_capture").data["timestamp"], f.capture_us)
    # pyulog's own writer writes the same log again.
    u.write_ulog(str(tmp_path / "again.ulg"))
    assert pyulog.ULog(str(tmp_path / "again.ulg")) == u


def test_ulog_gives_the_csv_paths_telemetry(tmp_path, moving):
    f = lw.as_float32(lw.flight(moving))
    tel = relalt.logs.read(_write(tmp_path, "f.ulg", lw.ulog_of(f)))
    cols = _csv_path(tmp_path, f)
    assert_same_telemetry(tel, cols)
    assert tel.format == "ulog" and len(tel) == len(moving.telemetry_table())
    # Microseconds since boot → seconds on the same clock as the simulation (+ BOOT).
    sim_t = np.asarray(moving.telemetry_table().stamp) + lw.BOOT
    assert np.allclose(tel.t, sim_t, rtol=0, atol=1e-6)
    assert np.allclose(tel.triggers, [moving.capture_time(k) + lw.BOOT for k in range(len(moving))], rtol=0, atol=1e-6)
    # No gimbal topic: the fixed mount (nadir by default).
    assert np.all(tel.azimuth == 0) and np.all(tel.elevation == math.pi / 2)
    assert any("fixed mount" in n for n in tel.notes)


def test_ulog_uses_the_sample_time_not_the_publication_time(tmp_path, moving):
    f = lw.as_float32(lw.flight(moving))
    tel = relalt.logs.read(_write(tmp_path, "f.ulg", lw.ulog_of(f, publish_delay_us=3000)))
    assert np.allclose(tel.t, f.t, rtol=0, atol=1e-9)  # timestamp_sample, not timestamp (3 ms later)


def test_ulog_positions_not_valid_are_not_used(tmp_path, moving):
    f = lw.as_float32(lw.flight(moving))
    bad = np.zeros(len(f.t_us), dtype=bool)
    bad[60:80] = True  # 0.2 s of xy_valid = false, with nonsense values in them
    g = lw.Flight(f.t_us, f.quaternion, f.euler, f.azimuth, f.elevation, f.position.copy(), f.altitude, f.capture_us)
    g.position[bad] += 1000.0
    tel = relalt.logs.read(_write(tmp_path, "f.ulg", lw.ulog_of(g, invalid=bad)))
    assert len(tel) == len(f.t_us)  # bridged: the valid samples around are 0.21 s apart (< 0.5 s)
    assert np.max(np.abs(tel.position_ned - f.position)) < 0.05  # interpolated, not the nonsense
    assert any("20 vehicle_local_position sample(s) not xy_valid/z_valid dropped" in n for n in tel.notes)


@pytest.mark.parametrize("frame", ["earth", "vehicle"])
def test_ulog_gimbal_in_either_frame_gives_the_camera_attitude(tmp_path, uav, frame):
    f = lw.as_float32(lw.flight(uav))
    path = _write(tmp_path, "f.ulg", lw.ulog_of(f, gimbal=frame))
    tel = relalt.logs.read(path)
    want = _camera(f.quaternion, f.azimuth, f.elevation)
    got = _camera(tel.quaternion, tel.azimuth, tel.elevation)
    assert np.max(np.abs(got - want)) < 2e-6  # float32 quaternions
    assert np.allclose(tel.azimuth, f.azimuth, atol=2e-6) and np.allclose(tel.elevation, f.elevation, atol=2e-6)
    assert any(f"{frame} frame" in n for n in tel.notes)
    # The trap: the same quaternions taken in the other frame are off by the vehicle's heading.
    wrong = relalt.logs.read(path, gimbal="vehicle" if frame == "earth" else "earth")
    off = _camera(wrong.quaternion, wrong.azimuth, wrong.elevation)
    assert np.max(np.abs(off - want)) > 0.5


def test_ulog_gimbal_fixed_ignores_the_log(tmp_path, uav):
    f = lw.as_float32(lw.flight(uav))
    tel = relalt.logs.read(_write(tmp_path, "f.ulg", lw.ulog_of(f, gimbal="earth")), gimbal="fixed",
                           mount=(0.1, 1.2))
    assert np.all(tel.azimuth == 0.1) and np.all(tel.elevation == 1.2)
    assert np.allclose(C.dcm_from_quat(tel.quaternion), C.dcm_from_quat(f.quaternion), atol=1e-12)


def test_ulog_a_3_axis_gimbal_roll_is_folded_and_reported(tmp_path, uav):
    f = lw.as_float32(lw.flight(uav))
    w = lw.ULogWriter(int(f.t_us[0]) - 1000)
    roll = 0.1 * np.sin(np.arange(len(f.t_us)) / 10)  # the gimbal's roll about its optical axis
    qg = lw.quat_mul(f.gimbal_quaternion(), lw.quat_from_euler(roll, 0 * roll, 0 * roll))
    for i, ts in enumerate(f.t_us):
        w.write("vehicle_attitude", int(ts), int(ts), f.quaternion[i], [0.0] * 4, 0)
        w.write("vehicle_local_position", int(ts), int(ts), *f.position[i], 0.0, True, True)
        w.write("gimbal_device_attitude_status", int(ts), 64, qg[i], 0.0, 1)
    tel = relalt.logs.read(_write(tmp_path, "f.ulg", w.bytes()))
    want = np.array([relalt.camera_from_gimbal() @ C.dcm_from_quat(q).T for q in lw.f32(qg)])
    assert np.max(np.abs(_camera(tel.quaternion, tel.azimuth, tel.elevation) - want)) < 2e-6
    assert any("not a pure pan-tilt" in n for n in tel.notes)
    assert tel.altitude is None  # no vehicle_global_position, no vehicle_air_data


def test_ulog_altitude_from_the_air_data_when_no_global_position(tmp_path, moving):
    f = lw.as_float32(lw.flight(moving))
    w = lw.ULogWriter(int(f.t_us[0]) - 1000)
    for i, ts in enumerate(f.t_us):
        w.write("vehicle_attitude", int(ts), int(ts), f.quaternion[i], [0.0] * 4, 0)
        w.write("vehicle_local_position", int(ts), int(ts), *f.position[i], 0.0, True, True)
        w.write("vehicle_air_data", int(ts), int(ts), f.altitude[i])
        w.write("camera_trigger", int(ts) + 3, 0, i, True)
    tel = relalt.logs.read(_write(tmp_path, "f.ulg", w.bytes()))
    assert np.array_equal(tel.altitude, f.altitude)
    assert np.allclose(tel.triggers, f.t + 3e-6, rtol=0, atol=1e-9)  # camera_trigger without camera_capture
    # NED down and the altitude up are the two signs of one height: altitude + down is constant.
    assert np.std(tel.altitude + tel.position_ned[:, 2]) < 0.01 < np.std(tel.position_ned[:, 2])


def test_ulog_without_attitude(tmp_path, moving):
    f = lw.as_float32(lw.flight(moving))
    w = lw.ULogWriter(0)
    for i, ts in enumerate(f.t_us):
        w.write("vehicle_local_position", int(ts), int(ts), *f.position[i], 0.0, True, True)
    with pytest.raises(LogError, match="no attitude: the log has no vehicle_attitude topic"):
        relalt.logs.read(_write(tmp_path, "f.ulg", w.bytes()))


# ---- DataFlash ------------------------------------------------------------------------------------

def test_dataflash_gives_the_csv_paths_telemetry(tmp_path, moving):
    f = lw.flight(moving)
    data, held = lw.dataflash_of(f)
    tel = relalt.logs.read(_write(tmp_path, "f.bin", data))
    held.azimuth, held.elevation = np.zeros(len(f.t_us)), np.full(len(f.t_us), math.pi / 2)  # the default mount
    assert_same_telemetry(tel, _csv_path(tmp_path, held, euler=True))
    # Degrees in the log, radians here: within the log's 0.01° of the simulator's radians.
    e = C.euler_from_quaternion(tel.quaternion)
    dyaw = np.angle(np.exp(1j * (e[:, 2] - f.euler[:, 2])))
    assert np.max(np.abs(e[:, :2] - f.euler[:, :2])) < 0.006 * math.pi / 180 and np.max(np.abs(dyaw)) < 1e-4
    assert np.allclose(tel.triggers, f.capture_us / 1e6, rtol=0, atol=1e-9)
    assert tel.notes[-1] == "capture times: CAM (12)"


def test_dataflash_mount_and_trig(tmp_path, uav):
    f = lw.flight(uav)
    data, held = lw.dataflash_of(f, mount=True, triggers="TRIG")
    tel = relalt.logs.read(_write(tmp_path, "f.bin", data))
    want = _camera(held.quaternion, f.azimuth, f.elevation)
    assert np.max(np.abs(_camera(tel.quaternion, tel.azimuth, tel.elevation) - want)) < 2e-6  # float32 degrees
    assert any("MNT.Roll/Pitch/YawE" in n for n in tel.notes) and tel.notes[-1] == "capture times: TRIG (12)"
    # YawB (relative to the vehicle's heading) gives the same camera.
    yb = relalt.logs.read(str(tmp_path / "f.bin"), gimbal="vehicle")
    assert np.max(np.abs(_camera(yb.quaternion, yb.azimuth, yb.elevation) - want)) < 2e-5


def test_dataflash_without_attitude(tmp_path):
    w = lw.DataFlashWriter()
    for i in range(10):
        w.write("XKF1", 1000 * i, 0, 0, 0, 0, 0.0, 0.0, 0.0, 0.0, 1.0, 2.0, -3.0, 0, 0, 0, 0)
    with pytest.raises(LogError, match="no attitude: the log has no ATT message"):
        relalt.logs.read(_write(tmp_path, "f.bin", w.bytes()))


# ---- tlog -----------------------------------------------------------------------------------------

def test_tlog_gives_the_csv_paths_telemetry(tmp_path, moving):
    f = lw.as_float32(lw.flight(moving, tick_us=1000))
    f.altitude = np.round(f.altitude * 1000) / 1000  # GLOBAL_POSITION_INT: millimetres
    tel = relalt.logs.read(_write(tmp_path, "f.tlog", lw.tlog_of(f, intruder=True)))
    # f32 Euler → quaternion here and in the reader: the same doubles.
    assert_same_telemetry(tel, _csv_path(tmp_path, f, gimbal=False, euler=True))
    # The autopilot's clock (time_boot_ms), not the ground station's receive time (UNIX, 20 ms later).
    assert np.allclose(tel.t, f.t, rtol=0, atol=1e-9)
    assert "vehicle: MAVLink system 1" in tel.notes  # the other system's ATTITUDE is not mixed in
    assert np.allclose(tel.triggers, f.capture_us / 1e6, rtol=0, atol=1e-9)


@pytest.mark.parametrize("frame", ["earth", "vehicle"])
def test_tlog_gimbal_and_unix_trigger_times(tmp_path, uav, frame):
    f = lw.as_float32(lw.flight(uav, tick_us=1000))
    tel = relalt.logs.read(_write(tmp_path, "f.tlog", lw.tlog_of(f, gimbal=frame, unix_triggers=True)))
    want = _camera(f.quaternion, f.azimuth, f.elevation)
    assert np.max(np.abs(_camera(tel.quaternion, tel.azimuth, tel.elevation) - want)) < 2e-6
    # CAMERA_TRIGGER.time_usec in UNIX time, mapped through SYSTEM_TIME onto time_boot_ms.
    assert np.allclose(tel.triggers, f.capture_us / 1e6, rtol=0, atol=1e-6)
    assert any("UNIX time" in n for n in tel.notes)


def test_tlog_unix_trigger_times_need_system_time(tmp_path, moving):
    f = lw.as_float32(lw.flight(moving, tick_us=1000))
    w = lw.TlogWriter()
    for i, ts in enumerate(f.t_us):
        w.write(int(ts), w.mav.attitude_encode(int(ts // 1000), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
        w.write(int(ts), w.mav.local_position_ned_encode(int(ts // 1000), 0.0, 0.0, -1.0, 0.0, 0.0, 0.0))
    w.write(int(f.t_us[5]), w.mav.camera_trigger_encode(1_700_000_000_000_000, 0), component=100)
    with pytest.raises(LogError, match="UNIX time and no SYSTEM_TIME"):
        relalt.logs.read(_write(tmp_path, "f.tlog", w.bytes()))


# ---- bad input ------------------------------------------------------------------------------------

# A log cut short or damaged mid-file is read up to the cut / past the damage:
# tests/python/test_logs_variants.py, with the formats' own readers as the oracle.


@pytest.mark.parametrize("ext", [".ulg", ".bin", ".tlog"])
def test_not_a_log(tmp_path, ext):
    with pytest.raises(LogError, match="not a|corrupted"):
        relalt.logs.read(_write(tmp_path, "f" + ext, b"hello world " * 100))


def test_unknown_extension_and_missing_file(tmp_path):
    with pytest.raises(LogError, match=r"unknown telemetry file extension '\.txt'"):
        relalt.logs.read(str(tmp_path / "f.txt"))
    with pytest.raises(LogError, match="not found"):
        relalt.logs.read(str(tmp_path / "nope.ulg"))
    assert relalt.logs.format_of("x.TXT", "tlog") == "tlog"
    with pytest.raises(ValueError, match="gimbal"):
        relalt.logs.read(str(tmp_path / "nope.ulg"), gimbal="up")


@pytest.mark.parametrize("ext", [".ulg", ".bin", ".tlog"])
def test_positions_are_ned_not_enu(tmp_path, moving, ext):
    """x north, y east, z down in every format: an ENU reading (east, north, up) of this flight,
    whose north and east excursions differ, would be off by centimetres."""
    f = lw.flight(moving, tick_us=1000 if ext == ".tlog" else 1)
    data = {".ulg": lambda: lw.ulog_of(lw.as_float32(f)), ".bin": lambda: lw.dataflash_of(f)[0],
            ".tlog": lambda: lw.tlog_of(lw.as_float32(f))}[ext]()
    tel = relalt.logs.read(_write(tmp_path, "f" + ext, data))
    ned = f.position
    enu = np.stack([ned[:, 1], ned[:, 0], -ned[:, 2]], axis=1)
    assert np.max(np.abs(tel.position_ned - ned)) < 1e-6
    assert np.max(np.abs(tel.position_ned - enu)) > 0.05
    assert np.all(tel.position_ned[:, 2] < 0)  # above the NED origin: down is negative
    # The altitude is up: it rises as down falls (camera_altitude = origin altitude - down).
    assert np.max(np.abs(tel.altitude + tel.position_ned[:, 2] - (f.altitude + ned[:, 2]))) < 2e-3
