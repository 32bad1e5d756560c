"""Label shards as Ray tasks: :func:`agents.scorer.labels.make_labels` with ``backend="ray"``.

Each shard of :func:`agents.scorer.labels.label_shard` becomes one ``@ray.remote`` task
(``num_cpus=1``) that builds its own env, and so its own renderer and GL context, inside the
Ray worker. A shard is seeded by ``(seed, index)`` alone and the shards are joined in index
order, so the :class:`~agents.scorer.labels.LabelSet` is the local backend's, array for array;
only ``meta["backend"]`` (``"ray"``), ``meta["workers"]`` (the CPUs Ray had for the job) and
``meta["seconds"]`` differ.

Where it runs:

- ``address=None`` and no Ray runtime in this process: a local runtime is started in-process
  with ``num_cpus=workers`` (so ``workers`` tasks run at once) and shut down afterwards;
- ``address="auto"`` or ``"HOST:6379"``: an existing cluster (``ray start --head`` on one
  machine, ``ray start --address=HOST:6379`` on the others); every node needs the project
  installed in the same environment (``pip install -e ".[env,ray]"``). ``workers`` is then
  ignored: the cluster's CPUs set the parallelism;
- Ray already initialised by the caller: that runtime is used and left running.

Commands (``--workers`` is the local runtime's CPU count)::

    python -m agents.scorer.labels --backend ray --workers 2 --objects 2000 --out data/l.npz
    ray start --head --num-cpus 2
    python -m agents.scorer.labels --backend ray --address auto --objects 2000 --out data/l.npz
    ray stop

>>> run_shards_ray(1, {}, workers=1, address=" ")
Traceback (most recent call last):
...
ValueError: address must be None (a local runtime), 'auto' or 'HOST:PORT'
"""

from __future__ import annotations

import os
import time

from .labels import LabelSet, run_shard

__all__ = ["run_shards_ray"]

#: Environment variables the driver passes on to the workers of a runtime it starts or joins
#: (headless rendering and thread counts; cage_env sets defaults when they are missing).
_PASSED_ENV = ("MUJOCO_GL", "PYOPENGL_PLATFORM", "OMP_NUM_THREADS", "LP_NUM_THREADS")


def _init(address: str | None, workers: int) -> bool:
    """Connect to (or start) Ray; True when this call started the runtime."""
    import ray

    if ray.is_initialized():
        return False
    env_vars = {k: os.environ[k] for k in _PASSED_ENV if k in os.environ}
    kwargs = dict(
        runtime_env={"env_vars": env_vars} if env_vars else None,
        include_dashboard=False,
        log_to_driver=False,
        configure_logging=False,
    )
    if address is None:
        ray.init(num_cpus=int(workers), **kwargs)
    else:
        ray.init(address=address, **kwargs)
    return True


def run_shards_ray(
    n_shards: int,
    kw: dict,
    *,
    workers: int,
    progress: bool = False,
    address: str | None = None,
) -> LabelSet:
    """The shards ``label_shard(i, **kw)``, ``i < n_shards``, of
    :func:`~agents.scorer.labels.make_labels` (which plans them with
    :func:`~agents.scorer.labels.shard_plan`) run as Ray tasks and joined in index order (see
    the module docstring for ``address`` and ``workers``): a
    :class:`~agents.scorer.labels.LabelSet`."""
    if address is not None and not str(address).strip():
        raise ValueError("address must be None (a local runtime), 'auto' or 'HOST:PORT'")
    try:
        import ray
    except ImportError as exc:
        raise ValueError("backend 'ray' needs Ray: pip install -e '.[ray]'") from exc

    started = _init(address, workers)
    try:
        cpus = int(ray.cluster_resources().get("CPU", 0))
        task = ray.remote(num_cpus=1, max_retries=2)(run_shard)
        t0 = time.perf_counter()
        refs = [task.remote(i, kw) for i in range(n_shards)]
        if progress:
            pending, done = list(refs), 0
            while pending:
                ready, pending = ray.wait(pending, num_returns=1)
                done += len(ready)
                print(
                    f"  {done}/{n_shards} shards, {time.perf_counter() - t0:.0f} s "
                    f"(ray, {cpus} CPUs)",
                    flush=True,
                )
        parts = ray.get(refs)  # index order, whatever order they finished in
        seconds = round(time.perf_counter() - t0, 1)
    finally:
        if started:
            ray.shutdown()
    meta = dict(
        kw, n_objects=n_shards * kw["shard_size"], workers=cpus, backend="ray", seconds=seconds
    )
    return LabelSet.concatenate(parts, meta)
