"""Flights per hour of `relalt batch` with 1 and 2 workers, and its overhead over two plain loops of
`relalt run`: a shell loop (one `relalt run` process per flight, what a user writes first) and
cli.main in this process, one flight after the other (the strictest baseline: no start-up at all).

    .venv/bin/python bench/batch_bench.py [--flights 8] [--frames 150] [--scenario paper-moving]

Simulated flights (relalt.batch_sim: an MJPG video, telemetry CSV, calibration), CSV only (no
plots). Times are wall-clock; 'batch' includes the LocalCluster's start and stop, 'batch, warm' is
batch.run on a cluster already up (what a long batch amortizes the start to).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time

from relalt import batch, batch_sim, cli
from relalt.batch_manifest import read as read_manifest


def _loop(manifest: str, out: str) -> float:
    """The manifest's flights through `relalt run`, one after the other, in this process."""
    flights = read_manifest(manifest)
    t0 = time.perf_counter()
    for fl in flights:
        argv = ["run", *fl.argv, "--out", os.path.join(out, fl.name)]
        with open(os.devnull, "w") as null:
            stdout, sys.stdout = sys.stdout, null
            try:
                assert cli.main(argv) == 0
            finally:
                sys.stdout = stdout
    return time.perf_counter() - t0


def _shell_loop(manifest: str, out: str) -> float:
    """The same flights as `relalt run` processes, one after the other (a shell for-loop)."""
    flights = read_manifest(manifest)
    t0 = time.perf_counter()
    for fl in flights:
        argv = [sys.executable, "-m", "relalt", "run", *fl.argv, "--out", os.path.join(out, fl.name)]
        subprocess.run(argv, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def _batch(manifest: str, out: str, workers: int) -> tuple:
    import distributed
    t0 = time.perf_counter()
    with batch.local_cluster(workers, dashboard=None) as cluster, distributed.Client(cluster) as client:
        t1 = time.perf_counter()
        rows = batch.run(manifest, out, client=client, frame=False)
        warm = time.perf_counter() - t1
    assert all(r["state"] == "done" for r in rows), rows
    return time.perf_counter() - t0, warm


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--flights", type=int, default=8)
    p.add_argument("--frames", type=int, default=150)
    p.add_argument("--scenario", default="paper-moving")
    a = p.parse_args()
    d = tempfile.mkdtemp(prefix="relalt-batch-bench-")
    try:
        rows = []
        for i in range(a.flights):
            r = batch_sim.write_flight(os.path.join(d, f"f{i}"), a.scenario, frames=a.frames, seed=100 + i)
            r["no_plots"] = "1"
            rows.append(r)
        manifest = os.path.join(d, "manifest.csv")
        batch_sim.write_manifest(manifest, rows)
        n = a.flights
        print(f"{n} flights x {a.frames} frames ({a.scenario}, MJPG video), {os.cpu_count()} cores; wall times")
        shell = _shell_loop(manifest, os.path.join(d, "shell"))
        print(f"  shell loop of relalt run:   {shell:7.2f} s  {3600 * n / shell:8.0f} flights/hour")
        loop = _loop(manifest, os.path.join(d, "loop"))
        print(f"  in-process loop:            {loop:7.2f} s  {3600 * n / loop:8.0f} flights/hour")
        for w in (1, 2):
            wall, warm = _batch(manifest, os.path.join(d, f"batch{w}"), w)
            print(f"  batch, {w} worker(s):         {wall:7.2f} s  {3600 * n / wall:8.0f} flights/hour"
                  f"  (warm: {warm:6.2f} s, {3600 * n / warm:6.0f}/h)"
                  + (f"  overhead vs shell loop {100 * (wall / shell - 1):+.1f} %, vs in-process loop "
                     f"{100 * (wall / loop - 1):+.1f} % (warm {100 * (warm / loop - 1):+.1f} %)"
                     if w == 1 else f"  speed-up vs 1 worker (warm): x{one / warm:.2f}"))
            if w == 1:
                one = warm
    finally:
        shutil.rmtree(d, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
