"""How relalt._core is linked, checked with the loader (ldd), in either install (docs/wheel.md):
the self-contained wheel links a static OpenCV 4.6.0, so no libopencv is loaded at all (nothing
from the machine's OpenCV); a source install links the system's shared OpenCV."""
import os
import re
import subprocess

import numpy as np
import pytest

import relalt
from relalt import _core

INFO = _core.opencv_info()


def ldd(path):
    """{library name: resolved path or 'not found'} as the dynamic loader resolves them."""
    out = subprocess.run(["ldd", path], capture_output=True, text=True, check=True).stdout
    libs = {}
    for line in out.splitlines():
        m = re.match(r"\s*(\S+) => (.+?)(?: \(0x[0-9a-f]+\))?$", line)
        if m:
            libs[m.group(1)] = m.group(2)
    return libs


@pytest.fixture(scope="module")
def core_libs():
    return ldd(_core.__file__)


def test_every_library_resolves(core_libs):
    assert core_libs, "ldd listed no library"
    missing = [n for n, p in core_libs.items() if p == "not found"]
    assert not missing, missing


def test_opencv_is_where_the_build_says(core_libs):
    opencv = {n: p for n, p in core_libs.items() if n.startswith("libopencv")}
    if not INFO["shared"]:
        # The wheel: the OpenCV of PyPI's 4.6.0.66 sdist (Debian 12's version), inside _core itself.
        assert opencv == {}, opencv
        assert INFO["version"] == "4.6.0"
    else:
        # A source install: the system's OpenCV (Debian's libopencv-dev), outside the package.
        # Debian's soname carries the version: libopencv_core.so.406 for 4.6.0.
        major, minor = INFO["version"].split(".")[:2]
        core = opencv.get(f"libopencv_core.so.{major}{int(minor):02d}")
        assert core is not None, opencv
        pkg = os.path.dirname(os.path.realpath(relalt.__file__))
        assert not os.path.realpath(core).startswith(pkg + os.sep), core
        assert {"libopencv_imgproc", "libopencv_video", "libopencv_aruco"} <= {n.split(".so")[0] for n in opencv}


def test_video_backends_match_the_linkage():
    # The static build has no ffmpeg: only OpenCV's own MJPEG AVI reader and writer (and its
    # image-sequence backend, which relalt does not use: folders are read with imread).
    assert "CV_MJPEG" in INFO["video_readers"] and "CV_MJPEG" in INFO["video_writers"]
    if not INFO["shared"]:
        assert set(INFO["video_readers"]) == set(INFO["video_writers"]) == {"CV_IMAGES", "CV_MJPEG"}


def test_unreadable_video_says_what_to_do(tmp_path):
    bad = tmp_path / "clip.mp4"
    bad.write_bytes(b"\0" * 64)  # not a video any backend opens
    with pytest.raises(ValueError, match="cannot open video") as e:
        _core.FrameSource(str(bad))
    if "FFMPEG" not in INFO["video_readers"] and "GSTREAMER" not in INFO["video_readers"]:
        assert "MJPEG .avi" in str(e.value) and "ffmpeg -i" in str(e.value)
        assert "\n" not in str(e.value)


def test_mjpeg_avi_reads_in_every_build(tmp_path):
    # What the wheel's video reading can do without ffmpeg: OpenCV's own MJPEG AVI reader. The
    # file is written by cv2's ffmpeg (the test extra's opencv-python-headless), as a user's
    # `ffmpeg -c:v mjpeg` conversion would be; frames checked against what was written.
    import cv2

    rng = np.random.default_rng(13)
    frames = [cv2.GaussianBlur(rng.integers(0, 256, (48, 64), dtype=np.uint8), (7, 7), 2) for _ in range(5)]
    path = str(tmp_path / "clip.avi")
    w = cv2.VideoWriter(path, cv2.CAP_FFMPEG, cv2.VideoWriter_fourcc(*"MJPG"), 10.0, (64, 48))
    assert w.isOpened()
    for f in frames:
        w.write(cv2.cvtColor(f, cv2.COLOR_GRAY2BGR))
    w.release()
    src = _core.FrameSource(path)
    assert src.fps == pytest.approx(10.0) and src.count == 5
    got = [src.read() for _ in range(5)]
    assert src.read() is None
    for a, b in zip(got, frames):
        assert a.shape == b.shape and np.abs(a.astype(int) - b).mean() < 3  # JPEG is lossy
