"""Robust three-finger caging of planar convex objects: the analytic core.

Pure numpy/scipy (and numba for the evaluator's kernels); never imports shapely, gymnasium,
mujoco or torch (shapely draws the tests' slow references and some experiments' figures).

>>> import numpy as np
>>> from analytic import ConvexShape, evaluate
>>> tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]])
>>> evaluate(tri, [[0.05, -0.001], [0.076, 0.0443], [0.024, 0.0443]]).translational
True
"""

# First, so that every kernel compiled in any process saves to numba's cache under a lock.
from . import kernel_cache  # noqa: F401  (installs kernel_cache.locked_save)
from .camera import Camera
from .evaluator import (
    CONTACT_TOL,
    FIT_TOL,
    PAIR_TOL,
    CageEvaluation,
    CageEvaluationBatch,
    TranslationalBatch,
    breaking_margin,
    complete_cage,
    evaluate,
    evaluate_batch,
    translational_batch,
    translational_cage,
)
from .planner import CagePlan, boundary_cloud, plan_cage
from .robust import robust_success, robust_success_batch, success_stderr
from .shape import ConvexShape

__all__ = [
    "CONTACT_TOL",
    "FIT_TOL",
    "PAIR_TOL",
    "Camera",
    "CageEvaluation",
    "CageEvaluationBatch",
    "CagePlan",
    "ConvexShape",
    "boundary_cloud",
    "breaking_margin",
    "complete_cage",
    "evaluate",
    "TranslationalBatch",
    "evaluate_batch",
    "plan_cage",
    "robust_success",
    "robust_success_batch",
    "success_stderr",
    "translational_batch",
    "translational_cage",
]
