"""Imports go one way: the library's modules never import the command line (relalt.cli), and the
command line's helper modules do not import back into it (docs/design.md, Architecture); no module
reads argparse's internals (relalt batch checks a manifest row with relalt.replay_args' parser)."""

from __future__ import annotations

import ast
import pathlib

import pytest

import relalt

PKG = pathlib.Path(relalt.__file__).parent
#: Modules that must not import relalt.cli, even lazily (the library, and the commands' helpers).
BELOW_THE_CLI = ["__init__", "_errors", "sim", "pads", "plots", "batch_sim", "replay", "replay_loop", "replay_io", "figures",
                 "replay_args", "demo", "batch", "batch_task", "batch_manifest", "batch_cli", "cli_demo", "cli_run",
                 "cli_frame", "cli_common", "cli_help", "cli_telemetry",
                 "cli_position", "cli_geodesy", "cli_run_io", "logs/__init__", "logs/common", "logs/binlog",
                 "logs/dataflash", "logs/info", "logs/mavlog", "logs/ulog"]


def _main_guard(node: ast.AST) -> bool:
    """`if __name__ == "__main__":` (python -m relalt.batch: an entry point, run as the command line)."""
    t = getattr(node, "test", None)
    return (isinstance(node, ast.If) and isinstance(t, ast.Compare) and isinstance(t.left, ast.Name)
            and t.left.id == "__name__" and len(t.comparators) == 1 and isinstance(t.ops[0], ast.Eq)
            and isinstance(t.comparators[0], ast.Constant) and t.comparators[0].value == "__main__")


def _nodes(tree: ast.AST):
    """ast.walk, but not into a module's `if __name__ == "__main__":` block."""
    todo = [tree]
    while todo:
        node = todo.pop()
        yield node
        todo.extend(c for c in ast.iter_child_nodes(node) if not (node is tree and _main_guard(c)))


def imports_of(path: pathlib.Path, package: str):
    """Every relalt module path imports (anywhere in it but its __main__ block), as dotted names."""
    found = set()
    for node in _nodes(ast.parse(path.read_text())):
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


def test_the_check_sees_an_import_of_the_cli_but_not_in_a_main_block(tmp_path):
    p = tmp_path / "m.py"
    p.write_text('if __name__ == "__main__":\n    from .cli import main\n')
    assert "relalt.cli" not in imports_of(p, "relalt")
    p.write_text('if __name__ != "__main__":\n    from .cli import main\n')
    assert "relalt.cli" in imports_of(p, "relalt")
    p.write_text('def f():\n    if __name__ == "__main__":\n        from .cli import main\n')
    assert "relalt.cli" in imports_of(p, "relalt")  # only the module's own guard is skipped


#: argparse's private names (the parser's actions, its subparsers): a module reading them builds on
#: argparse's internals instead of the options it defines.
ARGPARSE_INTERNALS = {"_actions", "_SubParsersAction", "_option_string_actions", "_subparsers",
                      "_positionals", "_optionals", "_action_groups", "_registries", "_defaults"}


def argparse_internals(path: pathlib.Path):
    """The argparse internals path reads: attributes in ARGPARSE_INTERNALS, any argparse._name."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Attribute):
            if node.attr in ARGPARSE_INTERNALS:
                found.add(node.attr)
            elif (node.attr.startswith("_") and not node.attr.startswith("__") and isinstance(node.value, ast.Name)
                  and node.value.id == "argparse"):
                found.add(f"argparse.{node.attr}")
        elif isinstance(node, ast.ImportFrom) and node.module == "argparse":
            found.update(a.name for a in node.names if a.name.startswith("_"))
    return found


@pytest.mark.parametrize("path", sorted(PKG.rglob("*.py")), ids=lambda p: str(p.relative_to(PKG)))
def test_no_module_reads_argparse_internals(path):
    assert not argparse_internals(path), f"{path.name} reads argparse's internals: {argparse_internals(path)}"


def test_the_check_sees_argparse_internals(tmp_path):
    p = tmp_path / "m.py"
    for text in ("sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))\n",
                 "x = parser._option_string_actions\n", "from argparse import _SubParsersAction\n"):
        p.write_text(text)
        assert argparse_internals(p), text
    p.write_text("p = argparse.ArgumentParser()\np.add_argument('--x')\n")
    assert not argparse_internals(p)


#: The library: what a Python program replays a flight, runs the demo or a batch with.
LIBRARY = ["__init__", "_errors", "sim", "pads", "plots", "batch_sim", "replay", "replay_loop", "replay_io", "figures",
           "replay_args", "demo", "batch", "batch_task", "batch_manifest"]
#: The command line: relalt.cli and one module per command (each adds its arguments, calls the library).
COMMANDS = {"relalt.cli", "relalt.__main__", "relalt.cli_demo", "relalt.cli_run", "relalt.cli_frame",
            "relalt.batch_cli"}


@pytest.mark.parametrize("name", LIBRARY)
def test_the_library_imports_no_command(name):
    found = imports_of(PKG / f"{name}.py", "relalt") & COMMANDS
    assert not found, f"{name}.py imports the command line: {sorted(found)}"
