"""How much of the decision the planner must take for the hybrid to reach the depth oracle.

:class:`agents.scorer.checked.CheckedScorerAgent` with ``fallback_below=t`` keeps its refined
choice when that choice's perceived robust success (``last_score``) is at least ``t`` and
otherwise hands the decision to the depth oracle's planner on the same perceived outline.
Its search draws from its generator before the fallback is decided, so the hybrid at any
``t`` makes exactly the decisions of the learned agent on the episodes it keeps and of the
depth oracle on the others. This runs both once on the same episodes as
``experiments.compare`` (training seed 0, the same seeds and env) and tabulates, for a range
of thresholds, the hybrid's success (Wilson 95% interval), the fraction of decisions the
planner took and the hybrid's latency (the learned agent's, plus the planner's where it took
over). The row at the chosen :data:`~agents.scorer.checked.PLANNER_FALLBACK_BELOW` is the
compare table's "planner fallback" row, episode for episode, for the hybrid of the time.

A second table does the same for the **competing** hybrid (``fallback_competes=True``, the
default hybrid since :data:`~agents.scorer.checked.PLANNER_FALLBACK_COMPETES`): at a fallback
the learned action and the planner's plan are scored on the competing fallback's draws on the
perceived outline (:meth:`~agents.scorer.checked.CheckedScorerAgent.compete_scores`), and the
plan is taken unless the learned action scores strictly higher. Its row at the chosen
threshold is the compare table's row. Both tables take the depth oracle's ``act`` as the
plan; the hybrid plans on the outline its check perceived, the same outline except where
the object fills the whole image (the oracle then returns its fallback action).

The threshold was chosen on validation episodes (``experiments.tune_check``); this table is
on the test set and chooses nothing: it says what a given share of planner decisions buys.
Writes ``results/fallback_tradeoff.md`` and ``.png``.

``python -m experiments.fallback_tradeoff`` (``--smoke``: 4 episodes, output in
``runs/smoke/``)
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import NamedTuple

import numpy as np

from analytic.checks import positive_int, seed_int
from analytic.files import out_folder

from . import path_flags, repo_path, write_lines

__all__ = ["THRESHOLDS", "TradeoffRow", "main", "tradeoff"]


#: The thresholds of the table (perceived robust success on the refinement's draws,
#: :data:`agents.scorer.checked.REFINE_SAMPLES` at :data:`agents.scorer.checked.CHECK_SIGMA_M`).
THRESHOLDS = (0.25, 0.5, 0.75, 0.9, 0.95, 1.0)


class TradeoffRow(NamedTuple):
    """The hybrid at one threshold: ``threshold`` (None: never falls back, 1.01: always),
    ``fell_back`` and ``success`` (fractions of the episodes), its Wilson 95% ``ci``, and the
    median and 95th-percentile latency ``median_ms`` / ``p95_ms`` (milliseconds)."""

    threshold: float | None
    fell_back: float
    success: float
    ci: tuple[float, float]
    median_ms: float
    p95_ms: float


def tradeoff(
    score, learned_ok, oracle_ok, learned_s, oracle_s, thresholds, learned_wins=None
) -> list[TradeoffRow]:
    """The hybrid's rows from per-episode arrays ``(N,)``: the learned choice's perceived
    robust success ``score`` (nan: no outline, the learned choice is kept), whether the
    learned agent and the depth oracle succeeded, and their ``act`` times in seconds.

    ``learned_wins`` (N,) bool, when given, makes it the competing hybrid: an episode below
    the threshold keeps the learned choice where ``learned_wins`` is true (its score beat the
    plan's), and ``fell_back`` counts only the plans taken; the planner's time is added
    wherever it was asked. The last row (threshold 1.01) then asks the planner on every
    episode that has an outline (a nan ``score`` is never asked, as in the agent).

    >>> rows = tradeoff([0.2, 1.0], [False, True], [True, False], [0.01, 0.01], [0.2, 0.2],
    ...                 [0.5])
    >>> [(r.threshold, r.fell_back, r.success) for r in rows]
    [(None, 0.0, 0.5), (0.5, 0.5, 1.0), (1.01, 1.0, 0.5)]
    >>> rows = tradeoff([0.2, 1.0], [False, True], [True, False], [0.01, 0.01], [0.2, 0.2],
    ...                 [0.5], learned_wins=[False, True])
    >>> [(r.threshold, r.fell_back, r.success) for r in rows]
    [(None, 0.0, 0.5), (0.5, 0.5, 1.0), (1.01, 0.5, 1.0)]
    """
    from agents.evaluation import wilson_interval

    score = np.asarray(score, dtype=float)
    arrays = [np.asarray(x) for x in (learned_ok, oracle_ok, learned_s, oracle_s)]
    lok, ook, ls, os_ = arrays
    if any(x.shape != score.shape for x in arrays) or score.ndim != 1 or len(score) == 0:
        raise ValueError(
            f"score, learned_ok, oracle_ok, learned_s, oracle_s must be equal non-empty (N,) "
            f"arrays, got shapes {[score.shape] + [x.shape for x in arrays]}"
        )

    wins = np.zeros(len(score), bool) if learned_wins is None else np.asarray(learned_wins)
    if wins.shape != score.shape or wins.dtype != bool:
        raise ValueError(
            f"learned_wins must be a ({len(score)},) bool array, got shape {wins.shape} and "
            f"dtype {wins.dtype}"
        )

    def row(t, asked, plain_latency=None) -> TradeoffRow:
        fb = asked & ~wins
        ok = np.where(fb, ook, lok).astype(bool)
        lo, hi = wilson_interval(int(ok.sum()), len(ok))
        lat = ls + np.where(asked, os_, 0.0) if plain_latency is None else plain_latency
        median, p95 = float(1e3 * np.median(lat)), float(1e3 * np.percentile(lat, 95))
        return TradeoffRow(t, float(fb.mean()), float(ok.mean()), (lo, hi), median, p95)

    never, always = np.zeros(len(score), bool), np.ones(len(score), bool)
    kept = [row(t, score < t) for t in thresholds]  # nan < t: kept
    if learned_wins is None:  # the depth oracle alone
        last = row(1.01, always, os_)
    else:  # asked on every decision with an outline to compete on (nan: never asked)
        last = row(1.01, ~np.isnan(score))
    return [row(None, never), *kept, last]


def _table_lines(rows, chosen: float, always: str) -> list[str]:
    """Markdown rows of :func:`tradeoff`'s ``rows``, marking the ``chosen`` threshold and
    naming the last row ``always``."""
    lines = []
    for r in rows:
        name = (
            "never (the learned agent)"
            if r.threshold is None
            else always
            if r.threshold > 1
            else f"{r.threshold:g}" + (" (chosen)" if r.threshold == chosen else "")
        )
        lines.append(
            f"| {name} | {100 * r.fell_back:.1f}% | {100 * r.success:.1f}% "
            f"[{100 * r.ci[0]:.1f}, {100 * r.ci[1]:.1f}] | {r.median_ms:.1f} | {r.p95_ms:.0f} |"
        )
    return lines


class _Scored:
    """The learned agent, noting its ``last_score`` after every ``act`` and keeping the
    observation it acted on (the env returns a fresh array each step) and a shallow copy of
    its ``info``, so that :meth:`learned_wins` perceives the outline again after the run,
    outside the timed calls."""

    def __init__(self, agent):
        self.agent, self.scores, self.seen = agent, [], []
        self.name, self.obs_mode = agent.name, agent.obs_mode

    def act(self, observation, info):
        action = self.agent.act(observation, info)
        self.scores.append(self.agent.last_score)
        self.seen.append((observation, dict(info)))
        return action

    def learned_wins(self, learned_actions, planned_actions) -> np.ndarray:
        """(N,) bool: where the agent would keep the learned action over the plan on the
        perceived outline (:meth:`CheckedScorerAgent.compete_scores` and
        :meth:`~CheckedScorerAgent.keeps_learned`; False with no outline, where the agent
        keeps its choice without asking)."""
        out = []
        for (obs, info), mine, plan in zip(
            self.seen, learned_actions, planned_actions, strict=True
        ):
            try:
                shape = self.agent._perception.perceived_shape(obs, info)[1]
            except ValueError:  # no outline: never asked
                out.append(False)
                continue
            a, b = self.agent.compete_scores(shape, mine, plan, info)
            out.append(self.agent.keeps_learned(a, b))
        return np.array(out, dtype=bool)


def main(argv: list[str] | None = None) -> Path:
    import torch

    from agents.oracle import OracleAgent
    from agents.plots import fallback_curve
    from agents.scorer.checked import (
        CHECK_SIGMA_M,
        COMPETE_SAMPLES,
        PLANNER_FALLBACK_BELOW,
        REFINE_SAMPLES,
        CheckedScorerAgent,
    )
    from agents.scorer.model import ScorerNet

    from .compare import MODELS, run_comparison

    torch.set_num_threads(1)
    ap = argparse.ArgumentParser(description="the planner fallback's trade-off on test episodes")
    ap.add_argument("--episodes", type=positive_int, default=500)
    ap.add_argument("--seed", type=seed_int, default=0)
    ap.add_argument("--models", default=None, help="models folder (default models/)")
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--out", type=out_folder, default=None)
    a = ap.parse_args(argv)
    episodes = 4 if a.smoke else a.episodes
    models = Path(a.models) if a.models else MODELS
    scorer, actor = models / "scorer" / "seed0.pt", models / "actor" / "seed0.pt"
    learned = CheckedScorerAgent(
        scorer if scorer.is_file() else ScorerNet(width=8, embed=16),
        rng=np.random.default_rng([a.seed, 3, 0]),  # compare's generator for training seed 0
        actor=actor if actor.is_file() else None,
    )
    wrapped = _Scored(learned)
    records, _ = run_comparison(
        {"learned": wrapped, "oracle": OracleAgent()}, episodes=episodes, seed=a.seed
    )
    lrec, orec = records["learned"], records["oracle"]
    per_episode = (
        wrapped.scores,
        [r.success for r in lrec],
        [r.success for r in orec],
        np.array([r.latency_s for r in lrec]),
        np.array([r.latency_s for r in orec]),
        sorted({*THRESHOLDS, PLANNER_FALLBACK_BELOW}),
    )
    rows = tradeoff(*per_episode)
    wins = wrapped.learned_wins([r.action for r in lrec], [r.action for r in orec])
    competing = tradeoff(*per_episode, learned_wins=wins)
    cmd = "python -m experiments.fallback_tradeoff" + (" --smoke" if a.smoke else "")
    cmd += path_flags(a)
    lines = [
        "# The planner fallback: success against the share of decisions the planner takes",
        "",
        f"Command: `{cmd}`; {episodes} test episodes (those of `experiments.compare`), "
        f"models `{repo_path(models)}"
        "/scorer/seed0.pt` and `actor/seed0.pt`; latency on the 2-core "
        f"machine, load average {os.getloadavg()[0]:.1f} when it finished.",
        "",
        "| falls back below | planner took | success [Wilson 95%] | median ms | p95 ms |",
        "|---|---|---|---|---|",
    ]
    lines += _table_lines(rows, PLANNER_FALLBACK_BELOW, "always (the depth oracle)")
    lines += [
        "",
        "## The competing hybrid (`fallback_competes=True`, the default hybrid)",
        "",
        "Below the threshold the learned action and the planner's plan are both scored on the "
        f"competing fallback's {COMPETE_SAMPLES} draws on the perceived outline, and the plan "
        "is taken unless the learned "
        f"action scores strictly higher (on {int(wins.sum())} of the {episodes} episodes it "
        "would). Planner took: the plans taken; the latency adds the planner's wherever it "
        "was asked.",
        "",
        "| asks the planner below | planner took | success [Wilson 95%] | median ms | p95 ms |",
        "|---|---|---|---|---|",
    ]
    lines += _table_lines(competing, PLANNER_FALLBACK_BELOW, "always")
    lines += [
        "",
        "The plain hybrid (the first table) keeps the learned agent's refined choice when its "
        "perceived robust success "
        f"({REFINE_SAMPLES} draws at {CHECK_SIGMA_M * 1e3:g} mm on the perceived outline) is at "
        "least the "
        "threshold, and takes the depth oracle's plan otherwise; its latency is the learned "
        "agent's plus, where it fell back, the planner's. The threshold was chosen on "
        "validation episodes (`python -m experiments.tune_check`, `python -m "
        "experiments.label_sets --only fallback`), and competing on the stand-in (`python -m "
        "experiments.label_sets --only compete`); these tables are on the test set and choose "
        "nothing.",
    ]
    path = write_lines(a, "fallback_tradeoff.md", lines)
    points = [
        (
            r.fell_back,
            r.success,
            "learned"
            if r.threshold is None
            else "oracle"
            if r.threshold > 1
            else f"{r.threshold:g}",
        )
        for r in rows
    ]
    fallback_curve(points, path.with_suffix(".png"))
    print("\n".join(lines))
    return path


if __name__ == "__main__":
    main()
