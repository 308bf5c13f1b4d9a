"""Occlusions on real footage (tests/python/occlusion.py builds the references without relalt's
tracker): a point hidden by a passer-by is found again when it reappears, and is never reported
measured on the occluder."""

from __future__ import annotations

import importlib.util
import os

import numpy as np
import pytest

_spec = importlib.util.spec_from_file_location("occlusion", os.path.join(os.path.dirname(__file__), "occlusion.py"))
oc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(oc)


@pytest.fixture(scope="module")
def vtest():
    frames = oc.vtest_frames()
    return frames, oc.visible(frames, oc.VTEST_CONES)


def test_vtest_reference(vtest):
    """The reference itself: both cones are hidden now and then (the footage tests something),
    visible in ~91 % of the frames, and where visible their patch is where it was in frame 0."""
    frames, vis = vtest
    assert 0.89 < vis.mean() < 0.93
    assert np.all(vis[0]) and np.all((~vis).sum(axis=0) > 40)


def test_vtest_cones_behind_pedestrians(vtest):
    frames, vis = vtest
    r = oc.fixed_camera_figures(oc.relalt_track(frames, oc.VTEST_CONES), oc.VTEST_CONES, vis)
    lk = oc.fixed_camera_figures(oc.lk_track(frames, oc.VTEST_CONES), oc.VTEST_CONES, vis)
    print(f"relalt {r}\nLK {lk}")
    assert r["elsewhere"] == 0, r  # never measured on a pedestrian
    assert r["right"] >= 0.88, r
    assert r["right"] >= lk["right"] + 0.3, (r, lk)
