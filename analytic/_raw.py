"""The one call of the evaluator's kernel, shared by :mod:`analytic.evaluator` and
:mod:`analytic.margin` (which import it, not each other).

:func:`run_kernel` returns the kernel's raw ``(K, N_COLS)`` array; read it by the names of
:class:`~analytic._kernels.Col` (re-exported here with the column pairs ``ROTATION_RANGE`` and
``ESCAPE_ANGLE`` and the :class:`~analytic._kernels.Mode`), never by number.
"""

from __future__ import annotations

import numpy as np

from . import _kernels as K
from ._kernels import ESCAPE_ANGLE, N_COLS, ROTATION_RANGE, Col, Mode
from .shape import ConvexShape

__all__ = [
    "run_counts",
    "run_kernel",
    "run_race",
    "Col",
    "Mode",
    "N_COLS",
    "ROTATION_RANGE",
    "ESCAPE_ANGLE",
]


def run_kernel(
    shape: ConvexShape, fingers_local: np.ndarray, mode: Mode, *, warm: bool = True
) -> np.ndarray:
    """The kernel's ``(K, N_COLS)`` result for placements ``fingers_local (K, 3, 2)`` (object
    frame: world minus ``shape.centroid``, metres); no input checks. ``warm=False``: every fit
    depth by the straight skeleton alone (the slow path, for tests and benchmarks)."""
    f = np.ascontiguousarray(fingers_local)
    return K.evaluate_kernel(f, int(mode), shape._kernel_tables, bool(warm))


def run_counts(
    shape: ConvexShape, fingers: np.ndarray, eps: np.ndarray, stop_fails: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The count kernel's ``(complete (K,), used (K,))`` for placements ``fingers (K, 3, 2)``
    (world frame, metres) under the draws ``eps (S, 3, 2)``, each stopping once its failures
    exceed ``stop_fails (K,)``; no input checks."""
    return K.complete_counts_kernel(
        np.ascontiguousarray(fingers, dtype=np.float64),
        np.ascontiguousarray(eps, dtype=np.float64),
        np.ascontiguousarray(shape.centroid, dtype=np.float64),
        np.ascontiguousarray(stop_fails, dtype=np.int64),
        shape._kernel_tables,
    )


def run_race(
    shape: ConvexShape,
    fingers: np.ndarray,
    eps: np.ndarray,
    draw_order: np.ndarray,
    fails: np.ndarray,
    margins: np.ndarray,
    order: np.ndarray,
    top: tuple[np.ndarray, np.ndarray, np.ndarray],
    n_top: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The race kernel's ``(complete (K,), used (K,), entered (K,))`` for the children
    ``fingers (K, 3, 2)`` (world frame, metres; ``margins (K,)``), raced in ``order (K,)``
    under the draws ``eps (S, 3, 2)`` (taken in ``draw_order (S,)``, failures tallied in
    ``fails (S,)`` int64) against the best entries ``top`` (counts, margins, indices, each
    ``(keep,)``, the first ``n_top`` filled); ``fails`` and ``top`` are updated in place; no
    input checks."""
    return K.race_counts_kernel(
        np.ascontiguousarray(fingers, dtype=np.float64),
        np.ascontiguousarray(eps, dtype=np.float64),
        np.ascontiguousarray(draw_order, dtype=np.int64),
        fails,
        np.ascontiguousarray(shape.centroid, dtype=np.float64),
        np.ascontiguousarray(margins, dtype=np.float64),
        np.ascontiguousarray(order, dtype=np.int64),
        *top,
        int(n_top),
        shape._kernel_tables,
    )
