"""Issue #24: ``help()`` and IDEs see the full documentation of every public function and class
of the native module: a signature ``inspect.signature`` reads (with the real defaults, not
``...``), and a docstring that names every parameter; the examples in those docstrings run."""

from __future__ import annotations

import doctest
import inspect
import os
import re

import pytest

import saltus
import saltus._saltus as native


def public_callables():
    for name in sorted(dir(native)):
        obj = getattr(native, name)
        if name.startswith("_") or not callable(obj):
            continue
        yield name, obj
        if inspect.isclass(obj):
            for m in sorted(vars(obj)):
                attr = getattr(obj, m)
                if not m.startswith("_") and callable(attr):
                    yield f"{name}.{m}", attr


CALLABLES = list(public_callables())


def test_there_are_callables_to_check():
    names = [n for n, _ in CALLABLES]
    for n in ["simulate", "sweep", "orbit", "continuation", "lyapunov", "map",
              "merge", "basins", "assess", "assess_sweep", "calibrate", "grazing_eta",
              "Params", "Scenario", "Scenario.load", "Scenario.one_group"]:
        assert n in names, n


@pytest.mark.parametrize("name,obj", CALLABLES, ids=[n for n, _ in CALLABLES])
def test_docstring_names_every_parameter(name, obj):
    doc = inspect.getdoc(obj) or ""
    assert len(doc.splitlines()) >= 1 and doc.strip(), name
    try:
        sig = inspect.signature(obj)
    except ValueError as e:
        if inspect.isclass(obj):
            # A class made only by its static methods (Scenario.load...): no constructor.
            with pytest.raises(TypeError, match="constructor|cannot create"):
                obj()
            return
        pytest.fail(f"{name}: no readable signature ({e})")
    for p in sig.parameters.values():
        if p.name in ("self", "cls"):
            continue
        assert re.search(rf"\b{re.escape(p.name)}\b", doc), f"{name}: {p.name} undocumented"
        # A default is shown as itself, never as `...` (Ellipsis).
        assert p.default is not Ellipsis, f"{name}: {p.name}=..."


def test_analyses_document_their_return_and_an_example():
    for name in ["simulate", "sweep", "orbit", "continuation", "lyapunov", "map",
                 "basins", "assess", "assess_sweep", "calibrate", "grazing_eta"]:
        doc = getattr(native, name).__doc__
        assert "Returns" in doc and ">>>" in doc, name


def test_defaults_are_the_real_ones():
    sig = inspect.signature(saltus.simulate)
    assert sig.parameters["f_limit"].default == -5.0
    assert sig.parameters["g"].default == 9.80665
    assert inspect.signature(saltus.sweep).parameters["transient"].default == 200


def test_the_docstring_examples_run(repo):
    parser = doctest.DocTestParser()
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    examples = 0
    here = os.getcwd()
    os.chdir(repo)
    try:
        for name, obj in CALLABLES:
            doc = obj.__doc__ or ""
            test = parser.get_doctest(doc, dict(vars(native)), name, None, 0)
            examples += len(test.examples)
            runner.run(test)
    finally:
        os.chdir(here)
    assert examples >= 20
    assert runner.failures == 0
