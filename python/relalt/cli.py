"""The ``relalt`` command line."""

from __future__ import annotations

import argparse
import math
import sys
from typing import Sequence

import numpy as np

from . import _core


def _builtin_example() -> int:
    """A worked example on built-in numbers: a gimballed camera 50 m above a 4.5 m car."""
    deg = math.pi / 180
    K = _core.Intrinsics(1400.0, 1400.0, 959.5, 539.5, (-0.08, 0.03, 0.0, 0.0, 0.0))
    C_cv = _core.camera_from_ned(2 * deg, -3 * deg, 120 * deg, 0.0, 85 * deg)
    p_c = np.array([100.0, -20.0, -50.0])
    front = np.array([104.0, -18.0, 0.0])
    rear = front + 4.5 * np.array([-0.6, 0.8, 0.0])
    pixels = K.project(np.stack([C_cv @ (front - p_c), C_cv @ (rear - p_c)]))
    e = _core.estimate(pixels, K, C_cv, 4.5, camera_ned=p_c)
    print("relalt demo: built-in example (a 4.5 m car seen from 50 m, heading 120 deg)")
    print(f"  pixels            {pixels[0].round(2)} {pixels[1].round(2)}")
    print(f"  relative altitude {e.altitude:.6f} m   (truth 50 m)")
    print(f"  car centre NED    {e.centroid_ned.round(4)}   (truth {((front + rear) / 2).round(4)})")
    print(f"  ground elevation  {_core.ground_elevation(312.0, e.altitude):.3f} m "
          "(camera at 312 m above the datum)")
    return 0 if abs(e.altitude - 50.0) < 1e-6 else 1


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="relalt", description=__doc__)
    parser.add_argument("--version", action="version", version=f"relalt {_core.__version__}")
    sub = parser.add_subparsers(dest="command")
    sub.add_parser("demo", help="run the built-in demonstration")
    args = parser.parse_args(argv)
    if args.command in (None, "demo"):
        return _builtin_example()
    parser.error(f"unknown command {args.command}")
    return 2


if __name__ == "__main__":
    sys.exit(main())
