"""Fixtures shared by the test modules: the env, made the way most tests want it.

``env`` and ``depth_env`` are ``ThreeFingerCage-v0`` on the held-out ``"test"`` objects (uint8
heights and float depth), one per test module. ``make_env(**kwargs)`` makes any other
configuration (a small object catalogue unless told otherwise, which keeps construction fast)
and closes what it made after the test. They skip when gymnasium or mujoco is missing.
"""

from __future__ import annotations

import pytest

SMALL_POOL = dict(object_pool_size=16)  # a small catalogue keeps construction fast


def _gym():
    gym = pytest.importorskip("gymnasium")
    cage_env = pytest.importorskip("cage_env")
    return gym, cage_env.ENV_ID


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
