"""Choose the checked agent's check on validation episodes (train families, never test).

Success, validity and latency of :class:`agents.scorer.checked.CheckedScorerAgent`
(``models/scorer/seed0.pt``) on 150 validation episodes of fresh *train-family* shapes (the
env's catalogue with ``object_seed=1``, the episodes of the training curves and of
``experiments.tune_push``), for a few finger-error levels ``sigma_m`` of the check and
numbers of candidates checked, with the plain search's row for reference, an ablation (the
same check on unranked silhouette proposals, no learned scorer) and the plain search on an
ensemble of the three seeds' scorers; then, on 450 episodes, the refinement's rounds and
draws (``REFINE_SETTINGS``) and the hybrid's threshold for falling back to the depth
oracle's planner (``FALLBACK_THRESHOLDS``). Every check here is at 1 mm
(:data:`agents.scorer.checked.CHECK_ALONE_SIGMA_M`, the default before the beyond set; the
refined agent's 2 mm and the hybrid's 0.95, then 0.8, were chosen later on the ``beyond`` set,
``experiments.label_sets``). Writes ``results/tune_check.md``.

``python -m experiments.tune_check`` (``--smoke``: an untrained net, 3 episodes, 2 settings)
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

from analytic.files import out_folder

from . import ROOT, write_lines

__all__ = ["FALLBACK_THRESHOLDS", "REFINE_SETTINGS", "main"]

#: (candidates, refine_rounds, refine_samples, refine_clearance_m, refine_until,
#: refine_sigma_m) of the refinement table's rows.
REFINE_SETTINGS = (
    (32, 0, 32, 0.001, "best", 0.001),
    (16, 0, 32, 0.001, "best", 0.001),
    (32, 2, 32, 0.001, "all", 0.001),
    (32, 4, 32, 0.001, "all", 0.001),
    (16, 3, 32, 0.001, "all", 0.001),
    (32, 4, 64, 0.001, "all", 0.001),
    (16, 4, 64, 0.0, "all", 0.001),
    (16, 4, 64, 0.001, "all", 0.001),
    (16, 4, 32, 0.001, "best", 0.001),
    (16, 4, 64, 0.001, "best", 0.001),
    (16, 4, 64, 0.001, "best", 0.0015),
    (16, 4, 64, 0.001, "best", 0.002),
)

#: Perceived robust success below which the hybrid rows fall back to the planner.
FALLBACK_THRESHOLDS = (0.5, 0.8, 0.95, 1.0)


def main(argv: list[str] | None = None) -> Path:
    import torch

    from agents.scorer.cem import ScorerCEMAgent
    from agents.scorer.checked import (
        CHECK_ALONE_SIGMA_M,
        CheckedScorerAgent,
        before_widening_kwargs,
    )
    from agents.scorer.model import ScorerEnsemble, ScorerNet, load_scorer
    from agents.scorer.train import Validation

    torch.set_num_threads(1)
    ap = argparse.ArgumentParser(description="checked agent's check on validation episodes")
    ap.add_argument("--scorer", default=str(ROOT / "models" / "scorer" / "seed0.pt"))
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--out", type=out_folder, default=None)
    a = ap.parse_args(argv)
    if a.smoke:
        settings = [(0.002, 8, 4), (0.001, 8, 4)]
    else:
        settings = [(s, k, 16) for s in (0.001, 0.002, 0.003) for k in (32, 96)]
    val = Validation(3 if a.smoke else 150)
    net = ScorerNet(width=4, embed=8) if a.smoke else load_scorer(a.scorer)
    search = dict(iterations=2, population=32) if a.smoke else {}
    lines = [
        "# The checked agent's check, on validation episodes",
        "",
        f"Command: `python -m experiments.tune_check{' --smoke' if a.smoke else ''}`; "
        f"{val.episodes} episodes of fresh train-family shapes (`object_seed=1`), scorer "
        f"`{Path(a.scorer).name if not a.smoke else 'untrained'}`; latency on the 2-core "
        "machine while other jobs may share it (`results/bench_agents.md` has the "
        "benchmark).",
        "",
        "| agent | check sigma (mm) | candidates | draws | success | valid | median ms |",
        "|---|---|---|---|---|---|---|",
    ]

    def row(agent, cells, episodes=val, recs=None):
        recs = episodes.records(agent) if recs is None else recs
        lat = np.median([r.latency_s for r in recs]) * 1e3
        lines.append(
            f"| {agent.name} | {cells} | {np.mean([r.success for r in recs]):.3f} | "
            f"{np.mean([r.valid for r in recs]):.3f} | {lat:.1f} |"
        )
        print(lines[-1], flush=True)

    row(ScorerCEMAgent(net, rng=np.random.default_rng(0), **search), "- | - | -")
    for sigma, k, samples in settings:
        agent = CheckedScorerAgent(
            net,
            rng=np.random.default_rng(0),
            sigma_m=sigma,
            candidates=k,
            samples=samples,
            refine_rounds=0,
            **search,
        )
        row(agent, f"{sigma * 1e3:.0f} | {k} | {samples}")
    # The chosen check with the distilled actor's hypotheses among the candidates.
    actor_path = Path(a.scorer).parents[1] / "actor" / Path(a.scorer).name
    actor = None
    if a.smoke or actor_path.is_file():
        from agents.supervised import PlacementNet

        actor = (
            PlacementNet(width=4, features_dim=8, hypotheses=4, crop=True)
            if a.smoke
            else actor_path
        )
        agent = CheckedScorerAgent(
            net,
            rng=np.random.default_rng(0),
            actor=actor,
            candidates=32,
            refine_rounds=0,
            sigma_m=CHECK_ALONE_SIGMA_M,
            **search,
        )
        agent.name = "scorer + CEM + actor's hypotheses + outline check"
        row(agent, f"{agent.sigma_m * 1e3:.0f} | {agent.candidates} + actor | {agent.samples}")
    # Ablation: the same check on silhouette proposals that no learned score ranked (a
    # constant scorer and no search), to see what the scorer adds.
    flat = ScorerNet(width=4, embed=8)
    for p in flat.parameters():
        torch.nn.init.zeros_(p)
    for k in (8,) if a.smoke else (32, 96):
        agent = CheckedScorerAgent(
            flat,
            rng=np.random.default_rng(0),
            iterations=1,
            population=32 if a.smoke else 256,
            elites=max(8, k // 4),
            candidates=k,
            samples=settings[0][2],
            refine_rounds=0,
            sigma_m=CHECK_ALONE_SIGMA_M,
            name="silhouette proposals (no scorer) + outline check",
        )
        row(agent, f"{agent.sigma_m * 1e3:.0f} | {k} | {agent.samples}")
    # The plain search on an ensemble of the three training seeds' scorers (mean logit, and
    # pessimistic mean - std): does disagreement between scorers flag their errors?
    paths = [Path(a.scorer).with_name(f"seed{k}.pt") for k in range(3)]
    if not a.smoke and all(p.is_file() for p in paths):
        for kappa in (0.0, 1.0):
            ens = ScorerEnsemble(paths, kappa=kappa)
            name = f"scorer + CEM, ensemble of 3 seeds, mean - {kappa:g} sd"
            row(ScorerCEMAgent(ens, rng=np.random.default_rng(0), name=name), "- | - | -")
    lines += [
        "",
        "The ensemble rows search the mean logit of the three seeds' scorers (minus kappa "
        "standard deviations) without a check. The silhouette rows check proposals ranked by "
        "a constant score (no learned scorer, no search): what the scorer's ranking adds over "
        "checking proposals alone.",
    ]
    # The refinement (CheckedScorerAgent's default since it was measured here): the checked
    # winners seed a local search on the perceived outline. On more episodes, as the
    # differences between its settings are a few points.
    rval = Validation(3 if a.smoke else 450)
    lines += [
        "",
        f"Refinement on the perceived outline, {rval.episodes} validation episodes (the first "
        "150 are those above), every row with the actor's hypotheses among the candidates:",
        "",
        "| agent | candidates | refine rounds | refine draws | refine sigma (mm) "
        "| clearance (mm) | stop when | success | valid | median ms |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    smoke_refine = [(8, 0, 4, 0.001, "best", 0.001), (8, 2, 4, 0.001, "best", 0.002)]
    for k, rounds, samples, clearance, until, rsigma in (
        smoke_refine if a.smoke else REFINE_SETTINGS
    ):
        agent = CheckedScorerAgent(
            net,
            rng=np.random.default_rng(0),
            actor=actor,
            candidates=k,
            refine_rounds=rounds,
            refine_samples=samples,
            refine_clearance_m=clearance,
            refine_until=until,
            refine_rank="score",  # the ranking of its time (checked.REFINE_RANK came later)
            refine_sigma_m=rsigma,
            sigma_m=CHECK_ALONE_SIGMA_M,
            **search,
        )
        setting = (k, rounds, samples, clearance, until, rsigma)
        default = setting == (16, 4, 64, 0.001, "best", 0.001)
        d, c, u, e = (
            (samples, f"{clearance * 1e3:g}", until, f"{rsigma * 1e3:g}") if rounds else ("-",) * 4
        )
        cells = f"{k}{' (default)' if default else ''} + actor | {rounds} | {d} | {e} | {c} | {u}"
        row(agent, cells, rval)
    lines += [
        "",
        "Refinement: when no candidate cages the perceived outline, the candidates pushed "
        "1 and 2 times the refinement's sigma clear of it (1 and 2 mm at 1 mm) are checked "
        "instead (the repair); then the checked winner and "
        "the next best checked candidates (4 in all) seed a local search on the perceived "
        "outline (`analytic.robust_search.refine_placements`, 8 children each per round, "
        "steps of twice its sigma (2 mm at 1 mm) shrinking by 0.6, children keeping the "
        "clearance, on the refinement's "
        "draws at its sigma, by default the check's 1 mm) until the best "
        "survivor holds on every draw (`best`) or "
        "every survivor does (`all`); rows without rounds are the check alone, without "
        "repair.",
    ]
    # The hybrid: the depth oracle's planner takes over when the refined score is low.
    from agents.oracle import OracleAgent

    lines += [
        "",
        f"The planner's fallback, the same {rval.episodes} episodes: the default checked agent, "
        "with the depth oracle's robust planner planning on the perceived outline when the "
        "refined fingers' perceived robust success (64 draws at 1 mm) is below the threshold "
        "or no candidate cages it, and the depth oracle alone:",
        "",
        "| agent | fall back below | fell back | success | valid | median ms |",
        "|---|---|---|---|---|---|",
    ]
    for below in (0.5,) if a.smoke else FALLBACK_THRESHOLDS:
        agent = CheckedScorerAgent(
            net,
            rng=np.random.default_rng(0),
            actor=actor,
            fallback_below=below,
            sigma_m=CHECK_ALONE_SIGMA_M,
            **before_widening_kwargs(),  # the refinement of its time
            **search,
        )
        recs = rval.records(agent)
        cells = f"{below:g} | {agent.fallbacks / len(recs):.3f}"
        row(agent, cells, rval, recs)
    row(OracleAgent(), "- | 1.000", rval)
    lines += ["", f"Load average when it finished: {os.getloadavg()[0]:.1f}."]
    return write_lines(a, "tune_check.md", lines)


if __name__ == "__main__":
    main()
