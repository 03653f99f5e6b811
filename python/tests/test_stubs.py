"""The type stubs name what the extension module has, and the package is marked as typed."""

from __future__ import annotations

import ast
from pathlib import Path

import gaitcap
from gaitcap import _gaitcap

PACKAGE = Path(gaitcap.__file__).parent


def _stub() -> ast.Module:
    return ast.parse((PACKAGE / "_gaitcap.pyi").read_text())


def test_the_package_is_typed() -> None:
    assert (PACKAGE / "py.typed").is_file()


def test_stub_functions_are_the_modules() -> None:
    stub = _stub()
    functions = {n.name for n in stub.body if isinstance(n, ast.FunctionDef)}
    native = {n for n in dir(_gaitcap) if not n.startswith("_") and callable(getattr(_gaitcap, n))}
    assert functions | {"Capture"} == native


def test_stub_methods_are_the_classs() -> None:
    (cls,) = [n for n in _stub().body if isinstance(n, ast.ClassDef) and n.name == "Capture"]
    stubbed = {n.name for n in cls.body if isinstance(n, ast.FunctionDef)}
    native = {n for n in dir(_gaitcap.Capture) if not n.startswith("_")}
    assert stubbed == native
