"""Distractor objects that touch or overlap the target, as in the paper's Fig. 8.

A distractor is a small random convex prism (a 4-8 sided polygon or an ellipse, 3-12 cm across,
1-8 cm tall) slid towards the target from a random direction until it either just touches the
target's outline or overlaps it by 10-40 % of its own smallest width. They appear only in the
depth image: the reward is computed on the target alone.

The contact distance comes from the Minkowski sum: with the distractor ``B`` (centred on its
centroid) placed at ``c``, the two outlines overlap exactly when ``c`` lies inside
``A + (-B)``, so sliding along ``u`` from the target's centroid, first contact is where the ray
leaves that convex polygon.

>>> import numpy as np
>>> from cage_env import shapes
>>> A = shapes.regular_polygon(4, 0.05)
>>> B = shapes.regular_polygon(4, 0.01)
>>> round(contact_distance(A, B, np.array([1.0, 0.0])), 6)  # half-widths 0.0354 + 0.0071
0.042426
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull

from . import shapes

__all__ = ["contact_distance", "sample_distractors"]

DISTRACTOR_SIZE_M = (0.03, 0.12)  # (metres) diameter
DISTRACTOR_HEIGHT_M = (0.01, 0.08)  # (metres)


def contact_distance(target: np.ndarray, other: np.ndarray, direction: np.ndarray) -> float:
    """How far (metres) along the unit ``direction`` from the target's centroid the centroid of
    ``other`` (an outline centred on its own centroid) must be for the two to just touch."""
    c = shapes.polygon_centroid(target)
    pts = (target[:, None, :] - other[None, :, :]).reshape(-1, 2)
    eq = ConvexHull(pts).equations  # n . x + d <= 0 inside
    n, d = eq[:, :2], eq[:, 2]
    nu = n @ direction
    ahead = nu > 1e-12
    return float(np.min((-d[ahead] - n[ahead] @ c) / nu[ahead]))


def _random_outline(rng: np.random.Generator) -> np.ndarray:
    size = rng.uniform(*DISTRACTOR_SIZE_M)
    if rng.random() < 0.6:
        while True:
            poly = shapes.valtr_polygon(int(rng.integers(4, 9)), size, rng)
            if shapes.min_width(poly) > 0.3 * size:
                return poly
    aspect = rng.uniform(1.0, 2.0)
    return shapes.ellipse(0.5 * size, 0.5 * size / aspect)


def sample_distractors(target_world: np.ndarray, count: int, rng: np.random.Generator):
    """``count`` distractors around the target outline ``target_world (N, 2)``, world metres.

    Returns a list of ``(outline_world (M, 2), height_m)``.
    """
    out = []
    for _ in range(count):
        outline = _random_outline(rng)
        th = rng.uniform(0, 2 * np.pi)
        c, s = np.cos(th), np.sin(th)
        outline = outline @ np.array([[c, s], [-s, c]])
        phi = rng.uniform(0, 2 * np.pi)
        u = np.array([np.cos(phi), np.sin(phi)])
        t = contact_distance(target_world, outline, u)
        if rng.random() < 0.5:  # touching (a hair's gap so the outlines stay distinct)
            t += 1e-4
        else:  # overlapping
            t -= rng.uniform(0.1, 0.4) * shapes.min_width(outline)
        centre = shapes.polygon_centroid(target_world) + t * u
        out.append((outline + centre, float(rng.uniform(*DISTRACTOR_HEIGHT_M))))
    return out
