#!/usr/bin/env python3
"""The tracker on many renders that no figure was chosen on: drift and σ_h coverage over seeded
sets of tests/python/squares_render.py sequences (the renders bench/tracker_drift.py and
bench/pixel_sigma_coverage.py quote are seeds 1–6; these are others of the same kind).

Per sequence (120 frames, the tracker started at the exact frame-0 corners, default options; one
run of it, bench/pixel_sigma_bias.py's: the frames after the first with both points measured):
the tracked points' mean and max error against the exact corners [px], plain
cv2.calcOpticalFlowPyrLK's from the same start, and the share of frames with |Δh| ≤ 2σ_h (σ_h
from the tracker's position_cov, exact attitude: relalt.estimate called directly). Per set: the mean of the sequences' mean errors, how many
sequences miss mean ≤ 0.1 px or max ≤ 0.3 px, the coverage pooled over all frames, and how
many sequences land below, inside and above 93–97 %.

  .venv/bin/python bench/tracker_seeds.py [--sets 101-140,201-240] [--frames 120] [--each]

--each prints every sequence's row. About 3 s per sequence.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from typing import List, Tuple

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests", "python"))  # the tests' helpers
sys.path.insert(0, os.path.join(ROOT, "bench"))
import pixel_sigma_bias as psb  # noqa: E402
import realdata as rd  # noqa: E402
import squares_render as sr  # noqa: E402
import tracker_drift as td  # noqa: E402


def seed_range(text: str) -> List[int]:
    a, _, b = text.partition("-")
    return list(range(int(a), int(b or a) + 1))


def one(work: str, seed: int, frames: int) -> Tuple[float, float, float, float, float, np.ndarray]:
    """(relalt mean, max error, LK mean, max error [px], coverage [%], |Δh|/σ_h per frame) of one render."""
    q = sr.sequence(os.path.join(work, str(seed)), frames=frames, seed=seed)
    truth = q.corners[:, list(sr.TARGET)]
    r = psb.track(q.images, truth, rd.intrinsics(sr.K), q.C_cv, q.length, q.h, 0)
    e, z = r["err"], r["z"]
    lk = td.errors(rd.lk_track(q.images, truth[0]), truth)[1:]
    return (float(e.mean()), float(e.max()), float(np.nanmean(lk)), float(np.nanmax(lk)),
            100.0 * float(np.mean(z <= 2.0)), z)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--sets", default="101-140,201-240", help="seed ranges, comma-separated (default: %(default)s)")
    p.add_argument("--frames", type=int, default=120)
    p.add_argument("--each", action="store_true", help="print every sequence")
    a = p.parse_args()
    tmp = tempfile.TemporaryDirectory(prefix="relalt-seeds-")  # the renders: ~20 MB a sequence, removed at exit
    work = tmp.name
    print("error vs the exact corners [px]; coverage: frames with |dh| <= 2 sigma_h [%]")
    for name in a.sets.split(","):
        rows, zs = [], []
        for s in seed_range(name):
            *r, z = one(work, s, a.frames)
            rows.append(r)
            zs.append(z)
            if a.each:
                print(f"  render{s:<4} relalt {r[0]:.3f}/{r[1]:.3f}  LK {r[2]:.2f}/{r[3]:.2f}  coverage {r[4]:5.1f} %")
        m = np.array(rows)
        c = m[:, 4]
        pooled = 100.0 * float(np.mean(np.concatenate(zs) <= 2.0))
        print(f"seeds {name} ({len(m)} sequences): relalt mean {m[:, 0].mean():.3f}, worst max {m[:, 1].max():.3f}; "
              f"mean > 0.1 in {int((m[:, 0] > 0.1).sum())}, max > 0.3 in {int((m[:, 1] > 0.3).sum())} | "
              f"LK mean {m[:, 2].mean():.2f}, worst max {m[:, 3].max():.2f} | coverage pooled {pooled:.1f} %, "
              f"sequences below / in / above 93-97 %: {int((c < 93).sum())} / {int(((c >= 93) & (c <= 97)).sum())} / "
              f"{int((c > 97).sum())}, median {np.median(c):.1f} %, lowest {c.min():.1f} %")


if __name__ == "__main__":
    main()
