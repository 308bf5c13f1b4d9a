"""relalt.detect_markers, marker_bitmap and the sim's marker target, from Python: ViSP's real
AprilTag photo against its published corners, markers drawn and warped by cv2 (opencv-python,
an OpenCV other than the one relalt links) with exact corners, numpy in and out, and errors that
name the argument. The C++ suite (tests/cpp/test_markers.cpp) has the full accuracy study."""

from __future__ import annotations

import os

import cv2
import numpy as np
import pytest

import relalt
from relalt import sim

VISP = os.environ.get("RELALT_VISP_DATA_DIR", "/usr/share/visp-images-data/ViSP-images")


def visp_grey(rel: str) -> np.ndarray:
    img = cv2.imread(os.path.join(VISP, rel), cv2.IMREAD_GRAYSCALE)
    assert img is not None, f"{VISP}/{rel} is missing: install the Debian package visp-images-data"
    return img


def published_corners() -> dict[int, np.ndarray]:
    """ground_truth_detection.txt in relalt's convention: lines "36h11_id:_8" then four "v u";
    AprilTag puts pixel centres at +0.5 and orders corners counter-clockwise from the print's
    top-right (OpenCV corner k is AprilTag corner (1 - k) mod 4)."""
    with open(os.path.join(VISP, "AprilTag/ground_truth_detection.txt")) as f:
        lines = f.read().split("\n")
    out = {}
    for i in range(0, len([s for s in lines if s.strip()]), 5):
        vu = np.array([[float(x) for x in lines[i + 1 + k].split()] for k in range(4)])
        uv = vu[:, ::-1] - 0.5
        out[int(lines[i].rsplit("_", 1)[1])] = uv[[(1 - k) % 4 for k in range(4)]]
    return out


def render_cv2(dictionary: int, id_: int, side: float, rng: np.random.Generator):
    """Marker `id_` drawn by cv2.aruco on a white quiet zone, warped by a seeded homography 4x
    supersampled and box-filtered down: (image, exact corners (4, 2) in OpenCV's order)."""
    cells = cv2.aruco.getPredefinedDictionary(dictionary).markerSize + 2
    k, q = 16, 32
    mk = cv2.aruco.generateImageMarker(cv2.aruco.getPredefinedDictionary(dictionary), id_, cells * k)
    tex = np.full((cells * k + 2 * q,) * 2, 255, np.uint8)
    tex[q:q + cells * k, q:q + cells * k] = mk
    tex = (tex * (215 / 255) + 20).astype(np.uint8)
    a, b = q - 0.5, q + cells * k - 0.5
    src = np.array([[a, a], [b, a], [b, b], [a, b]], np.float32)
    w = int(1.6 * side) + 32
    ang, tilt = rng.uniform(0, 2 * np.pi), rng.uniform(0, np.radians(45))
    c, s = np.cos(ang), np.sin(ang)
    sq = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]) @ np.array([[c, s], [-s, c]])
    sq[:, 1] *= np.cos(tilt)  # foreshortened along v (an affine view of the tilted square)
    dst = (w / 2 + side * sq + rng.uniform(-1, 1, 2)).astype(np.float32)
    H = cv2.getPerspectiveTransform(src, dst)
    up = np.array([[4, 0, 1.5], [0, 4, 1.5], [0, 0, 1]])
    hi = cv2.warpPerspective(tex, up @ H, (4 * w, 4 * w), flags=cv2.INTER_LINEAR, borderValue=235)
    img = cv2.resize(hi, (w, w), interpolation=cv2.INTER_AREA)
    p = np.c_[src, np.ones(4)] @ H.T
    return img, p[:, :2] / p[:, 2:]


@pytest.fixture(scope="module")
def photo():
    return visp_grey("AprilTag/AprilTag.pgm")


def test_every_tag_of_the_photo_is_found_at_the_published_corners(photo):
    d = relalt.detect_markers(photo, "apriltag_36h11")
    assert d.status == relalt.Status.ok and d.message == ""
    assert d.ids.dtype == np.int64 and d.ids.tolist() == list(range(8, 20))
    assert d.corners.shape == (12, 4, 2) and d.corners.dtype == np.float64
    assert d.refinements == ["apriltag"] * 12
    truth = published_corners()
    err = np.linalg.norm(d.corners - np.stack([truth[i] for i in d.ids]), axis=2)
    # Measured: mean 0.166 px, max 0.386 px (the C++ MarkerFigures test prints every method).
    assert err.mean() < 0.25 and err.max() < 0.5
    np.testing.assert_array_equal(d.find(12), d.corners[4])
    assert d.find(3) is None and len(d) == 12


def test_bgr_and_row_strided_views_give_the_same_corners(photo):
    d = relalt.detect_markers(photo)
    bgr = relalt.detect_markers(cv2.cvtColor(photo, cv2.COLOR_GRAY2BGR))
    np.testing.assert_allclose(bgr.corners, d.corners, atol=1e-9)
    big = np.zeros((600, 800), np.uint8)
    big[50:530, 100:740] = photo
    view = relalt.detect_markers(big[50:530, 100:740])  # rows 800 bytes apart, not contiguous
    np.testing.assert_allclose(view.corners, d.corners, atol=1e-9)
    with pytest.raises(ValueError, match="image: pixels within a row must be contiguous"):
        relalt.detect_markers(photo[:, ::2])


def test_markers_drawn_by_cv2_are_found_at_their_exact_corners(rng):
    errs = []
    for i, side in enumerate([40, 60, 90, 140, 200]):
        for name, dic in [("apriltag_36h11", cv2.aruco.DICT_APRILTAG_36h11), ("aruco_5x5_100", cv2.aruco.DICT_5X5_100)]:
            img, corners = render_cv2(dic, 10 + i, side, rng)
            d = relalt.detect_markers(img, name)
            assert d.ids.tolist() == [10 + i], (name, side)
            errs.append(np.linalg.norm(d.find(10 + i) - corners, axis=1))
    errs = np.concatenate(errs)
    assert errs.mean() < 0.15 and errs.max() < 0.5, (errs.mean(), errs.max())


def test_each_refinement_by_name(photo):
    truth = published_corners()
    mean = {}
    for r in ("none", "subpix", "contour", "apriltag"):
        d = relalt.detect_markers(photo, "apriltag_36h11", refinement=r, contour_fallback=False)
        assert len(d) == 12 and set(d.refinements) == {r}
        mean[r] = np.linalg.norm(d.corners - np.stack([truth[i] for i in d.ids]), axis=2).mean()
    assert min(mean, key=mean.get) == "apriltag", mean


def test_no_marker_is_an_empty_result_not_an_error():
    for img in (np.full((240, 320), 128, np.uint8), np.zeros((1, 1), np.uint8), np.zeros((5, 700, 3), np.uint8)):
        d = relalt.detect_markers(img, "aruco_4x4_50")
        assert d.status == relalt.Status.marker_not_found and "no aruco_4x4_50 marker" in d.message
        assert len(d) == 0 and d.ids.shape == (0,) and d.corners.shape == (0, 4, 2)
        assert d.find(0) is None


def test_bad_arguments_are_named(photo):
    with pytest.raises(ValueError, match=r"dictionary 'aruco_4x4_51' is not a marker dictionary \(known: aruco_4x4_50"):
        relalt.detect_markers(photo, "aruco_4x4_51")
    with pytest.raises(TypeError, match="dictionary must be a str"):
        relalt.detect_markers(photo, 36)
    with pytest.raises(TypeError, match="image must have dtype uint8"):
        relalt.detect_markers(photo.astype(np.float32))
    with pytest.raises(TypeError, match="image must be a numpy uint8 array"):
        relalt.detect_markers([[0, 1], [2, 3]])
    with pytest.raises(ValueError, match=r"image must have shape \(H, W\)"):
        relalt.detect_markers(np.zeros((4, 4, 2), np.uint8))
    with pytest.raises(ValueError, match="image is empty"):
        relalt.detect_markers(np.zeros((0, 5), np.uint8))
    with pytest.raises(ValueError, match="refinement must be 'none', 'subpix', 'contour' or 'apriltag', got 'edges'"):
        relalt.detect_markers(photo, refinement="edges")
    with pytest.raises(ValueError, match="min_side"):
        relalt.detect_markers(photo, min_side=float("nan"))
    with pytest.raises(ValueError, match=r"min_side must be in \[4, 100000\]"):
        relalt.detect_markers(photo, min_side=2)
    with pytest.raises(ValueError, match=r"subpix_window must be in \[1, 64\]"):
        relalt.detect_markers(photo, subpix_window=0)
    with pytest.raises(TypeError, match="subpix_window must be an int"):
        relalt.detect_markers(photo, subpix_window=2.5)
    with pytest.raises(TypeError, match="contour_fallback must be a bool"):
        relalt.detect_markers(photo, contour_fallback=1)
    with pytest.raises(TypeError):
        relalt.detect_markers(photo, "apriltag_36h11", "apriltag")  # refinement is keyword-only


def test_marker_bitmap_is_the_cv2_marker_one_cell_per_pixel():
    assert relalt.marker_dictionaries()[0] == "aruco_4x4_50" and len(relalt.marker_dictionaries()) == 21
    assert relalt.marker_dictionary_size("apriltag_36h11") == 587
    for name, dic, id_ in [("apriltag_36h11", cv2.aruco.DICT_APRILTAG_36h11, 586), ("aruco_4x4_50", cv2.aruco.DICT_4X4_50, 3),
                           ("DICT_7X7_1000", cv2.aruco.DICT_7X7_1000, 999)]:
        bits = relalt.marker_bitmap(name, id_)
        n = cv2.aruco.getPredefinedDictionary(dic).markerSize + 2
        assert bits.shape == (n, n) and bits.dtype == np.uint8
        np.testing.assert_array_equal(bits * 255, cv2.aruco.generateImageMarker(cv2.aruco.getPredefinedDictionary(dic), id_, n))
        assert not bits[0].any() and not bits[-1].any() and not bits[:, 0].any() and not bits[:, -1].any()
    with pytest.raises(ValueError, match=r"id must be in \[0, 50\) for aruco_4x4_50, got 50"):
        relalt.marker_bitmap("aruco_4x4_50", 50)
    with pytest.raises(TypeError, match="id must be an int"):
        relalt.marker_bitmap("aruco_4x4_50", 1.0)
    with pytest.raises(ValueError, match="dictionary 'qr' is not a marker dictionary"):
        relalt.marker_bitmap("qr", 0)


# ---- the sim's marker target ------------------------------------------------------------------

def test_sim_marker_target_is_found_at_its_truth_corners():
    base = sim.scenario("paper-moving", frames=12, seed=4)
    base.ground.tile = 512
    sc = sim.with_marker(base, "apriltag_36h11", id=5)
    assert base.target.style == "checker" and base.target.marker_bits is None  # a copy
    assert sc.target.style == "marker" and sc.target.length == 0.125
    assert sc.target.margin == pytest.approx(0.125 / 8)
    np.testing.assert_array_equal(sc.target.marker_bits, relalt.marker_bitmap("apriltag_36h11", 5))
    s = sim.Simulator(sc)
    table = s.truths()
    assert table.corner_pixels.shape == (12, 4, 2) and table.corners_ned.shape == (12, 4, 3)
    assert table.corners_visible.all()
    np.testing.assert_array_equal(table.corner_pixels[:, :2], table.pixels)
    errs = []
    for k in (0, 6, 11):
        f = s[k]
        d = relalt.detect_markers(f.image, "apriltag_36h11")
        assert d.ids.tolist() == [5]
        np.testing.assert_array_equal(f.truth.corner_pixels, table.corner_pixels[k])
        errs.append(np.linalg.norm(d.find(5) - f.truth.corner_pixels, axis=1))
    # Measured (C++ MarkersSim test, paper-moving): mean ~0.1-0.17 px, max 0.46 px.
    assert np.max(errs) < 0.6


def test_sim_marker_bits_are_validated_naming_the_field():
    sc = sim.scenario("paper-stationary", frames=2)
    sc.target.style = "marker"
    with pytest.raises(ValueError, match="target.marker_bits must be given for style marker"):
        sc.validate()
    sc.target.marker_bits = np.full((8, 8), 2, np.uint8)
    with pytest.raises(ValueError, match="only 0 \\(black\\) and 1 \\(white\\)"):
        sc.validate()
    with pytest.raises(ValueError, match=r"target.marker_bits must have shape \(n, n\)"):
        sc.target.marker_bits = np.zeros((8, 8, 3), np.uint8)
    with pytest.raises(ValueError, match="marker side must be > 0"):
        sim.set_marker_target(sc, relalt.marker_bitmap("aruco_4x4_50", 0), 0.0)
    with pytest.raises(ValueError, match="id must be in"):
        sim.with_marker(sc, "aruco_4x4_50", id=-1)
    # Other styles: no corners.
    checker = sim.scenario("paper-stationary", frames=2)
    checker.ground.tile = 256
    t = sim.Simulator(checker).truth(0)
    assert np.isnan(t.corner_pixels).all() and not t.corners_visible
