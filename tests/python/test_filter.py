"""relalt.TargetFilter: a simulated 1 m/s target with fixes noised per the uncertainty model
(filter vs frame-to-frame differencing, a rejected 20σ jump, convergence after the stop); the
batch run(); gating, timeout, ground elevation; argument errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

import relalt

DEG = math.pi / 180
K = relalt.Intrinsics(1000, 1000, 960, 540)
ANGLE_SIGMAS = np.array([0.2, 0.2, 0.5, 0.1, 0.1]) * DEG


def expm(w):
    a = np.linalg.norm(w)
    if a == 0:
        return np.eye(3)
    k = np.asarray(w) / a
    S = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(a) * S + (1 - math.cos(a)) * S @ S


class Flight:
    """A 4 m target moving north-east at 1 m/s until t_stop, then parked; a camera 50 m up orbiting
    it at 30 m, pointing a gimbal at it. fix() returns a noisy estimate with its covariance."""

    dt, t_stop, t_end, length = 0.1, 60.0, 150.0, 4.0
    v = np.array([math.cos(0.5), math.sin(0.5), 0.0])

    def target(self, t):
        return np.array([5.0, -3.0, 0.0]) + self.v * min(t, self.t_stop)

    def velocity(self, t):
        return self.v if t < self.t_stop else np.zeros(3)

    def fix(self, t, rng):
        c = self.target(t)
        p_c = c + [30 * math.cos(0.05 * t), 30 * math.sin(0.05 * t), -50]
        roll, pitch = 3 * DEG * math.sin(0.7 * t), -4 * DEG + 2 * DEG * math.cos(0.3 * t)
        r = c - p_c
        yaw = math.atan2(r[1], r[0]) + 0.2
        r_b = relalt.body_from_ned(roll, pitch, yaw) @ r
        az, el = math.atan2(r_b[1], r_b[0]), math.atan2(r_b[2], math.hypot(r_b[0], r_b[1]))
        C = relalt.camera_from_ned(roll, pitch, yaw, az, el)
        d = np.array([math.cos(1 + 0.01 * t), math.sin(1 + 0.01 * t), 0])
        px = np.array([K.project(C @ (c + 2 * d - p_c)), K.project(C @ (c - 2 * d - p_c))])
        angles = (roll, pitch, yaw, az, el)
        att = relalt.attitude_cov_from_angles(angles, ANGLE_SIGMAS)
        cam = np.diag([0.09, 0.09, 0.25])
        g = rng.standard_normal(11)
        return relalt.estimate(
            px + g[:4].reshape(2, 2), K, C @ expm(np.linalg.cholesky(att) @ g[4:7]), self.length + 0.04 * g[7],
            camera_ned=p_c + np.linalg.cholesky(cam) @ g[8:11],
            pixel_sigma=1.0, angle_sigmas=ANGLE_SIGMAS, angles=angles, length_sigma=0.04, camera_cov=cam)


def test_filter_beats_differencing_rejects_a_jump_and_stops():
    f = Flight()
    rng = np.random.default_rng(6101)
    kf = relalt.TargetFilter()
    se_kf = se_diff = 0.0
    n = 0
    prev = None
    late = []
    for k in range(int(f.t_end / f.dt) + 1):
        t = k * f.dt
        e = f.fix(t, rng)
        if k == 300:
            w, V = np.linalg.eigh(e.centroid_cov)
            jump = 20 * math.sqrt(w[-1]) * V[:, -1]
            # The state after the rejection is the constant-velocity prediction, nothing more.
            before_state, before_time = kf.state, kf.time
            u = kf.update(t, e.centroid_ned + jump, e.centroid_cov)
            print(f"[filter/py] injected 20-sigma jump: NIS = {u.nis:.1f}, status {u.status.name}")
            assert u.status == relalt.Status.rejected_outlier and not u.accepted and u.nis > 11.345
            dt = t - before_time
            np.testing.assert_allclose(kf.position, before_state[:3] + dt * before_state[3:], rtol=0, atol=1e-12)
            np.testing.assert_array_equal(kf.velocity, before_state[3:])
            prev = None
            continue
        u = kf.update(t, e)
        assert u.status in (relalt.Status.ok, relalt.Status.rejected_outlier)
        if 5 <= t < f.t_stop and prev is not None:
            se_kf += np.sum((kf.velocity - f.velocity(t)) ** 2)
            se_diff += np.sum(((e.centroid_ned - prev) / f.dt - f.velocity(t)) ** 2)
            n += 1
        if t >= 120:
            late.append(kf.velocity)
        prev = e.centroid_ned
    rms_kf, rms_diff = math.sqrt(se_kf / n), math.sqrt(se_diff / n)
    late = np.array(late)
    print(f"[filter/py] velocity RMS error while moving: filter {rms_kf:.3f} m/s, differencing {rms_diff:.3f} m/s, "
          f"improvement x{rms_diff / rms_kf:.1f}; last 30 s parked: |mean v| {np.linalg.norm(late.mean(0)):.3f} m/s")
    assert rms_diff / rms_kf > 5
    assert np.linalg.norm(late.mean(0)) < 0.1
    assert math.sqrt((late**2).sum(1).mean()) < 0.3


def test_run_equals_single_updates(rng):
    n = 200
    t = np.cumsum(rng.uniform(0.05, 0.15, n))
    z = np.cumsum(rng.normal(0, 0.3, (n, 3)), axis=0)
    A = rng.normal(0, 0.3, (n, 3, 3))
    R = A @ A.transpose(0, 2, 1) + 0.05 * np.eye(3)
    z[50] += 100  # an outlier
    a = relalt.TargetFilter(accel_psd=0.5)
    out = a.run(t, z, R)
    b = relalt.TargetFilter(accel_psd=0.5)
    for i in range(n):
        u = b.update(t[i], z[i], R[i])
        assert out["status"][i] == int(u.status)
        assert out["accepted"][i] == u.accepted
        np.testing.assert_array_equal(out["position_ned"][i], b.position)
        np.testing.assert_array_equal(out["velocity_cov"][i], b.velocity_cov)
    assert out["status"][50] == relalt.Status.rejected_outlier
    np.testing.assert_array_equal(a.state, b.state)
    # A bad row in run() does not raise: its status says why, its outputs are NaN.
    c = relalt.TargetFilter()
    R2 = R[:3].copy()
    R2[1] = -np.eye(3)
    o = c.run(t[:3], z[:3], R2)
    assert list(o["status"]) == [0, int(relalt.Status.bad_covariance), 0]
    assert np.isnan(o["position_ned"][1]).all()


def test_two_fixes_at_one_instant_average():
    kf = relalt.TargetFilter()
    R = np.diag([1.0, 4.0, 9.0])
    assert kf.update(10.0, [1, 2, 3], R).initialized
    u = kf.update(10.0, [3, 2, 0], R)
    assert u.nis == pytest.approx(2.5)
    np.testing.assert_allclose(kf.position, [2, 2, 1.5])
    np.testing.assert_allclose(kf.position_cov, R / 2)
    assert kf.last_nis == pytest.approx(2.5)


def test_timeout_and_run_of_rejections():
    kf = relalt.TargetFilter(timeout=1.0, max_rejections=3)
    R = np.eye(3) * 0.01
    kf.update(0.0, [0, 0, 0], R)
    assert kf.predict(0.5) == relalt.Status.ok
    assert kf.predict(1.5) == relalt.Status.not_initialized and not kf.valid
    assert kf.update(1.6, [5, 0, 0], R).initialized
    assert kf.update(1.7, [0, 50, 0], R).status == relalt.Status.rejected_outlier
    assert kf.update(1.8, [0, 50, 0], R).rejections == 2
    u = kf.update(1.9, [0, 50, 0], R)
    assert u.initialized and u.status == relalt.Status.ok
    np.testing.assert_array_equal(kf.position, [0, 50, 0])


def test_ground_elevation():
    rng = np.random.default_rng(6103)
    kf = relalt.TargetFilter()
    z = 123.4 + 2.0 * rng.standard_normal(600)
    for i, zi in enumerate(z):
        kf.update_ground(0.1 * i, zi, 4.0)
    assert abs(kf.ground_elevation - 123.4) < 0.5
    assert kf.ground_valid and kf.ground_variance < 1.0
    before = kf.ground_elevation
    assert kf.update_ground(60.0, 123.4 + 40, 4.0).status == relalt.Status.rejected_outlier
    assert kf.ground_elevation == before
    # From an estimate: A_c − h, variance σ_A² + σ_h².
    C = relalt.camera_from_ned(0, 0, 0, 0, math.pi / 2)
    e = relalt.estimate([[900, 500], [1000, 560]], K, C, 3.0, pixel_sigma=1.0)
    g = relalt.TargetFilter()
    assert g.update_ground_from_estimate(0.0, e, camera_altitude=200.0, camera_altitude_sigma=1.5).initialized
    assert g.ground_elevation == pytest.approx(200.0 - e.altitude)
    assert g.ground_variance == pytest.approx(1.5**2 + e.altitude_sigma**2)


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        (dict(accel_psd=-1), ValueError, "accel_psd"),
        (dict(gate=0), ValueError, "gate"),
        (dict(timeout=float("nan")), ValueError, "timeout"),
        (dict(max_rejections=0), ValueError, "max_rejections"),
        (dict(max_rejections=1.5), TypeError, "max_rejections"),
        (dict(initial_velocity_sigma="3"), TypeError, "initial_velocity_sigma"),
        (dict(ground_psd=-0.1), ValueError, "ground_psd"),
        (dict(ground_gate=-1), ValueError, "ground_gate"),
    ],
)
def test_bad_options(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        relalt.TargetFilter(**kwargs)


def test_bad_update_arguments():
    kf = relalt.TargetFilter()
    kf.update(1.0, [0, 0, 0], np.eye(3))
    with pytest.raises(ValueError, match="t is earlier"):
        kf.update(0.5, [0, 0, 0], np.eye(3))
    with pytest.raises(ValueError, match="t is earlier"):
        kf.predict(0.5)
    with pytest.raises(ValueError, match="centroid_cov"):
        kf.update(2.0, [0, 0, 0])
    with pytest.raises(ValueError, match="centroid_cov"):
        kf.update(2.0, [0, 0, 0], -np.eye(3))
    with pytest.raises(ValueError, match="centroid_ned"):
        kf.update(2.0, [0, 0], np.eye(3))
    with pytest.raises(ValueError, match="centroid_ned"):
        kf.update(2.0, [0, float("nan"), 0], np.eye(3))
    with pytest.raises(TypeError, match="t must be a real number"):
        kf.update("2", [0, 0, 0], np.eye(3))
    C = relalt.camera_from_ned(0, 0, 0, 0, math.pi / 2)
    no_noise = relalt.estimate([[900, 500], [1000, 560]], K, C, 3.0)
    with pytest.raises(ValueError, match="noise arguments"):
        kf.update(2.0, no_noise)
    with pytest.raises(TypeError, match="estimate must be"):
        kf.update_ground_from_estimate(2.0, "x", 100.0)
    with pytest.raises(ValueError, match="variance"):
        kf.update_ground(2.0, 10.0, 0.0)
    with pytest.raises(ValueError, match="times"):
        kf.run([[1.0]], [[0, 0, 0]], [np.eye(3)])
    with pytest.raises(ValueError, match="centroid_covs"):
        kf.run([3.0], [[0, 0, 0]], [np.eye(2)])
    assert kf.time == 1.0


@pytest.mark.parametrize("obj", [relalt.TargetFilter, relalt.FilterUpdate, relalt.TelemetryBuffer,
                                 relalt.TelemetryState, relalt.EstimateWithCovariance])
def test_every_public_member_has_a_docstring(obj):
    assert obj.__doc__ and obj.__doc__.strip()
    for name, member in vars(obj).items():
        if name.startswith("_"):
            continue
        doc = (getattr(member, "__doc__", None) or "").strip()
        # pybind11 puts the signature first; require text beyond it.
        lines = [ln for ln in doc.splitlines() if ln.strip() and not ln.startswith(f"{name}(")]
        assert lines, f"{obj.__name__}.{name} has no docstring"


@pytest.mark.parametrize("fn", ["estimate", "attitude_cov_from_angles", "attitude_jacobian_angles",
                                "quaternion_from_euler"])
def test_functions_have_docstrings(fn):
    doc = getattr(relalt, fn).__doc__
    assert doc and len([ln for ln in doc.splitlines() if ln.strip() and not ln.startswith(f"{fn}(")]) > 0
