"""Time to read a 300 s, 100 Hz flight log: relalt's readers against pyulog's and pymavlink's.

    PYTHONPATH=python python bench/logs_bench.py [--seconds 300] [--rate 100]

Writes a synthetic flight (attitude, position, altitude and gimbal at `rate`, a capture every
second) as a ULog, a DataFlash .bin and a tlog with tests/python/logwriters.py, then prints, per
format, relalt.logs.read's time and that of the autopilot project's own reader (pyulog for the
ULog; pymavlink's DFReader and mavlogfile, reading every message as relalt used to).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests", "python"))  # the tests' helpers


def _flight(lw, seconds: float, rate: float):
    n = int(seconds * rate)
    i = np.arange(n)
    t_us = 100_000_000 + np.round(i * 1e6 / rate / 1000).astype(np.int64) * 1000  # ms grid (tlog)
    e = np.stack([0.05 * np.sin(i / 50), 0.03 * np.cos(i / 40), (i * 1e-3) % 3], 1)
    pos = np.stack([i * 1e-2, 2.0 + 0 * i, -30.0 + 0 * i], 1)
    return lw.Flight(t_us, lw.quat_from_euler(*e.T), e, 0.1 + 0 * i, 1.2 + 0 * i, pos, 500.0 + 0 * i,
                     t_us[:: int(rate)])


def _pymavlink_dataflash(path: str) -> int:
    from pymavlink import DFReader
    r = DFReader.DFReader_binary(path)
    k = 0
    while r.recv_msg() is not None:
        k += 1
    return k


def _pymavlink_tlog(path: str) -> int:
    os.environ["MAVLINK20"] = "1"
    from pymavlink import mavutil
    mavutil.set_dialect("all")
    f = mavutil.mavlogfile(path, robust_parsing=True)
    k = 0
    while f.recv_msg() is not None:
        k += 1
    return k


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=300.0)
    ap.add_argument("--rate", type=float, default=100.0)
    a = ap.parse_args()
    import relalt.logs
    import logwriters as lw  # tests/python (on sys.path above)
    f = _flight(lw, a.seconds, a.rate)
    with tempfile.TemporaryDirectory() as d:
        paths = {"ulog": os.path.join(d, "f.ulg"), "dataflash": os.path.join(d, "f.bin"), "tlog": os.path.join(d, "f.tlog")}
        with open(paths["ulog"], "wb") as out:
            out.write(lw.ulog_of(lw.as_float32(f), gimbal="earth"))
        with open(paths["dataflash"], "wb") as out:
            out.write(lw.dataflash_of(f, mount=True)[0])
        with open(paths["tlog"], "wb") as out:
            out.write(lw.tlog_of(lw.as_float32(f), gimbal="earth"))
        print(f"a {a.seconds:g} s flight at {a.rate:g} Hz ({len(f.t_us)} attitude samples):")
        for fmt, p in paths.items():
            t0 = time.perf_counter()
            tel = relalt.logs.read(p)
            ours = time.perf_counter() - t0
            t0 = time.perf_counter()
            if fmt == "ulog":
                import pyulog
                pyulog.ULog(p)
                what = "pyulog.ULog"
            elif fmt == "dataflash":
                _pymavlink_dataflash(p)
                what = "pymavlink DFReader, every message"
            else:
                _pymavlink_tlog(p)
                what = "pymavlink mavlogfile, every message"
            theirs = time.perf_counter() - t0
            print(f"  {fmt:<9} {os.path.getsize(p) / 1e6:6.1f} MB: relalt.logs.read {ours:6.2f} s ({len(tel)} rows); "
                  f"{what} {theirs:6.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
