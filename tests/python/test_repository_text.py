"""The code and its documents cite only what is in the repository: the design by its file and a
section name (docs/design.md), never a design document kept elsewhere ("DESIGN §2"), never an
issue number of a tracker the reader does not have, never "rooms" for the parts of the code.

Runs where the sources are (a clone; skipped in the wheel's test root, which has only tests/)."""

from __future__ import annotations

import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DIRS = ["include", "src", "python", "tests", "bench", "fuzz", "embedded", "examples", "scripts", "cmake", "docs"]
FILES = ["README.md", "CONTRIBUTING.md", "CMakeLists.txt", "CMakePresets.json", "pyproject.toml"]
SUFFIXES = {".hpp", ".cpp", ".h", ".c", ".py", ".pyi", ".md", ".txt", ".cmake", ".in", ".sh", ".ld", ".toml",
            ".json", ".yml", ".yaml"}

#: (what is wrong, the pattern that finds it)
RULES = [
    ("a design document outside the repository", re.compile(r"DESIGN(\.md)?\s*§|\bDESIGN\.md\b")),
    ("an issue number", re.compile(r"(?i)\bissues?\s*#?\d+|(?<![\w&/])#\d+\b(?!\s*[-+*/])")),
    ("an issue cited without a number", re.compile(r"(?i)\bthe issue's\b|\bissue \"")),
    ("'room' for a part of the code", re.compile(r"(?i)\brooms?\b")),
]
#: Upstream projects' own issue trackers, cited as such (a link the reader can follow).
UPSTREAM = re.compile(r"(?i)(apriltag|opencv|eigen|pybind11|pyulog|pymavlink|dask)[\w/ -]*issues?\s*#?\d+(?:\s*,\s*#?\d+)*")


def sources():
    for d in DIRS:
        base = ROOT / d
        if base.is_dir():
            yield from (p for p in sorted(base.rglob("*")) if p.is_file() and p.suffix in SUFFIXES
                        and "__pycache__" not in p.parts and p.name != "CMakeLists.txt.user")
    for f in FILES:
        if (ROOT / f).is_file():
            yield ROOT / f


def offences(text: str):
    """(line number, what is wrong, the line) for every line of text that breaks a rule."""
    for n, line in enumerate(text.splitlines(), 1):
        cleaned = UPSTREAM.sub("", line)
        for what, pattern in RULES:
            if pattern.search(cleaned):
                yield n, what, line.strip()


@pytest.mark.skipif(not (ROOT / "include" / "relalt").is_dir(), reason="needs the sources (a clone)")
def test_code_and_documents_cite_only_the_repository():
    found = []
    for p in sources():
        if p == pathlib.Path(__file__).resolve():
            continue
        for n, what, line in offences(p.read_text(errors="replace")):
            found.append(f"{p.relative_to(ROOT)}:{n}: {what}: {line}")
    assert not found, "\n".join(found)


@pytest.mark.skipif(not (ROOT / "docs" / "design.md").is_file(), reason="needs the sources (a clone)")
def test_design_sections_cited_exist():
    """Every "docs/design.md, <Section>" in the code names a section the design has."""
    design = (ROOT / "docs" / "design.md").read_text()
    sections = set(re.findall(r"^##+ (.+)$", design, re.M))
    cite = re.compile(r"docs/design\.md(?:,|\s+\(\")\s*\"?([A-Z][\w ]*?)(?=[\"):;.,]|$)")
    bad, cited = [], 0
    for p in sources():
        for n, line in enumerate(p.read_text(errors="replace").splitlines(), 1):
            for m in cite.finditer(line):
                cited += 1
                if m.group(1).strip() not in sections:
                    bad.append(f"{p.relative_to(ROOT)}:{n}: no section {m.group(1)!r} in docs/design.md")
    assert cited > 10, f"only {cited} citations of docs/design.md found: is the pattern broken?"
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("line, caught", [
    ("// Frames (DESIGN §1): NED", True),
    ("see DESIGN.md for the conventions", True),
    ("// The bug users hit (issue #10): a click", True),
    ("# a contact sheet (issue 16).", True),
    ("fixed in #12, see there", True),
    ("// Bindings of the tracker room: relalt.Tracker", True),
    ("// within the issue's ranges", True),
    ("// Frames (docs/design.md, Conventions): NED", False),
    ("// AprilRobotics/apriltag issue #121 shifts the centres", False),
    ("// edge refinement, apriltag issues #334, #345).", False),
    ("colour #ff00ff", False),
])
def test_the_rules_catch_what_they_should(line, caught):
    assert bool(list(offences(line))) is caught
