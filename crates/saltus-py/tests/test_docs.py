"""The examples in the package's docstrings and stubs run and print what they say."""

from __future__ import annotations

import doctest
import os
import pathlib

import pytest

import saltus
import saltus._saltus
import saltus.crowd
import saltus.dask

STUB = pathlib.Path(__file__).resolve().parents[1] / "python" / "saltus" / "_saltus.pyi"


@pytest.mark.parametrize("module", [saltus, saltus.crowd, saltus.dask])
def test_module_docstrings(module):
    r = doctest.testmod(module, raise_on_error=False, verbose=False)
    assert r.failed == 0


def _stub_docstrings():
    import ast

    tree = ast.parse(STUB.read_text())
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.ClassDef, ast.Module)):
            doc = ast.get_docstring(node)
            if doc and ">>>" in doc:
                yield getattr(node, "name", "module"), doc


def test_stub_examples(repo):
    parser = doctest.DocTestParser()
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    examples = 0
    here = os.getcwd()
    os.chdir(repo)
    try:
        for name, doc in _stub_docstrings():
            test = parser.get_doctest(doc, dict(vars(saltus._saltus)), name, str(STUB), 0)
            examples += len(test.examples)
            runner.run(test)
    finally:
        os.chdir(here)
    assert examples >= 15
    assert runner.failures == 0


def test_stub_names_match_the_module():
    import ast

    tree = ast.parse(STUB.read_text())
    stubbed = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    native = {n for n in dir(saltus._saltus) if not n.startswith("__")}
    assert stubbed == native
