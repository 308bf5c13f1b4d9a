"""The per-frame pixel covariance from the tracker's own evidence (TrackResult.position_cov), the
pipeline's use of it (pixel_sigma_from_tracker) and relalt run's default (no --pixel-sigma).

Oracles: the exact projections of a render on a real photograph (tests/python/squares_render.py,
rendered with cv2 only); ViSP's real cube/ video with h from cv2.solvePnP on its 12 dots
(realdata.py); a two-layer scene whose truth is the warp that made it; relalt.estimate with an
explicit per-point pixel_cov (whose first-order propagation is checked against Monte Carlo in
test_uncertainty.py / test_uncertainty.cpp).
"""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

import realdata as rd
import relalt
import squares_render as sr

cv2 = pytest.importorskip("cv2")


@pytest.fixture(scope="module")
def render(tmp_path_factory):
    return sr.sequence(str(tmp_path_factory.mktemp("sigma")), frames=42, seed=4)


def _track(seq):
    t = relalt.Tracker()
    r0 = t.init(seq.images[0], seq.pixels[0])
    out = [r0]
    for img in seq.images[1:]:
        out.append(t.update(img))
    return out


def test_position_cov_is_a_covariance_that_follows_the_evidence(render):
    rs = _track(render)
    assert np.all(np.isnan(rs[0].position_cov))  # init: the seed is the point
    sig, z, blurred = [], [], []
    for k, r in enumerate(rs[1:], start=1):
        for i in range(2):
            C = r.position_cov[i]
            if r.states[i] == relalt.PointState.lost:
                assert np.all(np.isnan(C))
                continue
            assert np.all(np.isfinite(C)) and np.allclose(C, C.T)
            assert np.linalg.eigvalsh(C)[0] > 0
            sig.append(math.sqrt(np.trace(C) / 2))
            e = r.points[i] - render.pixels[k, i]
            z.append(math.sqrt(e @ np.linalg.solve(C, e)))  # Mahalanobis distance of the error
            blurred.append(k % sr.BLUR_EVERY == sr.BLUR_EVERY - 1)
    sig, z, blurred = np.array(sig), np.array(z), np.array(blurred)
    assert len(sig) >= 70
    # The 5 px motion blur every 7th frame is aligned to the key blurred the same way
    # (tracker.hpp): its residual is that of a sharp frame, but its weaker gradients widen H⁻¹, so
    # σ does not shrink below the sharp frames', and it still holds the blurred frames' error.
    assert np.median(sig[blurred]) >= 0.9 * np.median(sig[~blurred])
    assert np.mean(z[blurred] <= 2.45) >= 0.6, np.mean(z[blurred] <= 2.45)
    # Against the exact projections: the error inside the 95 % ellipse (2.45σ) in 83 % of these
    # point-frames (the two points' errors are correlated, and partly cancel in h: σ_h is the
    # calibrated figure, bench/pixel_sigma_coverage.py); a covariance half as wide gives 33 %,
    # twice as wide 96 %.
    assert 0.6 <= np.mean(z <= 2.45) <= 0.95, np.mean(z <= 2.45)


def test_pipeline_uses_each_points_covariance(render):
    K = relalt.Intrinsics(fx=sr.K[0, 0], fy=sr.K[1, 1], cx=sr.K[0, 2], cy=sr.K[1, 2])
    own = relalt.Pipeline(K, render.length, pixel_sigma_from_tracker=True)
    fixed = relalt.Pipeline(K, render.length)
    rs = _track(render)
    for p in (own, fixed):
        for k in range(len(render.images)):
            p.add_telemetry(k / render.fps, euler=render.euler[k], elevation=math.pi / 2,
                            position_ned=render.camera_ned[k])
    n = 0
    for k, img in enumerate(render.images):
        t = k / render.fps
        a = own.start(t, img, render.pixels[0]) if k == 0 else own.process(t, img)
        b = fixed.start(t, img, render.pixels[0]) if k == 0 else fixed.process(t, img)
        assert np.array_equal(a.points, rs[k].points)  # the same tracker
        if not a.has_estimate:
            continue
        assert np.allclose(b.pixel_cov, 0.09 * np.eye(2))
        if k == 0:
            assert np.allclose(a.pixel_cov, 0.09 * np.eye(2))  # the seed: pixel_sigma
            continue
        assert np.allclose(a.pixel_cov, rs[k].position_cov, rtol=1e-12, atol=0)
        e = relalt.estimate(a.points, K, a.C_cv, render.length, a.camera_ned, pixel_cov=a.pixel_cov)
        assert a.altitude_sigma == pytest.approx(e.altitude_sigma, rel=1e-9)
        assert a.altitude_sigma != pytest.approx(b.altitude_sigma, rel=1e-3)
        n += 1
    assert n >= 30
    # Points from elsewhere with their covariance: the same estimate.
    q = relalt.Pipeline(K, render.length, pixel_sigma_from_tracker=True)
    q.add_telemetry(0.0, euler=render.euler[0], elevation=math.pi / 2, position_ned=render.camera_ned[0])
    C = np.array([[[0.04, 0.01], [0.01, 0.09]], [[0.25, 0.0], [0.0, 0.01]]])
    r = q.process_points(0.0, render.pixels[0], C)
    assert np.allclose(r.pixel_cov, C)
    e = relalt.estimate(render.pixels[0], K, r.C_cv, render.length, r.camera_ned, pixel_cov=C)
    assert r.altitude_sigma == pytest.approx(e.altitude_sigma, rel=1e-9)


def test_relalt_run_uses_it_unless_pixel_sigma_is_given(render, tmp_path):
    def run(extra):
        out = tmp_path / ("own" if not extra else "fixed")
        sr.rd.relalt_run(render.folder, render.telemetry, render.intrinsics_yaml, render.length, render.pixels[0],
                         render.fps, str(out), extra)
        with open(out / "frames.csv", newline="") as f:
            rows = [r for r in csv.DictReader(f) if r["altitude"]]
        return np.array([[float(r["pixel_sigma1"]), float(r["pixel_sigma2"])] for r in rows])

    own, fixed = run([]), run(["--pixel-sigma", "0.3"])
    assert np.all(fixed == 0.3)
    assert np.all(own[0] == 0.3)  # the first frame: the seeds, --pixel-sigma's fallback
    assert len(np.unique(own[1:])) > len(own)  # frame by frame, point by point
    assert 0.01 < np.median(own[1:]) < 0.3


def _texture(rng: np.random.Generator, n: int) -> np.ndarray:
    """An n × n random texture (float, mean 128), smooth over ~1.5 px."""
    t = cv2.GaussianBlur(rng.uniform(0, 255, (n, n)).astype(np.float32), (0, 0), 1.5)
    return (t - t.mean()) * 3 + 128


def test_position_cov_says_when_the_window_follows_its_surround_not_the_point():
    """A small textured disk (r 4.5 px, the physical point at its centre) drifting over a static
    textured background: the 21 px key window is mostly background, so the alignment follows the
    background and the point falls behind, 0.06 px a frame. The window's centre disagrees with
    the whole window, and the covariance grows with the error: the error stays inside the 95 %
    ellipse (Mahalanobis ≤ 2.45). Measured: ≤ 1.5 (the centre check left out: up to 28, σ 0.04 px
    against an error of 1.1 px)."""
    rng = np.random.default_rng(3)
    n = 240
    background, layer = _texture(rng, n), _texture(rng, n)
    point, other = np.array([120.0, 120.0]), np.array([60.0, 60.0])
    yy, xx = np.mgrid[0:n, 0:n]

    def frame(d):
        moved = cv2.warpAffine(layer, np.float32([[1, 0, d[0]], [0, 1, d[1]]]), (n, n), flags=cv2.INTER_CUBIC,
                               borderMode=cv2.BORDER_REFLECT)
        a = np.clip(5.0 - np.hypot(xx - point[0] - d[0], yy - point[1] - d[1]), 0, 1)  # the disk, anti-aliased
        return np.clip(background * (1 - a) + moved * a, 0, 255).astype(np.uint8)

    t = relalt.Tracker()
    assert t.init(frame((0, 0)), np.array([point, other])).status == relalt.TrackStatus.ok
    worst_err, z = 0.0, []
    for k in range(1, 25):
        d = np.array([0.06 * k, 0.03 * k])
        r = t.update(frame(d))
        assert r.states[0] != relalt.PointState.lost
        C = np.array(r.position_cov[0])
        e = np.array(r.points[0]) - (point + d)
        worst_err = max(worst_err, float(np.linalg.norm(e)))
        z.append(math.sqrt(e @ np.linalg.solve(C, e)))
    assert worst_err > 0.5  # the premise: the point is not followed
    assert max(z) <= 2.45, np.round(z, 2)


@pytest.mark.parametrize("pair", list(rd.CUBE_PAIRS))
def test_sigma_h_covers_the_real_cube(visp_cube, pair):
    """ViSP's cube/ (80 real frames), each click pair tracked from the detected dot centres, h
    against the PnP h, σ_h from position_cov: |Δh| ≤ 2σ_h in ≥ 90 % of the frames, and σ_h not
    inflated to get there (median |Δh|/σ_h ≥ 0.15, which a σ_h twice as wide fails on two pairs;
    a calibrated normal gives 0.67). Measured: 100 / 100 / 96.2 %, medians 0.17 / 0.33 / 0.52.
    The diagonal's dots sit at the face's corners, whose windows straddle the cube's edge:
    without the centre check it covered 61 % (median 1.68)."""
    cube = visp_cube
    idx = list(rd.CUBE_PAIRS[pair])
    K = rd.intrinsics(cube.K, cube.dist)
    t = relalt.Tracker()
    t.init(cube.images[0], cube.centres[0, idx])
    z = []
    for k in range(1, len(cube.images)):
        r = t.update(cube.images[k])
        assert r.both_measured
        e = relalt.estimate(np.array(r.points), K, cube.C_cv[k], cube.pair_length(idx),
                            pixel_cov=np.array(r.position_cov))
        z.append(abs(e.altitude - cube.h[k]) / e.altitude_sigma)
    z = np.array(z)
    assert np.mean(z <= 2) >= 0.9, np.mean(z <= 2)
    assert np.median(z) >= 0.15, np.median(z)


def _one_frame_sigma_ratio(smooth_px: float, amplitude: float, trials: int, seed: int) -> float:
    """√(mean tr C / mean |e|²) over `trials` independent two-frame tracks: a textured scene, the
    second frame shifted by a random sub-pixel amount plus a fresh random field of `amplitude`
    grey levels rms (Gaussian-smoothed over `smooth_px`, white at 0). 1 is calibrated."""
    rng = np.random.default_rng(seed)
    n = 200
    pts = np.array([[80.0, 90.0], [120.0, 110.0]])
    err2, var = [], []
    for _ in range(trials):
        scene = _texture(rng, n)
        d = rng.uniform(-0.5, 0.5, 2)
        moved = cv2.warpAffine(scene, np.float32([[1, 0, d[0]], [0, 1, d[1]]]), (n, n), flags=cv2.INTER_CUBIC,
                               borderMode=cv2.BORDER_REFLECT)
        field = rng.normal(0, 1, (n, n)).astype(np.float32)
        if smooth_px > 0:
            field = cv2.GaussianBlur(field, (0, 0), smooth_px)
        field *= amplitude / field.std()
        t = relalt.Tracker()
        t.init(np.clip(scene, 0, 255).astype(np.uint8), pts)
        r = t.update(np.clip(moved + field, 0, 255).astype(np.uint8))
        for i in range(2):
            assert r.states[i] != relalt.PointState.lost
            e = np.array(r.points[i]) - (pts[i] + d)
            err2.append(e @ e)
            var.append(np.trace(np.array(r.position_cov[i])))
    return math.sqrt(np.mean(var) / np.mean(err2))


def test_a_smooth_misfit_is_noise_not_the_window_following_its_surroundings():
    """The centre check's noise: a misfit smooth across neighbouring samples (a blob changing shape
    under perspective, JPEG's blocks, here a random field smoothed over 2 px) moves the centre's
    7×7 estimate several times more than white noise of the same variance would, with the point
    right. Taken for the window following its surroundings, it made σ 2.07× the error here
    (1.93–2.17 over seeds 8–11; white noise 1.12); from the residual's products between
    neighbouring samples, 1.61 (1.51–1.74) and 0.97 for white noise: still wider than the error
    under a smooth misfit, never narrower."""
    assert 0.75 <= _one_frame_sigma_ratio(0.0, 3.0, 300, 7) <= 1.35
    assert 1.0 <= _one_frame_sigma_ratio(2.0, 6.0, 300, 7) <= 1.85
