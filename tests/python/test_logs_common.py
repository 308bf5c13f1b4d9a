"""relalt.logs.common: the vectorized rotations against relalt's C++ (frames.hpp, telemetry.hpp),
resampling against TelemetryBuffer's interpolation, the gimbal's pan-tilt decomposition, the
gimbal frame flags, the CSV writer against the CSV reader, and the optional extra."""

import math
import os
import subprocess
import sys

import numpy as np
import pytest

import relalt
from relalt import cli
from relalt.logs import common as C


def _angles(rng, n):
    a = np.stack([rng.uniform(-math.pi, math.pi, n), rng.uniform(-math.pi / 2, math.pi / 2, n),
                  rng.uniform(-math.pi, math.pi, n)], axis=1)
    a[:4, 1] = [math.pi / 2, -math.pi / 2, math.pi / 2, 0.0]  # the singular pitches
    return a


def test_quaternions_match_the_core(rng):
    a = _angles(rng, 200)
    q = C.quat_from_euler(*a.T)
    for i in range(len(a)):
        assert np.allclose(q[i], relalt.quaternion_from_euler(*a[i]), atol=1e-15)
        R = relalt.body_from_ned_quaternion(*q[i]).T  # C_vb
        assert np.allclose(C.dcm_from_quat(q[i]), R, atol=1e-14)
    back = C.quat_from_dcm(C.dcm_from_quat(q))
    assert np.allclose(back, C.normalized(q), atol=1e-14)
    # Round trip through Euler angles: the same rotation (the angles differ at pitch ±90°).
    q2 = C.quat_from_euler(*C.euler_from_quaternion(q).T)
    assert np.allclose(C.dcm_from_quat(q2), C.dcm_from_quat(q), atol=1e-14)
    assert np.allclose(C.euler_from_quaternion(q)[4:], _core_euler(q[4:]), atol=1e-12)


def _core_euler(q):
    """TelemetryState.euler (C++ euler_from_body_from_ned) of each quaternion."""
    out = []
    for qi in q:
        b = relalt.TelemetryBuffer(2)
        b.push(0.0, quaternion=qi)
        b.push(1.0, quaternion=qi)
        out.append(b.at(0.0).euler)
    return np.array(out)


def test_quaternion_from_dcm_at_180_degrees():
    for axis in np.eye(3):
        R = 2 * np.outer(axis, axis) - np.eye(3)  # a half turn about the axis
        q = C.quat_from_dcm(R)
        assert np.allclose(C.dcm_from_quat(q), R, atol=1e-15)


def test_gimbal_from_body_matches_the_core(rng):
    az, el = rng.uniform(-math.pi, math.pi, 50), rng.uniform(-0.2, math.pi / 2, 50)
    G = C.gimbal_from_body(az, el)
    for i in range(50):
        assert np.allclose(G[i], relalt.gimbal_from_body(az[i], el[i]), atol=1e-15)


def _q_bg(az, el):
    """The gimbal's attitude in the body: C_gb(az, el) is body_from_ned(0, -el, az)."""
    return C.quat_from_euler(0 * az, -el, az)


def test_pan_tilt_recovers_azimuth_elevation_and_the_body(rng):
    a = _angles(rng, 100)
    q_vb = C.quat_from_euler(*a.T)
    az = rng.uniform(-math.pi, math.pi, 100)
    el = rng.uniform(-0.3, 2.5, 100)  # up to 53° past nadir, looking back
    el[:10] = math.pi / 2  # straight down: the optical axis' azimuth is undefined, the gimbal's is not
    q_vg = C.quat_mul(q_vb, _q_bg(az, el))
    q2, az2, el2, folded = C.pan_tilt(q_vb, q_vg)
    assert np.allclose(C.dcm_from_quat(q2), C.dcm_from_quat(q_vb), atol=1e-12)
    assert np.allclose(np.angle(np.exp(1j * (az2 - az))), 0, atol=1e-7)
    assert np.allclose(el2, el, atol=1e-7)
    assert np.all(folded < 1e-7)


def test_pan_tilt_folds_a_gimbal_roll_and_keeps_the_camera_exact(rng):
    a = _angles(rng, 50)
    q_vb = C.quat_from_euler(*a.T)
    az, el, roll = rng.uniform(-1, 1, 50), rng.uniform(0.3, 1.5, 50), rng.uniform(-0.2, 0.2, 50)
    # A 3-axis gimbal: a roll about the optical axis after pan and tilt.
    q_vg = C.quat_mul(C.quat_mul(q_vb, _q_bg(az, el)), C.quat_from_euler(roll, 0 * roll, 0 * roll))
    q2, az2, el2, folded = C.pan_tilt(q_vb, q_vg)
    for i in range(50):
        C_cv = relalt.camera_from_gimbal() @ relalt.gimbal_from_body(az2[i], el2[i]) @ relalt.body_from_ned_quaternion(*q2[i])
        want = relalt.camera_from_gimbal() @ C.dcm_from_quat(q_vg[i]).T
        assert np.allclose(C_cv, want, atol=1e-12)
    assert np.all(folded[np.abs(roll) > 1e-3] > 1e-4)  # what relalt.logs reports as not a pan-tilt


def test_resampling_matches_the_telemetry_buffer(rng):
    t = np.cumsum(rng.uniform(0.01, 0.03, 40))
    q = C.quat_from_euler(*(_angles(rng, 40) * 0.1 + np.array([0, 0, 1.0])).T)
    p = rng.normal(size=(40, 3))
    b = relalt.TelemetryBuffer(64)
    for i in range(40):
        b.push(t[i], quaternion=q[i], position_ned=p[i])
    tq = np.sort(rng.uniform(t[0], t[-1], 100))
    qs, ok = C.resample_slerp(t, q, tq)
    ps, ok2 = C.resample_linear(t, p, tq)
    assert ok.all() and ok2.all()
    for i, tt in enumerate(tq):
        s = b.at(tt)
        assert np.allclose(C.dcm_from_quat(qs[i]), C.dcm_from_quat(s.quaternion), atol=1e-12)
        assert np.allclose(ps[i], s.position_ned, atol=1e-12)
    # At a sample's own time the value is the sample's; outside or across a gap: not covered.
    assert np.array_equal(C.resample_linear(t, p, t[5:6])[0], p[5:6])
    _, ok = C.resample_linear(np.array([0.0, 0.1, 2.0, 2.1]), np.zeros(4), np.array([-0.1, 0.05, 1.0, 2.0, 2.2]))
    assert ok.tolist() == [False, True, False, True, False]


def test_gimbal_frame_flags():
    # YAW_IN_VEHICLE_FRAME (32), YAW_IN_EARTH_FRAME (64); neither: YAW_LOCK (16) means earth.
    flags = [32, 64, 32 | 16, 64 | 16, 16, 0, 4 | 8]
    assert C.gimbal_vehicle_frame(flags).tolist() == [True, False, True, False, False, True, True]
    assert C.gimbal_vehicle_frame(flags, "earth").tolist() == [False] * 7
    assert C.gimbal_vehicle_frame(flags, "vehicle").tolist() == [True] * 7


def test_usable_samples():
    t = np.array([0.0, 1.0, 1.0, 0.5, 2.0, 3.0])
    v = np.array([1.0, 1.0, 1.0, 1.0, np.nan, 1.0])
    assert C.usable(t, v).tolist() == [True, True, False, False, False, True]


def _telemetry(rng, n=30, altitude=True):
    q = C.normalized(C.quat_from_euler(*_angles(rng, n).T))
    alt = rng.uniform(100, 120, n) if altitude else None
    if altitude:
        alt[3] = np.nan
    return C.Telemetry(t=100.0 + np.cumsum(rng.uniform(0.001, 0.02, n)), quaternion=q,
                       azimuth=rng.uniform(-3, 3, n), elevation=rng.uniform(0, 1.6, n),
                       position_ned=rng.normal(scale=50, size=(n, 3)), altitude=alt, format="ulog")


@pytest.mark.parametrize("euler", [False, True])
def test_csv_writer_is_what_the_csv_reader_reads(tmp_path, rng, euler):
    tel = _telemetry(rng)
    path = str(tmp_path / "tel.csv")
    C.write_csv(path, tel, euler=euler)
    back = cli.read_telemetry_csv(path)
    assert np.array_equal(back["t"], tel.t)
    assert np.allclose(C.dcm_from_quat(back["quaternion"]), C.dcm_from_quat(tel.quaternion), atol=1e-12 if euler else 1e-15)
    for k in ("azimuth", "elevation"):
        assert np.array_equal(back[k], getattr(tel, k))
    assert np.array_equal(np.stack([back["north"], back["east"], back["down"]], 1), tel.position_ned)
    assert np.array_equal(back["altitude"], tel.altitude, equal_nan=True) and np.isnan(back["altitude"][3])
    assert os.listdir(tmp_path) == ["tel.csv"]  # no temporary file left


def test_csv_writer_leaves_nothing_on_failure(tmp_path, rng):
    tel = _telemetry(rng)
    tel.t = np.array(list(tel.t[:10]) + ["not a number"] + list(tel.t[11:]), dtype=object)  # fails at row 10
    with pytest.raises(TypeError):
        C.write_csv(str(tmp_path / "tel.csv"), tel)
    assert os.listdir(tmp_path) == []


def test_a_missing_reader_package_names_the_extra(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "pyulog", None)  # import pyulog now raises ImportError
    (tmp_path / "f.ulg").write_bytes(b"ULog")
    with pytest.raises(ImportError, match=r"relalt\[logs\]"):
        relalt.logs.read(str(tmp_path / "f.ulg"))


def test_the_csv_path_needs_neither_reader(tmp_path, rng):
    tel = _telemetry(rng, altitude=False)
    C.write_csv(str(tmp_path / "tel.csv"), tel)
    code = ("import sys; sys.modules['pyulog'] = None; sys.modules['pymavlink'] = None\n"
            "from relalt import cli\n"
            f"c = cli.read_telemetry_csv({str(tmp_path / 'tel.csv')!r}); print(len(c['t']))\n"
            "assert 'pyulog' not in sys.modules or sys.modules['pyulog'] is None\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == str(len(tel))
