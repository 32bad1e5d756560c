"""Is the actor's limit its choice or its hypotheses? Each of the distilled actor's hypotheses
scored on the true object, on the test episodes of ``experiments.compare``.

For every episode, every hypothesis of the actor (``PlacementNet.place_all``, the fingers the
actor would place if it chose that one) is stepped in the env, whose evaluator judges it on the
true object: the success of the actor's own choice (its largest logit, what
:class:`~agents.supervised.policy.SupervisedAgent` does), of the best of its hypotheses (an
oracle choice: the upper bound of any chooser among them), and the mean over hypotheses. It
measures, and chooses nothing: the test set is not used for any choice.

Writes ``results/best_of_hypotheses.md``.

``python -m experiments.best_of_hypotheses --actor models/actor/seed0.pt --actor ...``
(``--episodes``, default 500; ``--views N``: every actor also on N dihedral views, its
``views N K`` hypotheses and the choice among them; ``--set train|edge|beyond|beyond_near``: on a
validation set's episodes instead, ``results/best_of_hypotheses_<set>.md``; ``--smoke``: an
untrained actor, 3 episodes)
"""

from __future__ import annotations

import argparse
from typing import NamedTuple

import numpy as np

from analytic.checks import positive_int
from analytic.files import out_folder

from . import ROOT, repo_path, write_lines

__all__ = ["HypothesisRow", "best_of_hypotheses", "main"]


class HypothesisRow(NamedTuple):
    """Rates over episodes, in [0, 1]."""

    chosen: float  # the actor's own choice cages
    best: float  # at least one of its hypotheses cages
    mean: float  # the mean hypothesis cages


def best_of_hypotheses(net, env, seeds, views: int = 1) -> HypothesisRow:
    """:class:`HypothesisRow` of the crop :class:`~agents.supervised.PlacementNet` ``net`` (with
    hypotheses) on ``env``'s episodes ``seeds`` (each reset once per hypothesis); ``views``:
    the hypotheses and the choice of ``SupervisedAgent(views=views)``."""
    import torch

    from agents.scorer.cem import image_tensor
    from agents.supervised import SupervisedAgent

    agent = SupervisedAgent(net, inflate=0.0, views=views)
    chosen, best, mean = [], [], []
    for sd in seeds:
        obs, info = env.reset(seed=sd)
        x = image_tensor(obs[..., 0])
        with torch.no_grad():
            hyp = agent.net.place_all(x, views=views)[0].numpy()  # (views K, 3, 2) action
        pick = agent.act(obs, info)  # (6,)
        wins = []
        for h in hyp:
            env.reset(seed=sd)
            wins.append(bool(env.step(h.reshape(6).astype(np.float32))[4]["is_success"]))
        env.reset(seed=sd)
        chosen.append(bool(env.step(pick)[4]["is_success"]))
        best.append(any(wins))
        mean.append(float(np.mean(wins)))
    return HypothesisRow(float(np.mean(chosen)), float(np.mean(best)), float(np.mean(mean)))


def main(argv: list[str] | None = None):
    import gymnasium as gym
    import torch

    import cage_env
    from agents.evaluation import episode_seeds
    from agents.scorer.train import Validation
    from agents.supervised import PlacementNet

    from .compare import ENV_KWARGS

    torch.set_num_threads(1)
    ap = argparse.ArgumentParser(description="the actor's choice against its best hypothesis")
    ap.add_argument("--actor", action="append", default=None, help="an actor .pt (repeat)")
    ap.add_argument(
        "--views", type=int, default=1, help="also every actor on this many dihedral views"
    )
    ap.add_argument("--episodes", type=positive_int, default=500)
    ap.add_argument(
        "--set",
        choices=("test", *Validation.ALL_SETS),
        default="test",
        help="test: compare's episodes; train, edge, beyond, beyond_near: the validation sets' "
        "(agents.scorer.train.Validation), written to best_of_hypotheses_<set>.md",
    )
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--out", type=out_folder, default=None, help="folder (default results/)")
    a = ap.parse_args(argv)
    if not 1 <= a.views <= 8:
        ap.error(f"--views must be in 1..8 (the dihedral symmetries), got {a.views}")
    episodes = 3 if a.smoke else a.episodes
    if a.smoke:
        actors = [("untrained", PlacementNet(width=4, features_dim=8, hypotheses=4, crop=True))]
    else:
        paths = a.actor or [str(ROOT / "models/actor/seed0.pt")]
        actors = [(repo_path(p), p) for p in paths]
    flags = " --smoke" if a.smoke else "".join(f" --actor {name}" for name, _ in actors)
    flags += "" if a.smoke or a.episodes == 500 else f" --episodes {a.episodes}"
    flags += "" if a.smoke or a.views == 1 else f" --views {a.views}"
    flags += "" if a.set == "test" else f" --set {a.set}"
    flags += f" --out {a.out}" if a.out else ""
    views = (1, 2) if a.smoke else tuple(dict.fromkeys((1, a.views)))
    if a.set == "test":
        env = gym.make(cage_env.ENV_ID, object_set="test", **ENV_KWARGS)
        seeds, what = episode_seeds(episodes), "test episodes (those of `experiments.compare`)"
    else:
        from agents.scorer.train import Validation

        val = Validation(episodes, a.set)
        env = gym.make(cage_env.ENV_ID, **val.env_kwargs)
        seeds, what = val.seeds, f"episodes of the `{a.set}` validation set (`Validation`)"
    lines = [
        "# The actor's choice against the best of its hypotheses, on the true object",
        "",
        f"Command: `python -m experiments.best_of_hypotheses{flags}`; {episodes} {what}. "
        "Every hypothesis is stepped in the env and judged "
        "by its evaluator on the true object; 'best' is an oracle choice among them (an upper "
        "bound for any chooser). It chooses nothing.",
        "",
        "| actor | its choice cages | best of its hypotheses | mean hypothesis |",
        "|---|---|---|---|",
    ]
    for name, net in actors:
        for v in views:
            row = best_of_hypotheses(net, env, seeds, views=v)
            label = name if v == 1 else f"{name}, {v} dihedral views"
            lines.append(f"| {label} | {row.chosen:.3f} | {row.best:.3f} | {row.mean:.3f} |")
            print(lines[-1], flush=True)
    env.close()
    name = "best_of_hypotheses.md" if a.set == "test" else f"best_of_hypotheses_{a.set}.md"
    return write_lines(a, name, lines)


if __name__ == "__main__":
    main()
