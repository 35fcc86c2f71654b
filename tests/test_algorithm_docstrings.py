"""Every registered algorithm's `plan` has a numpydoc docstring (Parameters, Returns, Examples,
the thesis section it implements or why it has none), and its example runs as written."""

from __future__ import annotations

import doctest
import importlib
import os

import pytest

from grasptool.grasping import ALGORITHMS

SECTIONS = ("Parameters\n    ----------", "Returns\n    -------", "Examples\n    --------")


@pytest.mark.parametrize("name", sorted(ALGORITHMS))
def test_plan_has_a_numpydoc_docstring_whose_example_runs(name, repo_root, monkeypatch):
    plan = importlib.import_module(ALGORITHMS[name].module).plan
    doc = plan.__doc__ or ""
    missing = [s.split("\n")[0] for s in SECTIONS if s not in doc]
    assert not missing, f"{name}.plan lacks {missing}"
    words = " ".join(doc.lower().split())
    assert "chapter" in words or "not in the thesis" in words, "say which thesis section, or that none"
    for param in [p for p in plan.__code__.co_varnames[: plan.__code__.co_argcount + plan.__code__.co_kwonlyargcount]]:
        assert f"\n    {param} :" in doc, f"{name}.plan: parameter {param} is not described"
    monkeypatch.chdir(repo_root)  # the examples read the bundled clouds
    finder = doctest.DocTestFinder(recurse=False)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in finder.find(plan, name=f"{name}.plan", globs={}):
        runner.run(test)
    assert runner.failures == 0 and runner.tries > 0, f"{name}.plan's example failed (run: {runner.tries})"
    assert os.getcwd() == str(repo_root)
