"""Choose the CEM agent's outward push on validation episodes (train families, never test).

Success and validity of :class:`agents.scorer.cem.ScorerCEMAgent` (``models/scorer/seed0.pt``)
on 150 validation episodes of fresh *train-family* shapes (the env's catalogue with
``object_seed=1``, the episodes of the training curves) for several ``push_px`` values.
Writes ``results/tune_push.md``.

``python -m experiments.tune_push`` (``--smoke``: an untrained net, 3 episodes, 2 values)
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

__all__ = ["main"]

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> Path:
    import torch

    from agents.scorer.cem import ScorerCEMAgent
    from agents.scorer.model import ScorerNet
    from agents.scorer.train import Validation

    torch.set_num_threads(1)
    ap = argparse.ArgumentParser(description="CEM agent's push on validation episodes")
    ap.add_argument("--scorer", default=str(ROOT / "models" / "scorer" / "seed0.pt"))
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--out", default=None)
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
    out = Path(a.out) if a.out else (ROOT / "runs" / "smoke" if a.smoke else ROOT / "results")
    out.mkdir(parents=True, exist_ok=True)
    (out / "tune_push.md").write_text("\n".join(lines) + "\n")
    return out / "tune_push.md"


if __name__ == "__main__":
    main()
