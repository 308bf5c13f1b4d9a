"""relalt.TelemetryBuffer: interpolation against a constant-rate yaw, latency, the stale / gap /
ordering statuses, the ring buffer, argument errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

import relalt

DEG = math.pi / 180


def constant_rate(omega=0.8, roll=10 * DEG, pitch=-5 * DEG, dt=0.1, n=30, **kw):
    b = relalt.TelemetryBuffer(64, **kw)
    for k in range(n):
        t = k * dt
        b.push(t, euler=(roll, pitch, omega * t), azimuth=0.1 * t, elevation=60 * DEG + 0.2 * t,
               position_ned=(3 * t, -t, -50 + 0.5 * t), altitude=500 + 2 * t)
    return b


def test_constant_rate_yaw_is_exact():
    b = constant_rate()
    for t in (0.0, 0.05, 0.137, 1.2345, 2.9):
        s = b.at(t)
        assert s.ok and s.status == relalt.Status.ok
        np.testing.assert_allclose(s.euler, [10 * DEG, -5 * DEG, 0.8 * t], atol=1e-12)
        np.testing.assert_allclose(s.position_ned, [3 * t, -t, -50 + 0.5 * t], atol=1e-12)
        assert s.azimuth == pytest.approx(0.1 * t, abs=1e-14)
        assert s.altitude == pytest.approx(500 + 2 * t, abs=1e-12)
        np.testing.assert_allclose(s.C_cv(), relalt.camera_from_ned(10 * DEG, -5 * DEG, 0.8 * t, 0.1 * t,
                                                                   60 * DEG + 0.2 * t), atol=1e-12)
        np.testing.assert_allclose(s.C_bv, relalt.body_from_ned_quaternion(*s.quaternion), atol=1e-14)
    assert b.at(1.05).euler[2] == pytest.approx(0.84, abs=1e-12)  # halfway between 0.80 and 0.88 rad


def test_latency_and_quaternion_input():
    b = constant_rate(omega=0.5, roll=0, pitch=0, n=20, latency=0.12)
    s = b.at_frame(1.0)
    assert s.t == pytest.approx(0.88) and s.euler[2] == pytest.approx(0.44, abs=1e-12)
    b.latency = 0.0
    assert b.at_frame(1.0).euler[2] == pytest.approx(0.5, abs=1e-12)
    # Quaternion samples (PX4 order w, x, y, z), un-normalized and sign-flipped: same attitude.
    q = relalt.TelemetryBuffer(4)
    q.push(0.0, quaternion=2 * relalt.quaternion_from_euler(0, 0, 170 * DEG))
    q.push(0.25, quaternion=-relalt.quaternion_from_euler(0, 0, -170 * DEG))
    assert abs(q.at(0.125).euler[2]) == pytest.approx(math.pi, abs=1e-12)  # the short way, through 180°
    np.testing.assert_allclose(np.linalg.norm(q.at(0.1).quaternion), 1.0)


def test_statuses():
    b = relalt.TelemetryBuffer(16, max_gap=0.5)
    assert b.at(0.0).status == relalt.Status.stale_telemetry and len(b) == 0
    b.push(0.0, euler=(0, 0, 0))
    b.push(0.1, euler=(0, 0, 0))
    b.push(1.0, euler=(0, 0, 0))
    with pytest.raises(ValueError, match="t must be later"):
        b.push(1.0, euler=(0, 0, 1))
    with pytest.raises(ValueError, match="t must be later"):
        b.push(0.5, euler=(0, 0, 1))
    assert len(b) == 3 and b.newest_time == 1.0
    assert b.at(0.05).ok and b.at(1.0).ok
    g = b.at(0.5)
    assert g.status == relalt.Status.telemetry_gap and not g.ok and np.isnan(g.position_ned).all()
    assert b.at(-0.01).status == relalt.Status.stale_telemetry
    assert b.at(1.01).status == relalt.Status.stale_telemetry
    assert math.isnan(b.at(0.05).altitude)
    b.max_gap = 1.0
    assert b.at(0.5).ok


def test_ring_buffer():
    b = relalt.TelemetryBuffer(4)
    for k in range(10):
        b.push(0.1 * k, euler=(0, 0, 0), position_ned=(k, 0, 0))
    assert len(b) == 4 and b.capacity == 4
    assert b.oldest_time == pytest.approx(0.6) and b.newest_time == pytest.approx(0.9)
    assert b.at(0.55).status == relalt.Status.stale_telemetry
    assert b.at(0.75).position_ned[0] == pytest.approx(7.5)
    b.clear()
    assert len(b) == 0 and math.isnan(b.oldest_time)


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        (dict(), ValueError, "exactly one of quaternion"),
        (dict(euler=(0, 0, 0), quaternion=(1, 0, 0, 0)), ValueError, "exactly one of quaternion"),
        (dict(quaternion=(0, 0, 0, 0)), ValueError, "quaternion"),
        (dict(quaternion=(1, 0, 0)), ValueError, "quaternion"),
        (dict(euler=(0, 0)), ValueError, "euler"),
        (dict(euler=(0, 0, float("nan"))), ValueError, "euler"),
        (dict(euler=(0, 0, 0), position_ned=(0, 0)), ValueError, "position_ned"),
        (dict(euler=(0, 0, 0), azimuth="x"), TypeError, "azimuth"),
        (dict(euler=(0, 0, 0), altitude=float("inf")), ValueError, "altitude"),
    ],
)
def test_bad_push_arguments(kwargs, exc, match):
    b = relalt.TelemetryBuffer(4)
    with pytest.raises(exc, match=match):
        b.push(0.0, **kwargs)
    assert len(b) == 0


def test_bad_buffer_arguments():
    with pytest.raises(ValueError, match="capacity"):
        relalt.TelemetryBuffer(1)
    with pytest.raises(TypeError, match="capacity"):
        relalt.TelemetryBuffer(4.5)
    with pytest.raises(ValueError, match="max_gap"):
        relalt.TelemetryBuffer(4, max_gap=0)
    with pytest.raises(ValueError, match="latency"):
        relalt.TelemetryBuffer(4, latency=float("nan"))
    b = relalt.TelemetryBuffer(4)
    with pytest.raises(ValueError, match="max_gap"):
        b.max_gap = -1
    with pytest.raises(TypeError, match="frame_time"):
        b.at_frame(None)
    with pytest.raises(ValueError, match="t must be finite"):
        b.push(float("nan"), euler=(0, 0, 0))
    with pytest.raises(ValueError, match="mount"):
        constant_rate(n=2).at(0.05).C_cv("nope")
