"""Labelled candidate placements for the cage-quality scorer, made with every core.

One *image* is one ``reset`` of ``ThreeFingerCage-v0`` on a fresh object of the *train* set
(its default observation, sensor noise and distractors), or of another of
:data:`LABEL_SETS` (``"wide"``: the train ranges and ranges beyond the test's;
``"wide_proxy"``: the train ranges and the far half of those, so that the ``beyond_near``
validation set lies between its ranges; never the test set). Its *candidates* are finger triplets
in the env's action frame, drawn from three sources:

- ``SOURCE_SILHOUETTE``: around the silhouette seen in the image
  (:func:`agents.scorer.proposals.silhouette_proposals`);
- ``SOURCE_JITTER`` / ``SOURCE_ORACLE``: the privileged robust oracle's placement (the robust
  planner on the true outline, as in the env's catalogue) jittered by an isotropic Gaussian of
  0.5-5 mm per finger and axis, and the placement itself;
- ``SOURCE_ONPOLICY``: later rounds, the scorer's own search results on these images
  (:func:`relabel` adds them; see :mod:`agents.scorer.train`).

Every candidate is labelled on the **true** object by the project's one evaluator, exactly as
the env scores an action (clipped to [-1, 1], through the episode's camera onto the table,
into the object's frame): ``complete`` is the env's success verdict; ``robust`` is the
placement's robust success (:func:`analytic.robust.robust_success_batch`) at
``sigma_m`` (1 mm) on ``samples`` common draws per image.

Images are made in shards of ``shard_size`` objects, each shard seeded by ``(seed, index)``
alone, so the output does not depend on the number of worker processes. The workers are
spawned processes (each builds its own env, whose renderer creates its GL context lazily in
the worker).

Arrays of a :class:`LabelSet` (N images, M candidates each):

================  =====================  ===============================================
``images``        (N, H, W) uint8        the env observation (height above the table)
``candidates``    (N, M, 6) float32      action frame, [-1, 1]
``robust``        (N, M) float32         robust success at ``sigma_m`` (multiples of 1/S)
``complete``      (N, M) bool            nominal complete-cage verdict (the env's success)
``source``        (N, M) uint8           ``SOURCE_*`` of each candidate
``oracle``        (N, 6) float32         the privileged robust oracle's action (nan: none)
``polygons``      (N, V, 2) float64      true outline, object frame, metres (nan-padded)
``poses``         (N, 3) float64         object pose ``(x_m, y_m, theta_rad)``
``cameras``       (N,) str               the episode's camera, JSON of ``Camera.as_dict``
``families``      (N,) str               object family
================  =====================  ===============================================

``python -m agents.scorer.labels --objects 2000 --workers 2 --out data/scorer_labels.npz``

>>> ls = make_labels(n_objects=2, shard_size=2, n_silhouette=8, n_jitter=4, workers=1)
>>> ls.candidates.shape, ls.robust.shape, ls.images.dtype
((2, 13, 6), (2, 13), dtype('uint8'))
>>> bool(ls.complete[:, -1].all())   # the oracle's own placement is a complete cage
True
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, replace
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from analytic.checks import positive_int, seed_int

from ..paths import npz_path, npz_read_path, save_npz

__all__ = [
    "LabelSet",
    "SOURCE_JITTER",
    "SOURCE_ONPOLICY",
    "SOURCE_ORACLE",
    "SOURCE_SILHOUETTE",
    "LABEL_SETS",
    "actions_to_world",
    "check_label_arrays",
    "label_actions",
    "label_shard",
    "make_labels",
    "main",
    "relabel",
    "run_shard",
    "shard_plan",
]

SOURCE_SILHOUETTE, SOURCE_JITTER, SOURCE_ORACLE, SOURCE_ONPOLICY = 0, 1, 2, 3
MAX_VERTICES = 64  # the env's RING: objects have at most this many vertices
JITTER_MM = (0.5, 1.0, 2.0, 3.0, 5.0)  # per-finger, per-axis standard deviations, mm
#: Object sets a label set may draw from (cage_env.objects): never the test set, nor the
#: "edge" validation set.
LABEL_SETS = ("train", "wide", "wide_proxy")


@dataclass(frozen=True, eq=False)
class LabelSet:
    """Images, candidates and their labels (see the module docstring for the arrays)."""

    images: np.ndarray
    candidates: np.ndarray
    robust: np.ndarray
    complete: np.ndarray
    source: np.ndarray
    oracle: np.ndarray
    polygons: np.ndarray
    poses: np.ndarray
    cameras: np.ndarray
    families: np.ndarray
    meta: dict = field(default_factory=dict)

    _ARRAYS = (
        "images",
        "candidates",
        "robust",
        "complete",
        "source",
        "oracle",
        "polygons",
        "poses",
        "cameras",
        "families",
    )

    def __len__(self) -> int:
        return len(self.images)

    def digest(self) -> str:
        """SHA-256 (hex, first 16 characters) of the arrays' contents, names, dtypes and
        shapes, not of the file (a saved file's bytes hold zip timestamps): two label sets
        with the same digest hold the same labels. The training logs record it, so that two
        trainings can be told apart by their data.

        >>> a = LabelSet(*(np.zeros((2, 3)) for _ in range(10)))
        >>> b = LabelSet(*(np.zeros((2, 3)) for _ in range(10)), meta={"seconds": 1.0})
        >>> a.digest() == b.digest(), a.digest() == replace(a, robust=np.ones((2, 3))).digest()
        (True, False)
        """
        import hashlib

        h = hashlib.sha256()
        for k in self._ARRAYS:
            x = np.ascontiguousarray(getattr(self, k))
            h.update(f"{k}:{x.dtype.str}:{x.shape}".encode())
            h.update(x.tobytes())
        return h.hexdigest()[:16]

    def save(self, path) -> Path:
        """Write the set to ``npz_path(path)`` (``path``, with ``.npz`` appended unless its name
        ends in it, as numpy names it) and return that path, through
        :func:`~agents.paths.save_npz`: all or nothing, ``meta`` stored as JSON of plain
        values."""
        return save_npz(path, {k: getattr(self, k) for k in self._ARRAYS}, self.meta)

    @classmethod
    def load(cls, path) -> LabelSet:
        """The set :meth:`save` wrote for ``path`` (``path`` itself when it is a file, else
        ``npz_path(path)``: a path without ``.npz`` names the file that :meth:`save` wrote).

        Raises ``ValueError``, naming the file, when it is missing or not a label set, and,
        naming the array, when the arrays disagree with the layout in the module docstring
        (shapes, dtypes) or hold labels out of range (see :func:`check_label_arrays`).
        """
        p = npz_read_path(path)
        if not p.is_file():
            raise ValueError(f"no label set at {p}; make one with `python -m agents.scorer.labels`")
        try:
            with np.load(p, allow_pickle=False) as z:
                arrays = {k: z[k] for k in cls._ARRAYS}
                meta = json.loads(str(z["meta"]))
        except Exception as exc:  # zip, EOF, missing keys
            raise ValueError(
                f"{p} is not a scorer label set ({type(exc).__name__}: {exc}); "
                f"make one with `python -m agents.scorer.labels`"
            ) from exc
        problem = check_label_arrays(arrays)
        if problem is None and not isinstance(meta, dict):
            problem = f"its meta is a JSON {type(meta).__name__}, not an object"
        if problem is not None:
            raise ValueError(
                f"{p} is not a valid scorer label set ({problem}); "
                f"make one with `python -m agents.scorer.labels`"
            )
        return cls(**arrays, meta=meta)

    def head(self, n: int) -> LabelSet:
        """The first ``n`` images of this set, with their candidates and labels.

        >>> a = LabelSet(*(np.arange(6).reshape(3, 2) for _ in range(10)))
        >>> len(a.head(2)), a.head(2).robust.tolist()
        (2, [[0, 1], [2, 3]])
        >>> a.head(4)
        Traceback (most recent call last):
        ...
        ValueError: head needs an int n in [0, 3], got 4
        """
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 0 <= n <= len(self):
            raise ValueError(f"head needs an int n in [0, {len(self)}], got {n!r}")
        return LabelSet(**{k: getattr(self, k)[:n] for k in self._ARRAYS}, meta=self.meta)

    @staticmethod
    def concatenate(parts: list[LabelSet], meta: dict) -> LabelSet:
        """Images of several sets (same M) one after another."""
        arrays = {k: np.concatenate([getattr(p, k) for p in parts]) for k in LabelSet._ARRAYS}
        return LabelSet(**arrays, meta=meta)

    def with_candidates(self, candidates, robust, complete, source: int) -> LabelSet:
        """This set with ``candidates (N, M2, 6)`` and their labels appended to every image."""
        n, m2 = np.shape(candidates)[:2]
        return replace(
            self,
            candidates=np.concatenate([self.candidates, candidates], 1),
            robust=np.concatenate([self.robust, robust], 1),
            complete=np.concatenate([self.complete, complete], 1),
            source=np.concatenate([self.source, np.full((n, m2), source, np.uint8)], 1),
        )

    def camera(self, i: int):
        from analytic import Camera

        return Camera.from_dict(json.loads(str(self.cameras[i])))

    def polygon(self, i: int) -> np.ndarray:
        p = self.polygons[i]
        return p[np.isfinite(p[:, 0])]


#: Each array's shape in a :class:`LabelSet`: N images of H x W pixels, M candidates each,
#: outlines of V vertices (a symbol takes the size of the first array that has it).
_SHAPES = {
    "images": ("N", "H", "W"),
    "candidates": ("N", "M", 6),
    "robust": ("N", "M"),
    "complete": ("N", "M"),
    "source": ("N", "M"),
    "oracle": ("N", 6),
    "polygons": ("N", "V", 2),
    "poses": ("N", 3),
    "cameras": ("N",),
    "families": ("N",),
}
#: Each array's allowed dtypes: a numpy dtype, or a string of dtype kinds.
_DTYPES = {
    "images": np.dtype(np.uint8),
    "candidates": "f",
    "robust": "f",
    "complete": np.dtype(bool),
    "source": "ui",
    "oracle": "f",
    "polygons": "f",
    "poses": "f",
    "cameras": "U",
    "families": "U",
}
_KIND_NAMES = {"f": "float", "ui": "integer", "U": "str"}


def _shape_problem(arrays: dict) -> str | None:
    """The first array whose shape breaks :data:`_SHAPES`, described; None if all fit."""
    sizes: dict[str, tuple[int, str]] = {}  # symbol -> (size, the array it was read from)
    for k, dims in _SHAPES.items():
        shape = arrays[k].shape
        fits = len(shape) == len(dims)
        for d, n in zip(dims, shape if fits else (), strict=False):
            if isinstance(d, str):
                sizes.setdefault(d, (n, k))
            fits = fits and n == (sizes[d][0] if isinstance(d, str) else d)
        if not fits:
            want = ", ".join(
                f"{d}={sizes[d][0]} (as in {sizes[d][1]!r})" if d in sizes else str(d) for d in dims
            )
            return f"array {k!r} has shape {shape}, expected ({want})"
    return None


def _dtype_problem(arrays: dict) -> str | None:
    for k, want in _DTYPES.items():
        dt = arrays[k].dtype
        ok = dt == want if isinstance(want, np.dtype) else dt.kind in want
        if not ok:
            name = want.name if isinstance(want, np.dtype) else _KIND_NAMES[want]
            return f"array {k!r} has dtype {dt}, expected {name}"
    return None


def _first_bad(k: str, bad: np.ndarray, x: np.ndarray, allowed: str) -> str | None:
    """A description of the entries of array ``k`` flagged by the mask ``bad``, or None."""
    if not bad.any():
        return None
    at = tuple(int(i) for i in np.argwhere(bad)[0])
    return (
        f"array {k!r} holds {int(bad.sum())} value(s) that are not {allowed}, the first at "
        f"index {at}: {x[at]!r}"
    )


def _range_checks(a: dict) -> list[tuple[str, np.ndarray, str]]:
    """``(array, mask of its bad entries, what is allowed)`` for every range rule."""
    orc, poly = a["oracle"], a["polygons"]
    known = (SOURCE_SILHOUETTE, SOURCE_JITTER, SOURCE_ORACLE, SOURCE_ONPOLICY)
    return [
        ("candidates", ~(np.abs(a["candidates"]) <= 1.0), "finite and in [-1, 1]"),
        ("robust", ~((a["robust"] >= 0.0) & (a["robust"] <= 1.0)), "finite and in [0, 1]"),
        ("source", ~np.isin(a["source"], known), f"one of the SOURCE_* codes {known}"),
        (
            "oracle",
            ~(np.isfinite(orc) | np.isnan(orc).all(-1, keepdims=True)),
            "finite (or nan for a whole row: no oracle)",
        ),
        (
            "polygons",
            ~(np.isfinite(poly) | np.isnan(poly).all(-1, keepdims=True)),
            "finite (or nan for both coordinates of a vertex: padding)",
        ),
        ("poses", ~np.isfinite(a["poses"]), "finite"),
    ]


def _value_problem(a: dict) -> str | None:
    """The first array holding values outside their documented range, described."""
    for k, bad, allowed in _range_checks(a):
        problem = _first_bad(k, bad, a[k], allowed)
        if problem is not None:
            return problem
    n_vertices = np.isfinite(a["polygons"]).all(-1).sum(-1)
    if (n_vertices < 3).any():
        i = int(np.argmax(n_vertices < 3))
        return (
            f"array 'polygons' holds an outline of {int(n_vertices[i])} vertices at image {i}, "
            "expected at least 3"
        )
    return None


def check_label_arrays(arrays: dict) -> str | None:
    """Why the arrays ``arrays`` (name -> array, the keys of :class:`LabelSet`'s arrays) are not
    a label set, or None when they are one. In order: every array has the shape and dtype of
    the table in the module docstring (sizes N, M, H, W, V agreeing across arrays), and the
    labels are in range: ``candidates`` finite in [-1, 1], ``robust`` finite in [0, 1],
    ``source`` a ``SOURCE_*`` code, ``oracle`` rows finite or all nan, ``polygons`` finite
    vertices or nan padding (at least 3 vertices each), ``poses`` finite. Vectorised: a
    2000-image set is checked in well under a second.

    >>> ok = dict(images=np.zeros((1, 4, 4), np.uint8), candidates=np.zeros((1, 2, 6), np.float32),
    ...           robust=np.ones((1, 2), np.float32), complete=np.ones((1, 2), bool),
    ...           source=np.zeros((1, 2), np.uint8), oracle=np.full((1, 6), np.nan, np.float32),
    ...           polygons=np.array([[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]]),
    ...           poses=np.zeros((1, 3)), cameras=np.array(["{}"]), families=np.array(["box"]))
    >>> check_label_arrays(ok) is None
    True
    >>> print(check_label_arrays(dict(ok, robust=np.ones((1, 3), np.float32))))
    array 'robust' has shape (1, 3), expected (N=1 (as in 'images'),
    M=2 (as in 'candidates'))
    >>> print(check_label_arrays(dict(ok, robust=np.array([[0.5, np.nan]], np.float32))))
    array 'robust' holds 1 value(s) that are not finite and in [0, 1], the first at index
    (0, 1): np.float32(nan)
    """
    return _shape_problem(arrays) or _dtype_problem(arrays) or _value_problem(arrays)


def actions_to_world(actions, camera) -> np.ndarray:
    """Fingers ``(M, 3, 2)`` (world frame, metres) of actions ``(M, 6)``, clipped to [-1, 1] as
    the env clips them (:func:`analytic.frames.actions_to_world`)."""
    from analytic.frames import actions_to_world as to_world

    return to_world(actions, camera, clip=True)


def _to_local(world: np.ndarray, pose) -> np.ndarray:
    x, y, th = (float(v) for v in pose)
    c, s = np.cos(th), np.sin(th)
    return (world - [x, y]) @ np.array([[c, -s], [s, c]])


def label_actions(
    shape, pose, camera, actions, *, sigma_m: float = 0.001, samples: int = 32, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """``(robust (M,) float32, complete (M,) bool)`` of actions ``(M, 6)`` on the true object
    ``shape`` (an :class:`analytic.ConvexShape` in its own frame) at ``pose``."""
    from analytic.evaluator import complete_verdicts
    from analytic.robust import robust_success_batch

    local = _to_local(actions_to_world(actions, camera), pose)
    complete = complete_verdicts(shape, local)
    robust = robust_success_batch(shape, local, sigma_m, samples=samples, seed=seed)
    return robust.astype(np.float32), np.asarray(complete, bool)


def _oracle_action(polygon_local, pose, camera, radius, sigma_m) -> np.ndarray | None:
    from agents.frames import world_to_action
    from analytic.planner import boundary_cloud, plan_cage

    plan = plan_cage(
        boundary_cloud(polygon_local, 64),
        objective="robust",
        sigma=sigma_m,
        clearance=1e-4,
        finger_radius=radius,
        max_points=64,
        seed=0,
    )
    if plan.fingers is None:
        return None
    from cage_env.objects import ConvexObject

    return world_to_action(ConvexObject.at_pose_points(plan.fingers, pose), camera)


def label_shard(
    index: int,
    *,
    seed: int = 0,
    shard_size: int = 50,
    n_silhouette: int = 256,
    n_jitter: int = 128,
    sigma_m: float = 0.001,
    samples: int = 32,
    env_kwargs: dict | None = None,
    object_set: str = "train",
) -> LabelSet:
    """Shard ``index``: ``shard_size`` fresh objects of ``object_set`` (one of
    :data:`LABEL_SETS`), one image and ``n_silhouette + n_jitter + 1``
    labelled candidates each. Seeded by ``(seed, index)``."""
    import gymnasium as gym

    import cage_env
    from analytic import ConvexShape
    from cage_env.objects import ObjectSampler

    from .proposals import silhouette_proposals

    kw = dict(object_set=object_set, object_pool_size=None, **(env_kwargs or {}))
    env = gym.make(cage_env.ENV_ID, **kw)
    radius = env.unwrapped.finger_radius_m
    rng = np.random.default_rng([seed, 5081, index])
    sampler = ObjectSampler(object_set, None)
    m = n_silhouette + n_jitter + 1
    out = {k: [] for k in LabelSet._ARRAYS}
    for _ in range(shard_size):
        obj = sampler.sample(rng)
        obs, info = env.reset(seed=int(rng.integers(2**31)), options={"object": obj})
        cam, pose = env.unwrapped.camera, np.asarray(info["object_pose"], float)
        oracle = _oracle_action(obj.polygon, pose, cam, radius, sigma_m)
        sil = silhouette_proposals(obs, n_silhouette, rng).reshape(n_silhouette, 6)
        if oracle is None:  # never on the calibrated train set; kept for other sets
            jit = silhouette_proposals(obs, n_jitter + 1, rng).reshape(-1, 6)
            src_j = np.full(n_jitter + 1, SOURCE_SILHOUETTE, np.uint8)
            oracle = np.full(6, np.nan, np.float32)
        else:
            sd = rng.choice(JITTER_MM, size=(n_jitter, 1)) * 1e-3
            world = actions_to_world(oracle[None], cam)[0]
            noisy = world[None] + rng.normal(0.0, 1.0, (n_jitter, 3, 2)) * sd[:, :, None]
            from agents.frames import world_to_action

            jit = np.stack([world_to_action(f, cam) for f in noisy] + [oracle])
            src_j = np.r_[np.full(n_jitter, SOURCE_JITTER), SOURCE_ORACLE].astype(np.uint8)
        cand = np.clip(np.concatenate([sil, jit]), -1.0, 1.0).astype(np.float32)
        shape = ConvexShape(obj.polygon, finger_radius=radius)
        robust, complete = label_actions(
            shape, pose, cam, cand, sigma_m=sigma_m, samples=samples, seed=int(rng.integers(2**31))
        )
        poly = np.full((MAX_VERTICES, 2), np.nan)
        poly[: len(obj.polygon)] = obj.polygon
        row = dict(
            images=obs[..., 0],
            candidates=cand,
            robust=robust,
            complete=complete,
            source=np.r_[np.full(n_silhouette, SOURCE_SILHOUETTE, np.uint8), src_j],
            oracle=np.asarray(oracle, np.float32),
            polygons=poly,
            poses=pose,
            cameras=json.dumps(cam.as_dict()),
            families=obj.family,
        )
        for k, v in row.items():
            out[k].append(v)
    env.close()
    arrays = {
        k: np.stack(v) if k not in ("cameras", "families") else np.array(v) for k, v in out.items()
    }
    if arrays["candidates"].shape[1] != m:  # pragma: no cover - construction invariant
        raise RuntimeError("candidate count mismatch")
    return LabelSet(**arrays, meta={})


def shard_plan(
    *,
    n_objects: int,
    shard_size: int,
    workers: int,
    seed: int,
    n_silhouette: int,
    n_jitter: int,
    sigma_m: float,
    samples: int,
    object_set: str = "train",
) -> tuple[int, dict]:
    """The shards of a :func:`make_labels` job, the same for every backend.

    Parameters
    ----------
    n_objects, shard_size, workers : int
        Images wanted (rounded up to whole shards), images per shard and parallel workers;
        each must be >= 1.
    seed, n_silhouette, n_jitter, sigma_m, samples, object_set
        :func:`label_shard`'s settings (``sigma_m`` in metres; ``object_set`` one of
        :data:`LABEL_SETS`).

    Returns
    -------
    n_shards : int
        ``ceil(n_objects / shard_size)``.
    kw : dict
        Keyword arguments of :func:`label_shard` for every shard (``label_shard(i, **kw)``).

    Raises
    ------
    ValueError
        If ``n_objects``, ``shard_size`` or ``workers`` is below 1, or ``object_set`` is not
        one of :data:`LABEL_SETS`.

    Examples
    --------
    >>> n, kw = shard_plan(n_objects=5, shard_size=2, workers=1, seed=0, n_silhouette=8,
    ...                    n_jitter=4, sigma_m=0.001, samples=32)
    >>> n, kw["shard_size"]
    (3, 2)
    >>> shard_plan(n_objects=0, shard_size=2, workers=1, seed=0, n_silhouette=8,
    ...            n_jitter=4, sigma_m=0.001, samples=32)
    Traceback (most recent call last):
    ...
    ValueError: n_objects, shard_size and workers must be >= 1
    """
    if n_objects < 1 or shard_size < 1 or workers < 1:
        raise ValueError("n_objects, shard_size and workers must be >= 1")
    if object_set not in LABEL_SETS:
        raise ValueError(f"object_set must be one of {LABEL_SETS}, got {object_set!r}")
    n_shards = -(-int(n_objects) // int(shard_size))
    kw = dict(
        seed=seed,
        shard_size=shard_size,
        n_silhouette=n_silhouette,
        n_jitter=n_jitter,
        sigma_m=sigma_m,
        samples=samples,
        object_set=object_set,
    )
    return n_shards, kw


def run_shard(index: int, kw: dict) -> LabelSet:
    """``label_shard(index, **kw)`` in a worker process (the local pool's or a Ray task), with
    one torch thread per worker when torch is installed (it is not needed to make labels)."""
    try:
        import torch

        torch.set_num_threads(1)
    except ImportError:
        pass
    return label_shard(index, **kw)


def _shard_job(args):
    return run_shard(*args)


def make_labels(
    *,
    n_objects: int = 2000,
    shard_size: int = 50,
    workers: int = 2,
    seed: int = 0,
    n_silhouette: int = 256,
    n_jitter: int = 128,
    sigma_m: float = 0.001,
    samples: int = 32,
    progress: bool = False,
    backend: str = "local",
    address: str | None = None,
    object_set: str = "train",
) -> LabelSet:
    """Label ``n_objects`` images (rounded up to whole shards) with ``workers`` processes
    (1: in this process). The result does not depend on ``workers``.

    ``backend="ray"``: the shards run as Ray tasks, on a local runtime of ``workers`` CPUs or
    on the cluster at ``address`` (:mod:`agents.scorer.ray_backend`); same result."""
    n_shards, kw = shard_plan(
        n_objects=n_objects,
        shard_size=shard_size,
        workers=workers,
        seed=seed,
        n_silhouette=n_silhouette,
        n_jitter=n_jitter,
        sigma_m=sigma_m,
        samples=samples,
        object_set=object_set,
    )
    if backend not in ("local", "ray"):
        raise ValueError(f"backend must be 'local' or 'ray', got {backend!r}")
    if address is not None and backend != "ray":
        raise ValueError("address is for backend='ray' (an existing Ray cluster)")
    if backend == "ray":
        from .ray_backend import run_shards_ray

        return run_shards_ray(n_shards, kw, workers=workers, progress=progress, address=address)
    t0 = time.perf_counter()
    jobs = [(i, kw) for i in range(n_shards)]
    if workers == 1:
        parts = [label_shard(i, **k) for i, k in jobs]
    else:
        with ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as ex:
            parts = []
            for p in ex.map(_shard_job, jobs):
                parts.append(p)
                if progress:
                    print(
                        f"  {len(parts)}/{n_shards} shards, {time.perf_counter() - t0:.0f} s",
                        flush=True,
                    )
    meta = dict(
        kw,
        n_objects=n_shards * shard_size,
        workers=workers,
        backend="local",
        seconds=round(time.perf_counter() - t0, 1),
    )
    return LabelSet.concatenate(parts, meta)


def relabel(
    labels: LabelSet,
    candidates,
    *,
    sigma_m: float | None = None,
    samples: int | None = None,
    seed: int = 1,
) -> tuple[np.ndarray, np.ndarray]:
    """Labels ``(robust (N, M2), complete (N, M2))`` of new candidates ``(N, M2, 6)`` for the
    set's images, on their true objects (no rendering)."""
    from analytic import ConvexShape

    sigma_m = labels.meta.get("sigma_m", 0.001) if sigma_m is None else sigma_m
    samples = labels.meta.get("samples", 32) if samples is None else samples
    radius = labels.meta.get("finger_radius_m", 0.005)
    cand = np.asarray(candidates, np.float32)
    rob = np.zeros(cand.shape[:2], np.float32)
    comp = np.zeros(cand.shape[:2], bool)
    for i in range(len(labels)):
        shape = ConvexShape(labels.polygon(i), finger_radius=radius)
        rob[i], comp[i] = label_actions(
            shape,
            labels.poses[i],
            labels.camera(i),
            cand[i],
            sigma_m=sigma_m,
            samples=samples,
            seed=seed + i,
        )
    return rob, comp


def main(argv: list[str] | None = None) -> LabelSet:
    from analytic.files import writable_out

    ap = argparse.ArgumentParser(description="labelled candidates for the cage scorer")
    ap.add_argument("--objects", type=positive_int, default=2000)
    ap.add_argument("--shard-size", type=positive_int, default=50)
    ap.add_argument("--workers", type=positive_int, default=2)
    ap.add_argument("--seed", type=seed_int, default=0)
    ap.add_argument("--out", default="data/scorer_labels.npz")
    ap.add_argument(
        "--object-set",
        choices=LABEL_SETS,
        default="train",
        help="the objects' set (cage_env.objects): train, wide (train and beyond the test), or "
        "wide_proxy (train and beyond's far half, wide's stand-in judged on beyond_near)",
    )
    ap.add_argument(
        "--backend",
        choices=("local", "ray"),
        default="local",
        help="local: a process pool; ray: Ray tasks (agents.scorer.ray_backend)",
    )
    ap.add_argument(
        "--address",
        default=None,
        help="Ray cluster to join (auto or HOST:PORT; "
        "with --backend ray); default: a local runtime of --workers CPUs",
    )
    a = ap.parse_args(argv)
    if a.address is not None and a.backend != "ray":
        ap.error("--address needs --backend ray")
    writable_out(npz_path(a.out), "file", ap)  # the file the save writes, before the labels
    ls = make_labels(
        n_objects=a.objects,
        shard_size=a.shard_size,
        workers=a.workers,
        seed=a.seed,
        progress=True,
        backend=a.backend,
        address=a.address,
        object_set=a.object_set,
    )
    path = ls.save(a.out)
    print(
        f"{len(ls)} images x {ls.candidates.shape[1]} candidates in {ls.meta['seconds']} s "
        f"-> {path}; complete {ls.complete.mean():.3f}, robust>0.5 "
        f"{(ls.robust > 0.5).mean():.3f}"
    )
    return ls


if __name__ == "__main__":
    main()
