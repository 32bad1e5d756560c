"""Learning curves of the learned agents: validation success against training time and samples.

Reads the training logs that the recipes write next to the committed models
(``models/scorer/seed<k>.json``, ``models/actor/seed<k>.json``,
``models/ppo_finetune/seed<k>/log.json``; copies of each run's ``log.json``) and plots, for every
model and training seed, the success rate on the fixed validation episodes (100 fresh shapes of
the *train* families, ``object_seed=1``; the test set is never used during training) against

- wall-clock training time (seconds on one CPU thread, the validation's own time left out;
  the scorer's time counts its on-policy rounds, and excludes making the label set, which the
  table gives separately), and
- samples: candidate labels seen by the scorer, (image, target set) pairs seen by the actor,
  env steps for PPO.

Writes ``results/learning_curves.png`` and ``results/learning_curves.md``.

``python -m experiments.learning_curves``
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from analytic.files import atomic_write_text, out_folder, save_figure

from . import ROOT, path_flags

__all__ = ["load_curves", "main"]

KINDS = (
    ("scorer + CEM", "scorer/seed{k}.json"),
    ("distilled actor", "actor/seed{k}.json"),
    ("PPO from actor", "ppo_finetune/seed{k}/log.json"),
)


def load_curves(models: Path, seeds: int = 3) -> dict:
    """``{kind: {seed: log dict}}`` for every log found."""
    out: dict = {}
    for kind, pattern in KINDS:
        for k in range(seeds):
            p = Path(models) / pattern.format(k=k)
            if p.is_file():
                out.setdefault(kind, {})[k] = json.loads(p.read_text())
    return out


def _points(log: dict):
    pts = [
        (c["seconds"], c["samples"], c["success"])
        for c in log.get("curve", [])
        if c.get("success") is not None
    ]
    return [list(x) for x in zip(*pts, strict=True)] if pts else [[], [], []]


def main(argv: list[str] | None = None) -> Path:
    ap = argparse.ArgumentParser(description="learning curves of the learned agents")
    ap.add_argument("--models", default=None, help="folder of the models (default models/)")
    ap.add_argument(
        "--out", type=out_folder, default=None, help="results folder (default results/)"
    )
    a = ap.parse_args(argv)
    cmd = "python -m experiments.learning_curves" + path_flags(a)
    a.models = a.models or str(ROOT / "models")
    a.out = a.out or str(ROOT / "results")
    curves = load_curves(Path(a.models))
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(KINDS), 2, figsize=(10, 3.2 * len(KINDS)), squeeze=False)
    lines = [
        "# Learning curves",
        "",
        f"Command: `{cmd}`",
        "",
        "Validation success at the end of training (fresh train-family shapes, "
        "`object_seed=1`: 100 fixed episodes for the scorer and the actor, 200 episodes "
        "seeded per training seed for PPO), the training time (one CPU thread; "
        "validation excluded), the actor's teacher time (its CEM search on the training "
        "images, before training) and the label-set time where there is one (made once, "
        "shared by the seeds). Measured with 2-4 jobs sharing the 2 cores.",
        "",
        "| model | seed | final validation success | training s | teacher s | label set s "
        "| device |",
        "|---|---|---|---|---|---|---|",
    ]
    for row, (kind, _) in enumerate(KINDS):
        for k, log in sorted(curves.get(kind, {}).items()):
            sec, smp, suc = _points(log)
            axes[row][0].plot(sec, suc, marker="o", ms=3, label=f"seed {k}")
            axes[row][1].plot(smp, suc, marker="o", ms=3, label=f"seed {k}")
            final = suc[-1] if suc else float("nan")
            lines.append(
                f"| {kind} | {k} | {100 * final:.0f}% | "
                f"{log.get('train_seconds', float('nan')):.0f} | "
                f"{log.get('teacher_seconds', 0):.0f} | "
                f"{log.get('label_seconds', 0):.0f} | {log.get('device', 'cpu')} |"
            )
        axes[row][0].set_ylabel(f"{kind}\nvalidation success")
        for ax in axes[row]:
            ax.set_ylim(0, 1)
            ax.grid(alpha=0.3)
            if ax.get_legend_handles_labels()[0]:  # a kind with no logs (no PPO) has none
                ax.legend(fontsize=8)
    axes[-1][0].set_xlabel("training time (s, one CPU thread)")
    axes[-1][1].set_xlabel("samples (scorer: labels; actor: images; PPO: env steps)")
    fig.tight_layout()
    save_figure(fig, out / "learning_curves.png", dpi=110)
    plt.close(fig)
    atomic_write_text(out / "learning_curves.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    return out / "learning_curves.png"


if __name__ == "__main__":
    main()
