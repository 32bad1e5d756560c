"""Decision latency of the learned agents: one ``act`` call on one CPU thread.

For each model found in ``models/`` (training seed 0), for a few search sizes of the CEM
agent and a few check sizes of the checked agent (on the ``depth_m`` view of the same
episodes), the wall time of ``act`` on the observations of 100 fixed test episodes (after 5
warm-up calls), median and 95th percentile, with the machine's load average when it ran
(latency on a loaded machine is pessimistic). Writes ``results/bench_agents.md``.

``python -m experiments.bench_agents`` (``--smoke``: 5 episodes, untrained tiny nets)
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from analytic.files import out_folder

from . import ROOT, write_lines

__all__ = ["main"]


def _cpu_times() -> np.ndarray | None:
    """The machine's cumulative CPU times (the ``cpu`` line of ``/proc/stat``: user, nice,
    system, idle, iowait, irq, softirq, steal, ...; clock ticks), None where there is none.

    >>> t = _cpu_times()
    >>> t is None or (len(t) >= 8 and bool((t >= 0).all()))
    True
    """
    try:
        with open("/proc/stat") as f:
            first = f.readline().split()
    except OSError:
        return None
    if not first or first[0] != "cpu" or len(first) < 9:
        return None
    return np.array([int(x) for x in first[1:]], dtype=np.int64)


def _steal_share(before: np.ndarray | None, after: np.ndarray | None) -> float | None:
    """The share of CPU time between two :func:`_cpu_times` that the hypervisor gave to
    other machines (steal), None when unknown: latency on a shared host is pessimistic by
    about that share.

    >>> before = np.array([50, 0, 10, 30, 0, 0, 0, 10])
    >>> _steal_share(before, before + [60, 0, 10, 20, 0, 0, 0, 10])
    0.1
    >>> _steal_share(None, None) is None
    True
    """
    if before is None or after is None:
        return None
    d = (after - before)[:8]  # guest times (past steal) are already counted in user time
    return float(d[7] / d.sum()) if d.sum() > 0 else None


def _latencies(agent, observations, warmup: int = 5) -> np.ndarray:
    """Seconds of ``agent.act`` on each ``(observation, info)`` pair, after ``warmup``."""
    for obs, info in observations[:warmup]:
        agent.act(obs, info)
    out = []
    for obs, info in observations:
        t = time.perf_counter()
        agent.act(obs, info)
        out.append(time.perf_counter() - t)
    return np.array(out)


#: The stages of a refined decision that :func:`stage_times` times (method names of
#: :class:`agents.scorer.checked.CheckedScorerAgent`; the perception is inside the check).
STAGES = ("proposals", "perceived_shape", "check", "refine")


def stage_times(agent, observations) -> dict[str, np.ndarray]:
    """Seconds that each of :data:`STAGES` takes in each ``agent.act`` call on the
    ``(observation, info)`` pairs (0 where a call skips it), with the check less its
    perception; ``"other"`` is the rest of the call. The agent's methods are wrapped on the
    instance for the run and restored after it.

    >>> from agents.scorer.checked import CheckedScorerAgent
    >>> from agents.scorer.model import ScorerNet
    >>> agent = CheckedScorerAgent(ScorerNet(width=4, embed=8))
    >>> img = np.zeros((64, 64, 1), np.uint8)  # nothing seen: the fallback action, no stage
    >>> t = stage_times(agent, [(img, {})])
    >>> sorted(t), float(t["refine"][0])
    (['check', 'other', 'perceived_shape', 'proposals', 'refine'], 0.0)
    """
    owners = {name: agent for name in STAGES}
    owners["perceived_shape"] = agent._perception
    spent = {name: 0.0 for name in STAGES}
    out = {name: [] for name in (*STAGES, "other")}

    def timed(name, f):
        def g(*args, **kwargs):
            t = time.perf_counter()
            try:
                return f(*args, **kwargs)
            finally:
                spent[name] += time.perf_counter() - t

        return g

    for name, owner in owners.items():
        setattr(owner, name, timed(name, getattr(owner, name)))
    try:
        for obs, info in observations:
            for name in spent:
                spent[name] = 0.0
            t = time.perf_counter()
            agent.act(obs, info)
            total = time.perf_counter() - t
            spent["check"] -= spent["perceived_shape"]
            for name in STAGES:
                out[name].append(spent[name])
            out["other"].append(total - sum(spent.values()))
    finally:
        for name, owner in owners.items():
            delattr(owner, name)
    return {name: np.array(v) for name, v in out.items()}


def main(argv: list[str] | None = None) -> Path:
    import gymnasium as gym
    import torch

    import cage_env
    from agents.oracle import OracleAgent
    from agents.scorer.actor import ACTOR_INFLATE, ACTOR_VIEWS
    from agents.scorer.cem import ScorerCEMAgent
    from agents.scorer.checked import (
        CHECK_ALONE_SIGMA_M,
        CHECK_SIGMA_M,
        PLANNER_FALLBACK_BELOW,
        REFINE_ROUNDS,
        REFINE_SAMPLES,
        CheckedScorerAgent,
        hybrid_kwargs,
    )
    from agents.scorer.model import ScorerNet, load_scorer
    from agents.supervised import PlacementNet, SupervisedAgent
    from agents.supervised.policy import load_placement_net

    torch.set_num_threads(1)
    ap = argparse.ArgumentParser(description="act latency of the learned agents")
    ap.add_argument("--models", default=str(ROOT / "models"))
    ap.add_argument("--out", type=out_folder, default=None)
    ap.add_argument("--smoke", action="store_true")
    a = ap.parse_args(argv)
    n = 5 if a.smoke else 100
    models = Path(a.models)
    seeds = np.random.default_rng([0, 4242]).integers(0, 2**31, n)
    views = {}
    for mode in ("uint8", "depth_m"):  # the checked agent reads the depth_m view
        env = gym.make(cage_env.ENV_ID, object_set="test", obs_mode=mode)
        views[mode] = [env.reset(seed=int(s)) for s in seeds]
        env.close()
    obs = views["uint8"]
    sp, ap_ = models / "scorer" / "seed0.pt", models / "actor" / "seed0.pt"
    scorer = load_scorer(sp) if sp.is_file() and not a.smoke else ScorerNet(width=8, embed=16)
    actor = (
        ap_
        if ap_.is_file() and not a.smoke
        else PlacementNet(width=8, features_dim=16, hypotheses=4, crop=True, refine=2)
    )
    rows, cpu0 = [], _cpu_times()
    for it, pop in ((4, 256), (3, 256), (4, 128), (3, 128)):
        agent = ScorerCEMAgent(scorer, rng=np.random.default_rng(0), iterations=it, population=pop)
        rows.append(
            (
                f"scorer + CEM, {it} x {pop}" + (" (default)" if (it, pop) == (4, 256) else ""),
                _latencies(agent, obs),
            )
        )
    actor_net = load_placement_net(actor) if isinstance(actor, Path) else actor
    # (candidates, with the actor, refinement rounds, refinement draws, check's sigma (m),
    # compare's row): the refined agent at its default sigma and at the 1 mm before the
    # beyond set chose 2 mm (the same run, so the two compare like for like)
    checked = (
        (16, True, REFINE_ROUNDS, REFINE_SAMPLES, CHECK_SIGMA_M, " (default; as in compare)"),
        (16, True, REFINE_ROUNDS, 64, CHECK_SIGMA_M, " (the 64 draws before the draws rule)"),
        (16, True, REFINE_ROUNDS, 64, CHECK_ALONE_SIGMA_M, " (and the 1 mm before beyond)"),
        (16, True, 2, 32, CHECK_SIGMA_M, ""),
        (32, True, 0, 0, CHECK_ALONE_SIGMA_M, " (as in compare, check alone)"),
        (32, False, 0, 0, CHECK_ALONE_SIGMA_M, ""),
    )
    for k, with_actor, rounds, draws, sigma, note in checked:
        agent = CheckedScorerAgent(
            scorer,
            rng=np.random.default_rng(0),
            candidates=k,
            actor=actor_net if with_actor else None,
            sigma_m=sigma,
            refine_rounds=rounds,
            refine_samples=max(draws, 1),
        )
        hyp = f" + {actor_net.config['hypotheses']} of the actor" if with_actor else ""
        ref = f", refined {rounds} rounds x {draws} draws" if rounds else ""
        rows.append(
            (
                f"scorer + CEM + outline check at {sigma * 1e3:g} mm, {k}{hyp} candidates x "
                f"{agent.samples} draws" + ref + note,
                _latencies(agent, views["depth_m"]),
            )
        )
    # The refined agent without its search (compare's ablation row): the check and refinement
    # on the actor's 4 views' hypotheses alone
    agent = CheckedScorerAgent(
        scorer,
        rng=np.random.default_rng(0),
        actor=actor_net,
        actor_views=ACTOR_VIEWS,
        search=False,
    )
    rows.append(
        (
            f"outline check + refinement on the actor's {ACTOR_VIEWS} dihedral views alone, no "
            "search (an ablation; as in compare)",
            _latencies(agent, views["depth_m"]),
        )
    )
    # The hybrid of compare: the default checked agent, the depth oracle's planner when the
    # refined choice is weak; and that planner alone, for its cost.
    agent = CheckedScorerAgent(
        scorer, rng=np.random.default_rng(0), actor=actor_net, **hybrid_kwargs()
    )
    t = _latencies(agent, views["depth_m"])
    calls = n + min(5, n)
    how = "competing with" if agent.fallback_competes else "replacing"
    rows.append(
        (
            f"scorer + CEM + outline check + refinement + planner fallback below "
            f"{PLANNER_FALLBACK_BELOW:g}, {how} the refined choice (as in compare; it asked "
            f"the planner on {agent.fallbacks} of {calls} calls)",
            t,
        )
    )
    rows.append(("robust oracle (depth)", _latencies(OracleAgent(), views["depth_m"])))
    one = SupervisedAgent(actor, inflate=ACTOR_INFLATE)
    rows.append(("distilled actor", _latencies(one, obs)))
    on_views = SupervisedAgent(actor, inflate=ACTOR_INFLATE, views=ACTOR_VIEWS)
    rows.append((f"distilled actor, {ACTOR_VIEWS} dihedral views", _latencies(on_views, obs)))
    from agents.scorer.cleared import CLEARANCE_M, ClearedActorAgent

    rows.append(
        (
            f"distilled actor + outline clearance {CLEARANCE_M * 1e3:g} mm (a diagnostic)",
            _latencies(ClearedActorAgent(actor, clearance_m=CLEARANCE_M), views["depth_m"]),
        )
    )
    from agents.scorer.checked_actor import CheckedActorAgent

    for v in (1, ACTOR_VIEWS):  # the actor's hypotheses chosen by the outline check
        checked = CheckedActorAgent(actor, views=v)
        rows.append((f"{checked.name} (a diagnostic)", _latencies(checked, views["depth_m"])))
    chooser = models / "chooser" / "seed0.pt"
    if a.smoke:  # the tiny actor with an untrained chooser, so that the row is exercised
        from agents.scorer.choice import with_chooser

        chooser = with_chooser(actor_net, 2)
    if a.smoke or chooser.exists():  # the actor with its exact chooser, one view
        rows.append(
            (
                "distilled actor + exact chooser",
                _latencies(SupervisedAgent(chooser, inflate=ACTOR_INFLATE), obs),
            )
        )
    # Where the default refined decision's time goes (the same observations, after its own
    # warm-up calls in the rows above)
    refined = CheckedScorerAgent(scorer, rng=np.random.default_rng(0), actor=actor_net)
    _latencies(refined, views["depth_m"][: min(5, n)], warmup=0)
    stages = stage_times(refined, views["depth_m"])
    load, steal = os.getloadavg()[0], _steal_share(cpu0, _cpu_times())
    stolen = "" if steal is None else f", {100 * steal:.0f}% of CPU time stolen by the host"
    lines = [
        "# Decision latency of the learned agents",
        "",
        f"Command: `python -m experiments.bench_agents{' --smoke' if a.smoke else ''}"
        f"{f' --out {a.out}' if a.out else ''}`; "
        f"{n} test observations, one CPU thread, load average {load:.1f} when run "
        f"(2 cores{stolen}).",
        "",
        "| agent | median ms | p95 ms |",
        "|---|---|---|",
    ]
    lines += [
        f"| {name} | {1e3 * np.median(t):.1f} | {1e3 * np.percentile(t, 95):.1f} |"
        for name, t in rows
    ]
    what = {
        "proposals": "proposals: the scorer's CEM search and the actor's hypotheses",
        "perceived_shape": "perception: the outline from the depth image and its shape",
        "check": "the check on the outline (robust success of the candidates)",
        "refine": "the refinement on the outline",
        "other": "the rest (image conversion, repair, notes)",
    }
    lines += [
        "",
        "Where the default refined decision's time goes (the default refined agent of the "
        "rows above again, on the same observations; milliseconds per call):",
        "",
        "| stage | median ms | mean ms |",
        "|---|---|---|",
    ]
    lines += [
        f"| {what[k]} | {1e3 * np.median(v):.1f} | {1e3 * np.mean(v):.1f} |"
        for k, v in stages.items()
    ]
    path = write_lines(a, "bench_agents.md", lines)
    print("\n".join(lines))
    return path


if __name__ == "__main__":
    main()
