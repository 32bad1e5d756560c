"""Vector envs for ``ThreeFingerCage-v0``: a native batched one, a guard for Gymnasium's default
next-step autoreset, and an adapter for stable-baselines3.

Episodes are one step long, so how a vector env resets decides whether steps are wasted.

- :class:`ThreeFingerCageVectorEnv`, what ``gym.make_vec("ThreeFingerCage-v0", num_envs=K)``
  builds (the spec's ``vector_entry_point``, the default ``vectorization_mode``). It resets
  with **same-step** semantics (``metadata["autoreset_mode"] = AutoresetMode.SAME_STEP``):
  every ``step`` scores all K actions and returns the observations of the K next episodes.
  The info of ``step`` follows Gymnasium's same-step layout, exactly as
  ``SyncVectorEnv(..., autoreset_mode=SAME_STEP)`` over K single envs would give it:

  - ``info["final_info"]``: the verdicts of the actions just taken, every key of the single
    env's step info batched over the K envs (``info["final_info"]["is_success"]`` (K,) bool,
    ``["margin"]`` (K,) metres, ``["fingers"]`` (K, 3, 2) world metres, ...);
  - ``info["final_obs"]``: (K,) object array, the observations those actions answered;
  - the other keys: the reset info of the K new episodes (``object_polygon`` (K, 64, 2) world
    metres, ``object_name`` (K,) object, ``camera`` a dict of (K,) arrays, ...);
  - ``info["_<key>"]`` (K,) bool: which envs hold ``<key>`` (all of them here).

  Seeds: ``reset(seed=s)`` seeds sub-env ``i`` with ``s + i`` (as ``SyncVectorEnv`` does), a
  list seeds each sub-env with its entry, ``None`` draws fresh entropy (every seed an int
  ``>= 0`` or None, not a bool: a bad one raises ``ValueError`` naming its index before any
  env is reset); the envs' later episodes continue their own random streams. So sub-env
  ``i`` plays exactly the episodes of a single ``gym.make("ThreeFingerCage-v0", **kwargs)``
  reset with ``seed=s + i`` and then reset without a seed after every step: the same
  observations, rewards and infos, bit for bit (``tests/test_env_vector_native.py`` checks
  this).

  What is shared: one compiled MuJoCo model and one renderer (its GL context created on the
  first render, never in the constructor), drawing the K scenes one after the other, and one
  cache of the evaluator's per-shape data (``analytic.ConvexShape``) for all K envs. Each env
  keeps its own random stream, object, pose and camera. ``analytic.evaluate`` scores one shape
  per call, so the K placements (K different objects) are K calls. Drawing all K scenes into
  tiles of one frame buffer and reading them back once was tried: on Mesa's llvmpipe it is
  not faster (the rasterisation, not the read-back, is the cost) and a viewport offset
  changes depth values by one float32 ulp, which would break the bit-for-bit match.

- With ``vectorization_mode="sync"`` or ``"async"`` and Gymnasium's default
  ``autoreset_mode=NEXT_STEP``, every second step of each sub-env is a dummy reset step (the
  action is ignored, the reward is 0, no verdict); means over steps are then off by a factor
  of two. cage_env cannot make that mode score every action, so it warns: a
  :class:`DummyStepWarning` (a ``UserWarning``) at the first dummy step (sync: in this
  process; async: worker 0 writes it to its stderr at its first dummy step, and the parent
  warns when the vector env is built). Pass
  ``vector_kwargs={"autoreset_mode": gym.vector.AutoresetMode.SAME_STEP}`` to sync or
  async, or use the native vector env.

- :func:`as_sb3_vec_env`: the native vector env as a stable-baselines3 ``VecEnv`` (SB3 has
  its own vector API: ``step`` returns ``(obs, rewards, dones, infos)`` with a list of per-env
  info dicts, each holding the verdicts and ``"terminal_observation"``).

>>> import gymnasium as gym, numpy as np
>>> import cage_env
>>> venv = gym.make_vec("ThreeFingerCage-v0", num_envs=3, object_pool_size=16)
>>> type(venv.unwrapped).__name__, venv.metadata["autoreset_mode"].value
('ThreeFingerCageVectorEnv', 'SameStep')
>>> obs, info = venv.reset(seed=0)              # sub-env i is seeded 0 + i
>>> obs.shape, obs.dtype, info["object_polygon"].shape
((3, 64, 64, 1), dtype('uint8'), (3, 64, 2))
>>> actions = np.zeros((3, 6), np.float32)      # (K, 6): three (x, y) image points per env
>>> obs, reward, terminated, truncated, info = venv.step(actions)
>>> reward.shape, terminated.all(), truncated.any(), info["final_info"]["is_success"].shape
((3,), np.True_, np.False_, (3,))
>>> venv.close()
"""

from __future__ import annotations

import sys
import warnings
from collections.abc import Mapping, Sequence

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from analytic.checks import is_integer

from .env import ThreeFingerCageEnv, _object_key

__all__ = [
    "DummyStepWarning",
    "ThreeFingerCageVectorEnv",
    "as_sb3_vec_env",
    "make_env",
]


# ---------------------------------------------------------------------- NEXT_STEP guard
class DummyStepWarning(UserWarning):
    """``ThreeFingerCage-v0`` runs in a Gymnasium vector env with next-step autoreset: every
    second step is a dummy reset step (action ignored, reward 0, no verdict)."""


_DUMMY_STEP_MESSAGE = (
    "ThreeFingerCage-v0 runs in a Gymnasium vector env with autoreset_mode=NEXT_STEP (the "
    "default of make_vec(..., vectorization_mode='sync'/'async')). Its episodes are one step "
    "long, so every second step of each sub-env is a dummy reset step: the action is ignored, "
    "the reward is 0 and info holds no verdict, and means over steps are off by a factor of "
    "two. Use gym.make_vec('ThreeFingerCage-v0', num_envs=K) (the native same-step vector "
    "env) or pass vector_kwargs={'autoreset_mode': gym.vector.AutoresetMode.SAME_STEP}."
)


def _next_step_vector_context():
    """``(role, worker_index)`` when the env is being built by a Gymnasium vector env that uses
    next-step autoreset, else ``None``. ``role``: ``"sync"``, ``"async_worker"`` (inside an
    ``AsyncVectorEnv`` worker) or ``"async_parent"`` (the env an ``AsyncVectorEnv`` builds in the
    parent to read the spaces). Read from the caller frames, innermost first."""
    f = sys._getframe(1)
    for _ in range(64):
        if f is None:
            return None
        code = f.f_code
        fn = code.co_filename.replace("\\", "/")
        if "/gymnasium/vector/" in fn:
            role = None
            if code.co_name == "_async_worker":
                role = "async_worker"
            elif code.co_name == "__init__" and fn.endswith("/async_vector_env.py"):
                role = "async_parent"
            elif code.co_name == "__init__" and fn.endswith("/sync_vector_env.py"):
                role = "sync"
            if role is not None:
                mode = f.f_locals.get("autoreset_mode", AutoresetMode.NEXT_STEP)
                try:
                    mode = AutoresetMode(mode)
                except ValueError:
                    return None
                if mode != AutoresetMode.NEXT_STEP:
                    return None
                return role, f.f_locals.get("index", 0)
        f = f.f_back
    return None


class _NextStepGuard(gym.Wrapper):
    """Warns (:class:`DummyStepWarning`) at the first reset after a step: under next-step
    autoreset that reset is the vector env's dummy step."""

    def __init__(self, env: gym.Env, how: str | None = "warn") -> None:
        super().__init__(env)
        self._how = how  # "warn", "stderr" (an async worker: no warnings filter of ours
        self._stepped = False  # reaches the user there, pytest's included), or None

    def step(self, action):
        self._stepped = True
        return self.env.step(action)

    def reset(self, **kwargs):
        if self._stepped and self._how is not None:
            how, self._how = self._how, None
            if how == "warn":
                warnings.warn(_DUMMY_STEP_MESSAGE, DummyStepWarning, stacklevel=2)
            else:
                sys.stderr.write(
                    f"{DummyStepWarning.__name__} (async vector env worker 0): "
                    f"{_DUMMY_STEP_MESSAGE}\n"
                )
                sys.stderr.flush()
        return self.env.reset(**kwargs)


def make_env(**kwargs) -> gym.Env:
    """The registered ``entry_point`` of ``ThreeFingerCage-v0``: a
    :class:`~cage_env.env.ThreeFingerCageEnv` built from ``kwargs``.

    Built by a Gymnasium ``SyncVectorEnv`` or ``AsyncVectorEnv`` with next-step autoreset, the
    env comes wrapped so that its first dummy step raises a :class:`DummyStepWarning` (sync;
    async: worker 0 writes it to its stderr, and the parent warns when it builds the env it
    reads the spaces from). Anywhere else it is the plain env.
    """
    env = ThreeFingerCageEnv(**kwargs)
    ctx = _next_step_vector_context()
    if ctx is None:
        return env
    role, index = ctx
    if role == "async_parent":
        warnings.warn(_DUMMY_STEP_MESSAGE, DummyStepWarning, stacklevel=2)
        return env
    if role == "sync":
        return _NextStepGuard(env, "warn")
    return _NextStepGuard(env, "stderr" if index == 0 else None)


make_env.metadata = ThreeFingerCageEnv.metadata  # read by gym.make's render_mode checks


# ---------------------------------------------------------------------- info batching
def _batch_infos(dicts: list, num_envs: int) -> dict:
    """Gymnasium's vector info layout (``VectorEnv._add_info``) of ``num_envs`` per-env info
    dicts (``None`` for an env without one): each key an array over the envs, ``_key`` its
    (K,) bool mask, dicts batched recursively."""
    present = [i for i, d in enumerate(dicts) if d is not None]
    out: dict = {}
    if not present:
        return out
    mask = np.zeros(num_envs, dtype=np.bool_)
    mask[present] = True
    full = len(present) == num_envs
    for key, value in dicts[present[0]].items():
        if key == "final_obs":
            array = np.full(num_envs, None, dtype=object)
            for i in present:
                array[i] = dicts[i][key]
        elif isinstance(value, dict):
            array = _batch_infos([None if d is None else d[key] for d in dicts], num_envs)
        elif type(value) in (int, float, bool) or isinstance(value, np.number):
            array = np.zeros(num_envs, dtype=type(value))
            array[present] = [dicts[i][key] for i in present]
        elif isinstance(value, np.ndarray):
            if full:
                array = np.stack([d[key] for d in dicts]).astype(value.dtype, copy=False)
            else:
                array = np.zeros((num_envs, *value.shape), dtype=value.dtype)
                for i in present:
                    array[i] = dicts[i][key]
        else:
            array = np.full(num_envs, None, dtype=object)
            for i in present:
                array[i] = dicts[i][key]
        out[key] = array
        out[f"_{key}"] = mask.copy()
    return out


# ---------------------------------------------------------------------- native vector env
class ThreeFingerCageVectorEnv(VectorEnv):
    """K ``ThreeFingerCage-v0`` envs stepped together with same-step autoreset.

    Parameters
    ----------
    num_envs : int
        K >= 1.
    **kwargs
        The single env's constructor arguments (see
        :class:`~cage_env.env.ThreeFingerCageEnv`), the same for all K envs.

    Spaces: ``observation_space`` is the single env's batched, ``(K, H, W, 1)`` (uint8 height
    levels, or float32 metres with ``obs_mode="depth_m"``); ``action_space`` is
    ``Box(-1, 1, (K, 6), float32)``, row ``i`` the three ``(x, y)`` image points of env ``i``.

    ``reset(seed=None, options=None)``: ``seed`` an int (env ``i`` gets ``seed + i``), a list
    of K ints or Nones, or None; ``options`` is passed to every env's reset (``"object"``,
    ``"pose"``), and ``options["reset_mask"]``, a (K,) bool array, resets only those envs (as
    in Gymnasium's vector envs). Returns ``obs (K, H, W, 1)`` and the batched reset infos.

    ``step(actions)``: ``actions`` (K, 6), finite; values outside [-1, 1] are clipped per env
    as by the single env. Returns ``obs`` (K, H, W, 1) of the next episodes, ``reward`` (K,)
    float64, ``terminated`` (K,) bool (all True), ``truncated`` (K,) bool (all False) and the
    info described in :mod:`cage_env.vector` (verdicts under ``info["final_info"]``).

    ``render()``: with a ``render_mode``, a tuple of the K envs' frames (each as the single
    env's ``render``).

    >>> import numpy as np
    >>> venv = ThreeFingerCageVectorEnv(2, object_pool_size=16, sensor_noise="none")
    >>> obs, info = venv.reset(seed=[5, 9])
    >>> obs, reward, terminated, truncated, info = venv.step(np.full((2, 6), 0.5, np.float32))
    >>> sorted(k for k in info["final_info"] if not k.startswith("_"))[:4]
    ['action_clipped', 'complete', 'finger_radius_m', 'fingers']
    >>> venv.step(np.zeros((3, 6)))
    Traceback (most recent call last):
    ...
    ValueError: actions must have shape (2, 6) (num_envs, three (x, y) image points), got (3, 6)
    >>> venv.close()
    """

    metadata = {
        "render_modes": ["rgb_array", "depth_array"],
        "render_fps": 2,
        "autoreset_mode": AutoresetMode.SAME_STEP,
    }

    def __init__(self, num_envs: int = 1, **kwargs) -> None:
        if not (is_integer(num_envs) and num_envs >= 1):
            raise ValueError(f"num_envs must be an int >= 1, got {num_envs!r}")
        self.num_envs = int(num_envs)
        # One env holds the model, the renderer and the shared caches; the K envs are copies
        # of it that share those and own their random stream and episode state.
        self._template = ThreeFingerCageEnv(**kwargs)
        self._kwargs = dict(kwargs)
        self.envs = [self._sub_env() for _ in range(self.num_envs)]
        self.single_observation_space = self._template.observation_space
        self.single_action_space = self._template.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = self._template.render_mode
        self.metadata = dict(type(self).metadata)
        self._obs = np.zeros(self.observation_space.shape, self.observation_space.dtype)
        self._ready = np.zeros(self.num_envs, dtype=np.bool_)  # reset and not yet stepped

    def _sub_env(self) -> ThreeFingerCageEnv:
        sub = object.__new__(ThreeFingerCageEnv)
        sub.__dict__.update(self._template.__dict__)
        sub._np_random = None
        sub._np_random_seed = None
        return sub

    def __reduce_ex__(self, protocol):
        return (_rebuild, (self.num_envs, self._kwargs))

    # ------------------------------------------------------------------ reset
    def _seeds(self, seed) -> list:
        """One seed (an int >= 0, or None) per env, all checked before any env is reset."""
        k = self.num_envs
        if seed is None:
            return [None] * k
        if is_integer(seed):
            if seed < 0:
                raise ValueError(f"seed must be an int >= 0 (env i gets seed + i), got {seed!r}")
            return [int(seed) + i for i in range(k)]
        if isinstance(seed, Sequence) and not isinstance(seed, (str, bytes)):
            seeds = list(seed)
            if len(seeds) != k:
                raise ValueError(
                    f"seed must be None, an int >= 0 or a list of {k} ints >= 0 or Nones "
                    f"(one per env), got {len(seeds)} entries: {seed!r}"
                )
            for i, s in enumerate(seeds):
                if not (s is None or (is_integer(s) and s >= 0)):
                    raise ValueError(
                        f"seed[{i}] (the seed of env {i}) must be an int >= 0 or None, got "
                        f"{s!r}; no env was reset"
                    )
            return [None if s is None else int(s) for s in seeds]
        raise ValueError(
            f"seed must be None, an int >= 0 or a list of {k} ints >= 0 or Nones, got {seed!r}"
        )

    def _reset_envs(self, mask: np.ndarray, seeds: list, options) -> list:
        """Reset the envs where ``mask``; their info dicts (None elsewhere)."""
        infos = [None] * self.num_envs
        reset = ThreeFingerCageEnv.reset
        for i in np.flatnonzero(mask):
            self._obs[i], infos[i] = reset(self.envs[i], seed=seeds[i], options=options)
        self._ready[mask] = True
        return infos

    def reset(self, *, seed=None, options: dict | None = None):
        infos = self._reset_lists(seed, options)
        return self._obs.copy(), _batch_infos(infos, self.num_envs)

    def _reset_lists(self, seed, options) -> list:
        """Reset (all envs, or ``options["reset_mask"]``'s); the per-env info dicts."""
        seeds = self._seeds(seed)
        if options is not None and not isinstance(options, Mapping):
            raise ValueError(f"options must be a dict or None, got {type(options).__name__}")
        options = None if options is None else dict(options)
        mask = np.ones(self.num_envs, dtype=np.bool_)
        if options is not None and "reset_mask" in options:
            m = np.asarray(options.pop("reset_mask"))
            if m.shape != (self.num_envs,) or m.dtype != np.bool_ or not m.any():
                raise ValueError(
                    f"options['reset_mask'] must be a ({self.num_envs},) bool "
                    f"array with at least one True, got {m!r}"
                )
            mask = m
        return self._reset_envs(mask, seeds, options or None)

    # ------------------------------------------------------------------ step
    def _check_actions(self, actions) -> np.ndarray:
        a = np.asarray(actions)
        if a.shape != (self.num_envs, 6):
            raise ValueError(
                f"actions must have shape ({self.num_envs}, 6) (num_envs, three "
                f"(x, y) image points), got {a.shape}"
            )
        if not np.issubdtype(a.dtype, np.number) or np.issubdtype(a.dtype, np.complexfloating):
            raise ValueError(f"actions must be real numbers, got dtype {a.dtype}")
        bad = ~np.isfinite(a).all(axis=1)
        if bad.any():
            raise ValueError(
                f"actions must be finite; NaN or inf in the rows of envs "
                f"{np.flatnonzero(bad).tolist()}"
            )
        if not self._ready.all():
            raise RuntimeError("call reset() before step()")
        return a

    def _step_lists(self, actions):
        """Score all K actions and reset the ended envs: ``(rewards (K,), terminated (K,),
        truncated (K,), step infos, final observations, reset infos)``, per-env lists."""
        a = self._check_actions(actions)
        k = self.num_envs
        rewards = np.zeros(k, dtype=np.float64)
        terminated = np.zeros(k, dtype=np.bool_)
        truncated = np.zeros(k, dtype=np.bool_)
        step_infos, final_obs = [None] * k, [None] * k
        step = ThreeFingerCageEnv.step
        for i, sub in enumerate(self.envs):
            final_obs[i], rewards[i], terminated[i], truncated[i], step_infos[i] = step(sub, a[i])
        done = terminated | truncated
        self._ready[done] = False
        reset_infos = self._reset_envs(done, [None] * k, None)
        return rewards, terminated, truncated, step_infos, final_obs, reset_infos

    def step(self, actions):
        rewards, terminated, truncated, step_infos, final_obs, reset_infos = self._step_lists(
            actions
        )
        k = self.num_envs
        done = terminated | truncated
        infos = _batch_infos(reset_infos, k) if done.any() else {}
        if done.any():
            ended = [
                {"final_obs": final_obs[i], "final_info": step_infos[i]} if done[i] else None
                for i in range(k)
            ]
            infos.update(_batch_infos(ended, k))
        if not done.all():  # not in this env (every episode ends after its step)
            infos.update(_batch_infos([None if done[i] else step_infos[i] for i in range(k)], k))
        return self._obs.copy(), rewards, terminated, truncated, infos

    # ------------------------------------------------------------------ misc
    def precompute_shapes(self) -> int:
        """Build the evaluator's per-shape data of every catalogue and named object now (shared
        by the K envs); see :meth:`ThreeFingerCageEnv.precompute_shapes`."""
        return self._template.precompute_shapes()

    def _show(self, sub: ThreeFingerCageEnv) -> None:
        """Put the shared scene into env ``sub``'s current episode."""
        scene, obj = self._template._scene, sub._obj
        scene.set_target(
            obj.polygon,
            obj.height_m,
            sub._pose,
            static_index=sub._static_index.get(_object_key(obj)),
        )
        scene.set_distractors(sub._distractors)
        scene.set_camera(sub._camera)

    def render(self):
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; pass render_mode="
                "'rgb_array' or 'depth_array' to make_vec"
            )
            return None
        if any(sub._obj is None for sub in self.envs):
            raise RuntimeError("call reset() before render()")
        frames = []
        for sub in self.envs:
            self._show(sub)
            frames.append(ThreeFingerCageEnv.render(sub))
        return tuple(frames)

    def call(self, name: str, *args, **kwargs) -> tuple:
        """``getattr(env, name)(*args, **kwargs)`` (or the attribute) of each of the K envs."""
        out = []
        for sub in self.envs:
            attr = getattr(sub, name)
            out.append(attr(*args, **kwargs) if callable(attr) else attr)
        return tuple(out)

    def get_attr(self, name: str) -> tuple:
        return tuple(getattr(sub, name) for sub in self.envs)

    def close_extras(self, **kwargs) -> None:
        # gymnasium 1.2.x's VectorEnv.__del__ closes an env whose __init__ raised, before
        # _template exists: nothing to close then.
        template = getattr(self, "_template", None)
        if template is not None:
            template.close()

    def __repr__(self) -> str:
        return f"ThreeFingerCageVectorEnv(num_envs={self.num_envs})"


def _rebuild(num_envs, kwargs):
    return ThreeFingerCageVectorEnv(num_envs, **kwargs)


# ---------------------------------------------------------------------- stable-baselines3
_SB3_CLASS: list = []


def _sb3_class():
    if _SB3_CLASS:
        return _SB3_CLASS[0]
    from stable_baselines3.common.vec_env import VecEnv

    class ThreeFingerCageSB3VecEnv(VecEnv):
        """A :class:`ThreeFingerCageVectorEnv` behind stable-baselines3's ``VecEnv`` API."""

        def __init__(self, venv: ThreeFingerCageVectorEnv) -> None:
            self.venv = venv
            super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
            self._actions = None

        def reset(self):
            options = self._options[0] or None
            if any(o != self._options[0] for o in self._options):
                raise ValueError(
                    "the native vector env resets every env with the same "
                    "options; set_options() with one dict"
                )
            self.reset_infos = self.venv._reset_lists(list(self._seeds), options)
            self._reset_seeds()
            self._reset_options()
            return self.venv._obs.copy()

        def step_async(self, actions) -> None:
            self._actions = actions

        def step_wait(self):
            rewards, terminated, truncated, step_infos, final_obs, reset_infos = (
                self.venv._step_lists(self._actions)
            )
            infos = []
            for i in range(self.num_envs):
                info = dict(step_infos[i])
                info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
                if terminated[i] or truncated[i]:
                    info["terminal_observation"] = final_obs[i]
                    self.reset_infos[i] = reset_infos[i]
                infos.append(info)
            return (
                self.venv._obs.copy(),
                rewards.astype(np.float32),
                terminated | truncated,
                infos,
            )

        def close(self) -> None:
            self.venv.close()

        def _subs(self, indices):
            return [self.venv.envs[i] for i in self._get_indices(indices)]

        def get_attr(self, attr_name, indices=None):
            if attr_name == "render_mode":  # asked by VecEnv.__init__
                return [self.venv.render_mode for _ in self._get_indices(indices)]
            return [getattr(sub, attr_name) for sub in self._subs(indices)]

        def set_attr(self, attr_name, value, indices=None) -> None:
            for sub in self._subs(indices):
                setattr(sub, attr_name, value)

        def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
            return [
                getattr(sub, method_name)(*method_args, **method_kwargs)
                for sub in self._subs(indices)
            ]

        def env_is_wrapped(self, wrapper_class, indices=None):
            return [False for _ in self._get_indices(indices)]

        def get_images(self):
            frames = self.venv.render()
            return list(frames) if frames is not None else [None] * self.num_envs

    _SB3_CLASS.append(ThreeFingerCageSB3VecEnv)
    return ThreeFingerCageSB3VecEnv


def as_sb3_vec_env(venv) -> object:
    """The native vector env as a stable-baselines3 ``VecEnv`` (needs stable-baselines3).

    ``venv``: a :class:`ThreeFingerCageVectorEnv` (or what ``gym.make_vec`` returned for it).
    ``step`` returns ``obs (K, H, W, 1)``, ``rewards (K,)`` float32, ``dones (K,)`` bool (all
    True: every episode is one step) and K info dicts: the single env's step info (the
    verdicts, ``"is_success"`` included, which SB3 logs as the success rate), plus
    ``"terminal_observation"`` and ``"TimeLimit.truncated"``; the new episodes' reset infos
    are in ``reset_infos``. ``seed(s)`` before ``reset()`` seeds env ``i`` with ``s + i``.

    >>> import numpy as np
    >>> sb3_env = as_sb3_vec_env(ThreeFingerCageVectorEnv(2, object_pool_size=16))
    >>> _ = sb3_env.seed(0)
    >>> sb3_env.reset().shape
    (2, 64, 64, 1)
    >>> obs, rewards, dones, infos = sb3_env.step(np.zeros((2, 6), np.float32))
    >>> rewards.dtype, dones.tolist(), "is_success" in infos[0], "terminal_observation" in infos[0]
    (dtype('float32'), [True, True], True, True)
    >>> sb3_env.close()
    """
    base = getattr(venv, "unwrapped", venv)
    if not isinstance(base, ThreeFingerCageVectorEnv):
        raise ValueError(
            f"as_sb3_vec_env needs a ThreeFingerCageVectorEnv (from gym.make_vec("
            f"'ThreeFingerCage-v0', num_envs=K)), got {type(base).__name__}"
        )
    return _sb3_class()(base)
