"""Property tests (hypothesis): invariants of the estimator over randomly drawn scenes.

Deterministic in CI: derandomize=True (the examples are a function of the test alone), no example
database, and a bounded number of examples (RELALT_HYPOTHESIS_EXAMPLES, default 60, e.g. 5000 for
a long local run).

A scene: intrinsics (with or without OpenCV distortion), a camera attitude from Euler and gimbal
angles (mostly looking down), a camera 20–400 m above level ground, and a target of length
0.5–30 m lying on the ground inside the image; its two pixels come from Intrinsics.project.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Tuple

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import relalt

S = relalt.Status
PROPS = settings(
    derandomize=True,
    database=None,
    deadline=None,
    max_examples=int(os.environ.get("RELALT_HYPOTHESIS_EXAMPLES", "60")),
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)


def f(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


@dataclass
class Scene:
    K: relalt.Intrinsics
    angles: Tuple[float, float, float, float, float]  # roll, pitch, yaw, azimuth, elevation
    C: np.ndarray
    camera: np.ndarray
    P: np.ndarray
    Q: np.ndarray
    length: float
    pixels: np.ndarray  # (2, 2)
    size: Tuple[int, int]

    @property
    def h(self) -> float:
        return -self.camera[2]


@st.composite
def scenes(draw, distorted: bool | None = None) -> Scene:
    W, H = draw(st.sampled_from([(640, 480), (1280, 720), (1920, 1080), (4000, 3000)]))
    fx = draw(f(0.8, 2.0)) * W  # a field of view up to ~64°: the lens model is monotone in the image
    fy = fx * draw(f(0.98, 1.02))
    cx = W / 2 - 0.5 + draw(f(-0.03, 0.03)) * W
    cy = H / 2 - 0.5 + draw(f(-0.03, 0.03)) * H
    if distorted is None:
        distorted = draw(st.booleans())
    dist = (draw(f(-0.15, 0.15)), draw(f(-0.03, 0.03)), draw(f(-5e-4, 5e-4)), draw(f(-5e-4, 5e-4)),
            draw(f(-0.005, 0.005))) if distorted else (0, 0, 0, 0, 0)
    K = relalt.Intrinsics(fx, fy, cx, cy, dist)
    angles = (draw(f(-0.3, 0.3)), draw(f(-0.3, 0.3)), draw(f(-math.pi, math.pi)), draw(f(-0.4, 0.4)),
              draw(f(0.9, math.pi / 2)))
    C = relalt.camera_from_ned(*angles)
    camera = np.array([draw(f(-500, 500)), draw(f(-500, 500)), -draw(f(20, 400))])
    # The target's centre: where the ray through a pixel well inside the image meets the ground.
    u0, v0 = draw(f(0.2, 0.8)) * W, draw(f(0.2, 0.8)) * H
    ray = C.T @ K.unproject([u0, v0])
    assume(ray[2] > 0.2)  # well below the horizon
    centre = camera + ray * (-camera[2] / ray[2])
    length = draw(f(0.5, 30))
    theta = draw(f(-math.pi, math.pi))
    half = 0.5 * length * np.array([math.cos(theta), math.sin(theta), 0.0])
    P, Q = centre - half, centre + half
    pixels = K.project((C @ (np.array([P, Q]) - camera).T).T)
    assume(np.isfinite(pixels).all())
    assume(((pixels >= 0) & (pixels <= [W - 1, H - 1])).all())
    assume(np.linalg.norm(pixels[0] - pixels[1]) > 3.0)  # at least a few pixels long
    return Scene(K, angles, C, camera, P, Q, length, pixels, (W, H))


def est(sc: Scene, **kw) -> relalt.Estimate:
    args = dict(pixels=sc.pixels, intrinsics=sc.K, C_cv=sc.C, length=sc.length, camera_ned=sc.camera)
    args.update(kw)
    return relalt.estimate(**args)


def yaw_matrix(psi: float) -> np.ndarray:
    """R(ψ): turns NED vectors by ψ about the vertical (down) axis (north towards east)."""
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@PROPS
@given(scenes())
def test_project_then_estimate_round_trips(sc):
    e = est(sc)
    assert e.status == S.ok
    assert e.altitude == pytest.approx(sc.h, rel=1e-8)
    np.testing.assert_allclose(e.points_ned, [sc.P, sc.Q], rtol=0, atol=1e-8 * sc.h + 1e-9)
    np.testing.assert_allclose(e.centroid_ned, 0.5 * (sc.P + sc.Q), rtol=0, atol=1e-8 * sc.h + 1e-9)
    np.testing.assert_allclose(e.depths, [np.linalg.norm(sc.P - sc.camera), np.linalg.norm(sc.Q - sc.camera)],
                               rtol=1e-8)
    # The ground under the target, and flat-earth localization with the estimated altitude.
    assert relalt.ground_elevation(1000.0, e.altitude) == pytest.approx(1000.0 - sc.h, rel=1e-10)
    np.testing.assert_allclose(relalt.localize_flat(sc.pixels[0], sc.K, sc.C, e.altitude, sc.camera),
                               e.points_ned[0], rtol=0, atol=1e-9 * sc.h)


@PROPS
@given(st.lists(scenes(), min_size=1, max_size=6), st.lists(st.integers(0, 4), min_size=6, max_size=6))
def test_batch_equals_single(scs, corrupt):
    """estimate_batch equals estimate() frame by frame, bit for bit, failed frames included."""
    px = np.array([s.pixels for s in scs])
    Cs = np.array([s.C for s in scs])
    L = np.array([s.length for s in scs])
    cam = np.array([s.camera for s in scs])
    K = scs[0].K  # one camera for the batch
    for i, c in enumerate(corrupt[: len(scs)]):  # some frames made bad in different ways
        if c == 1:
            px[i, 0, 1] = np.nan
        elif c == 2:
            px[i, 1] = px[i, 0]
        elif c == 3:
            Cs[i] *= 1.001
    b = relalt.estimate_batch(px, K, Cs, L, cam)
    for i in range(len(scs)):
        try:
            e = relalt.estimate(px[i], K, Cs[i], L[i], cam[i])
            want = (S.ok, e.altitude, e.depths, e.points_ned, e.centroid_ned)
        except ValueError as err:  # GeometryError included: the batch gives the status and NaN
            st_ = getattr(err, "status", None)
            assert b.status[i] != S.ok and (st_ is None or b.status[i] == st_)
            assert np.isnan(b.altitude[i]) and np.isnan(b.points_ned[i]).all()
            continue
        assert b.status[i] == want[0]
        assert b.altitude[i] == want[1]
        np.testing.assert_array_equal(b.depths[i], want[2])
        np.testing.assert_array_equal(b.points_ned[i], want[3])
        np.testing.assert_array_equal(b.centroid_ned[i], want[4])
    # Shared rotation and length (stride 0) equal the per-frame arrays holding copies.
    b1 = relalt.estimate_batch(px, K, Cs[0], L[0], cam[0])
    b2 = relalt.estimate_batch(px, K, np.repeat(Cs[:1], len(scs), 0), np.repeat(L[:1], len(scs)),
                               np.repeat(cam[:1], len(scs), 0))
    np.testing.assert_array_equal(b1.status, b2.status)
    np.testing.assert_array_equal(b1.points_ned, b2.points_ned)


@PROPS
@given(scenes(), f(1e-3, 1e3))
def test_altitude_scales_linearly_with_length(sc, k):
    e, ek = est(sc), est(sc, length=k * sc.length)
    assert ek.status == S.ok
    assert ek.altitude == pytest.approx(k * e.altitude, rel=1e-13)
    np.testing.assert_allclose(ek.depths, k * e.depths, rtol=1e-13)
    # (points − camera loses ~ε·|camera| to cancellation)
    np.testing.assert_allclose(ek.points_ned - sc.camera, k * (e.points_ned - sc.camera), rtol=1e-12,
                               atol=1e-13 * (np.abs(sc.camera).max() + k * sc.h))


@PROPS
@given(scenes(), f(-math.pi, math.pi))
def test_turning_the_whole_scene_about_the_vertical_leaves_h_unchanged(sc, psi):
    """Yaw of camera and target together: the image is the same, so h is the same and the fix
    turns with the scene."""
    R = yaw_matrix(psi)
    roll, pitch, yaw, az, el = sc.angles
    C_turned = relalt.camera_from_ned(roll, pitch, yaw + psi, az, el)
    np.testing.assert_allclose(C_turned, sc.C @ R.T, atol=1e-14)  # the same statement, as matrices
    e = est(sc)
    et = est(sc, C_cv=C_turned, camera_ned=R @ sc.camera)
    assert et.status == S.ok
    assert et.altitude == pytest.approx(e.altitude, rel=1e-12)
    np.testing.assert_allclose(et.points_ned, (R @ e.points_ned.T).T, rtol=0, atol=1e-9 * (sc.h + 500))
    # And the turned target really is where the turned camera sees it.
    np.testing.assert_allclose(et.points_ned, (R @ np.array([sc.P, sc.Q]).T).T, rtol=0, atol=1e-7 * (sc.h + 500))


@PROPS
@given(scenes(), f(-1e4, 1e4), f(-1e4, 1e4), f(-1e3, 1e3))
def test_moving_the_camera_moves_the_fix_by_the_same_vector(sc, dx, dy, dz):
    d = np.array([dx, dy, dz])
    e, em = est(sc), est(sc, camera_ned=sc.camera + d)
    assert em.altitude == e.altitude  # h does not depend on where the camera is
    np.testing.assert_array_equal(em.depths, e.depths)
    scale = np.abs(sc.camera).max() + np.abs(d).max() + sc.h
    np.testing.assert_allclose(em.points_ned, e.points_ned + d, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(em.centroid_ned, e.centroid_ned + d, rtol=0, atol=1e-12 * scale)


@PROPS
@given(scenes())
def test_swapping_the_pixels_swaps_the_points(sc):
    e, es = est(sc), est(sc, pixels=sc.pixels[::-1])
    assert es.altitude == e.altitude
    np.testing.assert_array_equal(es.points_ned, e.points_ned[::-1])


@PROPS
@given(scenes(), f(-0.49, 0.49), f(-0.49, 0.49))
def test_pixel_bearing_pixel_round_trip(sc, a, b):
    W, H = sc.size
    uv = np.array([(0.5 + a) * (W - 1), (0.5 + b) * (H - 1)])
    bearing = sc.K.unproject(uv)
    assert abs(np.linalg.norm(bearing) - 1) < 1e-14 and bearing[2] > 0
    np.testing.assert_allclose(sc.K.project(bearing), uv, rtol=0, atol=1e-8)
    np.testing.assert_allclose(sc.K.project(3.7 * bearing), uv, rtol=0, atol=1e-8)  # any scale


@PROPS
@given(scenes(), f(-math.pi, math.pi), f(1.05, 1.5))
def test_tilted_plane_round_trips(sc, heading, slope):
    """A target on a plane of known normal (a slope): h is the distance to that plane along n."""
    n = np.array([math.sin(slope - 1.0) * math.cos(heading), math.sin(slope - 1.0) * math.sin(heading),
                  math.cos(slope - 1.0)])
    # The plane through the target's centre with normal n; the target's ends moved into it.
    centre = 0.5 * (sc.P + sc.Q)
    e1 = np.cross(n, [1.0, 0, 0])
    e1 /= np.linalg.norm(e1)
    P, Q = centre - 0.5 * sc.length * e1, centre + 0.5 * sc.length * e1
    pixels = sc.K.project((sc.C @ (np.array([P, Q]) - sc.camera).T).T)
    W, H = sc.size
    assume(np.isfinite(pixels).all() and ((pixels >= 0) & (pixels <= [W - 1, H - 1])).all())
    assume(np.linalg.norm(pixels[0] - pixels[1]) > 3.0)
    e = est(sc, pixels=pixels, plane_normal_ned=n)
    assert e.altitude == pytest.approx(float(n @ (centre - sc.camera)), rel=1e-7)
    np.testing.assert_allclose(e.points_ned, [P, Q], rtol=0, atol=1e-7 * sc.h)
