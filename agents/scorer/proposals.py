"""Candidate finger triplets drawn around the silhouette seen in a height image.

The first population of :class:`~agents.scorer.cem.ScorerCEMAgent`'s search, and the first
source of the scorer's training candidates. Everything is read from the uint8 observation
alone (no camera, no perception module, no planner): the pixels more than
:data:`THRESHOLD_LEVELS` above the table are the silhouette; its boundary pixels (those with a
table pixel among their 4 neighbours) are indexed by their angle about the silhouette's
centroid. A triplet takes three angles, a random rotation of gaps drawn from a Dirichlet
distribution (spread round the object, as a cage must be), takes the boundary pixel nearest
each angle, and pushes it outward along its radial direction by ``push_px`` pixels (a finger's
radius plus a clearance, drawn uniformly), plus an isotropic jitter of ``jitter_px``.

Frames: ``(n, 3, 2)`` fingers in the env's action frame, [-1, 1] (``x`` right, ``y`` up); one
pixel is ``2 / W`` action units.

>>> import numpy as np
>>> img = np.zeros((64, 64), np.uint8)
>>> img[24:40, 24:40] = 60          # a 16-pixel square at the centre
>>> cand = silhouette_proposals(img, 5, np.random.default_rng(0))
>>> cand.shape, cand.dtype, bool(np.all(np.abs(cand) <= 1))
((5, 3, 2), dtype('float32'), True)
>>> r = np.linalg.norm(cand, axis=-1)   # every finger outside the square's inscribed circle
>>> bool(r.min() > 8 * 2 / 64)
True
"""

from __future__ import annotations

import numpy as np

from ..frames import one_image

__all__ = ["THRESHOLD_LEVELS", "Silhouette", "silhouette", "silhouette_proposals"]

#: uint8 levels (0.5 mm each with the default height encoding: 8 mm) above which a pixel is
#: object; the same threshold as the supervised crop (:mod:`agents.supervised.crop`).
THRESHOLD_LEVELS = 16


class Silhouette:
    """Boundary pixels of a height image's silhouette, sorted by angle about its centroid.

    Attributes: ``centre`` (2,) action frame; ``points`` (m, 2) action frame; ``angles``
    (m,) radians, increasing; ``empty``: no pixel above the threshold.
    """

    __slots__ = ("centre", "points", "angles", "empty")

    def __init__(self, centre, points, angles, empty):
        self.centre, self.points, self.angles, self.empty = centre, points, angles, empty


def silhouette(image) -> Silhouette:
    """The :class:`Silhouette` of a uint8 height image ``(H, W)`` or ``(H, W, 1)``."""
    a = np.asarray(image)
    img = one_image(a)
    if img is None or img.dtype != np.uint8:
        raise ValueError(
            f"image must be a uint8 (H, W) or (H, W, 1) height image, got {a.dtype} {a.shape}"
        )
    h, w = img.shape
    m = img > THRESHOLD_LEVELS
    if not m.any():
        return Silhouette(np.zeros(2), np.zeros((0, 2)), np.zeros(0), True)
    inner = m.copy()
    inner[1:, :] &= m[:-1, :]
    inner[:-1, :] &= m[1:, :]
    inner[:, 1:] &= m[:, :-1]
    inner[:, :-1] &= m[:, 1:]
    inner[0, :] = inner[-1, :] = False
    inner[:, 0] = inner[:, -1] = False
    rows, cols = np.nonzero(m)
    xs = (cols + 0.5) * (2.0 / w) - 1.0
    ys = 1.0 - (rows + 0.5) * (2.0 / h)
    centre = np.array([xs.mean(), ys.mean()])
    br, bc = np.nonzero(m & ~inner)
    pts = np.column_stack([(bc + 0.5) * (2.0 / w) - 1.0, 1.0 - (br + 0.5) * (2.0 / h)])
    ang = np.arctan2(pts[:, 1] - centre[1], pts[:, 0] - centre[0])
    order = np.argsort(ang, kind="stable")
    return Silhouette(centre, pts[order], ang[order], False)


def silhouette_proposals(
    image,
    n: int,
    rng: np.random.Generator,
    *,
    push_px: tuple[float, float] = (0.8, 2.2),
    jitter_px: float = 0.3,
    concentration: float = 6.0,
    sil: Silhouette | None = None,
) -> np.ndarray:
    """``n`` triplets ``(n, 3, 2)`` float32 (action frame, clipped to [-1, 1]) around the
    silhouette of a uint8 height image ``(H, W)`` or ``(H, W, 1)``.

    ``push_px``: the outward offset from the boundary pixel's centre, uniform in this range
    (pixels); ``jitter_px``: standard deviation of an extra isotropic offset (pixels);
    ``concentration``: of the Dirichlet distribution of the three angular gaps (1 is uniform
    on the simplex; larger is closer to 120 degrees each). An empty image gives triplets round
    the view's centre.
    """
    if int(n) < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    img = np.asarray(image)
    sil = silhouette(img) if sil is None else sil
    w = img.shape[1]
    px = 2.0 / w
    n = int(n)
    gaps = rng.dirichlet(np.full(3, float(concentration)), size=n) * (2 * np.pi)
    theta = rng.uniform(-np.pi, np.pi, (n, 1)) + np.concatenate(
        [np.zeros((n, 1)), np.cumsum(gaps[:, :2], axis=1)], axis=1
    )  # (n, 3)
    theta = (theta + np.pi) % (2 * np.pi) - np.pi
    if sil.empty:
        base = np.zeros((n, 3, 2)) + 0.3 * np.stack([np.cos(theta), np.sin(theta)], -1)
        radial = np.stack([np.cos(theta), np.sin(theta)], -1)
    else:
        m = len(sil.angles)
        j = np.searchsorted(sil.angles, theta) % m
        jm = (j - 1) % m
        d1 = np.abs(np.angle(np.exp(1j * (sil.angles[j] - theta))))
        d0 = np.abs(np.angle(np.exp(1j * (sil.angles[jm] - theta))))
        k = np.where(d0 < d1, jm, j)
        base = sil.points[k]  # (n, 3, 2)
        radial = base - sil.centre
        radial /= np.maximum(np.linalg.norm(radial, axis=-1, keepdims=True), 1e-12)
    push = rng.uniform(push_px[0], push_px[1], (n, 3, 1)) * px
    out = base + radial * push + rng.normal(0.0, jitter_px * px, (n, 3, 2))
    return np.clip(out, -1.0, 1.0).astype(np.float32)
