"""relalt frame: one frame of a real video (opencv-doc vtest.avi, decoded independently by cv2)
with a pixel grid whose lines lie on the pixels they name."""

from __future__ import annotations

import os

import cv2
import numpy as np
import pytest

from relalt import cli

VTEST = os.path.join(os.environ.get("RELALT_OPENCV_DATA_DIR", "/usr/share/doc/opencv-doc/examples/data"), "vtest.avi")


def cv2_frame(index: int) -> np.ndarray:
    cap = cv2.VideoCapture(VTEST)
    for _ in range(index + 1):
        ok, f = cap.read()
        assert ok
    return cv2.cvtColor(f, cv2.COLOR_BGR2GRAY)


@pytest.mark.parametrize("how", [["--index", "37"], ["--at", "3.7"]], ids=["index", "at"])  # vtest: 10 fps
def test_frame_with_grid(tmp_path, how, capsys):
    out = str(tmp_path / "f.png")
    assert cli.main(["frame", VTEST, *how, "-o", out]) == 0
    assert "frame 37 " in capsys.readouterr().out
    img = cv2.imread(out, cv2.IMREAD_COLOR)
    ref = cv2_frame(37)
    assert img.shape[:2] == ref.shape
    grey = img.astype(int)
    # Off the grid and the labels the pixels are the frame's (MJPEG decoders agree to ±2).
    free = np.ones(ref.shape, bool)
    free[::10, :] = free[:, ::10] = False
    free[:20, :] = free[:, :40] = False
    assert np.abs(grey[free].mean(axis=-1) - ref[free]).max() <= 2
    # Every 100th column and row is mostly red (the labelled lines); column 99 is not.
    assert (grey[:, 300, 2] - grey[:, 300, 0]).mean() > 100
    assert (grey[200, :, 2] - grey[200, :, 0]).mean() > 100
    assert abs((grey[:, 299, 2] - grey[:, 299, 0]).mean()) < 20
    # Frames differ: the grid is on frame 37, not on frame 0.
    assert np.abs(cv2_frame(0)[free].astype(int) - ref[free]).mean() > 0.5


def test_frame_bad_arguments(tmp_path, capsys):
    out = str(tmp_path / "f.png")
    assert cli.main(["frame", VTEST, "--index", "100000", "-o", out]) == 2
    assert "--index 100000" in capsys.readouterr().err
    assert cli.main(["frame", VTEST, "--index", "-3", "-o", out]) == 2
    assert "--index -3" in capsys.readouterr().err
    assert cli.main(["frame", str(tmp_path / "none.avi"), "--index", "0", "-o", out]) == 2
    assert "not found" in capsys.readouterr().err
    assert not os.path.exists(out)
