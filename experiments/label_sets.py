"""Does a wider label distribution generalise? Models trained on the "train" set against the
same recipe on the "wide" set, on two validation sets that are not the test set.

The learned agents fail most on the test set's held-out parameter ranges, which lie beyond the
train ranges on the side of narrower cages (``cage_env.objects``). Two object sets probe that
without the test set:

- the label sets: ``models/`` holds the models whose labels are "train" objects;
  ``models/wide/`` holds those of the same recipes on "wide" objects (the train ranges and,
  with equal odds, ranges beyond the test's, never the test ranges;
  ``agents/hyperparams/{scorer,actor}_wide.yml``);
- the validation sets: fresh train-family shapes (``object_seed=1``, the training curves'
  episodes) and the "edge" set (the harder edge of each train range, the side the test ranges
  lie on: a validation set held out the way the test set is).

For every training seed found in both folders, it runs the scorer's search, the checked and
refined search (the checked agent's defaults, with its seed's actor) and the distilled actor
on both validation sets, and writes ``results/label_sets.md``. The test-set rows of the wide
models come from ``python -m experiments.compare --models models/wide``.

``python -m experiments.label_sets`` (``--episodes``, default 300 per set; ``--smoke``:
untrained nets, 3 episodes)
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

from . import ROOT, results_dir

__all__ = ["AGENTS", "main"]


#: The learned agents compared (names of :data:`experiments.compare.LEARNED`).
AGENTS = (
    "scorer + CEM",
    "scorer + CEM + outline check + refinement",
    "distilled actor",
)

#: Label set -> models folder (relative to the repository).
FOLDERS = {"train": "models", "wide": "models/wide"}


def _smoke_models(out: Path) -> dict:
    """Untrained scorer and actor files under ``out/<label set>`` (the smoke run's models)."""
    import torch

    from agents.scorer.model import ScorerNet, save_scorer
    from agents.supervised import PlacementNet
    from agents.supervised.policy import save_placement_net

    folders = {}
    for k, label_set in enumerate(FOLDERS):
        torch.manual_seed(k)
        d = out / label_set
        save_scorer(ScorerNet(width=4, embed=8), d / "scorer" / "seed0.pt", {})
        net = PlacementNet(width=4, features_dim=8, hypotheses=4, crop=True)
        save_placement_net(net, d / "actor" / "seed0.pt", {})
        folders[label_set] = d
    return folders


def _choices(models: Path, *, smoke: bool):
    """(choice, option, agent) of the choices that the train-family validation made, with
    ``models``' seed-0 scorer and actor: the actor's inflation, the checked agent's
    refinement, and the planner fallback's threshold."""
    from agents.scorer.checked import CheckedScorerAgent
    from agents.supervised import SupervisedAgent

    scorer, actor = models / "scorer" / "seed0.pt", models / "actor" / "seed0.pt"
    search = dict(iterations=2, population=32) if smoke else {}
    for inflate in (0.0, 0.02):
        agent = SupervisedAgent(actor, inflate=inflate)
        yield "actor's inflation", f"{inflate:g}", agent
    for option, kw in (
        ("check alone (32 + actor)", dict(candidates=32, refine_rounds=0)),
        ("refined (default)", {}),
        ("refined at 1.5 mm", dict(refine_sigma_m=0.0015)),
        ("refined at 2 mm", dict(refine_sigma_m=0.002)),
    ):
        rng = np.random.default_rng(0)
        agent = CheckedScorerAgent(scorer, rng=rng, actor=actor, **kw, **search)
        yield "checked agent", option, agent
    for below in (0.5, 1.0):
        agent = CheckedScorerAgent(
            scorer, rng=np.random.default_rng(0), actor=actor, fallback_below=below, **search
        )
        yield "planner fallback below", f"{below:g}", agent


def _measure(vals: dict, agent) -> tuple[dict, float, float]:
    """Success per validation set, validity on edge, median latency (ms) of ``agent``."""
    recs = {st: v.records(agent) for st, v in vals.items()}
    succ = {st: float(np.mean([r.success for r in rs])) for st, rs in recs.items()}
    valid = float(np.mean([r.valid for r in recs["edge"]]))
    lat = float(np.median([r.latency_s for rs in recs.values() for r in rs]) * 1e3)
    return succ, valid, lat


def _row(first: str, second: str, measured) -> str:
    succ, valid, lat = measured
    row = f"| {first} | {second} | {succ['train']:.3f} | {succ['edge']:.3f} | {valid:.3f} "
    row += f"| {lat:.1f} |"
    print(row, flush=True)
    return row


_HEAD = "| success, train families | success, edge | valid, edge | median ms |"


def main(argv: list[str] | None = None) -> list[Path]:
    import torch

    from agents.scorer.train import Validation
    from experiments.compare import is_other_seed, learned_agents, seed_name

    torch.set_num_threads(1)
    ap = argparse.ArgumentParser(description="train-set against wide-set labels, on validation")
    ap.add_argument("--episodes", type=int, default=300, help="per validation set")
    ap.add_argument("--seeds", type=int, default=3, help="training seeds to look for")
    ap.add_argument(
        "--only",
        choices=("labels", "choices"),
        default=None,
        help="one table: the label sets (label_sets.md) or the choices (edge_choices.md)",
    )
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    if a.episodes < 1 or a.seeds < 1:
        ap.error("--episodes and --seeds must be >= 1")
    out = results_dir(a)
    episodes = 3 if a.smoke else a.episodes
    if a.smoke:
        folders = _smoke_models(out / "label_sets_models")
    else:
        folders = {k: ROOT / v for k, v in FOLDERS.items()}
    vals = {st: Validation(episodes, st) for st in Validation.SETS}
    cmd = "python -m experiments.label_sets" + (" --smoke" if a.smoke else "")
    cmd += f" --episodes {a.episodes}" if a.episodes != 300 and not a.smoke else ""
    sets = (
        f"{episodes} episodes per validation set: fresh train-family shapes (`object_seed=1`) "
        "and the `edge` set (the harder edge of each train range, `object_seed=1`)"
    )
    tail = ["", f"Load average when it finished: {os.getloadavg()[0]:.1f}."]
    written = []
    if a.only in (None, "labels"):
        found = {k: learned_agents(d, seeds=a.seeds) for k, d in folders.items()}
        # A seed is compared only where both label sets have it.
        names = [seed_name(b, k) for b in AGENTS for k in range(a.seeds)]
        pairs = [n for n in names if all(n in f for f in found.values())]
        if not pairs:
            raise SystemExit(f"no learned agent in both {folders['train']} and {folders['wide']}")
        pairs.sort(key=is_other_seed)
        lines = [
            "# Train-set labels against wide-set labels, on two validation sets",
            "",
            f"Command: `{cmd}{' --only labels' if a.only else ''}`; {sets}. Models: `models/` "
            "(labels on `train` objects) and `models/wide/` (the same recipes on `wide` "
            "objects: the train ranges and ranges beyond the test's, never the test ranges). "
            "Latency on the 2-core machine while other jobs may share it.",
            "",
            "| agent | labels " + _HEAD,
            "|---|---|---|---|---|---|",
        ]
        for name in pairs:
            for label_set in FOLDERS:
                lines.append(_row(name, label_set, _measure(vals, found[label_set][name])))
        written.append(out / "label_sets.md")
        written[-1].write_text("\n".join(lines + tail) + "\n")
    if a.only in (None, "choices"):
        lines = [
            "# Choices made on train-family validation, on the edge set",
            "",
            f"Command: `{cmd}{' --only choices' if a.only else ''}`; {sets}. Does the edge set "
            "rank the choices as the test set does? The `train`-labelled seed-0 models "
            "(`models/`); the test-set figures of the same options are in the README, from "
            "`python -m experiments.compare`. Latency on the 2-core machine while other jobs "
            "may share it.",
            "",
            "| choice | option " + _HEAD,
            "|---|---|---|---|---|---|",
        ]
        for choice, option, agent in _choices(folders["train"], smoke=a.smoke):
            lines.append(_row(choice, option, _measure(vals, agent)))
        written.append(out / "edge_choices.md")
        written[-1].write_text("\n".join(lines + tail) + "\n")
    return written


if __name__ == "__main__":
    main()
