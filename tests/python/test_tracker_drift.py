"""Drift of the tracked points through perspective, motion blur, exposure, noise and JPEG: the
renders of tests/python/squares_render.py (two dark squares on a real photograph, rendered with
cv2 only), against the exact projection of the tracked corners in every frame.

The tracker before the blur-matched key and the key-update policy of tracker.hpp drifted to
0.26 / 0.22 px mean (0.79 / 0.70 px max) on these two renders, 0.32 / 0.29 px on their blurred
frames; plain cv2.calcOpticalFlowPyrLK from the same corners to 3.3 px. bench/tracker_drift.py
prints the breakdown on more renders and variants.

Seeds 131 and 135 are two of the renders (bench/tracker_seeds.py) where a corner's key deformation,
its scale barely constrained by the corner's own window, lagged the view's until the alignment
stopped converging: 0.20 / 0.15 px mean, 0.70 / 0.40 px max before the key alignment was pulled
towards the rotation and scale of the two points' baseline.

Nine-pixel smears (the renders with BLUR_PX = 9, seeds 1, 4, 6): before the blur-matched key
took smears over 6 px (when both points' windows are smeared alike) their blurred frames were
0.18–0.21 px off on average, 0.40–0.48 px at worst; now 0.07–0.13 and 0.18–0.24 px.

Seed 204 (held out when that was chosen) is one where, on a sharp frame, Gauss–Newton stopped
at the iteration cap dithering by 0.018 px: that counted as a failure, and a new key was cut at
LK's position, 0.15 px off, which every later frame kept (0.14 px mean, 0.40 px max). A last step
under 0.03 px now counts as settled (tracker.hpp, step 5).
"""

from __future__ import annotations

import numpy as np
import pytest

import relalt
import squares_render as sr

pytest.importorskip("cv2")


@pytest.fixture(scope="module", params=[1, 2, 131, 135, 204])
def tracked(request, tmp_path_factory):
    seq = sr.sequence(str(tmp_path_factory.mktemp("drift")), frames=120, seed=request.param)
    truth = seq.pixels
    t = relalt.Tracker()
    t.init(seq.images[0], truth[0])
    err, blurred = [], []
    for k, img in enumerate(seq.images[1:], start=1):
        r = t.update(img)
        assert all(s != relalt.PointState.lost for s in r.states), k
        err.append(np.linalg.norm(r.points - truth[k], axis=1))
        blurred.append(k % sr.BLUR_EVERY == sr.BLUR_EVERY - 1)
    return np.array(err), np.array(blurred)


def test_drift_stays_under_a_tenth_of_a_pixel(tracked):
    err, _ = tracked
    assert err.mean() <= 0.1, err.mean()
    assert err.max() <= 0.3, err.max()


def test_blurred_frames_are_not_biased_by_the_sharp_key(tracked):
    # A sharp key aligned to a smeared frame is off by ~0.2 px (its window's content is not
    # symmetric about the corner); aligned to the key blurred the same way it is not.
    err, blurred = tracked
    assert err[blurred].mean() <= 0.1, err[blurred].mean()


@pytest.fixture(scope="module", params=[1, 4, 6])
def tracked_long_smears(request, tmp_path_factory):
    old = sr.BLUR_PX
    sr.BLUR_PX = 9
    try:
        seq = sr.sequence(str(tmp_path_factory.mktemp("smear9")), frames=120, seed=request.param)
    finally:
        sr.BLUR_PX = old
    t = relalt.Tracker()
    t.init(seq.images[0], seq.pixels[0])
    err, blurred = [], []
    for k, img in enumerate(seq.images[1:], start=1):
        r = t.update(img)
        assert all(s != relalt.PointState.lost for s in r.states), k
        err.append(np.linalg.norm(r.points - seq.pixels[k], axis=1))
        blurred.append(k % sr.BLUR_EVERY == sr.BLUR_EVERY - 1)
    return np.array(err), np.array(blurred)


def test_nine_pixel_smears_are_matched_too(tracked_long_smears):
    # A smear longer than the blur-matched key's solo lengths, shared by both points (the whole
    # frame is smeared): aligned to the key blurred 9 px the same way, not to the sharp key.
    err, blurred = tracked_long_smears
    assert err[blurred].mean() <= 0.14, err[blurred].mean()
    assert err.max() <= 0.3, err.max()
