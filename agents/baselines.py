"""Baselines: uniformly random placements, and the "daily cage" of the paper's introduction.

:class:`TriangleHeuristicAgent` perceives the object (like :class:`~agents.oracle.OracleAgent`)
but does not plan: it puts the fingers at the corners of an equilateral triangle centred on
the perceived centroid, at the *cover radius* (the largest centroid-to-boundary distance, plus
the finger radius and a clearance), so that they never touch the object. That is the
everyday way of trapping something loosely, which the paper contrasts with optimal caging.

>>> import numpy as np
>>> a = RandomAgent(rng=np.random.default_rng(0)).act(None, {})
>>> a.shape, bool(np.all(np.abs(a) <= 1))
((6,), True)
"""

from __future__ import annotations

import math

import numpy as np

from analytic import geometry
from analytic.checks import check_metres, check_number
from analytic.geometry import signed_area

from .base import FALLBACK_ACTION, Agent, Decision, agent_rng
from .frames import (
    DEFAULT_HEIGHT_RANGE_M,
    check_height_range,
    check_view,
    observation_depth,
    world_to_action,
)
from .oracle import DEFAULT_FINGER_RADIUS_M

__all__ = ["RandomAgent", "TriangleHeuristicAgent", "polygon_centroid"]


class RandomAgent(Agent):
    """Three fingers uniform in the image (action uniform in [-1, 1]^6), from ``rng``."""

    name = "random"

    def __init__(self, rng: np.random.Generator | None = None) -> None:
        super().__init__()
        self.rng = agent_rng(rng, seed=None)

    def act(self, observation, info: dict) -> np.ndarray:
        self.last_decision = None
        return self.rng.uniform(-1.0, 1.0, 6).astype(np.float32)


def polygon_centroid(points: np.ndarray) -> np.ndarray:
    """Area centroid ``(2,)`` of a closed outline ``(n, 2)`` (vertex mean if degenerate):
    :func:`analytic.geometry.polygon_centroid` with a fallback for outlines of no area.

    >>> polygon_centroid(np.array([[0, 0], [2, 0], [2, 2], [0, 2.0]])).tolist()
    [1.0, 1.0]
    """
    p = np.asarray(points, dtype=np.float64)
    if abs(signed_area(p)) < 1e-12:
        return p.mean(axis=0)
    return geometry.polygon_centroid(p)


class TriangleHeuristicAgent(Agent):
    """Equilateral triangle around the perceived centroid at the cover radius (no planning).

    Parameters
    ----------
    clearance_m : float
        Extra radius beyond the cover radius plus the finger radius (metres).
    orientation_rad : float or None
        Angle of the first finger about the centroid (world frame); None: drawn from ``rng``
        every episode.
    """

    name = "triangle heuristic"
    obs_mode = "depth_m"  # like OracleAgent: see its obs_mode

    def __init__(
        self,
        *,
        clearance_m: float = 0.002,
        orientation_rad: float | None = None,
        finger_radius_m: float = DEFAULT_FINGER_RADIUS_M,
        height_range_m=DEFAULT_HEIGHT_RANGE_M,
        rng: np.random.Generator | None = None,
    ) -> None:
        super().__init__()
        self.clearance_m = check_metres("clearance_m", clearance_m)
        if orientation_rad is not None:
            orientation_rad = check_number("orientation_rad", orientation_rad, low=-math.inf)
        self.orientation_rad = orientation_rad
        self.finger_radius_m = check_metres("finger_radius_m", finger_radius_m)
        self.height_range_m = check_height_range(height_range_m)
        self.rng = agent_rng(rng)

    def fingers_for(self, boundary: np.ndarray, orientation_rad: float) -> np.ndarray:
        """Fingers ``(3, 2)`` (world, metres) of the daily cage around ``boundary (n, 2)``."""
        c = polygon_centroid(boundary)
        radius = (
            np.linalg.norm(boundary - c, axis=1).max() + self.finger_radius_m + self.clearance_m
        )
        ang = orientation_rad + np.array([0.0, 2.0, 4.0]) * np.pi / 3.0
        return c + radius * np.column_stack([np.cos(ang), np.sin(ang)])

    def act(self, observation, info: dict) -> np.ndarray:
        from analytic.perception import extract_boundary

        cam = check_view(observation, info)  # a caller's error is not an empty scene
        info = {**info, "camera": cam}  # built once: the depth decoding reads it too
        try:
            boundary = extract_boundary(
                observation_depth(observation, info, self.height_range_m), cam
            )
        except ValueError as err:
            self.last_decision = Decision(None, None, str(err))
            return FALLBACK_ACTION.copy()
        th = (
            self.rng.uniform(0.0, 2.0 * np.pi)
            if self.orientation_rad is None
            else float(self.orientation_rad)
        )
        fingers = self.fingers_for(boundary, th)
        self.last_decision = Decision(fingers, boundary, "")
        return np.clip(world_to_action(fingers, cam), -1.0, 1.0)
