"""bench/marker_landing.py's detector comparison, one pose per size: it runs, and what
docs/markers.md concludes from the full run holds on it: find_marker's corners (the window, then
the border's edges refined at full resolution) are within 0.15 px mean on markers of 30 px and
more, closer than the whole-frame detect_markers default and cv2.aruco's defaults on the same
frames. Speed is the benchmark's to print, not this test's. And its pad study, one seed: the
multi-marker pad through the hand-over from far to near."""

from __future__ import annotations

import math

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
        pytest.skip("libapriltag3 is not installed (scripts/setup.sh installs libapriltag-dev)")
    img, tags = mod.photo_truth()
    got = mod.apriltag3.AprilTag3(mod.APRILTAG3, decimate=1.0).detect(img)
    assert set(tags) <= set(got)
    for tag_id, truth in tags.items():
        err = np.linalg.norm(got[tag_id] - truth, axis=1)
        assert err.max() < 0.1, (tag_id, err)
@pytest.fixture(scope="module")
def pad(load_by_path):
    mod = load_by_path("bench/marker_landing.py", "marker_landing_pad")
    return mod, mod.main(["pad", "--quick"])["pad"]


def test_the_pad_keeps_h_through_the_hand_over_from_far_to_near(pad, capsys):
    """The multi-marker pad through the hand-over from far to near (the bench's pad study, 60 frames,
    25 m → 1.2 m, rendered over aero1.jpg with exact corners): h in every frame, accurate in every
    phase, no jump where the markers used change; the big marker alone loses h near the ground,
    the small one alone has none far away."""
    mod, t = pad
    both = t[("pad: all three markers", 1)]
    big = t[("big marker only (0.8 m)", 1)]
    small = t[("one small marker only (0.15 m)", 1)]
    far, mid, near = both.phases.values()
    assert both.with_h == both.frames
    assert near[1] >= 5 and near[0] == near[1]          # the near phase exists and has h in every frame
    for phase in (far, mid, near):
        assert phase[2] < 0.003 and phase[3] < 0.008     # median < 0.3 %, p95 < 0.8 % of h
    assert big.phases["near (big one out of the frame)"][0] <= near[1] // 4  # it leaves the frame
    assert small.phases["far (small < 16 px)"][0] <= far[1] // 4
    # The hand-over: no step beyond the neighbours' noise.
    assert math.isfinite(both.handover_step)
    assert both.handover_step < max(2 * both.neighbour_p95, 3 * both.neighbour_rms)
    assert both.corner_px < 0.15
    assert 0.3 < both.z_rms < 2.0                        # σ_h says how far h is from the truth
    mod.print_pad(t)
    out = capsys.readouterr().out
    assert "## Landing pad" in out and "| pad: all three markers | 1 | 60/60 |" in out
