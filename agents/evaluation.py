"""Score agents on the same env episodes with the env's evaluator, and summarise.

Every agent gets the same episodes: one env per run, ``reset(seed=s)`` for the same list of
seeds (the object, its pose, the camera tilt and the sensor noise all follow the seed). Every
verdict and margin is the env's (:func:`analytic.evaluate` on the true object); this module
computes none itself.

>>> import gymnasium as gym, cage_env
>>> from agents import RandomAgent
>>> import numpy as np
>>> env = gym.make("ThreeFingerCage-v0", object_set="test")
>>> recs = run_episodes(RandomAgent(rng=np.random.default_rng(0)), env, [0, 1])
>>> len(recs), recs[0].seed
(2, 0)
>>> s = summarise("random", recs, recs)
>>> 0.0 <= s.success_rate <= 1.0
True
>>> env.close()
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

__all__ = [
    "AgentSummary",
    "EpisodeRecord",
    "PairedDifference",
    "agresti_min_interval",
    "episode_seeds",
    "mcnemar_exact",
    "paired_difference",
    "run_episodes",
    "same_scene",
    "summarise",
    "wilson_interval",
]


def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """Wilson score interval (95 % by default) of a binomial proportion.

    >>> lo, hi = wilson_interval(45, 50)
    >>> round(lo, 3), round(hi, 3)
    (0.786, 0.957)
    >>> wilson_interval(0, 0)
    (nan, nan)
    >>> wilson_interval(60, 50)
    Traceback (most recent call last):
    ...
    ValueError: successes must be an integer in [0, n] = [0, 50], got 60
    """
    if n < 0 or not 0 <= successes <= max(n, 0) or successes != int(successes):
        raise ValueError(f"successes must be an integer in [0, n] = [0, {n}], got {successes}")
    if n == 0:
        return float("nan"), float("nan")
    p = successes / n
    d = 1.0 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return float(max(0.0, c - h)), float(min(1.0, c + h))


class PairedDifference(NamedTuple):
    """One agent's success minus another's on the same episodes.

    ``only_first``: episodes the first agent cages and the second does not; ``only_second``
    the reverse; ``difference`` = (only_first - only_second) / episodes, a fraction;
    ``low``, ``high``: its 95% interval (Agresti and Min's adjusted Wald interval for matched
    proportions, see :func:`paired_difference`); ``p_value``: the exact two-sided McNemar test
    of equal success (:func:`mcnemar_exact`)."""

    episodes: int
    only_first: int
    only_second: int
    difference: float
    low: float
    high: float
    p_value: float


def paired_difference(first, second) -> PairedDifference:
    """Paired difference of two agents' successes ``first``, ``second`` ``(n,)`` bool, one
    entry per episode in the same order, with a 95% interval and the exact McNemar p.

    The interval is the Wald interval of the difference of matched proportions after adding
    1/2 to each of the four cells of the 2 x 2 table (Agresti and Min, Statistics in Medicine
    24, 2005, 729-740), which keeps its coverage near 95% when few episodes are discordant,
    where the plain Wald interval and a percentile bootstrap collapse (to [0, 0] with no
    discordant episode). In simulations of 200 episodes with 1-10% discordant (the tests) it
    covers 95-96% in the interior, and about 91% on the boundary where one agent never wins.
    With ``b`` and ``c`` the discordant counts plus 1/2 and ``N = n + 2``:
    ``d = (b - c) / N`` and ``se = sqrt((b + c) - (b - c)**2 / N) / N``, clipped to [-1, 1].
    Worked by hand: 4 of 300 episodes caged by the first agent alone and none by the second
    give ``b = 4.5``, ``c = 0.5``, ``N = 302``, ``d = 4 / 302 = 0.01325``,
    ``se = sqrt(5 - 16 / 302) / 302 = 0.00736``, so [-0.0012, +0.0277]: it holds 0, as the
    exact test's p = 0.125 says it should.

    >>> d = paired_difference([1] * 4 + [0] * 296, [0] * 300)
    >>> d.only_first, d.only_second, round(d.difference, 4), round(d.low, 4), round(d.high, 4)
    (4, 0, 0.0133, -0.0012, 0.0277)
    >>> d.p_value  # 2 * (1/2) ** 4
    0.125
    >>> same = paired_difference([1, 0], [1, 0])  # no discordant episode: p = 1, still a spread
    >>> same.p_value, same.low < 0.0 < same.high
    (1.0, True)
    """
    a = np.asarray(first)
    b = np.asarray(second)
    if a.ndim != 1 or a.shape != b.shape or len(a) == 0:
        raise ValueError(
            f"first and second must be equal, non-empty (n,) arrays, got {a.shape} and {b.shape}"
        )
    if not (np.isin(a, (0, 1)).all() and np.isin(b, (0, 1)).all()):
        raise ValueError("first and second must hold successes: booleans or 0/1")
    a, b = a.astype(bool), b.astype(bool)
    n = len(a)
    plus, minus = int(np.sum(a & ~b)), int(np.sum(~a & b))
    lo, hi = agresti_min_interval(plus, minus, n)
    return PairedDifference(n, plus, minus, (plus - minus) / n, lo, hi, mcnemar_exact(plus, minus))


def agresti_min_interval(
    only_first: int, only_second: int, n: int, z: float = 1.959964
) -> tuple[float, float]:
    """Agresti and Min's adjusted Wald interval (95% by default) of a difference of matched
    proportions from the discordant counts and the number of pairs ``n`` (see
    :func:`paired_difference`).

    >>> lo, hi = agresti_min_interval(0, 4, 200)
    >>> round(lo, 4), round(hi, 4)
    (-0.0413, 0.0017)
    """
    b, c, big = only_first + 0.5, only_second + 0.5, n + 2.0
    d = (b - c) / big
    se = np.sqrt(max((b + c) - (b - c) ** 2 / big, 0.0)) / big
    return float(max(-1.0, d - z * se)), float(min(1.0, d + z * se))


def mcnemar_exact(only_first: int, only_second: int) -> float:
    """Exact two-sided McNemar p of equal success from the discordant counts: twice the
    smaller binomial tail at 1/2, at most 1 (1 when both are 0).

    >>> mcnemar_exact(4, 0), mcnemar_exact(0, 4)  # 2 * (1/2)**4
    (0.125, 0.125)
    >>> mcnemar_exact(3, 3), mcnemar_exact(0, 0)
    (1.0, 1.0)
    """
    from math import comb

    k, m = min(only_first, only_second), only_first + only_second
    if m == 0:
        return 1.0
    tail = sum(comb(m, i) for i in range(k + 1)) / 2.0**m
    return float(min(1.0, 2.0 * tail))


@dataclass(frozen=True, eq=False)
class EpisodeRecord:
    """One episode of one agent. Lengths in metres, world frame; ``latency_s`` is the wall
    time of ``agent.act`` alone (seconds)."""

    seed: int
    object_name: str
    object_family: str
    success: bool
    valid: bool
    translational: bool
    margin_m: float
    latency_s: float
    action: np.ndarray  # (6,) env action frame
    fingers: np.ndarray  # (3, 2) world, metres (after clipping, from info)
    observation: np.ndarray | None = None  # (H, W) uint8, kept for the first few episodes
    polygon: np.ndarray | None = None  # (N, 2) true outline, world, metres (kept with obs)
    camera: dict | None = None
    #: robust success of the placement (the env's ``info["robust_success"]``, when the env
    #: runs with ``reward_mode="robust"``), else nan
    robust_success: float = float("nan")


@dataclass(frozen=True)
class AgentSummary:
    """The comparison's row for one agent (rates in [0, 1], margins in metres).

    ``margin_ratio``: mean over the episodes where both this agent and the privileged oracle
    succeed of (this agent's Exp. (5) margin / the oracle's). ``success_on_cageable``: success
    rate on the episodes where the privileged oracle succeeds.
    """

    name: str
    episodes: int
    success_rate: float
    success_on_cageable: float
    mean_margin_m: float
    margin_ratio: float
    invalid_rate: float
    median_latency_ms: float
    success_ci: tuple[float, float] = (float("nan"), float("nan"))  # Wilson 95 %
    robust_success: float = float("nan")  # mean over episodes, nan when not measured
    p95_latency_ms: float = float("nan")

    #: the column names of :meth:`row`
    HEADER = (
        "agent",
        "episodes",
        "success [95% CI]",
        "success on cageable",
        "success under 1 mm finger error",
        "mean margin of successes (mm)",
        "margin ratio to privileged",
        "invalid",
        "latency median / p95 (ms)",
    )

    def row(self) -> list[str]:
        def pct(x):
            return "n/a" if not np.isfinite(x) else f"{100 * x:.1f}%"

        mm = "n/a" if not np.isfinite(self.mean_margin_m) else f"{1000 * self.mean_margin_m:.2f}"
        ratio = "n/a" if not np.isfinite(self.margin_ratio) else f"{self.margin_ratio:.3f}"
        lo, hi = self.success_ci
        ci = "" if not np.isfinite(lo) else f" [{100 * lo:.1f}, {100 * hi:.1f}]"
        return [
            self.name,
            str(self.episodes),
            pct(self.success_rate) + ci,
            pct(self.success_on_cageable),
            pct(self.robust_success),
            mm,
            ratio,
            pct(self.invalid_rate),
            f"{self.median_latency_ms:.3g} / {self.p95_latency_ms:.3g}",
        ]


def episode_seeds(episodes: int, seed: int = 0) -> list[int]:
    """The reset seeds of the comparisons' fixed episodes (``experiments.compare`` and every
    table that reproduces its episodes): ``episodes`` ints drawn from ``seed``.

    >>> episode_seeds(3) == episode_seeds(5)[:3]
    True
    """
    return [int(s) for s in np.random.default_rng([seed, 2024]).integers(0, 2**31, episodes)]


def run_episodes(
    agent, env, seeds, *, keep_observations: int = 0, options: dict | None = None, view_env=None
) -> list[EpisodeRecord]:
    """Run ``agent`` for one step on each ``reset(seed=s)`` of ``env``; the first
    ``keep_observations`` records keep their uint8 observation, true outline and camera.

    ``view_env``: an env built with the same arguments but the ``obs_mode`` the agent wants;
    it is reset with the same seed (the same scene and noise), the agent acts on its
    observation, and the action is scored by ``env``; a ``ValueError`` when its reset shows
    another scene (object, pose or outline) than ``env``'s.
    """
    recs = []
    for k, seed in enumerate(seeds):
        obs, info = env.reset(seed=int(seed), options=options)
        seen, seen_info = obs, info
        if view_env is not None:
            seen, seen_info = view_env.reset(seed=int(seed), options=options)
            same_scene(info, seen_info, int(seed))
        t0 = time.perf_counter()
        action = agent.act(seen, seen_info)
        latency = time.perf_counter() - t0
        action = np.asarray(action, dtype=np.float32).reshape(6)
        _, _, _, _, out = env.step(action)
        keep = k < keep_observations
        mask = np.asarray(info["object_vertex_mask"], dtype=bool)
        recs.append(
            EpisodeRecord(
                seed=int(seed),
                object_name=str(info["object_name"]),
                object_family=str(info.get("object_family", "")),
                success=bool(out["is_success"]),
                valid=bool(out["valid"]),
                translational=bool(out["translational"]),
                margin_m=float(out["margin"]),
                latency_s=latency,
                action=action,
                fingers=np.asarray(out["fingers"], dtype=np.float64),
                observation=np.asarray(obs)[..., 0].copy() if keep else None,
                polygon=np.asarray(info["object_polygon"])[mask].copy() if keep else None,
                camera=info["camera"] if keep else None,
                robust_success=float(out.get("robust_success", np.nan)),
            )
        )
    return recs


def same_scene(info: dict, seen: dict, seed: int) -> None:
    """ValueError unless the view env's reset ``info`` ``seen`` shows the scene of ``info``
    (the same object, pose and outline), naming the episode's ``seed`` and what differs.

    >>> same_scene({"object_name": "egg"}, {"object_name": "egg"}, 3)
    >>> same_scene({"object_name": "egg"}, {"object_name": "box"}, 3)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: view_env shows another scene than env on seed 3 (its object_name differs): ...
    """
    for key in ("object_name", "object_pose", "object_polygon"):
        a, b = info.get(key), seen.get(key)
        same = np.array_equal(np.asarray(a), np.asarray(b)) if key != "object_name" else a == b
        if not same:
            raise ValueError(
                f"view_env shows another scene than env on seed {seed} (its {key} differs): "
                "build it with the same arguments, only obs_mode changed"
            )


def summarise(
    name: str, records: list[EpisodeRecord], reference: list[EpisodeRecord]
) -> AgentSummary:
    """The table row of ``records`` against the privileged oracle's ``reference`` records of
    the same seeds."""
    if [r.seed for r in records] != [r.seed for r in reference]:
        raise ValueError("records and reference must cover the same seeds in the same order")
    if not records:
        raise ValueError("no episodes to summarise")
    succ = np.array([r.success for r in records])
    ref = np.array([r.success for r in reference])
    m = np.array([r.margin_m for r in records])
    mref = np.array([r.margin_m for r in reference])
    both = succ & ref & (mref > 0)
    return AgentSummary(
        name=name,
        episodes=len(records),
        success_rate=float(succ.mean()),
        success_on_cageable=float(succ[ref].mean()) if ref.any() else float("nan"),
        mean_margin_m=float(m[succ].mean()) if succ.any() else float("nan"),
        margin_ratio=float(np.mean(m[both] / mref[both])) if both.any() else float("nan"),
        invalid_rate=float(np.mean([not r.valid for r in records])),
        median_latency_ms=float(1000 * np.median([r.latency_s for r in records])),
        success_ci=wilson_interval(int(succ.sum()), len(succ)),
        robust_success=float(np.mean([r.robust_success for r in records])),
        p95_latency_ms=float(1000 * np.percentile([r.latency_s for r in records], 95)),
    )


def family_success(records: list[EpisodeRecord]) -> dict[str, float]:
    """Success rate per object family."""
    fams = sorted({r.object_family for r in records})
    return {f: float(np.mean([r.success for r in records if r.object_family == f])) for f in fams}
