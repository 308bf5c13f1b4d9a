"""The README's Python blocks run as printed, each on its own, and print what their comments say
(a comment line right after a print() is its output). A block that reads a `relalt run` output
folder runs after the README's own `relalt run` command for it."""

from __future__ import annotations

import contextlib
import io
import os
import pathlib
import re
import shlex

import pytest

import relalt.cli

ROOT = pathlib.Path(__file__).resolve().parents[2]
README = ROOT / "README.md"


def blocks(text: str, lang: str):
    """(line number, code) of every ```lang block."""
    return [(text[:m.start()].count("\n") + 2, m.group(1))
            for m in re.finditer(rf"^```{lang}\n(.*?)^```$", text, re.M | re.S)]


def expected_output(code: str):
    """The comment lines that follow a print() call: what it prints."""
    out, lines = [], code.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("print("):
            j = i + 1
            while j < len(lines) and not lines[j].startswith("print(") and lines[j].startswith(" "):
                j += 1  # the print's continuation lines
            if j < len(lines) and lines[j].startswith("# "):
                out.append(lines[j][2:])
    return out


def run_command_for(folder: str, text: str):
    """The README's `relalt run ... --out folder` command, as argv (its line continuations joined)."""
    for _, sh in blocks(text, "sh"):
        joined = re.sub(r"\\\n\s*", " ", sh)
        for line in joined.splitlines():
            line = line.split("  #")[0].strip()
            if line.startswith("relalt run ") and f"--out {folder}" in line:
                return shlex.split(line)[1:]
    return None


TEXT = README.read_text() if README.is_file() else ""
PY = blocks(TEXT, "python")


def test_the_readme_has_python_blocks():
    if not README.is_file():
        pytest.skip("no README.md beside the tests")
    assert len(PY) >= 5
    assert expected_output(PY[0][1]), "the first block's printed line was not found: is the parser broken?"


@pytest.mark.parametrize("line, code", PY, ids=[f"README.md:{n}" for n, _ in PY])
def test_block_runs_as_printed(line, code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    needs = sorted(set(re.findall(r'"([\w-]+-run)/', code)))
    for folder in needs:
        argv = run_command_for(folder, TEXT)
        assert argv, f"README.md:{line} reads {folder}/ but no `relalt run ... --out {folder}` is in the README"
        missing = [a for a in argv if a.startswith(("/", "examples/")) and not os.path.exists(ROOT / a)]
        if missing:
            pytest.skip(f"README.md:{line} needs {missing[0]}")
        argv = [str(ROOT / a) if a.startswith("examples/") else a for a in argv]
        with contextlib.redirect_stdout(io.StringIO()):
            assert relalt.cli.main(argv) == 0
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, f"README.md:{line}", "exec"), {"__name__": "__readme__"})
    for want in expected_output(code):
        assert want in out.getvalue(), f"README.md:{line} says it prints {want!r}; it printed:\n{out.getvalue()}"


def test_a_wrong_printed_line_is_caught():
    code = 'print("h = 1.00 m")\n# h = 2.00 m\n'
    assert expected_output(code) == ["h = 2.00 m"]
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(code, {})
    assert "h = 2.00 m" not in out.getvalue()


def test_readme_python_example_runs(capsys):
    import pathlib
    import re

    readme = pathlib.Path(__file__).resolve().parents[2] / "README.md"
    code = re.search(r"## Python\n\n```python\n(.*?)```", readme.read_text(), re.S).group(1)
    exec(compile(code, "README.md", "exec"), {})
    assert "h = 50.00 m, car at N 102.65 E -16.20" in capsys.readouterr().out
