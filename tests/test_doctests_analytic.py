"""The runnable examples in the docstrings of ``analytic`` are tested."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = ["analytic", "analytic.camera", "analytic.shape", "analytic.evaluator",
           "analytic.geometry", "analytic.margin", "analytic.planner", "analytic.perception",
           "analytic.plotting", "analytic.robust"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0, f"{name} has no docstring example"
    assert result.failed == 0
