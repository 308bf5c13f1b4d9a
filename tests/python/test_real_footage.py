"""Real footage: `relalt run` against references derived without relalt's tracker,
beside a plain OpenCV LK baseline from the same clicks and the floor (the reference points
through the same formula). Data: Debian's visp-images-data and opencv-doc; the harness is
realdata.py (also behind scripts/real_footage.py, which prints the figures)."""

from __future__ import annotations

import csv
import math
import os

import cv2
import numpy as np
import pytest

import relalt

import realdata as rd  # tests/python (pytest pythonpath)


#: relalt may be this much worse than plain LK: both follow the same clicked patch, so what is
#: left between them is sub-pixel interpolation and termination (a few 0.01 px), 5 % of LK's error.
LK_SLACK = 1.05


def test_missing_data_names_the_debian_package(tmp_path):
    with pytest.raises(FileNotFoundError, match="install the Debian package visp-images-data"):
        rd.data_path(str(tmp_path), "cube", rd.VISP_PACKAGE)


# ---- 1. ViSP cube/ -------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def cube(visp_cube):
    return visp_cube


def test_cube_reference_calibration_and_poses(cube):
    assert len(cube.h) == 80 and cube.centres.shape == (80, 12, 2)
    # All 12 dots found and labelled in every frame: they lie on one homography of the grid to
    # 0.084 px (a wrong or missed dot is off by several px).
    assert cube.grid_residual.max() < 0.15
    # Calibration reprojection RMS 0.038 px over 960 dots; PnP per frame ≤ 0.050 px.
    assert cube.calib_rms < 0.06
    assert cube.pnp_rms.max() < 0.08
    assert np.all(cube.intrinsics_sigma < 5.0)  # px (fx, fy: 3.6, 3.4; cx, cy: 1.0, 1.8)
    # The camera is above the plane: 21.5 .. 39.0 dot spacings.
    assert cube.h.min() > 15 and cube.h.max() < 45


def test_cube_frames_match_relalt_conventions(cube):
    """The PnP pose written as relalt's telemetry reproduces the PnP attitude, and relalt.estimate
    on the grid projected with that pose (cv2.projectPoints) returns the PnP height."""
    K = rd.intrinsics(cube.K, cube.dist)
    obj = np.c_[rd.GRID, np.zeros(12)]
    with open(cube.telemetry, newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 80
    np.testing.assert_allclose(relalt.camera_from_ned(0, 0, 0, 0, math.pi / 2), rd.C_CB_NADIR, atol=1e-12)
    for k in (0, 40, 79):
        q = [float(rows[k][c]) for c in ("qw", "qx", "qy", "qz")]
        np.testing.assert_allclose(rd.C_CB_NADIR @ relalt.body_from_ned_quaternion(*q), cube.C_cv[k], atol=1e-12)
        rvec, _ = cv2.Rodrigues(cube.C_cv[k])
        uv, _ = cv2.projectPoints(obj, rvec, -cube.C_cv[k] @ cube.camera_ned[k], cube.K, cube.dist)
        uv = uv.reshape(-1, 2)
        for pair in rd.CUBE_PAIRS.values():
            e = relalt.estimate(uv[list(pair)], K, cube.C_cv[k], cube.pair_length(pair))
            assert e.altitude == pytest.approx(cube.h[k], rel=1e-9)


def test_cube_floor(cube):
    """The detected centres themselves through the formula: within 0.33 % of the PnP h (measured),
    median 0.05 %; this is what any tracker is measured against."""
    K = rd.intrinsics(cube.K, cube.dist)
    for pair in rd.CUBE_PAIRS.values():
        f = rd.figures(rd.estimate_h(cube.centres[:, list(pair)], K, cube.C_cv, cube.pair_length(pair)), cube.h)
        assert f.estimated == 80
        assert f.max < 5e-3 and f.median < 1e-3


@pytest.mark.parametrize("rounded, refine", [(False, "none"), (False, "blob"), (True, "blob")],
                         ids=["subpixel-click", "subpixel-click-blob", "rounded-click-blob"])
@pytest.mark.parametrize("name", list(rd.CUBE_PAIRS))
def test_cube_relalt_run(cube, tmp_path, name, rounded, refine):
    """relalt is as good as plain LK from the same clicks or better (max and median), every frame
    estimated: with the default (the clicks tracked as given) when the clicks are the dots'
    centres, and with --refine blob (the dot's weighted centre: what a click on a dot should use)
    from those clicks or from clicks rounded to the nearest pixel — where blob beats LK by 4-10×
    (measured: within 0.05 px of the dots' centres)."""
    f = rd.cube_pair(cube, rd.CUBE_PAIRS[name], rounded, str(tmp_path), ["--refine", refine])
    r, lk, bound = f["relalt"], f["LK"], f["bound"]
    assert lk.estimated == 80  # the baseline itself tracks every frame
    assert r.estimated == r.frames == 80
    assert r.max <= LK_SLACK * lk.max, f"relalt {r} vs LK {lk}"
    assert r.median <= LK_SLACK * lk.median, f"relalt {r} vs LK {lk}"
    assert r.max <= bound.max and r.median <= bound.median, f"relalt {r} vs bound {bound}"
    if refine == "blob":
        assert r.track_max <= 0.15, f"blob centres {r}"


def test_cube_rounded_click_is_tracked_where_it_was_given(cube, tmp_path):
    """A click rounded to the nearest pixel, default options: the tracker follows that pixel, not
    the dot's centre — h is then off by what the click's offset costs (within the bound) and the
    tracked point stays within its offset (+ 0.5 px) of the centre: never moved to an edge."""
    pair = rd.CUBE_PAIRS["diagonal"]
    f = rd.cube_pair(cube, pair, True, str(tmp_path))
    r, bound = f["relalt"], f["bound"]
    assert r.estimated == r.frames == 80
    assert r.max <= bound.max and r.median <= bound.median, f"relalt {r} vs bound {bound}"
    ref0 = cube.centres[0, list(pair)]
    assert r.track_max <= float(np.linalg.norm(np.round(ref0) - ref0, axis=1).max()) + 0.5, r


# ---- 2. ViSP mbt/cube frame 0 --------------------------------------------------------------------

@pytest.fixture(scope="module")
def mbt():
    return rd.mbt_frame0()


@pytest.mark.parametrize("name", list(rd.MBT_PAIRS))
def test_mbt_frame0_edge(mbt, name):
    m = rd.mbt_pair(mbt, name)
    # The published pose's own corners (cv2.projectPoints) give its face distance exactly.
    assert m["err_projected"] < 1e-9
    # The image's corners are 0.6–5.6 px from where the published pose puts them (it is the
    # tracker's initial pose), so h from them is bounded by the first-order cost of that
    # displacement (measured errors 1.6–6.0 %, bounds 8.5–15 %).
    assert m["delta_max"] < 6.0
    assert m["err_image"] <= m["bound"]


# ---- 3. the paper's experiment, rendered with cv2 -------------------------------------------------

@pytest.fixture(scope="module")
def paper(tmp_path_factory):
    return rd.paper_render(str(tmp_path_factory.mktemp("paper")))


def test_paper_render_geometry(paper):
    """The render's own geometry against OpenCV and relalt's conventions: the attitude written to
    the telemetry is relalt's camera_from_ned, the projections are cv2.projectPoints', and the
    homography carries the physical points' texels onto their projections."""
    assert len(paper.images) == rd.PAPER_FRAMES and paper.images[0].shape == rd.PAPER_SIZE[::-1]
    assert 0.98 < paper.h.min() < 1.05 and 1.55 < paper.h.max() < 1.62
    for k in (0, 77, rd.PAPER_FRAMES - 1):
        np.testing.assert_allclose(relalt.camera_from_ned(*paper.euler_telemetry[k], 0, math.pi / 2),
                                   paper.C_cv_telemetry[k], atol=1e-12)
        np.testing.assert_allclose(relalt.camera_from_ned(*paper.euler[k], 0, math.pi / 2), paper.C_cv[k], atol=1e-12)
        rvec, _ = cv2.Rodrigues(paper.C_cv[k])
        uv, _ = cv2.projectPoints(rd.PAPER_POINTS_NED, rvec, -paper.C_cv[k] @ paper.camera_ned[k], rd.PAPER_K, None)
        np.testing.assert_allclose(paper.pixels[k], uv.reshape(-1, 2), atol=1e-9)
        texels = np.c_[(rd.PAPER_POINTS_NED[:, 1] - rd._E0) / rd.TEXEL, (rd._N0 - rd.PAPER_POINTS_NED[:, 0]) / rd.TEXEL]
        H = rd.floor_homography(paper.C_cv[k], paper.camera_ned[k])
        np.testing.assert_allclose(cv2.perspectiveTransform(texels.reshape(-1, 1, 2), H).reshape(-1, 2),
                                   paper.pixels[k], atol=1e-9)
        assert relalt.estimate(paper.pixels[k], rd.intrinsics(rd.PAPER_K), paper.C_cv[k],
                               rd.PAPER_LENGTH).altitude == pytest.approx(paper.h[k], rel=1e-9)
    # The telemetry's attitude noise is what was asked for (0.2° per angle).
    d = np.degrees(paper.euler_telemetry - paper.euler)
    assert 0.15 < d.std() < 0.25


def test_paper_relalt_run_default_options(paper, tmp_path):
    f = rd.paper_figures(paper, str(tmp_path))
    r, lk, floor = f["relalt"], f["LK"], f["floor"]
    assert floor.max < 2e-3  # attitude noise alone costs 0.08 % at worst
    assert r.estimated == r.frames == rd.PAPER_FRAMES
    assert r.max <= 0.02 and r.median <= 0.005, f"relalt {r}"
    assert r.max <= lk.max and r.median <= lk.median, f"relalt {r} vs LK {lk}"


def test_cube_relalt_run_start_end(cube, tmp_path):
    """--start 1.0 --end 2.0 at 25 fps: frames 25..49 only, with the clicks given in frame 25 and
    the video's frame numbers in frames.csv; h as accurate there as the whole run's bound says."""
    pair = rd.CUBE_PAIRS["side-ends"]
    ref = cube.centres[:, list(pair)]
    out = str(tmp_path / "run")
    run = rd.relalt_run(cube.folder, cube.telemetry, cube.intrinsics_yaml, cube.pair_length(pair), ref[25],
                        cube.fps, out, ["--start", "1.0", "--end", "2.0"])
    with open(os.path.join(out, "frames.csv")) as f:
        frames = [int(float(row["frame"])) for row in csv.DictReader(f)]
    assert frames == list(range(25, 50))
    err = np.abs(run["altitude"] - cube.h[25:50]) / cube.h[25:50]
    assert np.all(np.isfinite(err)) and err.max() < 0.01, err.max()
    np.testing.assert_allclose(run["points"][0], ref[25], atol=1e-6)
