"""The target objects: convex prisms, their families, and the train / test / paper sets.

A :class:`ConvexObject` is a convex outline in its own frame plus a height; the environment
places it on the table at a pose ``(x_m, y_m, theta_rad)``.

Families and sets
-----------------
=============  ===========================================  ===================================
family         train                                        test
=============  ===========================================  ===================================
polygon        Valtr random convex polygons, 4-9 sides      10-12 sides
triangle       smallest angle >= 25 deg                     smallest angle in [12, 25) deg
ellipse        aspect a/b in [1, 2] (a quarter are discs)   aspect in (2, 3]
rounded_rect   corner radius 30-70 % of the half short side 15-30 %
stick          (held out)                                   stadium, 8-25 cm x 1-2.5 cm
=============  ===========================================  ===================================

Sizes: the diameter (largest vertex distance) is uniform in [2, 25] cm for every family but the
stick (8-25 cm long); the prism is 1-8 cm tall. Train and test are disjoint by construction: each
family draws from disjoint parameter ranges (side counts, angles, aspect ratios, corner
radii), and the stick family is test-only. ``"paper"`` holds the six objects of the paper's
Fig. 8 (see :data:`PAPER_OBJECTS`).

Parallelograms cannot be caged by three fingers (their four edge normals form two opposite
pairs, no three of which positively span the plane; the paper needs four fingers for them).
No set contains one: random quadrilaterals that are parallelograms within 5 degrees are
redrawn, rounded rectangles keep a corner radius of at least 15 % of the half short side, and
the paper's "tape box" is modelled as a chamfered box. They remain available by name
(``"square"``, ``"rectangle"``, ``"parallelogram"``), flagged ``cageable=False``, so that a user
can check that no placement cages them.

>>> import numpy as np
>>> obj = named_object("paper_box")
>>> obj.family, obj.polygon.shape, obj.cageable
('paper', (3, 2), True)
>>> sampler = ObjectSampler("train", pool_size=None)
>>> o = sampler.sample(np.random.default_rng(0))
>>> 0.02 <= o.diameter_m <= 0.25 + 1e-9
True
>>> named_object("teapot")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
ValueError: unknown object 'teapot'; valid names: bottle_cap, disc, ellipse, ..., triangle
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache

import numpy as np

from . import shapes

__all__ = [
    "FAMILY_NAMES",
    "OBJECT_SETS",
    "PAPER_OBJECTS",
    "ConvexObject",
    "ObjectSampler",
    "draw_family",
    "named_object",
    "valid_object_names",
]

SIZE_RANGE_M = (0.02, 0.25)  # (metres) diameter of the random families
STICK_LENGTH_M = (0.08, 0.25)  # (metres)
STICK_WIDTH_M = (0.01, 0.025)  # (metres)
HEIGHT_RANGE_M = (0.01, 0.08)  # (metres) prism height of the random families

OBJECT_SETS: dict[str, tuple[str, ...]] = {
    "train": ("polygon", "triangle", "ellipse", "rounded_rect"),
    "test": ("polygon", "triangle", "ellipse", "rounded_rect", "stick"),
    "paper": ("mouse", "bottle_cap", "plate", "tape", "tape_box", "paper_box"),
}
_FAMILY_WEIGHTS = {
    "train": (0.35, 0.25, 0.2, 0.2),
    "test": (0.25, 0.15, 0.2, 0.15, 0.25),
}


@dataclass(frozen=True, eq=False)
class ConvexObject:
    """A convex prism standing on the table.

    Attributes
    ----------
    name : str
        ``"mouse"``, ``"polygon7"``, ``"ellipse"``, ...
    family : str
        Generating family (``"paper"`` for the paper's objects, ``"reference"`` for named
        reference shapes).
    polygon : (N, 2) array, read-only
        Outline in the object frame, metres, counter-clockwise, not closed, centred on its area
        centroid. It is the true object given to the evaluator.
    height_m : float
        Prism height above the table, metres.
    params : tuple of (str, float)
        The generating parameters (side count, aspect ratio, ...).
    cageable : bool
        False only for parallelograms, which three fingers cannot cage.
    """

    name: str
    family: str
    polygon: np.ndarray = field(repr=False)
    height_m: float
    params: tuple = ()
    cageable: bool = True

    def __post_init__(self) -> None:
        poly = np.array(self.polygon, dtype=float)
        if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3 or not np.all(np.isfinite(poly)):
            raise ValueError(f"polygon must be a finite (N >= 3, 2) array, got {poly.shape}")
        if shapes.polygon_area(poly) <= 0:
            raise ValueError("polygon must be counter-clockwise with positive area")
        if not self.height_m > 0:
            raise ValueError(f"height_m must be positive, got {self.height_m}")
        poly.setflags(write=False)
        object.__setattr__(self, "polygon", poly)
        object.__setattr__(self, "height_m", float(self.height_m))

    @property
    def diameter_m(self) -> float:
        """Largest vertex distance, metres."""
        return shapes.diameter(self.polygon)

    @property
    def area_m2(self) -> float:
        return shapes.polygon_area(self.polygon)

    def at_pose(self, pose) -> np.ndarray:
        """World outline ``(N, 2)`` (metres) with the object frame at ``pose = (x_m, y_m,
        theta_rad)``."""
        return self.at_pose_points(self.polygon, pose)

    @staticmethod
    def at_pose_points(points: np.ndarray, pose) -> np.ndarray:
        """Object-frame points ``(K, 2)`` to the world frame for ``pose = (x_m, y_m,
        theta_rad)``."""
        x, y, th = (float(v) for v in pose)
        c, s = np.cos(th), np.sin(th)
        return points @ np.array([[c, s], [-s, c]]) + np.array([x, y])

    @classmethod
    def from_polygon(cls, vertices, *, height_m: float = 0.03, name: str = "custom"):
        """A custom object from any ``(N, 2)`` points (their convex hull, re-centred)."""
        from scipy.spatial import ConvexHull

        pts = np.asarray(vertices, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3 or not np.all(np.isfinite(pts)):
            raise ValueError(f"object vertices must be a finite (N >= 3, 2) array, got {pts.shape}")
        try:
            hull = pts[ConvexHull(pts).vertices]
        except Exception as err:  # qhull: degenerate (collinear) input
            raise ValueError(f"object vertices span no area: {err}") from None
        hull = shapes._centred_ccw(hull)
        return cls(name, "custom", hull, height_m, (), not shapes.is_parallelogram(hull))


# ---------------------------------------------------------------------------- families
def _uniform(rng, lo_hi):
    return float(rng.uniform(*lo_hi))


def _polygon(rng, split):
    lo, hi = (4, 9) if split == "train" else (10, 12)
    while True:
        n = int(rng.integers(lo, hi + 1))
        d = _uniform(rng, SIZE_RANGE_M)
        poly = shapes.valtr_polygon(n, d, rng)
        edges = np.linalg.norm(np.roll(poly, -1, 0) - poly, axis=1)
        if (
            shapes.turn_angles(poly).min() > np.deg2rad(3.0)
            and edges.min() > 0.02 * d
            and shapes.min_width(poly) > 0.25 * d
            and not shapes.is_parallelogram(poly)
        ):
            return f"polygon{n}", poly, (("n_sides", n), ("diameter_m", d))


def _triangle(rng, split):
    lo, hi = (np.deg2rad(25.0), np.pi / 3) if split == "train" else (np.deg2rad(12), np.deg2rad(25))
    a_min = _uniform(rng, (lo, hi))
    rest = np.pi - a_min
    b = _uniform(rng, (a_min, rest - a_min))  # both other angles >= a_min
    angles = np.array([a_min, b, rest - b])
    angles = rng.permutation(angles)
    d = _uniform(rng, SIZE_RANGE_M)
    return "triangle", shapes.triangle_from_angles(angles, d), (("min_angle_rad", a_min),
                                                                 ("diameter_m", d))


def _ellipse(rng, split):
    if split == "train":
        aspect = 1.0 if rng.random() < 0.25 else _uniform(rng, (1.0, 2.0))
    else:
        aspect = 2.0 + (1.0 - rng.random())  # (2, 3]
    d = _uniform(rng, SIZE_RANGE_M)
    name = "disc" if aspect == 1.0 else "ellipse"
    return name, shapes.ellipse(0.5 * d, 0.5 * d / aspect), (("aspect", aspect), ("diameter_m", d))


def _rounded_rect(rng, split):
    frac = _uniform(rng, (0.3, 0.7) if split == "train" else (0.15, 0.3))
    aspect = _uniform(rng, (1.0, 2.5))
    w, h = aspect, 1.0
    poly = shapes.rounded_rectangle(w, h, frac * 0.5 * h)
    d = _uniform(rng, SIZE_RANGE_M)
    return "rounded_rect", poly * (d / shapes.diameter(poly)), (
        ("corner_fraction", frac), ("aspect", aspect), ("diameter_m", d))


def _stick(rng, split):
    length, width = _uniform(rng, STICK_LENGTH_M), _uniform(rng, STICK_WIDTH_M)
    return "stick", shapes.stadium(length, width), (("length_m", length), ("width_m", width))


_FAMILIES = {
    "polygon": _polygon,
    "triangle": _triangle,
    "ellipse": _ellipse,
    "rounded_rect": _rounded_rect,
    "stick": _stick,
}


FAMILY_NAMES: tuple[str, ...] = tuple(_FAMILIES)


def draw_family(family: str, split: str, rng: np.random.Generator) -> ConvexObject:
    """One random object of ``family`` from the ``split`` ("train" or "test") parameter ranges."""
    if family not in _FAMILIES:
        raise ValueError(f"unknown family {family!r}; valid: {', '.join(sorted(_FAMILIES))}")
    if split not in ("train", "test"):
        raise ValueError(f"split must be 'train' or 'test', got {split!r}")
    if family not in OBJECT_SETS[split]:
        raise ValueError(f"family {family!r} is not in the {split!r} set")
    name, poly, params = _FAMILIES[family](rng, split)
    height = _uniform(rng, HEIGHT_RANGE_M)
    return ConvexObject(name, family, poly, height, params, True)


# ---------------------------------------------------------------------------- named objects
def _chamfered_box(w, h, c):
    x, y = 0.5 * w, 0.5 * h
    return shapes._centred_ccw(np.array([
        [x, -y + c], [x, y - c], [x - c, y], [-x + c, y],
        [-x, y - c], [-x, -y + c], [-x + c, -y], [x - c, -y]]))


def _paper_objects():
    deg = np.deg2rad
    return {
        # name: (outline, height_m). Convex approximations at realistic sizes.
        "mouse": (shapes.egg(0.115, 0.062, taper=0.15), 0.038),
        "bottle_cap": (shapes.ellipse(0.02, 0.02), 0.015),
        "plate": (shapes.ellipse(0.09, 0.09), 0.02),
        "tape": (shapes.ellipse(0.0475, 0.0475), 0.025),
        # A box with chamfered corners (an octagon, not a parallelogram).
        "tape_box": (_chamfered_box(0.11, 0.09, 0.02), 0.05),
        # The scalene triangle of Figs. 7 and 11 (angles 50, 60, 70 deg, longest side 20 cm).
        "paper_box": (shapes.triangle_from_angles(deg([50.0, 60.0, 70.0]), 0.20), 0.06),
    }


PAPER_OBJECTS: tuple[str, ...] = OBJECT_SETS["paper"]

_REFERENCE = {
    # name: (outline, height_m, cageable)
    "disc": (shapes.ellipse(0.05, 0.05), 0.03, True),
    "equilateral_triangle": (shapes.triangle_from_angles([np.pi / 3] * 3, 0.12), 0.03, True),
    "square": (shapes.regular_polygon(4, 0.05 * np.sqrt(2)), 0.03, False),
    "rectangle": (shapes._centred_ccw(np.array([[0, 0], [0.12, 0], [0.12, 0.06], [0, 0.06]])),
                  0.03, False),
    "parallelogram": (shapes._centred_ccw(np.array([[0, 0], [0.1, 0], [0.13, 0.06], [0.03, 0.06]])),
                      0.03, False),
}


@cache
def _named_fixed(name: str) -> ConvexObject:
    if name in PAPER_OBJECTS:
        poly, h = _paper_objects()[name]
        return ConvexObject(name, "paper", poly, h, (), True)
    poly, h, cageable = _REFERENCE[name]
    return ConvexObject(name, "reference", poly, h, (), cageable)


def valid_object_names() -> list[str]:
    """Every name accepted by :func:`named_object` (and the env's ``options["object"]``):
    the paper objects, the reference shapes and the random family names."""
    return sorted(set(PAPER_OBJECTS) | set(_REFERENCE) | set(_FAMILIES))


def named_object(name: str, rng: np.random.Generator | None = None,
                 split: str = "train") -> ConvexObject:
    """The object called ``name``. A family name draws a random member (needs ``rng``) from
    the ``split`` ranges, or from the test ranges for the test-only stick family."""
    if not isinstance(name, str) or name not in valid_object_names():
        raise ValueError(f"unknown object {name!r}; valid names: {', '.join(valid_object_names())}")
    if name in PAPER_OBJECTS or name in _REFERENCE:
        return _named_fixed(name)
    if rng is None:
        raise ValueError(f"drawing a random {name!r} needs an rng")
    if name not in OBJECT_SETS.get(split, ()):
        split = "test" if name in OBJECT_SETS["test"] else "train"
    return draw_family(name, split, rng)


# ---------------------------------------------------------------------------- sampler
class ObjectSampler:
    """Draws the episode's object from an object set.

    Parameters
    ----------
    object_set : {"train", "test", "paper"}
    pool_size : int or None
        ``None``: a fresh random shape every episode. An int ``K``: the set is a fixed
        catalogue of ``K`` shapes (entry ``i`` is drawn from ``default_rng([pool_seed, set, i])``,
        so the catalogue does not depend on the episode seeds) and an episode picks one
        uniformly. Ignored for ``"paper"`` (six objects).
    pool_seed : int
        Seed of the catalogue.
    """

    def __init__(self, object_set: str = "train", pool_size: int | None = None,
                 pool_seed: int = 0) -> None:
        if object_set not in OBJECT_SETS:
            raise ValueError(f"object_set must be one of {sorted(OBJECT_SETS)}, got {object_set!r}")
        if pool_size is not None and (int(pool_size) != pool_size or pool_size < 1):
            raise ValueError(f"pool_size must be None or a positive int, got {pool_size!r}")
        self.object_set = object_set
        self.pool_size = None if pool_size is None else int(pool_size)
        self.pool_seed = int(pool_seed)
        self._pool: dict[int, ConvexObject] = {}

    def _fresh(self, rng: np.random.Generator) -> ConvexObject:
        fams = OBJECT_SETS[self.object_set]
        fam = fams[int(rng.choice(len(fams), p=_FAMILY_WEIGHTS[self.object_set]))]
        return draw_family(fam, self.object_set, rng)

    def pool_entry(self, i: int) -> ConvexObject:
        """Catalogue entry ``i`` (memoised)."""
        obj = self._pool.get(i)
        if obj is None:
            set_id = ("train", "test").index(self.object_set)
            obj = self._fresh(np.random.default_rng([self.pool_seed, set_id, int(i)]))
            obj = ConvexObject(f"{obj.name}#{i}", obj.family, obj.polygon, obj.height_m,
                               obj.params, obj.cageable)
            self._pool[i] = obj
        return obj

    def sample(self, rng: np.random.Generator) -> ConvexObject:
        if self.object_set == "paper":
            return named_object(PAPER_OBJECTS[int(rng.integers(len(PAPER_OBJECTS)))])
        if self.pool_size is None:
            return self._fresh(rng)
        return self.pool_entry(int(rng.integers(self.pool_size)))
