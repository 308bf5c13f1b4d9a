#!/usr/bin/env python3
"""Worst-case stack and reachable code size of relalt's entry points on the Cortex-M7 image.

Walks GCC's call graphs (-fcallgraph-info=su: one .ci file per translation unit, VCG text,
each node labelled with its frame "N bytes (static|dynamic|dynamic,bounded)"), merged across
the translation units, from each entry point, and prints the deepest path and its bytes.

How the call graph's gaps are handled:
  - Functions without a .ci node (newlib/libgcc: memcpy, sqrt, ...) are analysed from the
    linked ELF's disassembly instead: the frame from the prologue (push/stmdb, vpush, sub sp)
    and the callees from bl/blx-immediate and tail-call b.w to other symbols. Marked [asm].
  - Indirect calls (GCC's "__indirect_call" node, or a blx <register> in a disassembled
    function) cannot be bounded statically: reported, and the entry fails (exit 1).
  - Dynamic frames (alloca, VLAs: "dynamic" in the label) likewise fail, "dynamic,bounded"
    ones are taken at their bound and reported.
  - Recursion (a cycle in the graph) fails: there is no bound without a depth argument.
  - A function defined in several translation units (inline, COMDAT) is one node: the linker
    keeps one copy; its largest frame and the union of its callees are taken.
Frames are summed along the path; on ARM `bl` keeps the return address in LR, which each
non-leaf frame's push already counts, so the sum is the stack pointer's full excursion.
Reachable code: the union of `nm -S` sizes of every function reachable from the entry.

Usage: stack_report.py --elf selftest.elf [--max-stack N] [--max-code N] file.ci... \
           --entry NAME [--entry NAME ...]
NAME matches a demangled function name by prefix (e.g. "relalt_m7::estimate(").
Exit status: 0, or 1 when an entry is missing, unbounded, or over --max-stack/--max-code.
"""
import argparse
import re
import subprocess
import sys
from collections import defaultdict

NODE = re.compile(r'node: \{ title: "([^"]*)" label: "((?:[^"\\]|\\.)*)"')
EDGE = re.compile(r'edge: \{ sourcename: "([^"]*)" targetname: "([^"]*)"')
FRAME = re.compile(r'(\d+) bytes \(([a-z,]+)\)')


def key(title):
    # "entries.cpp:_ZN..." / "../../src/filter.cpp:_ZN..." / "sqrt": the symbol after the file.
    return title.rsplit(":", 1)[-1]


def run(cmd):
    return subprocess.run(cmd, check=True, capture_output=True, text=True).stdout


class Graph:
    def __init__(self):
        self.frame = {}               # symbol -> bytes
        self.kind = {}                # symbol -> "static" | "dynamic" | "dynamic,bounded" | "asm"
        self.callees = defaultdict(set)
        self.indirect = set()         # symbols that make an indirect call

    def load_ci(self, path):
        text = open(path, encoding="utf-8", errors="replace").read()
        for title, label in NODE.findall(text):
            m = FRAME.search(label)
            if not m:
                continue              # an external declaration (no frame): resolved from the ELF
            k = key(title)
            self.frame[k] = max(self.frame.get(k, 0), int(m.group(1)))
            if self.kind.get(k) != "dynamic":
                self.kind[k] = m.group(2)
        for src, dst in EDGE.findall(text):
            if key(dst) == "__indirect_call":
                self.indirect.add(key(src))
            else:
                self.callees[key(src)].add(key(dst))


class Disasm:
    """Frames and callees of ELF functions that have no .ci node (library code)."""

    INSN = re.compile(r'^\s*([0-9a-f]+):\s+(\S+)\s*(.*)$')
    FUNC = re.compile(r'^([0-9a-f]+) <([^>]+)>:$')

    def __init__(self, elf, objdump):
        self.funcs = {}
        cur = None
        for line in run([objdump, "-d", "--no-show-raw-insn", elf]).splitlines():
            m = self.FUNC.match(line)
            if m:
                cur = self.funcs.setdefault(m.group(2), [])
                continue
            m = self.INSN.match(line)
            if m and cur is not None:
                cur.append((m.group(2), m.group(3)))

    def analyse(self, name):
        """(frame bytes, callees, has_indirect) or None when the ELF has no such function."""
        insns = self.funcs.get(name)
        if insns is None:
            return None
        frame, callees, indirect = 0, set(), False
        for i, (op, args) in enumerate(insns):
            if i < 12:  # the prologue
                if op in ("push", "push.w") or (op.startswith("stmdb") and args.startswith("sp!")):
                    frame += 4 * count_regs(args)
                elif op == "vpush":
                    frame += 8 * count_regs(args) if "d" in args else 4 * count_regs(args)
                elif op in ("sub", "sub.w", "subw") and args.startswith("sp, sp, #") or \
                        op in ("sub", "sub.w") and args.startswith("sp, #"):
                    frame += int(args.rsplit("#", 1)[1].split()[0], 0)
            target = re.search(r'<([^>+]+)>', args)
            if op in ("bl", "blx") and target:
                callees.add(target.group(1))
            elif op in ("blx",) and not target:
                indirect = True
            elif op in ("b.w", "b") and target and target.group(1) != name:
                callees.add(target.group(1))  # tail call
            elif op == "bx" and not args.startswith("lr"):
                indirect = True
        return frame, callees, indirect


def count_regs(args):
    regs = args[args.find("{") + 1:args.find("}")]
    n = 0
    for part in regs.split(","):
        part = part.strip()
        if "-" in part:
            a, b = part.split("-")
            n += int(b.strip()[1:]) - int(a.strip()[1:]) + 1
        elif part:
            n += 1
    return n


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("ci", nargs="+")
    ap.add_argument("--elf", required=True)
    ap.add_argument("--entry", action="append", required=True)
    ap.add_argument("--max-stack", type=int)
    ap.add_argument("--max-code", type=int)
    ap.add_argument("--tool-prefix", default="arm-none-eabi-")
    a = ap.parse_args()

    g = Graph()
    for path in a.ci:
        g.load_ci(path)
    dis = Disasm(a.elf, a.tool_prefix + "objdump")
    sizes = {}
    for line in run([a.tool_prefix + "nm", "-S", a.elf]).splitlines():
        f = line.split()
        if len(f) == 4 and f[2] in "TtWw":
            sizes[f[3]] = max(sizes.get(f[3], 0), int(f[1], 16))
    names = sorted(set(g.frame) | set(sizes))
    demangled = dict(zip(names, subprocess.run([a.tool_prefix + "c++filt"], input="\n".join(names),
                                               capture_output=True, text=True,
                                               check=True).stdout.splitlines()))
    # Without parameter lists (c++filt -p), for display.
    brief = dict(zip(names, subprocess.run([a.tool_prefix + "c++filt", "-p"], input="\n".join(names),
                                           capture_output=True, text=True,
                                           check=True).stdout.splitlines()))

    def resolve(sym):
        """Make sure sym has a frame: from the .ci, else from the disassembly."""
        if sym in g.frame:
            return True
        r = dis.analyse(sym)
        if r is None:
            return False
        g.frame[sym], callees, ind = r
        g.kind[sym] = "asm"
        g.callees[sym] |= callees
        if ind:
            g.indirect.add(sym)
        return True

    problems_total = 0
    union = set()
    print(f"{'entry point':<44} {'stack [B]':>9} {'code [B]':>9}  deepest path")
    report = []
    for want in a.entry:
        roots = [s for s in g.frame if demangled.get(s, s).startswith(want)]
        if not roots:
            print(f"{want}: no such function in the call graphs", file=sys.stderr)
            problems_total += 1
            continue
        for root in roots:
            problems = []
            memo = {}

            def deepest(sym, stack):
                if sym in stack:
                    problems.append(f"recursion through {demangled.get(sym, sym)}")
                    return 0, [sym]
                if sym in memo:
                    return memo[sym]
                if not resolve(sym):
                    problems.append(f"unknown callee {sym} (no .ci node, not in the ELF)")
                    memo[sym] = (0, [sym + " [unknown]"])
                    return memo[sym]
                if sym in g.indirect:
                    problems.append(f"indirect call in {demangled.get(sym, sym)}")
                if g.kind.get(sym) == "dynamic":
                    problems.append(f"dynamic frame in {demangled.get(sym, sym)}")
                best, path = 0, []
                for c in sorted(g.callees.get(sym, ())):
                    d, p = deepest(c, stack | {sym})
                    if d > best:
                        best, path = d, p
                memo[sym] = (g.frame[sym] + best, [sym] + path)
                return memo[sym]

            total, path = deepest(root, frozenset())
            reach = set(memo)
            union |= reach
            code = sum(sizes.get(s, 0) for s in reach)
            def short(s):
                b = brief.get(s, s)
                return b if len(b) <= 60 else b[:57] + "..."
            shown = " -> ".join(f"{short(s)} ({g.frame.get(s, 0)}{'' if g.kind.get(s) != 'asm' else ' asm'})" for s in path)
            name = short(root)
            print(f"{name:<44} {total:>9} {code:>9}  {shown}")
            over = []
            if a.max_stack is not None and total > a.max_stack:
                over.append(f"stack {total} > {a.max_stack}")
            if a.max_code is not None and code > a.max_code:
                over.append(f"code {code} > {a.max_code}")
            for p in sorted(set(problems)) + over:
                print(f"  PROBLEM: {p}")
            problems_total += len(set(problems)) + len(over)
            report.append((name, total, code))
    code_all = sum(sizes.get(s, 0) for s in union)
    print(f"{'all entry points together (union)':<44} {'':>9} {code_all:>9}")
    print(f"functions without a .ci node, analysed from the disassembly: "
          f"{', '.join(sorted(s for s in union if g.kind.get(s) == 'asm')) or 'none'}")
    return 1 if problems_total else 0


if __name__ == "__main__":
    sys.exit(main())
