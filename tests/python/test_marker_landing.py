"""bench/marker_landing.py's detector comparison, one pose per size: it runs, and what
docs/markers.md concludes from the full run holds on it: find_marker's corners (the window, then
the border's edges refined at full resolution) are within 0.15 px mean on markers of 30 px and
more, closer than the whole-frame detect_markers default and cv2.aruco's defaults on the same
frames. Speed is the benchmark's to print, not this test's."""

from __future__ import annotations

import importlib.util
import os
import sys

import pytest

BENCH = os.path.join(os.path.dirname(__file__), "..", "..", "bench", "marker_landing.py")


@pytest.fixture(scope="module")
def choose():
    spec = importlib.util.spec_from_file_location("marker_landing_choose", BENCH)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod, mod.main(["choose", "--poses", "2"])["choose"]


def test_the_default_search_is_the_most_accurate_from_30_px(choose, capsys):
    mod, t = choose
    best = t[("find_marker window 48 px, apriltag (default)", "≥ 30 px")]
    whole = t[("detect_markers apriltag (full res)", "≥ 30 px")]
    cv2_ = t[("cv2.aruco defaults (pip)", "≥ 30 px")]
    assert best.found == best.tried
    assert best.mean_error() < 0.15
    assert best.mean_error() < whole.mean_error() and best.mean_error() < cv2_.mean_error()
    assert all(abs(x) < 0.1 for x in best.offset())  # no half-pixel convention left
    photo = t[("find_marker window 48 px, apriltag (default)", "photo")]
    assert photo.found == photo.tried == 12 and photo.mean_error() < 0.25
    assert "## Detector configurations" in capsys.readouterr().out
