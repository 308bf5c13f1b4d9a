#!/usr/bin/env python3
"""Real-footage accuracy of `relalt run`: a table of |Δh|/h per sequence and click
pair for relalt, a plain OpenCV LK baseline from the same clicks, and the floor (the reference
image points through the same formula). The harness is tests/python/realdata.py; the tests
that pin these figures are tests/python/test_real_footage.py.

  .venv/bin/python scripts/real_footage.py [--sequence cube|mbt|paper|all] [--refine MODE] [--out DIR]

--refine MODE is handed to `relalt run --refine MODE` as it is.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from typing import Dict, List, Sequence

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests", "python"))  # the tests' helpers
import realdata as rd  # noqa: E402

HEADER = f"{'sequence':<9} {'pair':<13} {'click':<9} {'method':<7} {'frames':>7} {'max %':>8} {'median %':>9} {'track px max/med':>17}"


def _pct(x: float) -> str:
    return "nan" if not math.isfinite(x) else f"{100 * x:.3f}"


def _rows(seq: str, pair: str, click: str, figs: Dict[str, "rd.Figures"]) -> List[str]:
    out = []
    for method, f in figs.items():
        track = "" if not math.isfinite(f.track_max) else f"{f.track_max:.2f} / {f.track_median:.2f}"
        frames = "" if method == "bound" else f"{f.estimated}/{f.frames}"
        out.append(f"{seq:<9} {pair:<13} {click:<9} {method:<7} {frames:>7} {_pct(f.max):>8} {_pct(f.median):>9} {track:>17}")
    return out


def cube(work: str, extra: Sequence[str]) -> None:
    t0 = time.perf_counter()
    s = rd.cube_sequence(os.path.join(work, "cube"))
    print(f"ViSP cube/: {len(s.h)} frames; calibrateCamera on the 12 dots (spacing = 1 unit; h/l is "
          f"scale-free): RMS {s.calib_rms:.4f} px, fx {s.K[0, 0]:.1f} fy {s.K[1, 1]:.1f} cx {s.K[0, 2]:.1f} "
          f"cy {s.K[1, 2]:.1f} (σ {', '.join(f'{x:.1f}' for x in s.intrinsics_sigma)}); PnP RMS ≤ "
          f"{s.pnp_rms.max():.3f} px; grid residual ≤ {s.grid_residual.max():.3f} px; "
          f"h {s.h.min():.1f}..{s.h.max():.1f} units")
    print(HEADER)
    for name, pair in rd.CUBE_PAIRS.items():
        for rounded in (False, True):
            out = os.path.join(work, "cube", f"run-{name}-{'rounded' if rounded else 'subpixel'}")
            figs = rd.cube_pair(s, pair, rounded, out, extra)
            print("\n".join(_rows("cube", name, "rounded" if rounded else "subpixel", figs)))
    print(f"  ({time.perf_counter() - t0:.1f} s; bound = floor + first-order cost of the click offset + "
          f"{rd.TRACK_ALLOWANCE_MAX:g} px (max) / {rd.TRACK_ALLOWANCE_MEDIAN:g} px (median) per point)\n")


def mbt() -> None:
    fr = rd.mbt_frame0()
    print("ViSP mbt/cube frame 0: published intrinsics and pose; relalt.estimate of an 84 mm edge")
    print(f"{'edge':<14} {'h ref m':>8} {'px':>6} {'projected corners':>18} {'image corners':>14} "
          f"{'δ max px':>9} {'bound':>8}")
    for name in rd.MBT_PAIRS:
        m = rd.mbt_pair(fr, name)
        print(f"{name:<14} {m['h_ref']:>8.4f} {m['length_px']:>6.1f} {m['err_projected']:>18.1e} "
              f"{_pct(m['err_image']) + ' %':>14} {m['delta_max']:>9.2f} {_pct(m['bound']) + ' %':>8}")
    print("  (image corners: cv2.cornerSubPix from the projections; δ: their distance from the projections)\n")


def paper(work: str, extra: Sequence[str]) -> None:
    t0 = time.perf_counter()
    r = rd.paper_render(os.path.join(work, "paper"))
    figs = rd.paper_figures(r, os.path.join(work, "paper", "run"), extra)
    print(f"Paper experiment rendered with cv2 (aero1.jpg floor, {len(r.h)} frames at {r.fps:g} fps, "
          f"h {r.h.min():.2f}..{r.h.max():.2f} m, 125 mm target, blur/noise/exposure/JPEG, 0.2° attitude noise)")
    print(HEADER)
    print("\n".join(_rows("paper", "125 mm", "exact", figs)))
    print(f"  ({time.perf_counter() - t0:.1f} s; targets after the tracker fix: max ≤ 2 %, median ≤ 0.5 %)\n")


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sequence", choices=("cube", "mbt", "paper", "all"), default="all")
    p.add_argument("--refine", default=None, help="passed to `relalt run --refine`")
    p.add_argument("--out", default=None, help="keep the generated files and relalt run outputs here "
                                               "(default: a temporary folder)")
    args = p.parse_args(argv)
    extra = [] if args.refine is None else ["--refine", args.refine]
    with tempfile.TemporaryDirectory(prefix="relalt-real-") as tmp:
        work = args.out or tmp
        if args.sequence in ("cube", "all"):
            cube(work, extra)
        if args.sequence in ("mbt", "all"):
            mbt()
        if args.sequence in ("paper", "all"):
            paper(work, extra)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except (FileNotFoundError, RuntimeError) as e:
        print(f"real_footage: error: {e}", file=sys.stderr)
        sys.exit(2)
