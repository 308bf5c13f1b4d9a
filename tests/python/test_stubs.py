"""The type stubs (_core.pyi, sim.pyi) say what the compiled module takes: for every function and
method of relalt._core and relalt._core.sim that a stub declares, the signature the module
reports (pybind11's, or the docstring's first line where a binding parses its own arguments) has
the stub's parameters — the same names, in the same order, the same ones keyword-only and the
same ones with a default, the same default values where both are literals."""

from __future__ import annotations

import ast
import pathlib
import re

import pytest

import relalt
from relalt import _core

PKG = pathlib.Path(relalt.__file__).parent


def parameters(fn: ast.FunctionDef, skip_self: bool):
    """(name, kind, default) per parameter; default is a literal, '...' (not a literal) or None."""
    a = fn.args
    out = []
    pos = a.posonlyargs + a.args
    defaults = [None] * (len(pos) - len(a.defaults)) + list(a.defaults)
    for arg, d in zip(pos, defaults):
        out.append((arg.arg, "positional", d))
    if a.vararg:
        out.append(("*" + a.vararg.arg, "var", None))
    for arg, d in zip(a.kwonlyargs, a.kw_defaults):
        out.append((arg.arg, "keyword", d))
    if a.kwarg:
        out.append(("**" + a.kwarg.arg, "var", None))
    if skip_self and out and out[0][0] == "self":
        out = out[1:]

    def value(d):
        if d is None:
            return None
        try:
            return ast.literal_eval(d)
        except ValueError:
            return ...
    return [(n, k, value(d)) for n, k, d in out]


def runtime_signatures(obj) -> list:
    """The signatures obj's docstring starts with (one per overload), as ast.FunctionDef."""
    doc = obj.__doc__ or ""
    name = obj.__name__
    lines = doc.splitlines()
    sigs = [ln for ln in lines if ln.startswith(name + "(")]
    if lines and lines[0].startswith("Overloaded function"):
        sigs = [re.sub(r"^\d+\. ", "", ln) for ln in lines if re.match(rf"^\d+\. {re.escape(name)}\(", ln)]
    out = []
    for s in sigs[:1] if not doc.startswith("Overloaded") else sigs:
        s = re.sub(r"<[^<>]*>", "...", s)  # reprs of default values: <Mount.opencv: 0>
        s = re.sub(r"\) -> .*$", ")", s)
        try:
            out.append(ast.parse(f"def {s}: ...").body[0])
        except SyntaxError:
            return []  # not a signature a tool can read
    return out


def stub_functions(path: pathlib.Path):
    """(qualified name, FunctionDef, is a method) of every function a stub declares."""
    tree = ast.parse(path.read_text())
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            yield node.name, node, False
        elif isinstance(node, ast.ClassDef):
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    props = {d.id for d in item.decorator_list if isinstance(d, ast.Name)}
                    props |= {d.attr for d in item.decorator_list if isinstance(d, ast.Attribute)}
                    if props & {"property", "setter", "overload", "staticmethod"} or item.name.startswith("__"):
                        continue  # properties, overload sets, dunders: pybind11 words them its own way
                    yield f"{node.name}.{item.name}", item, True


def resolve(module, qualname: str):
    obj = module
    for part in qualname.split("."):
        obj = getattr(obj, part, None)
        if obj is None:
            return None
    return obj


def differences(module, stub: pathlib.Path):
    found, checked = [], 0
    for qualname, fn, method in stub_functions(stub):
        obj = resolve(module, qualname)
        if obj is None or not callable(obj) or isinstance(obj, type):
            continue
        sigs = runtime_signatures(obj)
        if not sigs or any(p[0].startswith("*") for s in sigs for p in parameters(s, method)):
            found.append(f"{qualname}: the module gives no signature a tool can read")
            continue
        want = parameters(fn, method)
        got = [parameters(s, method) for s in sigs]
        checked += 1
        if not any(same(want, g) for g in got):
            found.append(f"{qualname}:\n  stub   {want}\n  module {got[0]}")
    return found, checked


def same(want, got) -> bool:
    if [(n, k, d is not None) for n, k, d in want] != [(n, k, d is not None) for n, k, d in got]:
        return False
    for (_, _, a), (_, _, b) in zip(want, got):
        if a is not None and b is not None and a is not ... and b is not ...:
            if not (a == b or (isinstance(a, tuple) and isinstance(b, list) and list(a) == b)):
                return False
    return True


@pytest.mark.parametrize("module, stub, least", [(_core, "_core.pyi", 40), (_core.sim, "sim.pyi", 15)])
def test_every_stubbed_signature_is_the_modules(module, stub, least):
    found, checked = differences(module, PKG / stub)
    assert checked >= least, f"only {checked} signatures compared: is the parser broken?"
    assert not found, "\n".join(found)


def test_estimate_and_estimate_shape_have_readable_typed_signatures():
    for fn in (relalt.estimate, relalt.estimate_shape):
        first = fn.__doc__.splitlines()[0]
        assert first.startswith(fn.__name__ + "(") and ": Intrinsics" in first and "-> " in first, first


def test_a_stub_that_differs_is_caught(tmp_path):
    """The comparison can fail: a renamed parameter, a lost default, a keyword made positional."""
    text = (PKG / "_core.pyi").read_text()
    for old, new in [("def estimate(pixels: ArrayLike", "def estimate(pixel: ArrayLike"),
                     ("length: Scalar,\n             camera_ned: ArrayLike = (0, 0, 0)",
                      "length: Scalar,\n             camera_ned: ArrayLike"),
                     ("def camera_from_gimbal(mount: str = \"opencv\")", "def camera_from_gimbal(mount: str = \"paper\")")]:
        assert old in text, old
        bad = tmp_path / "bad.pyi"
        bad.write_text(text.replace(old, new))
        found, _ = differences(_core, bad)
        assert found, f"not caught: {new}"


def test_stubs_and_marker_ship_with_the_package():
    import pathlib

    pkg = pathlib.Path(relalt.__file__).parent
    assert (pkg / "py.typed").exists()
    stub = (pkg / "_core.pyi").read_text()
    # Every public name of the compiled module has a stub.
    for name in dir(relalt._core):
        if not name.startswith("_"):
            assert f"{name}" in stub, name
    assert relalt.estimate.__doc__ and "GeometryError" in relalt.estimate.__doc__
