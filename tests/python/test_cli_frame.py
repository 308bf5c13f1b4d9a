"""relalt frame: one frame of a real video (opencv-doc vtest.avi's first frames as MJPEG, the one
codec every relalt build reads, the wheel's included; decoded independently by cv2) with a pixel
grid whose lines lie on the pixels they name."""

from __future__ import annotations

import os

import cv2
import numpy as np
import pytest

from relalt import cli

VTEST_SRC = os.path.join(os.environ.get("RELALT_OPENCV_DATA_DIR", "/usr/share/doc/opencv-doc/examples/data"),
                         "vtest.avi")


@pytest.fixture(scope="module")
def vtest(tmp_path_factory) -> str:
    """vtest.avi's first 50 frames, re-encoded MJPEG at its 10 fps."""
    path = str(tmp_path_factory.mktemp("vtest") / "vtest-mjpg.avi")
    cap = cv2.VideoCapture(VTEST_SRC)
    ok, f = cap.read()
    assert ok, VTEST_SRC
    w = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*"MJPG"), 10.0, (f.shape[1], f.shape[0]))
    for _ in range(50):
        w.write(f)
        ok, f = cap.read()
        assert ok
    w.release()
    return path


def cv2_frame(path: str, index: int) -> np.ndarray:
    cap = cv2.VideoCapture(path)
    for _ in range(index + 1):
        ok, f = cap.read()
        assert ok
    return cv2.cvtColor(f, cv2.COLOR_BGR2GRAY)


@pytest.mark.parametrize("how", [["--index", "37"], ["--at", "3.7"]], ids=["index", "at"])  # vtest: 10 fps
def test_frame_with_grid(vtest, tmp_path, how, capsys):
    out = str(tmp_path / "f.png")
    assert cli.main(["frame", vtest, *how, "-o", out]) == 0
    assert "frame 37 " in capsys.readouterr().out
    img = cv2.imread(out, cv2.IMREAD_COLOR)
    ref = cv2_frame(vtest, 37)
    assert img.shape[:2] == ref.shape
    grey = img.astype(int)
    # Off the grid and the labels the pixels are the frame's. MJPEG decoders differ by their IDCT
    # and chroma upsampling: FFmpeg's (cv2's, Debian's OpenCV) within ±2, OpenCV's own (the
    # wheel's) within ±6 of FFmpeg's, < 1 on average.
    free = np.ones(ref.shape, bool)
    free[::10, :] = free[:, ::10] = False
    free[:20, :] = free[:, :40] = False
    d = np.abs(grey[free].mean(axis=-1) - ref[free])
    assert d.max() <= 8 and d.mean() < 1.5, (d.max(), d.mean())
    # ... and frame 37's, not another's: nearer to it than to frame 30 (3 s, people walked).
    d30 = np.abs(grey[free].mean(axis=-1) - cv2_frame(vtest, 30)[free])
    assert d.mean() < 0.5 * d30.mean(), (d.mean(), d30.mean())
    # Every 100th column and row is mostly red (the labelled lines); column 99 is not.
    assert (grey[:, 300, 2] - grey[:, 300, 0]).mean() > 100
    assert (grey[200, :, 2] - grey[200, :, 0]).mean() > 100
    assert abs((grey[:, 299, 2] - grey[:, 299, 0]).mean()) < 20
    # Frames differ: the grid is on frame 37, not on frame 0.
    assert np.abs(cv2_frame(vtest, 0)[free].astype(int) - ref[free]).mean() > 0.5


def test_frame_bad_arguments(vtest, tmp_path, capsys):
    out = str(tmp_path / "f.png")
    assert cli.main(["frame", vtest, "--index", "100000", "-o", out]) == 2
    assert "--index 100000" in capsys.readouterr().err
    assert cli.main(["frame", vtest, "--index", "-3", "-o", out]) == 2
    assert "--index -3" in capsys.readouterr().err
    assert cli.main(["frame", str(tmp_path / "none.avi"), "--index", "0", "-o", out]) == 2
    assert "not found" in capsys.readouterr().err
    assert not os.path.exists(out)
