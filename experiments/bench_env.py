"""Benchmark of ``ThreeFingerCage-v0``: episodes (reset + step) per second.

Prints, for 64 x 64 observations with the Kinect noise on:

- single process, cold: the first pass, which builds the evaluator's per-shape data
  (``analytic.ConvexShape``, about 2 ms per object) for each catalogue object it meets;
- single process, warm: once the catalogue's shapes are cached (``precompute_shapes()``, the
  steady state of training);
- single process with ``object_pool_size=None`` (a fresh random shape every episode, which
  runs the robust planner on each draw for the set's robustness filter);
- the vector envs, side by side in one run, warm, at K = 16 and K = 64 envs (catalogue of
  ``--vec-pool`` shapes, so that K separate single envs can each precompute theirs quickly):

  - native: ``gym.make_vec("ThreeFingerCage-v0", num_envs=K)``, the batched
    :class:`cage_env.vector.ThreeFingerCageVectorEnv` (one process, one MuJoCo model and
    renderer for the K envs);
  - K single envs stepped one after the other in this process
    (``vectorization_mode="sync"`` with same-step autoreset: K models, K GL contexts);
  - async workers (``vectorization_mode="async"``, same-step autoreset, one env per worker
    process): ``--workers`` of them, and K = 16 of them (64 processes are not started);

  and the speed-up of each over the single-process, single-env rate (the warm row, measured
  again with the same catalogue). One vector step is one episode per env.

Run: ``python -m experiments.bench_env`` (``--quick`` for a short run, ``--smoke`` for the CI
check that every row runs: a few episodes, K = 4, not a measurement). It prints its tables
and writes them to ``results/bench_env.md`` (``results/bench_env_quick.md`` for
``--quick``; ``--out`` for another folder, ``runs/smoke`` for ``--smoke``).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from analytic.checks import positive_int
from analytic.files import out_folder

from . import path_flags, write_lines

ENV_ID = "ThreeFingerCage-v0"


def _episodes_per_s(env, n: int, seed: int = 0) -> float:
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, size=(n, 6)).astype(np.float32)
    env.reset(seed=seed)
    env.step(actions[0])
    t = time.perf_counter()
    for a in actions:
        env.reset()
        env.step(a)
    return n / (time.perf_counter() - t)


def bench_single(n: int, pool: int | None = 1000) -> tuple[float, float]:
    """(cold, warm) episodes per second in this process."""
    import gymnasium as gym

    import cage_env  # noqa: F401

    env = gym.make(ENV_ID, object_pool_size=pool)
    cold = _episodes_per_s(env, n, seed=1)
    env.unwrapped.precompute_shapes()
    warm = _episodes_per_s(env, n, seed=2)
    env.close()
    return cold, warm


def _vector_rate(venv, n: int, seed: int = 0) -> float:
    """Episodes per second of a warm same-step vector env over about ``n`` episodes."""
    k = venv.num_envs
    rng = np.random.default_rng(seed)
    steps = max(2, n // k)
    actions = rng.uniform(-1, 1, size=(steps + 1, k, 6)).astype(np.float32)
    venv.reset(seed=seed)
    venv.step(actions[0])  # first render: GL contexts
    t = time.perf_counter()
    for a in actions[1:]:
        venv.step(a)
    return steps * k / (time.perf_counter() - t)


def _same_step():
    import gymnasium as gym

    return {"autoreset_mode": gym.vector.AutoresetMode.SAME_STEP}


def bench_native(n: int, k: int, pool: int = 100) -> float:
    """Episodes per second of the native vector env of ``k`` envs, warm."""
    import gymnasium as gym

    import cage_env  # noqa: F401

    venv = gym.make_vec(ENV_ID, num_envs=k, object_pool_size=pool)
    venv.unwrapped.precompute_shapes()
    rate = _vector_rate(venv, n)
    venv.close()
    return rate


def bench_sequential(n: int, k: int, pool: int = 100) -> float:
    """Episodes per second of ``k`` separate single envs stepped in turn in this process
    (Gymnasium's ``SyncVectorEnv``, same-step autoreset), warm."""
    import gymnasium as gym

    import cage_env  # noqa: F401

    venv = gym.make_vec(
        ENV_ID,
        num_envs=k,
        vectorization_mode="sync",
        vector_kwargs=_same_step(),
        object_pool_size=pool,
    )
    venv.call("precompute_shapes")
    rate = _vector_rate(venv, n)
    venv.close()
    return rate


def bench_async(n: int, workers: int = 2, pool: int = 1000) -> float:
    """Episodes per second with an async vector env of ``workers`` processes, after warm-up."""
    import gymnasium as gym

    venv = gym.make_vec(
        f"cage_env:{ENV_ID}",
        num_envs=workers,
        vectorization_mode="async",
        vector_kwargs=_same_step(),
        object_pool_size=pool,
    )
    venv.reset(seed=0)
    venv.call("precompute_shapes")  # fill the workers' shape caches
    rate = _vector_rate(venv, n)
    venv.close()
    return rate


def _single_warm(n: int, pool: int) -> float:
    """The warm single-env rate with a catalogue of ``pool`` shapes (the vector rows' base)."""
    import gymnasium as gym

    import cage_env  # noqa: F401

    env = gym.make(ENV_ID, object_pool_size=pool)
    env.unwrapped.precompute_shapes()
    rate = _episodes_per_s(env, n, seed=2)
    env.close()
    return rate


def vector_table(
    n: int, ks=(16, 64), workers: int = 2, pool: int = 100, rounds: int = 2, max_async: int = 16
) -> list[dict]:
    """Rows ``{"config", "k", "rate", "speedup"}``, the best of ``rounds`` interleaved rounds
    (the machine is shared: the best is the least disturbed)."""
    best: dict[tuple, float] = {}

    def note(key, rate):
        best[key] = max(best.get(key, 0.0), rate)

    for _ in range(rounds):
        note(("single env, one process", 1), _single_warm(n, pool))
        for k in ks:
            note(("native vector env", k), bench_native(n, k, pool))
            note((f"{k} single envs, sequential (sync)", k), bench_sequential(n, k, pool))
            if k <= max_async:
                note((f"async, {k} workers", k), bench_async(n, k, pool))
        note((f"async, {workers} workers", workers), bench_async(n, workers, pool))
    base = best[("single env, one process", 1)]
    return [{"config": c, "k": k, "rate": r, "speedup": r / base} for (c, k), r in best.items()]


def main(argv=None) -> Path:
    """Run the benchmark, print its tables and write them, with the command and the load
    average, to ``bench_env.md`` (``bench_env_quick.md`` for ``--quick``) in ``results/``
    (``--out``; a ``--smoke`` run writes to ``runs/smoke``); the file's path."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=positive_int, default=3000, help="episodes per measurement")
    p.add_argument("--workers", type=positive_int, default=2)
    p.add_argument(
        "--vec-pool",
        type=positive_int,
        default=100,
        help="catalogue size of the vector-env rows (default 100)",
    )
    p.add_argument(
        "--rounds",
        type=positive_int,
        default=2,
        help="interleaved rounds of the vector rows; the best is printed",
    )
    p.add_argument("--quick", action="store_true", help="300 episodes per measurement")
    p.add_argument(
        "--smoke",
        action="store_true",
        help="CI: every row runs, a few episodes each, K = 4 (not a measurement)",
    )
    p.add_argument(
        "--out", type=out_folder, default=None, help="folder of the table (default results/)"
    )
    args = p.parse_args(argv)
    flags = [f for f in ("--quick", "--smoke") if getattr(args, f[2:])]
    flags += [  # the options given, so that the Command line is the run's own
        f"--{k.replace('_', '-')} {getattr(args, k)}"
        for k in ("episodes", "workers", "vec_pool", "rounds")
        if getattr(args, k) != p.get_default(k)
    ]
    if args.smoke:
        rows = vector_table(16, ks=(4,), workers=2, pool=16, rounds=1)
        lines = [
            f"smoke: {r['config']:40s} K={r['k']:3d} {r['rate']:7.0f} episodes/s" for r in rows
        ]
        print("\n".join(lines))
        return write_lines(
            args, "bench_env_smoke.md", ["# bench_env smoke (not a measurement)", "", *lines]
        )
    n = 300 if args.quick else args.episodes
    cold, warm = bench_single(n)
    # A fresh draw runs the robust planner (the set's robustness filter): 0.05-1.5 s each.
    _, fresh = bench_single(max(n // 100, 10), pool=None)
    rows = vector_table(n, workers=args.workers, pool=args.vec_pool, rounds=args.rounds)
    lines = [
        "# Episodes (reset + step) per second of ThreeFingerCage-v0",
        "",
        f"Command: `python -m experiments.bench_env{''.join(' ' + f for f in flags)}"
        f"{path_flags(args)}`; 64 x 64 observations with the Kinect noise, {n} episodes per "
        f"measurement; load average {os.getloadavg()[0]:.1f} when it finished (2-core "
        "machine: a loaded one is pessimistic).",
        "",
        "| single process | episodes/s |",
        "|---|---|",
        f"| catalogue of 1000, cold (the first pass builds the shapes' data) | {cold:.0f} |",
        f"| catalogue of 1000, warm | {warm:.0f} |",
        f"| fresh shape each episode (the robust planner per draw) | {fresh:.1f} |",
        "",
        f"Vector envs, warm, catalogue of {args.vec_pool}, same-step autoreset, best of "
        f"{args.rounds} rounds (speed-up: over the single env in one process, measured again "
        "on the same catalogue):",
        "",
        "| configuration | K | episodes/s | speed-up |",
        "|---|---|---|---|",
        *(f"| {r['config']} | {r['k']} | {r['rate']:.0f} | {r['speedup']:.2f}x |" for r in rows),
    ]
    print("\n".join(lines))
    return write_lines(args, "bench_env_quick.md" if args.quick else "bench_env.md", lines)


if __name__ == "__main__":
    main()
