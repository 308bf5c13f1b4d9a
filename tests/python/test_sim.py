"""relalt.sim: truth vs rendering (cv2.cornerSubPix), vs the estimator, telemetry, determinism,
latency, velocity, the Python surface (zero-copy images, tables, errors)."""

from __future__ import annotations

import copy
import math

import cv2
import numpy as np
import pytest

import relalt
from relalt import sim

DEG = math.pi / 180


def quiet(sc: sim.Scenario) -> sim.Scenario:
    sc.noise = sim.NoiseSpec()
    sc.timing.frame_jitter = 0.0
    return sc


def light(sc: sim.Scenario) -> sim.Scenario:
    """A small ground tile: the geometry does not depend on it, the build is quicker."""
    sc.ground.tile = 1024
    sc.ground.shape_coverage = 0.05
    return sc


def subpix(img: np.ndarray, guess: np.ndarray, win: int = 4) -> np.ndarray:
    p = np.asarray(guess, np.float32).reshape(-1, 1, 2).copy()
    crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 100, 1e-4)
    cv2.cornerSubPix(img, p, (win, win), (-1, -1), crit)
    return p.reshape(-1, 2).astype(np.float64)


def test_presets():
    assert sim.scenario_names() == ["paper-stationary", "paper-moving", "uav"]
    for name in sim.scenario_names():
        sc = sim.scenario(name)
        assert sc.name == name
        sc.validate()
        assert sim.scenario(name, frames=9).timing.frames == 9
    p = sim.scenario("paper-stationary")
    assert (p.camera.width, p.camera.height) == (640, 480)
    assert 2 * math.atan(320 / p.camera.intrinsics.fx) == pytest.approx(60 * DEG)
    assert p.target.length == 0.125
    u = sim.scenario("uav")
    assert (u.camera.width, u.camera.height) == (1920, 1080)
    assert u.target.length == 4.5 and u.ground.elevation == 37.0
    assert u.trajectory.gimbal == "track"


@pytest.mark.parametrize("bad, exc", [(("nope",), ValueError), (("uav", 0), ValueError),
                                      (("uav", 2.5), TypeError), (("uav", None, -1), ValueError)])
def test_scenario_argument_errors(bad, exc):
    with pytest.raises(exc):
        sim.scenario(*bad)


def test_validation_names_the_field():
    sc = sim.scenario("paper-stationary", frames=3)
    sc.target.length = 0.0
    with pytest.raises(ValueError, match="target.length"):
        sim.Simulator(sc)
    sc = sim.scenario("paper-stationary", frames=3)
    sc.timing.fps = -1
    with pytest.raises(ValueError, match="timing.fps"):
        sc.validate()
    with pytest.raises(ValueError, match="motion"):
        sc.target.motion = "zigzag"
    with pytest.raises(ValueError, match="gimbal"):
        sc.trajectory.gimbal = "wobbly"


@pytest.mark.parametrize("name, distortion", [("paper-stationary", None), ("paper-moving", None),
                                              ("paper-moving", (-0.25, 0.07, 0.001, -0.001, 0.0))])
def test_rendered_corners_are_where_the_truth_says(name, distortion):
    sc = sim.scenario(name, frames=15, seed=7)
    if distortion is not None:
        K = sc.camera.intrinsics
        sc.camera.intrinsics = relalt.Intrinsics(K.fx, K.fy * 1.01, K.cx + 3.0, K.cy, distortion)
    s = sim.Simulator(sc)
    errs = []
    for f in s:
        assert f.truth.visible
        found = subpix(f.image, f.truth.pixels + [0.9, -1.1])
        errs.append(np.linalg.norm(found - f.truth.pixels, axis=1))
    errs = np.concatenate(errs)
    assert errs.max() <= 0.3, errs.max()
    # ... and the check can fail: a truth 1 px off is detected.
    f = s[0]
    wrong = f.truth.pixels + [1.0, 0.0]
    assert np.linalg.norm(subpix(f.image, wrong) - wrong, axis=1).min() > 0.5


def test_uav_corners():
    sc = sim.scenario("uav", frames=4, seed=3)
    sc.target.style = "checker"  # the preset's car has no corners at its points
    sc.target.plate_gray = 60
    s = sim.Simulator(sc)
    for f in s:
        assert f.image.shape == (1080, 1920)
        found = subpix(f.image, f.truth.pixels + [0.8, 0.8])
        assert np.linalg.norm(found - f.truth.pixels, axis=1).max() <= 0.3


@pytest.mark.parametrize("name", sim.scenario_names())
def test_true_altitude_is_the_camera_to_plane_distance(name):
    sc = light(sim.scenario(name, frames=30, seed=2))
    s = sim.Simulator(sc)
    t = s.truths()
    P, Q = t.points_ned[:, 0], t.points_ned[:, 1]
    np.testing.assert_allclose(np.linalg.norm(P - Q, axis=1), sc.target.length, rtol=1e-12)
    np.testing.assert_allclose(P[:, 2], sc.target_down, atol=1e-12)
    np.testing.assert_allclose(t.altitude, P[:, 2] - t.camera_ned[:, 2], atol=1e-12)
    np.testing.assert_allclose(t.camera_altitude - t.altitude, sc.ground.elevation, atol=1e-9)
    np.testing.assert_allclose(t.ground_elevation, sc.ground.elevation)


@pytest.mark.parametrize("name", sim.scenario_names())
def test_estimator_recovers_the_truth_from_true_pixels(name):
    sc = light(sim.scenario(name, frames=40, seed=5))
    s = sim.Simulator(sc)
    t = s.truths()
    b = relalt.estimate_batch(t.pixels, sc.camera.intrinsics, t.C_cv, sc.target.length, camera_ned=t.camera_ned)
    assert b.ok.all()
    np.testing.assert_allclose(b.altitude, t.altitude, rtol=1e-9, atol=0)
    np.testing.assert_allclose(b.points_ned, t.points_ned, atol=1e-8 * t.altitude.max())
    # The attitude is the library's C_cv of the true angles and quaternion.
    for k in (0, 17, 39):
        tk = s.truth(k)
        r, p, y = tk.euler
        np.testing.assert_allclose(
            relalt.camera_from_ned(r, p, y, tk.gimbal_azimuth, tk.gimbal_elevation), tk.C_cv, atol=1e-12)
        np.testing.assert_allclose(relalt.body_from_ned_quaternion(*tk.q_vb), tk.C_bv, atol=1e-12)


def test_telemetry_without_noise_equals_the_truth():
    sc = light(quiet(sim.scenario("uav", frames=20, seed=4)))
    s = sim.Simulator(sc)
    tel = s.telemetry_table()
    assert len(tel) > 50
    for i in range(0, len(tel), 7):
        t = s.truth_at(tel.stamp[i])
        np.testing.assert_allclose(tel.q_vb[i], t.q_vb, atol=1e-15)
        np.testing.assert_allclose(tel.euler[i], t.euler, atol=1e-15)
        np.testing.assert_array_equal(tel.uav_ned[i], t.uav_ned)
        np.testing.assert_allclose(tel.camera_ned[i], t.camera_ned, atol=1e-12)
        assert tel.gimbal_azimuth[i] == t.gimbal_azimuth and tel.gimbal_elevation[i] == t.gimbal_elevation
        assert tel.camera_altitude[i] == t.camera_altitude


def test_telemetry_noise_is_there_and_only_there():
    sc = light(sim.scenario("uav", frames=20, seed=4))
    sc.target.style = "checker"  # corners, for cornerSubPix below
    sc.target.plate_gray = 60
    s = sim.Simulator(sc)
    tel = s.telemetry_table()
    t = [s.truth_at(x) for x in tel.stamp]
    dp = tel.uav_ned - np.array([x.uav_ned for x in t])
    assert dp.std() == pytest.approx(sc.noise.position, rel=0.25)
    # The rendering used the true pose: the truth pixels are the rendered corners.
    f = s[5]
    assert np.linalg.norm(subpix(f.image, f.truth.pixels + 0.7) - f.truth.pixels, axis=1).max() <= 0.3


def test_determinism():
    sc = sim.scenario("paper-moving", frames=10, seed=42)
    a, b = sim.Simulator(sc), sim.Simulator(sc.copy())
    for k in (9, 0, 4):
        fa, fb = a[k], b[k]
        np.testing.assert_array_equal(fa.image, fb.image)
        np.testing.assert_array_equal(fa.image, a.image(k))
        assert [m.stamp for m in fa.telemetry] == [m.stamp for m in fb.telemetry]
        np.testing.assert_array_equal(np.array([m.q_vb for m in fa.telemetry]), np.array([m.q_vb for m in fb.telemetry]))
    c = sim.Simulator(sim.scenario("paper-moving", frames=10, seed=43))
    assert np.abs(a[4].image.astype(int) - c[4].image.astype(int)).mean() > 5
    assert not np.array_equal(a.truths().camera_ned, c.truths().camera_ned)


def test_latency_shifts_the_stamps():
    sc = sim.scenario("paper-stationary", frames=25, seed=1)
    sc.timing.camera_latency = 0.123
    sc.timing.frame_jitter = 0.01
    s = sim.Simulator(sc)
    t = s.truths()
    np.testing.assert_allclose(t.stamp - t.time, 0.123, atol=1e-12)
    assert np.all(np.diff(t.time) > 0)
    prev = -np.inf
    stamps = []
    for f in s:
        assert f.stamp == pytest.approx(f.truth.time + 0.123, abs=1e-12)
        st = np.array([m.stamp for m in f.telemetry])
        assert st.size > 0 and np.all(st > prev) and np.all(st <= f.stamp)
        stamps.append(st)
        prev = f.stamp
    st = np.concatenate(stamps)
    np.testing.assert_allclose(np.diff(st), 1 / sc.timing.telemetry_rate, atol=1e-9)
    assert st[0] == pytest.approx(s.telemetry_start)


@pytest.mark.parametrize("name", ["paper-moving", "uav"])
def test_velocity_is_the_derivative_of_position(name):
    s = sim.Simulator(light(sim.scenario(name, frames=5, seed=6)))
    e = 1e-5
    for t in np.linspace(0, 15, 23):
        fd = (s.truth_at(t + e).centroid_ned - s.truth_at(t - e).centroid_ned) / (2 * e)
        np.testing.assert_allclose(s.truth_at(t).velocity_ned, fd, atol=1e-6 * max(1, np.linalg.norm(fd)))
    # Finite differences of the frame positions agree with the mean velocity in between.
    tt = s.truths()
    fd = np.diff(tt.centroid_ned, axis=0) / np.diff(tt.time)[:, None]
    mid = 0.5 * (tt.velocity_ned[1:] + tt.velocity_ned[:-1])
    np.testing.assert_allclose(fd, mid, atol=0.02 * np.abs(mid).max())


def test_zero_copy_images_outlive_their_owners():
    s = sim.Simulator(sim.scenario("paper-stationary", frames=2))
    f = s[1]
    img = f.image
    assert img.dtype == np.uint8 and img.shape == (480, 640) and not img.flags.owndata
    assert img.base is not None
    ref = img.copy()
    del f, s
    np.testing.assert_array_equal(img, ref)
    tex = sim.Simulator(sim.scenario("paper-stationary", frames=1)).ground_texture
    assert tex.shape[0] == tex.shape[1] and tex.dtype == np.uint8


def test_user_ground_image_is_georeferenced():
    sc = quiet(sim.scenario("paper-stationary", frames=4, seed=3))
    img = np.full((512, 512), 60, np.uint8)
    row, col, gsd = 200, 300, 0.002
    cv2.circle(img, (col, row), 2, 250, -1)
    sc.ground.image = img
    sc.ground.image_gsd = gsd
    sc.target.center_ne = (5.0, 5.0)
    sc.trajectory.offset_ned = (-row * gsd + 0.04, col * gsd - 0.02, -1.2)
    s = sim.Simulator(sc)
    X = np.array([-row * gsd, col * gsd, sc.plane_down])
    for f in s:
        uv = sc.camera.intrinsics.project(f.truth.C_cv @ (X - f.truth.camera_ned))
        m = cv2.moments((f.image > 150).astype(np.uint8), True)
        assert m["m00"] > 3
        np.testing.assert_allclose([m["m10"] / m["m00"], m["m01"] / m["m00"]], uv, atol=0.5)


def test_scenario_copy_and_edit():
    sc = sim.scenario("uav", frames=3)
    c = copy.deepcopy(sc)
    c.target.length = 5.0
    c.trajectory.offset_ned = (0, 0, -80)
    assert sc.target.length == 4.5 and sc.trajectory.offset_ned[2] == -50
    assert "uav" in repr(sc)
    s = sim.Simulator(light(c))
    assert s.truth(0).altitude == pytest.approx(80, abs=3)
    assert s.scenario.target.length == 5.0


def test_frames_iterator_and_indexing():
    s = sim.Simulator(sim.scenario("paper-stationary", frames=6))
    assert [f.index for f in s.frames(1, 6, 2)] == [1, 3, 5]
    assert s[-1].index == 5
    with pytest.raises(IndexError):
        s[6]
    with pytest.raises(ValueError):
        s.frames(0, None, 0)


def test_stubs_cover_the_sim_module():
    """relalt.sim's names from the compiled submodule are in its generated stub
    (relalt/_core/sim.pyi); those written in sim.py itself (with_marker, the pads' helpers) are
    typed there, every parameter and the result."""
    import inspect
    import pathlib

    stub = (pathlib.Path(sim.__file__).parent / "_core" / "sim.pyi").read_text()
    for name in sim.__all__:
        obj = getattr(sim, name)
        if inspect.isfunction(obj) and obj.__module__ == "relalt.sim":
            sig = inspect.signature(obj)
            assert sig.return_annotation is not inspect.Signature.empty, name
            assert all(p.annotation is not inspect.Parameter.empty for p in sig.parameters.values()), name
            continue
        assert f"{name}" in stub, name
        cls = getattr(sim, name)
        if isinstance(cls, type):
            for attr in dir(cls):
                if not attr.startswith("_"):
                    assert f" {attr}" in stub, f"{name}.{attr}"
    assert sim.scenario.__doc__ and "paper-stationary" in sim.scenario.__doc__
    assert sim.Simulator.__doc__ and sim.__doc__


@pytest.mark.parametrize("name", ["paper-stationary", "uav"])
def test_markers_are_trackable_through_the_flight(name):
    """LK + cornerSubPix (the paper's tracker) from the true first points stays on the saddles."""
    sc = sim.scenario(name, frames=40, seed=2)
    if name == "uav":
        sc.target.style = "checker"  # corners: what this tracker refines to
        sc.target.plate_gray = 60
    s = sim.Simulator(sc)
    prev, pts, worst = None, None, 0.0
    crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 30, 1e-3)
    for f in s:
        if prev is None:
            pts = f.truth.pixels.astype(np.float32).reshape(-1, 1, 2)
        else:
            pts, ok, _ = cv2.calcOpticalFlowPyrLK(prev, f.image, pts, None, winSize=(21, 21), maxLevel=3)
            assert ok.all()
            pts = cv2.cornerSubPix(f.image, pts, (4, 4), (-1, -1), crit)
        worst = max(worst, np.linalg.norm(pts.reshape(2, 2) - f.truth.pixels, axis=1).max())
        prev = f.image
    assert worst < 0.3
