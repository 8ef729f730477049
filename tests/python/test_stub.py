"""python/rac/_core.pyi names what rac._core has: every public function, class and
member of the compiled module is in the stub and the stub invents nothing (regenerate
with scripts/make_stub.py after changing the bindings)."""

import ast
import pathlib

import pytest

from rac import _core

STUB = pathlib.Path(_core.__file__).with_name("_core.pyi")


def _public(names):
    return {n for n in names if not n.startswith("_")}


def _stub_tree():
    if not STUB.is_file():
        pytest.fail(f"{STUB} is missing from the installed package")
    return ast.parse(STUB.read_text())


def _names_in(body):
    out = set()
    for node in body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            out.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out.add(node.target.id)
        elif isinstance(node, ast.Assign):
            out.update(t.id for t in node.targets if isinstance(t, ast.Name))
    return out


def test_stub_has_every_module_level_name():
    tree = _stub_tree()
    stub = _public(_names_in(tree.body))
    runtime = _public(n for n in dir(_core) if not isinstance(getattr(_core, n), type(pytest)) or n == "status")
    assert stub == runtime, f"missing in stub: {sorted(runtime - stub)}; not in module: {sorted(stub - runtime)}"


def test_stub_classes_have_every_member():
    tree = _stub_tree()
    for node in tree.body:
        if not isinstance(node, ast.ClassDef) or node.name == "status":
            continue
        cls = getattr(_core, node.name)
        stub = _public(_names_in(node.body))
        runtime = _public(n for n in vars(cls))
        assert stub == runtime, f"{node.name}: missing {sorted(runtime - stub)}, extra {sorted(stub - runtime)}"


def test_status_constants_match():
    tree = _stub_tree()
    (cls,) = [n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "status"]
    values = {n.target.id: n.value.value for n in cls.body if isinstance(n, ast.AnnAssign)}
    runtime = {n: getattr(_core.status, n) for n in dir(_core.status) if n.isupper()}
    assert values == runtime
