"""The type stubs (hirl_core/_native.pyi) describe the extension as it is:
every public runtime name has a stub and the other way round, and each
stub docstring is the runtime docstring (which pyo3 takes from the Rust doc
comments in python/src/)."""

import ast
import inspect
import subprocess
import sys
from pathlib import Path

import pytest

import hirl_core
import hirl_core._native as native

STUB = Path(hirl_core.__file__).with_name("_native.pyi")


def _stub_docs():
    """{qualified name: docstring} of every def/class in the stub (first overload wins)."""
    tree = ast.parse(STUB.read_text())
    docs = {}

    def visit(body, prefix):
        for node in body:
            if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
                name = prefix + node.name
                docs.setdefault(name, ast.get_docstring(node))
                if isinstance(node, ast.ClassDef):
                    visit(node.body, name + ".")

    visit(tree.body, "")
    return docs


def _runtime_docs():
    docs = {}
    for name in dir(native):
        if name.startswith("_"):
            continue
        obj = getattr(native, name)
        docs[name] = inspect.getdoc(obj)
        if inspect.isclass(obj):
            for attr, raw in vars(obj).items():
                if attr.startswith("_"):
                    continue
                # A staticmethod's own docstring is the builtin's; the function's is ours.
                target = raw.__func__ if isinstance(raw, staticmethod) else raw
                docs[f"{name}.{attr}"] = inspect.getdoc(target)
    return docs


def test_stub_names_match_the_extension():
    stub = {k for k in _stub_docs() if not k.split(".")[-1].startswith("_")}
    assert stub == set(_runtime_docs())


def test_stub_docstrings_are_the_runtime_docstrings():
    stub = _stub_docs()
    for name, doc in _runtime_docs().items():
        assert doc, f"{name} has no docstring"
        assert stub[name] == doc, name


def test_package_exports_everything():
    assert sorted(hirl_core.__all__) == sorted(
        n for n in dir(native) if not n.startswith("_") or n == "__version__"
    )


def test_mypy_stubtest_finds_the_stubs_consistent(tmp_path):
    """mypy's stubtest: every stub signature matches the runtime one (CI
    installs mypy; elsewhere this is skipped without it). PEP 800's
    @disjoint_base marks are not used."""
    pytest.importorskip("mypy.stubtest", reason="mypy is not installed")
    done = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "--ignore-disjoint-bases", "hirl_core"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-2000:]
