"""Generates the type stubs of relalt._core from the built module, at build time.

    python make_stubs.py MODULE OUT

MODULE is the built extension (_core.cpython-*.so); OUT receives relalt/_core/__init__.pyi and
relalt/_core/sim.pyi (a stub package beside the extension, since the module has the submodule
sim; the interpreter still imports the extension). The stubs are pybind11-stubgen's output: their
types come from the bindings' signatures (python/src/common.hpp, the typed arguments), with one
rewrite: pybind11-stubgen declares an enum's members as `ok: typing.ClassVar[Status]`, which the
typing spec (and mypy) reads as an enum without members; they are written `ok = 0`, from the
module's values, in value order.

Only the compiled module is imported: it is staged alone in a package relalt whose __init__ is
empty, so the library's Python files play no part. Any error of pybind11-stubgen (an annotation
it cannot resolve, a signature it cannot read) fails the build, and the previous stubs are
removed first: a failed generation never leaves an old stub behind.
"""

from __future__ import annotations

import json
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile

# The release the stubs are made with (pyproject.toml's build requirements: the same).
STUBGEN = "pybind11-stubgen~=3.0.0"
FILES = ("__init__.pyi", "sim.pyi")


def fail(message: str) -> None:
    print(f"make_stubs.py: {message}", file=sys.stderr)
    sys.exit(1)


# Run in the staged package: every enum class of the module and its submodule, with its members.
ENUMS = """
import enum, json, relalt._core as m
print(json.dumps({mod.__name__: {n: [[k, int(v)] for k, v in c.__members__.items()]
                  for n, c in vars(mod).items() if isinstance(c, type) and issubclass(c, enum.Enum)}
                  for mod in (m, m.sim)}))
"""


def enum_members(text: str, enums: dict, path: pathlib.Path) -> str:
    """text with each enum's `name: typing.ClassVar[Cls]` lines replaced by `name = value`."""
    for cls, members in enums.items():
        block = re.search(rf"^class {cls}\(enum\.\w+\):\n(?:(?:    .*)?\n)*", text, re.M)
        if block is None:
            fail(f"{path}: no class {cls} (an enum of the module)")
        body = block.group(0)
        declared = re.findall(rf"^    (\w+): typing\.ClassVar\[{cls}\]\n", body, re.M)
        if sorted(declared) != sorted(k for k, _ in members):
            fail(f"{path}: {cls}'s members in the stub {sorted(declared)} are not the module's {members}")
        first = re.search(rf"^    \w+: typing\.ClassVar\[{cls}\]\n", body, re.M).start()
        body = re.sub(rf"^    \w+: typing\.ClassVar\[{cls}\]\n", "", body, flags=re.M)
        body = body[:first] + "".join(f"    {k} = {v}\n" for k, v in sorted(members, key=lambda m: m[1])) + body[first:]
        text = text[:block.start()] + body + text[block.end():]
    return text


def main(argv: list[str]) -> None:
    if len(argv) != 2:
        fail("usage: make_stubs.py MODULE OUT")
    module, out = pathlib.Path(argv[0]).resolve(), pathlib.Path(argv[1]).resolve()
    target = out / "relalt" / "_core"
    for name in FILES:
        (target / name).unlink(missing_ok=True)
    try:
        import pybind11_stubgen  # noqa: F401
    except ImportError:
        fail(f"pybind11-stubgen is not installed in {sys.executable}: it is a build requirement "
             f"(pyproject.toml); install it with `{sys.executable} -m pip install '{STUBGEN}'`, or "
             f"configure with -DRELALT_PYTHON_STUBS=OFF for a build without stubs")
    with tempfile.TemporaryDirectory(prefix="relalt-stubs-") as tmp:
        stage = pathlib.Path(tmp) / "stage" / "relalt"
        stage.mkdir(parents=True)
        (stage / "__init__.py").write_text("")
        suffix = module.name[module.name.index("."):]  # .cpython-311-x86_64-linux-gnu.so
        (stage / f"_core{suffix}").symlink_to(module)
        generated = pathlib.Path(tmp) / "out"
        env = dict(os.environ, PYTHONPATH=str(stage.parent), PYTHONDONTWRITEBYTECODE="1")
        run = subprocess.run([sys.executable, "-m", "pybind11_stubgen", "--exit-code", "-o", str(generated),
                              "relalt._core"], env=env, capture_output=True, text=True)
        if run.returncode != 0:
            sys.stderr.write(run.stdout + run.stderr)
            fail(f"pybind11-stubgen could not make the stubs of {module} (its messages above): fix the "
                 f"binding's signature (python/src/common.hpp has the typed arguments)")
        made = generated / "relalt" / "_core"
        missing = [name for name in FILES if not (made / name).is_file()]
        if missing:
            fail(f"pybind11-stubgen made no {', '.join(missing)} in {made}")
        run = subprocess.run([sys.executable, "-c", ENUMS], env=env, capture_output=True, text=True)
        if run.returncode != 0:
            sys.stderr.write(run.stdout + run.stderr)
            fail(f"could not read the enums of {module}")
        enums = json.loads(run.stdout)
        for name, mod in zip(FILES, ("relalt._core", "relalt._core.sim")):
            path = made / name
            path.write_text(enum_members(path.read_text(), enums[mod], path))
        target.mkdir(parents=True, exist_ok=True)
        for name in FILES:
            shutil.copyfile(made / name, target / f"{name}.part")
            os.replace(target / f"{name}.part", target / name)


if __name__ == "__main__":
    main(sys.argv[1:])
