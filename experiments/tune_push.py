"""Choose the outward push of the CEM agent and of the distilled actor on validation
episodes (train families, never test).

Success and validity of :class:`agents.scorer.cem.ScorerCEMAgent` (``models/scorer/seed0.pt``)
on 150 validation episodes of fresh *train-family* shapes (the env's catalogue with
``object_seed=1``, the episodes of the training curves) for several ``push_px`` values; then
of the distilled actor (``models/actor/seed0.pt``, run by
:class:`~agents.supervised.SupervisedAgent`) on 450 such episodes for several ``inflate``
values (every finger moved this fraction further from the crop's centre). Writes
``results/tune_push.md``.

``python -m experiments.tune_push`` (``--smoke``: untrained nets, 3 episodes, 2 values each)
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from analytic.files import out_folder

from . import ROOT, write_lines

__all__ = ["ACTOR_INFLATES", "main"]

#: The distilled actor's ``inflate`` values tried.
ACTOR_INFLATES = (0.0, 0.01, 0.015, 0.02, 0.025, 0.03, 0.05)


def main(argv: list[str] | None = None) -> Path:
    import torch

    from agents.scorer.cem import ScorerCEMAgent
    from agents.scorer.model import ScorerNet
    from agents.scorer.train import Validation

    torch.set_num_threads(1)
    ap = argparse.ArgumentParser(description="CEM agent's push on validation episodes")
    ap.add_argument("--scorer", default=str(ROOT / "models" / "scorer" / "seed0.pt"))
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--out", type=out_folder, default=None)
    a = ap.parse_args(argv)
    pushes = (0.0, 0.15) if a.smoke else (0.0, 0.1, 0.15, 0.2, 0.3, 0.5)
    val = Validation(3 if a.smoke else 150)
    net = ScorerNet(width=4, embed=8) if a.smoke else a.scorer
    lines = [
        "# Outward push of the CEM agent, on validation episodes",
        "",
        f"Command: `python -m experiments.tune_push{' --smoke' if a.smoke else ''}`; "
        f"{val.episodes} episodes of fresh train-family shapes (`object_seed=1`), scorer "
        f"`{Path(a.scorer).name if not a.smoke else 'untrained'}`.",
        "",
        "| push (pixels) | success | valid |",
        "|---|---|---|",
    ]
    for push in pushes:
        agent = ScorerCEMAgent(net, rng=np.random.default_rng(0), push_px=push)
        recs = val.records(agent)
        lines.append(
            f"| {push:.2f} | {np.mean([r.success for r in recs]):.3f} | "
            f"{np.mean([r.valid for r in recs]):.3f} |"
        )
        print(lines[-1], flush=True)
    # The distilled actor: the same sub-pixel problem, one pass and no search to push after.
    from agents.supervised import PlacementNet, SupervisedAgent

    actor_path = Path(a.scorer).parents[1] / "actor" / Path(a.scorer).name
    actor = PlacementNet(width=4, features_dim=8, hypotheses=4, crop=True) if a.smoke else None
    if actor is not None or actor_path.is_file():
        aval = val if a.smoke else Validation(450)
        lines += [
            "",
            f"The distilled actor (`{'untrained' if a.smoke else actor_path.name}`), "
            f"{aval.episodes} validation episodes (the first 150 are those above):",
            "",
            "| inflate (fraction of the finger's distance to the crop centre) | success | valid |",
            "|---|---|---|",
        ]
        for inflate in (0.0, 0.02) if a.smoke else ACTOR_INFLATES:
            agent = SupervisedAgent(actor if a.smoke else actor_path, inflate=inflate)
            recs = aval.records(agent)
            lines.append(
                f"| {inflate:.3f} | {np.mean([r.success for r in recs]):.3f} | "
                f"{np.mean([r.valid for r in recs]):.3f} |"
            )
            print(lines[-1], flush=True)
    return write_lines(a, "tune_push.md", lines)


if __name__ == "__main__":
    main()
