"""``relalt demo``: its arguments and the command (relalt.demo does the work)."""

from __future__ import annotations

import argparse
import os
import time
from typing import Any

from .cli_common import CliError
from .demo import DEFAULT_OUT, DEMO_SCENARIOS, MARKER_SCENARIOS, SCENARIOS, demo_scenario, format_summary


def add_parser(sub: Any) -> None:
    d = sub.add_parser("demo", help="simulated flights through the pipeline: CSV, plots, summary")
    d.add_argument("--scenario", choices=SCENARIOS + MARKER_SCENARIOS,
                   help="one scenario (default: paper-stationary, paper-moving and paper-moving-marker, the "
                        "same flight with an AprilTag found without a click)")
    d.add_argument("--out", default=DEFAULT_OUT, help=f"output folder (default ./{DEFAULT_OUT})")
    d.add_argument("--frames", type=int, default=None, help="frames per scenario (default: the preset's)")
    d.add_argument("--seed", type=int, default=1, help="simulation seed (default 1)")
    d.add_argument("--no-plots", action="store_true", help="CSV and summary only (no plots, no contact sheet)")
    d.add_argument("--overlay", action="store_true",
                   help="also write overlay.mp4: every frame with the points, their states, h and the status")


def cmd_demo(args: argparse.Namespace) -> int:
    names = [args.scenario] if args.scenario else list(DEMO_SCENARIOS)
    if args.frames is not None and args.frames < 2:
        raise CliError("--frames must be >= 2")
    t0 = time.perf_counter()
    ok = True
    for name in names:
        s = demo_scenario(name, args.out, args.frames, args.seed, plots=not args.no_plots, overlay=args.overlay)
        print(format_summary(s))
        extra = ", overlay" if args.overlay else ""
        print(f"  -> {os.path.join(args.out, name)}/ (frames.csv, *.png, contact.png{extra}, summary.txt)"
              if not args.no_plots else f"  -> {os.path.join(args.out, name)}/ (frames.csv{extra}, summary.txt)")
        ok &= s.passed
    print(f"relalt demo: {len(names)} scenario(s) in {time.perf_counter() - t0:.1f} s; "
          f"targets {'all met' if ok else 'NOT all met'}")
    return 0 if ok else 1
