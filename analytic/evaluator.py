"""The caging evaluator: Lemma 1, the complete (rotation-aware) cage test, Exp. (5), and a score.

This is the project's one evaluator: the environment's reward, the planner's objective and the
scoring of every policy call these functions.

Conventions: ``fingers`` is a ``(3, 2)`` array, world frame, metres (``(K, 3, 2)`` for the batch
functions). A finger on the object's boundary (within :data:`CONTACT_TOL`) is a contact and is
allowed; a finger strictly inside makes the placement invalid (``valid=False``), and an invalid
placement is neither a translational nor a complete cage. Degenerate placements (two or three
fingers at one point, fingers on one line, on the object's corners) are evaluated like any
other, with no division by zero in the kernels: two fingers at one point are never a cage (two
overlapping convex C-obstacles enclose no hole), and Exp. (5) is finite (for fingers within
about 1e150 m of the object, where its squared distances still fit a float).

Definitions (docs/design.md section 4):

- **translational cage** (Lemma 1): at the current orientation, the free translations of the
  object that contain the current one form a bounded set.
- **complete cage**: the same with rotation included: the connected component of the free
  configurations in R^2 x S^1 that holds the current configuration is bounded. Decided
  exactly: the hole is followed in both directions of rotation to the first orientation where
  it closes (the three C-obstacles meet) or opens (two stop overlapping), both found in closed
  form, not by sampling orientations.
- **margin**: Exp. (5), the smallest over the three finger pairs of the signed distance from
  ``p_i - p_j`` to the boundary of ``D = A + (-A)``, metres, positive inside. With disc fingers
  of radius ``r`` it is the point-finger value plus ``2 r``, exactly.

Example
-------
>>> import numpy as np
>>> tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]])   # equilateral, 10 cm sides
>>> mids = np.array([[0.05, 0.0], [0.075, 0.0433], [0.025, 0.0433]])
>>> ev = evaluate(tri, mids * 1.0)
>>> ev.valid, ev.translational
(True, True)
>>> round(ev.margin, 4)   # 5 cm from the centre of D towards a vertex 10 cm away
0.0433
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from . import _kernels as K
from ._raw import ESCAPE_ANGLE, ROTATION_RANGE, Col, Mode, run_counts, run_kernel, run_race
from .checks import as_fingers, check_flag
from .margin import complete_breaking_margin
from .shape import ConvexShape, check_shape

__all__ = [
    "CONTACT_TOL",
    "FIT_TOL",
    "PAIR_TOL",
    "CageEvaluation",
    "CageEvaluationBatch",
    "LARGE_SHAPE_VERTICES",
    "as_fingers",
    "breaking_margin",
    "complete_cage",
    "evaluate",
    "evaluate_batch",
    "translational_batch",
    "translational_cage",
    "warn_if_large_shape",
]

CONTACT_TOL = K.CONTACT_TOL
#: (metres) A hole counts as closed once the fingers' triangle fits this deep inside the turned
#: object; each finite end of ``rotation_range`` is where that first happens, so it lies past
#: the exact end, by ``FIT_TOL / G'`` to first order (``G`` the fit depth, docs/design.md
#: section 10).
FIT_TOL = K.FIT_TOL
#: (metres) Two C-obstacles overlap while their pair lies this deep inside the difference body;
#: each finite end of ``escape_angle`` is where a pair first comes this close to its edge, so
#: it lies before the exact end, by ``PAIR_TOL / |P'|`` to first order (``P`` the pair depth).
PAIR_TOL = K.PAIR_TOL


@dataclass(frozen=True)
class CageEvaluation:
    """Verdict on one placement of three fingers.

    Attributes
    ----------
    valid : bool
        False when a finger penetrates the object (``reason`` says which and how deep).
    reason : str
        Empty when valid.
    penetration : float
        Deepest finger penetration, metres (0 when valid).
    translational : bool
        Lemma 1 at the current orientation.
    complete : bool
        Caged with rotation included. Implies ``translational``.
    margin : float
        Exp. (5), signed, metres.
    rotation_range : tuple[float, float]
        Radians the object can turn (counter-clockwise, clockwise) inside the cage before the
        hole closes; ``inf`` on a side where it never closes (the hole opens first, or it
        persists through a full turn). ``nan`` when not a translational cage. A finite end
        is the first turn at which the fingers fit ``FIT_TOL`` deep into the object, so it
        lies past the tolerance-free end, by ``FIT_TOL / G'`` to first order, ``G'`` the rate
        (metres per radian) at which the fit depth grows there (docs/design.md section 10).
    escape_angle : tuple[float, float]
        Radians of turning (ccw, cw) at which the hole opens and the object escapes; ``inf``
        where the hole closes first or never opens; ``nan`` when not a translational cage. A
        finite end is the first turn at which a pair lies only ``PAIR_TOL`` inside ``D``, so
        it lies before the tolerance-free end, by ``PAIR_TOL / |P'|`` to first order (``P``
        that depth).
    score : float
        A shaped, unit-free value (``l = sqrt(object area)``, finger radius excluded):

        - invalid: ``-1 - penetration / l``;
        - valid, not a translational cage: ``0.5 exp(-gap / l)`` in [0, 0.5] (0 only once
          ``gap`` exceeds about 745 ``l``, where the exponential underflows), with
          ``gap = max(0, -margin) + distance from the object's centroid to the fingers'
          triangle``;
        - translational cage only: ``0.5 + 0.49 q`` in [0.5, 0.99], where
          ``q = (e_ccw + e_cw) / (2 pi)`` and ``e`` is the escape angle on each side, capped at
          pi (pi on a side that closes);
        - complete cage: ``1 + margin / l`` (> 1).
    complete_margin : float or None
        The paper's actual breaking margin: how far one finger can be moved (not into the
        object) before the complete cage breaks, the smallest over the fingers, metres;
        0 when not a complete cage. Computed only with ``evaluate(..., complete_margin=True)``.
    """

    valid: bool
    reason: str
    penetration: float
    translational: bool
    complete: bool
    margin: float
    rotation_range: tuple[float, float]
    escape_angle: tuple[float, float]
    score: float
    complete_margin: float | None = None


@dataclass(frozen=True)
class CageEvaluationBatch:
    """The fields of :class:`CageEvaluation` for K placements, as arrays of shape ``(K,)``
    (``rotation_range`` and ``escape_angle``: ``(K, 2)``, columns ccw, cw)."""

    valid: np.ndarray
    penetration: np.ndarray
    translational: np.ndarray
    complete: np.ndarray
    margin: np.ndarray
    rotation_range: np.ndarray
    escape_angle: np.ndarray
    score: np.ndarray

    def __len__(self) -> int:
        return len(self.valid)

    def __getitem__(self, k: int) -> CageEvaluation:
        """The k-th placement's :class:`CageEvaluation` (``reason`` summarised)."""
        pen = float(self.penetration[k])
        return CageEvaluation(
            valid=bool(self.valid[k]),
            reason="" if self.valid[k] else f"a finger penetrates the object by {pen:.3g} m",
            penetration=pen,
            translational=bool(self.translational[k]),
            complete=bool(self.complete[k]),
            margin=float(self.margin[k]),
            rotation_range=(float(self.rotation_range[k, 0]), float(self.rotation_range[k, 1])),
            escape_angle=(float(self.escape_angle[k, 0]), float(self.escape_angle[k, 1])),
            score=float(self.score[k]),
        )


#: Objects with more hull vertices than this make :func:`evaluate` and :func:`evaluate_batch`
#: warn: their cost grows with the vertex count (about 1-4 s per placement at 2000 vertices).
LARGE_SHAPE_VERTICES = 2000


def warn_if_large_shape(shape: ConvexShape, stacklevel: int = 3) -> None:
    """A ``UserWarning`` when ``shape`` has over :data:`LARGE_SHAPE_VERTICES` vertices: the
    cage tests will be slow, and an outline that fine is rarely needed.

    >>> import numpy as np
    >>> t = np.linspace(0, 2 * np.pi, 2001, endpoint=False)
    >>> import warnings
    >>> with warnings.catch_warnings(record=True) as w:
    ...     warnings.simplefilter("always")
    ...     warn_if_large_shape(ConvexShape(0.05 * np.c_[np.cos(t), np.sin(t)]))
    >>> "2001 vertices" in str(w[0].message)
    True
    """
    n = shape.n_vertices
    if n > LARGE_SHAPE_VERTICES:
        warnings.warn(
            f"evaluating a cage on an object with {n} vertices will be slow (the cage tests "
            f"grow with the vertex count: 1-4 s per placement at {LARGE_SHAPE_VERTICES}); "
            "subsample the outline first, e.g. ConvexShape(vertices[::k]) keeps every k-th "
            "vertex (inscribed, so the outline moves inward by at most the sagitta of the "
            "dropped arcs)",
            UserWarning,
            stacklevel=stacklevel,
        )


def _placements(name: str, a) -> np.ndarray:
    """``a`` as a float array ``(K, 3, 2)`` (placements or finger-error draws, metres), else
    ValueError: the kernels read three fingers of two coordinates from every row, so any
    other shape would read past the array. Values are not checked (the callers' inputs are
    documented finite)."""
    a = np.asarray(a, dtype=float)
    if a.ndim != 3 or a.shape[1:] != (3, 2):
        raise ValueError(f"{name} must have shape (K, 3, 2) (metres), got {a.shape}")
    return a


def _lengthed(name: str, a, n: int, per: str) -> np.ndarray:
    """``a`` as a float array ``(n,)``, one ``per`` thing, else ValueError."""
    a = np.asarray(a, dtype=float)
    if a.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), one per {per}, got {a.shape}")
    return a


def _permutation(name: str, order, n: int) -> np.ndarray:
    """``order`` if it is a permutation of ``range(n)`` (integers), else ValueError: the
    kernels index with it unchecked.

    >>> _permutation("order", [2, 0, 1], 3)
    array([2, 0, 1])
    >>> _permutation("order", [0, 0, 1], 3)
    Traceback (most recent call last):
    ...
    ValueError: order must be a permutation of range(3), integers, got [0 0 1]
    """
    o = np.asarray(order)
    ok = o.shape == (n,) and o.dtype.kind in "iu"
    if not (ok and np.array_equal(np.sort(o), np.arange(n))):
        raise ValueError(f"{name} must be a permutation of range({n}), integers, got {o}")
    return o


def complete_verdicts(
    shape: ConvexShape, fingers: np.ndarray, *, with_margin: bool = False, warm: bool = True
):
    """``(K,)`` bool: is each placement ``fingers (K, 3, 2)`` (world frame, metres, finite) a
    valid complete cage? The verdict of :func:`evaluate_batch` without its other fields, and
    cheaper: where the hole never opens, the closing angles are not searched, and without
    ``with_margin`` neither the penetration depth nor Exp. (5) is computed. For searches and
    the robustness estimate's many samples; only the shape of the input is validated (a
    ``ValueError`` unless ``(K, 3, 2)``). ``with_margin``: also
    return Exp. (5) ``(K,)`` metres. ``warm=False`` solves every fit depth by the straight
    skeleton alone instead of the warm-started dual simplex: the same verdicts, slower (for
    tests and benchmarks).
    """
    with_margin = check_flag("with_margin", with_margin)
    mode = Mode.VERDICT if with_margin else Mode.VERDICT_ONLY
    f = _placements("fingers", fingers) - shape.centroid
    raw = run_kernel(shape, f, mode, warm=check_flag("warm", warm))
    comp = raw[:, Col.COMPLETE] > 0
    return (comp, raw[:, Col.MARGIN].copy()) if with_margin else comp


def exp5_margins(shape: ConvexShape, fingers: np.ndarray) -> np.ndarray:
    """``(K,)`` Exp. (5) margins (metres) of the placements ``fingers (K, 3, 2)`` (world frame,
    metres, finite): the margin of :func:`complete_verdicts` ``(with_margin=True)``, the same
    numbers, without the rotation test. For searches that rank by it; only the shape of the
    input is validated (a ``ValueError`` unless ``(K, 3, 2)``).

    >>> import numpy as np
    >>> tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]])
    >>> f = np.array([[[0.05, -0.001], [0.076, 0.0443], [0.024, 0.0443]]])
    >>> bool(exp5_margins(tri, f)[0] == complete_verdicts(tri, f, with_margin=True)[1][0])
    True
    """
    f = _placements("fingers", fingers) - shape.centroid
    return run_kernel(shape, f, Mode.TRANSLATIONAL)[:, Col.MARGIN].copy()


def complete_counts(
    shape: ConvexShape, fingers: np.ndarray, eps: np.ndarray, *, stop_fails=None
) -> tuple[np.ndarray, np.ndarray]:
    """How many of the draws ``eps (S, 3, 2)`` (metres) leave each placement ``fingers (K, 3,
    2)`` (world frame, metres) a valid complete cage (the verdicts of
    :func:`complete_verdicts` on ``fingers[k] + eps[s]``), and how many draws were evaluated:
    ``(complete (K,), used (K,))``, int. With ``stop_fails`` (an int or ``(K,)`` ints), a
    placement stops at the draw that takes its failures past it, so ``used - complete =
    stop_fails + 1`` there and its fraction on all ``S`` draws is at most ``(S - used +
    complete) / S``; without, every draw is evaluated. For searches that need a placement's
    exact score only when it can reach some bound; only the shapes of the input are validated
    (a ``ValueError`` unless ``(K, 3, 2)`` and ``(S, 3, 2)``).

    >>> import numpy as np
    >>> tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]], finger_radius=0.005)
    >>> f = np.array([[[0.05, -0.0065], [0.0835, 0.0465], [0.0165, 0.0465]]])
    >>> eps = np.random.default_rng(0).normal(0, 0.001, (32, 3, 2))
    >>> complete_counts(tri, f, eps)
    (array([30]), array([32]))
    >>> complete_counts(tri, f, eps, stop_fails=0)  # stops at its first failure
    (array([13]), array([14]))
    """
    fingers, eps = _placements("fingers", fingers), _placements("eps", eps)
    k, s = len(fingers), len(eps)
    stop = np.full(k, s) if stop_fails is None else np.broadcast_to(stop_fails, (k,))
    return run_counts(shape, fingers, eps, stop)


class Race(NamedTuple):
    """Outcome of :func:`race_counts`: ``complete (K,)`` and ``used (K,)`` draws of each child
    (int; ``complete`` exact where ``entered``), ``entered (K,)`` (bool), whether it was
    scored on every draw, having ranked among the best ``keep`` when it finished (a child
    after it may push it out; every child of the final best ``keep`` is entered), and
    ``fails (S,)`` (int), the failures met on each draw."""

    complete: np.ndarray
    used: np.ndarray
    entered: np.ndarray
    fails: np.ndarray


def race_counts(
    shape: ConvexShape,
    fingers: np.ndarray,
    eps: np.ndarray,
    keep: int,
    top_counts=(),
    *,
    top_margins: np.ndarray | None = None,
    margins: np.ndarray | None = None,
    order: np.ndarray | None = None,
    draw_order: np.ndarray | None = None,
) -> Race:
    """Children ``fingers (K, 3, 2)`` (world frame, metres) raced for the best ``keep`` places
    among themselves and entries already ranked: the entries' complete counts on the draws
    ``eps (S, 3, 2)`` (metres) are ``top_counts (n,)`` (none by default), best first, as a
    sort by ``(-count, -margin)`` orders them (``top_margins (n,)``, metres; nan margins
    rank last); a child's margin is ``margins[k]`` (all nan by default, so that the counts
    alone rank); full ties go to the entries, then to the earlier child. The children are
    evaluated in ``order`` (a permutation of ``range(K)``; the given order by default), each
    on the draws in ``draw_order`` (a permutation of ``range(S)``; the given order by
    default) until its failures show that its count cannot rank before the ``keep``-th entry
    so far, and not at all when no count could; one that finishes joins the entries. The
    final best ``keep`` and their counts are those of scoring every child on every draw,
    whatever the orders (racing the likely entrants first, and the draws that fail most
    often first, stops the others sooner; which others are entered on the way, and the draws
    taken, depend on them). For elitist searches that keep the best ``keep``. The values are
    not validated, but whatever the kernel indexes with is: a ``ValueError`` unless ``keep``
    is an integer >= 1 (the kernel reads the ``keep``-th place), ``fingers`` and ``eps`` are
    ``(K, 3, 2)`` and ``(S, 3, 2)``, the margins one per entry or child, and ``order`` and
    ``draw_order`` permutations.

    >>> import numpy as np
    >>> tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]], finger_radius=0.005)
    >>> f = np.array([[[0.05, -0.0065], [0.0835, 0.0465], [0.0165, 0.0465]]])  # 30 hold
    >>> eps = np.random.default_rng(0).normal(0, 0.001, (32, 3, 2))
    >>> race_counts(tri, f, eps, 1, np.array([29]))  # beats the entry's 29 of 32
    Race(complete=array([30]), used=array([32]), entered=array([ True]), fails=...)
    >>> race_counts(tri, f, eps, 1, np.array([30]))  # 31 needed: stops at its 2nd failure
    Race(complete=array([14]), used=array([16]), entered=array([False]), fails=...)
    >>> wider = dict(top_margins=np.array([0.002]), margins=np.array([0.003]))
    >>> race_counts(tri, f, eps, 1, np.array([30]), **wider)[:3]  # as many, and wider
    (array([30]), array([32]), array([ True]))
    >>> np.flatnonzero(race_counts(tri, f, eps, 1, np.array([29])).fails)  # the failing draws
    array([13, 15])
    """
    if isinstance(keep, bool) or not isinstance(keep, (int, np.integer)) or keep < 1:
        raise ValueError(f"keep must be an integer >= 1 (the places raced for), got {keep!r}")
    fingers, eps = _placements("fingers", fingers), _placements("eps", eps)
    top_counts = np.asarray(top_counts, dtype=np.int64).reshape(-1)
    k, s = len(fingers), len(eps)
    if top_margins is not None:
        top_margins = _lengthed("top_margins", top_margins, len(top_counts), "entry")
    margins = None if margins is None else _lengthed("margins", margins, k, "child")
    order = None if order is None else _permutation("order", order, k)
    draw_order = None if draw_order is None else _permutation("draw_order", draw_order, s)
    return unchecked_race_counts(shape, fingers, eps, keep, top_counts, top_margins, margins, order,
                        draw_order)  # fmt: skip


def unchecked_race_counts(
    shape, fingers, eps, keep, top_counts=(), top_margins=None, margins=None, order=None,
    draw_order=None,
) -> Race:  # fmt: skip
    """:func:`race_counts` without its checks (not in ``__all__``): for the searches of this
    package, which build every array it indexes with themselves (argsorts, their own draws,
    ``keep >= 1``). Bad input reads past arrays here; call :func:`race_counts` instead."""
    top_counts = np.asarray(top_counts, dtype=np.int64).reshape(-1)
    n = min(keep, len(top_counts))
    top = (np.zeros(keep, dtype=np.int64), np.full(keep, np.nan), np.arange(keep))
    top[0][:n] = top_counts[:n]
    if top_margins is not None:
        top[1][:n] = np.asarray(top_margins, dtype=np.float64)[:n]
    k, s = len(fingers), len(eps)
    km = np.full(k, np.nan) if margins is None else margins
    first = np.arange(k) if order is None else order
    draws = np.arange(s) if draw_order is None else draw_order
    fails = np.zeros(s, dtype=np.int64)
    return Race(*run_race(shape, fingers, eps, draws, fails, km, first, top, n), fails)


def _scores(shape: ConvexShape, raw: np.ndarray) -> np.ndarray:
    ell = shape.scale
    valid = raw[:, Col.VALID] > 0
    trans = raw[:, Col.TRANSLATIONAL] > 0
    comp = raw[:, Col.COMPLETE] > 0
    margin = raw[:, Col.MARGIN]
    esc = raw[:, ESCAPE_ANGLE]
    with np.errstate(invalid="ignore"):
        e = np.where(np.isfinite(esc), np.minimum(esc, math.pi), math.pi)
    q = e.sum(axis=1) / (2 * math.pi)
    gap = np.maximum(0.0, -margin) + raw[:, Col.TRIANGLE_DISTANCE]
    return np.select(
        [~valid, comp, trans],
        [-1.0 - raw[:, Col.PENETRATION] / ell, 1.0 + margin / ell, 0.5 + 0.49 * q],
        default=0.5 * np.exp(-gap / ell),
    )


def _batch_from_raw(shape: ConvexShape, raw: np.ndarray) -> CageEvaluationBatch:
    return CageEvaluationBatch(
        valid=raw[:, Col.VALID] > 0,
        penetration=raw[:, Col.PENETRATION].copy(),
        translational=raw[:, Col.TRANSLATIONAL] > 0,
        complete=raw[:, Col.COMPLETE] > 0,
        margin=raw[:, Col.MARGIN].copy(),
        rotation_range=raw[:, ROTATION_RANGE],  # fancy indexing: a copy
        escape_angle=raw[:, ESCAPE_ANGLE],
        score=_scores(shape, raw),
    )


def evaluate_batch(shape: ConvexShape, fingers, *, warm: bool = True) -> CageEvaluationBatch:
    """Evaluate K placements at once.

    Parameters
    ----------
    shape : ConvexShape
    fingers : (K, 3, 2) array_like
        World frame, metres.
    warm : bool, default True
        False: every fit depth of the closing search by the straight skeleton alone, not the
        dual simplex warm-started from the last optimal triple (the same results to rounding,
        slower; for tests and benchmarks).

    Returns
    -------
    CageEvaluationBatch
        Arrays of the fields of :class:`CageEvaluation` (without ``reason`` and
        ``complete_margin``).

    Examples
    --------
    >>> import numpy as np
    >>> tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]])
    >>> fingers = np.array([[[0.05, -0.001], [0.076, 0.0443], [0.024, 0.0443]],
    ...                     [[0.05, 0.02], [0.2, 0.2], [0.3, 0.3]]])
    >>> b = evaluate_batch(tri, fingers)
    >>> b.valid.tolist(), b.translational.tolist()
    ([True, False], [True, False])
    >>> evaluate_batch(tri, np.zeros((0, 3, 2))).margin.shape
    (0,)
    """
    shape = check_shape(shape)
    warn_if_large_shape(shape)
    f = as_fingers(fingers, batch=True)
    raw = run_kernel(shape, f - shape.centroid, Mode.COMPLETE, warm=check_flag("warm", warm))
    return _batch_from_raw(shape, raw)


@dataclass(frozen=True)
class TranslationalBatch:
    """Lemma 1 and Exp. (5) for K placements (no rotation analysis): arrays of shape ``(K,)``."""

    valid: np.ndarray
    penetration: np.ndarray
    translational: np.ndarray
    margin: np.ndarray


def translational_batch(shape: ConvexShape, fingers) -> TranslationalBatch:
    """Validity, Lemma 1 and Exp. (5) for K placements ``(K, 3, 2)``, skipping the rotation test.

    The fast path for searches over many candidates (the planner).

    >>> import numpy as np
    >>> tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]])
    >>> b = translational_batch(tri, [[[0.05, -0.001], [0.076, 0.0443], [0.024, 0.0443]]])
    >>> b.translational.tolist(), np.round(b.margin, 4).tolist()
    ([True], [0.0413])
    """
    shape = check_shape(shape)
    f = as_fingers(fingers, batch=True)
    raw = run_kernel(shape, f - shape.centroid, Mode.TRANSLATIONAL)
    return TranslationalBatch(
        raw[:, Col.VALID] > 0,
        raw[:, Col.PENETRATION].copy(),
        raw[:, Col.TRANSLATIONAL] > 0,
        raw[:, Col.MARGIN].copy(),
    )


def evaluate(shape: ConvexShape, fingers, *, complete_margin: bool = False) -> CageEvaluation:
    """Evaluate one placement of three fingers around ``shape``.

    Parameters
    ----------
    shape : ConvexShape
    fingers : (3, 2) array_like
        World frame, metres.
    complete_margin : bool, default False
        Also compute the paper's actual breaking margin (numerically: 33-45 ms median on random
        2-25 cm cages with point fingers, ``python -m experiments.margin_resolution``).

    Warns
    -----
    UserWarning
        When the object has more than :data:`LARGE_SHAPE_VERTICES` (2000) vertices, which
        takes 1-4 s per placement (see :func:`warn_if_large_shape`; also
        :func:`evaluate_batch`).

    Examples
    --------
    >>> import numpy as np
    >>> sq = ConvexShape([[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]])
    >>> ev = evaluate(sq, [[0.05, 0.05], [0.2, 0.0], [0.2, 0.1]])
    >>> ev.valid, ev.reason
    (False, 'finger 0 penetrates the object by 0.05 m')
    >>> ev = evaluate(sq, [[0.05, 0.0], [0.1, 0.05], [0.0, 0.05]])  # a parallelogram: no cage
    >>> ev.valid, ev.translational, ev.complete, ev.margin
    (True, False, False, 0.0)
    """
    complete_margin = check_flag("complete_margin", complete_margin)  # "yes" was taken
    shape = check_shape(shape)
    warn_if_large_shape(shape)
    f = as_fingers(fingers, batch=False)
    raw = run_kernel(shape, (f - shape.centroid)[None], Mode.COMPLETE)
    ev = _batch_from_raw(shape, raw)[0]
    reason = ""
    if not ev.valid:
        t = shape._kernel_tables
        pens = [
            shape.finger_radius
            - float(K.sd_poly(t.obj_vertices, t.obj_normals, t.obj_offsets, x, y))
            for x, y in f - shape.centroid
        ]
        worst = int(np.argmax(pens))
        reason = f"finger {worst} penetrates the object by {pens[worst]:.3g} m"
    cm = None
    if complete_margin:
        cm = complete_breaking_margin(shape, f) if ev.complete else 0.0
    return CageEvaluation(
        ev.valid,
        reason,
        ev.penetration,
        ev.translational,
        ev.complete,
        ev.margin,
        ev.rotation_range,
        ev.escape_angle,
        ev.score,
        cm,
    )


def translational_cage(shape: ConvexShape, fingers) -> bool:
    """Lemma 1: is the object caged against translations at its current orientation?

    >>> import numpy as np
    >>> tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]])
    >>> translational_cage(tri, [[0.05, 0.0], [0.075, 0.0433], [0.025, 0.0433]])
    True
    >>> translational_cage(tri, [[0.05, -0.1], [0.075, 0.0433], [0.025, 0.0433]])
    False
    """
    shape = check_shape(shape)
    f = as_fingers(fingers, batch=False)
    raw = run_kernel(shape, (f - shape.centroid)[None], Mode.TRANSLATIONAL)
    return bool(raw[0, Col.TRANSLATIONAL] > 0)


def complete_cage(shape: ConvexShape, fingers) -> bool:
    """Is the object caged with rotation included (bounded component in R^2 x S^1)?

    >>> import numpy as np
    >>> ang = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    >>> disc = ConvexShape(0.05 * np.c_[np.cos(ang), np.sin(ang)])
    >>> a = np.deg2rad([90, 210, 330])
    >>> complete_cage(disc, 0.051 * np.c_[np.cos(a), np.sin(a)])
    True
    """
    return evaluate(shape, fingers).complete


def breaking_margin(shape: ConvexShape, fingers) -> float:
    """Exp. (5): signed translational breaking margin, metres (negative: a pair fails).

    >>> sq = ConvexShape([[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]])
    >>> round(breaking_margin(sq, [[0.05, -0.01], [0.11, 0.05], [0.05, 0.11]]), 6)
    -0.02
    >>> round(ConvexShape(sq.vertices, finger_radius=0.01).vertices.shape[0] * 0 +
    ...       breaking_margin(ConvexShape(sq.vertices, finger_radius=0.01),
    ...                       [[0.05, -0.01], [0.11, 0.05], [0.05, 0.11]]), 6)
    0.0
    """
    shape = check_shape(shape)
    f = as_fingers(fingers, batch=False)
    raw = run_kernel(shape, (f - shape.centroid)[None], Mode.TRANSLATIONAL)
    return float(raw[0, Col.MARGIN])
