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

__all__ = ["run_kernel", "Col", "Mode", "N_COLS", "ROTATION_RANGE", "ESCAPE_ANGLE"]


def run_kernel(
    shape: ConvexShape, fingers_local: np.ndarray, mode: Mode, *, warm: bool = True
) -> np.ndarray:
    """The kernel's ``(K, N_COLS)`` result for placements ``fingers_local (K, 3, 2)`` (object
    frame: world minus ``shape.centroid``, metres); no input checks. ``warm=False``: every fit
    depth by the straight skeleton alone (the slow path, for tests and benchmarks)."""
    f = np.ascontiguousarray(fingers_local)
    return K.evaluate_kernel(f, int(mode), shape._kernel_tables, bool(warm))
