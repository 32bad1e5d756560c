"""Fixtures shared by the test modules: the env made the way most tests want it, the reference
shapes several modules test on, the prism scene the rendering tests look at, and a seeded rng.

``env`` and ``depth_env`` are ``ThreeFingerCage-v0`` on the held-out ``"test"`` objects (uint8
heights and float depth), one per test module. ``make_env(**kwargs)`` makes any other
configuration (a small object catalogue unless told otherwise, which keeps construction fast)
and closes what it made after the test. They skip when gymnasium or mujoco is missing.

``reference_triangle`` is the 10 cm equilateral triangle and ``reference_triangle_fingers`` a
complete cage of it with point fingers 1 mm out; ``scene_triangle`` is the scalene triangle the
scene tests render as a 5 cm prism (``prism_scene(depth_supersample=k)``, one per module). All
arrays are read-only, metres, world frame. ``rng`` is ``np.random.default_rng(0)``, fresh for
each test.
"""

from __future__ import annotations

import numpy as np
import pytest

SMALL_POOL = dict(object_pool_size=16)  # a small catalogue keeps construction fast


def _gym():
    gym = pytest.importorskip("gymnasium")
    cage_env = pytest.importorskip("cage_env")
    return gym, cage_env.ENV_ID


def _frozen(rows) -> np.ndarray:
    a = np.array(rows, dtype=np.float64)
    a.setflags(write=False)
    return a


@pytest.fixture(scope="module")
def env():
    gym, env_id = _gym()
    e = gym.make(env_id, object_set="test")
    yield e
    e.close()


@pytest.fixture(scope="module")
def depth_env():
    gym, env_id = _gym()
    e = gym.make(env_id, object_set="test", obs_mode="depth_m")
    yield e
    e.close()


@pytest.fixture
def make_env():
    """``make_env(**kwargs)``: ``gym.make("ThreeFingerCage-v0", object_pool_size=16, **kwargs)``,
    closed after the test."""
    gym, env_id = _gym()
    made = []

    def make(**kwargs):
        e = gym.make(env_id, **{**SMALL_POOL, **kwargs})
        made.append(e)
        return e

    yield make
    for e in made:
        e.close()


@pytest.fixture(scope="session")
def small_pool() -> dict:
    """The env arguments of a small object catalogue, ``{"object_pool_size": 16}`` (a copy)."""
    return dict(SMALL_POOL)


@pytest.fixture(scope="session")
def reference_triangle() -> np.ndarray:
    """``(3, 2)`` the equilateral triangle of 10 cm sides, CCW (metres)."""
    return _frozen([[0, 0], [0.1, 0], [0.05, 0.0866]])


@pytest.fixture(scope="session")
def reference_triangle_fingers() -> np.ndarray:
    """``(3, 2)`` point fingers caging :func:`reference_triangle` completely, 1 mm out (metres)."""
    return _frozen([[0.05, -0.001], [0.076, 0.0443], [0.024, 0.0443]])


@pytest.fixture(scope="session")
def scene_triangle() -> np.ndarray:
    """``(3, 2)`` the scalene triangle the scene tests render (about 13 x 12 cm, metres)."""
    return _frozen([[-0.06, -0.04], [0.07, -0.03], [0.0, 0.08]])


#: (metres) height of the prism ``prism_scene`` renders.
SCENE_PRISM_TOP_M = 0.05


@pytest.fixture(scope="session")
def scene_prism_top_m() -> float:
    """(metres) the height of the prism :func:`prism_scene` renders, 5 cm."""
    return SCENE_PRISM_TOP_M


@pytest.fixture(scope="module")
def prism_scene(scene_triangle, scene_prism_top_m):
    """``prism_scene(depth_supersample=1)``: a ``CageScene`` of 64 x 48 pixels whose one static
    prism is :func:`scene_triangle`, 5 cm tall; made once per module and value of
    ``depth_supersample``, closed after the module."""
    pytest.importorskip("cage_env")  # sets MUJOCO_GL before mujoco is imported
    pytest.importorskip("mujoco")
    from cage_env.scene import CageScene

    made = {}

    def get(depth_supersample: int = 1):
        if depth_supersample not in made:
            made[depth_supersample] = CageScene(
                obs_size=(64, 48),
                static_prisms=[(scene_triangle, scene_prism_top_m)],
                depth_supersample=depth_supersample,
            )
        return made[depth_supersample]

    yield get
    for s in made.values():
        s.close()


@pytest.fixture
def rng() -> np.random.Generator:
    """``np.random.default_rng(0)``, fresh for each test."""
    return np.random.default_rng(0)
