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
