"""Is the actor's limit its choice or its hypotheses? Each of the distilled actor's hypotheses
scored on the true object, on the test episodes of ``experiments.compare``.

For every episode, every hypothesis of the actor (``PlacementNet.place_all``, the fingers the
actor would place if it chose that one) is stepped in the env, whose evaluator judges it on the
true object: the success of the actor's own choice (its largest logit, what
:class:`~agents.supervised.policy.SupervisedAgent` does), of the best of its hypotheses (an
oracle choice: the upper bound of any chooser among them), and the mean over hypotheses. It
measures, and chooses nothing: the test set is not used for any choice.

Writes ``results/best_of_hypotheses.md``.

``--pool`` (two actors or more: the training seeds of one recipe) adds a table of the
actors as one ensemble, on the same episodes: every actor's own choice, the choice among all
their hypotheses by the largest of each actor's log-softmax over its own (its logits are
comparable only among its own hypotheses), the same with the consensus bonus of
:func:`~agents.supervised.model.consensus_scores` across actors (radius 0.05 crop units, the
views' radius), whether any actor's own choice cages, and the best of all the hypotheses.

The ensemble's question, with its rule fixed before its run: would the three default actors
(``models/actor/seed{0,1,2}.pt``, about three times the actor's 0.5 ms, within its 2 ms)
choose better together than the best of them alone? They are judged on their own ranges
first, on fresh episodes (``--object-seed 21``, 600 per set) of the train families, ``edge``
and ``beyond_near``, all inside the ``wide`` labels' ranges; only if pooling passes there is
it worth the stand-in (three ``wide_proxy`` actors judged on ``beyond_near``, between their
ranges, as the test set is between the defaults'). Rule: the better of the pooled choice and
the pooled choice with consensus passes when it is at least 2 points above the best actor's
own choice on two of the three sets and at most 1 point under it on the third. An ad hoc
script (not in the repository, so not a figure of record) had shown the same rows on
``--object-seed 20`` before the rule was written: within about a point of the mean of the
three actors' own choices, under the best one's. Outcome
(``results/best_of_hypotheses_{train,edge,beyond_near}_object_seed21_pooled.md``): against
the best actor's 0.843 / 0.755 / 0.443, pooled 0.820 / 0.755 / 0.427 and with consensus
0.803 / 0.762 / 0.437, so neither passes, and no stand-in was trained.

``--check`` (a diagnostic; it perceives, so it is not the one-pass actor) adds a table of
each actor's hypotheses chosen by the outline check of the checked agents
(:class:`agents.scorer.checked_actor.CheckedActorAgent`, whose choice this is; the check at
its defaults: robust success at 2 mm on 16 draws on the outline perceived from the depth
view, ties to the larger perceived margin, then to the actor's logit); with no outline
perceived, the actor's own choice. It
asks how much of the gap between the actor's choice and its best hypothesis a choice by the
perceived geometry closes, at about 2-3 ms of perception and check on top of the actor.
``--check-on uint8`` runs the check on the env's uint8 height image instead of the depth in
metres (perception then reads the dropouts as table): the images that the label sets hold,
which a chooser trained to rank as the check ranks would learn from.

``python -m experiments.best_of_hypotheses --actor models/actor/seed0.pt --actor ...``
(``--episodes``, default 500; ``--views N``: every actor also on N dihedral views, its
``views N K`` hypotheses and the choice among them; ``--set train|edge|beyond|beyond_near``: on a
validation set's episodes instead, ``results/best_of_hypotheses_<set>.md``, with
``--object-seed`` (default 1) for fresh ones; ``--pool``: the ensemble table as well;
``--smoke``: untrained actors, 3 episodes)
"""

from __future__ import annotations

import argparse
from typing import NamedTuple

import numpy as np

from analytic.checks import positive_int
from analytic.files import out_folder

from . import ROOT, repo_path, write_lines

__all__ = [
    "CONSENSUS_RADIUS",
    "CheckedRow",
    "HypothesisRow",
    "PooledRow",
    "best_of_hypotheses",
    "checked_choice",
    "main",
    "pooled",
    "successes",
]


class HypothesisRow(NamedTuple):
    """Rates over episodes, in [0, 1]."""

    chosen: float  # the actor's own choice cages
    best: float  # at least one of its hypotheses cages
    mean: float  # the mean hypothesis cages


def successes(env, seed: int, actions, memo: dict | None = None) -> list[bool]:
    """Whether each action ``(6,)`` of ``actions`` cages in ``env``'s episode ``seed``, the
    env reset before each. ``memo``: a dict shared by the calls of one run on one env; an
    action already stepped in that episode (the same float32 values) is answered from it,
    since the outcome depends on the episode's seed and the action alone."""
    wins = []
    for a in actions:
        a = np.asarray(a, np.float32).reshape(6)
        key = (seed, a.tobytes())
        if memo is not None and key in memo:
            wins.append(memo[key])
            continue
        env.reset(seed=seed)
        win = bool(env.step(a)[4]["is_success"])
        if memo is not None:
            memo[key] = win
        wins.append(win)
    return wins


#: The pooled consensus's radius (crop frame): that of the views' consensus
#: (``results/tune_actor_consensus.md``), set before that run and not tuned.
CONSENSUS_RADIUS = 0.05


class PooledRow(NamedTuple):
    """Rates over episodes, in [0, 1], of actors taken together."""

    own: tuple[float, ...]  # each actor's own choice cages
    pooled: float  # the largest log-softmax among all their hypotheses cages
    consensus: float  # the same plus the consensus bonus across actors cages
    any_own: float  # at least one actor's own choice cages
    best: float  # at least one of all their hypotheses cages


def pooled(nets, env, seeds, memo: dict | None = None) -> PooledRow:
    """:class:`PooledRow` of the crop :class:`~agents.supervised.PlacementNet` s ``nets`` (each
    with the same number K of hypotheses) on ``env``'s episodes ``seeds``; every hypothesis
    is stepped in the env (each episode reset once per hypothesis) unless ``memo``
    (:func:`successes`) has it."""
    import torch

    from agents.scorer.cem import image_tensor
    from agents.supervised.crop import canonical_crop, from_crop
    from agents.supervised.model import consensus_scores

    nets = [net.eval() for net in nets]
    n = len(nets)
    rows = []  # per episode: own choices (n,), pooled, consensus, any own, best
    for sd in seeds:
        obs, _ = env.reset(seed=sd)
        with torch.no_grad():
            crops, c, s = canonical_crop(image_tensor(obs[..., 0]))
            outs = [net.forward_all(crops, s) for net in nets]
            fingers = torch.cat([f for f, _ in outs], 1)  # (1, n K, 3, 2) crop frame
            logp = torch.cat([torch.log_softmax(lg, 1) for _, lg in outs], 1)  # (1, n K)
            agree = consensus_scores(fingers, logp, n, CONSENSUS_RADIUS)[0]
            k = fingers.shape[1] // n
            acts = from_crop(fingers.reshape(1, -1, 2), c, s).reshape(-1, 6).clamp(-1.0, 1.0)
        wins = successes(env, sd, acts.numpy(), memo)
        own = [wins[i * k + int(logp[0, i * k : (i + 1) * k].argmax())] for i in range(n)]
        pick, pick_agree = int(logp[0].argmax()), int(agree.argmax())
        rows.append([*own, wins[pick], wins[pick_agree], any(own), any(wins)])
    m = np.mean(np.array(rows, dtype=float), axis=0)
    return PooledRow(tuple(float(x) for x in m[:n]), *(float(x) for x in m[n:]))


def best_of_hypotheses(net, env, seeds, views: int = 1, memo: dict | None = None) -> HypothesisRow:
    """:class:`HypothesisRow` of the crop :class:`~agents.supervised.PlacementNet` ``net`` (with
    hypotheses) on ``env``'s episodes ``seeds`` (each reset once per hypothesis, unless
    ``memo`` has it: :func:`successes`); ``views``: the hypotheses and the choice of
    ``SupervisedAgent(views=views)``."""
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
        wins = successes(env, sd, hyp, memo)
        chosen.extend(successes(env, sd, [pick], memo))
        best.append(any(wins))
        mean.append(float(np.mean(wins)))
    return HypothesisRow(float(np.mean(chosen)), float(np.mean(best)), float(np.mean(mean)))


class CheckedRow(NamedTuple):
    """Rates over episodes, in [0, 1], of one actor's hypotheses chosen by the outline check."""

    own: float  # the actor's own choice cages
    checked: float  # the check's choice cages
    best: float  # at least one hypothesis cages
    no_outline: float  # episodes without a perceived outline (the own choice taken)


def checked_choice(agent, env, view_env, seeds, memo: dict | None = None) -> CheckedRow:
    """:class:`CheckedRow` of a :class:`~agents.scorer.checked_actor.CheckedActorAgent`
    ``agent`` on ``env``'s episodes ``seeds``: its actor's hypotheses on its views (from
    ``env``'s uint8 observation), chosen by its :meth:`~agents.scorer.checked_actor.
    CheckedActorAgent.choose` on the observation of ``view_env`` (the same env arguments
    with the ``obs_mode`` the check perceives, ``"depth_m"`` as the agent asks; reset with
    the same seed: the same scene and noise). Outcomes as :func:`successes`."""
    from agents.evaluation import same_scene

    rows = []  # per episode: own, checked, best, no outline
    for sd in seeds:
        obs, info = env.reset(seed=sd)
        seen, seen_info = view_env.reset(seed=sd)
        same_scene(info, seen_info, sd)
        acts, prob = agent.hypotheses(obs[..., 0])
        wins = successes(env, sd, acts, memo)
        ch = agent.choose(acts, prob, seen, seen_info)
        rows.append([wins[ch.own], wins[ch.index], any(wins), ch.no_outline])
    m = np.mean(np.array(rows, dtype=float), axis=0)
    return CheckedRow(*(float(x) for x in m))


def main(argv: list[str] | None = None):
    import gymnasium as gym
    import torch

    import cage_env
    from agents.evaluation import episode_seeds
    from agents.scorer.train import Validation
    from agents.supervised import PlacementNet
    from agents.supervised.policy import load_placement_net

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
    ap.add_argument(
        "--object-seed",
        type=positive_int,
        default=1,
        help="the validation set's catalogue seed (fresh episodes; not with the test set)",
    )
    ap.add_argument("--pool", action="store_true", help="the actors as one ensemble, too")
    ap.add_argument(
        "--check", action="store_true", help="also the outline check's choice (it perceives)"
    )
    ap.add_argument(
        "--check-on",
        choices=("depth_m", "uint8"),
        default="depth_m",
        help="the observation the check perceives: depth in metres, or the uint8 image",
    )
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--out", type=out_folder, default=None, help="folder (default results/)")
    a = ap.parse_args(argv)
    if not 1 <= a.views <= 8:
        ap.error(f"--views must be in 1..8 (the dihedral symmetries), got {a.views}")
    if a.object_seed != 1 and a.set == "test":
        ap.error("--object-seed is for a validation set's episodes (--set), not the test set")
    episodes = 3 if a.smoke else a.episodes
    if a.smoke:
        torch.manual_seed(0)
        actors = [
            (f"untrained {i}", PlacementNet(width=4, features_dim=8, hypotheses=4, crop=True))
            for i in range(2 if a.pool else 1)
        ]
    else:
        paths = a.actor or [str(ROOT / "models/actor/seed0.pt")]
        actors = [(repo_path(p), load_placement_net(p)) for p in paths]
    if a.pool and len(actors) < 2:
        ap.error("--pool needs two actors or more (--actor, repeated)")
    flags = " --smoke" if a.smoke else "".join(f" --actor {name}" for name, _ in actors)
    flags += "" if a.smoke or a.episodes == 500 else f" --episodes {a.episodes}"
    flags += "" if a.smoke or a.views == 1 else f" --views {a.views}"
    flags += "" if a.set == "test" else f" --set {a.set}"
    flags += "" if a.object_seed == 1 else f" --object-seed {a.object_seed}"
    flags += " --pool" if a.pool else ""
    flags += " --check" if a.check else ""
    flags += "" if a.check_on == "depth_m" else f" --check-on {a.check_on}"
    flags += f" --out {a.out}" if a.out else ""
    views = (1, 2) if a.smoke else tuple(dict.fromkeys((1, a.views)))
    if a.set == "test":
        env_kwargs = dict(object_set="test", **ENV_KWARGS)
        seeds, what = episode_seeds(episodes), "test episodes (those of `experiments.compare`)"
    else:
        val = Validation(episodes, a.set, a.object_seed)
        env_kwargs = dict(val.env_kwargs)
        seeds = val.seeds
        what = (
            f"episodes of the `{a.set}` validation set (`Validation`, "
            f"`object_seed={a.object_seed}`)"
        )
    env = gym.make(cage_env.ENV_ID, **env_kwargs)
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
    memo: dict = {}  # every table of this run steps each (episode, action) once
    for name, net in actors:
        for v in views:
            row = best_of_hypotheses(net, env, seeds, views=v, memo=memo)
            label = name if v == 1 else f"{name}, {v} dihedral views"
            lines.append(f"| {label} | {row.chosen:.3f} | {row.best:.3f} | {row.mean:.3f} |")
            print(lines[-1], flush=True)
    if a.pool:
        nets = [net for _, net in actors]
        row = pooled(nets, env, seeds, memo)
        lines += [
            "",
            f"## The {len(nets)} actors as one ensemble",
            "",
            "The same episodes. Pooled: the largest of each actor's log-softmax over its own "
            "hypotheses, among all of them; with consensus: plus `log(1 + n)`, `n` the other "
            f"actors holding a hypothesis within {CONSENSUS_RADIUS} crop units of it.",
            "",
            "| each actor's own choice cages | pooled choice | pooled, with consensus "
            "| any actor's own choice | best of all hypotheses |",
            "|---|---|---|---|---|",
            f"| {' / '.join(f'{x:.3f}' for x in row.own)} | {row.pooled:.3f} | "
            f"{row.consensus:.3f} | {row.any_own:.3f} | {row.best:.3f} |",
        ]
        print(lines[-1], flush=True)
    if a.check:
        from agents.scorer.checked_actor import CheckedActorAgent

        view_env = gym.make(cage_env.ENV_ID, **{**env_kwargs, "obs_mode": a.check_on})
        lines += [
            "",
            "## Each actor's hypotheses chosen by the outline check (a diagnostic: it perceives)",
            "",
            "The same episodes. The checked agents' check "
            "(`CheckedActorAgent`, the check's defaults: robust success at 2 mm on 16 draws "
            f"on the outline perceived from the `{a.check_on}` observation, ties to the larger "
            "perceived margin, "
            "then to the actor's logit) picks among each actor's hypotheses; with no outline "
            "perceived the actor's own choice is taken.",
            "",
            "| actor | its choice cages | the check's choice | best of its hypotheses "
            "| no outline |",
            "|---|---|---|---|---|",
        ]
        for name, net in actors:
            for v in views:
                agent = CheckedActorAgent(net, views=v)
                row = checked_choice(agent, env, view_env, seeds, memo)
                label = name if v == 1 else f"{name}, {v} dihedral views"
                lines.append(
                    f"| {label} | {row.own:.3f} | {row.checked:.3f} | {row.best:.3f} | "
                    f"{row.no_outline:.3f} |"
                )
                print(lines[-1], flush=True)
        view_env.close()
    env.close()
    name = "best_of_hypotheses" + ("" if a.set == "test" else f"_{a.set}")
    name += ("" if a.object_seed == 1 else f"_object_seed{a.object_seed}") + "_pooled" * a.pool
    name += "_checked" * a.check + ("" if a.check_on == "depth_m" else f"_{a.check_on}")
    return write_lines(a, name + ".md", lines)


if __name__ == "__main__":
    main()
