"""relalt.find_marker (a window around the predicted corners, then the whole frame) and the
Pipeline detecting in every frame (redetect_every=1), on frames rendered over a real aerial photo
(opencv-doc aero1.jpg) with exact corners, and on ViSP's real AprilTag photo against its
published corners. The renderer is bench/marker_landing.py's: the truth is the homography's."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

import relalt

@pytest.fixture(scope="module")
def ml(load_by_path):
    return load_by_path("bench/marker_landing.py")


@pytest.fixture(scope="module")
def sc(ml):
    return ml.scene()


VGA = (640, 480)


def frame(ml, sc, side, tilt, seed, size=VGA, look=None):
    rng = np.random.default_rng(seed)
    K = ml.intrinsics(size, 60.0)
    return ml.posed_frame(sc, K, size, side, tilt, look or ml.Look(), rng)


def corner_error(got, truth):
    return float(np.linalg.norm(got - truth, axis=1).mean())


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("side", [30, 60, 150])
def test_window_search_finds_the_marker_at_its_exact_corners(ml, sc, seed, side):
    img, truth = frame(ml, sc, side, tilt=15.0 * seed, seed=seed)
    rng = np.random.default_rng(100 + seed)
    pred = truth + rng.uniform(-1, 1, 2) * (0.1 * side + 3.0)  # the tracker's prediction, a few px off
    f = relalt.find_marker(img, "apriltag_36h11", 7, pred)
    assert f.found and f.search == "window"
    assert corner_error(f.corners, truth) < 0.15
    # the window's corners are those of a detection on the whole frame, not the prediction's
    assert corner_error(f.corners, pred) > 1.0


@pytest.mark.parametrize("seed", [4, 5])
def test_without_a_prediction_the_full_frame_search_finds_it_as_accurately(ml, sc, seed):
    img, truth = frame(ml, sc, 50, tilt=30.0, seed=seed)
    f = relalt.find_marker(img, "apriltag_36h11", 7)
    assert f.found and f.search == "full_frame"
    assert corner_error(f.corners, truth) < 0.15
    # a prediction somewhere else in the frame: the window misses, the full frame finds it
    far = truth + np.array([250.0 if truth[:, 0].mean() < 320 else -250.0, 0.0])
    g = relalt.find_marker(img, "apriltag_36h11", 7, far)
    assert g.found and g.search == "full_frame"
    assert np.allclose(g.corners, f.corners, atol=1e-6)


def test_corners_have_no_offset_over_many_renders(ml, sc):
    """The pixel convention (the quad detector's +0.5 px and the resampling's half-pixel mapping):
    the mean offset (du, dv) over seeded renders of every size is ~0, where +0.5 px would show."""
    offs = []
    for seed in range(12):
        side = (30, 45, 80, 120, 200)[seed % 5]
        img, truth = frame(ml, sc, side, tilt=15.0 * (seed % 4), seed=50 + seed)
        f = relalt.find_marker(img, "apriltag_36h11", 7, truth + 2.0)
        assert f.found
        offs.append(f.corners - truth)
    mean = np.concatenate(offs).mean(axis=0)
    assert np.all(np.abs(mean) < 0.06), mean


def test_small_markers_are_found_in_the_enlarged_window(ml, sc):
    """16–24 px: the quad detector misses most at their own size (detect_markers' apriltag pass);
    the window, enlarged so the marker is ~48 px, finds them, within 0.3 px."""
    found, errs, plain = 0, [], 0
    for seed in range(8):
        side = (16, 20, 24)[seed % 3]
        img, truth = frame(ml, sc, side, tilt=10.0 * (seed % 3), seed=200 + seed, look=ml.Look(blur=0.6, noise=1.5))
        f = relalt.find_marker(img, "apriltag_36h11", 7, truth + 1.5)
        if f.found:
            found += 1
            errs.append(corner_error(f.corners, truth))
        if relalt.detect_markers(img, "apriltag_36h11", contour_fallback=False).find(7) is not None:
            plain += 1
    assert found >= 7, found
    assert found > plain
    assert np.mean(errs) < 0.3, errs


def test_small_markers_contour_corners_are_refined_to_the_border(ml, sc):
    """16–24 px found by the contour method (the window's fallback when the quad detector misses):
    its corners lie up to half a cell inside the border; the full-resolution edge refinement brings
    them to it (one pass of it left 0.3 px on a 17-px marker, 2 % of h)."""
    errs, worst = [], 0.0
    for seed in range(12):
        side = (16, 18, 20, 24)[seed % 4]
        img, truth = frame(ml, sc, side, tilt=10.0 * (seed % 3), seed=300 + seed,
                           look=ml.Look(blur=0.7, noise=2.0, jpeg=85))
        f = relalt.find_marker(img, "apriltag_36h11", 7, truth + 1.5, refinement="contour")
        assert f.found, seed
        if f.refinement != "contour":  # the window missed it: the full-frame search's library found it
            continue
        e = np.linalg.norm(f.corners - truth, axis=1)
        errs.append(e.mean())
        worst = max(worst, e.max())
    assert len(errs) >= 8 and np.mean(errs) < 0.1 and worst < 0.25, (errs, worst)


@pytest.mark.parametrize("ground", ["aero1.jpg", "aero3.jpg"])
def test_small_markers_have_no_size_bias_from_the_ground_around_them(ml, ground):
    """15-22 px (cells of 2-3 px): the border and the quiet zone are a cell wide, so the code cells
    inside and the ground beyond sit within the edge's blur. The profile model keeps the marker's
    size unbiased on either photo (the halfway crossing alone: -0.15 % on aero1, -0.64 % on the
    darker aero3, 0.6 % of h)."""
    sc = ml.scene(ground)
    rel = []
    for seed in range(16):
        side = 15.0 + 7.0 * (seed % 8) / 7
        img, truth = frame(ml, sc, side, tilt=10.0 * (seed % 3), seed=400 + seed,
                           look=ml.Look(blur=0.7, noise=2.0, jpeg=85))
        f = relalt.find_marker(img, "apriltag_36h11", 7, truth + 0.5)
        assert f.found, seed
        def mean_side(c):
            return np.linalg.norm(c - np.roll(c, -1, axis=0), axis=1).mean()
        rel.append(mean_side(f.corners) / mean_side(truth) - 1.0)
    assert abs(np.mean(rel)) < 0.0025 and np.std(rel) < 0.003, (np.mean(rel), np.std(rel))


def test_visp_photo_every_tag_in_its_window_at_the_published_corners(ml):
    got = ml.photo_truth()
    assert got is not None, "ViSP's AprilTag photo is missing: install the Debian package visp-images-data"
    img, tags = got
    rng = np.random.default_rng(7)
    errs = []
    for tag_id, truth in tags.items():
        f = relalt.find_marker(img, "apriltag_36h11", tag_id, truth + rng.uniform(-3, 3, 2))
        assert f.found and f.search == "window", tag_id
        errs.append(corner_error(f.corners, truth))
    assert len(errs) == 12
    assert np.mean(errs) < 0.25 and np.max(errs) < 0.6, errs


def test_no_marker_and_bad_arguments(ml, sc):
    img = np.full((240, 320), 128, np.uint8)
    f = relalt.find_marker(img, "apriltag_36h11", 7, [[10, 10], [40, 10], [40, 40], [10, 40]])
    assert not f.found and f.corners is None and f.search == "none"
    assert f.status == relalt.Status.marker_not_found and "not in the frame" in f.message
    with pytest.raises(ValueError, match="predicted"):
        relalt.find_marker(img, "apriltag_36h11", 7, [[1, 2], [3, 4]])
    with pytest.raises(ValueError, match="predicted"):
        relalt.find_marker(img, "apriltag_36h11", 7, [[1, 2], [3, 4], [5, 6], [math.nan, 8]])
    with pytest.raises(ValueError, match="id"):
        relalt.find_marker(img, "apriltag_36h11", 587)
    with pytest.raises(ValueError, match="window_side"):
        relalt.find_marker(img, "apriltag_36h11", 7, window_side=4.0)
    with pytest.raises(ValueError, match="dictionary"):
        relalt.find_marker(img, "apriltag_99h1", 7)
    with pytest.raises(ValueError, match="apriltag_decimate"):
        relalt.detect_markers(img, "apriltag_36h11", apriltag_decimate=0.5)


def test_full_frame_library_decimation_is_a_factor_the_library_has(ml, sc):
    """The AprilTag library decimates by whole factors and 1.5: those find the marker, another
    factor is refused by name (the library would decimate by 2 and scale its quads by 2.5)."""
    img, truth = frame(ml, sc, 80, tilt=15.0, seed=9, size=(1920, 1080))
    for dec in (0.0, 1.5, 2.0, 3.0):
        f = relalt.find_marker(img, "apriltag_36h11", 7, full_frame_apriltag_decimate=dec)
        assert f.found and f.search == "full_frame", dec
        assert corner_error(f.corners, truth) < 0.15, dec
    for dec in (2.5, 1.2):
        with pytest.raises(ValueError, match="full_frame_apriltag_decimate"):
            relalt.find_marker(img, "apriltag_36h11", 7, full_frame_apriltag_decimate=dec)


def test_full_frame_library_skips_low_contrast_regions_but_finds_a_hazy_marker(ml, sc):
    """A marker at a fifth of full scale (hazy: gain 0.2 on a bright offset, ~50 grey levels from
    black to white) is found at the default min contrast; above its contrast the library skips it."""
    if not relalt.apriltag_library_version():
        pytest.skip("relalt built without the AprilTag 3 library (libapriltag-dev)")
    img, truth = frame(ml, sc, 40, tilt=10.0, seed=11, size=(1920, 1080),
                       look=ml.Look(blur=1.0, noise=2.0, jpeg=80, gain=0.2, offset=120.0))
    f = relalt.find_marker(img, "apriltag_36h11", 7)
    assert f.found and f.search == "full_frame" and corner_error(f.corners, truth) < 0.2
    assert not relalt.find_marker(img, "apriltag_36h11", 7, full_frame_apriltag_min_contrast=80).found
    with pytest.raises(ValueError, match="full_frame_apriltag_min_contrast"):
        relalt.find_marker(img, "apriltag_36h11", 7, full_frame_apriltag_min_contrast=300)
    # The first pass (regions under 100 levels skipped) cannot see it: found by the second.
    assert not relalt.find_marker(img, "apriltag_36h11", 7, full_frame_apriltag_min_contrast=100).found
    with pytest.raises(ValueError, match="full_frame_apriltag_first_contrast"):
        relalt.find_marker(img, "apriltag_36h11", 7, full_frame_apriltag_first_contrast=-1)


def test_full_frame_first_pass_finds_a_clear_marker_at_the_same_corners(ml, sc):
    """A marker in clear light is found by the high-contrast first pass alone (a search that skips
    everything under 100 levels finds it) at the corners a single full search gives."""
    if not relalt.apriltag_library_version():
        pytest.skip("relalt built without the AprilTag 3 library (libapriltag-dev)")
    for side, seed in ((24, 3), (60, 4)):
        img, truth = frame(ml, sc, side, tilt=20.0, seed=seed, size=(1920, 1080))
        first = relalt.find_marker(img, "apriltag_36h11", 7, full_frame_apriltag_min_contrast=100)
        assert first.found and first.search == "full_frame", side
        two = relalt.find_marker(img, "apriltag_36h11", 7)
        one = relalt.find_marker(img, "apriltag_36h11", 7, full_frame_apriltag_first_contrast=0)
        assert two.found and one.found, side
        np.testing.assert_allclose(two.corners, one.corners, atol=1e-9)
        assert corner_error(two.corners, truth) < 0.2, side


def test_a_pads_full_frame_search_is_find_markers(ml, sc):
    """With no prediction, find_pad looks at the whole frame as find_marker does (the AprilTag 3
    library for its families), so a pad's small marker is acquired where OpenCV's search misses it,
    with edge-refined corners."""
    pad = relalt.MarkerPad([(7, ml.SIDE, 0.0, 0.0)])
    by_pad = by_marker = by_opencv = 0
    errs = []
    for seed in range(10):
        img, truth = frame(ml, sc, (14, 16, 18, 20, 22)[seed % 5], tilt=10.0 * (seed % 3), seed=500 + seed,
                           look=ml.Look(blur=0.6, noise=1.5))
        p = relalt.find_pad(img, "apriltag_36h11", pad)
        m = relalt.find_marker(img, "apriltag_36h11", 7)
        by_opencv += relalt.find_marker(img, "apriltag_36h11", 7, full_frame_apriltag_library=False).found
        by_marker += m.found
        if p.n_found:
            by_pad += 1
            errs.append(corner_error(np.asarray(p.corners)[0], truth))
    assert by_pad == by_marker and by_pad > by_opencv, (by_pad, by_marker, by_opencv)
    assert np.mean(errs) < 0.15, errs


# ---- the pipeline, detecting every frame --------------------------------------------------------------

@pytest.fixture(scope="module")
def descent(ml):
    return ml.descent(3, 40, h_start=12.0)  # the marker 38 px → 150 px


def run(ml, d, every, search, occlude=()):
    """Pipeline results over the descent, frames in `occlude` with the marker painted over."""
    K = ml.intrinsics(ml.DESCENT_SIZE, ml.DESCENT_HFOV)
    s = ml.SIDE
    pipe = relalt.Pipeline(relalt.Intrinsics(K[0, 0], K[1, 1], K[0, 2], K[1, 2]),
                           shape=[[0, 0], [s, 0], [s, s], [0, s]], redetect_every=every, pixel_sigma=0.15,
                           attitude_sigma=ml.DESCENT_ATTITUDE_NOISE)
    pipe.set_marker("apriltag_36h11", 7, search=search)
    n = len(d.frames)
    for k in range(n + 1):
        j = min(k, n - 1)
        pipe.add_telemetry(k / ml.DESCENT_FPS, euler=d.euler_told[j], elevation=math.pi / 2, position_ned=d.p_ned[j])
    out = []
    for k in range(n):
        img = d.frames[k]
        if k in occlude:  # a hand over the marker's code: the detector cannot decode it, LK still tracks the border
            img = img.copy()
            c = out[-1].shape_points.mean(axis=0)
            r = int(0.2 * np.linalg.norm(out[-1].shape_points[0] - out[-1].shape_points[1]))
            cv2.circle(img, (int(c[0]), int(c[1])), max(r, 2), 128, -1)
        t = k / ml.DESCENT_FPS
        out.append(pipe.process(t, img) if pipe.started else pipe.start_detect(t, img))
    return out


def test_every_frame_is_detected_and_h_comes_from_the_detection(ml, descent):
    rs = run(ml, descent, 1, True)
    assert all(r.detected and not r.bridged for r in rs)
    h = np.array([r.altitude for r in rs])
    e = np.abs(h - descent.h) / descent.h
    assert np.all(np.isfinite(h))
    assert np.median(e) < 0.005 and e.max() < 0.02, e


def test_a_frame_without_detection_is_bridged_by_tracked_corners_and_says_so(ml, descent):
    occl = {12, 13, 25}
    rs = run(ml, descent, 1, True, occlude=occl)
    for k, r in enumerate(rs):
        if k in occl:
            assert not r.detected and r.bridged, k
            assert r.detect_status == relalt.Status.marker_not_found
        else:
            assert r.detected and not r.bridged, k
    for k in occl:
        assert rs[k].has_estimate, k
        assert abs(rs[k].altitude - descent.h[k]) / descent.h[k] < 0.03


def test_every_frame_beats_detecting_every_tenth_frame(ml, descent):
    h1 = np.array([r.altitude for r in run(ml, descent, 1, True)])
    h10 = np.array([r.altitude for r in run(ml, descent, 10, False)])
    e1 = np.abs(h1 - descent.h) / descent.h
    e10 = np.abs(h10 - descent.h) / descent.h
    # In the median and the worst frame (0.08 / 0.40 % against 0.10 / 0.53 %); since the tracker's
    # key alignment follows the baseline's rotation and scale, the corners tracked between
    # detections are level with them at the 95th percentile (0.30 against 0.29 %).
    assert np.nanmedian(e1) < np.nanmedian(e10)
    assert np.nanmax(e1) < np.nanmax(e10)


@pytest.mark.parametrize("seed", [1, 3])
def test_the_far_part_of_a_landing_descent_has_h_in_every_frame_from_a_detection(ml, seed):
    """30 m → 12 m over the 0.5 m tag (15 → 38 px): every frame detected (none bridged), the worst
    frame within 0.9 % of h (one pass of the edge refinement: 1.05–1.28 %)."""
    d = ml.descent(seed, 80, h_start=30.0, h_end=12.0)
    h, bridged, _ = ml.run_descent(d, 1, True)
    e = np.abs(h - d.h) / d.h
    assert np.all(np.isfinite(h)) and not bridged.any()
    assert np.median(e) < 0.0015 and e.max() < 0.009, (np.median(e), e.max())
