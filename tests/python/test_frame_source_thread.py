"""relalt's reader decodes ahead on a thread of its own: the frames are still exactly those of
OpenCV's own reader, in order; stopping early or dropping the reader never hangs; and what the
decoder prints from that thread stays off the terminal while relalt's own messages reach it."""

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import relalt
from relalt import _core

cv2 = pytest.importorskip("cv2")

DATA = os.environ.get("RELALT_OPENCV_DATA_DIR", "/usr/share/doc/opencv-doc/examples/data")
VTEST = os.path.join(DATA, "vtest.avi")


def _open_or_skip(path):
    try:
        return relalt.FrameSource(path)
    except ValueError as e:  # the wheel's OpenCV reads MJPEG .avi only
        pytest.skip(f"this build cannot read {path}: {e}")


def _cv2_frames(path, n=None):
    cap = cv2.VideoCapture(path)
    out = []
    while n is None or len(out) < n:
        ok, img = cap.read()
        if not ok:
            break
        out.append(cv2.cvtColor(img, cv2.COLOR_BGR2GRAY))
    return out


def _mjpeg(path, frames=40, size=(320, 240)):
    rng = np.random.default_rng(4)
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, size)
    base = cv2.GaussianBlur(rng.integers(0, 256, (size[1] + 8, size[0] + 2 * frames, 3), dtype=np.uint8), (5, 5), 0)
    for k in range(frames):
        w.write(np.ascontiguousarray(base[4:4 + size[1], 2 * k:2 * k + size[0]]))
    w.release()
    return path


@pytest.mark.skipif(not os.path.isfile(VTEST), reason="needs Debian's opencv-doc (vtest.avi)")
def test_frames_are_opencvs_own_and_in_order():
    src = _open_or_skip(VTEST)
    mine = []
    while (img := src.read()) is not None:
        assert img.dtype == np.uint8 and img.ndim == 2 and img.flags.c_contiguous
        mine.append(img)
    assert src.index == len(mine) and src.read() is None
    ref = _cv2_frames(VTEST)
    assert len(mine) == len(ref) > 100
    if relalt._core.opencv_info()["version"] == cv2.__version__:
        assert all(np.array_equal(a, b) for a, b in zip(mine, ref))
        return
    # cv2 here is another OpenCV with another FFmpeg: the same decoder, equal up to rounding (a
    # grey level on < 0.1 % of pixels), while consecutive frames differ by > 0.5 on average:
    # a frame dropped, repeated or swapped fails.
    for k, (a, b) in enumerate(zip(mine, ref)):
        assert np.abs(a.astype(int) - b).mean() < 0.05, k


@pytest.mark.skipif(not os.path.isfile(VTEST), reason="needs Debian's opencv-doc (vtest.avi)")
def test_a_folder_of_real_frames_bytewise_and_in_order(tmp_path):
    cap = cv2.VideoCapture(VTEST)
    want = []
    for k in range(60):
        ok, img = cap.read()
        assert ok
        want.append(cv2.cvtColor(img, cv2.COLOR_BGR2GRAY))
        cv2.imwrite(str(tmp_path / f"{k:04d}.png"), want[-1])  # grey PNG: lossless, any libpng
    src = relalt.FrameSource(str(tmp_path))
    got = []
    while (img := src.read()) is not None:
        got.append(img)
    assert len(got) == 60 and all(np.array_equal(a, b) for a, b in zip(got, want))


def test_mjpeg_frames_bytewise_and_in_order(tmp_path):
    path = str(_mjpeg(tmp_path / "v.avi"))
    src = _open_or_skip(path)
    mine = []
    while (img := src.read()) is not None:
        mine.append(img.copy())
    ref = _cv2_frames(path)
    assert len(mine) == len(ref) == 40
    # Different libjpeg builds may differ by a grey level; the order and the frames are the same.
    for k in range(40):
        assert np.abs(mine[k].astype(int) - ref[k].astype(int)).max() <= 2, k
        if k:
            assert not np.array_equal(mine[k], mine[k - 1])


def test_arrays_outlive_the_reader(tmp_path):
    """A frame handed out owns its pixels: still intact after later reads and the reader's end."""
    path = str(_mjpeg(tmp_path / "v.avi", frames=8))
    src = _open_or_skip(path)
    first = src.read()
    kept = first.copy()
    for _ in range(5):
        src.read()
    src.close()
    del src
    assert np.array_equal(first, kept)


def test_folder_prefetch_keeps_order_and_a_bad_image_is_named(tmp_path):
    d = tmp_path / "frames"
    d.mkdir()
    imgs = [np.full((20, 30), 10 * k, np.uint8) for k in range(6)]
    for k, im in enumerate(imgs):
        cv2.imwrite(str(d / f"{k:03d}.png"), im)
    (d / "003.png").write_bytes(b"not a png")
    src = relalt.FrameSource(str(d))
    for k in range(3):
        assert np.array_equal(src.read(), imgs[k])
    for _ in range(2):  # raised at every read from there, never a frame after it
        with pytest.raises(ValueError, match="cannot read image .*003.png"):
            src.read()
    assert src.index == 3


def _python(code, timeout=120):
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          timeout=timeout)


def test_stopping_early_or_dropping_the_reader_never_hangs(tmp_path):
    path = str(_mjpeg(tmp_path / "v.avi", frames=40))
    r = _python(f"""
        import gc, relalt
        from relalt import _core
        for k in range(20):
            s = _core.FrameSource({path!r})
            for _ in range(k % 4):
                s.read()
            if k % 2:
                s.close()
                assert s.read() is None and s.read() is None
            del s
            gc.collect()
        s = _core.FrameSource({path!r})   # left to the interpreter's exit, worker mid-stream
        s.read()
        print("done")
        """)
    assert r.returncode == 0 and r.stdout == "done\n", r.stderr


def test_decoder_output_stays_off_the_terminal_and_relalts_reaches_it(tmp_path):
    """fd 2 written from other threads at any time (as FFmpeg/GStreamer do, from the decoding
    thread) goes to decoder_said; sys.stderr (relalt's messages) still reaches the terminal, and
    the terminal is given back at the end."""
    path = str(_mjpeg(tmp_path / "v.avi", frames=30))
    r = _python(f"""
        import os, sys, threading
        from relalt import _core
        from relalt.cli_run_io import Video
        v = Video(_core, {path!r})
        def decoder_like():
            os.write(2, b"[mjpeg @ 0x1] overread 8\\n")
        t = threading.Thread(target=decoder_like); t.start(); t.join()
        n = 0
        while v.read() is not None:
            n += 1
            if n == 5:
                print("relalt: a warning of ours", file=sys.stderr)
        print(n, v.ended_early(), v.decoder_said)
        os.write(2, b"after\\n")
        print("to the terminal again", file=sys.stderr)
        """)
    assert r.returncode == 0, r.stderr
    assert r.stdout == "30 None ['[mjpeg @ 0x1] overread 8']\n", r.stdout
    assert r.stderr == "relalt: a warning of ours\nafter\nto the terminal again\n", r.stderr


def test_a_truncated_mjpeg_still_ends_early_with_the_decoders_errors_said(tmp_path):
    path = tmp_path / "cut.avi"
    _mjpeg(path, frames=40)
    data = path.read_bytes()
    path.write_bytes(data[:len(data) * 6 // 10])
    try:
        announced = relalt.FrameSource(str(path)).count
    except ValueError:
        pytest.skip("this build's own MJPEG reader cannot open an AVI without its index")
    r = _python(f"""
        from relalt import _core
        from relalt.cli_run_io import Video
        v = Video(_core, {str(path)!r})
        n = 0
        while v.read() is not None:
            n += 1
        print(n)
        print(v.ended_early())
        """)
    assert r.returncode == 0, r.stderr
    n, said = r.stdout.splitlines()
    assert 0 < int(n) < announced
    assert said.startswith(f"the video ended after {n} of the {announced} frames its header announces"), said
    assert "[mjpeg" not in r.stderr and "error" not in r.stderr.lower(), r.stderr
