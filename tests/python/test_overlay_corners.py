"""The overlay and the contact sheet draw every corner of a marker (a known shape's N points), on
ViSP's real AprilTag photo with the corners find_marker gives: the pixel at each corner carries
its state's colour, the closed outline runs between consecutive corners, and the sheet has a
crop of each corner with the corner's mark at its centre."""

from __future__ import annotations

import os

import cv2
import numpy as np
import pytest

import relalt
from relalt import plots

VISP = os.environ.get("RELALT_VISP_DATA_DIR", "/usr/share/visp-images-data/ViSP-images")
C = plots.COLOURS
STATES = [relalt.PointState.tracking, relalt.PointState.reacquired, relalt.PointState.lost,
          relalt.PointState.tracking]
COLOUR = {relalt.PointState.tracking: C["tracking"], relalt.PointState.reacquired: C["reacquired"],
          relalt.PointState.lost: C["lost"]}


@pytest.fixture(scope="module")
def photo():
    img = cv2.imread(os.path.join(VISP, "AprilTag/AprilTag.pgm"), cv2.IMREAD_GRAYSCALE)
    assert img is not None, "install the Debian package visp-images-data"
    f = relalt.find_marker(img, "apriltag_36h11", 12)
    assert f.found
    return img, f.corners


def test_draw_frame_marks_all_four_corners_and_their_outline(photo):
    img, corners = photo
    out = relalt.draw_frame(img, corners, [int(s) for s in STATES], 1.5, 0.01, "ok", frame=3)
    for (u, v), s in zip(corners, STATES):
        assert tuple(out[int(round(v)), int(round(u))]) == tuple(COLOUR[s]), (u, v)
    for k in range(4):  # the outline's midpoints (a grey photo: only a drawn mark is coloured)
        m = 0.5 * (corners[k] + corners[(k + 1) % 4])
        win = out[int(round(m[1])) - 1:int(round(m[1])) + 2, int(round(m[0])) - 1:int(round(m[0])) + 2].astype(int)
        assert (np.abs(win - np.array(C["segment"])).max(axis=2) <= 60).any(), k
    two = relalt.draw_frame(img, corners[:2], [0, 0], 1.5, 0.01, "ok")
    m = 0.5 * (corners[2] + corners[3])
    assert tuple(two[int(round(m[1])), int(round(m[0]))]) == (int(img[int(round(m[1])), int(round(m[0]))]),) * 3


def test_contact_sheet_has_a_crop_of_every_corner(photo):
    img, corners = photo
    pts = np.stack([corners, corners + 1.0])
    states = np.array([[int(s) for s in STATES]] * 2, dtype=float)
    sheet, layout = relalt._core.contact_sheet([img, img], [0, 1], pts, states, [1.5, 1.6], [0.01, 0.01], ["ok", "ok"],
                                         crop_radius=10, zoom=4)
    assert len(layout["crops"]) == 2 and all(len(c) == 4 for c in layout["crops"])
    for panel, p in zip(layout["crops"], pts):
        xs = [x for x, _, _, _ in panel]
        assert xs == sorted(xs)  # left to right in corner order
        for (x, y, w, h), q, s in zip(panel, p, STATES):
            # overlay.hpp: crop pixel = (p − origin)·zoom + (zoom − 1)/2, origin = round(centre) − r
            cx, cy = (q - (np.round(q) - 10)) * 4 + 1.5
            assert tuple(sheet[y + int(round(cy)), x + int(round(cx))]) == tuple(COLOUR[s])


def test_contact_sheet_draws_every_corner_of_a_pad(photo):
    """A landing pad's frame has more corners than frames.csv's u1..v4: plots.contact_sheet draws
    the ones given for that frame (three of the photo's tags, 12 corners, as find_marker finds
    them), every one in the first frame, where the table alone draws only its four."""
    img, _ = photo
    pad = np.concatenate([relalt.find_marker(img, "apriltag_36h11", i).corners for i in (12, 8, 15)])
    states = np.full(12, float(relalt.PointState.tracking))
    table = {"frame": np.array([0.0, 1.0]), "time": np.array([0.0, 0.1]), "status": np.zeros(2),
             "altitude": np.array([1.5, 1.5]), "altitude_sigma": np.array([0.01, 0.01])}
    for j in range(1, 5):
        table[f"u{j}"], table[f"v{j}"] = np.full(2, pad[j - 1, 0]), np.full(2, pad[j - 1, 1])
        table[f"state{j}"] = np.full(2, float(relalt.PointState.tracking))

    def marked(sheet, k):
        x, y, _, _ = sheet.header
        u, v = sheet.header_scale * pad[k]
        return tuple(sheet.image[y + int(round(v)), x + int(round(u))]) == tuple(C["tracking"])

    full = plots.contact_sheet({0: img, 1: img}, table, points={0: (pad, states), 1: (pad, states)})
    only_table = plots.contact_sheet({0: img, 1: img}, table)
    assert all(marked(full, k) for k in range(12))
    assert all(marked(only_table, k) for k in range(4))
    assert not any(marked(only_table, k) for k in range(4, 12))
    assert len(full.crops[0]) == 8  # the first 8 corners cropped
    with pytest.raises(ValueError, match=r"points\[0\]"):
        plots.contact_sheet({0: img, 1: img}, table, points={0: (pad, states[:5])})


def test_a_pad_runs_contact_sheet_gets_every_found_markers_corners(tmp_path, monkeypatch):
    """relalt run's pictures hand the contact sheet each shown frame's pad corners: all 12 of three
    found markers (as the overlay draws them), not the fit's first 8 in shape_points."""
    from types import SimpleNamespace

    from relalt import replay_loop
    corners = np.arange(24, dtype=float).reshape(3, 4, 2) + 10.0
    result = SimpleNamespace(n_pad_markers=3, markers_found=[0, 1, 2], pad_corners=corners, n_points=8,
                             shape_points=corners.reshape(-1, 2)[:8], shape_states=np.zeros(8),
                             points=corners[0, :2], states=np.zeros(2))
    seen = {}
    monkeypatch.setattr(replay_loop._plots, "contact_sheet",
                        lambda frames, cols, path, clicks=None, points=None: seen.update(points=points))
    pics = replay_loop.RunPictures(str(tmp_path), 10.0, None, 5, contact=True, overlay=False)
    img = np.zeros((60, 80), np.uint8)
    for k in range(5):
        pics.observe(k, img, result)
    pics.finish({"frame": np.arange(5, dtype=float)})
    assert sorted(seen["points"]) == [0, 1, 2, 3, 4]
    for pts, states in seen["points"].values():
        np.testing.assert_array_equal(pts, corners.reshape(-1, 2))
        assert (states == int(relalt.PointState.tracking)).all()
