"""The analytic oracles: the paper's pipeline from depth, and the planner on the true object.

:class:`OracleAgent` sees only what a policy sees: the observation (uint8 height image, or
depth in metres) and the camera in ``info``. It decodes the depth, runs
:func:`analytic.perception.extract_boundary`, plans with :func:`analytic.planner.plan_cage`
and converts the fingers to the action with the episode's camera. By default both oracles
plan with the robust objective (the cage that best survives finger error); the paper's
planner is ``objective="paper"``.

:class:`PrivilegedOracleAgent` plans on the true outline ``info["object_polygon"]`` (world frame,
metres): the upper bound every other agent is measured against.

>>> import gymnasium as gym, cage_env
>>> env = gym.make("ThreeFingerCage-v0", object_set="paper")
>>> obs, info = env.reset(seed=0, options={"object": "paper_box"})
>>> agent = PrivilegedOracleAgent()
>>> agent.name, agent.options.objective, agent.options.sigma_m
('privileged robust oracle', 'robust', 0.001)
>>> _, _, _, _, out = env.step(agent.act(obs, info))
>>> out["is_success"]
True
>>> env.close()
"""

from __future__ import annotations

import warnings
from dataclasses import asdict, dataclass, replace

import numpy as np

from analytic.checks import check_count, check_metres
from analytic.perception import Segment, extract_boundary, segment_objects
from analytic.planner import boundary_cloud, plan_cage
from cage_env.defaults import DEFAULT_FINGER_RADIUS_M

from .base import FALLBACK_ACTION, Agent, Decision
from .frames import (
    DEFAULT_HEIGHT_RANGE_M,
    camera_from_info,
    check_height_range,
    check_view,
    observation_depth,
    with_camera,
    world_to_action,
)

__all__ = [
    "DEPTH_CLEARANCE_M",
    "DEPTH_DEFAULTS",
    "DEPTH_PAPER",
    "DEPTH_PAPER_CLEARANCE_M",
    "DEPTH_SIGMA_M",
    "MAX_POINTS",
    "MIN_CLEARANCE_M",
    "OBJECTIVES",
    "PERCEPTION_DEFAULTS",
    "PRIVILEGED_DEFAULTS",
    "PRIVILEGED_PAPER",
    "SIGMA_M",
    "OracleAgent",
    "PlannerOptions",
    "PrivilegedOracleAgent",
]

OBJECTIVES = ("robust", "paper")

# The oracles' default settings, each defined once here; :class:`PlannerOptions` and the
# defaults dicts below (:data:`DEPTH_DEFAULTS`, :data:`DEPTH_PAPER`, :data:`PRIVILEGED_DEFAULTS`,
# :data:`PRIVILEGED_PAPER`) refer to them by name.
#: (metres) The least finger clearance of every plan, :class:`PlannerOptions`' default: the
#: float32 action and the hull of a resampled boundary cloud put contact fingers up to tens of
#: micrometres inside the true object, so a plan keeps its fingers 0.1 mm out. The privileged
#: oracles plan with it, and the robust objective's fallback never goes below it.
MIN_CLEARANCE_M = 1e-4
#: (metres) The depth oracle's robust clearance: 1 mm, with :data:`DEPTH_SIGMA_M`, for the
#: perceived outline's error at the default 64 x 64 observation (``results/perception_error.md``).
DEPTH_CLEARANCE_M = 1e-3
#: (metres) The paper's pipeline from depth: each contact finger moved 3 mm out, about the
#: perceived outline's inward error (5th percentile -3.6 mm at 64 x 64).
DEPTH_PAPER_CLEARANCE_M = 3e-3
#: (metres) The robust objective's finger error per axis, :class:`PlannerOptions`' default and
#: the privileged oracle's (the same 1 mm as the env's default ``robust_sigma_m``).
SIGMA_M = 1e-3
#: (metres) The depth oracle's robust finger error per axis: the perceived outline's standard
#: deviation at 64 x 64 when it was chosen (about 1.9 mm on the crack outline; 1.8 mm since the
#: rim closing, 1.6 mm on the sub-pixel outline of :data:`PERCEPTION_DEFAULTS`). Kept at 2 mm
#: for the sub-pixel outline by two rules on validation (``python -m experiments.refine_margin
#: --only oracle_sigma --object-seed 12`` and ``--only oracle_sigma_up --object-seed 13``): at
#: 1.6 mm the depth oracle lost 6 episodes of 600, at 2.4 mm 5.
DEPTH_SIGMA_M = 2e-3
#: The candidate points a plan keeps from a boundary cloud, :class:`PlannerOptions`' default and
#: the depth oracles' (the privileged oracles keep the whole cloud: None).
MAX_POINTS = 64
#: The keyword arguments of :func:`analytic.perception.segment_objects` with which every
#: perceiving agent (the depth oracle, and the checked, cleared and hybrid agents through it)
#: reads the outline, before an agent's own ``perception_kwargs``: the half-height crossing
#: (``subpixel=True``). It passed its rule on the stand-in's validation sets
#: (``python -m experiments.label_sets --only perception``, ``results/validation_perception.md``):
#: the depth oracle 0.936 against 0.918 on the crack outline (pixel-edge midpoints, the
#: default before), the hybrid 0.928 against 0.927. :data:`DEPTH_SIGMA_M` and
#: :data:`DEPTH_CLEARANCE_M` were chosen on the crack outline and are kept (the sigma by a
#: rule since, above). The triangle
#: heuristic (:class:`agents.baselines.TriangleHeuristicAgent`), a baseline that perceives on
#: its own, reads :func:`analytic.perception.extract_boundary`'s default, the crack outline.
PERCEPTION_DEFAULTS = {"subpixel": True}


@dataclass(frozen=True)
class PlannerOptions:
    """How an oracle plans: the options of :func:`analytic.planner.plan_cage` it passes on.

    ``objective="robust"`` (the default): search the continuous placement space for the cage
    that best survives finger errors of ``sigma_m`` per axis (``plan_cage(...,
    objective="robust")``), every finger at least ``clearance_m`` from the object; if that
    finds no complete cage, fall back to the paper's criteria below (with at least
    :data:`MIN_CLEARANCE_M`).

    ``objective="paper"``: the paper's criteria (contact triplets, Exp. (5), then Exp. (8)),
    each chosen finger then moved ``clearance_m`` outward. ``require_complete``: True or
    False are passed on; ``"fallback"`` first applies the paper's criteria (fast), and only
    when their choice is not a complete cage plans again with ``require_complete=True`` on a
    cloud subsampled to ``fallback_points`` (the complete-cage filter costs seconds on shapes
    with no complete contact cage; the coarse cloud caps that).

    ``max_points``: the cloud's candidate points are subsampled to at most this many (the hull
    is always the whole cloud's). ``seed``: the robust search's seed.

    >>> import numpy as np
    >>> from analytic.planner import boundary_cloud
    >>> tri = boundary_cloud([[0, 0], [0.1, 0], [0.05, 0.0866]], 48)
    >>> plan = PlannerOptions().plan(tri)
    >>> plan.complete, plan.robustness > 0.9
    (True, True)
    >>> PlannerOptions(objective="paper", clearance_m=MIN_CLEARANCE_M).plan(tri).complete
    True
    """

    objective: str = "robust"
    sigma_m: float = SIGMA_M  # (metres)
    clearance_m: float = MIN_CLEARANCE_M  # (metres)
    method: str = "lemma1"
    region: float = 1.0
    balance: str = "max_min"
    require_complete: bool | str = "fallback"
    max_points: int | None = MAX_POINTS
    fallback_points: int = 32
    finger_radius_m: float = DEFAULT_FINGER_RADIUS_M
    seed: int = 0

    def __post_init__(self) -> None:
        if self.objective not in OBJECTIVES:
            raise ValueError(f"objective must be one of {OBJECTIVES}, got {self.objective!r}")
        if self.require_complete not in (True, False, "fallback"):
            raise ValueError(
                f"require_complete must be True, False or 'fallback', got {self.require_complete!r}"
            )
        # stored as plain numbers (asdict goes into JSON): 3.9 points, True metres and numpy
        # numbers were passed on as they came
        normal = dict(
            fallback_points=check_count("fallback_points", self.fallback_points, 3),
            clearance_m=check_metres("clearance_m", self.clearance_m),
            finger_radius_m=check_metres("finger_radius_m", self.finger_radius_m),
            sigma_m=check_metres("sigma_m", self.sigma_m, positive=True),
        )
        if self.max_points is not None:
            normal["max_points"] = check_count("max_points", self.max_points, 3)
        for name, value in normal.items():
            object.__setattr__(self, name, value)

    def plan(self, boundary: np.ndarray):
        """The :class:`analytic.planner.CagePlan` for a boundary cloud ``(n, 2)`` (metres)."""
        if self.objective == "robust":
            plan = plan_cage(
                boundary,
                objective="robust",
                sigma=self.sigma_m,
                clearance=self.clearance_m,
                method=self.method,
                finger_radius=self.finger_radius_m,
                max_points=self.max_points,
                seed=self.seed,
            )
            if plan.fingers is not None:
                return plan
            # No complete cage found: the paper's criteria, never at contact (the float32
            # action and the cloud's hull put contact fingers micrometres inside the object).
            paper = replace(self, clearance_m=max(self.clearance_m, MIN_CLEARANCE_M))
            fallback = paper._paper(boundary)
            return fallback if fallback.fingers is not None else plan
        return self._paper(boundary)

    def _paper(self, boundary: np.ndarray):
        kw = dict(
            method=self.method,
            region=self.region,
            balance=self.balance,
            finger_radius=self.finger_radius_m,
            clearance=self.clearance_m,
        )
        if self.require_complete != "fallback":
            return plan_cage(
                boundary, max_points=self.max_points, require_complete=self.require_complete, **kw
            )
        plan = plan_cage(boundary, max_points=self.max_points, **kw)
        if plan.fingers is not None and plan.complete:
            return plan
        coarse = (
            self.fallback_points
            if self.max_points is None
            else min(self.max_points, self.fallback_points)
        )
        second = plan_cage(boundary, max_points=coarse, require_complete=True, **kw)
        return second if second.fingers is not None else plan

    def as_dict(self) -> dict:
        return asdict(self)


def _plan_to_action(opts: PlannerOptions, boundary, camera) -> tuple[np.ndarray, Decision]:
    plan = opts.plan(boundary)
    if plan.fingers is None:
        return FALLBACK_ACTION.copy(), Decision(None, boundary, "no caging placement found")
    a = np.clip(world_to_action(plan.fingers, camera), -1.0, 1.0)
    return a, Decision(plan.fingers, boundary, "")


def _options(defaults: dict, options: PlannerOptions | None, kwargs: dict) -> PlannerOptions:
    if options is not None:
        if kwargs:
            raise ValueError("give either options= or planner keyword arguments, not both")
        if not isinstance(options, PlannerOptions):
            raise ValueError(f"options must be a PlannerOptions, got {type(options).__name__}")
        return options
    unknown = set(kwargs) - set(PlannerOptions.__dataclass_fields__)
    if unknown:
        raise ValueError(
            f"unknown planner options {sorted(unknown)}; valid: "
            f"{sorted(PlannerOptions.__dataclass_fields__)}"
        )
    return PlannerOptions(**{**defaults, **kwargs})


def _with_env_radius(opts: PlannerOptions, info: dict) -> PlannerOptions:
    """The options with the env's finger radius (``info["finger_radius_m"]``) when it has one."""
    r = info.get("finger_radius_m")
    if r is None or float(r) == opts.finger_radius_m:
        return opts
    return replace(opts, finger_radius_m=float(r))


#: The depth oracle's defaults: robust planning for the perceived outline's error (see
#: :class:`OracleAgent`).
DEPTH_DEFAULTS = dict(
    objective="robust", sigma_m=DEPTH_SIGMA_M, clearance_m=DEPTH_CLEARANCE_M, max_points=MAX_POINTS
)
#: The paper's pipeline from depth, as it was: contact triplets, each finger 3 mm out.
DEPTH_PAPER = dict(objective="paper", clearance_m=DEPTH_PAPER_CLEARANCE_M, max_points=MAX_POINTS)
#: The privileged oracle's defaults: robust planning at 1 mm on the true outline.
PRIVILEGED_DEFAULTS = dict(
    objective="robust", sigma_m=SIGMA_M, clearance_m=MIN_CLEARANCE_M, max_points=None
)
#: The paper's planner on the true outline (0.1 mm clearance against float32 rounding).
PRIVILEGED_PAPER = dict(objective="paper", clearance_m=MIN_CLEARANCE_M, max_points=None)


class OracleAgent(Agent):
    """The analytic pipeline from the observation only: depth, perception, planner, action.

    Parameters
    ----------
    options : PlannerOptions or None
        How to plan; or give its fields as keyword arguments. Defaults :data:`DEPTH_DEFAULTS`:
        the robust planner with ``sigma_m = 2 mm`` and a 1 mm clearance, chosen from the
        measured error of the crack outline at the default 64 x 64 observation (a
        standard deviation of about 1.9 mm, 5th percentile -3.6 mm: inward; on the sub-pixel
        outline of :data:`PERCEPTION_DEFAULTS` 1.6 mm and -2.6 mm,
        ``results/perception_error.md``); the result is in ``results/compare.md``.
        :data:`DEPTH_PAPER` is the paper's pipeline (contact triplets, 3 mm clearance). The
        finger radius is taken from ``info["finger_radius_m"]`` when the env gives it.
    height_range_m : (float, float) or None
        The uint8 encoding's range (uint8 observations only); None: ``info["height_range_m"]``.
    perception_kwargs : dict or None
        Keyword arguments of :func:`analytic.perception.segment_objects`, over
        :data:`PERCEPTION_DEFAULTS`.
    obs_mode : {"depth_m", "uint8"}
        The observation asked for. Default ``"depth_m"``: the uint8 encoding writes missing
        readings as 0, like the table, so the Kinect-like edge dropouts (half the pixels on
        the object's outline) read as table and the perceived outline shrinks by up to a pixel
        (6.5 mm at 64 x 64); with metres, perception sees them as missing and fills them.
        :meth:`act` accepts either.

    An object that touches the image border (its segmented silhouette reaches the outermost
    pixel rows or columns) gets the border as part of its perceived outline. When the object
    fills the whole image (no table seen, e.g. an all-255 uint8 image) there is no outline to
    plan on: :meth:`act` returns :data:`agents.base.FALLBACK_ACTION`. When it is cut by the
    border, :meth:`act` plans on the visible part and emits a ``UserWarning`` (the plan is on
    a partial outline). Either way ``last_decision.note`` says the object touches the border.
    """

    def __init__(
        self,
        *,
        options: PlannerOptions | None = None,
        height_range_m=None,
        perception_kwargs: dict | None = None,
        obs_mode: str = "depth_m",
        **planner_kwargs,
    ):
        super().__init__()
        if obs_mode not in ("depth_m", "uint8"):
            raise ValueError(f"obs_mode must be 'depth_m' or 'uint8', got {obs_mode!r}")
        self.obs_mode = obs_mode
        self.options = _options(DEPTH_DEFAULTS, options, planner_kwargs)
        self.name = (
            "robust oracle (depth)"
            if self.options.objective == "robust"
            else "paper oracle (depth)"
        )
        self.height_range_m = None if height_range_m is None else check_height_range(height_range_m)
        self.perception_kwargs = {**PERCEPTION_DEFAULTS, **_perception_kwargs(perception_kwargs)}

    def perceive(self, observation, info: dict) -> np.ndarray:
        """The perceived outline ``(n, 2)`` (world frame, metres); ValueError if none."""
        return self.segment(observation, info).boundary

    def perceived_shape(self, observation, info: dict):
        """The perceived object's :class:`~analytic.perception.Segment` and its outline as an
        :class:`analytic.ConvexShape` with the env's finger radius (``info["finger_radius_m"]``,
        else the planner's); ValueError when nothing is perceived or the outline is unusable."""
        from analytic import ConvexShape

        radius = float(info.get("finger_radius_m", self.options.finger_radius_m))
        seg = self.segment(observation, info)
        return seg, ConvexShape(seg.boundary, finger_radius=radius)

    def segment(self, observation, info: dict) -> Segment:
        """The perceived object (:class:`analytic.perception.Segment`); ValueError if none."""
        hr = self.height_range_m or tuple(info.get("height_range_m", DEFAULT_HEIGHT_RANGE_M))
        depth = observation_depth(observation, info, hr)
        cam = camera_from_info(info)
        segs = segment_objects(depth, cam, **{**self.perception_kwargs, "max_objects": 1})
        if not segs:  # extract_boundary's own error for an empty scene
            return extract_boundary(depth, cam, **self.perception_kwargs)
        return segs[0]

    def plan_outline(self, boundary, info: dict) -> tuple[np.ndarray, Decision]:
        """The planner on a perceived outline ``boundary (n, 2)`` (world frame, metres): the
        action ``(6,)`` (action frame, :data:`agents.base.FALLBACK_ACTION` when no cage is
        found) and its :class:`~agents.base.Decision`, with the env's finger radius and
        camera from ``info``. :meth:`act` is :meth:`segment` then this."""
        return _plan_to_action(
            _with_env_radius(self.options, info), boundary, camera_from_info(info)
        )

    def act(self, observation, info: dict) -> np.ndarray:
        """The plan's action; :data:`agents.base.FALLBACK_ACTION` (and a note) when nothing
        is perceived above the table or the object fills the image. An observation that is
        not one image of the info's camera, or an info without a camera, is a
        ``ValueError`` (:func:`agents.frames.check_view`), not an empty scene."""
        check_view(observation, info)
        info = with_camera(info)  # built once: the perception and the plan read it
        try:
            seg = self.segment(observation, info)
        except ValueError as err:  # nothing seen above the table
            self.last_decision = Decision(None, None, str(err))
            return FALLBACK_ACTION.copy()
        border = _border_note(seg.mask)
        if border and bool(np.all(seg.mask)):  # nothing but object: no outline to plan on
            self.last_decision = Decision(
                None,
                None,
                f"{border}; the object fills the whole image (no table seen): fallback action",
            )
            return FALLBACK_ACTION.copy()
        if border:
            warnings.warn(
                f"OracleAgent: {border}; the plan is on the partial outline visible in the image",
                UserWarning,
                stacklevel=2,
            )
        a, decision = self.plan_outline(seg.boundary, info)
        if border:
            note = f"{border}; planned on the partial outline visible in the image"
            decision = replace(decision, note=f"{note}; {decision.note}" if decision.note else note)
        self.last_decision = decision
        return a


def _perception_kwargs(kwargs) -> dict:
    """``kwargs`` (or ``{}`` for None) if every key is a keyword of
    :func:`analytic.perception.segment_objects` (its values it checks itself), else
    ValueError naming the unknown ones and the known ones.

    >>> _perception_kwargs({"bogus": 1})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: perception_kwargs has keys segment_objects does not take: ['bogus']; ...
    """
    import inspect

    kw = dict(kwargs or {})
    known = set(inspect.signature(segment_objects).parameters) - {"depth", "camera"}
    if unknown := sorted(set(kw) - known):
        raise ValueError(
            f"perception_kwargs has keys segment_objects does not take: {unknown}; it takes "
            f"{sorted(known)}"
        )
    return kw


def _border_note(mask: np.ndarray) -> str:
    """``"object touches the image border (...)"`` naming the sides the silhouette ``mask``
    reaches (its outermost pixel rows or columns), or ``""`` when it reaches none."""
    m = np.asarray(mask, dtype=bool)
    sides = [
        name
        for name, edge in (("top", m[0]), ("bottom", m[-1]), ("left", m[:, 0]), ("right", m[:, -1]))
        if edge.any()
    ]
    return f"object touches the image border ({', '.join(sides)})" if sides else ""


class PrivilegedOracleAgent(Agent):
    """The planner on the true outline from ``info["object_polygon"]``: the upper bound.

    The outline is resampled into ``n_points`` evenly spaced boundary points (the cloud the
    planner searches). Defaults :data:`PRIVILEGED_DEFAULTS`: the robust planner at 1 mm, the
    search that defines each object's achievable robustness, with every finger at least
    0.1 mm from the object, because the float32 action and the hull of the resampled cloud put
    contact fingers up to tens of micrometres inside the true object (on objects with no
    robust cage the best placement found can be a contact one); :data:`PRIVILEGED_PAPER` is
    the paper's planner, with the same 0.1 mm clearance.
    """

    def __init__(
        self, *, options: PlannerOptions | None = None, n_points: int = 64, **planner_kwargs
    ):
        super().__init__()
        if int(n_points) < 3:
            raise ValueError(f"n_points must be >= 3, got {n_points}")
        self.n_points = int(n_points)
        self.options = _options(PRIVILEGED_DEFAULTS, options, planner_kwargs)
        self.name = (
            "privileged robust oracle"
            if self.options.objective == "robust"
            else "privileged paper oracle"
        )

    def true_outline(self, info: dict) -> np.ndarray:
        if not isinstance(info, dict) or "object_polygon" not in info:
            raise ValueError(
                "PrivilegedOracleAgent needs info['object_polygon'] (the env's reset info)"
            )
        poly = np.asarray(info["object_polygon"], dtype=np.float64)
        mask = info.get("object_vertex_mask")
        if mask is not None:
            poly = poly[np.asarray(mask, dtype=bool)]
        return poly

    def act(self, observation, info: dict) -> np.ndarray:
        poly = self.true_outline(info)
        cloud = boundary_cloud(poly, max(self.n_points, len(poly)))
        a, self.last_decision = _plan_to_action(
            _with_env_radius(self.options, info), cloud, camera_from_info(info)
        )
        return a
