"""Dataset of (height image, privileged-oracle placement) pairs from the *train* object set.

Every shape is planned once in its own frame (:class:`~agents.oracle.PrivilegedOracleAgent`'s
planner on the true outline, ``require_complete=True``), then rendered at ``poses_per_shape``
random poses by the env; the fingers follow the pose (caging is invariant under rigid
motions). Only complete-cage labels are kept. Arrays:

==============  ===================  ==================================================
``images``      (N, H, W) uint8      the env observation (height above the table)
``actions``     (N, 6) float32       the label: three (x, y) fingers, env action frame
``margins``     (N,) float32         Exp. (5) margin of the label, metres
``shape_ids``   (N,) int32           which shape (for train / validation splits by shape)
==============  ===================  ==================================================

``python -m agents.supervised.dataset --shapes 3000 --poses 8 --out data/sup_train.npz``

>>> ds = make_dataset(n_shapes=2, poses_per_shape=2, seed=0, progress=False)
>>> ds.images.shape[1:], ds.actions.shape[1], ds.images.dtype
((64, 64), 6, dtype('uint8'))
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analytic.checks import nonnegative_float, positive_int, seed_int
from analytic.files import writable_out

from ..frames import world_to_action
from ..oracle import PlannerOptions
from ..paths import npz_path, npz_read_path, save_npz

__all__ = ["PlacementDataset", "dataset_problem", "label_shape", "make_dataset", "main"]


@dataclass(frozen=True, eq=False)
class PlacementDataset:
    """Images ``(N, H, W)`` uint8, actions ``(N, 6)`` float32 (env action frame), margins
    ``(N,)`` metres, shape ids ``(N,)``; ``meta``: how it was made."""

    images: np.ndarray
    actions: np.ndarray
    margins: np.ndarray
    shape_ids: np.ndarray
    meta: dict

    _ARRAYS = ("images", "actions", "margins", "shape_ids")

    def __len__(self) -> int:
        return len(self.actions)

    def save(self, path) -> Path:
        """Write the dataset to ``npz_path(path)`` (``path``, with ``.npz`` appended unless its
        name ends in it, as numpy names it) and return that path, through
        :func:`~agents.paths.save_npz`: all or nothing, ``meta`` stored as JSON of plain values
        (numpy scalars become Python numbers, tuples lists)."""
        return save_npz(path, {k: getattr(self, k) for k in self._ARRAYS}, self.meta)

    @classmethod
    def load(cls, path) -> PlacementDataset:
        """The dataset :meth:`save` wrote for ``path`` (``path`` itself when it is a file, else
        ``npz_path(path)``: a path without ``.npz`` names the file that :meth:`save` wrote).

        Raises ``ValueError``, naming the file, the expected format and the command that makes
        one, when the file is missing, empty, unreadable or another kind of archive.

        >>> PlacementDataset.load("no/such/data.npz")  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        ValueError: no placement dataset at no/such/data.npz; make one with ...
        """
        p = npz_read_path(path)
        if not p.is_file():
            raise ValueError(f"no placement dataset at {p}; {_MAKE_ONE}")
        try:
            with np.load(p, allow_pickle=False) as z:
                missing = [k for k in (*cls._ARRAYS, "meta") if k not in z.files]
                held = sorted(z.files)
                if not missing:
                    arrays = {k: z[k] for k in cls._ARRAYS}
                    meta = _read_meta(str(z["meta"]))
        except Exception as exc:  # zip, EOF, pickled or text files, a malformed meta
            raise _refusal(p, f"{type(exc).__name__}: {exc}") from exc
        if missing:
            raise _refusal(p, f"it holds the arrays {held}, without {', '.join(missing)}")
        problem = dataset_problem(arrays)
        if problem is not None:
            raise _refusal(p, problem)
        return cls(**arrays, meta=meta)


def dataset_problem(arrays: dict) -> str | None:
    """Why ``arrays`` (name -> array: ``images``, ``actions``, ``margins``, ``shape_ids``)
    are not a placement dataset, or None when they are: the shapes and dtypes of the module's
    table with one N, ``actions`` finite in [-1, 1] and ``margins`` finite and >= 0.

    >>> ok = dict(images=np.zeros((2, 4, 4), np.uint8), actions=np.zeros((2, 6), np.float32),
    ...           margins=np.ones(2, np.float32), shape_ids=np.arange(2, dtype=np.int32))
    >>> dataset_problem(ok) is None
    True
    >>> dataset_problem({**ok, "actions": np.full((2, 6), 5.0, np.float32)})
    'array actions holds 12 values outside [-1, 1] or not finite (the first 5.0)'
    >>> dataset_problem({**ok, "margins": np.ones(3, np.float32)})
    'array margins has shape (3,), expected (N,) with N = 2 (the images)'
    """
    n = arrays["images"].shape[0] if arrays["images"].ndim else -1
    want = {"images": 3, "actions": 2, "margins": 1, "shape_ids": 1}
    for k, ndim in want.items():
        shape = arrays[k].shape
        if len(shape) != ndim or shape[0] != n or (k == "actions" and shape[1] != 6):
            form = {"images": "(N, H, W)", "actions": "(N, 6)"}.get(k, "(N,)")
            return f"array {k} has shape {shape}, expected {form} with N = {n} (the images)"
    for k, kinds, name in (
        ("images", "u", "uint8"),
        ("actions", "f", "float"),
        ("margins", "f", "float"),
        ("shape_ids", "iu", "integer"),
    ):
        dt = arrays[k].dtype
        if dt.kind not in kinds or (k == "images" and dt != np.uint8):
            return f"array {k} has dtype {dt}, expected {name}"
    for k, bad, allowed in (
        ("actions", ~(np.abs(arrays["actions"]) <= 1.0), "[-1, 1]"),
        ("margins", ~(arrays["margins"] >= 0.0) | ~np.isfinite(arrays["margins"]), ">= 0"),
    ):
        if bad.any():
            first = arrays[k][bad].flat[0]
            return (
                f"array {k} holds {int(bad.sum())} values outside {allowed} or not finite "
                f"(the first {first})"
            )
    return None


_MAKE_ONE = "make one with `python -m agents.supervised.dataset`"
_FORMAT = (
    "expected a .npz file written by PlacementDataset.save (arrays images, actions, margins, "
    "shape_ids and a JSON meta)"
)


def _refusal(p: Path, why: str) -> ValueError:
    """The error for a file ``p`` that is not a placement dataset, ``why`` in brackets."""
    return ValueError(f"{p} is not a placement dataset ({why}): {_FORMAT}; {_MAKE_ONE}")


def _read_meta(text: str) -> dict:
    """The ``meta`` dict of a dataset file: JSON, or the ``repr`` that older files hold."""
    import ast

    try:
        meta = json.loads(text)
    except json.JSONDecodeError:
        meta = ast.literal_eval(text)  # files written before meta was JSON
    if not isinstance(meta, dict):
        raise ValueError(f"meta is a {type(meta).__name__}, not a dict")
    return meta


def label_shape(polygon_local: np.ndarray, options: PlannerOptions, n_points: int = 64):
    """The privileged oracle's fingers ``(3, 2)`` (object frame, metres) and Exp. (5) margin for
    one outline (``n_points`` evenly spaced boundary points), or ``(None, nan)`` when it finds
    no complete cage."""
    from analytic.planner import boundary_cloud

    plan = options.plan(boundary_cloud(polygon_local, n_points))
    if plan.fingers is None or not plan.complete:
        return None, float("nan")
    return plan.fingers, float(plan.evaluation.margin)


def make_dataset(
    *,
    n_shapes: int = 1000,
    poses_per_shape: int = 8,
    seed: int = 0,
    clearance_m: float = 0.001,
    env_kwargs: dict | None = None,
    progress: bool = True,
) -> PlacementDataset:
    """Render and label ``n_shapes`` fresh train shapes at ``poses_per_shape`` poses each."""
    import gymnasium as gym

    import cage_env
    from cage_env.objects import ObjectSampler

    if n_shapes < 1 or poses_per_shape < 1:
        raise ValueError("n_shapes and poses_per_shape must be >= 1")
    kw = dict(object_set="train", object_pool_size=None)
    kw.update(env_kwargs or {})
    if kw.get("object_set") != "train":
        raise ValueError("the supervised dataset is made from the train set only")
    env = gym.make(cage_env.ENV_ID, **kw)
    radius = env.unwrapped.finger_radius_m
    opts = PlannerOptions(
        objective="paper", clearance_m=clearance_m, finger_radius_m=radius, max_points=None
    )
    rng = np.random.default_rng([seed, 7])
    sampler = ObjectSampler("train", None)
    images, actions, margins, ids = [], [], [], []
    t0 = time.perf_counter()
    n_labelled = 0
    for k in range(n_shapes):
        obj = sampler.sample(rng)
        local, margin = label_shape(obj.polygon, opts)
        if local is None:
            continue
        n_labelled += 1
        for _ in range(poses_per_shape):
            obs, info = env.reset(seed=int(rng.integers(2**31)), options={"object": obj})
            x, y, th = info["object_pose"]
            c, s = np.cos(th), np.sin(th)
            world = local @ np.array([[c, s], [-s, c]]) + [x, y]
            a = world_to_action(world, env.unwrapped.camera)
            if np.any(np.abs(a) > 1.0):
                continue
            images.append(obs[..., 0])
            actions.append(a)
            margins.append(margin)
            ids.append(k)
        if progress and (k + 1) % 200 == 0:
            print(
                f"  {k + 1}/{n_shapes} shapes, {len(actions)} samples, "
                f"{time.perf_counter() - t0:.0f} s",
                flush=True,
            )
    env.close()
    meta = dict(
        n_shapes=n_shapes,
        n_labelled=n_labelled,
        poses_per_shape=poses_per_shape,
        seed=seed,
        clearance_m=clearance_m,
        env_kwargs=kw,
        seconds=round(time.perf_counter() - t0, 1),
    )
    return PlacementDataset(
        np.stack(images),
        np.stack(actions).astype(np.float32),
        np.asarray(margins, np.float32),
        np.asarray(ids, np.int32),
        meta,
    )


def main(argv: list[str] | None = None) -> PlacementDataset:
    ap = argparse.ArgumentParser(description="privileged-oracle placement dataset (train set)")
    ap.add_argument("--shapes", type=positive_int, default=3000)
    ap.add_argument("--poses", type=positive_int, default=8)
    ap.add_argument("--seed", type=seed_int, default=0)
    ap.add_argument("--clearance-m", type=nonnegative_float, default=0.001)
    ap.add_argument("--out", default="data/sup_train.npz")
    a = ap.parse_args(argv)
    writable_out(npz_path(a.out), "file", ap)  # the file the save writes, before the dataset
    ds = make_dataset(
        n_shapes=a.shapes, poses_per_shape=a.poses, seed=a.seed, clearance_m=a.clearance_m
    )
    path = ds.save(a.out)
    print(
        f"{len(ds)} samples from {ds.meta['n_labelled']} shapes in {ds.meta['seconds']} s -> {path}"
    )
    return ds


if __name__ == "__main__":
    main()
