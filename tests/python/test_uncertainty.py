"""relalt.estimate's noise arguments: analytic Jacobian vs central differences, a Monte Carlo check
of the predicted σ_h and centroid covariance from nadir to 60° off-nadir, and argument errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

import relalt

DEG = math.pi / 180
K = relalt.Intrinsics(1000, 1010, 960.5, 539.5)
KD = relalt.Intrinsics(900, 910, 640.3, 359.6, (-0.1, 0.02, 1e-4, -2e-4, 0.0))


def expm(w):
    """Exp([w]x) by Rodrigues."""
    w = np.asarray(w, dtype=float)
    a = np.linalg.norm(w)
    if a == 0:
        return np.eye(3)
    k = w / a
    S = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(a) * S + (1 - math.cos(a)) * S @ S


def project(K, C, p_c, X):
    x = C @ (np.asarray(X, float) - p_c)
    return np.asarray(K.project(x))


def look_at(p_c, target, roll=0.0, pitch=0.0):
    r = np.asarray(target, float) - p_c
    horiz = math.hypot(r[0], r[1])
    yaw = math.atan2(r[1], r[0]) if horiz > 1e-9 else 0.3
    return relalt.camera_from_ned(roll, pitch, yaw, 0.0, math.atan2(r[2], horiz))


def outputs(px, K, C, l, p_c, dz):
    """y = (h, λ1, λ2, P, Q, centroid) at inputs perturbed by dz (u1 v1 u2 v2 δθ l p_c)."""
    Cp = C @ expm(-dz[4:7])  # C_cv_true = C_cv·Exp(−[δθ]×)
    e = relalt.estimate(px + dz[:4].reshape(2, 2), K, Cp, l + dz[7], camera_ned=p_c + dz[8:11])
    return np.concatenate([[e.altitude], e.depths, e.points_ned.ravel(), e.centroid_ned])


def test_no_noise_argument_means_unknown_covariance():
    p_c = np.array([0.0, 0.0, -50.0])
    C = look_at(p_c, (20, 0, 0))
    e = relalt.estimate([[900, 500], [1000, 560]], K, C, 3.0, camera_ned=p_c)
    assert isinstance(e, relalt.Estimate) and isinstance(e, relalt.EstimateWithCovariance)
    assert math.isnan(e.altitude_sigma)
    assert np.isnan(e.centroid_cov).all() and np.isnan(e.points_cov).all() and np.isnan(e.depths_cov).all()
    assert np.isfinite(e.jacobian).all() and e.jacobian.shape == (12, 11)
    # Any noise argument, even zero, makes the covariance known.
    z = relalt.estimate([[900, 500], [1000, 560]], K, C, 3.0, camera_ned=p_c, length_sigma=0.0)
    assert z.altitude_sigma == 0.0 and (z.centroid_cov == 0).all()


def test_jacobian_matches_central_differences(rng):
    worst = 0.0
    for i in range(60):
        Kx = KD if i % 2 else K
        C = relalt.camera_from_ned(rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4), rng.uniform(-np.pi, np.pi),
                                   rng.uniform(-np.pi, np.pi), rng.uniform(30, 90) * DEG)
        p_c = np.array([rng.uniform(-50, 50), rng.uniform(-50, 50), -math.exp(rng.uniform(math.log(5), math.log(300)))])
        axis = C.T @ [0, 0, 1]
        c = p_c + axis * (-p_c[2] / axis[2])
        d = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), 0])
        d /= np.linalg.norm(d)
        l = 0.1 * -p_c[2]
        px = np.array([project(Kx, C, p_c, c + 0.5 * l * d), project(Kx, C, p_c, c - 0.5 * l * d)])
        e = relalt.estimate(px, Kx, C, l, camera_ned=p_c)
        steps = np.array([1e-3] * 4 + [1e-6] * 3 + [1e-6 * l] + [1e-3] * 3)
        Jn = np.empty((12, 11))
        for j in range(11):
            dz = np.zeros(11)
            dz[j] = steps[j]
            Jn[:, j] = (outputs(px, Kx, C, l, p_c, dz) - outputs(px, Kx, C, l, p_c, -dz)) / (2 * steps[j])
        blocks = [(0, 2), (2, 4), (4, 7), (7, 8), (8, 11)]
        for r in range(12):
            for a, b in blocks:
                scale = np.abs(e.jacobian[r, a:b]).max()
                err = np.abs(e.jacobian[r, a:b] - Jn[r, a:b]).max()
                rel = err / scale if scale > 0 else (0.0 if err < 1e-9 else 1.0)
                worst = max(worst, rel)
                assert rel < 1e-6, (i, r, a)
    print(f"[uncertainty/py] worst relative Jacobian error: {worst:.2e}")


def noise_kwargs():
    return dict(
        pixel_cov=np.array([[[0.8, 0.2], [0.2, 0.5]], [[1.0, 0.0], [0.0, 1.0]]]),
        angle_sigmas=np.array([0.2, 0.2, 0.5, 0.1, 0.1]) * DEG,
        angles=(2 * DEG, -3 * DEG, 0.7, 0.0, 45 * DEG),
        length_sigma=0.04,
        camera_cov=np.diag([0.09, 0.09, 0.25]),
    )


def chi2_band(k, n):
    """95 % band of the mean of n χ²_k draws (Wilson–Hilferty)."""
    def q(z):
        c = 2 / (9 * k * n)
        return k * n * (1 - c + z * math.sqrt(c)) ** 3 / n
    return q(-1.959964), q(1.959964)


@pytest.mark.parametrize("off_nadir", [0, 20, 40, 60])
def test_monte_carlo_sigma_and_nees(off_nadir):
    rng = np.random.default_rng(9000 + off_nadir)
    N = 10000
    kw = noise_kwargs()
    p_c = np.array([0.0, 0.0, -50.0])
    yaw = 0.7
    c_true = np.array([math.cos(yaw), math.sin(yaw), 0]) * 50 * math.tan(off_nadir * DEG)
    C_true = look_at(p_c, c_true, 2 * DEG, -3 * DEG)
    d = np.array([math.cos(1.1), math.sin(1.1), 0])
    l = 4.0
    px = np.array([project(K, C_true, p_c, c_true + 2 * d), project(K, C_true, p_c, c_true - 2 * d)])
    nominal = relalt.estimate(px, K, C_true, l, camera_ned=p_c, **kw)
    att_cov = relalt.attitude_cov_from_angles(kw["angles"], kw["angle_sigmas"])
    L_px = [np.linalg.cholesky(kw["pixel_cov"][i]) for i in range(2)]
    L_att, L_cam = np.linalg.cholesky(att_cov), np.linalg.cholesky(kw["camera_cov"])
    h = np.empty(N)
    nees = np.empty(N)
    for i in range(N):
        g = rng.standard_normal(11)
        noisy = px + np.array([L_px[0] @ g[0:2], L_px[1] @ g[2:4]])
        C_meas = C_true @ expm(L_att @ g[4:7])
        e = relalt.estimate(noisy, K, C_meas, l + kw["length_sigma"] * g[7], camera_ned=p_c + L_cam @ g[8:11], **kw)
        h[i] = e.altitude
        err = e.centroid_ned - c_true
        nees[i] = err @ np.linalg.solve(e.centroid_cov, err)
    ratio = nominal.altitude_sigma / h.std(ddof=1)
    lo, hi = chi2_band(3, N)
    print(f"[uncertainty/py] off-nadir {off_nadir:2d} deg: sigma_h predicted/sample = {ratio:.4f}, "
          f"centroid NEES = {nees.mean():.4f} (95% band [{lo:.4f}, {hi:.4f}])")
    assert 0.9 < ratio < 1.1
    assert lo < nees.mean() < hi


def test_angle_sigmas_equal_the_attitude_covariance():
    p_c = np.array([0.0, 0.0, -50.0])
    angles = (0.05, -0.02, 0.4, 0.1, 1.1)
    C = relalt.camera_from_ned(*angles)
    px = [[900, 500], [1000, 560]]
    s = np.array([0.3, 0.3, 0.6, 0.1, 0.2]) * DEG
    a = relalt.estimate(px, K, C, 3.0, camera_ned=p_c, angle_sigmas=s, angles=angles)
    J = relalt.attitude_jacobian_angles(*angles)
    b = relalt.estimate(px, K, C, 3.0, camera_ned=p_c, attitude_cov=J @ np.diag(s**2) @ J.T)
    np.testing.assert_allclose(a.centroid_cov, b.centroid_cov, rtol=1e-12, atol=1e-15)
    # Fixed mount: three angles.
    c = relalt.estimate(px, K, C, 3.0, camera_ned=p_c, angle_sigmas=s[:3], angles=angles[:3])
    d = relalt.estimate(px, K, C, 3.0, camera_ned=p_c, angle_sigmas=np.r_[s[:3], 0, 0], angles=angles)
    np.testing.assert_allclose(c.centroid_cov, d.centroid_cov, rtol=1e-12, atol=1e-15)


def test_pixel_noise_follows_the_rule_of_thumb():
    # docs/design.md, The math: near nadir σ_h/h ≈ √2·σ/ℓ_px, ℓ_px = f·l/h.
    K0 = relalt.Intrinsics(1000, 1000, 960, 540)
    C = relalt.camera_from_ned(0, 0, 0, 0, math.pi / 2)
    p_c = np.array([0, 0, -50.0])
    px = np.array([project(K0, C, p_c, (0, -2, 0)), project(K0, C, p_c, (0, 2, 0))])
    e = relalt.estimate(px, K0, C, 4.0, camera_ned=p_c, pixel_sigma=0.7)
    assert e.altitude_sigma / 50 == pytest.approx(math.sqrt(2) * 0.7 / 80, rel=1e-3)
    # Forms of pixel_sigma agree.
    a = relalt.estimate(px, K0, C, 4.0, camera_ned=p_c, pixel_sigma=[0.7, 0.7])
    b = relalt.estimate(px, K0, C, 4.0, camera_ned=p_c, pixel_sigma=[[0.7, 0.7], [0.7, 0.7]])
    c = relalt.estimate(px, K0, C, 4.0, camera_ned=p_c, pixel_cov=np.eye(2) * 0.49)
    for x in (a, b, c):
        np.testing.assert_allclose(x.output_cov, e.output_cov, rtol=1e-12, atol=1e-18)
    assert e.point_covs.shape == (2, 3, 3)
    np.testing.assert_allclose(e.point_covs[1], e.points_cov[3:, 3:])


PX = [[900, 500], [1000, 560]]
C0 = relalt.camera_from_ned(0, 0, 0.3, 0, 1.2)


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        (dict(pixel_sigma=-1.0), ValueError, "pixel_sigma"),
        (dict(pixel_sigma=[1, 2, 3]), ValueError, "pixel_sigma"),
        (dict(pixel_sigma="1"), TypeError, "pixel_sigma"),
        (dict(pixel_sigma=float("nan")), ValueError, "pixel_sigma"),
        (dict(pixel_sigma=1.0, pixel_cov=np.eye(2)), ValueError, "pixel_sigma or pixel_cov"),
        (dict(pixel_cov=np.eye(3)), ValueError, "pixel_cov"),
        (dict(pixel_cov=[[1, 2], [2, 1]]), ValueError, "pixel_cov"),
        (dict(attitude_cov=[[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]), ValueError, "attitude_cov"),
        (dict(attitude_cov=np.eye(2)), ValueError, "attitude_cov"),
        (dict(attitude_cov=np.eye(3), angle_sigmas=[0] * 5, angles=[0] * 5), ValueError, "not both"),
        (dict(angle_sigmas=[0.01] * 5), ValueError, "angles"),
        (dict(angle_sigmas=[0.01] * 4, angles=[0] * 4), ValueError, "angle_sigmas"),
        (dict(angle_sigmas=[0.01] * 5, angles=[0] * 3), ValueError, "angles"),
        (dict(angle_sigmas=[-0.01] * 5, angles=[0] * 5), ValueError, "angle_sigmas"),
        (dict(angles=[0] * 5), ValueError, "angles"),
        (dict(length_sigma=-0.1), ValueError, "length_sigma"),
        (dict(length_sigma="x"), TypeError, "length_sigma"),
        (dict(camera_cov=-np.eye(3)), ValueError, "camera_cov"),
        (dict(camera_cov=[[1, 0, 0], [0, 1, 0], [0, 0, float("inf")]]), ValueError, "camera_cov"),
    ],
)
def test_bad_noise_arguments(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        relalt.estimate(PX, K, C0, 3.0, **kwargs)


def test_noise_arguments_are_keyword_only():
    with pytest.raises(TypeError):
        relalt.estimate(PX, K, C0, 3.0, (0, 0, 0), (0, 0, 1), 1.0)


def test_attitude_helpers_bad_arguments():
    with pytest.raises(ValueError, match="sigmas"):
        relalt.attitude_cov_from_angles([0] * 5, [0.1] * 4)
    with pytest.raises(ValueError, match="angles"):
        relalt.attitude_cov_from_angles([0] * 3, [0.1] * 5)
    with pytest.raises(TypeError, match="yaw"):
        relalt.attitude_jacobian_angles(0, 0, None)


def test_readme_uncertainty_example_runs(capsys):
    import pathlib
    import re

    readme = pathlib.Path(__file__).resolve().parents[2] / "README.md"
    code = re.search(r"## Uncertainty, filtering, telemetry \(Python\)\n\n```python\n(.*?)```",
                     readme.read_text(), re.S).group(1)
    exec(compile(code, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert "h = 50.00 ± 0.79 m, centroid σ = [0.35 0.36 0.94] m" in out
    assert "yaw at capture 120.401 deg, camera N 100.70 m" in out
