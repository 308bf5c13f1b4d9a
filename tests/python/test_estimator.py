"""relalt's estimator against an independent oracle: cv2.projectPoints of known 3-D points."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

import relalt

DEG = math.pi / 180


def project(K: relalt.Intrinsics, C_cv, p_c, X):
    rvec, _ = cv2.Rodrigues(np.asarray(C_cv, dtype=np.float64))
    tvec = -np.asarray(C_cv) @ np.asarray(p_c)
    img, _ = cv2.projectPoints(np.asarray(X, dtype=np.float64).reshape(-1, 1, 3), rvec, tvec,
                               K.camera_matrix, np.array(K.distortion))
    return img.reshape(-1, 2)


def before_fold(K, C, p_c, X):
    x = C @ (X - p_c)
    r = np.linspace(0, math.hypot(x[0] / x[2], x[1] / x[2]), 2000)
    k1, k2, _, _, k3 = K.distortion
    rd = r * (1 + k1 * r**2 + k2 * r**4 + k3 * r**6)
    return bool(np.all(np.diff(rd) > 0))


def draw_scene(rng, distorted):
    """A pose within the tested ranges (focal length, distortion, attitude, altitude) and two target points that the camera sees."""
    while True:
        f = rng.uniform(600, 3000)
        dist = (0, 0, 0, 0, 0)
        if distorted:
            dist = (rng.uniform(-0.15, 0.05), rng.uniform(-0.02, 0.02), rng.uniform(-1e-3, 1e-3),
                    rng.uniform(-1e-3, 1e-3), 0.0)
        K = relalt.Intrinsics(f, f * rng.uniform(0.98, 1.02), rng.uniform(940, 980), rng.uniform(520, 560), dist)
        C = relalt.camera_from_ned(rng.uniform(-60, 60) * DEG, rng.uniform(-60, 60) * DEG,
                                   rng.uniform(-np.pi, np.pi), rng.uniform(-np.pi, np.pi),
                                   rng.uniform(0, 90) * DEG)
        h = math.exp(rng.uniform(math.log(0.5), math.log(2000)))
        length = math.exp(rng.uniform(math.log(0.05), math.log(50)))
        p_c = rng.uniform(-500, 500, 3) * (1, 1, 0.5) - (0, 0, 150)
        ray_c = np.array([(rng.uniform(0, 1920) - K.cx) / K.fx, (rng.uniform(0, 1080) - K.cy) / K.fy, 1.0])
        ray_v = C.T @ (ray_c / np.linalg.norm(ray_c))
        if ray_v[2] < 0.05:
            continue
        P = p_c + ray_v * h / ray_v[2]
        th = rng.uniform(-np.pi, np.pi)
        Q = P + length * np.array([math.cos(th), math.sin(th), 0.0])
        q_c = C @ (Q - p_c)
        if q_c[2] <= 0 or (Q - p_c)[2] / np.linalg.norm(Q - p_c) < 0.05:
            continue
        px = project(K, C, p_c, np.stack([P, Q]))
        inside = np.all((px >= 0) & (px <= (1919, 1079)))
        # Keep the points a pixel apart (closer is one blob, and ill-conditioned) and before the
        # lens' fold, where r*rho(r) stops increasing (beyond it a pixel's inverse is another ray).
        if inside and np.linalg.norm(px[0] - px[1]) >= 1.0 and before_fold(K, C, p_c, P) and before_fold(K, C, p_c, Q):
            return K, C, p_c, h, length, P, Q, px


@pytest.mark.parametrize("distorted", [False, True])
def test_oracle_random_poses(distorted):
    rng = np.random.default_rng(7 + distorted)
    worst_h = worst_p = 0.0
    for _ in range(2500):
        K, C, p_c, h, length, P, Q, px = draw_scene(rng, distorted)
        e = relalt.estimate(px, K, C, length, camera_ned=p_c)
        assert e.status == relalt.Status.ok
        worst_h = max(worst_h, abs(e.altitude - h) / h)
        worst_p = max(worst_p, np.abs(e.points_ned - np.stack([P, Q])).max() / h,
                      np.abs(e.centroid_ned - (P + Q) / 2).max() / h)
    assert worst_h <= 1e-9
    assert worst_p <= 1e-9


def test_batch_equals_single(rng):
    scenes = [draw_scene(rng, True) for _ in range(200)]
    # One camera model for the batch: use the first scene's intrinsics and re-project.
    K = scenes[0][0]
    px = np.stack([project(K, s[1], s[2], np.stack([s[5], s[6]])) for s in scenes])
    C = np.stack([s[1] for s in scenes])
    L = np.array([s[4] for s in scenes])
    P = np.stack([s[2] for s in scenes])
    px[3, 0, 0] = np.nan
    px[5, 1] = px[5, 0]
    b = relalt.estimate_batch(px, K, C, L, P)
    assert b.status[3] == relalt.Status.non_finite_input
    assert b.status[5] == relalt.Status.coincident_points
    assert np.isnan(b.altitude[3]) and np.isnan(b.centroid_ned[5]).all()
    for i in range(len(scenes)):
        if b.status[i] != relalt.Status.ok:
            continue
        e = relalt.estimate(px[i], K, C[i], L[i], camera_ned=P[i])
        assert b.altitude[i] == e.altitude
        np.testing.assert_array_equal(b.points_ned[i], e.points_ned)
        np.testing.assert_array_equal(b.centroid_ned[i], e.centroid_ned)
        np.testing.assert_array_equal(b.depths[i], e.depths)
    assert b.ok.sum() >= 150
    # Broadcast forms: one rotation, scalar length, one camera position.
    b2 = relalt.estimate_batch(px[:10], K, C[0], 2.0, P[0])
    for i in range(10):
        try:
            e = relalt.estimate(px[i], K, C[0], 2.0, camera_ned=P[0])
        except ValueError:
            assert b2.status[i] != relalt.Status.ok
            continue
        assert b2.altitude[i] == e.altitude


def test_paper_eq14_regression():
    """Nadir camera, heading 120 deg: the paper's literal Eq. 14/15 give -h, relalt gives h."""
    C = relalt.camera_from_ned(0, 0, 120 * DEG, 0, 90 * DEG)
    p_c = np.array([0.0, 0.0, -30.0])
    P, Q = np.array([2.0, 1.0, 0.0]), np.array([3.5, -1.0, 0.0])
    f = 800.0
    s, t = C @ (P - p_c), C @ (Q - p_c)
    s, t = s * f / s[2], t * f / t[2]
    length = float(np.linalg.norm(Q - P))
    assert relalt.paper_altitude(s, t, C, f, length) == pytest.approx(-30.0, rel=1e-9)
    K = relalt.Intrinsics(f, f, 640, 360)
    px = np.stack([s[:2] + (640, 360), t[:2] + (640, 360)])
    assert relalt.estimate(px, K, C, length, camera_ned=p_c).altitude == pytest.approx(30.0, rel=1e-9)
    with pytest.raises(relalt.GeometryError) as info:
        relalt.paper_altitude(s, t, relalt.camera_from_ned(0, 0, 0, 0, 90 * DEG), f, length)
    assert info.value.status == relalt.Status.singular


def test_nadir_sanity_north_up_east_right():
    K = relalt.Intrinsics(1000, 1000, 640, 360)
    C = relalt.camera_from_ned(0, 0, 0, 0, math.pi / 2)
    north, east = K.project(C @ [1, 0, 10]), K.project(C @ [0, 1, 10])
    assert north[1] < K.cy and north[0] == pytest.approx(K.cx)
    assert east[0] > K.cx and east[1] == pytest.approx(K.cy)


def test_frames_second_construction(rng):
    cv_R = lambda v: cv2.Rodrigues(np.asarray(v, dtype=np.float64))[0]  # noqa: E731
    for _ in range(200):
        r, p, y = rng.uniform(-np.pi, np.pi), rng.uniform(-1.5, 1.5), rng.uniform(-np.pi, np.pi)
        # body axes in NED: Rz(yaw) Ry(pitch) Rx(roll), via OpenCV's Rodrigues.
        R_vb = cv_R([0, 0, y]) @ cv_R([0, p, 0]) @ cv_R([r, 0, 0])
        np.testing.assert_allclose(relalt.body_from_ned(r, p, y), R_vb.T, atol=1e-14)
        # PX4-style quaternion from the same Euler angles.
        cr, sr, cp, sp, cy, sy = (math.cos(r / 2), math.sin(r / 2), math.cos(p / 2), math.sin(p / 2),
                                  math.cos(y / 2), math.sin(y / 2))
        q = (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
             cr * cp * sy - sr * sp * cy)
        np.testing.assert_allclose(relalt.body_from_ned_quaternion(*q), R_vb.T, atol=1e-14)
        az, el = rng.uniform(-np.pi, np.pi), rng.uniform(0, np.pi / 2)
        np.testing.assert_allclose(relalt.gimbal_from_body(az, el), (cv_R([0, 0, az]) @ cv_R([0, -el, 0])).T,
                                   atol=1e-14)
    np.testing.assert_array_equal(relalt.camera_from_gimbal("paper"), [[0, 0, -1], [0, 1, 0], [1, 0, 0]])
    np.testing.assert_array_equal(relalt.camera_from_gimbal(), [[0, 1, 0], [0, 0, 1], [1, 0, 0]])


def test_camera_position_lever_arms():
    C_bv = relalt.body_from_ned(0, 0, math.pi / 2)  # heading east
    C_gb = relalt.gimbal_from_body(0, math.pi / 2)  # nadir
    # Pivot 0.2 m ahead of the reference point (east), camera 0.05 m along the optical axis (down).
    p = relalt.camera_position([10, 20, -30], C_bv, [0.2, 0, 0], C_gb, [0.05, 0, 0])
    np.testing.assert_allclose(p, [10, 20.2, -29.95], atol=1e-12)
    np.testing.assert_allclose(relalt.camera_position([0, 0, 0], C_bv, [0.2, 0, 0]), [0, 0.2, 0], atol=1e-12)
    with pytest.raises(ValueError, match="together"):
        relalt.camera_position([0, 0, 0], C_bv, [0, 0, 0], C_gb)


def test_localize_flat_and_helpers():
    K = relalt.Intrinsics(900, 900, 640, 360, (-0.1, 0.01, 0, 0, 0))
    C = relalt.camera_from_ned(0.1, -0.05, 1.0, 0.0, 70 * DEG)
    p_c = np.array([5.0, -3.0, -40.0])
    X = np.array([12.0, 1.0, 0.0])
    px = project(K, C, p_c, X[None])[0]
    np.testing.assert_allclose(relalt.localize_flat(px, K, C, 40.0, p_c), X, atol=1e-8)
    assert relalt.ground_elevation(250.0, 40.0) == 210.0
    np.testing.assert_allclose(relalt.velocity_from_fixes([0, 0, 0], 1.0, [1, 2, 0], 1.5), [2, 4, 0])
    with pytest.raises(ValueError, match="t1"):
        relalt.velocity_from_fixes([0, 0, 0], 1.0, [1, 2, 0], 1.0)


def test_tilted_plane():
    n = np.array([0.2, -0.3, 1.0])
    n /= np.linalg.norm(n)
    p_c = -25.0 * n
    e1 = np.cross(n, [1, 0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    P, Q = 3 * e1 - 2 * e2, 3 * e1 - 2 * e2 + 4 * (0.6 * e1 + 0.8 * e2)
    C = relalt.camera_from_ned(0.1, -0.2, 2.0, 0.3, 80 * DEG)
    K = relalt.Intrinsics(1200, 1200, 960, 540)
    px = project(K, C, p_c, np.stack([P, Q]))
    e = relalt.estimate(px, K, C, 4.0, camera_ned=p_c, plane_normal_ned=n)
    assert e.altitude == pytest.approx(25.0, rel=1e-10)
    np.testing.assert_allclose(e.points_ned, np.stack([P, Q]), atol=1e-9)


def test_intrinsics_roundtrip_and_pickle():
    import pickle

    K = relalt.Intrinsics(535.9, 535.9, 342.3, 235.6, (-0.266, -0.0386, 0.00178, -0.00028, 0.238))
    uv = np.stack(np.meshgrid(np.linspace(0, 639, 33), np.linspace(0, 479, 25)), -1).reshape(-1, 2)
    b = K.unproject(uv)
    back = cv2.projectPoints(b.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), K.camera_matrix,
                             np.array(K.distortion))[0].reshape(-1, 2)
    assert np.abs(back - uv).max() <= 1e-6
    assert pickle.loads(pickle.dumps(K)) == K
    assert "535.9" in repr(K)
