"""The type stubs and docstrings: every public name of the module is in `_tandem.pyi`, with
every public method and attribute, and nothing the module lacks; everything is documented."""

import ast
import inspect
from pathlib import Path

import tandem
import tandem._tandem as native

STUBS = Path(tandem.__file__).with_name("_tandem.pyi")


def stub_names():
    tree = ast.parse(STUBS.read_text())
    top, members = set(), {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            top.add(node.name)
        if isinstance(node, ast.ClassDef):
            members[node.name] = {
                n.name if isinstance(n, ast.FunctionDef) else n.target.id
                for n in node.body
                if isinstance(n, ast.FunctionDef)
                or (isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name))
            }
    return top, members


def public(obj):
    return {n for n in dir(obj) if not n.startswith("_")}


def test_the_stubs_name_exactly_the_public_api():
    top, members = stub_names()
    exported = {n for n in tandem.__all__ if not n.startswith("_")}
    assert top == exported
    for name, stubbed in members.items():
        cls = getattr(native, name)
        if issubclass(cls, BaseException):
            # Exceptions: their own attributes, set on each instance.
            assert stubbed <= {"file", "line", "column", "partial"}, name
            continue
        assert public(cls) == {m for m in stubbed if not m.startswith("_")}, name


def test_every_public_function_class_and_method_has_a_docstring():
    for name in tandem.__all__:
        obj = getattr(tandem, name)
        if name.startswith("_") or isinstance(obj, str):
            continue
        assert inspect.getdoc(obj), name
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            for member in public(obj):
                attr = getattr(obj, member)
                assert inspect.getdoc(attr), f"{name}.{member}"
