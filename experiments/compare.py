"""The project's main job: learned policies against the analytic oracles on held-out objects.

Every agent acts on the same seeded episodes of ``ThreeFingerCage-v0`` with
``object_set="test"`` (held-out shape families and parameter ranges, every object robustly
cageable), then on the ``hard`` set (objects that three fingers cannot cage robustly), and
every placement is scored by the env, i.e. by :func:`analytic.evaluate` on the true object. The
tables (``results/compare.md`` and ``results/compare_hard.md``) report per agent: complete-cage
success rate with a Wilson 95 % interval (overall, and on the episodes the privileged robust
oracle cages), the success under 1 mm Gaussian finger error, mean Exp. (5) margin of the
successes, margin ratio to the privileged robust oracle (paired, on episodes both cage),
invalid-placement rate and the decision latency (wall time of ``act``, one CPU thread, median
and 95th percentile), and the success per family; then every agent paired with the depth
robust oracle on the same episodes (the episodes each cages that the other misses, and the
difference with a 95% interval and the exact McNemar p: the test of "at least the depth
oracle").
Beside each table, ``compare_episodes.csv`` (and ``_hard``) holds every agent's outcome per
episode. Plots: ``compare_bars.png`` and ``compare_examples.png`` (and ``_hard`` versions).

The oracles: the privileged ones plan on the true outline, the depth ones on the perceived
outline; each with the robust planner (the default, ``objective="robust"``) and with the paper's
planner (``objective="paper"``).

Modes
-----
- default: ``--episodes 500`` (and 200 hard episodes) with the committed models in
  ``models/`` (CPU is fine);
- ``--quick``: trains small models first (a supervised CNN on a small oracle dataset, and
  tiny PPO and SAC runs) into ``runs/quick/``, then evaluates 100 test and 40 hard episodes;
  within 10 minutes on 2 cores; writes ``results/compare_quick.md`` (and ``_hard``);
- ``--smoke``: a handful of episodes, committed models if present (else an untrained CNN),
  output under ``runs/smoke/``; for CI.

``python -m experiments.compare --quick``
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from analytic.checks import positive_int, seed_int
from analytic.files import atomic_write_text, out_folder

from . import ROOT, path_flags, repo_path

__all__ = [
    "PAIRED_WITH",
    "build_agents",
    "learned_agents",
    "main",
    "paired_lines",
    "run_comparison",
    "seed_table",
    "write_episodes",
    "write_table",
]

MODELS = ROOT / "models"
#: The env of every comparison: the default observation, with ``reward_mode="robust"`` so that
#: each episode also reports the placement's success under 1 mm finger error (the draws come
#: last in ``reset``, so the scene is the same as with the default reward).
ENV_KWARGS = dict(reward_mode="robust", robust_sigma_m=0.001, robust_samples=64)
HARD_EPISODES = {"default": 200, "quick": 40, "smoke": 2}


def build_agents(models_dir: Path, *, allow_untrained: bool = False, seed: int = 0) -> dict:
    """Name -> agent, for every agent whose model is available (privileged oracle first)."""
    from agents import (
        OracleAgent,
        PrivilegedOracleAgent,
        RandomAgent,
        TriangleHeuristicAgent,
    )
    from agents.oracle import DEPTH_PAPER, PRIVILEGED_PAPER

    robust_priv, paper_priv = PrivilegedOracleAgent(), PrivilegedOracleAgent(**PRIVILEGED_PAPER)
    robust_depth, paper_depth = OracleAgent(), OracleAgent(**DEPTH_PAPER)
    agents = {
        robust_priv.name: robust_priv,
        paper_priv.name: paper_priv,
        robust_depth.name: robust_depth,
        paper_depth.name: paper_depth,
        "triangle heuristic": TriangleHeuristicAgent(rng=np.random.default_rng([seed, 1])),
        "random": RandomAgent(rng=np.random.default_rng([seed, 2])),
    }
    sup = Path(models_dir) / "supervised.pt"
    if sup.exists() or allow_untrained:
        from agents.supervised import PlacementNet, SupervisedAgent

        agents["supervised CNN"] = SupervisedAgent(
            sup if sup.exists() else PlacementNet(width=8, features_dim=32)
        )
    for algo in ("ppo", "sac"):
        path = Path(models_dir) / algo / "model.zip"
        if path.exists():
            from agents import SB3Agent

            agents[algo.upper()] = SB3Agent.load(path, name=algo.upper())
    agents.update(learned_agents(models_dir, seed=seed))
    return agents


#: The learned agents of the scorer recipes: name, folder under ``models/``, file per seed.
LEARNED = (
    ("scorer + CEM", "scorer", "seed{k}.pt"),
    ("scorer + CEM + outline check", "scorer", "seed{k}.pt"),
    ("scorer + CEM + outline check + refinement", "scorer", "seed{k}.pt"),
    ("scorer + CEM + outline check + refinement + planner fallback", "scorer", "seed{k}.pt"),
    # the refined agent without the scorer's search (an ablation): the check and refinement on
    # the same seed's actor's hypotheses of 4 dihedral views alone (the scorer loaded, unused)
    ("distilled actor, 4 dihedral views + outline check + refinement", "scorer", "seed{k}.pt"),
    ("distilled actor", "actor", "seed{k}.pt"),
    ("distilled actor, 4 dihedral views", "actor", "seed{k}.pt"),  # ACTOR_VIEWS (tested)
    ("distilled actor + outline clearance", "actor", "seed{k}.pt"),
    # the actor's 4 views' hypotheses chosen by the outline check (a diagnostic: it perceives)
    ("distilled actor, 4 dihedral views + outline check", "actor", "seed{k}.pt"),
    # the same seed's actor with its exact chooser (agents.scorer.choice), one view
    ("distilled actor + exact chooser", "chooser", "seed{k}.pt"),
    ("PPO from actor", "ppo_finetune", "seed{k}/model.zip"),
)


def seed_name(base: str, k: int) -> str:
    """Row name of training seed ``k`` of a learned agent (seed 0 keeps the plain name)."""
    return base if k == 0 else f"{base} (seed {k})"


def is_other_seed(name: str) -> bool:
    """Whether ``name`` is a row of a training seed other than 0 (:func:`seed_name`).

    >>> is_other_seed(seed_name("distilled actor", 2)), is_other_seed("distilled actor")
    (True, False)
    """
    return name.endswith(")") and " (seed " in name


def learned_agents(models_dir: Path, *, seed: int = 0, seeds: int = 3) -> dict:
    """Name -> agent for every trained scorer, actor, actor with its exact chooser and
    fine-tuned PPO found in ``models_dir`` (training seeds 0 .. ``seeds - 1``). A chooser
    file whose actor weights are not those of the same seed's ``actor/seed<k>.pt`` is a
    ``ValueError`` (retrain the chooser after the actor)."""
    out = {}
    for base, folder, pattern in LEARNED:
        for k in range(seeds):
            path = Path(models_dir) / folder / pattern.format(k=k)
            if not path.exists():
                continue
            name = seed_name(base, k)
            if base == "scorer + CEM":
                from agents.scorer.cem import ScorerCEMAgent

                out[name] = ScorerCEMAgent(path, rng=np.random.default_rng([seed, 3, k]), name=name)
            elif folder == "scorer":  # the same scorer, its choices checked on the outline
                from agents.scorer.checked import (
                    CheckedScorerAgent,
                    check_alone_kwargs,
                    hybrid_kwargs,
                )

                actor = Path(models_dir) / "actor" / f"seed{k}.pt"  # same seed's actor
                from agents.scorer.actor import ACTOR_VIEWS

                variant = {
                    # the check alone: its own validated size, no refinement (an ablation)
                    "scorer + CEM + outline check": check_alone_kwargs(),
                    "scorer + CEM + outline check + refinement": {},
                    # no search: the actor's 4 views' hypotheses alone (an ablation)
                    "distilled actor, 4 dihedral views + outline check + refinement": dict(
                        search=False, actor_views=ACTOR_VIEWS
                    ),
                }.get(base, hybrid_kwargs())
                out[name] = CheckedScorerAgent(
                    path,
                    rng=np.random.default_rng([seed, 3, k]),
                    name=name,
                    actor=actor if actor.exists() else None,
                    **variant,
                )
            elif base == "distilled actor + outline clearance":  # a diagnostic: it perceives
                from agents.scorer.cleared import CLEARANCE_M, ClearedActorAgent

                agent = ClearedActorAgent(path, clearance_m=CLEARANCE_M)
                agent.name = name
                out[name] = agent
            elif base == "distilled actor, 4 dihedral views + outline check":  # it perceives
                from agents.scorer.actor import ACTOR_VIEWS
                from agents.scorer.checked_actor import CheckedActorAgent

                agent = CheckedActorAgent(path, views=ACTOR_VIEWS)
                agent.name = name
                out[name] = agent
            elif folder in ("actor", "chooser"):
                from agents.scorer.actor import ACTOR_INFLATE, ACTOR_VIEWS
                from agents.supervised import SupervisedAgent

                if folder == "chooser":
                    _check_chooser_actor(path, Path(models_dir) / "actor" / f"seed{k}.pt")

                # the views' row: validated, beside the actor's (one pass, one view) row
                views = ACTOR_VIEWS if base.endswith("dihedral views") else 1
                agent = SupervisedAgent(path, inflate=ACTOR_INFLATE, views=views)
                agent.name = name
                out[name] = agent
            else:
                from agents import SB3Agent

                out[name] = SB3Agent.load(path, name=name)
    return out


def _planner_counts(agent) -> tuple[int, int]:
    """(decisions a hybrid asked its planner for, plans it took): equal unless its plan
    competes with the learned choice (``fallback_competes``)."""
    return agent.fallbacks, agent.planner_wins


def _planner_share(name: str, agent, before: tuple[int, int], episodes: int) -> str:
    """``"<name> asked X%, took Y%"`` of ``episodes``, counted from ``before``.

    >>> from types import SimpleNamespace as NS
    >>> _planner_share("h", NS(fallbacks=5, planner_wins=3), (1, 1), 10)
    'h asked 40.0%, took 20.0%'
    """
    asked, taken = (a - b for a, b in zip(_planner_counts(agent), before))
    return f"{name} asked {100 * asked / episodes:.1f}%, took {100 * taken / episodes:.1f}%"


def _check_chooser_actor(chooser: Path, actor: Path) -> None:
    """``ValueError`` unless every weight of ``chooser`` outside its chooser equals the same
    weight of ``actor`` (when there is one), so that the chooser's row runs the actor's row's
    hypotheses."""
    import torch

    from agents.supervised.policy import load_placement_net

    if not actor.exists():
        return
    theirs = load_placement_net(actor).state_dict()
    ours = {
        k: v
        for k, v in load_placement_net(chooser).state_dict().items()
        if not k.startswith("chooser.")
    }
    if ours.keys() != theirs.keys() or any(not torch.equal(ours[k], theirs[k]) for k in ours):
        raise ValueError(
            f"{chooser} was not trained for {actor} (their actor weights differ): retrain it "
            "with `python -m agents.scorer.train --model chooser --actor ...`"
        )


def seed_table(summaries) -> list[str]:
    """Markdown lines: success of each learned agent over its training seeds (per seed, mean,
    standard deviation and range)."""
    by = {s.name: s for s in summaries}
    lines = []
    for base, _, _ in LEARNED:
        rows = [by[seed_name(base, k)] for k in range(3) if seed_name(base, k) in by]
        if not rows:
            continue
        from agents.aggregate import iqm_ci

        x = np.array([r.success_rate for r in rows])
        per = ", ".join(f"{100 * v:.1f}%" for v in x)
        if len(x) > 1:
            agg = iqm_ci(x, seed=0)
            sd = f"{100 * x.std(ddof=1):.1f}"
            iqm = f"{100 * agg.iqm:.1f}% [{100 * agg.ci[0]:.1f}, {100 * agg.ci[1]:.1f}]"
        else:  # one training seed (--quick): no spread to give
            sd, iqm = "n/a", "n/a (one seed)"
        lines.append(f"| {base} | {len(rows)} | {per} | {100 * x.mean():.1f}% | {sd} | {iqm} |")
    if not lines:
        return []
    return [
        "",
        "Spread over training seeds (success rate of each seed's model on the same "
        "episodes; IQM with a 95% stratified-bootstrap interval over seeds, rliable's "
        "convention, `agents.aggregate`; with 3 seeds the interval is only the seeds' "
        "range):",
        "",
        "| agent | seeds | per seed | mean | sd (points) | IQM [95% CI] |",
        "|---|---|---|---|---|---|",
        *lines,
    ]


def run_comparison(
    agents: dict,
    *,
    episodes: int,
    seed: int = 0,
    env_kwargs: dict | None = None,
    keep: int = 6,
    progress: bool = True,
):
    """Records per agent (same seeds for all) and their summaries."""
    import gymnasium as gym

    import cage_env
    from agents.evaluation import episode_seeds, run_episodes, summarise

    kw = {"object_set": "test", **ENV_KWARGS, **(env_kwargs or {})}
    seeds = episode_seeds(episodes, seed)
    env = gym.make(cage_env.ENV_ID, **kw)
    views = {}
    records = {}
    for name, agent in agents.items():
        mode = getattr(agent, "obs_mode", "uint8")
        view = None
        if mode != kw.get("obs_mode", "uint8"):
            if mode not in views:
                views[mode] = gym.make(cage_env.ENV_ID, **{**kw, "obs_mode": mode})
            view = views[mode]
        t0 = time.perf_counter()
        records[name] = run_episodes(agent, env, seeds, keep_observations=keep, view_env=view)
        if progress:
            ok = np.mean([r.success for r in records[name]])
            print(
                f"  {name:20s} {episodes} episodes in {time.perf_counter() - t0:6.1f} s, "
                f"success {ok:.3f}",
                flush=True,
            )
    for v in views.values():
        v.close()
    env.close()
    ref = records[next(iter(records))]
    summaries = [summarise(name, recs, ref) for name, recs in records.items()]
    return records, summaries


#: The agent every other is paired with, episode for episode: the depth oracle, the analytic
#: baseline that sees what the learned agents see (``agents.oracle.OracleAgent().name``).
PAIRED_WITH = "robust oracle (depth)"


def _check_same_episodes(records: dict, name: str, reference: str) -> None:
    """ValueError unless agent ``name`` ran ``reference``'s episodes (the same reset seeds, in
    the same order), so that pairing them by position is pairing them by episode."""
    mine, theirs = records[name], records[reference]
    if len(mine) != len(theirs) or any(r.seed != q.seed for r, q in zip(mine, theirs)):
        raise ValueError(f"{name!r} did not run {reference!r}'s episodes, in its order")


def paired_lines(records: dict, reference: str = PAIRED_WITH) -> list[str]:
    """The table of every agent against ``reference`` on the same episodes (its episodes
    caged that the reference misses, the reverse, and the difference with its 95% interval
    and McNemar p, :func:`agents.evaluation.paired_difference`); [] without it.

    >>> from types import SimpleNamespace as R
    >>> outcomes = {"o": (1, 1, 0, 1), "a": (1, 0, 1, 1)}
    >>> recs = {k: [R(seed=i, success=s) for i, s in enumerate(v)] for k, v in outcomes.items()}
    >>> paired_lines(recs, "o")[-1].split(" [")[0], paired_lines(recs, "o")[-1].split(" | ")[-1]
    ('| a | 1 | 1 | +0.0', '1 |')
    >>> paired_lines(recs, "missing")
    []
    """
    from agents.evaluation import paired_difference

    if reference not in records:
        return []
    ref = [bool(r.success) for r in records[reference]]
    lines = [
        "",
        f"Paired with the {reference}, episode for episode: the episodes an agent cages and "
        "it does not, the reverse, the difference in success (points) with a 95% interval "
        "(Agresti and Min's adjusted Wald interval for matched proportions), and the exact "
        "McNemar p of equal success:",
        "",
        f"| agent | cages, the {reference} not | the {reference} cages, it not "
        "| difference (points) [95% CI] | McNemar p |",
        "|---|---|---|---|---|",
    ]
    for name, recs in records.items():
        if name == reference:
            continue
        _check_same_episodes(records, name, reference)
        d = paired_difference([bool(r.success) for r in recs], ref)
        lines.append(
            f"| {name} | {d.only_first} | {d.only_second} | {100 * d.difference:+.1f} "
            f"[{100 * d.low:+.1f}, {100 * d.high:+.1f}] | {d.p_value:.2g} |"
        )
    return lines


def write_episodes(records: dict, path: Path) -> Path:
    """Every agent's outcome per episode as CSV (episode, reset seed, object, family, then
    1/0 per agent), so that any paired statistic can be recomputed from the table's run."""
    import csv
    import io

    names = list(records)
    if not names:
        raise ValueError("write_episodes needs the records of at least one agent")
    first = records[names[0]]
    for n in names[1:]:
        _check_same_episodes(records, n, names[0])
    fh = io.StringIO(newline="")
    w = csv.writer(fh)
    w.writerow(["episode", "seed", "object", "family", *names])
    for i, r in enumerate(first):
        w.writerow(
            [i, r.seed, r.object_name, r.object_family]
            + [int(bool(records[n][i].success)) for n in names]
        )
    return atomic_write_text(path, fh.getvalue())


def write_table(
    summaries,
    records,
    path: Path,
    *,
    command: str,
    notes: str = "",
    object_set: str = "test",
    paired_with: str = PAIRED_WITH,
) -> Path:
    """The comparison's markdown table at ``path`` (summaries, per family, paired with
    ``paired_with``, per seed), and beside it ``<stem>_episodes.csv``
    (:func:`write_episodes`)."""
    from agents.evaluation import AgentSummary, family_success

    header = AgentSummary.HEADER
    title = {"test": "held-out test", "hard": "hard (not robustly cageable)"}.get(
        object_set, object_set
    )
    lines = [
        f"# Learned policies versus the analytic oracles ({summaries[0].episodes} "
        f"{title} episodes)",
        "",
        f"Command: `{command}`",
        "",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
    ]
    lines += ["| " + " | ".join(s.row()) + " |" for s in summaries]
    fams = sorted({r.object_family for recs in records.values() for r in recs})
    lines += [
        "",
        f"Success rate per {object_set} family:",
        "",
        "| agent | " + " | ".join(fams) + " |",
        "|" + "---|" * (len(fams) + 1),
    ]
    for name, recs in records.items():
        fs = family_success(recs)
        lines.append(
            f"| {name} | " + " | ".join(f"{100 * fs.get(f, np.nan):.0f}%" for f in fams) + " |"
        )
    counts = {f: sum(r.object_family == f for r in next(iter(records.values()))) for f in fams}
    lines += paired_lines(records, paired_with)
    lines += [
        "",
        "Episodes per family: " + ", ".join(f"{f} {n}" for f, n in counts.items()),
        "",
        "Definitions: success = complete cage (rotation included) by the env's "
        "evaluator, with a Wilson 95% interval over episodes; cageable = episodes where "
        "the privileged robust oracle (first row) cages; success under 1 mm finger "
        "error = the mean over episodes of the placement's robust success (fraction of 64 "
        "per-episode draws of Gaussian finger error, 1 mm per axis, under which it stays a "
        'complete cage; `reward_mode="robust"`); margin = Exp. (5) translational '
        "breaking margin (finger radius included), metres x 1000; margin ratio = mean of "
        "the per-episode ratio on episodes that both the agent and the privileged robust "
        "oracle cage; latency = wall time of one `act` call on one CPU thread, median and "
        "95th percentile.",
        "",
    ]
    lines += seed_table(summaries)
    if notes:
        lines += ["", notes, ""]
    atomic_write_text(path, "\n".join(lines))  # it makes the folder
    write_episodes(records, path.with_name(f"{path.stem}_episodes.csv"))
    return path


def _quick_train(out: Path, seed: int) -> Path:
    """Small-budget versions of every model for ``--quick``, into ``out`` (laid out like
    ``models/``): the supervised CNN, PPO and SAC from scratch, and the scorer recipes (a
    small label set of the ``wide`` objects, the defaults' label set; the scorer with one
    on-policy round, the actor distilled from it, its exact chooser on 20 fresh ``wide``
    images, and PPO fine-tuned from the actor), one training seed each."""
    import torch

    from agents.scorer.actor import ACTOR_INFLATE, ActorRecipe, train_actor
    from agents.scorer.choice import ChooserRecipe, train_chooser
    from agents.scorer.finetune import finetune
    from agents.scorer.labels import make_labels
    from agents.scorer.model import save_scorer
    from agents.scorer.train import ScorerRecipe, train_scorer
    from agents.supervised.dataset import make_dataset
    from agents.supervised.policy import save_placement_net
    from agents.supervised.train import train_placement
    from agents.train import TrainConfig, train

    torch.set_num_threads(1)
    t0 = time.perf_counter()
    ds = make_dataset(n_shapes=200, poses_per_shape=4, seed=seed, progress=False)
    print(f"  dataset: {len(ds)} samples in {time.perf_counter() - t0:.0f} s", flush=True)
    res = train_placement(
        ds, epochs=40, seed=seed, max_seconds=60, progress=False, crop=True, hypotheses=8
    )
    save_placement_net(res.net, out / "supervised.pt", dict(seconds=res.seconds, inflate=0.1))
    print(
        f"  supervised: {res.epochs} epochs in {res.seconds:.0f} s, val {res.val_loss:.4f}",
        flush=True,
    )
    for algo, steps in (("ppo", 1024), ("sac", 300)):
        r = train(
            TrainConfig(
                algo=algo,
                timesteps=steps,
                n_envs=1,
                seed=seed,
                out_dir=str(out / algo),
                eval_freq=10**9,
                progress_bar=False,
            )
        )
        print(f"  {algo}: {steps} steps in {r.seconds:.0f} s", flush=True)
    t0 = time.perf_counter()
    labels = make_labels(n_objects=80, shard_size=20, workers=2, seed=seed, object_set="wide")
    print(f"  scorer labels: {len(labels)} images in {time.perf_counter() - t0:.0f} s", flush=True)
    sr = ScorerRecipe(
        object_set="wide",
        steps=300,
        onpolicy_rounds=1,
        onpolicy_keep=8,
        onpolicy_steps=100,
        eval_every=400,
        curve_episodes=0,
        cem_population=128,
    )
    sres = train_scorer(sr, seed=seed, device="cpu", labels=labels, progress=False)
    save_scorer(sres.net, out / "scorer" / f"seed{seed}.pt", dict(seconds=sres.seconds))
    print(f"  scorer: {sres.seconds:.0f} s, val {sres.metrics}", flush=True)
    ar = ActorRecipe(steps=200, eval_every=400, curve_episodes=0, cem_population=128)
    ares = train_actor(ar, sres.net, labels, seed=seed, device="cpu", progress=False)
    apath = save_placement_net(
        ares.net, out / "actor" / f"seed{seed}.pt", dict(inflate=ACTOR_INFLATE)
    )
    print(f"  actor: {ares.seconds:.0f} s (+ {ares.teacher_seconds:.0f} s teacher)", flush=True)
    fresh = make_labels(
        n_objects=20, shard_size=10, workers=2, seed=seed + 2, object_set="wide"
    )  # images the actor never saw, as chooser_wide.yml's seed-2 set
    cres = train_chooser(
        ares.net,
        ChooserRecipe(steps=100, eval_every=200),
        fresh,
        seed=seed,
        device="cpu",
        progress=False,
    )
    save_placement_net(cres.net, out / "chooser" / f"seed{seed}.pt", dict(inflate=ACTOR_INFLATE))
    print(
        f"  chooser: {len(fresh)} fresh images, {cres.seconds:.0f} s "
        f"(+ {cres.data_seconds:.0f} s data)",
        flush=True,
    )
    rec = finetune(
        apath,
        seed=seed,
        device="cpu",
        timesteps=1024,
        val_episodes=20,
        out=out / "ppo_finetune" / f"seed{seed}",
        progress=False,
    )
    print(f"  PPO from actor: {rec['timesteps']} steps in {rec['train_seconds']:.0f} s", flush=True)
    return out


def main(argv: list[str] | None = None) -> dict:
    import torch

    torch.set_num_threads(1)
    ap = argparse.ArgumentParser(description="learned versus analytic on held-out objects")
    ap.add_argument("--episodes", type=positive_int, default=None)
    ap.add_argument("--seed", type=seed_int, default=0)
    ap.add_argument("--models", default=None, help="folder with supervised.pt, ppo/, sac/")
    ap.add_argument("--out", type=out_folder, default=None, help="results folder")
    ap.add_argument(
        "--sets", default="test,hard", help="comma-separated object sets to evaluate (test, hard)"
    )
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--quick", action="store_true")
    g.add_argument("--smoke", action="store_true")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    if a.smoke:
        episodes, out, models, stem = a.episodes or 4, ROOT / "runs" / "smoke", MODELS, "compare"
    elif a.quick:
        episodes, out, stem = a.episodes or 100, ROOT / "results", "compare_quick"
        print("training small models (--quick) ...", flush=True)
        models = _quick_train(ROOT / "runs" / "quick", a.seed)
    else:
        episodes, out, models, stem = a.episodes or 500, ROOT / "results", MODELS, "compare"
    out = Path(a.out) if a.out else out
    models = Path(a.models) if a.models else models
    agents = build_agents(models, allow_untrained=a.smoke, seed=a.seed)
    cmd = (
        "python -m experiments.compare"
        + (" --quick" if a.quick else "")
        + (" --smoke" if a.smoke else "")
        + (f" --episodes {a.episodes}" if a.episodes else "")
        + path_flags(a)
    )
    opts = {name: ag.options.as_dict() for name, ag in agents.items() if hasattr(ag, "options")}
    notes = (
        "Planner options per oracle: "
        + json.dumps(opts)
        + ". The depth oracles and the outline-checked scorer "
        "perceive from the depth_m view of the same episode (agents/oracle.py, "
        "agents/scorer/checked.py). Env: default "
        "observation, " + json.dumps(ENV_KWARGS) + ". Models: " + repo_path(models) + "."
    )
    mode = "smoke" if a.smoke else ("quick" if a.quick else "default")
    result = {}
    sets = [x.strip() for x in a.sets.split(",") if x.strip()]
    if not sets or any(x not in ("test", "hard") for x in sets):
        ap.error(f"--sets must list test and/or hard, got {a.sets!r}")
    cmd += "" if a.sets == "test,hard" else f" --sets {a.sets}"
    for object_set in sets:
        n_ep = episodes if object_set == "test" else HARD_EPISODES[mode]
        print(f"evaluating {len(agents)} agents on {n_ep} {object_set} episodes ...", flush=True)
        hybrids = {
            n: _planner_counts(ag)
            for n, ag in agents.items()
            if getattr(ag, "fallback_below", None) is not None
        }
        records, summaries = run_comparison(
            agents,
            episodes=n_ep,
            seed=a.seed,
            keep=6 if not a.smoke else 2,
            env_kwargs={"object_set": object_set},
        )
        name = stem if object_set == "test" else f"{stem}_hard"
        fell = ", ".join(_planner_share(n, agents[n], c, n_ep) for n, c in hybrids.items())
        set_notes = notes + (
            f" Episodes in which the hybrid asked the depth oracle's planner, and in which it "
            f"took the planner's plan: {fell}."
            if fell
            else ""
        )
        table = write_table(
            summaries,
            records,
            out / f"{name}.md",
            command=cmd,
            notes=set_notes,
            object_set=object_set,
        )
        from agents.plots import bar_chart, placement_grid

        # The plots show training seed 0 of each learned agent (the tables have every seed).
        first = [s for s in summaries if not is_other_seed(s.name)]
        bar_chart(first, out / f"{name}_bars.png")
        placement_grid(
            {n: r for n, r in records.items() if not is_other_seed(n)},
            out / f"{name}_examples.png",
            n_examples=6 if not a.smoke else 2,
        )
        print(table.read_text())
        result[object_set] = {"summaries": summaries, "records": records, "table": table}
    print(f"done in {time.perf_counter() - t0:.0f} s; wrote {out}")
    return {**result.get("test", {}), "hard": result.get("hard")}


if __name__ == "__main__":
    main()
