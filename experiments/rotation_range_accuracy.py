"""How accurate the evaluator's ``rotation_range`` and ``escape_angle`` are, and why: each
end against independent depths, at object sizes from 0.1 mm up.

Run: ``python -m experiments.rotation_range_accuracy`` (writes
``results/rotation_range_accuracy.md``; ``--smoke`` for a few cases in ``runs/smoke``).

The maths. The evaluator follows the hole as the object turns by ``phi``, both ways.

- It *closes* when the fingers' triangle fits inside the turned object. The test for that is
  the fit depth

      G(phi) = max_s min_k (h_k + u_k(phi) . s - max_i u_k(phi) . f_i),

  ``u_k(phi)`` the object's ``k``-th outward edge normal turned by ``phi`` and ``h_k`` its
  offset (the object ``{x : n_k . x <= h_k}``, dilated by the finger radius, in its own
  frame), ``f_i`` the fingers: how deep the triangle can sit inside the turned object. A
  finite end of ``rotation_range`` is the first ``phi`` at which ``G >= FIT_TOL`` (1e-9 m).
- It *opens* when a pair of C-obstacles stops overlapping: ``R(-phi)(f_i - f_j)`` leaves the
  difference body ``D = A + (-A)``. The pair depth ``P(phi)`` is the least over the three
  pairs of how deep that point lies inside ``D``; a finite end of ``escape_angle`` is the
  first ``phi`` at which ``P <= PAIR_TOL`` (2e-9 m), the hole not closed before.

Exactly, the events happen where ``G`` reaches 0 and ``P`` reaches 0, so an end moves (a
closing later, an opening earlier) by the ``delta`` that takes the depth from 0 to its
tolerance: to first order ``tol / |depth'|`` where it crosses at a slope, and
``sqrt(2 tol / |depth''|)`` where it touches; where the depth curves, the true ``delta``
is smaller than the first-order one (down to 0.13 of it in the committed table). Both depths
scale with the object, so in units of ``sqrt(FIT_TOL / d)`` (``d`` the object's diameter)
the first-order shift of a closing is ``sqrt(FIT_TOL / d) / (|G'| / d)``: small where the
hole closes at a speed ``|G'| / d`` of order 0.1, and larger, without a bound, as the hole
closes more slowly. Fingers clear of the object leave a hole that closes fast; fingers on
the outline leave one that never gets much larger than the tolerance, and there
``|G'| / d`` can be 1e-4 (the first-order shift is then 10 units at 1 mm; the measured
ones, with the curvature, reach 3.8 at 0.1-1.2 mm).

:func:`fit_depth` computes ``G`` by its dual, every triple of edge normals tried, and
:func:`pair_depth` computes ``P`` from ``D``'s support function, both written from the
formulas above without the evaluator's kernel (which follows one optimal triple, and
solves each pair's leaving angle in closed form). The table compares every finite end at
small sizes with the same end at 100 times the drawn size, whose own shift is 1/20,000 (or
1/3,333) of the small size's where the depth crosses at a slope (the shift then goes as
``1 / d``; as ``1 / sqrt(d)`` where it touches, 1/141 or 1/58); with the first-order
prediction ``tol / |depth'|`` (by central differences); and with the root at which the
depth reaches its tolerance (:func:`event_root`).
"""

from __future__ import annotations

import argparse
import itertools
import math
from typing import NamedTuple

import numpy as np
from scipy.optimize import brentq

from analytic import FIT_TOL, PAIR_TOL, ConvexShape, evaluate
from analytic.checks import positive_int, seed_int
from analytic.files import out_folder
from experiments import write_lines

#: Object sizes compared (factors on the drawn 2-25 cm objects; 5e-3 is about 0.1-1.2 mm).
SMALL_SCALES = (5e-3, 3e-2)
#: The reference: the same case 100 times larger (its ends' shifts 1e-4 of the small ones').
REFERENCE_SCALE = 100.0
#: The placements drawn: fingers on the outline, or clear of it by up to 0.5% or 10% of
#: the object's sqrt(area).
KINDS = {"contact": 0.0, "clear, near": 0.005, "clear": 0.1}
#: Central-difference step of the depths' slopes (radians).
SLOPE_STEP = 1e-6


class Event(NamedTuple):
    """One of the two events the evaluator follows the hole to."""

    field: str  # the CageEvaluation field whose ends it gives
    tol: float  # metres: its tolerance
    direction: float  # +1: the tolerance moves its end later; -1: earlier


#: The hole's closing (the fit depth reaches FIT_TOL) and its opening (a pair's depth in D
#: falls to PAIR_TOL).
EVENTS = {
    "closing": Event("rotation_range", FIT_TOL, 1.0),
    "opening": Event("escape_angle", PAIR_TOL, -1.0),
}


def checked(vertices, fingers, phi: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``vertices`` ``(M, 2)`` and ``fingers`` ``(3, 2)`` as float arrays, and the vertices'
    outward unit edge normals ``(M, 2)``, in angular order; ``ValueError`` for other shapes,
    values that are not finite, or a polygon that is not strictly convex and CCW (as
    :attr:`~analytic.ConvexShape.eval_vertices` is)."""
    V = np.asarray(vertices, dtype=float)
    F = np.asarray(fingers, dtype=float)
    if V.ndim != 2 or V.shape[1] != 2 or len(V) < 3 or F.shape != (3, 2):
        raise ValueError(
            f"vertices must be (M >= 3, 2) and fingers (3, 2), got {V.shape} and {F.shape}"
        )
    if not (np.all(np.isfinite(V)) and np.all(np.isfinite(F)) and math.isfinite(phi)):
        raise ValueError(f"vertices, fingers and phi must be finite, got phi={phi!r}")
    e = np.roll(V, -1, axis=0) - V
    cross = e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1)
    if not np.all(cross > 0.0):
        raise ValueError("vertices must be a strictly convex polygon in counter-clockwise order")
    return V, F, np.c_[e[:, 1], -e[:, 0]] / np.linalg.norm(e, axis=1)[:, None]


def fit_depth(vertices, fingers, phi: float) -> float:
    """``G(phi)`` of the module docstring: the deepest the three fingers' triangle can sit
    inside the object turned by ``phi`` about its frame's origin (metres; negative when it
    does not fit).

    ``vertices``: ``(M, 2)`` the object (dilated by the finger radius), convex, CCW, metres;
    ``fingers``: ``(3, 2)`` in the same frame, metres; ``phi``: radians, counter-clockwise.

    By linear-programming duality ``G`` is the least, over the triples of edge normals that
    positively span the plane, of ``sum lam_k c_k`` (``lam`` the triple's weights with
    ``sum lam_k n_k = 0`` and ``sum lam = 1``, ``c_k`` the offsets in the module docstring):
    every triple is tried, ``O(M^3)``, exact to rounding (a solver's feasibility tolerance,
    1e-7 for HiGHS, would be a hundred times ``FIT_TOL``).

    >>> square = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    >>> fit_depth(square, np.zeros((3, 2)), 0.0)  # a point fits 1 deep
    1.0
    >>> fit_depth(square, [[0.0, -1.0], [1.0, 0.0], [-1.0, 0.0]], 0.0)  # on three edges
    0.0
    >>> fit_depth(square, [[-1.5, 0.0], [1.5, 0.0], [0.0, 0.0]], 0.0)  # 3 wide in a 2 wide square
    -0.5
    """
    V, F, n = checked(vertices, fingers, phi)
    h = np.einsum("ij,ij->i", n, V)
    cs, sn = math.cos(phi), math.sin(phi)
    u = n @ np.array([[cs, sn], [-sn, cs]])  # rows R(phi) n_k
    c = h - (u @ F.T).max(axis=1)
    i, j, k = np.array(list(itertools.combinations(range(len(V)), 3))).T

    def cross(a, b):
        return u[a, 0] * u[b, 1] - u[a, 1] * u[b, 0]

    w = np.c_[cross(j, k), cross(k, i), cross(i, j)]  # the weights, unnormalised
    spans = np.all(w >= 0.0, axis=1) & (w.sum(axis=1) > 0.0)
    if not spans.any():
        raise ValueError("the object's edge normals do not positively span the plane")
    w, i, j, k = w[spans], i[spans], j[spans], k[spans]
    return float(np.min((w[:, 0] * c[i] + w[:, 1] * c[j] + w[:, 2] * c[k]) / w.sum(axis=1)))


def pair_depth(vertices, fingers, phi: float) -> float:
    """``P(phi)`` of the module docstring: the least, over the three finger pairs, of how deep
    ``R(-phi)(f_i - f_j)`` lies inside the difference body ``D = A + (-A)`` (metres; negative
    outside), the object ``A`` turned by ``phi``. Same arguments as :func:`fit_depth`.

    ``D``'s edge normals are ``A``'s and their opposites, and its offset along ``n`` is
    ``h_A(n) + h_A(-n)`` (``h_A`` the support function), so the depth of ``x`` is
    ``min_k (h_A(n_k) + h_A(-n_k) - |n_k . x|)``.

    >>> square = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])  # D: 4 wide
    >>> pair_depth(square, [[0.0, 0.0], [1.0, 0.0], [0.0, 1.5]], 0.0)  # 1.5 deep in y
    0.5
    >>> pair_depth(square, [[0.0, 0.0], [0.0, 0.0], [2.0, 0.0]], 0.0)  # on D's edge
    0.0
    >>> round(pair_depth(square, [[0.0, 0.0], [0.0, 0.0], [2.0, 0.0]], np.pi / 4), 9)
    0.585786438
    """
    V, F, n = checked(vertices, fingers, phi)
    support = V @ n.T  # (vertex, normal)
    width = support.max(axis=0) - support.min(axis=0)  # h_A(n) + h_A(-n)
    cs, sn = math.cos(phi), math.sin(phi)
    pairs = F - np.roll(F, -1, axis=0)  # f_i - f_(i+1)
    x = pairs @ np.array([[cs, -sn], [sn, cs]])  # rows R(-phi) (f_i - f_j)
    return float(np.min(width[None, :] - np.abs(x @ n.T)))


class EndShift(NamedTuple):
    """One finite end of a range compared across sizes."""

    event: str  # a key of EVENTS
    kind: str  # a key of KINDS
    scale: float  # the small size's factor (SMALL_SCALES)
    shift_units: float  # (end at the small size - end at the reference) / sqrt(FIT_TOL / d)
    predicted_units: float  # +-tol / |depth'| in the same units (- for an opening); or nan
    root_units: float  # signed turn to where the depth reaches its tolerance (event_root)
    speed: float  # |depth'| / d at the small size, dimensionless


class Case(NamedTuple):
    """A drawn object and placement."""

    shape: ConvexShape  # point fingers
    fingers: np.ndarray  # (3, 2) world frame, metres


def draw_case(rng: np.random.Generator, gap_fraction: float) -> Case | None:
    """A random convex polygon 2-25 cm across (point fingers) and three fingers on three of
    its edges pushed out by up to ``gap_fraction`` of its sqrt(area), or ``None`` where the
    polygon is refused."""
    size = rng.uniform(0.02, 0.25)
    n = int(rng.integers(3, 13))
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    pts = np.c_[np.cos(ang), rng.uniform(0.3, 1.0) * np.sin(ang)] * rng.uniform(0.6, 1, (n, 1))
    pts = pts / np.ptp(pts, axis=0).max() * size + rng.uniform(-0.5, 0.5, 2)
    try:
        shape = ConvexShape(pts)
    except ValueError:
        return None
    v = shape.vertices
    idx = rng.choice(len(v), 3, replace=False)
    e = v[(idx + 1) % len(v)] - v[idx]
    normal = np.c_[e[:, 1], -e[:, 0]] / np.linalg.norm(e, axis=1)[:, None]
    gap = rng.uniform(0, gap_fraction, (3, 1)) * shape.scale
    return Case(shape, v[idx] + rng.uniform(0.05, 0.95, (3, 1)) * e + gap * normal)


def scaled(shape: ConvexShape, factor: float) -> ConvexShape:
    """``shape`` with its vertices and finger radius scaled by ``factor`` about the origin."""
    return ConvexShape(shape.vertices * factor, finger_radius=shape.finger_radius * factor)


def event_gap(event: str, vertices, fingers, phi: float) -> float:
    """How far the turn ``phi`` is from the ``event`` (metres): ``FIT_TOL - G`` for a
    closing, ``P - PAIR_TOL`` for an opening; at or below 0 once it has happened."""
    if event == "closing":
        return FIT_TOL - fit_depth(vertices, fingers, phi)
    if event == "opening":
        return pair_depth(vertices, fingers, phi) - PAIR_TOL
    raise ValueError(f"event must be one of {sorted(EVENTS)}, got {event!r}")


def event_root(event: str, vertices, fingers, sigma: float, start: float, guess: float) -> float:
    """The signed turn (radians) from ``start`` to the nearest turn at which :func:`event_gap`
    is 0, looked for on the side the tolerance moves the ``event`` to: later for a closing
    (the fingers must fit ``FIT_TOL`` deep), earlier for an opening (a pair must stay
    ``PAIR_TOL`` deep). By bisection once a bracket is found (doubling from ``guess``, up to
    0.5 rad); ``nan`` when none is. The turns are ``sigma`` times these angles."""
    if event not in EVENTS or sigma not in (1.0, -1.0):
        raise ValueError(
            f"event must be one of {sorted(EVENTS)} and sigma +-1, got {event!r}, {sigma!r}"
        )
    if not (math.isfinite(start) and start >= 0.0 and math.isfinite(guess) and guess > 0.0):
        raise ValueError(
            f"start must be finite and >= 0, guess finite and > 0, got {start!r}, {guess!r}"
        )
    direction = EVENTS[event].direction

    def gap(delta: float) -> float:
        return event_gap(event, vertices, fingers, sigma * (start + direction * delta))

    g0 = gap(0.0)
    if g0 == 0.0:
        return 0.0
    hi = guess
    while (gap(hi) > 0.0) == (g0 > 0.0):
        hi *= 2.0
        if hi > 0.5 or start + direction * hi < 0.0:
            return math.nan
    return direction * float(brentq(gap, 0.0, hi, xtol=1e-15, rtol=1e-12))


def end_shifts(rng: np.random.Generator, kind: str, cases: int) -> list[EndShift]:
    """The finite ends of both events of ``cases`` drawn translational cages of ``kind`` (a
    key of :data:`KINDS`), at every small size."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {list(KINDS)}, got {kind!r}")
    out = []
    for _ in range(cases):
        drawn = draw_case(rng, KINDS[kind])
        if drawn is None:
            continue
        shape, f = drawn.shape, drawn.fingers
        ref = evaluate(scaled(shape, REFERENCE_SCALE), f * REFERENCE_SCALE)
        if not ref.translational:
            continue
        for scale in SMALL_SCALES:
            small = scaled(shape, scale)
            ev = evaluate(small, f * scale)
            if not ev.translational:
                continue
            unit = math.sqrt(FIT_TOL / small.diameter)
            V, F = small.eval_vertices, f * scale - small.centroid
            for event, (field, tol, direction) in EVENTS.items():
                for side, sigma in ((0, 1.0), (1, -1.0)):
                    a, b = getattr(ref, field)[side], getattr(ev, field)[side]
                    if not (math.isfinite(a) and math.isfinite(b)):
                        continue
                    lo, hi = max(a - SLOPE_STEP, 0.0), a + SLOPE_STEP
                    slope = (
                        event_gap(event, V, F, sigma * lo) - event_gap(event, V, F, sigma * hi)
                    ) / (hi - lo)  # how fast the gap to the event falls, metres per radian
                    predicted = direction * tol / slope / unit if slope > 0 else math.nan
                    guess = tol / slope if slope > 0 else unit
                    root = event_root(event, V, F, sigma, a, guess)
                    out.append(
                        EndShift(
                            event,
                            kind,
                            scale,
                            (b - a) / unit,
                            predicted,
                            root / unit,
                            abs(slope) / small.diameter,
                        )
                    )
    return out


class Summary(NamedTuple):
    """One row of the table: the ends of one event and kind at one size."""

    event: str
    kind: str
    scale: float
    ends: int
    median: float  # |shift| in units of sqrt(FIT_TOL / d)
    p99: float
    largest: float
    over_two: int  # ends that moved by more than 2 units
    ratio_median: float  # shift / first-order prediction, where predicted (nan: not)
    ratio_range: tuple[float, float, float]  # its least, 1st and 99th percentiles
    root_range: tuple[float, float]  # shift / root: its smallest and largest
    speed_median: float  # |depth'| / d
    speed_least: float


def usable(x: float) -> bool:
    """True for a finite, nonzero divisor."""
    return math.isfinite(x) and x != 0.0


def summarise(shifts: list[EndShift]) -> list[Summary]:
    """One :class:`Summary` per (event, kind, scale) present in ``shifts``, in the order of
    :data:`EVENTS`, :data:`KINDS` and :data:`SMALL_SCALES`."""
    rows = []
    for event, kind, scale in itertools.product(EVENTS, KINDS, SMALL_SCALES):
        sel = [s for s in shifts if (s.event, s.kind, s.scale) == (event, kind, scale)]
        if not sel:
            continue
        mag = np.abs([s.shift_units for s in sel])
        ratio = np.array(
            [s.shift_units / s.predicted_units for s in sel if usable(s.predicted_units)]
        )
        roots = np.array([s.shift_units / s.root_units for s in sel if usable(s.root_units)])
        nan2 = (math.nan, math.nan)
        rows.append(
            Summary(
                event,
                kind,
                scale,
                len(sel),
                float(np.median(mag)),
                float(np.quantile(mag, 0.99)),
                float(mag.max()),
                int((mag > 2.0).sum()),
                float(np.median(ratio)) if len(ratio) else math.nan,
                tuple(float(q) for q in np.quantile(ratio, [0.0, 0.01, 0.99]))
                if len(ratio)
                else (math.nan,) * 3,
                (float(roots.min()), float(roots.max())) if len(roots) else nan2,
                float(np.median([s.speed for s in sel])),
                float(min(s.speed for s in sel)),
            )
        )
    return rows


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=positive_int, default=1500, help="placements per kind")
    ap.add_argument("--seed", type=seed_int, default=0, help="the draw's seed")
    ap.add_argument("--smoke", action="store_true", help="20 placements per kind")
    ap.add_argument("--out", type=out_folder, default=None, help="output folder (results/)")
    args = ap.parse_args(argv)
    cases = 20 if args.smoke else args.cases
    rng = np.random.default_rng(args.seed)
    shifts = [s for kind in KINDS for s in end_shifts(rng, kind, cases)]
    command = "python -m experiments.rotation_range_accuracy" + (
        " --smoke" if args.smoke else f" --cases {cases} --seed {args.seed}"
    )
    lines = [
        "# The rotation range's and escape angle's accuracy across object sizes",
        "",
        f"Command: `{command}`",
        "",
        f"Random convex polygons 2-25 cm across, point fingers, {cases} placements per kind; "
        "every finite end of a translational cage's `rotation_range` (the hole's closing) and "
        f"`escape_angle` (its opening) at the small size against the same end at "
        f"{REFERENCE_SCALE:g} times the size. Shifts in units of `sqrt(FIT_TOL / d)` (d: the "
        "small object's diameter). The first-order prediction is `tol / depth'`, the root the "
        "turn past the reference end at which the depth reaches its tolerance (the fit depth G "
        "and FIT_TOL for a closing, the pair depth P and PAIR_TOL for an opening, both computed "
        "independently of the kernel; module docstring); the closing speed is `depth' / d`. "
        "Shifts are signed: the tolerance moves a closing later and an opening earlier; the "
        "magnitudes' columns are of `|shift|`.",
        "",
        "| event | fingers | size factor | ends | median shift | 99th pct | largest "
        "| over 2 units | shift / first-order prediction: median [least, 1st, 99th pct] "
        "| shift / root: range | speed: median, least |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in summarise(shifts):
        lines.append(
            f"| {r.event} | {r.kind} | {r.scale:g} | {r.ends} | {r.median:.3f} | {r.p99:.3f} | "
            f"{r.largest:.3f} | {r.over_two} | {r.ratio_median:.3f} "
            f"[{r.ratio_range[0]:.3f}, {r.ratio_range[1]:.3f}, {r.ratio_range[2]:.3f}] | "
            f"{r.root_range[0]:.6f} to {r.root_range[1]:.6f} | "
            f"{r.speed_median:.2g}, {r.speed_least:.2g} |"
        )
    path = write_lines(args, "rotation_range_accuracy.md", lines)
    print("\n".join(lines))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
