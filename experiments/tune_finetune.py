"""PPO fine-tuning's environment, on the validation sets (never the test set).

Runs actors (``--actor A.pt``, the deterministic :class:`agents.supervised.SupervisedAgent` as
``experiments.compare`` runs it) and fine-tuned PPO models (``--ppo P.zip``,
:class:`agents.SB3Agent`) on the same validation episodes of each set
(:class:`agents.scorer.train.Validation`) and writes their success and valid placements per
set, their mean and the median latency of ``act``. The question it was written for, its rule
and outcome are in :mod:`agents.scorer.finetune`'s docstring.

``python -m experiments.tune_finetune --actor A.pt --ppo P.zip ... --sets
train,edge,beyond_near`` (``--episodes``, default 300 per set; ``--object-seed N``;
``--table``, default ``tune_finetune.md``; ``--smoke``: an untrained actor, 3 episodes)
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from analytic.checks import positive_int
from analytic.files import out_folder

from . import check_table_name, repo_path, validation_sets, write_lines

__all__ = ["main"]


def _agents(actors, ppos, smoke: bool) -> list:
    """(label, agent) of every actor and PPO model, in the order given."""
    from agents import SB3Agent
    from agents.scorer.actor import ACTOR_INFLATE
    from agents.supervised import PlacementNet, SupervisedAgent

    if smoke:
        return [("untrained actor", SupervisedAgent(PlacementNet(width=4, features_dim=8)))]
    out = [(f"actor `{repo_path(p)}`", SupervisedAgent(p, inflate=ACTOR_INFLATE)) for p in actors]
    out += [(f"PPO `{repo_path(p)}`", SB3Agent.load(p, name=str(p))) for p in ppos]
    return out


def main(argv: list[str] | None = None) -> Path:
    import torch

    from agents.scorer.train import Validation

    torch.set_num_threads(1)
    ap = argparse.ArgumentParser(description="actors and fine-tuned PPO on validation sets")
    ap.add_argument("--actor", action="append", default=[], help="an actor .pt (repeat)")
    ap.add_argument("--ppo", action="append", default=[], help="a PPO model.zip (repeat)")
    ap.add_argument("--episodes", type=positive_int, default=300, help="per validation set")
    ap.add_argument("--object-seed", type=positive_int, default=1)
    ap.add_argument("--sets", default="train,edge,beyond_near")
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--out", type=out_folder, default=None, help="folder (default results/)")
    ap.add_argument("--table", default="tune_finetune.md", help="file name in --out")
    a = ap.parse_args(argv)
    chosen = validation_sets(ap, a.sets)
    check_table_name(ap, a.table)
    if not (a.actor or a.ppo or a.smoke):
        ap.error("give at least one --actor or --ppo")
    episodes = 3 if a.smoke else a.episodes
    sets = {st: Validation(episodes, st, a.object_seed) for st in chosen}
    titles = [Validation.TITLES[st] for st in chosen]
    cmd = "python -m experiments.tune_finetune" + (" --smoke" if a.smoke else "")
    cmd += "".join(f" --actor {repo_path(Path(p))}" for p in a.actor)
    cmd += "".join(f" --ppo {repo_path(Path(p))}" for p in a.ppo)
    cmd += f" --sets {','.join(chosen)}"
    cmd += "" if a.object_seed == 1 else f" --object-seed {a.object_seed}"
    cmd += "" if a.table == "tune_finetune.md" else f" --table {a.table}"
    lines = [
        "# Actors and PPO fine-tuned from them, on validation episodes",
        "",
        f"Command: `{cmd}`; {episodes} episodes per set (`object_seed={a.object_seed}`). "
        "Mean success: over the sets. Latency: median of `act`, one CPU thread, every set.",
        "",
        "| agent | "
        + " | ".join(f"{t}: success | valid" for t in titles)
        + " | mean success | latency (ms) |",
        "|---|" + "---|---|" * len(chosen) + "---|---|",
    ]
    for label, agent in _agents([Path(p) for p in a.actor], [Path(p) for p in a.ppo], a.smoke):
        recs = {st: v.records(agent) for st, v in sets.items()}
        succ = [float(np.mean([r.success for r in rs])) for rs in recs.values()]
        valid = [float(np.mean([r.valid for r in rs])) for rs in recs.values()]
        lat = float(np.median([r.latency_s for rs in recs.values() for r in rs]) * 1e3)
        cells = " | ".join(f"{s:.3f} | {v:.3f}" for s, v in zip(succ, valid, strict=True))
        lines.append(f"| {label} | {cells} | {np.mean(succ):.3f} | {lat:.2f} |")
        print(lines[-1], flush=True)
    path = write_lines(a, a.table, lines)
    print("\n".join(lines))
    return path


if __name__ == "__main__":
    main()
