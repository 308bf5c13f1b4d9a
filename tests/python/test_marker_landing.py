"""bench/marker_landing.py's detector comparison, one pose per size: it runs, and what
docs/markers.md concludes from the full run holds on it: find_marker's corners (the window, then
the border's edges refined at full resolution) are within 0.15 px mean on markers of 30 px and
more, closer than the whole-frame detect_markers default and cv2.aruco's defaults on the same
frames. Speed is the benchmark's to print, not this test's."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture(scope="module")
def choose(load_by_path):
    mod = load_by_path("bench/marker_landing.py", "marker_landing_choose")
    return mod, mod.main(["choose", "--poses", "2"])["choose"]


def test_the_default_search_is_the_most_accurate_from_30_px(choose, capsys):
    mod, t = choose
    best = t[("find_marker window 48 px, subpix from 30 px, else apriltag (default)", "≥ 30 px")]
    whole = t[("detect_markers apriltag (full res)", "≥ 30 px")]
    cv2_ = t[("cv2.aruco defaults (pip)", "≥ 30 px")]
    assert best.found == best.tried
    assert best.mean_error() < 0.15
    assert best.mean_error() < whole.mean_error() and best.mean_error() < cv2_.mean_error()
    assert all(abs(x) < 0.1 for x in best.offset())  # no half-pixel convention left
    photo = t[("find_marker window 48 px, subpix from 30 px, else apriltag (default)", "photo")]
    assert photo.found == photo.tried == 12 and photo.mean_error() < 0.25
    mod.print_choose(t)
    out = capsys.readouterr().out
    assert "## Detector configurations" in out and "| find_marker window 48 px, subpix from 30 px, else apriltag (default) | " in out


def test_the_apriltag3_wrapper_gives_the_photos_published_corners(load_by_path):
    """bench/apriltag3.py's corner order and half-pixel offset, checked on ViSP's AprilTag photo
    against the corners published with it (not on our renders): every tag found, in OpenCV's
    order, within 0.1 px."""
    mod = load_by_path("bench/marker_landing.py", "marker_landing_apriltag3")
    if mod.APRILTAG3 is None:
        pytest.skip("libapriltag3 is not installed (scripts/setup.sh quick installs it)")
    img, tags = mod.photo_truth()
    got = mod.apriltag3.AprilTag3(mod.APRILTAG3, decimate=1.0).detect(img)
    assert set(tags) <= set(got)
    for tag_id, truth in tags.items():
        err = np.linalg.norm(got[tag_id] - truth, axis=1)
        assert err.max() < 0.1, (tag_id, err)
