"""The argument checks of the public functions: numbers of metres, counts and seeds.

One home for what a bad argument is told, so that every function that takes a length, a
count or a seed refuses the same things with the same kind of message: a ``ValueError``
that names the argument, what it got and what is allowed. ``True`` is not a number here
(``bool`` is an ``int`` to Python, and ``finger_radius=True`` would mean one metre), nor is
a string that looks like one.

>>> check_metres("clearance", 0.002)
0.002
>>> check_metres("finger_radius", True)
Traceback (most recent call last):
...
ValueError: finger_radius must be a finite number >= 0 metres, got True
>>> check_count("samples", 64, 1)
64
>>> check_count("samples", 2.5, 1)
Traceback (most recent call last):
...
ValueError: samples must be an integer >= 1, got 2.5
"""

from __future__ import annotations

import argparse
import decimal
import math
import numbers

import numpy as np

__all__ = [
    "as_fingers",
    "check_count",
    "check_flag",
    "check_metres",
    "check_number",
    "check_seed",
    "holds_real_numbers",
    "is_finite_real",
    "is_integer",
    "nonnegative_float",
    "positive_float",
    "positive_int",
    "seed_int",
]


def _scalar(value):
    """A 0-d numeric numpy array (what ``np.load`` or ``arr[()]`` hands on) as its Python
    number; anything else as it is."""
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        return value.item()
    return value


def is_finite_real(value) -> bool:
    """Whether ``value`` is a finite real number (or a 0-d numeric array of one), not a bool, a
    string or an array of several.

    >>> is_finite_real(0.5), is_finite_real(np.array(0.5)), is_finite_real(True)
    (True, True, False)
    >>> is_finite_real("1"), is_finite_real(10**400), is_finite_real(np.array([0.5]))
    (False, False, False)
    """
    value = _scalar(value)
    if not isinstance(value, numbers.Real) or isinstance(value, (bool, np.bool_)):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:  # an int too large for a float
        return False


def is_integer(value) -> bool:
    """Whether ``value`` is an integer (a Python or numpy integer), not a bool, a float
    (however whole) or an array: the test of the counts and seeds that must be integers
    (:func:`check_count` also takes whole floats).

    >>> is_integer(3), is_integer(np.int64(3))
    (True, True)
    >>> is_integer(True), is_integer(3.0), is_integer("3"), is_integer(np.array(3))
    (False, False, False, False)
    """
    return isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_))


def check_number(name: str, value, *, low: float, high: float = math.inf, what: str = "") -> float:
    """``value`` as a float if it is a finite real number in ``(low, high]``, else ValueError.

    >>> check_number("region", 0.5, low=0.0, high=1.0)
    0.5
    >>> check_number("region", 0.0, low=0.0, high=1.0)
    Traceback (most recent call last):
    ...
    ValueError: region must be a finite number in (0, 1], got 0.0
    """
    if not (is_finite_real(value) and low < _scalar(value) <= high):
        span = f" > {low:g}" if high == math.inf else f" in ({low:g}, {high:g}]"
        span = "" if (low, high) == (-math.inf, math.inf) else span
        raise ValueError(f"{name} must be a finite number{span}{what}, got {value!r}")
    return float(_scalar(value))


def check_metres(name: str, value, *, positive: bool = False, what: str = "") -> float:
    """``value`` as a float if it is a finite number of metres, > 0 (``positive``) or >= 0;
    else ValueError. ``what``: words added after "metres" in the message (what it is for).

    >>> check_metres("step", 0.0, positive=True)
    Traceback (most recent call last):
    ...
    ValueError: step must be a finite number > 0 metres, got 0.0
    """
    ok = is_finite_real(value) and (_scalar(value) > 0 if positive else _scalar(value) >= 0)
    if not ok:
        bound = "> 0" if positive else ">= 0"
        raise ValueError(f"{name} must be a finite number {bound} metres{what}, got {value!r}")
    return float(value)


def check_count(name: str, value, low: int) -> int:
    """``value`` as an int if it is a whole number >= ``low`` (an int, a numpy integer, or a
    float with no fractional part such as ``64.0``; not a bool), else ValueError: ``3.9`` is
    refused rather than truncated.

    >>> check_count("n", 64.0, 1), check_count("n", np.int64(3), 1)
    (64, 3)
    """
    v = _scalar(value)  # neither test takes a bool
    whole = is_integer(v) or (is_finite_real(v) and float(v).is_integer())
    if not (whole and v >= low):
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    return int(v)


def check_flag(name: str, value) -> bool:
    """``value`` as a bool if it is ``True`` or ``False`` (a numpy bool too), else ValueError:
    ``"no"`` is truthy, and ``1`` is not a switch.

    >>> check_flag("warm", np.True_), check_flag("warm", False)
    (True, False)
    >>> check_flag("warm", "no")
    Traceback (most recent call last):
    ...
    ValueError: warm must be True or False, got 'no'
    """
    v = _scalar(value)  # a 0-d array of a bool too
    if not isinstance(v, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {value!r}")
    return bool(v)


def holds_real_numbers(array: np.ndarray) -> bool:
    """Whether the numpy array ``array`` holds numbers a float conversion keeps exactly as
    numbers: an integer or float dtype, or an object array of real numbers (Fractions,
    Decimals); not text, which numpy would parse, nor complex numbers or bools.

    >>> from fractions import Fraction
    >>> holds_real_numbers(np.array([Fraction(1, 2), 2], object))
    True
    >>> holds_real_numbers(np.array(["1"])), holds_real_numbers(np.array([1j]))
    (False, False)
    """
    if array.dtype.kind in "iuf":
        return True
    return array.dtype.kind == "O" and all(
        isinstance(x, (numbers.Real, decimal.Decimal)) and not isinstance(x, (bool, np.bool_))
        for x in array.flat
    )


def check_seed(name: str, seed, *, generator: bool = False):
    """``seed`` if it is an integer >= 0, else ValueError: ``None`` is refused, since it would
    make the result irreproducible. With ``generator``, also what ``np.random.default_rng``
    takes reproducibly: a ``Generator``, a ``SeedSequence``, or a sequence of integers >= 0
    (the ``[seed, k]`` of the package's streams), each returned as it is.

    >>> check_seed("seed", None)
    Traceback (most recent call last):
    ...
    ValueError: seed must be an integer >= 0, got None
    >>> check_seed("seed", [3, 1], generator=True)
    [3, 1]
    """

    def whole(x) -> bool:
        return is_integer(x) and x >= 0

    if generator and isinstance(seed, (np.random.Generator, np.random.SeedSequence)):
        return seed
    if generator and isinstance(seed, (list, tuple)) and seed and all(map(whole, seed)):
        return seed
    if not whole(seed):
        also = (
            ", a sequence of them, a SeedSequence or a numpy.random.Generator" if generator else ""
        )
        raise ValueError(f"{name} must be an integer >= 0{also}, got {seed!r}")
    return seed if generator else int(seed)


def as_fingers(fingers, batch: bool) -> np.ndarray:
    """``fingers`` as a new float array of shape ``(3, 2)`` (``(K, 3, 2)`` when ``batch``),
    finite, world frame, metres; else ValueError (the check of the public functions).

    >>> as_fingers([[0, 0], [1, 0]], batch=False)
    Traceback (most recent call last):
    ...
    ValueError: fingers must have shape (3, 2) (world frame, metres), got (2, 2)
    """
    want = "(K, 3, 2)" if batch else "(3, 2)"
    try:
        f = np.array(fingers, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"fingers must be a {want} array of numbers: {exc}") from None
    if (batch and (f.ndim != 3 or f.shape[1:] != (3, 2))) or (not batch and f.shape != (3, 2)):
        raise ValueError(f"fingers must have shape {want} (world frame, metres), got {f.shape}")
    if not np.all(np.isfinite(f)):
        raise ValueError("fingers contain NaN or inf; positions must be finite metres")
    return f


# ----------------------------------------------------------------- argparse types
# A command's numbers refused at its parse (argparse's exit, code 2), not after its first
# stages; here so that every command, the evaluator-only ones too, uses the same ones.


def _parsed(text: str, kind, low, strict: bool, says: str):
    """``kind(text)`` when it is finite and above ``low`` (``strict``) or at least ``low``,
    else argparse's error saying that it ``must be`` ``says``."""
    try:
        value = kind(text)
    except (TypeError, ValueError):
        raise argparse.ArgumentTypeError(f"must be {says}, got {text!r}") from None
    finite = kind is not float or math.isfinite(value)  # an int of any size is finite
    if not (finite and (value > low if strict else value >= low)):
        raise argparse.ArgumentTypeError(f"must be {says}, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """An ``argparse`` ``type=``: an integer >= 1 (``"0"``, ``"-2"``, ``"1.5"`` are refused).

    >>> positive_int("3")
    3
    >>> positive_int("0")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: must be a positive integer (>= 1), got '0'
    """
    return _parsed(text, int, 1, False, "a positive integer (>= 1)")


def seed_int(text: str) -> int:
    """An ``argparse`` ``type=`` for seeds: an integer >= 0 (numpy's generators refuse a
    negative seed, so a run would stop after its first stages).

    >>> seed_int("3"), seed_int("0")
    (3, 0)
    """
    return _parsed(text, int, 0, False, "an integer >= 0")


def positive_float(text: str) -> float:
    """An ``argparse`` ``type=``: a finite number > 0 (``"0"``, ``"nan"``, ``"inf"`` refused).

    >>> positive_float("1e-3")
    0.001
    """
    return _parsed(text, float, 0.0, True, "a finite number > 0")


def nonnegative_float(text: str) -> float:
    """An ``argparse`` ``type=`` for lengths that may be zero (a finger radius, a clearance,
    in metres): a finite number >= 0 (``"-1"``, ``"nan"``, ``"inf"`` refused).

    >>> nonnegative_float("0"), nonnegative_float("0.002")
    (0.0, 0.002)
    """
    return _parsed(text, float, 0.0, False, "a finite number >= 0")
