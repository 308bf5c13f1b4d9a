"""Time to read a 300 s, 100 Hz flight log: relalt's readers against pyulog's and pymavlink's.

    PYTHONPATH=python python bench/logs_bench.py [--seconds 300] [--rate 100]

Writes a synthetic flight (attitude, position, altitude and gimbal at `rate`, a capture every
second) as a ULog, a DataFlash .bin and a tlog with tests/python/logwriters.py, then prints, per
format, relalt.logs.read's time and that of the autopilot project's own reader (pyulog for the
ULog; pymavlink's DFReader and mavlogfile, reading every message as relalt used to), in wall and
CPU time (the figure to quote on a shared machine).

--busy adds what an ArduCopter log also holds beside the messages relalt reads (IMU x3 at 25 Hz,
RATE and PIDR/PIDP/PIDY at 400 Hz, BARO x2, XKF2..4 x2, RCOU, VIBE, CTUN at 10 Hz: about 630 000
messages, 32 MB for 300 s) to the DataFlash log, which relalt walks through and does not decode.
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


#: (name, format, columns, rate [Hz], instances) of the messages --busy adds (ArduCopter's layouts).
BUSY = [("IMU", "QBffffffIIfBBHH", "TimeUS,I,GyrX,GyrY,GyrZ,AccX,AccY,AccZ,EG,EA,T,GH,AH,GHz,AHz", 25, 3),
        ("RATE", "Qffffffffffff", "TimeUS,RDes,R,ROut,PDes,P,POut,YDes,Y,YOut,ADes,A,AOut", 400, 1),
        ("PIDR", "QffffffffffB", "TimeUS,Tar,Act,Err,P,I,D,FF,DFF,Dmod,SRate,Flags", 400, 1),
        ("PIDP", "QffffffffffB", "TimeUS,Tar,Act,Err,P,I,D,FF,DFF,Dmod,SRate,Flags", 400, 1),
        ("PIDY", "QffffffffffB", "TimeUS,Tar,Act,Err,P,I,D,FF,DFF,Dmod,SRate,Flags", 400, 1),
        ("RCOU", "QHHHHHHHHHHHHHH", "TimeUS,C1,C2,C3,C4,C5,C6,C7,C8,C9,C10,C11,C12,C13,C14", 10, 1),
        ("BARO", "QBfffcfIffB", "TimeUS,I,Alt,AltAMSL,Press,Temp,CRt,SMS,Offset,GndTemp,H", 10, 2),
        ("XKF2", "QBccccfffffffff", "TimeUS,C,AX,AY,AZ,VWN,VWE,MN,ME,MD,MX,MY,MZ,IDX,IDY", 10, 2),
        ("XKF3", "QBcccccchhhccff", "TimeUS,C,IVN,IVE,IVD,IPN,IPE,IPD,IMX,IMY,IMZ,IYAW,IVT,RErr,ErSc", 10, 2),
        ("XKF4", "QBcccccfffHBIHb", "TimeUS,C,SV,SP,SH,SM,SVT,errRP,OFN,OFE,FS,TS,SS,GPS,PI", 10, 2),
        ("VIBE", "QBfffI", "TimeUS,IMU,VibeX,VibeY,VibeZ,Clip", 10, 1),
        ("CTUN", "Qffffffefffhh", "TimeUS,ThI,ABst,ThO,ThH,DAlt,Alt,BAlt,DSAlt,SAlt,TAlt,DCRt,CRt", 10, 1)]


def _busy(lw, t0_us: int, seconds: float) -> bytes:
    """BUSY's formats and messages (zeros but the time and instance), in time order."""
    import struct
    w = lw.DataFlashWriter()
    keys, msgs = [], []
    for k, (name, fmt, cols, rate, inst) in enumerate(BUSY):
        w.fmt(0x60 + k, name, fmt, cols)
        tid, st = w.structs[name]
        nfields = len(fmt)
        for t in (t0_us + np.arange(int(seconds * rate)) * int(1e6 / rate)).tolist():
            for i in range(inst):
                vals = [t] + ([i] if cols.split(",")[1] in ("I", "C", "IMU") else [])  # the instance field
                vals += [0] * (nfields - len(vals))
                keys.append(t)
                msgs.append(bytes([0xA3, 0x95, tid]) + st.pack(*vals))
    order = np.argsort(np.asarray(keys), kind="stable")
    return w.bytes()[89:] + b"".join(msgs[i] for i in order)  # (the FMT of FMT is the log's own)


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
    ap.add_argument("--busy", action="store_true", help="the DataFlash log with an ArduCopter's other messages too")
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
            if a.busy:
                out.write(_busy(lw, int(f.t_us[0]), a.seconds))
        with open(paths["tlog"], "wb") as out:
            out.write(lw.tlog_of(lw.as_float32(f), gimbal="earth"))
        print(f"a {a.seconds:g} s flight at {a.rate:g} Hz ({len(f.t_us)} attitude samples):")
        for fmt, p in paths.items():
            t0, c0 = time.perf_counter(), time.process_time()
            tel = relalt.logs.read(p)
            ours, ours_cpu = time.perf_counter() - t0, time.process_time() - c0
            t0, c0 = time.perf_counter(), time.process_time()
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
            theirs, theirs_cpu = time.perf_counter() - t0, time.process_time() - c0
            print(f"  {fmt:<9} {os.path.getsize(p) / 1e6:6.1f} MB: relalt.logs.read {ours:6.2f} s (CPU {ours_cpu:5.2f} s; "
                  f"{len(tel)} rows); {what} {theirs:6.2f} s (CPU {theirs_cpu:5.2f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
