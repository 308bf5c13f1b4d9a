#!/usr/bin/env python3
"""refine='corner' from clicks 2 px off: how often init() refuses a single clean L-corner as
ambiguous, and whether it still refuses two real corners within the radius.

Single corners: the 8 corners of the two dark squares of tests/python/squares_render.py (a real
photograph, a white sheet, noise σ 3, JPEG 80; random pose), 4 starts per frame (opposite corners
paired), each click 2 px from the corner in a random direction, seed_radius 6, with a motion blur
of 0–13 px along a random direction. Two corners: the end of a dark bar 6–10 px wide on the sheet,
clicked within 1 px of its middle (both corners within the radius): a refusal is right.

  .venv/bin/python bench/corner_refusal.py [--frames 40]
"""

from __future__ import annotations

import argparse
import math
import os
import sys

import cv2
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests", "python"))  # the tests' helpers
import squares_render as sr  # noqa: E402

import relalt  # noqa: E402


def line_blur(img: np.ndarray, length: int, angle: float) -> np.ndarray:
    if length <= 1:
        return img
    k = np.zeros((length, length))
    c = length // 2
    for s in np.linspace(-c, c, 4 * length):
        k[int(round(c + s * math.sin(angle))), int(round(c + s * math.cos(angle)))] += 1
    return cv2.filter2D(img, -1, k / k.sum(), borderType=cv2.BORDER_REPLICATE)


def start(img: np.ndarray, p1: np.ndarray, p2: np.ndarray) -> str:
    try:
        relalt.Tracker(refine="corner", seed_radius=6.0).init(img, np.array([p1, p2]))
        return "ok"
    except relalt.TrackerError as e:
        return "ambiguous" if any(c == relalt.LossCause.ambiguous_corner for c in e.result.causes) else "other"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--frames", type=int, default=40)
    a = p.parse_args()
    print(f"relalt {relalt.__version__} ({os.path.dirname(relalt.__file__)})")
    print(f"{'case':<28} {'starts':>7} {'refused ambiguous':>18} {'other refusals':>15}")
    for blur in (0, 5, 9, 11, 13):
        rng = np.random.default_rng(5)
        n = amb = other = 0
        for s in range(a.frames):
            img, c = sr.still(s)
            img = line_blur(img, blur, rng.uniform(0, math.pi))
            for i, j in ((0, 2), (1, 3), (4, 6), (5, 7)):
                off = [2 * np.array([math.cos(t), math.sin(t)]) for t in rng.uniform(0, 2 * math.pi, 2)]
                r = start(img, c[i] + off[0], c[j] + off[1])
                n += 1
                amb += r == "ambiguous"
                other += r == "other"
        print(f"{'one L-corner, blur ' + str(blur) + ' px':<28} {n:>7} {amb:>8} ({100 * amb / n:4.1f} %) {other:>15}")
    for width in (6, 8, 10):
        rng = np.random.default_rng(width)
        n = amb = 0
        for s in range(a.frames):
            img, c = sr.still(s)
            img = img.astype(np.float64)
            # A bar on the sheet, from 12 px beside square 1's first corner, width `width`, by supersampling.
            d = c[1] - c[0]
            d /= np.linalg.norm(d)
            nrm = np.array([-d[1], d[0]])
            end = c[0] - 12 * nrm - 8 * d
            S = 8
            x0, y0 = int(end[0]) - 30, int(end[1]) - 30
            yy, xx = (np.mgrid[:60 * S, :60 * S] + 0.5) / S - 0.5
            q = np.stack([xx + x0 - end[0], yy + y0 - end[1]], axis=-1)
            along, across = q @ (-d), q @ nrm
            bar = (along >= 0) & (along <= 20) & (np.abs(across) <= width / 2)
            cov = bar.reshape(60, S, 60, S).mean(axis=(1, 3))
            win = img[y0:y0 + 60, x0:x0 + 60]
            win[...] = win * (1 - cov) + 35 * cov
            img = np.clip(np.round(img), 0, 255).astype(np.uint8)
            click = end + rng.uniform(-1, 1, 2)
            r = start(img, c[4] + 0.5, click)
            n += 1
            amb += r == "ambiguous"
        print(f"{'two corners, bar ' + str(width) + ' px':<28} {n:>7} {amb:>8} ({100 * amb / n:4.1f} %) {'':>15}")


if __name__ == "__main__":
    main()
