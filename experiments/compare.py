"""The project's main job: learned policies against the analytic oracle on held-out objects.

Every agent acts on the same seeded episodes of ``ThreeFingerCage-v0`` with
``object_set="test"`` (held-out shape families and parameter ranges), and every placement is
scored by the env, i.e. by :func:`analytic.evaluate` on the true object. The table
(``results/compare.md``) reports per agent: complete-cage success rate (overall, and on the
episodes the privileged oracle cages), mean Exp. (5) margin of the successes, margin ratio to
the privileged oracle (paired, on episodes both cage), invalid-placement rate and the median
decision latency (wall time of ``act``, one CPU thread). Plots: ``compare_bars.png`` and
``compare_examples.png``.

Modes
-----
- default: ``--episodes 500`` with the committed models in ``models/`` (CPU is fine);
- ``--quick``: trains small models first (a supervised CNN on a small oracle dataset, and
  tiny PPO and SAC runs) into ``runs/quick/``, then evaluates 100 episodes; within 10 minutes
  on 2 cores; writes ``results/compare_quick.md``;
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

__all__ = ["build_agents", "main", "run_comparison", "write_table"]

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "models"
ORACLE_OPTIONS = dict(method="lemma1", region=1.0, clearance_m=0.003, max_points=64,
                      require_complete="fallback")
HEADER = ["agent", "episodes", "success", "success on cageable", "mean margin of successes (mm)",
          "margin ratio to privileged", "invalid", "median latency (ms)"]


def build_agents(models_dir: Path, *, allow_untrained: bool = False, seed: int = 0) -> dict:
    """Name -> agent, for every agent whose model is available (privileged oracle first)."""
    from agents import (
        OracleAgent,
        PrivilegedOracleAgent,
        RandomAgent,
        TriangleHeuristicAgent,
    )

    agents = {
        "privileged oracle": PrivilegedOracleAgent(),
        "oracle (depth)": OracleAgent(**ORACLE_OPTIONS),
        "triangle heuristic": TriangleHeuristicAgent(rng=np.random.default_rng([seed, 1])),
        "random": RandomAgent(rng=np.random.default_rng([seed, 2])),
    }
    sup = Path(models_dir) / "supervised.pt"
    if sup.exists() or allow_untrained:
        from agents.supervised import PlacementNet, SupervisedAgent

        agents["supervised CNN"] = SupervisedAgent(sup if sup.exists() else
                                                   PlacementNet(width=8, features_dim=32))
    for algo in ("ppo", "sac"):
        path = Path(models_dir) / algo / "model.zip"
        if path.exists():
            from agents import SB3Agent

            agents[algo.upper()] = SB3Agent.load(path, name=algo.upper())
    return agents


def run_comparison(agents: dict, *, episodes: int, seed: int = 0, env_kwargs: dict | None = None,
                   keep: int = 6, progress: bool = True):
    """Records per agent (same seeds for all) and their summaries."""
    import gymnasium as gym

    import cage_env
    from agents.evaluation import run_episodes, summarise

    kw = dict(object_set="test", **(env_kwargs or {}))
    seeds = [int(s) for s in np.random.default_rng([seed, 2024]).integers(0, 2**31, episodes)]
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
            print(f"  {name:20s} {episodes} episodes in {time.perf_counter() - t0:6.1f} s, "
                  f"success {ok:.3f}", flush=True)
    for v in views.values():
        v.close()
    env.close()
    ref = records[next(iter(records))]
    summaries = [summarise(name, recs, ref) for name, recs in records.items()]
    return records, summaries


def write_table(summaries, records, path: Path, *, command: str, notes: str = "") -> Path:
    from agents.evaluation import family_success

    lines = [f"# Learned policies versus the analytic oracle ({summaries[0].episodes} held-out "
             "test episodes)", "", f"Command: `{command}`", "",
             "| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    lines += ["| " + " | ".join(s.row()) + " |" for s in summaries]
    fams = sorted({r.object_family for recs in records.values() for r in recs})
    lines += ["", "Success rate per test family:", "",
              "| agent | " + " | ".join(fams) + " |", "|" + "---|" * (len(fams) + 1)]
    for name, recs in records.items():
        fs = family_success(recs)
        lines.append(f"| {name} | " + " | ".join(f"{100 * fs.get(f, np.nan):.0f}%" for f in fams)
                     + " |")
    counts = {f: sum(r.object_family == f for r in next(iter(records.values()))) for f in fams}
    lines += ["", "Episodes per family: " + ", ".join(f"{f} {n}" for f, n in counts.items()),
              "", "Definitions: success = complete cage (rotation included) by the env's "
              "evaluator; cageable = episodes where the privileged oracle finds a complete cage; "
              "margin = Exp. (5) translational breaking margin (finger radius included), "
              "metres x 1000; margin ratio = mean of the per-episode ratio on episodes that both "
              "the agent and the privileged oracle cage; latency = median wall time of one "
              "`act` call on one CPU thread.", ""]
    if notes:
        lines += [notes, ""]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines))
    return path


def _quick_train(out: Path, seed: int) -> Path:
    """Small-budget models for ``--quick`` (about 5 minutes on 2 cores)."""
    import torch

    from agents.supervised.dataset import make_dataset
    from agents.supervised.policy import save_placement_net
    from agents.supervised.train import train_placement
    from agents.train import TrainConfig, train

    torch.set_num_threads(1)
    t0 = time.perf_counter()
    ds = make_dataset(n_shapes=400, poses_per_shape=6, seed=seed, progress=False)
    print(f"  dataset: {len(ds)} samples in {time.perf_counter() - t0:.0f} s", flush=True)
    res = train_placement(ds, epochs=60, seed=seed, max_seconds=150, progress=False,
                          crop=True, hypotheses=8)
    save_placement_net(res.net, out / "supervised.pt", dict(seconds=res.seconds, inflate=0.1))
    print(f"  supervised: {res.epochs} epochs in {res.seconds:.0f} s, val {res.val_loss:.4f}",
          flush=True)
    for algo, steps in (("ppo", 2048), ("sac", 600)):
        r = train(TrainConfig(algo=algo, timesteps=steps, n_envs=1, seed=seed,
                              out_dir=str(out / algo), eval_freq=10**9, progress_bar=False))
        print(f"  {algo}: {steps} steps in {r.seconds:.0f} s", flush=True)
    return out


def main(argv: list[str] | None = None) -> dict:
    import torch

    from agents.cli import positive_int

    torch.set_num_threads(1)
    ap = argparse.ArgumentParser(description="learned versus analytic on held-out objects")
    ap.add_argument("--episodes", type=positive_int, default=None)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--models", default=None, help="folder with supervised.pt, ppo/, sac/")
    ap.add_argument("--out", default=None, help="results folder")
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
    print(f"evaluating {len(agents)} agents on {episodes} test episodes ...", flush=True)
    records, summaries = run_comparison(agents, episodes=episodes, seed=a.seed,
                                        keep=6 if not a.smoke else 2)
    cmd = "python -m experiments.compare" + (" --quick" if a.quick else "") + (
        " --smoke" if a.smoke else "") + (f" --episodes {a.episodes}" if a.episodes else "")
    notes = ("OracleAgent options: " + json.dumps(ORACLE_OPTIONS) + " (perceives from the "
             "depth_m view of the same episode; see agents/oracle.py). Models: "
             + str(models.relative_to(ROOT) if models.is_relative_to(ROOT) else models) + ".")
    table = write_table(summaries, records, out / f"{stem}.md", command=cmd, notes=notes)
    from agents.plots import bar_chart, placement_grid

    bar_chart(summaries, out / f"{stem}_bars.png")
    placement_grid(records, out / f"{stem}_examples.png", n_examples=6 if not a.smoke else 2)
    print(table.read_text())
    print(f"done in {time.perf_counter() - t0:.0f} s; wrote {table}")
    return {"summaries": summaries, "records": records, "table": table}


if __name__ == "__main__":
    main()
