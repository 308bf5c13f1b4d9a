"""bench/marker_comparison.py --quick (issue #11, part 3): the comparison runs, prints its tables,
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

import relalt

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
    """The frame's truth is the homography's: PnP and estimate on the exact corners give h to 1e-9."""
    scene = bench.ground_texture()
    rng = np.random.default_rng(3)
    for nadir in (True, False):
        f = bench.render(*scene, 60, rng, nadir)
        side = np.linalg.norm(f.corners - np.roll(f.corners, -1, axis=0), axis=1).mean()
        assert abs(side - 60) < 0.5
        hs = bench.heights(f.corners, bench.CAMERA, f.C_cv, bench.SIDE, 0.0)
        for m in bench.METHODS:
            assert abs(hs[m] - f.h) < 1e-9 * f.h, (m, hs[m], f.h)


def test_quick_run_prints_both_tables(quick, capsys):
    # the fixture ran before capsys: print again to check the table layout
    bench = sys.modules["marker_comparison"]
    r, p = quick
    bench.print_rendered(r)
    bench.print_photo(p)
    out = capsys.readouterr().out
    assert "| size px | found | corner err px | σ att ° | shape | ippe | iterative | two |" in out
    assert "σ att 2°:" in out and "| relalt default | 0 |" in out and "| cv2 APRILTAG raw | 2 |" in out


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
    assert shape.shape == (12,) and ippe.shape == (12,)
    # docs/marker-comparison.md: shape median 0.0XX %, max 0.XX %; IPPE_SQUARE 0.51 % / 1.65 %
    assert np.median(shape) < 0.0015 and shape.max() < 0.006, (np.median(shape), shape.max())
    assert 0.004 < np.median(ippe) < 0.006 and 0.015 < ippe.max() < 0.018, (np.median(ippe), ippe.max())
    raw = p[("cv2", 0.0, "ippe")]  # the IPPE figure, on OpenCV's own corners: 0.50 % / 1.66 %
    assert abs(np.median(raw) - 0.0050) < 0.0003 and abs(raw.max() - 0.0166) < 0.0005
    assert np.median(p[("relalt", 2.0, "shape")]) > 3 * np.median(shape)


def test_crossover_words(bench):
    """crossover() reads the medians: a cell per size where IPPE starts to win."""
    r = bench.Rendered(found={}, corner_err={}, cells={}, frames=1)
    for s, (a, b) in zip(bench.SIZES_PX, [(1, 2), (1, 2), (2, 1), (2, 1), (2, 1)]):
        r.cells[(s, 0.5, "shape")] = bench.Cell([a])
        r.cells[(s, 0.5, "ippe")] = bench.Cell([b])
    assert bench.crossover(r, 0.5) == "shape below 50 px, ippe from 50 px"
    assert math.isnan(bench.Cell().median())
