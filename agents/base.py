"""The interface every agent shares, and the result of one decision.

An agent is anything with ``act(observation, info) -> action``: the observation and ``info`` of
the env's ``reset`` in, an action ``(6,)`` float32 in [-1, 1] out (three ``(x, y)`` image
points, see :mod:`cage_env.env`). :class:`Agent` is the small base class of the agents here;
``name`` labels them in tables, and ``last_decision`` holds the agent's own notes on its last
decision (a :class:`Decision`, for plots), or None (``last_plan`` is its deprecated old name).

>>> import numpy as np
>>> class Centre(Agent):
...     name = "centre"
...     def act(self, observation, info):
...         return np.zeros(6, np.float32)
>>> Centre().act(None, {}).tolist()
[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

__all__ = ["Agent", "Decision", "FALLBACK_ACTION", "agent_rng"]

# A placement far from the image centre in three directions: what an agent returns when it has
# nothing better (no object perceived, no caging triplet found). Image frame, [-1, 1].
FALLBACK_ACTION = np.array([0.0, -0.9, 0.78, 0.45, -0.78, 0.45], dtype=np.float32)


def agent_rng(rng, seed: int | None = 0) -> np.random.Generator:
    """An agent's randomness: ``rng`` when it is a ``numpy.random.Generator``,
    ``numpy.random.default_rng(seed)`` when it is None; a ``ValueError`` for anything else
    (a seed given as ``rng=0`` failed at the first ``act`` with an AttributeError).

    >>> agent_rng(None).integers(10) == np.random.default_rng(0).integers(10)
    np.True_
    >>> agent_rng(0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: rng must be a numpy.random.Generator (...) or None, got int
    """
    if rng is None:
        return np.random.default_rng(seed)
    if not isinstance(rng, np.random.Generator):
        raise ValueError(
            "rng must be a numpy.random.Generator (numpy.random.default_rng(seed)) or None, "
            f"got {type(rng).__name__}"
        )
    return rng


@dataclass(frozen=True, eq=False)
class Decision:
    """What an agent decided and what it saw on the way (for plots and debugging).

    Attributes
    ----------
    fingers : (3, 2) ndarray or None
        Planned finger positions, world frame, metres (None if the agent works in image space).
    boundary : (n, 2) ndarray or None
        The perceived (or true) object outline used, world frame, metres.
    note : str
        Why the fallback was used, or "".
    """

    fingers: np.ndarray | None = None
    boundary: np.ndarray | None = None
    note: str = ""


class Agent:
    """Base class: ``act(observation, info) -> action (6,) float32``.

    ``obs_mode`` is the env observation the agent wants (``"uint8"`` heights, the env
    default, or ``"depth_m"``); :func:`agents.evaluation.run_episodes` gives each agent the
    same seeded episodes in the mode it asks for (the scene and the sensor noise are the same;
    only the encoding differs).
    """

    name = "agent"
    obs_mode = "uint8"

    def __init__(self) -> None:
        self.last_decision: Decision | None = None

    @property
    def last_plan(self) -> Decision | None:
        """Deprecated name of ``last_decision`` (it holds a :class:`Decision`, not a plan)."""
        warnings.warn(
            "Agent.last_plan is deprecated; use Agent.last_decision",
            DeprecationWarning,
            stacklevel=2,
        )
        return self.last_decision

    @last_plan.setter
    def last_plan(self, decision: Decision | None) -> None:
        warnings.warn(
            "Agent.last_plan is deprecated; use Agent.last_decision",
            DeprecationWarning,
            stacklevel=2,
        )
        self.last_decision = decision

    def act(self, observation, info: dict) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r})"
