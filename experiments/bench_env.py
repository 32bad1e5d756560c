"""Benchmark of ``ThreeFingerCage-v0``: episodes (reset + step) per second.

Prints, for 64 x 64 observations with the Kinect noise on:

- single process, cold: the first pass, which builds the evaluator's per-shape data
  (``analytic.ConvexShape``, about 2 ms per object) for each catalogue object it meets;
- single process, warm: once the catalogue's shapes are cached (``precompute_shapes()``, the
  steady state of training);
- single process with ``object_pool_size=None`` (a fresh random shape every episode, which
  runs the robust planner on each draw for the set's robustness filter);
- ``gymnasium.make_vec(..., vectorization_mode="async")`` with 2 workers (same-step autoreset,
  so one vector step is one episode per worker), warm.

Run: ``python -m experiments.bench_env`` (``--quick`` for a short run).
"""

from __future__ import annotations

import argparse
import time

import numpy as np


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

    env = gym.make("ThreeFingerCage-v0", object_pool_size=pool)
    cold = _episodes_per_s(env, n, seed=1)
    env.unwrapped.precompute_shapes()
    warm = _episodes_per_s(env, n, seed=2)
    env.close()
    return cold, warm


def bench_async(n: int, workers: int = 2, pool: int = 1000) -> float:
    """Episodes per second with an async vector env of ``workers`` processes, after warm-up."""
    import gymnasium as gym

    venv = gym.make_vec("cage_env:ThreeFingerCage-v0", num_envs=workers,
                        vectorization_mode="async",
                        vector_kwargs={"autoreset_mode": gym.vector.AutoresetMode.SAME_STEP},
                        object_pool_size=pool)
    rng = np.random.default_rng(0)
    venv.reset(seed=0)
    venv.call("precompute_shapes")  # fill the workers' shape caches
    steps = max(1, n // workers)
    actions = rng.uniform(-1, 1, size=(steps, workers, 6)).astype(np.float32)
    t = time.perf_counter()
    for a in actions:
        venv.step(a)
    rate = steps * workers / (time.perf_counter() - t)
    venv.close()
    return rate


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=3000, help="episodes per measurement")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--quick", action="store_true", help="300 episodes per measurement")
    args = p.parse_args(argv)
    n = 300 if args.quick else args.episodes
    cold, warm = bench_single(n)
    print(f"single process, 64x64, kinect noise, catalogue of 1000, cold: {cold:7.0f} episodes/s")
    print(f"single process, 64x64, kinect noise, catalogue of 1000, warm: {warm:7.0f} episodes/s")
    # A fresh draw runs the robust planner (the set's robustness filter): 0.05-1.5 s each.
    _, fresh = bench_single(max(n // 100, 10), pool=None)
    print(f"single process, 64x64, kinect noise, fresh shape each episode (robust planner per "
          f"draw): {fresh:7.1f} episodes/s")
    rate = bench_async(n, args.workers)
    print(f"async vector env, {args.workers} workers, warm: {rate:7.0f} episodes/s")


if __name__ == "__main__":
    main()
