"""Argument types for the command-line scripts: bad numbers become argparse errors (exit code 2).

>>> positive_int("3")
3
>>> positive_int("0")
Traceback (most recent call last):
...
argparse.ArgumentTypeError: must be a positive integer (>= 1), got '0'
>>> positive_float("1e-3")
0.001
"""

from __future__ import annotations

import argparse
import math

__all__ = ["positive_float", "positive_int"]


def positive_int(text: str) -> int:
    """An ``argparse`` ``type=``: an integer >= 1 (``"0"``, ``"-2"``, ``"1.5"`` are refused)."""
    try:
        value = int(text)
    except (TypeError, ValueError):
        raise argparse.ArgumentTypeError(
            f"must be a positive integer (>= 1), got {text!r}"
        ) from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer (>= 1), got {text!r}")
    return value


def positive_float(text: str) -> float:
    """An ``argparse`` ``type=``: a finite number > 0 (``"0"``, ``"nan"``, ``"inf"`` refused)."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return value
