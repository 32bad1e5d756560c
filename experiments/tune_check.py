"""Choose the checked agent's check on validation episodes (train families, never test).

Success, validity and latency of :class:`agents.scorer.checked.CheckedScorerAgent`
(``models/scorer/seed0.pt``) on 150 validation episodes of fresh *train-family* shapes (the
env's catalogue with ``object_seed=1``, the episodes of the training curves and of
``experiments.tune_push``), for a few finger-error levels ``sigma_m`` of the check and
numbers of candidates checked, with the plain search's row for reference. Writes
``results/tune_check.md``.

``python -m experiments.tune_check`` (``--smoke``: an untrained net, 3 episodes, 2 settings)
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

__all__ = ["main"]

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> Path:
    import torch

    from agents.scorer.cem import ScorerCEMAgent
    from agents.scorer.checked import CheckedScorerAgent
    from agents.scorer.model import ScorerNet, load_scorer
    from agents.scorer.train import Validation

    torch.set_num_threads(1)
    ap = argparse.ArgumentParser(description="checked agent's check on validation episodes")
    ap.add_argument("--scorer", default=str(ROOT / "models" / "scorer" / "seed0.pt"))
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--out", default=None)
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

    def row(agent, cells):
        recs = val.records(agent)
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
            **search,
        )
        row(agent, f"{sigma * 1e3:.0f} | {k} | {samples}")
    lines += ["", f"Load average when it finished: {os.getloadavg()[0]:.1f}."]
    out = Path(a.out) if a.out else (ROOT / "runs" / "smoke" if a.smoke else ROOT / "results")
    out.mkdir(parents=True, exist_ok=True)
    (out / "tune_check.md").write_text("\n".join(lines) + "\n")
    return out / "tune_check.md"


if __name__ == "__main__":
    main()
