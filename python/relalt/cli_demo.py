"""``relalt demo``: its arguments and the command (relalt.demo does the work)."""

from __future__ import annotations

import argparse
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Iterator, List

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
    for name, s in zip(names, _scenarios(names, args)):
        print(format_summary(s))
        extra = ", overlay" if args.overlay else ""
        print(f"  -> {os.path.join(args.out, name)}/ (frames.csv, *.png, contact.png{extra}, summary.txt)"
              if not args.no_plots else f"  -> {os.path.join(args.out, name)}/ (frames.csv{extra}, summary.txt)")
        ok &= s.passed
    print(f"relalt demo: {len(names)} scenario(s) in {time.perf_counter() - t0:.1f} s; "
          f"targets {'all met' if ok else 'NOT all met'}")
    return 0 if ok else 1


def _scenarios(names: List[str], args: argparse.Namespace) -> Iterator[Any]:
    """Each scenario's Summary, in the order of `names`. Scenarios are independent (own folder,
    own seed): with several cores they run in worker processes, one per core, and are still
    printed in order."""
    kw = dict(frames=args.frames, seed=args.seed, plots=not args.no_plots, overlay=args.overlay)
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    workers = min(len(names), cores)
    if workers < 2:
        for name in names:
            yield demo_scenario(name, args.out, **kw)
        return
    # fork: the workers start with relalt imported (spawn would import it again in each).
    ctx = multiprocessing.get_context("fork" if "fork" in multiprocessing.get_all_start_methods() else None)
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        futures = [pool.submit(demo_scenario, name, args.out, **kw) for name in names]
        for f in futures:
            yield f.result()
