"""The type stubs of relalt._core (generated at build time from the built module by
python/make_stubs.py, installed as relalt/_core/__init__.pyi and relalt/_core/sim.pyi) say what
the installed module takes and returns.

Every function, method and property of the module is compared with its stub in both
directions: the signature the module reports (pybind11's, or the docstring's first line where a
binding parses its own arguments) against the stub's parameters (the same names in the same
order, the same ones keyword-only, the same ones with a default, the same default values where
both are literals), the same types and the same return type. A stub from another build (stale),
a post-processing slip or a generator that dropped a signature fails here. The stubs must also
stay typed: no parameter or result of the public API is `Any` or left without a type."""

from __future__ import annotations

import ast
import inspect
import pathlib
import re

import pytest

import relalt
from relalt import _core

PKG = pathlib.Path(relalt.__file__).parent
STUBS = {"relalt._core": PKG / "_core" / "__init__.pyi", "relalt._core.sim": PKG / "_core" / "sim.pyi"}
MODULES = {"relalt._core": _core, "relalt._core.sim": _core.sim}


def annotation(node) -> str | None:
    """An annotation as normalized source: the module's own prefixes dropped (the stub names its
    classes locally, pybind11 by their full name), one spelling of whitespace and quotes."""
    if node is None:
        return None
    text = ast.unparse(node) if isinstance(node, ast.AST) else node
    text = re.sub(r"\brelalt\._core\.(sim\.)?", "", text)
    return ast.unparse(ast.parse(text, mode="eval"))


def literal(node):
    if node is None:
        return None
    try:
        return ast.literal_eval(node)
    except ValueError:
        return ...  # not a literal (a repr like nan, or the stub's `...`)


def parameters(fn: ast.FunctionDef, method: bool) -> list:
    """(name, kind, has default, default literal, annotation) per parameter."""
    a = fn.args
    pos = a.posonlyargs + a.args
    defaults = [None] * (len(pos) - len(a.defaults)) + list(a.defaults)
    out = [(p.arg, "positional", d, p.annotation) for p, d in zip(pos, defaults)]
    if a.vararg:
        out.append(("*" + a.vararg.arg, "var", None, a.vararg.annotation))
    out += [(p.arg, "keyword", d, p.annotation) for p, d in zip(a.kwonlyargs, a.kw_defaults)]
    if a.kwarg:
        out.append(("**" + a.kwarg.arg, "var", None, a.kwarg.annotation))
    if method and out and out[0][0] in ("self", "cls"):
        out = out[1:]
    return [(n, k, d is not None, literal(d), annotation(t)) for n, k, d, t in out]


def signature(fn: ast.FunctionDef, method: bool) -> tuple:
    return parameters(fn, method), annotation(fn.returns)


def runtime_signatures(obj, name: str) -> list[ast.FunctionDef]:
    """The signatures obj's docstring starts with (one per overload), parsed."""
    lines = (obj.__doc__ or "").splitlines()
    if lines and lines[0].startswith("Overloaded function"):
        sigs = [re.sub(r"^\d+\. ", "", ln) for ln in lines if re.match(rf"^\d+\. {re.escape(name)}\(", ln)]
    else:
        sigs = lines[:1] if lines and lines[0].startswith(name + "(") else []
    out = []
    for s in sigs:
        s = re.sub(r"<[^<>]*>", "...", s)  # reprs of default values: <Mount.opencv: 0>
        s = re.sub(r"= (nan|inf|-inf)\b", "= ...", s)
        try:
            out.append(ast.parse(f"def {s}: ...").body[0])
        except SyntaxError as e:
            raise AssertionError(f"{name}: the module's signature is not Python: {s}") from e
    return out


def stub_definitions(path: pathlib.Path) -> dict:
    """qualified name -> ("function" | "property", [FunctionDef, ...]) of everything a stub defines."""
    out: dict = {}

    def add(qualname, kind, node):
        out.setdefault(qualname, (kind, []))[1].append(node)

    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.FunctionDef):
            add(node.name, "function", node)
        elif isinstance(node, ast.ClassDef):
            for item in node.body:
                if isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name) \
                        and not ast.unparse(item.annotation).startswith("typing.ClassVar"):
                    # An attribute without a docstring (pybind11's def_readwrite): a property's type.
                    add(f"{node.name}.{item.target.id}", "property",
                        ast.FunctionDef(name=item.target.id, args=ast.arguments(posonlyargs=[], args=[], kwonlyargs=[],
                                        kw_defaults=[], defaults=[]), body=[], decorator_list=[],
                                        returns=item.annotation))
                elif isinstance(item, ast.FunctionDef):
                    decorators = {ast.unparse(d) for d in item.decorator_list}
                    if any(d.endswith(".setter") for d in decorators):
                        continue  # the setter's signature is pybind11's (self, arg1): the getter is compared
                    add(f"{node.name}.{item.name}", "property" if "property" in decorators else "function", item)
    return out


# Methods pybind11 or enum.IntEnum define for every class, whose signatures are theirs, not relalt's.
INHERITED = {"__new__", "__format__", "__hash__", "__getstate__", "__setstate__", "__init_subclass__",
             "__subclasshook__", "__reduce__", "__reduce_ex__", "__dir__", "__sizeof__", "_pybind11_conduit_v1_",
             "_new_member_"}


def runtime_definitions(module) -> dict:
    """qualified name -> ("function" | "property", object, name) of the module's functions, its
    classes' own methods and properties (pybind11's: not what Python gives every class)."""
    out = {}
    for name, obj in vars(module).items():
        if name.startswith("_") or inspect.ismodule(obj):
            continue
        if isinstance(obj, type):
            for attr, value in vars(obj).items():
                if attr in INHERITED:
                    continue
                if isinstance(value, property):
                    out[f"{name}.{attr}"] = ("property", value.fget, attr)
                elif isinstance(value, staticmethod):
                    out[f"{name}.{attr}"] = ("function", value.__func__, attr)
                elif type(value).__name__ in ("instancemethod", "builtin_function_or_method"):
                    out[f"{name}.{attr}"] = ("function", value, attr)
        elif type(obj).__name__ == "builtin_function_or_method":
            out[name] = ("function", obj, name)
    return out


def differences(module, stub: pathlib.Path) -> tuple[list[str], int]:
    found, compared = [], 0
    stubbed = stub_definitions(stub)
    runtime = runtime_definitions(module)
    for qualname, (kind, obj, name) in sorted(runtime.items()):
        if qualname not in stubbed:
            found.append(f"{qualname}: in the module, not in the stub")
            continue
        stub_kind, defs = stubbed[qualname]
        if stub_kind != kind:
            found.append(f"{qualname}: a {kind} in the module, a {stub_kind} in the stub")
            continue
        method = "." in qualname
        if kind == "property":
            lines = (obj.__doc__ or "").splitlines()
            want = lines[0] if lines and lines[0].startswith("(") else None
            got = annotation(defs[0].returns)
            if want is None or got != annotation(re.sub(r"^\([^)]*\) -> ", "", want)):
                found.append(f"{qualname}: property type\n  stub   {got}\n  module {want}")
            compared += 1
            continue
        sigs = runtime_signatures(obj, name)
        if not sigs:
            found.append(f"{qualname}: the module gives no signature a tool can read")
            continue
        want = sorted(repr(signature(s, method)) for s in sigs)
        got = sorted(repr(signature(d, method)) for d in defs)
        compared += 1
        if want != got:
            found.append(f"{qualname}:\n  stub   {got}\n  module {want}")
    for qualname, (kind, defs) in sorted(stubbed.items()):
        cls, _, attr = qualname.rpartition(".")
        if qualname not in runtime and attr not in INHERITED and not (attr.startswith("__") and cls):
            found.append(f"{qualname}: in the stub, not in the module")
    return found, compared


@pytest.mark.parametrize("module, least", [("relalt._core", 280), ("relalt._core.sim", 180)])
def test_every_signature_of_the_module_is_its_stubs(module, least):
    found, compared = differences(MODULES[module], STUBS[module])
    assert compared >= least, f"only {compared} signatures compared: is the parser broken?"
    assert not found, "\n".join(found)


def test_a_stub_that_differs_is_caught(tmp_path):
    """The comparison can fail: a renamed parameter, a lost default, another default, another
    type, another result, a keyword made positional, a missing function, one the module lacks."""
    text = STUBS["relalt._core"].read_text()
    for old, new in [("def estimate(pixels: numpy.typing.ArrayLike", "def estimate(pixel: numpy.typing.ArrayLike"),
                     ("length: typing.SupportsFloat, camera_ned: numpy.typing.ArrayLike = (0, 0, 0)",
                      "length: typing.SupportsFloat, camera_ned: numpy.typing.ArrayLike"),
                     ("def camera_from_gimbal(mount: str = 'opencv')", "def camera_from_gimbal(mount: str = 'paper')"),
                     ("def ground_elevation(camera_altitude: typing.SupportsFloat",
                      "def ground_elevation(camera_altitude: float"),
                     ("def describe(status: Status) -> str", "def describe(status: Status) -> bytes"),
                     ("*, pixel_sigma: numpy.typing.ArrayLike | None = None, pixel_cov",
                      "pixel_sigma: numpy.typing.ArrayLike | None = None, *, pixel_cov"),
                     ("def marker_dictionaries(", "def marker_dictionaries_renamed("),
                     ("def altitude(self) -> float:", "def altitude(self) -> int:")]:
        assert text.count(old) >= 1, old
        bad = tmp_path / "bad.pyi"
        bad.write_text(text.replace(old, new, 1))
        found, _ = differences(_core, bad)
        assert found, f"not caught: {new}"


def test_enum_members_are_the_modules():
    """Each enum's members are written `name = value` (make_stubs.py's one rewrite: what the typing
    spec counts as members), all of them, with the module's values."""
    import enum

    for module, path in STUBS.items():
        classes = {c.name: c for c in ast.parse(path.read_text()).body if isinstance(c, ast.ClassDef)}
        enums = {n: c for n, c in vars(MODULES[module]).items() if isinstance(c, type) and issubclass(c, enum.Enum)}
        for name, cls in enums.items():
            written = {a.targets[0].id: ast.literal_eval(a.value) for a in classes[name].body
                       if isinstance(a, ast.Assign) and isinstance(a.targets[0], ast.Name)}
            assert written == {k: int(v) for k, v in cls.__members__.items()}, name
    assert "ok = 0" in STUBS["relalt._core"].read_text()


def test_the_stubs_are_typed():
    """No parameter or result of the public API is Any or untyped (pybind11's signature of a
    py::object or py::handle argument) or an array of no dtype: bindings take and return the typed
    objects of common.hpp."""
    untyped = []
    for module, path in STUBS.items():
        text = path.read_text()
        assert "typing.Any" not in text, f"{path}: typing.Any"
        # A result is an array of a dtype (numpy.typing.NDArray[...]), not a bare numpy.ndarray.
        assert not re.findall(r"^.*-> numpy\.ndarray:$", text, re.M), f"{path}: a result typed numpy.ndarray"
        for qualname, (_, defs) in stub_definitions(path).items():
            if qualname.rpartition(".")[2].startswith("__") and not qualname.endswith("__init__"):
                continue
            for fn in defs:
                params, result = signature(fn, "." in qualname)
                if result is None:
                    untyped.append(f"{module}.{qualname}: no result type")
                untyped += [f"{module}.{qualname}({n}): no type" for n, _, _, _, t in params if t is None]
    assert not untyped, "\n".join(untyped)


def test_the_stubs_and_the_marker_ship_with_the_package():
    assert (PKG / "py.typed").exists()
    for path in STUBS.values():
        assert path.is_file(), f"{path}: not installed (built with RELALT_PYTHON_STUBS=OFF?)"
    # The stub package is the only one: no hand-written stub beside it would shadow it.
    assert not (PKG / "_core.pyi").exists() and not (PKG / "sim.pyi").exists()
    stub = STUBS["relalt._core"].read_text()
    for name in dir(_core):
        if not name.startswith("_"):
            assert re.search(rf"^(class |def |from \. import |){name}\b", stub, re.M), name
    # The module's docstrings are in the stub: what help() says, an editor shows.
    assert "GeometryError" in stub and "GeometryError" in relalt.estimate.__doc__


def test_estimate_and_estimate_shape_have_readable_typed_signatures():
    for fn in (relalt.estimate, relalt.estimate_shape):
        first = fn.__doc__.splitlines()[0]
        assert first.startswith(fn.__name__ + "(") and ": Intrinsics" in first and "-> " in first, first
