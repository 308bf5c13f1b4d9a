"""``relalt frame VIDEO --at T | --index K -o frame.png``: one frame of a video with a pixel grid
drawn over it, to read the coordinates of the two points for ``relalt run --points`` in any
image viewer. The image keeps the video's size (a viewer's pixel coordinates are the frame's);
thin lines every 10 px, stronger ones every 50 px, and every 100 px a line labelled with its
coordinate along the top and left edges."""

from __future__ import annotations

import argparse
import math
import os
from typing import Any

import numpy as np

# 3x5 digits, one string of 15 bits (row by row) per digit.
_DIGITS = ["111101101101111", "010110010010111", "111001111100111", "111001111001111", "101101111001001",
           "111100111001111", "111100111101111", "111001001001001", "111101111101111", "111101111001111"]
_SCALE = 2  # px per font bit


def add_parser(sub: Any) -> None:
    f = sub.add_parser("frame", help="one frame of a video with a pixel grid, to read --points from")
    f.add_argument("video", help="video file or folder of images")
    at = f.add_mutually_exclusive_group(required=True)
    at.add_argument("--at", type=float, help="time from the first frame [s] (at the video's frame rate, or --fps)")
    at.add_argument("--index", type=int, help="frame number, 0 = the first")
    f.add_argument("--fps", type=float, default=None, help="frame rate, for --at on a folder of images")
    f.add_argument("-o", "--out", required=True, help="PNG to write")


def _text(img: np.ndarray, x: int, y: int, s: str, colour: np.ndarray) -> None:
    """Digits at (x, y) (top-left), on a black box so that they read on any frame."""
    w, h = len(s) * 4 * _SCALE, 6 * _SCALE
    y0, x0 = max(0, y), max(0, x)
    img[y0:y + h, x0:x + w] = 0
    for i, ch in enumerate(s):
        bits = np.array([int(b) for b in _DIGITS[int(ch)]], bool).reshape(5, 3)
        glyph = np.kron(bits, np.ones((_SCALE, _SCALE), bool))
        gy, gx = y + _SCALE // 2, x + i * 4 * _SCALE + _SCALE // 2
        sub = img[gy:gy + glyph.shape[0], gx:gx + glyph.shape[1]]
        sub[glyph[:sub.shape[0], :sub.shape[1]]] = colour


def grid(grey: np.ndarray) -> np.ndarray:
    """A BGR copy of the frame with the grid (see the module docstring)."""
    img = np.repeat(grey[:, :, None], 3, axis=2).astype(np.float32)
    h, w = grey.shape
    for step, colour, alpha in ((10, (255, 255, 0), 0.25), (50, (0, 255, 255), 0.5), (100, (0, 0, 255), 0.8)):
        c = np.array(colour, np.float32)
        img[:, ::step] = (1 - alpha) * img[:, ::step] + alpha * c
        img[::step, :] = (1 - alpha) * img[::step, :] + alpha * c
    out = np.clip(img + 0.5, 0, 255).astype(np.uint8)
    white = np.array((255, 255, 255), np.uint8)
    for x in range(100, w, 100):
        _text(out, x + 2, 2, str(x), white)
    for y in range(100, h, 100):
        _text(out, 2, y + 2, str(y), white)
    return out


def cmd_frame(args: argparse.Namespace, core: Any, video_cls: Any, error: type) -> int:
    if args.index is not None and args.index < 0:
        raise error(f"--index {args.index}: must be >= 0")
    if args.at is not None and not (math.isfinite(args.at) and args.at >= 0):
        raise error(f"--at {args.at}: must be a time >= 0 [s]")
    if args.fps is not None and not (math.isfinite(args.fps) and args.fps > 0):
        raise error(f"--fps {args.fps}: must be > 0")
    if not os.path.exists(args.video):
        raise error(f"{args.video}: not found")
    src = video_cls(core, args.video)
    index = args.index
    if index is None:
        fps = args.fps or src.fps
        if not (fps and fps > 0):
            raise error(f"--at: {args.video} does not say its frame rate: give --fps, or --index")
        index = int(round(args.at * fps))
    img = None
    for _ in range(index + 1):
        img = src.read()
        if img is None:
            raise error(f"--index {index}: {args.video} has only {src.read_count} frames")
    core.write_image(args.out, grid(img))
    print(f"frame {index} of {args.video} ({img.shape[1]}x{img.shape[0]}) with a pixel grid: {args.out}")
    return 0
