"""relalt.Pipeline: tracker -> telemetry at capture time -> estimate -> filter."""

import math

import numpy as np
import pytest

import relalt


def _pipe_for(sc, **kw):
    from relalt.cli import pipeline_options

    opts = pipeline_options(sc)
    opts["telemetry_capacity"] = 8192
    opts.update(kw)
    return relalt.Pipeline(sc.camera.intrinsics, sc.target.length, **opts)


def _feed(pipe, s):
    tel = s.telemetry_table()
    return pipe.add_telemetry_table(tel.stamp, tel.q_vb, tel.gimbal_azimuth, tel.gimbal_elevation,
                                    tel.uav_ned, tel.camera_altitude)


def test_statuses_before_start_and_without_telemetry():
    K = relalt.Intrinsics(500.0, 500.0, 320.0, 240.0)
    p = relalt.Pipeline(K, 1.0)
    img = np.zeros((480, 640), np.uint8)
    assert p.process(0.0, img).status == relalt.PipelineStatus.not_started
    r = p.process_points(0.0, [[300, 240], [340, 240]])
    assert r.status == relalt.PipelineStatus.no_telemetry
    assert r.telemetry_status == relalt.Status.stale_telemetry
    assert math.isnan(r.altitude) and not r.has_estimate
    assert not p.started


def test_bad_arguments_raise():
    K = relalt.Intrinsics(500.0, 500.0, 320.0, 240.0)
    with pytest.raises(ValueError, match="length"):
        relalt.Pipeline(K, 0.0)
    with pytest.raises(ValueError, match="pixel_sigma"):
        relalt.Pipeline(K, 1.0, pixel_sigma=-1)
    with pytest.raises(ValueError, match="mount"):
        relalt.Pipeline(K, 1.0, mount="sideways")
    with pytest.raises(TypeError):
        relalt.Pipeline(K, 1.0, bogus=1)
    p = relalt.Pipeline(K, 1.0)
    p.add_telemetry(1.0, euler=(0, 0, 0), elevation=math.pi / 2, position_ned=(0, 0, -10))
    with pytest.raises(ValueError, match="later"):
        p.add_telemetry(0.5, euler=(0, 0, 0))
    with pytest.raises(ValueError, match="exactly one"):
        p.add_telemetry(2.0)
    with pytest.raises(ValueError, match="points"):
        p.process_points(1.0, [1, 2, 3])


def test_process_points_nadir_exact():
    """A nadir camera 10 m above a 2 m target: exact h, centroid, ground; the filter holds it."""
    K = relalt.Intrinsics(800.0, 800.0, 320.0, 240.0)
    p = relalt.Pipeline(K, 2.0, latency=0.1, pixel_sigma=0.5, altitude_sigma=0.2)
    for i in range(30):
        p.add_telemetry(0.1 * i, euler=(0, 0, 0), elevation=math.pi / 2, position_ned=(5, 3, -10),
                        altitude=110.0)
    # North of the camera appears above the centre: points 1 m north/south of (5, 3).
    pts = np.array([[320.0, 240 - 80.0], [320.0, 240 + 80.0]])
    for k in range(10):
        r = p.process_points(0.3 + 0.1 * k, pts)
        assert r.status == relalt.PipelineStatus.ok
        assert r.capture_time == pytest.approx(0.2 + 0.1 * k)
        assert r.altitude == pytest.approx(10.0, rel=1e-12)
        np.testing.assert_allclose(r.centroid_ned, [5, 3, 0], atol=1e-9)
        np.testing.assert_allclose(r.position_ned, [5, 3, 0], atol=1e-9)
        assert r.ground_raw == pytest.approx(100.0)
        assert r.ground_elevation == pytest.approx(100.0)
        assert r.altitude_sigma > 0 and np.all(np.isfinite(r.centroid_cov))
    assert r.filter_valid and r.frame == 9
    np.testing.assert_allclose(r.velocity_ned, 0, atol=1e-9)


def test_tracks_simulated_moving_target():
    sc = relalt.sim.scenario("paper-moving", frames=30, seed=4)
    s = relalt.sim.Simulator(sc)
    p = _pipe_for(sc)
    assert _feed(p, s) > 0
    errs = []
    for k, f in enumerate(s):
        # The clicks: the target points, to sub-pixel (the tracker follows them as given).
        r = p.start(f.stamp, f.image, f.truth.pixels) if k == 0 else p.process(f.stamp, f.image)
        assert r.status == relalt.PipelineStatus.ok, (k, r)
        assert r.states == (relalt.PointState.tracking, relalt.PointState.tracking) or k == 0
        assert abs(r.capture_time - f.truth.time) < 1e-9
        errs.append(abs(r.altitude - f.truth.altitude) / f.truth.altitude)
        np.testing.assert_allclose(r.points, f.truth.pixels, atol=0.5)
    assert max(errs) < 0.02


def test_pipeline_without_a_position_gives_the_velocity_relative_to_the_uav():
    """Without a position, relative_velocity_ned is the target's velocity relative to the UAV:
    against the simulator's truth, d/dt (target - UAV) with both moving (a car, the UAV following),
    within 3 sigma of its own covariance once converged (the second half of the run)."""
    sc = relalt.sim.scenario("uav", frames=120, seed=5)
    s = relalt.sim.Simulator(sc)
    tel = s.telemetry_table()
    p = relalt.Pipeline(sc.camera.intrinsics, sc.target.length, latency=sc.timing.camera_latency,
                        pixel_sigma=0.2, attitude_sigma=max(sc.noise.attitude, 1e-4))
    p.add_telemetry_table(tel.stamp, tel.q_vb, tel.gimbal_azimuth, tel.gimbal_elevation, None, tel.camera_altitude)
    errs, speeds = [], []
    for k in range(len(s)):
        tr = s.truth(k)
        r = p.process_points(s.stamp(k), tr.pixels)
        assert r.status == relalt.PipelineStatus.ok
        assert np.all(np.isnan(r.velocity_ned))
        if k < len(s) // 2:
            continue
        dt = 1e-3
        v_uav = (s.truth_at(tr.time + dt).uav_ned - s.truth_at(tr.time - dt).uav_ned) / (2 * dt)
        v_rel = tr.velocity_ned - v_uav
        sigma = np.sqrt(np.trace(r.relative_velocity_cov))
        errs.append(np.linalg.norm(r.relative_velocity_ned - v_rel) / max(3 * sigma, 0.05))
        speeds.append(np.linalg.norm(v_rel))
    assert max(errs) < 1.0, max(errs)
    assert max(speeds) > 0.5  # relative motion to measure


def test_start_raises_tracker_error_on_textureless_frame():
    sc = relalt.sim.scenario("paper-stationary", frames=2, seed=1)
    p = _pipe_for(sc)
    with pytest.raises(relalt.TrackerError, match=r"start: the tracker could not start: point 0 \(u=100, v=100\) "
                       r"cannot be tracked: its patch is flat .* and point 1"):
        p.start(0.0, np.full((480, 640), 128, np.uint8), [[100, 100], [200, 200]])
    assert not p.started


def test_pipeline_without_a_position_gives_h_and_the_target_relative_to_the_camera():
    """Telemetry without a position (None, or rows of NaN: no GNSS fix): h, sigma_h and the target
    relative to the camera are those of the same telemetry with its position; the absolute
    centroid and camera position are NaN; a row only partly NaN is refused naming it."""
    sc = relalt.sim.scenario("paper-moving", frames=10, seed=2)
    s = relalt.sim.Simulator(sc)
    tel = s.telemetry_table()
    with_pos = relalt.Pipeline(sc.camera.intrinsics, sc.target.length, latency=sc.timing.camera_latency)
    none = relalt.Pipeline(sc.camera.intrinsics, sc.target.length, latency=sc.timing.camera_latency)
    rows = relalt.Pipeline(sc.camera.intrinsics, sc.target.length, latency=sc.timing.camera_latency)
    args = (tel.stamp, tel.q_vb, tel.gimbal_azimuth, tel.gimbal_elevation)
    with_pos.add_telemetry_table(*args, tel.uav_ned, tel.camera_altitude)
    none.add_telemetry_table(*args, None, tel.camera_altitude)
    rows.add_telemetry_table(*args, np.full((len(tel), 3), np.nan), tel.camera_altitude)
    for k in range(len(s)):
        px = s.truth(k).pixels
        r, q, w = (p.process_points(s.stamp(k), px) for p in (with_pos, none, rows))
        assert q.status == relalt.PipelineStatus.ok and w.status == relalt.PipelineStatus.ok
        assert q.altitude == pytest.approx(r.altitude, rel=1e-12) and w.altitude == q.altitude
        assert q.altitude_sigma == pytest.approx(r.altitude_sigma, rel=1e-12)
        np.testing.assert_allclose(q.relative_ned, r.centroid_ned - r.camera_ned, atol=1e-9)
        assert np.all(np.isnan(q.centroid_ned)) and np.all(np.isnan(q.camera_ned))
    assert np.all(np.isnan(r.relative_velocity_ned))  # with a position: velocity_ned is the target's own
    bad = np.array(tel.uav_ned, dtype=float)
    bad[3, 1] = np.nan
    p = relalt.Pipeline(sc.camera.intrinsics, sc.target.length)
    with pytest.raises(ValueError, match="telemetry row 3"):
        p.add_telemetry_table(*args, bad)
