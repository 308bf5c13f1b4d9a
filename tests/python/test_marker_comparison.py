"""bench/marker_comparison.py --quick: the comparison runs, prints its tables,
and what docs/marker-comparison.md concludes holds on the quick run: with an exact attitude the
corners' known shape beats PnP from 50 px, PnP beats it at 200 px with a 2° attitude error, the
rendered truth is exact, and the real photo reproduces the measured figures."""

from __future__ import annotations

import importlib.util
import math
import os
import sys

import numpy as np
import pytest

BENCH = os.path.join(os.path.dirname(__file__), "..", "..", "bench", "marker_comparison.py")


def load_bench():
    spec = importlib.util.spec_from_file_location("marker_comparison", BENCH)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def bench():
    return load_bench()


@pytest.fixture(scope="module")
def quick(bench):
    return bench.main(["--quick"])


def median(r, size, sigma, method):
    return r.cells[(size, sigma, method)].median()


def test_rendered_truth_is_exact(bench):
    """The frame's truth is the homography's: relalt and IPPE on the exact corners give h to 1e-9
    (ITERATIVE's Levenberg–Marquardt stops at ~1e-7)."""
    scene = bench.ground_texture()
    rng = np.random.default_rng(3)
    for nadir in (True, False):
        f = bench.render(*scene, 60, rng, nadir)
        side = np.linalg.norm(f.corners - np.roll(f.corners, -1, axis=0), axis=1).mean()
        assert abs(side - 60) < 0.5
        hs = bench.heights(f.corners, bench.CAMERA, f.C_cv, bench.SIDE, 0.0)
        for m in bench.METHODS:
            assert abs(hs[m] - f.h) < (1e-6 if m == "iterative" else 1e-9) * f.h, (m, hs[m], f.h)


def test_quick_run_prints_both_tables(quick, capsys):
    # the fixture ran before capsys: print again to check the table layout
    bench = sys.modules["marker_comparison"]
    r, p = quick
    bench.print_rendered(r)
    bench.print_photo(p)
    out = capsys.readouterr().out
    assert "| size px | found | corner err px | σ att ° | shape | shape_ls | ippe | iterative | two |" in out
    assert "σ att 2°:" in out and "| relalt default | 0 |" in out and "| cv2 APRILTAG (+0.5) | 2 |" in out


def test_markers_are_found_from_50_px_and_corners_are_subpixel(quick):
    r, _ = quick
    for size in (50, 100, 200):
        assert r.found[size] == 1.0, size
        assert r.corner_err[size] < 0.15, (size, r.corner_err[size])
    assert r.found[10] <= r.found[20] <= r.found[50]


def test_with_an_exact_attitude_the_known_shape_beats_pnp_from_50_px(quick):
    r, _ = quick
    for size in (50, 100, 200):
        assert median(r, size, 0.0, "shape") < median(r, size, 0.0, "ippe"), size
        assert median(r, size, 0.0, "shape") < median(r, size, 0.0, "iterative"), size
        # four corners are more measurements than two
        assert median(r, size, 0.0, "shape") < median(r, size, 0.0, "two"), size


def test_with_a_2_degree_attitude_error_pnp_wins_at_200_px(quick):
    r, _ = quick
    assert median(r, 200, 2.0, "ippe") < median(r, 200, 2.0, "shape")
    # relalt degrades with attitude noise; PnP's error does not depend on it (same corners)
    assert median(r, 200, 2.0, "shape") > 3 * median(r, 200, 0.0, "shape")
    assert median(r, 200, 2.0, "ippe") == median(r, 200, 0.0, "ippe")


def test_real_photo_reproduces_the_measured_figures(quick):
    _, p = quick
    shape, ippe = p[("relalt", 0.0, "shape")], p[("relalt", 0.0, "ippe")]
    assert shape.shape == (12 * 5,) and ippe.shape == (12 * 5,)  # 12 tags x 5 draws (σ 0: all alike)
    # docs/marker-comparison.md, relalt's corners: shape 0.165 % / 0.534 %, IPPE_SQUARE 0.509 % / 1.651 %
    assert abs(np.median(shape) - 0.00165) < 0.0002 and abs(shape.max() - 0.00534) < 0.0005
    assert abs(np.median(ippe) - 0.00509) < 0.0003 and abs(ippe.max() - 0.01651) < 0.0005
    # the figures first quoted, on OpenCV's own CORNER_REFINE_APRILTAG corners, plain least squares:
    # shape 0.054 % / 0.32 %, IPPE_SQUARE 0.50 % / 1.66 %
    ls, raw = p[("cv2", 0.0, "shape_ls")], p[("cv2", 0.0, "ippe")]
    assert abs(np.median(ls) - 0.00054) < 0.0001 and abs(ls.max() - 0.0032) < 0.0003
    assert abs(np.median(raw) - 0.0050) < 0.0003 and abs(raw.max() - 0.0166) < 0.0005
    # the published corners in their own convention agree with the published poses (they made them)
    assert np.median(p[("published", 0.0, "shape_ls")]) < 0.0003
    # attitude noise: relalt degrades, PnP does not see it
    assert np.median(p[("relalt", 2.0, "shape")]) > 2 * np.median(shape)
    np.testing.assert_array_equal(p[("relalt", 2.0, "ippe")], ippe)


def test_crossover_words(bench):
    """crossover() reads the medians: a cell per size where IPPE starts to win."""
    r = bench.Rendered(found={}, corner_err={}, cells={}, frames=1)
    for s, (a, b) in zip(bench.SIZES_PX, [(1, 2), (1, 2), (2, 1), (2, 1), (2, 1)]):
        r.cells[(s, 0.5, "shape")] = bench.Cell([a])
        r.cells[(s, 0.5, "ippe")] = bench.Cell([b])
    assert bench.crossover(r, 0.5) == "shape below 50 px, ippe from 50 px"
    assert math.isnan(bench.Cell().median())


def test_too_few_poses_is_refused(bench, capsys):
    with pytest.raises(SystemExit):
        bench.main(["--poses", "1"])
    assert "--poses must be >= 2" in capsys.readouterr().err
