"""relalt.estimate_shape / estimate_shape_batch: N known points against cv2.projectPoints, the
two-point case against relalt.estimate, the batch against single calls, and bad input."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

import relalt

K = relalt.Intrinsics(1000.0, 1002.0, 639.5, 479.5)


def project(C_cv, p_c, X):
    rvec, _ = cv2.Rodrigues(np.asarray(C_cv, dtype=np.float64))
    tvec = -np.asarray(C_cv) @ np.asarray(p_c)
    img, _ = cv2.projectPoints(np.asarray(X, dtype=np.float64).reshape(-1, 1, 3), rvec, tvec,
                               K.camera_matrix, np.array(K.distortion))
    return img.reshape(-1, 2)


def look_at(axis, rng):
    """C_cv with the optical axis along `axis` (NED) and a random roll about it."""
    z = axis / np.linalg.norm(axis)
    x = rng.normal(size=3)
    x -= x @ z * z
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z])


def scene(rng, n, h=None):
    """Camera h above level ground, N points (a jittered polygon ~150 px across) near the aim point."""
    h = rng.uniform(3, 200) if h is None else h
    p_c = np.array([rng.uniform(-50, 50), rng.uniform(-50, 50), -h])
    axis = np.array([*rng.normal(scale=0.3, size=2), 1.0])
    C = look_at(axis, rng)
    G = p_c + axis / axis[2] * h
    t = 2 * np.pi * (np.arange(n) + rng.uniform(-0.2, 0.2, n)) / n
    r = 0.15 * h * rng.uniform(0.8, 1.2, n)
    shape = np.stack([r * np.cos(t), r * np.sin(t)], 1)
    X = G + np.column_stack([shape, np.zeros(n)])
    return C, p_c, h, shape, X, project(C, p_c, X)


def test_matches_projection_oracle(rng):
    worst = 0.0
    for k in range(300):
        n = 2 + k % 7
        C, p_c, h, shape, X, px = scene(rng, n)
        e = relalt.estimate_shape(px, K, C, shape, camera_ned=p_c)
        assert e.ok and e.n_points == n and e.n_pairs == n * (n - 1) // 2
        worst = max(worst, abs(e.altitude / h - 1), np.abs(e.points_ned - X).max() / h)
        np.testing.assert_allclose(e.centroid_ned, X.mean(0), rtol=0, atol=1e-9 * h)
        assert np.isnan(e.altitude_sigma)  # no noise arguments: unknown, not zero
    assert worst <= 1e-9


def test_two_points_are_estimate(rng):
    for _ in range(50):
        C, p_c, h, shape, X, px = scene(rng, 2)
        l = float(np.linalg.norm(shape[0] - shape[1]))
        ref = relalt.estimate(px, K, C, l, p_c, pixel_sigma=0.5, attitude_cov=np.eye(3) * 1e-5)
        e = relalt.estimate_shape(px, K, C, shape, camera_ned=p_c, pixel_sigma=0.5, attitude_cov=np.eye(3) * 1e-5)
        # From the shape's points l is Eigen's norm (numpy's may differ by an ulp): equal to 1e-15.
        assert e.altitude == pytest.approx(ref.altitude, rel=1e-15)
        np.testing.assert_allclose(e.points_ned, ref.points_ned, rtol=1e-15, atol=1e-15 * h)
        np.testing.assert_allclose(e.altitude_sigma, ref.altitude_sigma, rtol=1e-9)
        assert e.dof == 0 and e.p_value == 1.0
        d = relalt.estimate_shape(px, K, C, distances=[(1, 0, l)], camera_ned=p_c)
        assert d.altitude == ref.altitude  # the same l: estimate() itself, bit for bit
        np.testing.assert_array_equal(d.points_ned, ref.points_ned)


def test_distances_and_shape_agree(rng):
    C, p_c, h, shape, X, px = scene(rng, 4, h=30.0)
    pairs = [(i, j, np.linalg.norm(shape[i] - shape[j])) for i in range(4) for j in range(i + 1, 4)]
    a = relalt.estimate_shape(px, K, C, shape, camera_ned=p_c, pixel_sigma=0.5)
    b = relalt.estimate_shape(px, K, C, distances=pairs, camera_ned=p_c, pixel_sigma=0.5)
    assert a.altitude == pytest.approx(b.altitude, rel=1e-12)
    # Only the four sides (a rectangle's length and width): still h, fewer checks.
    sides = [pairs[0], pairs[3], pairs[5], pairs[2]]
    c = relalt.estimate_shape(px, K, C, distances=sides, camera_ned=p_c, pixel_sigma=0.5)
    assert c.n_pairs == 4 and c.dof == 3 and c.altitude == pytest.approx(30.0, rel=1e-9)


def test_chi_square_flags_swapped_corners_and_the_gate_raises(rng):
    C, p_c, h, shape, X, px = scene(rng, 4, h=40.0)
    noisy = px + rng.normal(scale=0.3, size=px.shape)
    good = relalt.estimate_shape(noisy, K, C, shape, camera_ned=p_c, pixel_sigma=0.3)
    assert good.dof == 4 and good.p_value > 1e-3  # 2N - 4: four planar corners
    swapped = noisy[[0, 2, 1, 3]]
    bad = relalt.estimate_shape(swapped, K, C, shape, camera_ned=p_c, pixel_sigma=0.3)
    assert bad.p_value < 1e-9 and bad.chi2 > 50
    with pytest.raises(relalt.GeometryError) as err:
        relalt.estimate_shape(swapped, K, C, shape, camera_ned=p_c, pixel_sigma=0.3, min_p_value=1e-3)
    assert err.value.status == relalt.Status.inconsistent_shape


def test_batch_is_the_single_call(rng):
    frames = [scene(rng, 5, h=25.0) for _ in range(20)]
    shape = frames[0][3]
    C = np.stack([f[0] for f in frames])
    P = np.stack([f[1] for f in frames])
    # Every frame shows the first frame's shape (its pixels reprojected for that frame's pose).
    px = []
    for Ck, pk, *_ in frames:
        axis = Ck[2]
        G = pk + axis / axis[2] * 25.0
        px.append(project(Ck, pk, G + np.column_stack([shape, np.zeros(5)])))
    px = np.stack(px)
    px[3, 1] = np.nan  # a failing frame: its status, NaN, no exception
    b = relalt.estimate_shape_batch(px, K, C, shape, camera_ned=P, pixel_sigma=0.4)
    assert b.status[3] == int(relalt.Status.non_finite_input) and np.isnan(b.altitude[3])
    assert b.ok.sum() == 19 and b.points_ned.shape == (20, 5, 3)
    for k in range(20):
        if k == 3:
            continue
        e = relalt.estimate_shape(px[k], K, C[k], shape, camera_ned=P[k], pixel_sigma=0.4)
        assert b.altitude[k] == e.altitude and b.altitude_sigma[k] == e.altitude_sigma
        np.testing.assert_array_equal(b.points_ned[k], e.points_ned)
        assert b.chi2[k] == e.chi2 and b.dof[k] == e.dof and b.p_value[k] == e.p_value
        assert b.altitude[k] == pytest.approx(25.0, rel=1e-9)


@pytest.mark.parametrize("kwargs, message", [
    (dict(pixels=np.zeros((1, 2))), "pixels: a known shape needs 2 to 8 points, got 1"),
    (dict(pixels=np.zeros((9, 2))), "pixels: a known shape needs 2 to 8 points, got 9"),
    (dict(pixels=np.zeros((4, 3))), "pixels must have shape (N, 2)"),
    (dict(shape=np.zeros((3, 2))), "shape must have shape (4, 2)"),
    (dict(shape=None), "give shape (N, 2) points [m] or distances"),
    (dict(distances=[(0, 1, 1.0)]), "exactly one"),
    (dict(shape=[[0, 0], [1, 0], [2, 0], [3, 0]]), "shape: the points are all collinear"),
    (dict(shape=[[0, 0], [1, 0], [1, 0], [0, 1]]), "shape: points 1 and 2 coincide"),
    (dict(pixel_sigma=-1.0), "pixel_sigma must be >= 0"),
    (dict(pixel_cov=[[1, 2], [2, 1]]), "pixel_cov must be a symmetric positive semi-definite"),
    (dict(pixel_sigma=np.ones((3, 2))), "pixel_sigma must have shape () (a scalar), (2,) or (4, 2)"),
    (dict(scale_sigma=-0.1), "scale_sigma must be >= 0"),
    (dict(min_p_value=0.01), "min_p_value needs a noise model"),
    (dict(min_p_value=1.0, pixel_sigma=1.0), "min_p_value must be in [0, 1)"),
])
def test_bad_arguments_are_named(rng, kwargs, message):
    C, p_c, h, shape, X, px = scene(rng, 4)
    args = dict(pixels=px, intrinsics=K, C_cv=C, shape=shape)
    args.update(kwargs)
    if "distances" in kwargs:
        args["shape"] = shape
    with pytest.raises(ValueError) as err:
        relalt.estimate_shape(**args)
    assert message in str(err.value)


@pytest.mark.parametrize("rows, message", [
    ([(0, 1, 1.0), (1, 2.5, 1.0)], "distances[1]: point indices must be integers in [0, 3), got 2.5"),
    ([(0, 1, 1.0), (1, 3, 1.0)], "distances[1]: point indices must be integers in [0, 3), got 3"),
    ([(0, 1, 1.0), (2, 2, 1.0)], "distances[1]: a distance joins two different points, got (2, 2)"),
    ([(0, 1, 1.0), (1, 2, 1.0), (1, 0, 2.0)], "distances[2]: the pair (0, 1) is given twice"),
    ([(0, 1, 1.0), (1, 2, 0.0)], "distances[1]: the length must be > 0, got 0"),
    ([(0, 1, 1.0)], "distances: point 2 is in no pair"),
    (np.zeros((0, 3)), "distances must have shape (M, 3)"),
])
def test_bad_distances_are_named(rng, rows, message):
    C, p_c, h, shape, X, px = scene(rng, 3)
    with pytest.raises(ValueError) as err:
        relalt.estimate_shape(px, K, C, distances=rows)
    assert message in str(err.value)


def test_degenerate_geometry_raises_geometry_error(rng):
    C, p_c, h, shape, X, px = scene(rng, 4)
    dup = px.copy()
    dup[2] = dup[0]
    with pytest.raises(relalt.GeometryError) as err:
        relalt.estimate_shape(dup, K, C, shape)
    assert err.value.status == relalt.Status.coincident_points
    with pytest.raises(ValueError, match="C_cv"):
        relalt.estimate_shape(px, K, 2 * C, shape)
    with pytest.raises(TypeError, match="intrinsics"):
        relalt.estimate_shape(px, "K", C, shape)
    with pytest.raises(TypeError, match="unexpected keyword argument 'pixel_sigmas'"):
        relalt.estimate_shape(px, K, C, shape, pixel_sigmas=1.0)


def test_readme_known_shape_example_runs(capsys):
    import pathlib
    import re

    readme = pathlib.Path(__file__).resolve().parents[2] / "README.md"
    code = re.search(r"## Known shapes and markers\n.*?```python\n(.*?)```", readme.read_text(), re.S).group(1)
    exec(compile(code, "README.md", "exec"), {})
    expected = re.search(r"# (h = 20.00 .*)\n", code).group(1)
    assert capsys.readouterr().out.strip() == expected
