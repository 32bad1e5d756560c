""":class:`CheckedScorerAgent`: the scorer's best triplets, checked on the perceived outline.

A hybrid of the two kinds of agent in this project, in Dex-Net 2.0's manner (candidates from
one source, a ranking from another): the learned scorer proposes, the analytic evaluator
disposes.

1. The search of :class:`~agents.scorer.cem.ScorerCEMAgent` runs on the uint8 height image
   (the default observation, or the env's own encoding of a ``depth_m`` view,
   :func:`agents.frames.observation_uint8`) and keeps its ``candidates`` best triplets, each
   pushed outward as that agent pushes its choice. With an ``actor`` (the distilled one-pass
   actor of :mod:`agents.scorer.actor`), its hypotheses are candidates too: on validation
   episodes the two proposers fail on different shapes (``results/tune_check.md``).
2. The outline is perceived from the depth as :class:`~agents.oracle.OracleAgent` perceives
   it (:meth:`~agents.oracle.OracleAgent.segment`: metres fill the sensor's edge dropouts,
   so the agent asks for the ``depth_m`` view; ``obs_mode`` below).
3. Each candidate gets its robust success on the **perceived** outline,
   :func:`analytic.robust.robust_success_batch` at ``sigma_m`` (default
   :data:`CHECK_SIGMA_M`, 2 mm, chosen on validation episodes) on ``samples`` common draws.
   The winner is the candidate with the highest, ties broken by the larger perceived Exp. (5)
   margin and then the scorer (:data:`CHECK_TIE_BREAK`); when none is a
   cage of the perceived outline under any draw, the action is the scorer's best (with a
   note).
4. **Repair and refinement** (``refine_rounds > 0``, the default). When no candidate cages
   the perceived outline under any draw (most often a finger a few millimetres inside it),
   the candidates are pushed clear of it (:meth:`CheckedScorerAgent.repair`) and checked
   again. Then the ``refine_elites`` best checked candidates seed a short local search on
   the perceived outline, :func:`analytic.robust_search.refine_placements` (the robust
   planner's own refinement stage) on ``refine_samples`` common draws at ``refine_sigma_m``
   (32, :data:`REFINE_SAMPLES`),
   its children keeping ``refine_clearance_m`` (the depth oracle's 1 mm) to the outline,
   its survivors ranked by robust success and then by the larger perceived Exp. (5) margin,
   over every one of its 6 rounds (:data:`REFINE_ROUNDS`): once they hold, the later rounds
   widen them. The action is the best survivor that is a complete cage of the perceived
   outline at its nominal position (ties to the widest). The learned proposers bring the
   search to the right cage; the refinement centres the fingers in it, which the 64 x 64
   image cannot (``results/tune_check.md``).

It never sees the true object: the check is the project's one evaluator applied to what the
camera shows. What it costs and buys against the pure search and the depth oracle is in
``results/compare.md`` (``python -m experiments.compare``) and
``results/bench_agents.md``.

>>> import numpy as np
>>> from agents.scorer.model import ScorerNet
>>> agent = CheckedScorerAgent(ScorerNet(width=8, embed=16), rng=np.random.default_rng(0),
...                            iterations=2, population=32, candidates=8, samples=4)
>>> agent.obs_mode, agent.candidates, agent.refine_rounds, agent.refine_samples
('depth_m', 8, 6, 32)
"""

from __future__ import annotations

import math
import numbers
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import torch

from analytic.checks import check_count, check_metres, check_seed, is_finite_real
from analytic.frames import world_to_action

from ..base import FALLBACK_ACTION, Decision
from ..frames import DEFAULT_HEIGHT_RANGE_M, camera_from_info, observation_uint8, with_camera
from ..supervised.crop import canonical_crop
from .cem import ScorerCEMAgent, image_tensor
from .proposals import silhouette

if TYPE_CHECKING:
    from analytic import ConvexShape

__all__ = [
    "CHECK_ALONE_SIGMA_M",
    "CHECK_SIGMA_M",
    "CHECK_TIE_BREAK",
    "COMPETE_DRAWS",
    "COMPETE_DRAWS_DEFAULT",
    "COMPETE_FRESH_STREAM",
    "COMPETE_SAMPLES",
    "REFINE_RANK",
    "REFINE_ROUNDS",
    "REFINE_SAMPLES",
    "REFINE_UNTIL",
    "PLANNER_FALLBACK_BELOW",
    "PLANNER_FALLBACK_COMPETES",
    "CHECK_SAMPLES",
    "CheckResult",
    "CheckedScorerAgent",
    "Judgement",
    "NoOutlineError",
    "before_widening_kwargs",
    "check_pick",
    "check_robust",
    "check_alone_kwargs",
    "hybrid_kwargs",
    "judge_outline",
]

#: (metres) per-axis finger error of the check alone (no refinement, the ablation row of
#: ``experiments.compare``), chosen on validation episodes of the train families (``python
#: -m experiments.tune_check``, ``results/tune_check.md``: 1 mm 0.840, 2 mm 0.813, 3 mm 0.780
#: with 32 candidates), never on the test set. ``tune_check`` asks its later questions at it.
CHECK_ALONE_SIGMA_M = 0.001

#: (metres) per-axis finger error of the check and the refinement of the refined agent (the
#: class default; ``refine_sigma_m`` defaults to ``sigma_m``). 1 mm until the
#: ``beyond`` validation set (ranges beyond the test's, which no train-labelled model trains on)
#: chose 2 mm by the rule fixed before its first run (``python -m experiments.label_sets
#: --only choices``, ``results/validation_choices.md``, 300 episodes per set): beyond 0.647
#: against 0.603, train families 0.963 against 0.953, edge 0.930 against 0.903. Refining
#: alone at 2 mm (the check at 1 mm) gained nothing on beyond (0.600).
CHECK_SIGMA_M = 0.002
#: The check's common draws per candidate (``CheckedScorerAgent``'s ``samples`` default).
CHECK_SAMPLES = 16


#: Perceived robust success (the refinement's draws at :data:`CHECK_SIGMA_M`: 64 until the
#: draws rule, :data:`REFINE_SAMPLES`) below which the hybrid of
#: ``experiments.compare`` hands the decision to the depth oracle's planner
#: (``CheckedScorerAgent(fallback_below=...)``). 0.5 until then, chosen on 450 validation
#: episodes of the train families with the 1 mm check (``python -m experiments.tune_check``,
#: ``results/tune_check.md``; the rule: the fewest fallbacks among thresholds within two
#: episodes of the best). With the 2 mm check, the ``beyond`` rule fixed before its first run
#: (``python -m experiments.label_sets --only fallback``, ``results/validation_fallback.md``,
#: 300 episodes per set: at least 2 points over 0.5 on beyond, at most 1 lost on the train
#: families and edge, then the fewest fallbacks within 2 episodes of the best on beyond)
#: chose 0.95 with the 2000-step actor: beyond 0.843 against 0.813 at 0.5 (0.8: 0.833, 1:
#: 0.840), with the planner taking 76% of the beyond decisions. Rerun with the 4000-step
#: actor (the same episodes and rule), beyond gave 0.820 at 0.5, 0.843 at 0.8, 0.847 at 0.95
#: and 0.843 at 1; 0.8 is within 2 episodes of the best with the fewest fallbacks (the planner
#: takes 60% of the beyond decisions, 28% on edge and 17% on the train families), so the rule
#: now chooses 0.8.
PLANNER_FALLBACK_BELOW = 0.8

#: Whether the hybrid's planner competes with the refined choice (``fallback_competes``)
#: instead of replacing it. Chosen on the stand-in (the ``wide_proxy`` seed-0 models, whose
#: ranges ``beyond_near`` lies between, as the test ranges lie between the defaults'), by the
#: rule fixed before its run (``python -m experiments.label_sets --only compete``,
#: ``results/validation_compete.md``, 300 episodes per set): competing at 0.8 gave 0.973 /
#: 0.970 / 0.830 on train families / edge / beyond_near against 0.973 / 0.973 / 0.807 for the
#: plain hand-over (+2.3 on beyond_near; the planner's plan taken on 35% of the beyond_near
#: decisions instead of 53%), competing at 1 gave 0.977 / 0.970 / 0.827 (within 2 episodes:
#: the rule keeps 0.8), and the depth oracle alone 0.980 / 0.973 / 0.810. On a fresh draw
#: (``--object-seed 5``, ``results/validation_compete_object_seed5.md``) competing at 1 and on
#: every decision (``fallback_below=math.inf``) both fell 0.1 points under 0.8 on the mean of
#: the three sets, where the rule fixed before the run asked for +1: 0.8 is kept. Asked again
#: on the sub-pixel outline with remade stand-in models (``--only compete --out
#: results/subpixel``), both gained 7 episodes of 900 (+0.8 points) where the same rule asks
#: for 9: 0.8 is kept again.
PLANNER_FALLBACK_COMPETES = True


#: How the check and the refinement break ties between equally robust placements
#: (``tie_break``): ``"margin"``, the larger Exp. (5) margin on the perceived outline first.
#: It replaced ``"score"`` (the scorer's probability, and the refinement's ranking) by the
#: rule of ``experiments.refine_margin``, fixed before its run on catalogue seed 6 (200
#: episodes per set): the refined agent's margin ratio to the privileged robust oracle 0.754
#: / 0.723 / 0.714 against 0.701 / 0.685 / 0.680 on the train families / edge / beyond
#: (+0.042 on the mean, where 0.03 was asked), success +1, 0 and +1 episodes. That run came
#: before :func:`analytic.robust_search.refine_placements` returned its survivors best first
#: in every case; rerun after the fix, the same rule gives +0.027 (0.735 / 0.712 / 0.703
#: against 0.701 / 0.685 / 0.683) and **fails**. It stays as part of the widened refinement
#: below, which passed its own rule with it in both arms; under the widening it makes no
#: difference (``experiments.refine_margin --only widen_ties``, a diagnostic: margin ratio
#: 0.834 / 0.775 / 0.738 with ties to the score against 0.838 / 0.777 / 0.736, the same
#: successes).
CHECK_TIE_BREAK = "margin"

#: The refinement's rounds, when it stops and how it ranks its survivors (``refine_rounds``,
#: ``refine_until``, ``refine_rank``): 6 rounds, every one run, equally robust survivors
#: ranked by the larger Exp. (5) margin on the perceived outline, so that the rounds after the
#: survivors hold widen them. They replaced 4 rounds stopping once the best survivor holds,
#: ranked by score alone, by the rule of ``experiments.refine_margin --only widen_rule``, fixed
#: before its run on catalogue seed 7 (200 episodes per set,
#: ``results/refine_margin_widen_rule_object_seed7.md``): the refined agent's margin ratio to
#: the privileged robust oracle 0.838 / 0.777 / 0.736 against 0.773 / 0.708 / 0.675 on the
#: train families / edge / beyond (+0.065 on the mean, where 0.03 was asked; +0.079 against
#: 0.747 / 0.694 / 0.673 when rerun after refine_placements' best-first fix), its success -1,
#: +2 and +6 episodes, the hybrid's -2, -1 and -1 (at most 2 lost asked of each). Its cost:
#: 1.5 times the refined agent's median latency in the rule's first run (95 against 63 ms, on
#: the loaded machine), 1.3 times in ``experiments.bench_agents`` run alone (117.5 against
#: 88.8 ms).
REFINE_ROUNDS, REFINE_UNTIL, REFINE_RANK = 6, "rounds", "margin"

#: The refinement's common draws (``refine_samples``) and the competing fallback's
#: (``compete_samples``): 32 and 64. Before, both were the same 64. They changed by the rule
#: of ``experiments.refine_margin --only draws_rule2``, fixed before its run on catalogue
#: seed 9 (200 episodes per set, ``results/refine_margin_draws_rule2_object_seed9.md``): the
#: refined agent's margin ratio 0.901 / 0.815 / 0.826 against 0.850 / 0.783 / 0.777 on the
#: train families / edge / beyond (+0.044 on the mean, 0.03 asked), its success -2, -1 and +7
#: episodes, the hybrid's -2, -1 and +9 (at most 2 lost asked of each); its median latency
#: with two workers on the two cores 28.0 against 36.2 ms (the hybrid 31.3 against 45.4).
#: Fewer draws widen the cages: the survivors hold on all 32 sooner, so more of the widening
#: rounds rank them by margin. The comparison keeps 64: the first draws rule (both on 32,
#: seed 8) failed on the hybrid's edge set (-4 episodes), which the comparison on 64
#: recovered on the same episodes (``--only draws_compete``).
REFINE_SAMPLES, COMPETE_SAMPLES = 32, 64

#: Where the competing fallback's draws come from (``compete_draws``). ``"shared"``: the
#: refinement's stream ``default_rng([0, 3])``, whose first :data:`REFINE_SAMPLES` draws the
#: learned choice was refined on. At the depth oracle's 2 mm it is also the planner's own
#: search stream (``analytic.robust_search`` draws from ``default_rng([seed, k])``, k = 1-5,
#: seed 0; k = 3 the search, 64 draws), so the plan is scored on all 64 of the draws it was
#: refined on, the learned choice on 32 of its own: both scores are optimistic, the plan's
#: more. ``"fresh"``: :data:`COMPETE_FRESH_STREAM`, which no other part of the agent or the
#: planner draws from. A tuple of ints: that stream (the first rule's run used ``(0, 4)``,
#: which turned out to be the planner's final-choice stream). "shared" stays the default by
#: two rules of ``experiments.refine_margin``, each fixed before its run (at least 3 episodes
#: of 600 gained in sum, at most 2 lost per set): ``--only compete_fresh`` (seed 10, on
#: ``(0, 4)``) +0 in sum, ``--only compete_own`` (seed 11, on "fresh") -2 (the hybrid 0.960 /
#: 0.965 / 0.865 on the train families / edge / beyond against 0.965 / 0.965 / 0.870;
#: ``results/refine_margin_compete_own_object_seed11.md``). Both fail.
COMPETE_DRAWS = ("shared", "fresh")
COMPETE_DRAWS_DEFAULT = "shared"
#: The stream of ``compete_draws="fresh"``: ``default_rng([0, 6])`` (the planner's streams are
#: ``[seed, 1..5]``, the refinement's ``[0, 3]``, its seed ``[0, 1]``, the check's seed 0).
COMPETE_FRESH_STREAM = (0, 6)


def before_widening_kwargs() -> dict:
    """The refinement's keywords before the widening rule (:data:`REFINE_ROUNDS`): 4 rounds,
    stopping once the best survivor holds, survivors ranked by score alone, on the 64 draws
    of then (:data:`REFINE_SAMPLES`). The experiments whose questions were asked before it
    pin their rows to these.

    >>> before_widening_kwargs()
    {'refine_rounds': 4, 'refine_until': 'best', 'refine_rank': 'score', 'refine_samples': 64}
    """
    return dict(refine_rounds=4, refine_until="best", refine_rank="score", refine_samples=64)


def check_alone_kwargs() -> dict:
    """The keywords that make :class:`CheckedScorerAgent` the check alone of
    ``experiments.compare`` (its ablation row): 32 candidates at
    :data:`CHECK_ALONE_SIGMA_M`, no repair and no refinement.

    >>> check_alone_kwargs()
    {'candidates': 32, 'refine_rounds': 0, 'sigma_m': 0.001}
    """
    return dict(candidates=32, refine_rounds=0, sigma_m=CHECK_ALONE_SIGMA_M)


def hybrid_kwargs() -> dict:
    """The keywords that make :class:`CheckedScorerAgent` the hybrid of
    ``experiments.compare``: :data:`PLANNER_FALLBACK_BELOW` and
    :data:`PLANNER_FALLBACK_COMPETES`.

    >>> hybrid_kwargs()
    {'fallback_below': 0.8, 'fallback_competes': True}
    """
    return dict(fallback_below=PLANNER_FALLBACK_BELOW, fallback_competes=PLANNER_FALLBACK_COMPETES)


class Judgement(NamedTuple):
    """What :func:`judge_outline` perceives and scores: every candidate's perceived
    ``robust (K,)`` success, its perceived Exp. (5) ``margin (K,)`` (metres; None when not
    asked for), the candidates' fingers ``world (K, 3, 2)`` (world frame, metres), the
    perceived ``outline (n, 2)`` (world frame, metres) and the perceived ``shape``."""

    robust: np.ndarray  # (K,) in [0, 1]
    margin: np.ndarray | None  # (K,) metres
    world: np.ndarray  # (K, 3, 2) world frame, metres
    outline: np.ndarray  # (n, 2) world frame, metres
    shape: ConvexShape


def check_robust(shape, world: np.ndarray, sigma_m: float, samples: int) -> np.ndarray:
    """The check's ``(K,)`` robust success of fingers ``world (K, 3, 2)`` (world frame,
    metres) on ``shape``: ``samples`` common draws at ``sigma_m`` (metres), always the same
    draws (seed 0)."""
    from analytic.robust import robust_success_batch

    return robust_success_batch(shape, world, sigma_m, samples=samples, seed=0)


def judge_outline(
    perception,
    actions,
    observation,
    info: dict,
    *,
    sigma_m: float = CHECK_SIGMA_M,
    samples: int = CHECK_SAMPLES,
    with_margin: bool = True,
) -> Judgement:
    """The outline check's scores of ``actions (K, 6)`` (action frame): the outline that
    ``perception`` (an :class:`~agents.oracle.OracleAgent`, whose
    :meth:`~agents.oracle.OracleAgent.perceived_shape` reads ``observation`` and ``info``)
    perceives, and on it each candidate's :func:`check_robust` and, ``with_margin``, its
    Exp. (5) margin. :class:`NoOutlineError` (a ``ValueError``) when no outline is perceived.
    :meth:`CheckedScorerAgent.check` is this and :func:`check_pick`; so is the check's label
    of :func:`agents.scorer.choice.choice_data`."""
    from analytic.evaluator import exp5_margins
    from analytic.frames import actions_to_world

    a = np.asarray(actions, dtype=np.float32)
    if a.ndim != 2 or a.shape[1] != 6:
        raise ValueError(f"actions must be (K, 6) (the action frame), got shape {a.shape}")
    try:
        seg, shape = perception.perceived_shape(observation, info)
    except ValueError as err:  # nothing above the table, or no usable outline
        raise NoOutlineError(f"no outline to check on: {err}") from err
    world = actions_to_world(a, camera_from_info(info), clip=True)  # (K, 3, 2) metres
    robust = check_robust(shape, world, sigma_m, samples)
    margin = exp5_margins(shape, world) if with_margin else None  # (K,) metres
    return Judgement(robust, margin, world, seg.boundary, shape)


def check_pick(robust: np.ndarray, margin: np.ndarray | None, scores: np.ndarray) -> int:
    """The outline check's choice among ``K`` candidates: the highest ``robust (K,)``, ties
    to the larger ``margin (K,)`` (skipped when None), then to the higher ``scores (K,)``,
    then to the earlier.

    >>> check_pick(np.array([0.5, 1.0, 1.0]), np.array([0.0, 1e-3, 2e-3]), np.zeros(3))
    2
    >>> check_pick(np.array([0.5, 1.0, 1.0]), None, np.array([0.0, 0.2, 0.1]))
    1
    >>> check_pick(np.ones(3), np.zeros(3), np.array([0.1, 0.3, 0.3]))  # ties to the earlier
    1
    """
    cols = {"robust": robust, "scores": scores, **({} if margin is None else {"margin": margin})}
    cols = {k: np.asarray(v, dtype=np.float64) for k, v in cols.items()}
    k = len(cols["robust"]) if cols["robust"].ndim == 1 else -1
    for name, v in cols.items():
        if v.ndim != 1 or len(v) != k or k == 0:
            raise ValueError(
                f"robust, margin and scores must be 1-D of one length K >= 1, got {name} of "
                f"shape {v.shape} with robust of shape {cols['robust'].shape}"
            )
        if np.isnan(v).any():
            raise ValueError(f"{name} must hold no NaN, got {v}")
    keys = (-cols["scores"], -cols["robust"])
    if margin is not None:
        keys = (keys[0], -cols["margin"], keys[1])
    return int(np.lexsort(keys)[0])


class NoOutlineError(ValueError):
    """The observation shows no outline that the check can score candidates on."""


class CheckResult(NamedTuple):
    """Outcome of :meth:`CheckedScorerAgent.check`: the chosen candidate's ``index``, every
    candidate's perceived ``robust (K,)`` success, the candidates' fingers ``world (K, 3, 2)``
    (world frame, metres), the perceived ``outline (n, 2)`` (world frame, metres) and the
    perceived ``shape`` (an :class:`analytic.ConvexShape` with the env's finger radius)."""

    index: int
    robust: np.ndarray
    world: np.ndarray
    outline: np.ndarray
    shape: object


def _crop_actor(actor):
    from ..supervised.model import PlacementNet
    from ..supervised.policy import load_placement_net

    net = actor if isinstance(actor, PlacementNet) else None
    if net is None and isinstance(actor, (str, Path)):
        net = load_placement_net(actor)
    if net is None or not net.config.get("crop"):
        raise ValueError(
            "actor must be a distilled actor: a PlacementNet trained on crops "
            f"(agents.scorer.actor) or the path of one, got {type(actor).__name__}"
        )
    return net.eval()


class CheckedScorerAgent(ScorerCEMAgent):
    """:class:`~agents.scorer.cem.ScorerCEMAgent`'s search, then the check described above.

    Parameters beyond the search's: ``candidates`` (how many of the search's best triplets
    are checked, at most the ``4 elites`` it keeps; fewer when the search's pool holds fewer,
    e.g. with ``iterations=1`` and a small ``population``), ``samples`` and ``sigma_m`` (the
    check's draws and their per-axis standard deviation, metres), ``perception_kwargs``
    (passed to :func:`analytic.perception.segment_objects`), ``actor`` (optional: a distilled
    actor, a crop :class:`~agents.supervised.model.PlacementNet` or the path of one, whose
    hypotheses are checked too, after the search's triplets on ties; ``actor_views``: those of
    that many dihedral views of its crop, :meth:`~agents.supervised.model.PlacementNet.
    views_all`), and the refinement's
    ``refine_rounds`` (0: neither repair nor refinement), ``refine_elites``,
    ``refine_children`` (per survivor and round), ``refine_samples``, ``refine_sigma_m``
    (default ``sigma_m``), ``refine_clearance_m`` (default
    :data:`agents.oracle.DEPTH_CLEARANCE_M`), ``refine_until`` (``"best"``: stop once the
    best survivor holds on every draw; ``"all"``: once every survivor does; ``"rounds"``: run
    every round) and ``refine_rank`` (``"score"``: survivors ranked by robust success alone;
    ``"margin"``: equal scores ranked by the larger perceived Exp. (5) margin, so that with
    ``refine_until="rounds"`` the rounds after the survivors hold widen them),
    ``search`` (default True; False, an ablation that needs an ``actor``: the scorer's search
    is not run and the actor's hypotheses are the only candidates, in the actor's order, so
    the scorer is loaded but unused), and
    ``tie_break`` (:data:`CHECK_TIE_BREAK`, ``"margin"``: the check's ties and the
    refinement's go first to the larger Exp. (5) margin on the perceived outline, then to the
    higher scorer probability and the better-ranked survivor; ``"score"``: to those alone,
    the default before the rule of ``experiments.refine_margin``). The defaults (16
    candidates, 4 x 8 children a round on 64 draws, 1 mm clearance; then 4 rounds until the
    best holds) were chosen on 450 validation episodes of the train families (``python -m
    experiments.tune_check``), the check's and refinement's 2 mm (:data:`CHECK_SIGMA_M`) on
    the ``beyond`` validation set, the 6 widening rounds (:data:`REFINE_ROUNDS`,
    :data:`REFINE_UNTIL`, :data:`REFINE_RANK`) and the refinement's 32 draws with the
    comparison's 64 (:data:`REFINE_SAMPLES`, :data:`COMPETE_SAMPLES`) by rules of
    ``experiments.refine_margin``; never on the test set.

    After each :meth:`act`, ``last_score`` is the learned choice's perceived robust success:
    the refinement's score (the check's with ``refine_rounds=0``), 0 when no candidate cages
    the perceived outline, nan when there was no outline to check on.

    ``fallback_below`` (default None: never; else in (0, 1], or ``math.inf``: every decision
    that has an outline) makes it a hybrid with the
    analytic planner: when ``last_score`` is below it (so always when no candidate cages the
    perceived outline), the depth oracle's robust planner plans on the perceived outline
    instead (:meth:`agents.oracle.OracleAgent.plan_outline`, about as long as the depth
    oracle's whole decision, 20 ms median in ``results/bench_agents.md``).
    ``last_decision.note`` says when it did; ``fallbacks`` counts those decisions.
    ``fallback_competes=True`` (needs ``fallback_below``) makes the planner's plan compete
    instead of replace: at a fallback both the learned choice and the plan are scored on
    common draws (``compete_samples``, :data:`COMPETE_SAMPLES`, None: the refinement's own
    ``refine_samples``; at ``compete_sigma_m``, default None: ``refine_sigma_m``; on the
    perceived outline, as executed: through the action frame), and the plan is taken unless
    the learned choice scores more than ``compete_lead`` (default 0: strictly) higher.
    ``compete_draws`` (:data:`COMPETE_DRAWS_DEFAULT`, :data:`COMPETE_DRAWS`): ``"shared"``
    draws them from the refinement's stream, which at the depth oracle's 2 mm is the
    planner's search stream too (both scores optimistic: the learned choice was refined on
    their first ``refine_samples``, the plan on all 64); ``"fresh"`` from
    :data:`COMPETE_FRESH_STREAM`, which neither was chosen on; a tuple of ints, that stream.
    ``planner_wins`` counts the decisions the planner's plan was taken on: every fallback in
    the plain hand-over, those the plan won when it competes. ``planner_sigma_m`` (default
    None: the depth oracle's :data:`agents.oracle.DEPTH_SIGMA_M`) is the planner's robust
    finger error.

    ``obs_mode = "depth_m"``: the observation it asks the evaluation for; a uint8 observation
    also works (perception then reads the dropouts as table and sees a smaller outline).
    Unlike :class:`~agents.oracle.OracleAgent`, it does not test whether the object touches
    the image border: a cut object is checked on its visible outline, which can overrate
    candidates.
    """

    name = "scorer + CEM + outline check"
    obs_mode = "depth_m"

    def __init__(
        self,
        net,
        *,
        candidates: int = 16,
        samples: int = CHECK_SAMPLES,
        sigma_m: float = CHECK_SIGMA_M,
        perception_kwargs: dict | None = None,
        actor=None,
        actor_views: int = 1,
        refine_rounds: int = REFINE_ROUNDS,
        refine_elites: int = 4,
        refine_children: int = 8,
        refine_samples: int = REFINE_SAMPLES,
        refine_sigma_m: float | None = None,
        refine_clearance_m: float | None = None,
        refine_until: str = REFINE_UNTIL,
        refine_rank: str = REFINE_RANK,
        tie_break: str = CHECK_TIE_BREAK,
        search: bool = True,
        fallback_below: float | None = None,
        fallback_competes: bool = False,
        compete_samples: int | None = COMPETE_SAMPLES,
        compete_sigma_m: float | None = None,
        compete_lead: float = 0.0,
        compete_draws: str = COMPETE_DRAWS_DEFAULT,
        planner_sigma_m: float | None = None,
        **search_kwargs,
    ) -> None:
        super().__init__(net, **search_kwargs)
        sigma_m = check_metres("sigma_m", sigma_m, positive=True)
        self.refine_rounds = check_count("refine_rounds", refine_rounds, 0)
        self.refine_elites = check_count("refine_elites", refine_elites, 1)
        self.refine_children = check_count("refine_children", refine_children, 1)
        self.refine_samples = check_count("refine_samples", refine_samples, 1)
        rs = sigma_m if refine_sigma_m is None else refine_sigma_m
        rs = check_metres("refine_sigma_m", rs, positive=True)
        from ..oracle import DEPTH_CLEARANCE_M, OracleAgent

        rc = DEPTH_CLEARANCE_M if refine_clearance_m is None else refine_clearance_m
        self.refine_sigma_m = rs
        self.refine_clearance_m = check_metres("refine_clearance_m", rc)
        from analytic.robust import finger_errors

        # the refinement's common draws (S, 3, 2) metres: the same every decision
        self._refine_eps = finger_errors(rs, self.refine_samples, np.random.default_rng([0, 3]))
        cs = self.refine_samples if compete_samples is None else compete_samples
        try:  # a whole number, as the refinement's counts (64.0 too)
            cs = check_count("compete_samples", cs, 1)
        except ValueError:
            raise ValueError(
                f"compete_samples must be None or an integer >= 1, got {cs!r}"
            ) from None
        self.compete_samples = int(cs)
        csig = self.refine_sigma_m if compete_sigma_m is None else compete_sigma_m
        if not (is_finite_real(csig) and csig > 0):
            raise ValueError(
                f"compete_sigma_m must be None or a finite number > 0 metres, got {csig!r}"
            )
        self.compete_sigma_m = float(csig)
        lead = compete_lead
        if not (is_finite_real(lead) and 0 <= lead < 1):
            raise ValueError(f"compete_lead must be a number in [0, 1), got {lead!r}")
        self.compete_lead = float(lead)
        stream = COMPETE_FRESH_STREAM if compete_draws == "fresh" else compete_draws
        if isinstance(stream, tuple):
            stream = check_seed("compete_draws", list(stream), generator=True)
        elif compete_draws != "shared":
            raise ValueError(
                f"compete_draws must be one of {COMPETE_DRAWS} or a tuple of ints >= 0 (a "
                f"stream's seed), got {compete_draws!r}"
            )
        self.compete_draws = compete_draws
        # the competing fallback's draws (C, 3, 2) metres. "shared": from the refinement's
        # stream, so the first refine_samples of them are the draws the learned choice was
        # refined on (its own when C and the sigma equal its own); "fresh" or a tuple: the
        # stream named, independent of the refinement's, the check's and the planner's
        if compete_draws != "shared":
            self._compete_eps = finger_errors(
                self.compete_sigma_m, self.compete_samples, np.random.default_rng(stream)
            )
        elif cs == self.refine_samples and self.compete_sigma_m == self.refine_sigma_m:
            self._compete_eps = self._refine_eps
        else:
            self._compete_eps = finger_errors(
                self.compete_sigma_m, self.compete_samples, np.random.default_rng([0, 3])
            )
        from analytic.robust_search import REFINE_RANKS, REFINE_UNTILS

        if refine_until not in REFINE_UNTILS:
            raise ValueError(f"refine_until must be one of {REFINE_UNTILS}, got {refine_until!r}")
        if refine_rank not in REFINE_RANKS:
            raise ValueError(f"refine_rank must be one of {REFINE_RANKS}, got {refine_rank!r}")
        self.refine_until, self.refine_rank = refine_until, refine_rank
        if tie_break not in ("score", "margin"):
            raise ValueError(f"tie_break must be 'score' or 'margin', got {tie_break!r}")
        self.tie_break = tie_break
        fb = fallback_below
        real = isinstance(fb, numbers.Real) and not isinstance(fb, (bool, np.bool_))
        if fb is not None and not (
            (real and fb == math.inf) or (is_finite_real(fb) and 0.0 < fb <= 1.0)
        ):
            raise ValueError(
                f"fallback_below must be None, a number in (0, 1] or math.inf, got {fb!r}"
            )
        self.fallback_below = None if fb is None else float(fb)
        if not isinstance(fallback_competes, bool):
            raise ValueError(f"fallback_competes must be True or False, got {fallback_competes!r}")
        if fb == math.inf and not fallback_competes:
            raise ValueError(
                "fallback_below=math.inf needs fallback_competes=True (the plain hand-over on "
                "every decision is the depth oracle itself, at the learned agent's cost too)"
            )
        if fallback_competes and fb is None:
            raise ValueError(
                "fallback_competes=True needs fallback_below (a number in (0, 1] or math.inf)"
            )
        self.fallback_competes = fallback_competes
        self.actor = None if actor is None else _crop_actor(actor)
        # the actor's hypotheses on this many dihedral views of its crop (PlacementNet.views_all)
        if self.actor is None and actor_views != 1:
            raise ValueError(f"actor_views needs an actor, got actor_views={actor_views!r}")
        self.actor_views = 1 if self.actor is None else self.actor.check_views(actor_views)
        if not isinstance(search, bool):
            raise ValueError(f"search must be True or False, got {search!r}")
        if not search and self.actor is None:
            raise ValueError("search=False needs an actor: its hypotheses are the only candidates")
        self.search = search
        try:  # a whole number, as the refinement's counts (16.0 too)
            k = check_count("candidates", candidates, 1)
        except ValueError:
            k = None
        if k is None or k > 4 * self.elites:
            raise ValueError(
                f"candidates must be an integer in [1, 4 elites = {4 * self.elites}], "
                f"got {candidates!r}"
            )
        self.samples = check_count("samples", samples, 1)
        self.candidates, self.sigma_m = k, sigma_m
        planner = {}  # the fallback planner's options: the depth oracle's, or its sigma
        if planner_sigma_m is not None:
            planner["sigma_m"] = check_metres("planner_sigma_m", planner_sigma_m, positive=True)
        self._perception = OracleAgent(perception_kwargs=perception_kwargs, **planner)
        self.fallbacks = 0
        self.planner_wins = 0
        self.last_score = float("nan")

    def check(self, actions, scores, observation, info: dict) -> CheckResult:
        """Robust success on the perceived outline of candidate ``actions (K, 6)`` (action
        frame) whose scorer probabilities are ``scores (K,)``, and the index chosen: the
        highest robust success, ties to the higher score (with ``tie_break="margin"``, first
        to the larger perceived margin): :func:`judge_outline`, then :func:`check_pick`.
        :class:`NoOutlineError` (a ``ValueError``) when no outline is perceived;
        ``ValueError`` for mismatched inputs."""
        a = np.asarray(actions, dtype=np.float32).reshape(-1, 6)
        sc = np.asarray(scores, dtype=np.float64).reshape(-1)
        if len(sc) != len(a):
            raise ValueError(f"{len(a)} actions but {len(sc)} scores")
        j = judge_outline(
            self._perception,
            a,
            observation,
            info,
            sigma_m=self.sigma_m,
            samples=self.samples,
            with_margin=self.tie_break == "margin",
        )
        best = check_pick(j.robust, j.margin, sc)
        return CheckResult(best, j.robust, j.world, j.outline, j.shape)

    def repair(self, chk: CheckResult) -> CheckResult:
        """When no candidate cages the perceived outline (most often a finger a few
        millimetres inside it, or a translational cage one rotation escapes), the candidates
        with every finger pushed clear of the outline by 1 and 2 ``refine_sigma_m``
        (:func:`analytic.robust_search.push_clear`), checked as :meth:`check` checks: a
        :class:`CheckResult` over the ``2 K`` pushed copies (ties to the earlier, so to the
        scorer's order and the smaller push)."""
        from analytic.robust_search import push_clear

        world = np.concatenate(
            [push_clear(chk.shape, chk.world, c * self.refine_sigma_m) for c in (1.0, 2.0)]
        )
        robust = check_robust(chk.shape, world, self.sigma_m, self.samples)
        return chk._replace(index=int(np.argmax(robust)), robust=robust, world=world)

    def refine(self, chk: CheckResult) -> tuple[np.ndarray, float]:
        """A local search on the perceived outline around the checked winners:
        :func:`analytic.robust_search.refine_placements` from the ``refine_elites`` best
        candidates (``refine_rounds`` rounds of ``refine_children`` children each, steps of
        ``2 refine_sigma_m`` shrinking by 0.6, children at least ``refine_clearance_m`` from
        the outline, scored on ``refine_samples`` common draws at ``refine_sigma_m``, stopping
        early as ``refine_until`` says). Returns
        the best fingers ``(3, 2)`` (world frame, metres) that are a complete cage of the
        perceived outline at their nominal position, and their score; the check's winner when
        no survivor is (or with ``refine_rounds=0``)."""
        from analytic.evaluator import complete_verdicts
        from analytic.robust_search import refine_placements

        win = chk.world[chk.index]
        if self.refine_rounds == 0:
            return win, float(chk.robust[chk.index])
        order = np.argsort(-chk.robust, kind="stable")
        order = [chk.index] + [int(i) for i in order if i != chk.index and chk.robust[i] > 0]
        pop = chk.world[order[: self.refine_elites]]
        ref = refine_placements(
            chk.shape,
            pop,
            self._refine_eps,
            np.random.default_rng([0, 1]),
            step=2.0 * self.refine_sigma_m,
            children=self.refine_children,
            rounds=self.refine_rounds,
            clearance=self.refine_clearance_m,
            until=self.refine_until,
            rank=self.refine_rank,
        )
        ok, margin = complete_verdicts(chk.shape, ref.fingers, with_margin=True)
        if not ok.any():
            return win, float(chk.robust[chk.index])
        k = int(np.flatnonzero(ok)[0])  # survivors are best first
        if self.tie_break == "margin":  # of the complete ones as good as the best, the widest
            tied = np.flatnonzero(ok & (ref.score >= ref.score[k]))
            k = int(tied[np.argmax(margin[tied])])
        return ref.fingers[k], float(ref.score[k])

    def proposals(self, img: np.ndarray, sil) -> tuple[np.ndarray, np.ndarray, float]:
        """The candidates of the uint8 image ``img (H, W)`` with silhouette ``sil``: actions
        ``(K, 6)`` (the search's best, pushed, then the actor's hypotheses; with
        ``search=False`` the actor's alone), their tie-break scores ``(K,)`` (the scorer's
        probability; -inf for the actor's), and the search's best predicted robust success
        (nan without the search)."""
        x, crop = image_tensor(img), None
        if self.actor is not None:  # the actor's crop, made once: the scorer reads it too
            with torch.inference_mode():
                crop = canonical_crop(x)
        if not self.search:  # the ablation: the actor's hypotheses alone, in its order
            with torch.inference_mode():  # (V K, 3, 2) action frame
                hyp = self.actor.place_all(x, views=self.actor_views, crop=crop)[0]
            acts = hyp.numpy().astype(np.float32).reshape(-1, 6)
            return acts, np.full(len(acts), -np.inf), float("nan")
        res = self._search(img, sil, keep=self.candidates, x=x, crop=crop)
        cands = self._pushed(res.elites, sil, img)  # (K, 3, 2) action frame
        scores = np.asarray(res.elite_scores, dtype=np.float64)
        if self.actor is not None:
            with torch.inference_mode():  # (V K, 3, 2) action frame
                hyp = self.actor.place_all(x, views=self.actor_views, crop=crop)[0]
            cands = np.concatenate([cands, hyp.numpy().astype(np.float64)])
            scores = np.concatenate([scores, np.full(len(hyp), -np.inf)])
        return cands.reshape(-1, 6).astype(np.float32), scores, res.score

    def act(self, observation, info: dict) -> np.ndarray:
        """The checked choice; :data:`agents.base.FALLBACK_ACTION` (and a note) when the image
        shows no object; the scorer's best (and a note) when no outline is perceived or no
        candidate cages it."""
        try:  # built once: the check, refinement and fallback read it
            info = with_camera(info)
        except ValueError:  # no usable camera: left to the steps that need one, as before
            pass
        hr = tuple(info.get("height_range_m", DEFAULT_HEIGHT_RANGE_M))
        img = observation_uint8(observation, info, hr)
        sil = silhouette(img)
        self.last_score = float("nan")
        if sil.empty:
            self.last_decision = Decision(note="no object seen in the image: fallback action")
            return FALLBACK_ACTION.copy()
        actions, scores, predicted = self.proposals(img, sil)
        try:
            chk = self.check(actions, scores, observation, info)
        except NoOutlineError as err:  # no outline to check on: the scorer's choice
            self.last_decision = Decision(
                note=f"outline check skipped ({err}); predicted robust success {predicted:.2f}"
            )
            return actions[0]
        repaired = self.refine_rounds > 0 and chk.robust[chk.index] <= 0.0
        if repaired:
            chk = self.repair(chk)
        if chk.robust[chk.index] <= 0.0:
            note = "no candidate cages the perceived outline"
            self.last_score = 0.0
            if self.fallback_below is not None:
                return self._fall_back(chk, info, note, actions[0])
            first = (
                f"the scorer's best (predicted robust success {predicted:.2f})"
                if self.search
                else "the actor's first hypothesis"
            )
            self.last_decision = Decision(note=f"{note}; {first}")
            return actions[0]
        b = chk.index
        if repaired:
            k = b % len(actions)
            source = f"candidate {k + 1} of {len(actions)} pushed clear of the outline"
        else:
            source = f"candidate {b + 1} of {len(actions)}, from " + (
                "the actor" if not np.isfinite(scores[b]) else "the search"
            )
        note = f"perceived robust success {chk.robust[b]:.2f} ({source})"
        if self.refine_rounds == 0:
            fingers, score, action = chk.world[b], float(chk.robust[b]), actions[b]
        else:
            fingers, score = self.refine(chk)
            note = f"{note}; refined on the outline: {score:.2f}"
            action = np.clip(world_to_action(fingers, camera_from_info(info)), -1.0, 1.0)
        self.last_score = score
        if self.fallback_below is not None and score < self.fallback_below:
            return self._fall_back(
                chk,
                info,
                f"{note}, below {self.fallback_below:g}"
                if self.fallback_below <= 1.0
                else f"{note}; the planner asked on every decision",
                action,
                Decision(fingers, chk.outline, note),
            )
        self.last_decision = Decision(fingers, chk.outline, note)
        return action

    def _fall_back(
        self,
        chk: CheckResult,
        info: dict,
        why: str,
        learned: np.ndarray,
        kept: Decision | None = None,
    ) -> np.ndarray:
        """The depth oracle's planner on the perceived outline of ``chk``, noting ``why``;
        with ``fallback_competes``, the learned ``(6,)`` action (action frame) instead when it
        scores more than ``compete_lead`` higher on the comparison's draws
        (:meth:`compete_scores`; its decision ``kept``, when given)."""
        self.fallbacks += 1
        action, decision = self._perception.plan_outline(chk.outline, info)
        plan = decision.note or "a robust cage of the perceived outline"
        if self.fallback_competes:
            mine, theirs = self.compete_scores(chk.shape, learned, action, info)
            if self.keeps_learned(mine, theirs):
                self.last_decision = replace(
                    kept or Decision(None, chk.outline, why),
                    note=f"{why}; kept over the planner's plan ({mine:.2f} against {theirs:.2f})",
                )
                return np.asarray(learned, dtype=np.float32).copy()
            plan = f"{plan}; {theirs:.2f} against the learned {mine:.2f}"
        self.planner_wins += 1
        self.last_decision = replace(decision, note=f"{why}: the planner's fallback ({plan})")
        return action

    def keeps_learned(self, mine: float, theirs: float) -> bool:
        """Whether the competing fallback keeps the learned choice, whose score on the
        comparison's draws is ``mine``, over the plan's ``theirs``: when it leads by more than
        ``compete_lead`` (0: strictly higher).

        >>> from agents.scorer.model import ScorerNet
        >>> agent = CheckedScorerAgent(ScorerNet(width=4, embed=8), compete_lead=0.05)
        >>> agent.keeps_learned(0.9, 0.85), agent.keeps_learned(0.9, 0.8)
        (False, True)
        """
        return mine > theirs + self.compete_lead

    def compete_scores(self, shape, learned, planned, info: dict) -> tuple[float, float]:
        """Robust success of the ``learned`` and ``planned`` ``(6,)`` actions (action frame,
        each mapped to the world as the env executes it) on ``shape`` (the perceived outline),
        on the competing fallback's draws (``compete_samples`` at ``compete_sigma_m``): the
        two numbers a competing fallback compares."""
        from analytic.frames import actions_to_world
        from analytic.robust import complete_fraction

        pair = [np.asarray(x, dtype=np.float32) for x in (learned, planned)]
        if any(x.shape != (6,) or not np.isfinite(x).all() for x in pair):
            raise ValueError(
                "learned and planned must be finite (6,) actions (action frame), got shapes "
                f"{pair[0].shape} and {pair[1].shape}"
            )
        world = actions_to_world(np.stack(pair), camera_from_info(info), clip=True)
        mine, theirs = complete_fraction(shape, world, self._compete_eps)
        return float(mine), float(theirs)
