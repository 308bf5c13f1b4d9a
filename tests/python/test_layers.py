"""Imports go one way: the library's modules never import the command line (relalt.cli), and the
command line's helper modules do not import back into it (docs/design.md, Architecture)."""

from __future__ import annotations

import ast
import pathlib

import pytest

import relalt

PKG = pathlib.Path(relalt.__file__).parent
#: Modules that must not import relalt.cli, even lazily (the library, and the commands' helpers).
BELOW_THE_CLI = ["__init__", "_errors", "sim", "plots", "batch_sim", "replay", "replay_loop", "replay_io", "figures", "cli_common", "cli_help", "cli_telemetry",
                 "cli_position", "cli_geodesy", "cli_run_io", "logs/__init__", "logs/common", "logs/binlog",
                 "logs/dataflash", "logs/info", "logs/mavlog", "logs/ulog"]


def imports_of(path: pathlib.Path, package: str):
    """Every relalt module path imports (anywhere in it), as dotted names."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
                found.add(mod)
                found.update(f"{mod}.{a.name}" for a in node.names)
            elif node.module:
                found.add(node.module)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
    return found


@pytest.mark.parametrize("name", BELOW_THE_CLI)
def test_does_not_import_the_command_line(name):
    path = PKG / f"{name}.py"
    package = "relalt.logs" if name.startswith("logs/") else "relalt"
    assert "relalt.cli" not in imports_of(path, package), f"{path.name} imports relalt.cli"


def test_the_check_sees_an_import_of_the_cli(tmp_path):
    p = tmp_path / "m.py"
    p.write_text("def f():\n    from .cli import _warn\n")
    assert "relalt.cli" in imports_of(p, "relalt")
    p.write_text("from . import cli\n")
    assert "relalt.cli" in imports_of(p, "relalt")
