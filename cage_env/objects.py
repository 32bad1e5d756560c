"""The target objects: convex prisms, their families, and the train / test / paper sets.

A :class:`ConvexObject` is a convex outline in its own frame plus a height; the environment
places it on the table at a pose ``(x_m, y_m, theta_rad)``.

Families and sets
-----------------
Every family is drawn from its own parameter ranges in each split. ``train`` and ``test`` keep
only the draws whose *achievable robustness* (the privileged robust planner's cage survives
1 mm Gaussian finger error with probability >= 0.9, 5 mm fingers; see
:mod:`cage_env.catalogue`) passes, so that every default episode can be won in practice;
``hard`` keeps only the draws of its families that fail it.

============  ==============================  ==============================  =====================
family        train                           test                            hard
============  ==============================  ==============================  =====================
polygon       Valtr convex polygons, 4-9      10-12 sides                     --
              sides
triangle      smallest angle 35-60 deg        25-35 deg                       8-20 deg (needles)
ellipse       aspect 1-1.12 (a quarter are    aspect 1.12-1.25                aspect 1.5-3
              discs)
rounded_rect  aspect 1-1.06, corner radius    aspect 1-1.06, corner radius    aspect 1.3-2.5,
              85-100 % of the half side       70-85 %                         corners 15-50 %
egg           width 0.88-0.96 of the length   0.82-0.88                       --
stick         --                              --                              stadium, 8-25 x
                                                                              1-2.5 cm
============  ==============================  ==============================  =====================

Sizes: the diameter (largest vertex distance) is uniform in [8, 22] cm in train and test, and
in [5, 25] cm in hard (sticks: 8-25 cm long); the prism is 1-8 cm tall. Train and test are
disjoint by construction: each family draws from disjoint parameter ranges. Elongated smooth
shapes (thin ellipses, near-rectangles, sticks) cannot be caged robustly by three fingers: the
robust planner finds no cage of them that survives 1 mm of error (``results/object_sets.md``);
they seem to need a fourth finger. ``"paper"`` holds the six objects of the paper's Fig. 8
(see :data:`PAPER_OBJECTS`).

More sets serve learned agents; none draws from a test range, and all keep only draws that
pass the robustness bar:

- ``"edge"``: the harder edge of every train range (the side on which the test ranges lie):
  polygons of 8-9 sides, triangles of smallest angle 35-42 deg, ellipses of aspect 1.08-1.12,
  rounded rectangles of corner radius 85-90 %, eggs of width 0.88-0.905. A validation set held
  out inside the train ranges the way the test set is held out beside them.
- ``"beyond"``: a range beyond the test's, between it and the hard set's (13-16 sides,
  20-25 deg, aspect 1.25-1.5, corner radius 50-70 %, egg width 0.76-0.82). A validation set
  on the far side of the test ranges, which no train-labelled model trains on: it shows the
  narrower cages and sharper corners of the test's side, which the train ranges lack.
  Most of its ellipses and rounded rectangles fail the bar (8% and 33% of their draws
  pass), so they are 2% and 8% of its entries.
- ``"wide"``: every draw takes, with equal odds, its family's train range or its beyond
  range, so that a model trained on it meets the test ranges between shapes it has seen, not
  past them (such a model is not validated on ``"beyond"``).
- ``"beyond_near"`` and ``"beyond_far"``: beyond's two halves, the one next to the test ranges
  (13-14 sides, 22.5-25 deg, aspect 1.25-1.375, corner radius 60-70 %, egg width 0.79-0.82)
  and the other (15-16 sides, 20-22.5 deg, aspect 1.375-1.5, corners 50-60 %, egg width
  0.76-0.79).
- ``"wide_proxy"``: wide's stand-in, a training set whose draws take, with equal odds, the
  train range or the beyond_far range. ``"beyond_near"`` lies between its ranges as the test
  ranges lie between wide's, so it validates what wide labels do between their ranges without
  the test set.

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
>>> sampler = ObjectSampler("train", pool_size=1000)
>>> o = sampler.sample(np.random.default_rng(0))
>>> 0.08 <= o.diameter_m <= 0.22 + 1e-9
True
>>> named_object("teapot")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
ValueError: unknown object 'teapot'; valid names: bottle_cap, disc, egg, ..., triangle
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache

import numpy as np

from analytic.checks import check_flag, is_finite_real
from analytic.geometry import as_points
from analytic.shape import MIN_TURN_RAD

from . import shapes

__all__ = [
    "FAMILY_NAMES",
    "OBJECT_SETS",
    "PAPER_OBJECTS",
    "ConvexObject",
    "ObjectSampler",
    "FILTERED_SETS",
    "MIN_TURN_RAD",
    "draw_family",
    "family_range",
    "named_object",
    "tallest_height_m",
    "valid_object_names",
]

SIZE_RANGE_M = (0.08, 0.22)  # (metres) diameter of the default (train, test) families
HARD_SIZE_RANGE_M = (0.05, 0.25)  # (metres) diameter of the hard set's families
STICK_LENGTH_M = (0.08, 0.25)  # (metres)
STICK_WIDTH_M = (0.01, 0.025)  # (metres)
PRISM_HEIGHT_RANGE_M = (0.01, 0.08)  # (metres) prism height of the random families

#: The five default families and their draw weights, shared by every filtered set.
_DEFAULT_FAMILIES = ("polygon", "triangle", "ellipse", "rounded_rect", "egg")
_DEFAULT_WEIGHTS = (0.3, 0.2, 0.15, 0.15, 0.2)
#: Sets whose catalogue keeps only objects that can be caged in practice (see
#: :mod:`cage_env.catalogue`); "hard" keeps only those that cannot. Each draws the five
#: default families with the default weights, from its own parameter ranges.
FILTERED_SETS = (
    "train",
    "test",
    "wide",
    "edge",
    "beyond",
    "beyond_near",
    "beyond_far",
    "wide_proxy",
)
OBJECT_SETS: dict[str, tuple[str, ...]] = {
    "train": _DEFAULT_FAMILIES,
    "test": _DEFAULT_FAMILIES,
    "hard": ("stick", "ellipse", "rounded_rect", "triangle"),
    "paper": ("mouse", "bottle_cap", "plate", "tape", "tape_box", "paper_box"),
    **{st: _DEFAULT_FAMILIES for st in FILTERED_SETS[2:]},
}
_FAMILY_WEIGHTS = {
    "hard": (0.25, 0.25, 0.25, 0.25),
    **{st: _DEFAULT_WEIGHTS for st in FILTERED_SETS},
}
#: Every set drawn from parameter ranges (all but "paper"), train first.
_SPLITS = tuple(st for st in OBJECT_SETS if st != "paper")
#: Splits whose entry in ``_RANGES`` is a tuple of ranges, one of which each draw picks
#: uniformly.
_UNION_SPLITS = ("wide", "wide_proxy")


# MIN_TURN_RAD (radians, analytic.shape's): the smallest exterior turn a ConvexObject vertex
# may make; an outline is accepted only if it is strictly convex within it. Smaller turns are
# collinear for every purpose (the evaluator merges such vertices away); the shipped objects
# all turn by at least 3 degrees (0.052 rad) at every vertex.


def _convexity_problem(poly: np.ndarray) -> str | None:
    """Why the CCW polygon ``poly (N, 2)`` (positive area) is not strictly convex in its given
    order, or None when it is."""
    span = float(np.ptp(poly, axis=0).max())
    edges = np.linalg.norm(np.roll(poly, -1, axis=0) - poly, axis=1)
    if np.any(edges <= 1e-12 * span):
        i = int(np.flatnonzero(edges <= 1e-12 * span)[0])
        return f"vertices {i} and {(i + 1) % len(poly)} coincide"
    turns = shapes.turn_angles(poly)
    bad = np.flatnonzero(~(turns > MIN_TURN_RAD) | ~(turns < np.pi))
    if bad.size:
        i = int(bad[0])
        if abs(turns[i]) >= np.pi:
            kind = "turns back along its edge"
        elif turns[i] < 0:
            kind = "turns right (a reflex vertex: the outline has a notch)"
        else:
            kind = "is collinear with its neighbours"
        return f"vertex {i} {kind} (exterior turn {turns[i]:.3g} rad)"
    winding = float(turns.sum()) / (2 * np.pi)
    if abs(winding - 1.0) > 1e-6:
        return f"the outline winds {winding:.3g} times round its centre (self-intersecting)"
    return None


def _drop_flat_vertices(poly: np.ndarray) -> np.ndarray:
    """The convex CCW polygon ``poly`` less its vertices that turn by at most
    :data:`MIN_TURN_RAD` (one at a time, recomputing the turns)."""
    while len(poly) > 3:
        turns = shapes.turn_angles(poly)
        flat = np.flatnonzero(~(turns > MIN_TURN_RAD))
        if not flat.size:
            break
        poly = np.delete(poly, int(flat[0]), axis=0)
    return poly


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

    Raises
    ------
    ValueError
        For a polygon that is not a finite ``(N >= 3, 2)`` array, or not *strictly* convex
        and counter-clockwise in the given order: every vertex must turn left by more than
        :data:`MIN_TURN_RAD` (1e-9 rad; so collinear and repeated vertices are refused, as are
        reflex ones) and the outline must wind once (exterior turns summing to 2 pi). The
        renderer draws the outline as given while the evaluator scores its convex hull, so a
        non-convex outline would make the reward contradict the image; use
        :meth:`from_polygon` to take the hull of any points. Every shipped object turns by at
        least 3 degrees at each vertex. Also for a ``height_m`` that is not a finite number
        > 0, ``params`` that are not ``(str, finite number)`` pairs, a ``name`` or ``family``
        that is not a non-empty str, and a ``cageable`` that is not True or False.
    """

    name: str
    family: str
    polygon: np.ndarray = field(repr=False)
    height_m: float
    params: tuple = ()
    cageable: bool = True

    def __post_init__(self) -> None:
        try:
            poly = np.array(self.polygon, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(
                f"polygon must be a finite (N >= 3, 2) array of numbers, got {self.polygon!r}"
            ) from None
        if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3 or not np.all(np.isfinite(poly)):
            raise ValueError(f"polygon must be a finite (N >= 3, 2) array, got {poly.shape}")
        area = shapes.polygon_area(poly)
        if not area > 0:
            raise ValueError(
                f"polygon must be counter-clockwise with positive area, got signed area "
                f"{area:.3g} m^2 (clockwise or degenerate); ConvexObject.from_polygon(points) "
                f"takes the convex hull of any points"
            )
        problem = _convexity_problem(poly)
        if problem is not None:
            raise ValueError(
                f"polygon must be strictly convex and counter-clockwise in the given order "
                f"(every vertex turning left by more than {MIN_TURN_RAD:g} rad): {problem}; "
                f"ConvexObject.from_polygon(points) takes the convex hull of any points"
            )
        if not is_finite_real(self.height_m) or not self.height_m > 0:
            raise ValueError(
                f"height_m must be a finite number of metres > 0, got {self.height_m!r}"
            )
        try:
            params = tuple(tuple(p) for p in self.params)
        except TypeError:
            params = None
        if params is None or not all(
            len(p) == 2 and isinstance(p[0], str) and is_finite_real(p[1]) for p in params
        ):
            raise ValueError(
                f"params must be a tuple of (name, value) pairs, each a str and a finite "
                f"number, got {self.params!r}"
            )
        for name in ("name", "family"):  # they label tables and the catalogue's cache keys
            if not (isinstance(getattr(self, name), str) and getattr(self, name)):
                raise ValueError(f"{name} must be a non-empty str, got {getattr(self, name)!r}")
        check_flag("cageable", self.cageable)  # "no" was truthy
        poly.setflags(write=False)
        object.__setattr__(self, "polygon", poly)
        object.__setattr__(self, "height_m", float(self.height_m))
        object.__setattr__(self, "cageable", bool(self.cageable))
        object.__setattr__(self, "params", params)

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
        """A custom object from any ``(N, 2)`` points: their convex hull, re-centred, less any
        hull vertex that turns by at most :data:`MIN_TURN_RAD` (nearly collinear), so that the
        outline is strictly convex as the constructor requires."""
        from scipy.spatial import ConvexHull

        # a dict was float()'s TypeError, complex vertices lost their imaginary part
        pts = as_points(vertices, "object vertices")
        try:
            hull = pts[ConvexHull(pts).vertices]
        except Exception as err:  # qhull: degenerate (collinear) input
            raise ValueError(f"object vertices span no area: {err}") from None
        hull = shapes.centred_ccw(hull)
        kept = _drop_flat_vertices(hull)
        if len(kept) < len(hull):  # re-centred only then: the outline stays as it was otherwise
            hull = shapes.centred_ccw(kept)
        if _convexity_problem(hull) is not None:  # three points, one of them (nearly) flat
            raise ValueError("object vertices span (nearly) no area: their hull is a sliver")
        return cls(name, "custom", hull, height_m, (), not shapes.is_parallelogram(hull))


# ---------------------------------------------------------------------------- families
# Parameter ranges per split. Train and test are disjoint in every family (side counts, angles,
# aspect ratios, corner radii, widths); "hard" holds the ranges that three 5 mm fingers cannot
# cage robustly at 1 mm (see cage_env/README.md for the measured numbers).
#
# More sets, for learned agents, none drawing from a test range:
# - "edge": the harder edge of every train range (the side the test ranges lie on), a
#   validation set held out the way the test set is, inside the train ranges;
# - "beyond": a range beyond the test's (between it and the hard set's), a validation set that
#   no train-labelled model trains on, on the far side of the test ranges: it sees the
#   narrower cages and sharper corners that the train ranges lack;
# - "wide": a training set whose draws pick, uniformly, the train range or the beyond range,
#   so that the test ranges lie inside it (a model trained on it is not validated on beyond).
_RANGES = {
    "polygon": {"train": (4, 9), "test": (10, 12), "edge": (8, 9), "beyond": (13, 16)},
    "triangle": {  # smallest angle, degrees
        "train": (35.0, 60.0),
        "test": (25.0, 35.0),
        "hard": (8.0, 20.0),
        "edge": (35.0, 42.0),
        "beyond": (20.0, 25.0),
    },
    "ellipse": {  # aspect
        "train": (1.0, 1.12),
        "test": (1.12, 1.25),
        "hard": (1.5, 3.0),
        "edge": (1.08, 1.12),
        "beyond": (1.25, 1.5),
    },
    "rounded_rect": {  # (aspect range, corner radius as a fraction of the half short side)
        "train": ((1.0, 1.06), (0.85, 1.0)),
        "test": ((1.0, 1.06), (0.7, 0.85)),
        "hard": ((1.3, 2.5), (0.15, 0.5)),
        "edge": ((1.0, 1.06), (0.85, 0.9)),
        "beyond": ((1.0, 1.06), (0.5, 0.7)),
    },
    "egg": {  # width / length
        "train": (0.88, 0.96),
        "test": (0.82, 0.88),
        "edge": (0.88, 0.905),
        "beyond": (0.76, 0.82),
    },
}
# The wide set's stand-in, for judging wide labels without the test set: "beyond" split in
# two halves. "beyond_near" (next to the test ranges) is a validation set; "wide_proxy" draws
# the train range or "beyond_far" (the half away from the test ranges), so beyond_near lies
# between its ranges as the test ranges lie between wide's.
_BEYOND_SPLIT = {
    "polygon": 14,
    "triangle": 22.5,
    "ellipse": 1.375,
    "rounded_rect": 0.6,
    "egg": 0.79,
}
for _fam, _r in _RANGES.items():
    _r["wide"] = (_r["train"], _r["beyond"])
    _cut = _BEYOND_SPLIT[_fam]
    if _fam == "polygon":  # side counts: 13-14 near the test's 10-12, 15-16 far
        _r["beyond_near"], _r["beyond_far"] = (13, _cut), (_cut + 1, 16)
    elif _fam == "rounded_rect":  # corner radius falls away from the test's 70-85 %
        (_asp, (_lo, _hi)) = _r["beyond"]
        _r["beyond_near"], _r["beyond_far"] = (_asp, (_cut, _hi)), (_asp, (_lo, _cut))
    else:
        _lo, _hi = _r["beyond"]
        _near_high = _fam in ("triangle", "egg")  # angle, width: the test's side is higher
        _r["beyond_near"] = (_cut, _hi) if _near_high else (_lo, _cut)
        _r["beyond_far"] = (_lo, _cut) if _near_high else (_cut, _hi)
    _r["wide_proxy"] = (_r["train"], _r["beyond_far"])


def family_range(family: str, split: str, rng: np.random.Generator | None = None):
    """The parameter range that a draw of ``family`` in ``split`` uses (see ``_RANGES``); for
    a union split ("wide", "wide_proxy") one of its ranges, picked uniformly by ``rng``.

    >>> family_range("ellipse", "test")
    (1.12, 1.25)
    >>> family_range("egg", "wide", np.random.default_rng(0)) in [(0.88, 0.96), (0.76, 0.82)]
    True
    """
    if family not in _RANGES or split not in _RANGES[family]:
        have = {f: sorted(r) for f, r in _RANGES.items()}
        raise ValueError(f"no {split!r} range for family {family!r}; ranges: {have}")
    entry = _RANGES[family][split]
    if split in _UNION_SPLITS:
        if rng is None:
            raise ValueError(f"the {split!r} ranges are a union: picking one needs an rng")
        entry = entry[int(rng.integers(len(entry)))]
    return entry


def _uniform(rng, lo_hi):
    return float(rng.uniform(*lo_hi))


def _size(rng, split):
    return _uniform(rng, HARD_SIZE_RANGE_M if split == "hard" else SIZE_RANGE_M)


def _polygon(rng, split):
    lo, hi = family_range("polygon", split, rng)
    while True:
        n = int(rng.integers(lo, hi + 1))
        d = _size(rng, split)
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
    lo, hi = np.deg2rad(family_range("triangle", split, rng))
    a_min = _uniform(rng, (lo, hi))
    rest = np.pi - a_min
    b = _uniform(rng, (a_min, rest - a_min))  # both other angles >= a_min
    angles = rng.permutation(np.array([a_min, b, rest - b]))
    d = _size(rng, split)
    return (
        "triangle",
        shapes.triangle_from_angles(angles, d),
        (("min_angle_rad", a_min), ("diameter_m", d)),
    )


def _ellipse(rng, split):
    lo, hi = family_range("ellipse", split, rng)
    discs = lo == 1.0  # the train range (also wide's copy of it): a quarter are discs
    aspect = 1.0 if (discs and rng.random() < 0.25) else _uniform(rng, (lo, hi))
    d = _size(rng, split)
    name = "disc" if aspect == 1.0 else "ellipse"
    return name, shapes.ellipse(0.5 * d, 0.5 * d / aspect), (("aspect", aspect), ("diameter_m", d))


def _rounded_rect(rng, split):
    aspect_range, frac_range = family_range("rounded_rect", split, rng)
    frac = _uniform(rng, frac_range)
    aspect = _uniform(rng, aspect_range)
    poly = shapes.rounded_rectangle(aspect, 1.0, frac * 0.5)
    d = _size(rng, split)
    return (
        "rounded_rect",
        poly * (d / shapes.diameter(poly)),
        (("corner_fraction", frac), ("aspect", aspect), ("diameter_m", d)),
    )


def _egg(rng, split):
    ratio = _uniform(rng, family_range("egg", split, rng))
    d = _size(rng, split)
    poly = shapes.egg(d, ratio * d, taper=0.15)
    return "egg", poly * (d / shapes.diameter(poly)), (("width_ratio", ratio), ("diameter_m", d))


def _stick(rng, split):
    length, width = _uniform(rng, STICK_LENGTH_M), _uniform(rng, STICK_WIDTH_M)
    return "stick", shapes.stadium(length, width), (("length_m", length), ("width_m", width))


_FAMILIES = {
    "polygon": _polygon,
    "triangle": _triangle,
    "ellipse": _ellipse,
    "rounded_rect": _rounded_rect,
    "egg": _egg,
    "stick": _stick,
}


FAMILY_NAMES: tuple[str, ...] = tuple(_FAMILIES)


def draw_family(family: str, split: str, rng: np.random.Generator) -> ConvexObject:
    """One random object of ``family`` from the ``split`` (see :data:`OBJECT_SETS`)
    parameter ranges (no robustness filter: see :class:`ObjectSampler`)."""
    if family not in _FAMILIES:
        raise ValueError(f"unknown family {family!r}; valid: {', '.join(sorted(_FAMILIES))}")
    if split not in _SPLITS:
        raise ValueError(f"split must be one of {_SPLITS}, got {split!r}")
    if family not in OBJECT_SETS[split]:
        raise ValueError(
            f"family {family!r} is not in the {split!r} set "
            f"(which has {', '.join(OBJECT_SETS[split])})"
        )
    name, poly, params = _FAMILIES[family](rng, split)
    height = _uniform(rng, PRISM_HEIGHT_RANGE_M)
    return ConvexObject(name, family, poly, height, params, True)


# ---------------------------------------------------------------------------- named objects
def _chamfered_box(w, h, c):
    x, y = 0.5 * w, 0.5 * h
    return shapes.centred_ccw(
        np.array(
            [
                [x, -y + c],
                [x, y - c],
                [x - c, y],
                [-x + c, y],
                [-x, y - c],
                [-x, -y + c],
                [-x + c, -y],
                [x - c, -y],
            ]
        )
    )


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
    "rectangle": (
        shapes.centred_ccw(np.array([[0, 0], [0.12, 0], [0.12, 0.06], [0, 0.06]])),
        0.03,
        False,
    ),
    "parallelogram": (
        shapes.centred_ccw(np.array([[0, 0], [0.1, 0], [0.13, 0.06], [0.03, 0.06]])),
        0.03,
        False,
    ),
}


@cache
def _named_fixed(name: str) -> ConvexObject:
    if name in PAPER_OBJECTS:
        poly, h = _paper_objects()[name]
        return ConvexObject(name, "paper", poly, h, (), True)
    poly, h, cageable = _REFERENCE[name]
    return ConvexObject(name, "reference", poly, h, (), cageable)


def tallest_height_m(object_set: str) -> float:
    """The greatest prism height (metres) an object of ``object_set`` can have: the top of
    :data:`PRISM_HEIGHT_RANGE_M` (8 cm) for the random sets, the tallest paper object (6 cm)
    for ``"paper"``. (Named reference shapes are 3 cm tall.)

    >>> tallest_height_m("train"), tallest_height_m("paper")
    (0.08, 0.06)
    """
    if object_set not in OBJECT_SETS:
        raise ValueError(f"object_set must be one of {sorted(OBJECT_SETS)}, got {object_set!r}")
    if object_set == "paper":
        return max(h for _, h in _paper_objects().values())
    return PRISM_HEIGHT_RANGE_M[1]


def valid_object_names() -> list[str]:
    """Every name accepted by :func:`named_object` (and the env's ``options["object"]``):
    the paper objects, the reference shapes and the random family names."""
    return sorted(set(PAPER_OBJECTS) | set(_REFERENCE) | set(_FAMILIES))


def named_object(
    name: str, rng: np.random.Generator | None = None, split: str = "train"
) -> ConvexObject:
    """The object called ``name``. A family name draws a random member (needs ``rng``) from
    the ``split`` ranges, or from the first split that has the family (the stick is only in
    ``"hard"``); such a draw is not filtered by robustness."""
    if not isinstance(name, str) or name not in valid_object_names():
        raise ValueError(f"unknown object {name!r}; valid names: {', '.join(valid_object_names())}")
    if name in PAPER_OBJECTS or name in _REFERENCE:
        return _named_fixed(name)
    if rng is None:
        raise ValueError(f"drawing a random {name!r} needs an rng")
    if split not in _SPLITS or name not in OBJECT_SETS[split]:
        split = next(sp for sp in _SPLITS if name in OBJECT_SETS[sp])
    return draw_family(name, split, rng)


# ---------------------------------------------------------------------------- sampler
class ObjectSampler:
    """Draws the episode's object from an object set.

    Parameters
    ----------
    object_set : str
        One of :data:`OBJECT_SETS`: ``"train"``, ``"test"``, ``"hard"``, ``"paper"``, ``"wide"``,
        ``"edge"``, ``"beyond"``, ``"beyond_near"``, ``"beyond_far"``, ``"wide_proxy"``.
        Every set but ``"hard"`` and ``"paper"`` keeps only draws that
        can be caged in practice: a draw whose achievable robustness
        (:mod:`cage_env.catalogue`, 5 mm fingers, 1 mm error) is below 0.9 is replaced by the
        next draw of the same stream.
        ``"hard"`` keeps only the draws of its families that fall below 0.9.
    pool_size : int or None
        ``None``: a fresh random shape every episode (each draw then runs the robust
        planner, 0.05-1.5 s). An int ``K``: the set is a fixed catalogue of
        ``K`` shapes (entry ``i`` is the first accepted draw of
        ``default_rng([pool_seed, set, i])``, so the catalogue does not depend on the episode
        seeds) and an episode picks one uniformly. Ignored for ``"paper"`` (six objects).
    pool_seed : int
        Seed of the catalogue.
    """

    _SET_IDS = {
        "train": 0,
        "test": 1,
        "hard": 2,
        "wide": 3,
        "edge": 4,
        "beyond": 5,
        "beyond_near": 6,
        "beyond_far": 7,
        "wide_proxy": 8,
    }
    MAX_DRAWS = 200  # per catalogue entry, before giving up (never reached by the defaults)

    def __init__(
        self, object_set: str = "train", pool_size: int | None = None, pool_seed: int = 0
    ) -> None:
        if object_set not in OBJECT_SETS:
            raise ValueError(f"object_set must be one of {sorted(OBJECT_SETS)}, got {object_set!r}")
        if pool_size is not None and (
            isinstance(pool_size, bool) or int(pool_size) != pool_size or pool_size < 1
        ):
            raise ValueError(f"pool_size must be None or a positive int, got {pool_size!r}")
        self.object_set = object_set
        self.pool_size = None if pool_size is None else int(pool_size)
        self.pool_seed = int(pool_seed)
        self._pool: dict[int, ConvexObject] = {}
        #: every draw of a filtered set: (family, achievable robustness, accepted)
        self.draws: list[tuple[str, float, bool]] = []

    def _draw(self, rng: np.random.Generator) -> ConvexObject:
        fams = OBJECT_SETS[self.object_set]
        fam = fams[int(rng.choice(len(fams), p=_FAMILY_WEIGHTS[self.object_set]))]
        return draw_family(fam, self.object_set, rng)

    def _fresh(self, rng: np.random.Generator, persist: bool = False) -> ConvexObject:
        """The first draw of ``rng`` that the set accepts (``persist``: keep its robustness
        values in the on-disk cache, for catalogue entries that later processes rebuild)."""
        from .catalogue import ROBUSTNESS_BAR, achievable_robustness

        want_robust = self.object_set in FILTERED_SETS
        for _ in range(self.MAX_DRAWS):
            obj = self._draw(rng)
            r = achievable_robustness(obj.polygon, persist=persist)
            self.draws.append((obj.family, r, r >= ROBUSTNESS_BAR))
            if (r >= ROBUSTNESS_BAR) == want_robust:
                return obj
        raise RuntimeError(
            f"no draw of the {self.object_set!r} set met its robustness bar "
            f"({ROBUSTNESS_BAR}) in {self.MAX_DRAWS} tries"
        )

    def pool_entry(self, i: int) -> ConvexObject:
        """Catalogue entry ``i`` (memoised)."""
        obj = self._pool.get(i)
        if obj is None:
            set_id = self._SET_IDS[self.object_set]
            obj = self._fresh(np.random.default_rng([self.pool_seed, set_id, int(i)]), persist=True)
            obj = ConvexObject(
                f"{obj.name}#{i}", obj.family, obj.polygon, obj.height_m, obj.params, obj.cageable
            )
            self._pool[i] = obj
        return obj

    def sample(self, rng: np.random.Generator) -> ConvexObject:
        if self.object_set == "paper":
            return named_object(PAPER_OBJECTS[int(rng.integers(len(PAPER_OBJECTS)))])
        if self.pool_size is None:
            return self._fresh(rng)
        return self.pool_entry(int(rng.integers(self.pool_size)))
