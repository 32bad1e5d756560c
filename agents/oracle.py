"""The analytic oracles: the paper's pipeline from depth, and the planner on the true object.

:class:`OracleAgent` sees only what a policy sees: the observation (uint8 height image, or
depth in metres) and the camera in ``info``. It decodes the depth, runs
:func:`analytic.perception.extract_boundary`, plans with :func:`analytic.planner.plan_cage`
and converts the fingers to the action with the episode's camera.

:class:`PrivilegedOracleAgent` plans on the true outline ``info["object_polygon"]`` (world frame,
metres): the upper bound every other agent is measured against.

>>> import gymnasium as gym, cage_env
>>> env = gym.make("ThreeFingerCage-v0", object_set="paper")
>>> obs, info = env.reset(seed=0, options={"object": "paper_box"})
>>> agent = PrivilegedOracleAgent()
>>> _, _, _, _, out = env.step(agent.act(obs, info))
>>> out["is_success"]
True
>>> env.close()
"""

from __future__ import annotations

import numpy as np

from analytic.perception import extract_boundary
from analytic.planner import boundary_cloud, plan_cage

from .base import FALLBACK_ACTION, Agent, Decision
from .frames import DEFAULT_HEIGHT_RANGE_M, camera_from_info, observation_depth, world_to_action

__all__ = ["OracleAgent", "PrivilegedOracleAgent", "PlannerOptions"]

DEFAULT_FINGER_RADIUS_M = 0.005  # (metres) the env's default disc finger radius


class PlannerOptions:
    """The options of :func:`analytic.planner.plan_cage` an oracle passes on (validated there).

    ``clearance_m``: every chosen finger moves this far outward (metres), against perception
    error; ``max_points``: the cloud is subsampled to at most this many points.

    ``require_complete``: True or False are passed on; ``"fallback"`` (the default) first
    applies the paper's criteria (Exp. (5), then Exp. (8): fast), and only when their choice
    is not a complete cage plans again with ``require_complete=True`` on a cloud subsampled to
    ``fallback_points``. The planner's complete-cage filter widens the region down to 5 % and
    checks up to 50 000 triplets each time, which costs seconds on shapes with no complete
    cage among contact triplets (sticks, elongated ellipses); the coarse cloud caps that.

    >>> import numpy as np
    >>> from analytic.planner import boundary_cloud
    >>> tri = boundary_cloud([[0, 0], [0.1, 0], [0.05, 0.0866]], 48)
    >>> PlannerOptions(clearance_m=1e-4).plan(tri).complete
    True
    """

    def __init__(self, *, method: str = "lemma1", region: float = 1.0, balance: str = "max_min",
                 clearance_m: float = 0.002, require_complete: bool | str = "fallback",
                 max_points: int | None = 64, fallback_points: int = 32,
                 finger_radius_m: float = DEFAULT_FINGER_RADIUS_M) -> None:
        if require_complete not in (True, False, "fallback"):
            raise ValueError(f"require_complete must be True, False or 'fallback', got "
                             f"{require_complete!r}")
        if int(fallback_points) < 3:
            raise ValueError(f"fallback_points must be >= 3, got {fallback_points}")
        self.fallback_points = int(fallback_points)
        if not (np.isfinite(clearance_m) and clearance_m >= 0):
            raise ValueError(f"clearance_m must be a finite number >= 0 metres, got {clearance_m}")
        if not (np.isfinite(finger_radius_m) and finger_radius_m >= 0):
            raise ValueError(f"finger_radius_m must be >= 0 metres, got {finger_radius_m}")
        if max_points is not None and int(max_points) < 3:
            raise ValueError(f"max_points must be None or >= 3, got {max_points}")
        self.method, self.region, self.balance = method, float(region), balance
        self.clearance_m = float(clearance_m)
        self.require_complete = require_complete
        self.max_points = None if max_points is None else int(max_points)
        self.finger_radius_m = float(finger_radius_m)

    def plan(self, boundary: np.ndarray):
        """The :class:`analytic.planner.CagePlan` for a boundary cloud ``(n, 2)`` (metres)."""
        kw = dict(method=self.method, region=self.region, balance=self.balance,
                  finger_radius=self.finger_radius_m, clearance=self.clearance_m)
        if self.require_complete != "fallback":
            return plan_cage(boundary, max_points=self.max_points,
                             require_complete=self.require_complete, **kw)
        plan = plan_cage(boundary, max_points=self.max_points, **kw)
        if plan.fingers is not None and plan.complete:
            return plan
        coarse = self.fallback_points if self.max_points is None else min(self.max_points,
                                                                          self.fallback_points)
        second = plan_cage(boundary, max_points=coarse, require_complete=True, **kw)
        return second if second.fingers is not None else plan

    def as_dict(self) -> dict:
        return dict(method=self.method, region=self.region, balance=self.balance,
                    clearance_m=self.clearance_m, require_complete=self.require_complete,
                    max_points=self.max_points, fallback_points=self.fallback_points,
                    finger_radius_m=self.finger_radius_m)


def _plan_to_action(opts: PlannerOptions, boundary, camera) -> tuple[np.ndarray, Decision]:
    try:
        plan = opts.plan(boundary)
    except ZeroDivisionError as err:  # analytic's evaluator kernel on some degenerate clouds
        return FALLBACK_ACTION.copy(), Decision(None, boundary, f"planner failed: {err!r}")
    if plan.fingers is None:
        return FALLBACK_ACTION.copy(), Decision(None, boundary, "no caging triplet")
    a = np.clip(world_to_action(plan.fingers, camera), -1.0, 1.0)
    return a, Decision(plan.fingers, boundary, "")


class OracleAgent(Agent):
    """The paper's pipeline from the observation only: depth, perception, ``plan_cage``, action.

    Parameters
    ----------
    method, region, balance, require_complete, max_points :
        See :class:`PlannerOptions` (``max_points`` subsamples the perceived cloud; a 25 cm
        object seen at 64 x 64 has about 150 boundary points).
    clearance_m : float
        Outward offset of every finger (metres, default 3 mm): fingers planned exactly at
        contact with a perceived outline land inside the true object about half the time. At
        the env's 64 x 64 (6.5 mm pixels) the perceived outline is off by up to about 3 mm
        (5-95 % range of its points' signed distance to the truth); 3 mm was the best of
        1-6 mm on the paper objects and on held-out test shapes.
    finger_radius_m : float
        Must match the env's ``finger_radius_m`` (default 5 mm).
    height_range_m : (float, float)
        The env's uint8 encoding range (used for uint8 observations only).
    perception_kwargs : dict or None
        Keyword arguments of :func:`analytic.perception.segment_objects`.
    obs_mode : {"depth_m", "uint8"}
        The observation asked for. Default ``"depth_m"``: the uint8 encoding writes missing
        readings as 0, like the table, so the Kinect-like edge dropouts (half the pixels on
        the object's outline) read as table and the perceived outline shrinks by up to a pixel
        (6.5 mm at 64 x 64); with metres, perception sees them as missing and fills them.
        :meth:`act` accepts either.
    """

    name = "oracle (depth)"

    def __init__(self, *, method: str = "lemma1", region: float = 1.0, balance: str = "max_min",
                 clearance_m: float = 0.003, require_complete: bool | str = "fallback",
                 max_points: int | None = 64, finger_radius_m: float = DEFAULT_FINGER_RADIUS_M,
                 height_range_m=DEFAULT_HEIGHT_RANGE_M, perception_kwargs: dict | None = None,
                 obs_mode: str = "depth_m"):
        super().__init__()
        if obs_mode not in ("depth_m", "uint8"):
            raise ValueError(f"obs_mode must be 'depth_m' or 'uint8', got {obs_mode!r}")
        self.obs_mode = obs_mode
        self.options = PlannerOptions(method=method, region=region, balance=balance,
                                      clearance_m=clearance_m, require_complete=require_complete,
                                      max_points=max_points, finger_radius_m=finger_radius_m)
        self.height_range_m = tuple(float(x) for x in height_range_m)
        self.perception_kwargs = dict(perception_kwargs or {})

    def perceive(self, observation, info: dict) -> np.ndarray:
        """The perceived outline ``(n, 2)`` (world frame, metres); ValueError if none."""
        depth = observation_depth(observation, info, self.height_range_m)
        return extract_boundary(depth, camera_from_info(info), **self.perception_kwargs)

    def act(self, observation, info: dict) -> np.ndarray:
        cam = camera_from_info(info)
        try:
            boundary = self.perceive(observation, info)
        except ValueError as err:  # nothing seen above the table
            self.last_plan = Decision(None, None, str(err))
            return FALLBACK_ACTION.copy()
        a, self.last_plan = _plan_to_action(self.options, boundary, cam)
        return a


class PrivilegedOracleAgent(Agent):
    """The planner on the true outline from ``info["object_polygon"]``: the upper bound.

    The outline is resampled into ``n_points`` evenly spaced boundary points (the cloud the
    planner searches). ``clearance_m`` defaults to 0.1 mm: the float32 action and the hull of
    the resampled cloud put contact fingers up to tens of micrometres inside the true object.
    """

    name = "privileged oracle"

    def __init__(self, *, method: str = "lemma1", region: float = 1.0, balance: str = "max_min",
                 clearance_m: float = 1e-4, require_complete: bool | str = "fallback",
                 n_points: int = 64,
                 finger_radius_m: float = DEFAULT_FINGER_RADIUS_M):
        super().__init__()
        if int(n_points) < 3:
            raise ValueError(f"n_points must be >= 3, got {n_points}")
        self.n_points = int(n_points)
        self.options = PlannerOptions(method=method, region=region, balance=balance,
                                      clearance_m=clearance_m, require_complete=require_complete,
                                      max_points=None, finger_radius_m=finger_radius_m)

    def true_outline(self, info: dict) -> np.ndarray:
        if "object_polygon" not in info:
            raise ValueError("PrivilegedOracleAgent needs info['object_polygon'] (the env's "
                             "reset info)")
        poly = np.asarray(info["object_polygon"], dtype=np.float64)
        mask = info.get("object_vertex_mask")
        if mask is not None:
            poly = poly[np.asarray(mask, dtype=bool)]
        return poly

    def act(self, observation, info: dict) -> np.ndarray:
        poly = self.true_outline(info)
        cloud = boundary_cloud(poly, self.n_points)
        a, self.last_plan = _plan_to_action(self.options, cloud, camera_from_info(info))
        return a
