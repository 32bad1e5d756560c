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

__all__ = ["AGENTS", "main"]

ROOT = Path(__file__).resolve().parents[1]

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


def main(argv: list[str] | None = None) -> Path:
    import torch

    from agents.scorer.train import Validation
    from experiments.compare import learned_agents

    torch.set_num_threads(1)
    ap = argparse.ArgumentParser(description="train-set against wide-set labels, on validation")
    ap.add_argument("--episodes", type=int, default=300, help="per validation set")
    ap.add_argument("--seeds", type=int, default=3, help="training seeds to look for")
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    if a.episodes < 1 or a.seeds < 1:
        ap.error("--episodes and --seeds must be >= 1")
    out = Path(a.out) if a.out else (ROOT / "runs" / "smoke" if a.smoke else ROOT / "results")
    episodes = 3 if a.smoke else a.episodes
    if a.smoke:
        folders = _smoke_models(out / "label_sets_models")
    else:
        folders = {k: ROOT / v for k, v in FOLDERS.items()}
    found = {k: learned_agents(d, seeds=a.seeds) for k, d in folders.items()}
    # Compare a seed only where both label sets have it.
    pairs = [
        name
        for name in found["train"]
        if name in found["wide"] and any(name.split(" (seed")[0] == b for b in AGENTS)
    ]
    if not pairs:
        raise SystemExit(f"no learned agent found in both {folders['train']} and {folders['wide']}")
    vals = {s: Validation(episodes, s) for s in Validation.SETS}
    cmd = "python -m experiments.label_sets" + (" --smoke" if a.smoke else "")
    lines = [
        "# Train-set labels against wide-set labels, on two validation sets",
        "",
        f"Command: `{cmd}`; {episodes} episodes per validation set: fresh train-family shapes "
        "(`object_seed=1`) and the `edge` set (the harder edge of each train range, "
        "`object_seed=1`). Models: `models/` (labels on `train` objects) and `models/wide/` "
        "(the same recipes on `wide` objects: the train ranges and ranges beyond the test's, "
        "never the test ranges). Latency on the 2-core machine while other jobs may share it.",
        "",
        "| agent | labels | success, train families | success, edge | valid, edge | median ms |",
        "|---|---|---|---|---|---|",
    ]
    summary: dict = {}
    for name in pairs:
        for label_set in FOLDERS:
            agent = found[label_set][name]
            recs = {s: v.records(agent) for s, v in vals.items()}
            succ = {s: float(np.mean([r.success for r in rs])) for s, rs in recs.items()}
            valid = float(np.mean([r.valid for r in recs["edge"]]))
            lat = np.median([r.latency_s for rs in recs.values() for r in rs]) * 1e3
            summary[(name, label_set)] = succ
            lines.append(
                f"| {name} | {label_set} | {succ['train']:.3f} | {succ['edge']:.3f} | "
                f"{valid:.3f} | {lat:.1f} |"
            )
            print(lines[-1], flush=True)
    lines += ["", f"Load average when it finished: {os.getloadavg()[0]:.1f}."]
    out.mkdir(parents=True, exist_ok=True)
    path = out / "label_sets.md"
    path.write_text("\n".join(lines) + "\n")
    return path


if __name__ == "__main__":
    main()
