#!/usr/bin/env python3
"""The tracker under strong perspective on ViSP's rendered castle (tests/python/castle.py: the
window's four corners on a face that turns from frontal to oblique, the reference from the
published poses): per pair of corners, relalt.Tracker (default options) and plain
cv2.calcOpticalFlowPyrLK from the same first-frame reference, mean and max error [px] over the 40
frames, and the frames each measured.

  .venv/bin/python bench/tracker_castle.py
"""

from __future__ import annotations

import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests", "python"))  # the tests' references
import castle  # noqa: E402
import occlusion as oc  # noqa: E402


def main() -> None:
    c = castle.load()
    r = c.reprojection
    print(f"ViSP mbt-depth/Castle-simu: {len(c.images)} frames; reference vs cornerSubPix per frame: "
          f"median {np.median(r):.3f} px, max {r.max():.3f} px")
    print(f"{'pair':<26} {'relalt mean/max':>16} {'measured':>9} | {'LK mean/max':>12}")
    means = []
    for pair in castle.PAIRS:
        ref = castle.pair_reference(c, pair)
        e = np.linalg.norm(oc.relalt_track(c.images, ref[0]) - ref, axis=2)
        e_lk = np.linalg.norm(oc.lk_track(c.images, ref[0]) - ref, axis=2)
        means.append((np.nanmean(e), np.nanmean(e_lk)))
        print(f"{' - '.join(pair):<26} {np.nanmean(e):7.3f} / {np.nanmax(e):.3f} {int(np.isfinite(e).sum()):>5}/{e.size} | "
              f"{np.nanmean(e_lk):5.3f} / {np.nanmax(e_lk):.3f}")
    m = np.array(means)
    print(f"{'all pairs (mean of means)':<26} {m[:, 0].mean():7.3f} {'':>15} | {m[:, 1].mean():5.3f}")


if __name__ == "__main__":
    main()
