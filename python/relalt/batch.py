"""``relalt batch``: many flights at once on Dask (``pip install 'relalt[batch]'``), from one laptop
(a LocalCluster, one single-threaded worker process per core) to a cluster (``--scheduler
tcp://host:8786``). One task per flight: a flight is `relalt run`'s own code (relalt.batch_task),
so its outputs are those of `relalt run`, bit for bit; the tracker needs the frames in order, so a
flight is not split. docs/batch.md: the manifest, resume, faults and the measured scaling.

    import relalt.batch
    rows = relalt.batch.run("flights.csv", "out")       # or client=distributed.Client(...)
"""

from __future__ import annotations

import csv
import math
import os
import shutil
import sys
from typing import Any, Dict, List, Optional

from .batch_manifest import Flight, ManifestError, read as read_manifest
from .batch_task import TMP_PREFIX, record, run_flight
from .replay_loop import _progress

SUMMARY = "summary.csv"
#: set in each local worker before it imports anything: one thread per worker process, so that N
#: workers on N cores do not oversubscribe them (OpenCV's TBB pool, BLAS, OpenMP); and glibc's
#: malloc thresholds high (Dask's MALLOC_TRIM_THRESHOLD_=65536 sends every frame-sized buffer
#: through mmap/munmap: a 150-frame 640x480 flight took 1.4x as long; bench/batch_bench.py)
WORKER_ENV = {"OPENCV_FOR_THREADS_NUM": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
              "MKL_NUM_THREADS": "1", "MALLOC_TRIM_THRESHOLD_": str(128 << 20),
              "MALLOC_MMAP_THRESHOLD_": str(32 << 20)}
#: how often a flight may take its worker down before it is reported failed (Dask's allowed-failures)
ALLOWED_FAILURES = 3


def _distributed() -> Any:
    try:
        import distributed
    except ImportError:
        raise ManifestError("relalt batch needs Dask: pip install 'relalt[batch]'") from None
    return distributed


def local_cluster(workers: Optional[int] = None, dashboard: Optional[str] = ":8787") -> Any:
    """A LocalCluster on loopback: `workers` processes (default: one per core), one thread each."""
    d = _distributed()
    n = workers or os.cpu_count() or 1
    return d.LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                          dashboard_address=dashboard, env=dict(WORKER_ENV))


def dashboard_link(client: Any) -> str:
    """The Dask dashboard's address, or why there is none."""
    # dashboard_link is made from a template even when no dashboard runs (it needs bokeh).
    if "dashboard" not in client.scheduler_info(n_workers=0).get("services", {}):
        return "none (the scheduler runs no dashboard: pip install bokeh)"
    return client.dashboard_link


def _collect(client: Any, flights: List[Flight], out: str, progress: bool) -> Dict[str, Dict[str, Any]]:
    d = _distributed()
    todo = [f for f in flights if not f.error]
    futures = {client.submit(run_flight, f.name, f.argv, out, key=f"relalt-flight-{f.name}-{os.urandom(4).hex()}",
                             pure=False): f.name for f in todo}
    bar = _progress(len(futures), "flights", unit="flight") if progress else None
    done: Dict[str, Dict[str, Any]] = {}
    try:
        for fut in d.as_completed(list(futures)):
            name = futures[fut]
            try:
                done[name] = fut.result()
            except d.KilledWorker:
                done[name] = record(name, "failed", error=f"its worker died {ALLOWED_FAILURES + 1} times running it "
                                    "(a crash or out of memory: see the workers' logs)")
            except Exception as e:  # e.g. a worker that cannot import relalt
                done[name] = record(name, "failed", error=f"{type(e).__name__}: {e}".splitlines()[0])
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return done


def _clean(out: str) -> None:
    """Temporary folders left by workers that died mid-flight (their flights ran again elsewhere)."""
    for name in os.listdir(out):
        if name.startswith(TMP_PREFIX):
            shutil.rmtree(os.path.join(out, name), ignore_errors=True)


def write_summary(path: str, rows: List[Dict[str, Any]]) -> None:
    """The summary CSV, written to a temporary file and renamed."""
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if isinstance(v, float) and not math.isfinite(v) else
                            f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    os.replace(tmp, path)


def run(manifest: str, out: str, client: Any = None, workers: Optional[int] = None,
        progress: bool = False, frame: Optional[bool] = None) -> Any:
    """Replays every flight of `manifest` into out/NAME (what `relalt run` writes) and writes
    out/summary.csv; returns the summary, one record per manifest row in order (name, state: done,
    skipped (its outputs were complete and of the same inputs) or failed, error, frames, estimated,
    h_median/min/max, n_<status> per PipelineStatus, seconds, worker, key). `client`: a
    distributed.Client (default: a LocalCluster of `workers` processes for this call). `frame`:
    a pandas DataFrame instead of a list (default: when pandas is installed).
    ManifestError when the manifest cannot be read."""
    flights = read_manifest(manifest)
    os.makedirs(out, exist_ok=True)
    own = None
    if client is None:
        d = _distributed()
        own = local_cluster(workers, dashboard=None)
        client = d.Client(own)
    try:
        done = _collect(client, flights, out, progress)
    finally:
        if own is not None:
            client.close()
            own.close()
    _clean(out)
    rows = [record(f.name, "failed", error=f"line {f.line}: {f.error}") if f.error else done[f.name] for f in flights]
    write_summary(os.path.join(out, SUMMARY), rows)
    return _as_frame(rows, frame)


def _as_frame(rows: List[Dict[str, Any]], frame: Optional[bool]) -> Any:
    if frame is False:
        return rows
    try:
        import pandas as pd
    except ImportError:
        if frame:
            raise
        return rows
    return pd.DataFrame(rows)


def format_summary(rows: List[Dict[str, Any]]) -> str:
    """The summary as a text table (one line per flight)."""
    lines = [f"{'flight':<16} {'state':<8} {'frames':>6} {'est.':>6} {'h median':>9} {'h range':>17} {'s':>6}  statuses"]
    for r in rows:
        h = "" if not math.isfinite(r["h_median"]) else f"{r['h_median']:.3f}"
        rng = "" if not math.isfinite(r["h_min"]) else f"{r['h_min']:.3f}..{r['h_max']:.3f}"
        sec = "" if not math.isfinite(r["seconds"]) else f"{r['seconds']:.1f}"
        st = ", ".join(f"{k[2:]}: {v}" for k, v in r.items() if k.startswith("n_") and v)
        lines.append(f"{r['name']:<16} {r['state']:<8} {r['frames']:>6} {r['estimated']:>6} {h:>9} {rng:>17} {sec:>6}  "
                     + (st if r["state"] != "failed" else f"error: {r['error']}"))
    return "\n".join(lines)


def main(args: Any) -> int:
    """`relalt batch` (relalt.batch_cli parses it): 0 when every flight is done or skipped, 1 when
    any failed; ManifestError (exit 2) for a manifest that cannot be read."""
    if args.scheduler and args.workers:
        raise ManifestError("--workers is the size of the local cluster: give it without --scheduler "
                            "(a cluster has the workers it has)")
    if args.workers is not None and args.workers < 1:
        raise ManifestError("--workers must be >= 1")
    flights = read_manifest(args.manifest)  # before starting a cluster: an unreadable manifest is quick to say
    d = _distributed()
    cluster = None if args.scheduler else local_cluster(args.workers)
    client = d.Client(args.scheduler or cluster)
    try:
        n = len(client.scheduler_info(n_workers=-1)["workers"]) if args.scheduler else len(cluster.workers)
        print(f"relalt batch: {len(flights)} flight(s) on {args.scheduler or 'a local cluster'} ({n} worker(s)); "
              f"dashboard: {dashboard_link(client)}", flush=True)
        rows = run(args.manifest, args.out, client=client, progress=True, frame=False)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    print(format_summary(rows))
    failed = sum(r["state"] == "failed" for r in rows)
    skipped = sum(r["state"] == "skipped" for r in rows)
    print(f"  {len(rows) - failed - skipped} done, {skipped} skipped (complete, same inputs), {failed} failed"
          f" -> {os.path.join(args.out, SUMMARY)}")
    return 1 if failed else 0


if __name__ == "__main__":  # pragma: no cover - python -m relalt.batch: the command line's entry point
    from .cli import main as _cli_main
    sys.exit(_cli_main(["batch"] + sys.argv[1:]))
