"""relalt run against decoding alone, on the same file: frames per second of relalt's own reader
(FrameSource, read and dropped) and of a whole `relalt run` (--no-plots), after its start-up.
Each is measured --repeat times, alternately, and the best of each is printed (on a machine shared
with other work the best is the run least disturbed), with every ratio run / decode beside it.

The video: a real aerial photograph (opencv-doc aero3.jpg) resized to the frame size and panned
2 px per frame, MJPG in an .avi (what OpenCV writes everywhere), written to a temporary folder.

    .venv/bin/python bench/run_vs_decode.py                  # 1080p and 4K, 300 frames, best of 3
    .venv/bin/python bench/run_vs_decode.py --sizes 1920x1080 --frames 120
"""

from __future__ import annotations

import argparse
import contextlib
import io
import math
import os
import tempfile
import time

import cv2
import numpy as np

import relalt
from relalt import _core, cli

DATA = os.environ.get("RELALT_OPENCV_DATA_DIR", "/usr/share/doc/opencv-doc/examples/data")
FPS = 30.0


def write_video(path: str, size: tuple, frames: int) -> np.ndarray:
    """The panned photo; returns the two clicked points of frame 0."""
    w, h = size
    photo = cv2.imread(os.path.join(DATA, "aero3.jpg"), cv2.IMREAD_COLOR)
    if photo is None:
        raise SystemExit(f"install Debian's opencv-doc: {DATA}/aero3.jpg")
    big = cv2.resize(photo, (w + 2 * frames + 8, h + 8), interpolation=cv2.INTER_LINEAR)
    vw = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*"MJPG"), FPS, (w, h))
    for k in range(frames):
        vw.write(big[4:4 + h, 2 * k:2 * k + w])
    vw.release()
    g = cv2.cvtColor(big[4:4 + h, :w], cv2.COLOR_BGR2GRAY)
    c = cv2.goodFeaturesToTrack(g[h // 4:3 * h // 4, w // 4:w // 2], 1, 0.01, 10).reshape(2) + (w // 4, h // 4)
    d = cv2.goodFeaturesToTrack(g[h // 4:3 * h // 4, w // 2:3 * w // 4], 1, 0.01, 10).reshape(2) + (w // 2, h // 4)
    return np.array([c, d], float)


def decode_rate(path: str) -> tuple:
    src = _core.FrameSource(path)
    t0 = time.perf_counter()
    n = 0
    while src.read() is not None:
        n += 1
    return n, n / (time.perf_counter() - t0)


def run_rate(path: str, clicks: np.ndarray, frames: int, size: tuple, work: str) -> float:
    tel = os.path.join(work, "tel.csv")
    with open(tel, "w") as f:
        f.write("t,roll,pitch,yaw,north,east,down\n")
        for k in range(frames + 2):
            f.write(f"{k / FPS!r},0,0,0,0,0,-50\n")
    yml = os.path.join(work, "cam.yml")
    w, h = size
    fs = cv2.FileStorage(yml, cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", w)
    fs.write("image_height", h)
    fs.write("camera_matrix", np.array([[w, 0, (w - 1) / 2], [0, w, (h - 1) / 2], [0, 0, 1]], float))
    fs.write("distortion_coefficients", np.zeros((1, 5)))
    fs.release()
    out = io.StringIO()
    argv = ["run", "--video", path, "--telemetry", tel, "--intrinsics", yml, "--length", "10",
            "--points", ",".join(repr(float(x)) for x in clicks.ravel()), "--out", os.path.join(work, "run"),
            "--no-plots"]
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        rc = cli.main(argv)
    if rc != 0:
        raise SystemExit(f"relalt run failed ({rc}): {out.getvalue()}")
    # "relalt run: N frames in S s": the pipeline's own time, after the start-up (reading the
    # telemetry, opening the video, the first frame).
    line = next(x for x in out.getvalue().splitlines() if x.startswith("relalt run:"))
    n, s = int(line.split()[2]), float(line.split()[5])
    return n / s


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="1920x1080,3840x2160")
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    print(f"relalt {relalt.__version__}; OpenCV {cv2.__version__} writes the video, relalt's own reads it")
    for s in a.sizes.split(","):
        size = tuple(int(x) for x in s.split("x"))
        with tempfile.TemporaryDirectory() as work:
            path = os.path.join(work, "v.avi")
            clicks = write_video(path, size, a.frames)
            decs, runs = [], []
            for _ in range(max(1, a.repeat)):
                n, dec = decode_rate(path)
                decs.append(dec)
                runs.append(run_rate(path, clicks, n, size, work))
            dec, run = max(decs), max(runs)
            each = ", ".join(f"{r / d:.2f}" for r, d in zip(runs, decs))
            print(f"{s} MJPG, {n} frames: decode alone {dec:.1f} frames/s, relalt run {run:.1f} frames/s "
                  f"({run / dec:.2f}x decode; best of {len(decs)}; each pair: {each})")


if __name__ == "__main__":
    main()
