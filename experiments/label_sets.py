"""Does a wider label distribution generalise, and do the validation sets rank the choices as
the test set does? Two tables, neither on the test set.

The learned agents fail most on the test set's held-out parameter ranges, which lie beyond the
train ranges on the side of narrower cages (``cage_env.objects``). Three validation sets probe
that without the test set (:class:`agents.scorer.train.Validation`, ``object_seed=1``):

- fresh train-family shapes (the training curves' episodes);
- the ``edge`` set: the harder edge of each train range, the side the test ranges lie on, a
  validation set held out inside the train ranges the way the test set is held out beside
  them;
- the ``beyond`` set: ranges beyond the test's, between them and the hard set's, which no
  train-labelled model trains on (the ``wide`` models, the defaults since the stand-in below,
  do).

**The label sets** (``results/label_sets.md``, on the train families and edge): ``models/train/``
holds the models whose labels are "train" objects (``models/`` until the stand-in below moved
the defaults; the tables of this module made before name them ``models/``); ``models/`` holds
those of the same recipes on "wide" objects (the train ranges and the beyond ranges, never
the test ranges; ``agents/hyperparams/{scorer,actor}_wide.yml``). For every training seed found
in both folders, it runs the scorer's search, the checked and refined search (the checked agent's
defaults, with its seed's actor) and the distilled actor. The beyond set is left out of this
table: the wide models train there. The test-set rows of the wide models come from
``python -m experiments.compare`` (at the time, ``--models models/wide``, with 2000-step wide
actors).

**The choices** (``results/validation_choices.md``, on all three sets): the options of the
choices that the train-family validation made (the actor's inflation, the checked agent's
check and refinement, the hybrid's fallback threshold), with the train-labelled seed-0
models. The rule for the beyond set, fixed before its first run: an option replaces the
default when it beats it by at least 2 points on ``beyond`` and loses no more than 1 point on
the train families and on ``edge``; otherwise the default stays.

**The fallback** (``results/validation_fallback.md``, on all three sets): the hybrid's
thresholds (those of ``experiments.tune_check``) at the checked agent's defaults, the
refinement that the rule above leaves, and the depth oracle alone. Its rule, fixed before its
first run: a threshold replaces the default 0.5 when it beats it by at least 2 points on
``beyond`` and loses no more than 1 point on the train families and on ``edge``; among the
thresholds that pass, the one with the fewest fallbacks on ``beyond`` within 2 episodes of the
best.

**The label-set rule** (fixed before the first run with ``--object-seed 2``, after the
``object_seed=1`` table had favoured the wide labels at 2 mm, and after the wide models'
test rows had been seen): on fresh validation episodes (``--object-seed 2``: shapes and
episode seeds that no earlier choice has seen, :class:`agents.scorer.train.Validation`), the
wide labels replace the train labels as the defaults when the checked and refined agent (the
agent of the scorer's target) with wide labels beats the one with train labels, in mean
success over the training seeds, by at least 1 point on the train families and by at least 1
point on ``edge``. Otherwise the train labels stay. The plain search and the actor do not
enter the rule: the actor follows the label set, retrained at the adopted recipe (the wide
actor was trained at 2000 steps, the train one at 4000); their rows are reported.
:func:`label_verdict` applies the rule to the table's means. Outcome
(``results/label_sets_object_seed2.md``, 3 seeds, 300 episodes per set): the wide refined
agent 0.942 / 0.953 against 0.929 / 0.948 (train families / edge), +1.3 and +0.6 points, so
the train labels stay. On the tuning episodes (``object_seed=1``) the same models had given
+2.1 and +1.2; the wide actor (2000 steps) is behind on both (0.740 / 0.708 against 0.794 /
0.781).

**The actor's views in the check** (``results/validation_actor_views.md``, on all three
sets, ``--only actor_views``): the checked and refined agent at its defaults, with the actor's
8 hypotheses (one view) against its 32 of 4 dihedral views (``actor_views=4``, the views that
passed the actor's own rule in ``experiments.tune_actor``), train-labelled seed-0 models. Rule,
fixed before its run and the same as the choices': 4 views replace 1 when they gain at least
2 points on ``beyond`` and lose no more than 1 point on the train families and on ``edge``.
Outcome: 4 views 0.960 / 0.930 / 0.673 against 0.953 / 0.930 / 0.660 (train families / edge
/ beyond), +1.3 points on beyond, short of 2, so the check keeps the actor's one view.

**The wide labels' stand-in** (``results/label_sets_proxy.md``, ``--only proxy``, on the
train families, ``edge`` and ``beyond_near``). The label-set rule's sets lie on the train side
of the test ranges, so they cannot show what wide labels do *between* their two ranges, which is
where the test ranges lie. To ask that without the test set, ``beyond`` is split in two halves
(:mod:`cage_env.objects`): ``beyond_near``, next to the test ranges (13-14 sides, smallest
angle 22.5-25 deg, aspect 1.25-1.375, corners 60-70 %, egg width 0.79-0.82), a validation set,
and ``beyond_far``, the other half. The ``wide_proxy`` labels draw, with equal odds, a family's
train range or its beyond_far range, so that beyond_near lies between their ranges as the test
ranges lie between the wide labels'. The models: the committed recipes on those labels, seed 0
(``python -m agents.scorer.labels --object-set wide_proxy --out
data/scorer_labels_wide_proxy.npz``; ``python -m agents.scorer.train --model scorer --seed 0
--params labels:data/scorer_labels_wide_proxy.npz object_set:wide_proxy --out
runs/wide_proxy/train/scorer``; ``python -m agents.scorer.train --model actor --seed 0 --scorer
runs/wide_proxy/train/scorer/scorer.pt --params labels:data/scorer_labels_wide_proxy.npz --out
runs/wide_proxy/train/actor``; linked as ``runs/wide_proxy/{scorer,actor}/seed0.pt``), against
the train-labelled seed-0 models (``models/train/``). Rule, fixed before its first run, in the
choices' form: for each agent, the wide_proxy labels pass when they gain at least 2 points on
beyond_near and lose at most 1 point on the train families and on edge (:func:`proxy_verdict`;
300 episodes per set). What follows from it: if the checked and refined agent (the agent of
the scorer's target) passes, wide labels are taken to generalise between their ranges, and the
wide labels replace the train labels as the defaults (the wide actor retrained at the
committed 4000-step recipe); if it fails, the train labels stay. The wide models' test rows
had been seen before this stand-in was built, which is why the decision rests on it and not on
them. The search's and the actor's rows are judged and reported; they do not move the
defaults alone. Outcome (seed 0, 300 episodes per set; train labels against wide_proxy, train
families / edge / beyond_near): the checked and refined agent 0.943 / 0.933 / 0.647 against
0.973 / 0.943 / 0.753 (+3.0, +1.0, **+10.7**: passes); the search 0.647 / 0.567 / 0.223
against 0.683 / 0.567 / 0.337 (+3.7, 0, +11.3: passes); the actor 0.833 / 0.750 / 0.283
against 0.803 / 0.750 / 0.440 (-3.0, 0, +15.7: fails, by its loss on the train families).
So the wide labels replace the train labels as the defaults, and the wide actor's recipe
(``agents/hyperparams/actor_wide.yml``) takes the committed 4000 steps.

**The planner competing** (``results/validation_compete.md``, ``--only compete``, on the
stand-in's sets and models: the train families, ``edge`` and ``beyond_near``, with
``runs/wide_proxy/{scorer,actor}/seed0.pt``, as the defaults are the wide recipes and beyond
is in their range). The hybrid hands a weak refined choice to the depth oracle's planner
whatever the planner's plan scores; ``CheckedScorerAgent(fallback_competes=True)`` scores both
on the refinement's draws (64 at 2 mm on the perceived outline) and keeps the learned choice
when it scores strictly higher. Rows: the hybrid at 0.8 (the default), competing at 0.8,
competing at 1 (the planner runs on every decision below a perfect score), and the depth
oracle alone. Rule, fixed before its run and in the choices' form: a competing row replaces
the default when it gains at least 2 points on ``beyond_near`` and loses at most 1 point on
the train families and on ``edge``; of two that pass, the better on ``beyond_near``, ties
within 2 episodes to 0.8 (fewer planner runs). What follows from a pass: the hybrid of
``experiments.compare`` (and ``bench_agents``) competes at the passing threshold; from a
fail, it stays as it is. Outcome (train families / edge / beyond_near): the hybrid at 0.8
0.973 / 0.973 / 0.807; competing at 0.8 0.973 / 0.970 / 0.830 (**+2.3**, 7 episodes, and
-0.3 on edge: passes; the planner's plan taken on 35% of the beyond_near decisions where it
was asked on 53%); competing at 1 0.977 / 0.970 / 0.827 (+2.0: passes, within 2 episodes of
0.8, so 0.8 is kept); the depth oracle alone 0.980 / 0.973 / 0.810. So the hybrid competes
at 0.8 (:data:`agents.scorer.checked.PLANNER_FALLBACK_COMPETES`).

**Competing on every decision, on a fresh draw** (``--only compete --object-seed 5``,
``results/validation_compete_object_seed5.md``; catalogue seed 5 was never drawn before).
On test the competing curve (``experiments.fallback_tradeoff``) rose from 92.2% at 0.8 to
93.0% at 1 and 93.4% when the planner is asked on every decision, but a test figure does not
choose, and on seed 1 competing at 1 tied 0.8. The fresh draw asks it with the same models,
sets and 300 episodes per set, and a row for ``always`` (``fallback_below=math.inf``: the
planner's plan competes on every decision that has an outline; a tie goes to the plan). Rule,
fixed before its run: the change concerns every set alike (how often the planner competes,
not a range), so it is judged on the mean over the three sets: a row replaces competing at
0.8 when its mean success is at least 1 point higher (9 of the 900 episodes) and it loses at
most 1 point on each set; of two that pass, the higher mean, ties within 3 episodes of 900
to the fewer planner runs (1 before always). What follows from a pass: the hybrid of
``experiments.compare`` and ``bench_agents`` competes at the passing threshold
(:data:`~agents.scorer.checked.PLANNER_FALLBACK_BELOW`) and ``compare`` reruns on test; from
a fail, it stays at 0.8. Outcome (train families / edge / beyond_near, mean): competing at
0.8 0.953 / 0.977 / 0.833, 0.921; competing at 1 0.953 / 0.970 / 0.837, 0.920; always
0.953 / 0.970 / 0.837, 0.920 (the same successes as at 1, with the plan taken on 73-85% of
the decisions instead of 47-64%); the plain hand-over at 0.8 0.953 / 0.973 / 0.830; the
depth oracle alone 0.947 / 0.967 / 0.833, 0.916. Neither row gains on the mean (-0.1): both
**fail**, and the hybrid stays competing at 0.8. On this draw it is at or above the depth
oracle on every set (+0.6, +1.0 and 0 points), and the test curve's rise past 0.8 does not
carry to fresh episodes.

**The sub-pixel outline for every perceiving agent** (``--only perception``,
``results/validation_perception.md``, on the stand-in's sets and seed-0 models). Perceived
from the default depth observation at 64 px, the half-height crossing
(``segment_objects(subpixel=True)``) puts the outline closer to the true one than the crack
outline does (``experiments.perception_error``: 95% of the points within 2.9 mm against 3.7
mm, median -0.05 against -0.38 mm), yet every perceiving agent plans on the crack outline.
Rows: the depth oracle and the competing hybrid at 0.8, each on the crack outline (the
default) and on the sub-pixel one. Rule, fixed before its run: the change concerns every set
alike, so it is judged on the mean over the three sets: the sub-pixel outline becomes the
default perception (:data:`agents.oracle.PERCEPTION_DEFAULTS`, which the checked, cleared
and hybrid agents use too) when it lifts the depth oracle's mean by at least 1 point (9 of
the 900 episodes), loses the depth oracle at most 1 point on each set, and loses the hybrid
at most 1 point on its mean. What follows from a pass: the default changes and ``compare``
reruns on test; from a fail, the crack outline stays. Outcome (train families / edge /
beyond_near, mean; the perception of that commit, with the rim closing): the depth oracle
0.980 / 0.967 / 0.807, 0.918 on the crack outline and 0.980 / 0.980 / 0.847, **0.936** on
the sub-pixel one (+1.8 points, and no set loses; its valid placements 0.937 to 0.977 on
beyond_near); the hybrid 0.927 and 0.928. It **passes**: the sub-pixel outline is the
default perception.

**The planner competing more often, on the sub-pixel outline** (``--only compete --out
results/subpixel``, ``results/subpixel/validation_compete.md``; the stand-in's sets and seed-0
models, ``object_seed=1``). With the sub-pixel outline the depth oracle's plans got better
(test 93.2% to 96.0%) more than the hybrid (92.7% to 94.1%), which keeps its learned choice on
about 70% of the decisions, and the test curve no longer reaches the oracle at any threshold.
So the compete table is asked again at the new perception, with its five rows. Rule, fixed
before its run and in the form of the fresh-draw rule above (the change concerns every set
alike): a row replaces competing at 0.8 when its mean success over the three sets is at least
1 point higher (9 of the 900 episodes) and it loses at most 1 point on each set; of two that
pass, the higher mean, ties within 3 episodes of 900 to the fewer planner runs. What follows
from a pass: the hybrid competes at the passing threshold
(:data:`~agents.scorer.checked.PLANNER_FALLBACK_BELOW`) and ``compare`` reruns on test; from
a fail, it stays at 0.8. The stand-in's models were git-ignored and lost with a machine
before the run, so they were remade by the commands above, unchanged (labels 616 s, scorer
244 s, actor 278 s plus its 9 s teacher, on a faster machine than before); the perception
rule's row of the competing hybrid, 0.977 / 0.970 / 0.837 with the stand-in before, is
0.980 / 0.967 / 0.837 with the remade one. Outcome (train families / edge / beyond_near,
episodes of 900): competing at 0.8 0.980 / 0.967 / 0.837, 835; competing at 1 0.987 / 0.970 /
0.850, 842; always 0.987 / 0.970 / 0.850, 842 (the same successes, the plan taken on 74-85%
of the decisions instead of 40-60%); the plain hand-over at 0.8 0.977 / 0.977 / 0.827, 834;
the depth oracle alone 0.980 / 0.980 / 0.847, 842. Competing at 1 and always gain 7 episodes
of 900 (+0.8 points on the mean), where the rule asks for 9: both **fail**, and the hybrid
stays competing at 0.8. The depth oracle alone is 7 episodes above the hybrid here too, as
on test.

**The actor's 4 views in the hybrid's check, on the stand-in** (``--only
actor_views_proxy --object-seed 31``, ``results/validation_actor_views_proxy_object_seed31.md``;
catalogue seed 31 was never drawn before). On test the outline check choosing among the default
actor's 32 hypotheses of 4 dihedral views cages 75.1% against 69.7% among its 8 of one view
(``agents.scorer.checked_actor.CheckedActorAgent``, ``results/compare.md``), and the competing
hybrid is 1.4 points under the depth oracle. The question above asked for the 4 views with the
train-labelled models on ``beyond``, past their ranges; this one asks it between the ranges, on
the stand-in's seed-0 models (``runs/wide_proxy/{scorer,actor}/seed0.pt``) and sets (the train
families, ``edge``, ``beyond_near``). Rows: the competing hybrid at its defaults
(:func:`agents.scorer.checked.hybrid_kwargs`) with the actor's hypotheses of 1 view (8, the
default) and of 4 (32), and the refined agent (no fallback) the same, reported and not judged.
Rule, fixed before its run, in the choices' form: the 4 views replace the one in the check of
the refined agent and the hybrid when the hybrid gains at least 2 points on ``beyond_near`` and
loses at most 1 point on the train families and on ``edge``. What follows from a pass:
``experiments.compare`` and ``bench_agents`` run both agents with ``actor_views=4``, and compare
reruns on test and hard; from a fail, the check keeps the actor's one view. The stand-in's models
were remade for it by the commands above on this stop's code (labels 80 s, scorer 304 s, actor
415 s, alone). Outcome (train families / edge / beyond_near): the hybrid with 4 views 0.960 /
0.943 / 0.863 against 0.957 / 0.940 / 0.847 with one, **+1.6 points on beyond_near** (5
episodes of 300, where the rule asks for 6) and +0.3 on each other set, so it **fails** and the
check keeps one view. The refined agent, reported: 0.953 / 0.927 / 0.833 against 0.943 / 0.923
/ 0.813 (+1.0, +0.4, +2.0). The 4 views lost on no set for either agent, at 2-3 ms more a
decision in that run (two workers on the cores).

``python -m experiments.label_sets`` (``--episodes``, default 300 per set; ``--only
labels|choices|fallback|actor_views|compete|perception|actor_views_proxy``; ``--object-seed``,
the validation
catalogue, default 1; another seed suffixes the files' names with ``_object_seed<N>``;
``--only proxy``: the stand-in, only when asked, as its models are not committed;
``--workers``, processes that share the choices' rows; ``--smoke``: untrained nets, 3
episodes)
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

import numpy as np

from analytic.checks import positive_int
from analytic.files import atomic_write_text, out_folder

from . import ROOT, results_dir

__all__ = [
    "AGENTS",
    "PROXY_FOLDERS",
    "PROXY_SETS",
    "RULE_AGENT",
    "RULE_POINTS",
    "label_verdict",
    "main",
    "proxy_verdict",
]


#: The learned agents compared (names of :data:`experiments.compare.LEARNED`).
AGENTS = (
    "scorer + CEM",
    "scorer + CEM + outline check + refinement",
    "distilled actor",
)

#: Label set -> models folder (relative to the repository).
FOLDERS = {"train": "models/train", "wide": "models"}
#: The agent that the label-set rule judges, and the margin it needs on every set (points).
RULE_AGENT, RULE_POINTS = AGENTS[1], 1.0
#: The stand-in's label set -> models folder (``runs/wide_proxy`` is made by the commands in
#: the module's docstring; it is not committed).
PROXY_FOLDERS = {"train": "models/train", "wide_proxy": "runs/wide_proxy"}
#: The stand-in's validation sets: the two of the train ranges, and beyond's near half.
PROXY_SETS = ("train", "edge", "beyond_near")
#: The stand-in's rule: the gain on beyond_near it needs, the loss it allows elsewhere (points).
PROXY_GAIN, PROXY_LOSS = 2.0, 1.0


def label_verdict(means: dict) -> str:
    """The label-set rule (the module's docstring) on ``means``: label set -> {validation set
    -> mean success, a fraction}. "wide" when wide beats train by at least
    :data:`RULE_POINTS` on every set, else "train".

    >>> train = {"train": 0.94, "edge": 0.93}
    >>> label_verdict({"train": train, "wide": {"train": 0.96, "edge": 0.94}})
    'wide'
    >>> label_verdict({"train": train, "wide": {"train": 0.99, "edge": 0.935}})  # edge +0.5
    'train'
    """
    if (
        set(means) != set(FOLDERS)
        or set(means["train"]) != set(means["wide"])
        or not means["train"]
    ):
        raise ValueError(
            f"means must map {sorted(FOLDERS)} to the same non-empty sets, got {means!r}"
        )
    gains = [100 * (means["wide"][st] - means["train"][st]) for st in means["train"]]
    return "wide" if all(g >= RULE_POINTS - 1e-9 for g in gains) else "train"


def proxy_verdict(means: dict) -> str:
    """The stand-in's rule (the module's docstring) on ``means``: label set -> {validation
    set -> success, a fraction}, with the sets of :data:`PROXY_SETS`. "wide_proxy" when it
    beats train by at least :data:`PROXY_GAIN` points on beyond_near and loses at most
    :data:`PROXY_LOSS` on each other set, else "train".

    >>> train = {"train": 0.95, "edge": 0.93, "beyond_near": 0.70}
    >>> proxy_verdict({"train": train, "wide_proxy": {"train": 0.94, "edge": 0.93,
    ...                                               "beyond_near": 0.72}})
    'wide_proxy'
    >>> proxy_verdict({"train": train, "wide_proxy": {"train": 0.935, "edge": 0.95,
    ...                                               "beyond_near": 0.75}})  # train -1.5
    'train'
    """
    if (
        not isinstance(means, dict)
        or set(means) != set(PROXY_FOLDERS)
        or any(not isinstance(m, dict) or set(m) != set(PROXY_SETS) for m in means.values())
    ):
        raise ValueError(
            f"means must map {sorted(PROXY_FOLDERS)} to {{set: success}} over {PROXY_SETS}, "
            f"got {means!r}"
        )
    gain = {st: 100 * (means["wide_proxy"][st] - means["train"][st]) for st in PROXY_SETS}
    ok = gain["beyond_near"] >= PROXY_GAIN - 1e-9 and all(
        gain[st] >= -PROXY_LOSS - 1e-9 for st in PROXY_SETS if st != "beyond_near"
    )
    return "wide_proxy" if ok else "train"


def _smoke_models(out: Path, folders_of: dict = FOLDERS) -> dict:
    """Untrained scorer and actor files under ``out/<label set>`` for every label set of
    ``folders_of`` (the smoke run's models)."""
    import torch

    from agents.scorer.model import ScorerNet, save_scorer
    from agents.supervised import PlacementNet
    from agents.supervised.policy import save_placement_net

    folders = {}
    for k, label_set in enumerate(folders_of):
        torch.manual_seed(k)
        d = out / label_set
        save_scorer(ScorerNet(width=4, embed=8), d / "scorer" / "seed0.pt", {})
        net = PlacementNet(width=4, features_dim=8, hypotheses=4, crop=True)
        save_placement_net(net, d / "actor" / "seed0.pt", {})
        folders[label_set] = d
    return folders


def _models(out: Path, smoke: bool, folders_of: dict = FOLDERS) -> dict:
    """Label set -> models folder of ``folders_of``: the smoke run's untrained models under
    ``out`` (:func:`_smoke_models`), else the folders in the repository."""
    if smoke:
        return _smoke_models(out / "label_sets_models", folders_of)
    return {k: ROOT / v for k, v in folders_of.items()}


def _checked_agent(models: Path, *, smoke: bool, **kw):
    """:class:`~agents.scorer.checked.CheckedScorerAgent` with ``models``' seed-0 scorer and
    actor, a fresh ``rng`` of seed 0 and the keywords ``kw`` (a short search in a smoke
    run)."""
    from agents.scorer.checked import CheckedScorerAgent

    search = dict(iterations=2, population=32) if smoke else {}
    return CheckedScorerAgent(
        models / "scorer" / "seed0.pt",
        rng=np.random.default_rng(0),
        actor=models / "actor" / "seed0.pt",
        **kw,
        **search,
    )


def _stand_in_agent(fallback: dict | None, models: Path, *, smoke: bool, **overrides):
    """The agent of a compete or perception row: with ``fallback`` None the depth oracle
    alone, else :func:`_checked_agent` with the fallback's keywords (``fallback_below``,
    ``fallback_competes``); either with the keywords ``overrides``."""
    from agents.oracle import OracleAgent

    if fallback is None:
        return OracleAgent(**overrides)
    return _checked_agent(models, smoke=smoke, **fallback, **overrides)


def _choices(models: Path, *, smoke: bool):
    """(choice, option, agent) of the choices that the train-family validation made, with
    ``models``' seed-0 scorer and actor: the actor's inflation, the checked agent's check and
    refinement, and the planner fallback's threshold (at both refinements)."""
    from agents.supervised import SupervisedAgent

    for inflate in (0.0, 0.02):
        agent = SupervisedAgent(models / "actor" / "seed0.pt", inflate=inflate)
        yield "actor's inflation", f"{inflate:g}", agent
    one = dict(sigma_m=0.001)  # check and refinement at 1 mm, the default before beyond
    for option, kw in (
        ("check alone (32 + actor)", dict(candidates=32, refine_rounds=0, **one)),
        ("checked and refined at 1 mm (the default before the beyond set)", one),
        ("refined at 1.5 mm", dict(refine_sigma_m=0.0015, **one)),
        ("refined at 2 mm", dict(refine_sigma_m=0.002, **one)),
        ("checked and refined at 2 mm", dict(sigma_m=0.002)),
    ):
        yield "checked agent", option, _checked_agent(models, smoke=smoke, **kw)
    for refine, kw in (
        ("checked and refined at 1 mm", one),
        ("refined at 2 mm", dict(refine_sigma_m=0.002, **one)),
    ):
        for below in (0.5, 1.0):
            agent = _checked_agent(models, smoke=smoke, fallback_below=below, **kw)
            yield "planner fallback below", f"{below:g} ({refine})", agent


def _fallbacks(models: Path, *, smoke: bool):
    """(threshold, agent) of the hybrid at the checked agent's defaults
    (:data:`agents.scorer.checked.CHECK_SIGMA_M`), for every threshold of
    ``experiments.tune_check``, and the depth oracle alone (every decision to the planner)."""
    from agents.oracle import OracleAgent

    from .tune_check import FALLBACK_THRESHOLDS

    for below in FALLBACK_THRESHOLDS[:1] if smoke else FALLBACK_THRESHOLDS:
        yield f"{below:g}", _checked_agent(models, smoke=smoke, fallback_below=below)
    yield "- (depth oracle alone)", OracleAgent()


#: The competing fallback's rows: (threshold, competes); None: the depth oracle alone;
#: ``math.inf``: the planner asked on every decision (added for the fresh draw of seed 5).
COMPETE_OPTIONS = ((0.8, False), (0.8, True), (1.0, True), (math.inf, True), None)


def _compete_options(smoke: bool) -> tuple:
    """The rows of the compete table: all of :data:`COMPETE_OPTIONS`, or two in a smoke run."""
    return COMPETE_OPTIONS[:2] if smoke else COMPETE_OPTIONS


def _compete_agent(option, models: Path, *, smoke: bool):
    """(row label, agent) of one of :data:`COMPETE_OPTIONS` with ``models``' seed-0 scorer
    and actor at the checked agent's defaults."""
    if option is None:
        return "- (depth oracle alone)", _stand_in_agent(None, models, smoke=smoke)
    below, competes = option
    fallback = dict(fallback_below=below, fallback_competes=competes)
    agent = _stand_in_agent(fallback, models, smoke=smoke)
    label = "always" if below == math.inf else f"{below:g}"
    return label + (", competing" if competes else ""), agent


def _compete_row(job) -> str:
    """The table row of option ``i``: success, validity, and per set the fractions of all
    decisions on which the planner was asked and on which its plan was taken."""
    i, models, smoke, episodes, object_seed = job
    import torch

    torch.set_num_threads(1)
    label, agent = _compete_agent(_compete_options(smoke)[i], models, smoke=smoke)

    def counts() -> tuple[int, int]:  # (decisions asked of the planner, plans taken)
        if not hasattr(agent, "fallbacks"):  # the depth oracle: every decision
            return total, total
        return agent.fallbacks, agent.planner_wins

    asked, won, recs, total = [], [], {}, 0
    for st, val in _validations(episodes, object_seed, PROXY_SETS).items():
        before = counts()
        recs[st] = val.records(agent)
        total += len(recs[st])
        after = counts()
        asked.append((after[0] - before[0]) / len(recs[st]))
        won.append((after[1] - before[1]) / len(recs[st]))
    succ, valid, lat = _summary(recs)
    return _print_row([label], (*succ.values(), *valid.values(), *asked, *won), lat)


#: The perception table's rows: (agent, sub-pixel outline); the agents are the depth oracle
#: and the competing hybrid of ``experiments.compare`` with the stand-in's seed-0 models.
PERCEPTION_OPTIONS = (
    ("depth oracle", False),
    ("depth oracle", True),
    ("competing hybrid at 0.8", False),
    ("competing hybrid at 0.8", True),
)


def _perception_row(job) -> str:
    """The table row of :data:`PERCEPTION_OPTIONS`' option ``i``: success and validity per set,
    and their means over the sets."""
    i, models, smoke, episodes, object_seed = job
    import torch

    from agents.scorer.checked import hybrid_kwargs

    torch.set_num_threads(1)
    kind, subpixel = PERCEPTION_OPTIONS[i]
    fallback = None if kind == "depth oracle" else hybrid_kwargs()
    perception = {"subpixel": subpixel}
    agent = _stand_in_agent(fallback, models, smoke=smoke, perception_kwargs=perception)
    succ, valid, lat = _measure(_validations(episodes, object_seed, PROXY_SETS), agent)
    cells = (*succ.values(), np.mean(list(succ.values())), *valid.values())
    return _print_row([kind, "sub-pixel" if subpixel else "crack"], cells, lat)


#: The check's actor views compared (``CheckedScorerAgent(actor_views=...)``).
ACTOR_VIEWS_OPTIONS = (1, 4)
#: The stand-in's actor-views rows: (agent, actor views); the agents are the competing hybrid
#: of ``experiments.compare`` (judged) and the refined agent without the fallback (reported).
ACTOR_VIEWS_PROXY_OPTIONS = (
    ("competing hybrid at 0.8", 1),
    ("competing hybrid at 0.8", 4),
    ("checked and refined", 1),
    ("checked and refined", 4),
)


def _views_proxy_row(job) -> str:
    """The table row of :data:`ACTOR_VIEWS_PROXY_OPTIONS`' option ``i`` on the stand-in's
    sets: success and validity per set, and the median latency."""
    i, models, smoke, episodes, object_seed = job
    import torch

    from agents.scorer.checked import hybrid_kwargs

    torch.set_num_threads(1)
    kind, views = ACTOR_VIEWS_PROXY_OPTIONS[i]
    fallback = hybrid_kwargs() if kind.startswith("competing") else {}
    agent = _checked_agent(models, smoke=smoke, actor_views=views, **fallback)
    return _row(kind, f"{views}", _measure(_validations(episodes, object_seed, PROXY_SETS), agent))


def _views_row(job) -> str:
    """The table row of the checked and refined agent with the actor on ``views`` views."""
    views, models, smoke, episodes, object_seed = job
    import torch

    torch.set_num_threads(1)
    agent = _checked_agent(models, smoke=smoke, actor_views=views)
    label = "checked and refined at 2 mm (the defaults)"
    return _row(label, f"{views}", _measure(_validations(episodes, object_seed), agent))


def _measure(vals: dict, agent) -> tuple[dict, dict, float]:
    """Success and validity per validation set, and median latency (ms), of ``agent``."""
    return _summary({st: v.records(agent) for st, v in vals.items()})


def _summary(recs: dict) -> tuple[dict, dict, float]:
    """Success and validity per set of the records ``recs`` (set -> records), and their
    median latency (ms)."""
    succ = {st: float(np.mean([r.success for r in rs])) for st, rs in recs.items()}
    valid = {st: float(np.mean([r.valid for r in rs])) for st, rs in recs.items()}
    lat = float(np.median([r.latency_s for rs in recs.values() for r in rs]) * 1e3)
    return succ, valid, lat


def _means_block(succ: dict, sets, proxy: bool = False) -> list[str]:
    """The table's lines of mean success over seeds, per agent and label set, and the rule's
    verdict (the label-set rule, or with ``proxy`` the stand-in's rule, per agent).
    ``succ``: (agent, label set) -> list of {set -> success} (one per seed)."""
    from agents.scorer.train import Validation

    judged = "every agent" if proxy else "the second agent"
    lines = [
        "",
        f"Mean success over the seeds found (the rule judges {judged}):",
        "",
        "| agent | labels | seeds | " + " | ".join(Validation.TITLES[st] for st in sets) + " |",
        "|---|---|---|" + "---|" * len(sets),
    ]
    means = {}  # agent -> label set -> {set -> mean success}
    for (base, label_set), runs in succ.items():
        m = {st: float(np.mean([r[st] for r in runs])) for st in sets}
        means.setdefault(base, {})[label_set] = m
        cells = " | ".join(f"{m[st]:.3f}" for st in sets)
        lines.append(f"| {base} | {label_set} | {len(runs)} | {cells} |")
    folders = PROXY_FOLDERS if proxy else FOLDERS
    other = [k for k in folders if k != "train"][0]
    for base, m in means.items():
        if len(m) < len(folders) or not (proxy or base == RULE_AGENT):
            continue
        gains = ", ".join(
            f"{Validation.TITLES[st]} {100 * (m[other][st] - m['train'][st]):+.1f}" for st in sets
        )
        rule = (
            f"{other} passes at +{PROXY_GAIN:g} or more on beyond near, -{PROXY_LOSS:g} or "
            "better on the others"
            if proxy
            else f"wide replaces train at +{RULE_POINTS:g} point or more on every set"
        )
        verdict = proxy_verdict(m) if proxy else label_verdict(m)
        lines += [
            "",
            f"The rule for {base} ({rule}): {other} against train, {gains} points; "
            f"verdict: **{verdict}**.",
        ]
    print("\n".join(lines), flush=True)
    return lines


def _head(sets) -> str:
    from agents.scorer.train import Validation

    titles = [Validation.TITLES[st] for st in sets]
    cols = [f"success, {t}" for t in titles] + [f"valid, {t}" for t in titles]
    return "| " + " | ".join(cols) + " | median ms |"


def _threshold_head(what, sets) -> list[str]:
    """Header and separator of a table whose rows are a threshold, then each of ``what`` on
    every set of ``sets``, then the median latency."""
    from agents.scorer.train import Validation

    cols = [f"{w}, {Validation.TITLES[st]}" for w in what for st in sets]
    return [
        "| fall back below | " + " | ".join(cols) + " | median ms |",
        "|" + "---|" * (len(cols) + 2),
    ]


def _two_column_head(first: str, second: str, sets) -> list[str]:
    """Header and separator of a table whose rows are :func:`_row`'s."""
    return [f"| {first} | {second} " + _head(sets), "|---|---|" + "---|" * (2 * len(sets) + 1)]


def _row(first: str, second: str, measured) -> str:
    succ, valid, lat = measured
    return _print_row([first, second], (*succ.values(), *valid.values()), lat)


def _print_row(labels, values, lat: float) -> str:
    """Print and return the table row of the cells ``labels``, then ``values`` (fractions, to
    3 places), then the median latency ``lat`` (ms)."""
    row = "| " + " | ".join([*labels, *(f"{x:.3f}" for x in values)]) + f" | {lat:.1f} |"
    print(row, flush=True)
    return row


def _validations(episodes: int, object_seed: int = 1, sets: tuple | None = None) -> dict:
    """The validation sets ``sets`` (default the three of ``Validation.SETS``) of ``episodes``
    each, built once per process (their envs are kept)."""
    from agents.scorer.train import Validation, kept_validation

    return {st: kept_validation(episodes, st, object_seed) for st in sets or Validation.SETS}


def _choice_row(job) -> str:
    """The table row of choice ``i`` (a worker's job: its agent is built in the worker)."""
    i, models, smoke, episodes, object_seed = job
    import torch

    torch.set_num_threads(1)
    choice, option, agent = list(_choices(models, smoke=smoke))[i]
    return _row(choice, option, _measure(_validations(episodes, object_seed), agent))


def _fallback_row(job) -> str:
    """The table row of threshold ``i``, with the planner's share of the decisions per set."""
    i, models, smoke, episodes, object_seed = job
    import torch

    torch.set_num_threads(1)
    below, agent = list(_fallbacks(models, smoke=smoke))[i]
    share, recs = [], {}
    for st, val in _validations(episodes, object_seed).items():
        before = getattr(agent, "fallbacks", None)
        recs[st] = val.records(agent)
        share.append(1.0 if before is None else (agent.fallbacks - before) / len(recs[st]))
    succ, valid, lat = _summary(recs)
    return _print_row([below], (*succ.values(), *valid.values(), *share), lat)


def _label_rows(folders: dict, sets, episodes: int, seed: int, seeds: int, proxy=False):
    """The table's rows of every learned agent of :data:`AGENTS` found in both ``folders``
    (label set -> models folder), per seed and label set, on ``sets``, then the means and
    the rule's verdict (:func:`_means_block`)."""
    from agents.scorer.train import Validation
    from experiments.compare import is_other_seed, learned_agents, seed_name

    vals = {st: Validation(episodes, st, seed) for st in sets}
    found = {k: learned_agents(d, seeds=seeds) for k, d in folders.items()}
    # A seed is compared only where both label sets have it.
    names = [seed_name(b, k) for b in AGENTS for k in range(seeds)]
    pairs = [n for n in names if all(n in f for f in found.values())]
    if not pairs:
        raise SystemExit(f"no learned agent in all of {', '.join(map(str, folders.values()))}")
    pairs.sort(key=is_other_seed)
    lines = _two_column_head("agent", "labels", sets)
    succ = {}  # (agent, label set) -> [success per set] of every seed
    for name in pairs:
        for label_set in folders:
            measured = _measure(vals, found[label_set][name])
            lines.append(_row(name, label_set, measured))
            base = name.split(" (seed ")[0]
            succ.setdefault((base, label_set), []).append(measured[0])
    return lines + _means_block(succ, sets, proxy=proxy)


def _pooled_table(path: Path, lines, tail, fn, keys, job: tuple, workers: Workers) -> Path:
    """Write ``lines``, then ``fn``'s row of every job ``(key, *job)`` (on ``workers``),
    then ``tail``, to ``path``."""
    rows = workers.map(fn, [(k, *job) for k in keys])
    return atomic_write_text(path, "\n".join([*lines, *rows, *tail]) + "\n")


class Workers:
    """``n`` spawned worker processes, started on first use and shared by every table of a
    run (each start imports torch, MuJoCo and the agents again); ``n == 1`` runs every job in
    this process. A context manager: leaving it normally waits for the workers, leaving it
    on an exception (Ctrl-C included) stops them at once.

    >>> with Workers(1) as w:
    ...     w.map(abs, [-1, 2])
    [1, 2]
    """

    def __init__(self, n: int):
        self.n, self._pool = n, None

    def map(self, fn, jobs) -> list:
        """``fn`` of every job, in order."""
        if self.n == 1:
            return [fn(j) for j in jobs]
        if self._pool is None:
            import multiprocessing as mp

            self._pool = mp.get_context("spawn").Pool(self.n)
        return self._pool.map(fn, jobs, chunksize=1)

    def __enter__(self) -> Workers:
        return self

    def __exit__(self, kind, value, tb) -> None:
        if self._pool is None:
            return
        if kind is None:
            self._pool.close()
        else:  # the jobs under way would never report: do not wait for them
            self._pool.terminate()
        self._pool.join()
        self._pool = None


def main(argv: list[str] | None = None) -> list[Path]:
    import torch

    torch.set_num_threads(1)
    ap = argparse.ArgumentParser(description="label sets and choices, on validation sets")
    ap.add_argument("--episodes", type=positive_int, default=300, help="per validation set")
    ap.add_argument("--seeds", type=positive_int, default=3, help="training seeds to look for")
    ap.add_argument(
        "--only",
        choices=(
            "labels",
            "choices",
            "fallback",
            "actor_views",
            "proxy",
            "compete",
            "perception",
            "actor_views_proxy",
        ),
        default=None,
        help="one table: the label sets (label_sets.md), the choices (validation_choices.md), "
        "the hybrid's threshold at the checked agent's defaults (validation_fallback.md), "
        "the actor's views in the check (validation_actor_views.md) or, only when asked "
        "(and in --smoke), the wide labels' stand-in (label_sets_proxy.md) and the planner "
        "competing on the stand-in (validation_compete.md), the sub-pixel outline on the "
        "stand-in (validation_perception.md), or the actor's 4 views in the hybrid's check on "
        "the stand-in (validation_actor_views_proxy.md)",
    )
    ap.add_argument(
        "--workers", type=positive_int, default=1, help="processes for the choices' rows"
    )
    ap.add_argument(
        "--object-seed",
        type=positive_int,
        default=1,
        help="validation catalogue (1: the tuning episodes; another: fresh episodes, files "
        "suffixed _object_seed<N>)",
    )
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--out", type=out_folder, default=None)
    a = ap.parse_args(argv)
    with Workers(a.workers) as workers:
        return _tables(a, workers)


def _tables(a, workers: Workers) -> list[Path]:
    """Write every table that the run with parsed options ``a`` asks for, with its pooled
    rows on ``workers``; their paths."""
    from agents.scorer.train import Validation

    seed = a.object_seed
    suffix = "" if seed == 1 else f"_object_seed{seed}"
    out = results_dir(a)
    episodes = 3 if a.smoke else a.episodes
    folders = _models(out, a.smoke)
    cmd = "python -m experiments.label_sets" + (" --smoke" if a.smoke else "")
    cmd += f" --episodes {a.episodes}" if a.episodes != 300 and not a.smoke else ""
    cmd += f" --object-seed {seed}" if seed != 1 else ""
    sets = (
        f"{episodes} episodes per validation set (`object_seed={seed}`): fresh train-family "
        "shapes, the `edge` set (the harder edge of each train range)"
    )
    tail = ["", f"Load average when it finished: {os.getloadavg()[0]:.1f}."]
    written = []
    if a.only in (None, "labels"):
        label_vals = ("train", "edge")  # the wide models train on the beyond ranges
        lines = [
            "# Train-set labels against wide-set labels, on two validation sets",
            "",
            f"Command: `{cmd}{' --only labels' if a.only else ''}`; {sets}. Models: "
            "`models/train/` (labels on `train` objects) and `models/` (the same recipes on "
            "`wide` objects: the train ranges and ranges beyond the test's, never the test "
            "ranges; the defaults since the stand-in's rule). "
            "Latency on the 2-core machine while other jobs may share it.",
            "",
        ]
        lines += _label_rows(folders, label_vals, episodes, seed, a.seeds)
        written.append(out / f"label_sets{suffix}.md")
        atomic_write_text(written[-1], "\n".join(lines + tail) + "\n")
    if a.only == "proxy" or (a.smoke and a.only is None):
        proxy = _models(out, a.smoke, PROXY_FOLDERS)
        lines = [
            "# Train-set labels against the wide labels' stand-in, on three validation sets",
            "",
            f"Command: `{cmd}{' --only proxy' if not a.smoke else ''}`; {episodes} episodes "
            f"per validation set (`object_seed={seed}`): fresh train-family shapes, the `edge` "
            "set and the `beyond_near` set (beyond's half next to the test ranges). Models: "
            "`models/train/` (labels on `train` objects) and `runs/wide_proxy/` (the same recipes "
            "on `wide_proxy` objects: the train ranges and beyond's far half, so that "
            "`beyond_near` lies between their ranges as the test ranges lie between the wide "
            "labels'). The rule is in the module's docstring. Latency on the 2-core machine "
            "while other jobs may share it.",
            "",
        ]
        lines += _label_rows(proxy, PROXY_SETS, episodes, seed, a.seeds, proxy=True)
        written.append(out / f"label_sets_proxy{suffix}.md")
        atomic_write_text(written[-1], "\n".join(lines + tail) + "\n")
    job = (folders["train"], a.smoke, episodes, seed)  # every pooled row's job, after its key
    if a.only in (None, "choices"):
        lines = [
            "# Choices made on train-family validation, on three validation sets",
            "",
            f"Command: `{cmd}{' --only choices' if a.only else ''}`; {sets}, and the `beyond` "
            "set (ranges beyond the test's, which no train-labelled model trains on). Does a "
            "validation set rank the choices as the test set does? The `train`-labelled "
            "seed-0 models (`models/train/`); the rule for the beyond set is in the module's "
            "docstring; the test-set figures of the adopted options are in the README, from "
            "`python -m experiments.compare`. Latency on the 2-core machine while other jobs "
            "may share it.",
            "",
            *_two_column_head("choice", "option", Validation.SETS),
        ]
        n = len(list(_choices(folders["train"], smoke=a.smoke)))
        path = out / f"validation_choices{suffix}.md"
        written.append(_pooled_table(path, lines, tail, _choice_row, range(n), job, workers))
    if a.only in (None, "fallback"):
        lines = [
            "# The hybrid's fallback threshold, on three validation sets",
            "",
            f"Command: `{cmd}{' --only fallback' if a.only else ''}`; {sets}, and the `beyond` "
            "set. The checked and refined agent at its defaults (the train-labelled seed-0 "
            "models, `models/train/`), handing the decision to the depth oracle's robust planner "
            "when the refined fingers' perceived robust success is below the threshold; the "
            "rule is in the module's docstring. Planner share: the fraction of decisions the "
            "planner took. Latency on the 2-core machine while other jobs may share it.",
            "",
            *_threshold_head(("success", "valid", "planner share"), Validation.SETS),
        ]
        n = len(list(_fallbacks(folders["train"], smoke=a.smoke)))
        path = out / f"validation_fallback{suffix}.md"
        written.append(_pooled_table(path, lines, tail, _fallback_row, range(n), job, workers))
    if a.only in (None, "actor_views"):
        lines = [
            "# The actor's dihedral views in the checked agent, on three validation sets",
            "",
            f"Command: `{cmd}{' --only actor_views' if a.only else ''}`; {sets}, and the "
            "`beyond` set. The checked and refined agent at its defaults (the train-labelled "
            "seed-0 models, `models/train/`), checking the actor's hypotheses of 1 view (8) or "
            "of 4 dihedral views (32) beside the search's; the rule is in the module's docstring. "
            "Latency on the 2-core machine while other jobs may share it.",
            "",
            *_two_column_head("agent", "actor views", Validation.SETS),
        ]
        path = out / f"validation_actor_views{suffix}.md"
        written.append(
            _pooled_table(path, lines, tail, _views_row, ACTOR_VIEWS_OPTIONS, job, workers)
        )
    if a.only == "compete" or (a.smoke and a.only is None):
        stand_in = _models(out, a.smoke, PROXY_FOLDERS)["wide_proxy"]
        lines = [
            "# The planner competing with the refined choice, on the stand-in",
            "",
            f"Command: `{cmd}{' --only compete' if not a.smoke else ''}`; {episodes} episodes "
            f"per validation set (`object_seed={seed}`): fresh train-family shapes, the `edge` "
            "set and the `beyond_near` set. The checked and refined agent at its defaults with "
            f"the stand-in's seed-0 models (`{PROXY_FOLDERS['wide_proxy']}/`, the recipes on "
            "`wide_proxy` labels), handing a refined choice below the threshold to the depth "
            "oracle's robust planner (plain), or letting the planner's plan compete with it "
            "(competing: both scored on the refinement's 64 draws at 2 mm on the perceived "
            "outline, the learned choice kept when strictly higher); the rule is in the "
            "module's docstring. Planner asked: the fraction of decisions below the threshold; "
            "plan taken: the fraction the planner decided. Latency on the 2-core machine while "
            "other jobs may share it.",
            "",
            *_threshold_head(
                ("success", "valid", "planner asked", "planner's plan taken"), PROXY_SETS
            ),
        ]
        n = len(_compete_options(a.smoke))
        path = out / f"validation_compete{suffix}.md"
        cjob = (stand_in, a.smoke, episodes, seed)
        written.append(_pooled_table(path, lines, tail, _compete_row, range(n), cjob, workers))
    if a.only == "actor_views_proxy" or (a.smoke and a.only is None):
        stand_in = _models(out, a.smoke, PROXY_FOLDERS)["wide_proxy"]
        lines = [
            "# The actor's 4 dihedral views in the hybrid's check, on the stand-in",
            "",
            f"Command: `{cmd}{' --only actor_views_proxy' if not a.smoke else ''}`; {episodes} "
            f"episodes per validation set (`object_seed={seed}`): fresh train-family shapes, "
            "the `edge` set and the `beyond_near` set. The competing hybrid and the checked and "
            f"refined agent at their defaults (the stand-in's seed-0 models, "
            f"`{PROXY_FOLDERS['wide_proxy']}/`), checking the actor's hypotheses of 1 view (8) "
            "or of 4 dihedral views (32) beside the search's; the rule is in the module's "
            "docstring and judges the hybrid. Latency on the 2-core machine while other jobs "
            "may share it.",
            "",
            *_two_column_head("agent", "actor views", PROXY_SETS),
        ]
        keys = (0, 1) if a.smoke else range(len(ACTOR_VIEWS_PROXY_OPTIONS))
        path = out / f"validation_actor_views_proxy{suffix}.md"
        vjob = (stand_in, a.smoke, episodes, seed)
        written.append(_pooled_table(path, lines, tail, _views_proxy_row, keys, vjob, workers))
    if a.only == "perception" or (a.smoke and a.only is None):
        stand_in = _models(out, a.smoke, PROXY_FOLDERS)["wide_proxy"]
        from agents.scorer.train import Validation

        titles = [Validation.TITLES[st] for st in PROXY_SETS]
        cols = [f"success, {t}" for t in titles] + ["mean success"]
        cols += [f"valid, {t}" for t in titles]
        lines = [
            "# The sub-pixel outline for the perceiving agents, on the stand-in",
            "",
            f"Command: `{cmd}{' --only perception' if not a.smoke else ''}`; {episodes} "
            f"episodes per validation set (`object_seed={seed}`): fresh train-family shapes, "
            "the `edge` set and the `beyond_near` set. The depth oracle and the competing "
            f"hybrid (the stand-in's seed-0 models, `{PROXY_FOLDERS['wide_proxy']}/`), each "
            "perceiving the outline from the depth observation as pixel-edge midpoints (crack, "
            "the default when the rule was run) or at the half-height crossing "
            "(`segment_objects(subpixel=True)`); "
            "the rule is in the module's docstring. Latency on the 2-core machine while other "
            "jobs may share it.",
            "",
            "| agent | outline | " + " | ".join(cols) + " | median ms |",
            "|---|---|" + "---|" * (len(cols) + 1),
        ]
        keys = (1, 2) if a.smoke else range(len(PERCEPTION_OPTIONS))  # smoke: both agents
        path = out / f"validation_perception{suffix}.md"
        pjob = (stand_in, a.smoke, episodes, seed)
        written.append(_pooled_table(path, lines, tail, _perception_row, keys, pjob, workers))
    return written


if __name__ == "__main__":
    main()
