#!/usr/bin/env python3
"""Instructions executed per entry-point call under QEMU, and a Cortex-M7 cycle ESTIMATE.

No silicon here, and QEMU is not cycle-accurate, so this counts, it does not time:
  1. QEMU runs bench.elf with -singlestep (one instruction per translation block) and
     -d exec,nochain (a log line for every block executed): one line per executed instruction.
  2. The instructions between consecutive entries into m7_mark() are one call (bench.cpp calls
     each entry point twice; the second, warm round is taken). The count includes the call
     sequence and the copy of the result into a global (a few dozen instructions).
  3. Each executed address is classified by the ELF's disassembly (objdump), and the classes are
     weighted by assumed Cortex-M7 costs, as a LOW..HIGH range:
        integer ALU, load/store     0.5 .. 1   (dual issue .. single issue)
        branch                      1   .. 3   (predicted .. some mispredicts)
        FP load/store (vldr/vstr)   1   .. 2
        FP move/compare/convert     1   .. 2
        FP .f64 add/sub/mul/fma     1   .. 4   (issue .. dependent-result latency)
        FP div/sqrt .f64            16  .. 32
     These weights are assumptions (Arm does not publish Cortex-M7 instruction timings in
     full), with zero-wait-state memory (TCM or cache hits). Treat the result as an order of
     magnitude with a factor-2 band, to be replaced by a DWT->CYCCNT measurement on hardware.
"""
import argparse
import re
import subprocess
import sys
from collections import Counter

TRACE = re.compile(r'^Trace \d+: \S+ \[[0-9a-f]+/([0-9a-f]+)/')
INSN = re.compile(r'^\s*([0-9a-f]+):\s+(\S+)')
FUNC = re.compile(r'^([0-9a-f]+) <([^>]+)>:$')

COST = {  # class: (low, high) cycles
    "int": (0.5, 1.0),
    "branch": (1.0, 3.0),
    "fp_ldst": (1.0, 2.0),
    "fp_move": (1.0, 2.0),
    "fp_arith": (1.0, 4.0),
    "fp_divsqrt": (16.0, 32.0),
}
SEGMENTS = [  # bench.cpp's marks k -> k + 1
    ("estimate (pinhole, fast path)", 0),
    ("estimate (distorted lens)", 1),
    ("estimate_with_uncertainty", 2),
    ("TargetFilter::update", 3),
]


def classify(op):
    op = op.split(".")[0] if not op.startswith("v") else op
    if op.startswith("v"):
        base = op.split(".")[0]
        if base in ("vdiv", "vsqrt"):
            return "fp_divsqrt"
        if base in ("vldr", "vstr", "vldmia", "vstmia", "vldmdb", "vstmdb", "vpush", "vpop", "vldm", "vstm"):
            return "fp_ldst"
        if base in ("vadd", "vsub", "vmul", "vnmul", "vfma", "vfms", "vfnma", "vfnms", "vmla", "vmls",
                    "vnmla", "vnmls"):
            return "fp_arith"
        return "fp_move"  # vmov, vmrs, vcmp, vcvt, vneg, vabs, vsel, vmaxnm...
    if op in ("b", "bl", "bx", "blx", "cbz", "cbnz", "tbb", "tbh") or re.match(r"^b(eq|ne|cs|cc|hs|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le)$", op):
        return "branch"
    return "int"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--elf", required=True)
    ap.add_argument("--trace", required=True, help="where QEMU writes its log")
    ap.add_argument("--timeout", type=int, default=60)
    ap.add_argument("--mhz", type=float, default=480.0, help="core clock for the µs column (STM32H7: 480)")
    ap.add_argument("--tool-prefix", default="arm-none-eabi-")
    a = ap.parse_args()

    dis = subprocess.run([a.tool_prefix + "objdump", "-d", "--no-show-raw-insn", a.elf], check=True,
                         capture_output=True, text=True).stdout
    op_at, mark = {}, None
    for line in dis.splitlines():
        m = FUNC.match(line)
        if m and m.group(2) == "m7_mark":
            mark = int(m.group(1), 16)
        m = INSN.match(line)
        if m:
            op_at[int(m.group(1), 16)] = m.group(2)
    if mark is None:
        print("cycles.py: no m7_mark in the ELF", file=sys.stderr)
        return 1

    cmd = ["qemu-system-arm", "-M", "mps2-an500", "-cpu", "cortex-m7", "-nographic", "-monitor", "none",
           "-semihosting-config", "enable=on,target=native", "-singlestep", "-d", "exec,nochain",
           "-D", a.trace, "-kernel", a.elf]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=a.timeout)
    # Semihosting output lands on stderr with -nographic -monitor none: look at both.
    if r.returncode != 0 or "bench: ok" not in r.stdout + r.stderr:
        print(f"cycles.py: bench failed under QEMU (exit {r.returncode}): {r.stdout}{r.stderr}", file=sys.stderr)
        return 1

    segs, cur, unknown = [], None, 0
    with open(a.trace, errors="replace") as f:
        for line in f:
            m = TRACE.match(line)
            if not m:
                continue
            pc = int(m.group(1), 16)
            if pc == mark:
                if cur is not None:
                    segs.append(cur)
                cur = Counter()
            if cur is not None:
                op = op_at.get(pc)
                if op is None:
                    unknown += 1
                    op = "?"
                cur[classify(op)] += 1
    if cur is not None:
        segs.append(cur)  # after the last mark: the tail of main, not used
    need = 2 * len(SEGMENTS)
    if len(segs) < need:
        print(f"cycles.py: {len(segs)} marked segments in the trace, expected >= {need}", file=sys.stderr)
        return 1
    warm = segs[len(SEGMENTS) + 1:2 * len(SEGMENTS) + 1]  # round 2: marks 0->1 ... 3->4
    print(f"{'call (warm)':<34} {'insns':>7} {'fp.f64':>7} {'div/sqrt':>8} {'cycles est.':>14} {'µs @' + str(int(a.mhz)) + ' MHz':>14}")
    for (name, _), c in zip(SEGMENTS, warm):
        n = sum(c.values())
        lo = sum(COST[k][0] * v for k, v in c.items())
        hi = sum(COST[k][1] * v for k, v in c.items())
        print(f"  {name:<32} {n:>7} {c['fp_arith']:>7} {c['fp_divsqrt']:>8} {int(lo):>6}..{int(hi):<7} "
              f"{lo / a.mhz:>6.1f}..{hi / a.mhz:<6.1f}")
    if unknown:
        print(f"({unknown} executed addresses not in the disassembly)")
    print("cycles are an ESTIMATE: instruction classes x assumed Cortex-M7 costs (cycles.py docstring)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
