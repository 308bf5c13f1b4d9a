"""The tracker under strong perspective on a render no one here made: ViSP's castle
(tests/python/castle.py builds the reference from the published poses, without relalt). The
camera circles the model and closes in; the tracked points are the corners of a 2 cm window on
a face that turns from frontal to oblique, so each corner's view shrinks along one direction
only and its local deformation is far from a rotation and scale."""

from __future__ import annotations

import numpy as np
import pytest

import castle  # tests/python (pytest pythonpath)
import occlusion as oc


@pytest.fixture(scope="module")
def scene():
    return castle.load()


def test_castle_reference(scene):
    """The reference itself: the triangulated corners land on the corners found in every frame
    (the render agrees with its published poses), and the face does foreshorten."""
    assert np.median(scene.reprojection) < 0.25 and scene.reprojection.max() < 0.8
    tl, tr, bl = (scene.reference[k] for k in ("top-left", "top-right", "bottom-left"))
    ratio = np.linalg.norm(tr - tl, axis=1) / np.linalg.norm(bl - tl, axis=1)
    assert abs(ratio[0] - 1) < 0.1 and ratio[-1] < 0.5  # a square, then seen edge-on by half


@pytest.mark.parametrize("pair", castle.PAIRS, ids=["-".join(p) for p in castle.PAIRS])
def test_window_corners_followed_through_foreshortening(scene, pair):
    """Every pair of the window's corners, from the reference in the first frame: measured in
    every frame, within 0.35 px of the reference on average and 1.2 px at worst, and at most half
    plain LK's mean error from the same start."""
    ref = castle.pair_reference(scene, pair)
    track = oc.relalt_track(scene.images, ref[0])
    lk = oc.lk_track(scene.images, ref[0])
    e = np.linalg.norm(track - ref, axis=2)
    e_lk = np.linalg.norm(lk - ref, axis=2)
    assert np.all(np.isfinite(e))
    assert e.mean() <= 0.35 and e.max() <= 1.2, (e.mean(), e.max())
    assert e.mean() <= 0.5 * np.nanmean(e_lk), (e.mean(), np.nanmean(e_lk))
