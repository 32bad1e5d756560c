"""The runnable examples in cage_env's docstrings."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = ["cage_env", "cage_env.defaults", "cage_env.catalogue", "cage_env.distractors",
           "cage_env.env", "cage_env.objects",
           "cage_env.reward", "cage_env.scene", "cage_env.sensor", "cage_env.shapes"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed"
