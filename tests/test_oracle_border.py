"""The depth oracle on objects at the image border (issue 12, section 5).

An all-255 uint8 height image is nothing but object (no table seen): the oracle falls back
instead of planning a "cage" around the image frame. An object cut by the border is planned on
its visible part, with a UserWarning and a note; a centred object plans as before.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
cage_env = pytest.importorskip("cage_env")

from agents import OracleAgent  # noqa: E402
from agents.base import FALLBACK_ACTION  # noqa: E402


@pytest.fixture
def uint8_env():
    env = gym.make("ThreeFingerCage-v0")
    yield env
    env.close()


def _half_width_m(env) -> float:
    """Half the width of the table the current camera sees along world x at y = 0 (metres)."""
    cam = env.unwrapped.camera
    u, v = cam.pixel_centres()
    xy = cam.backproject_to_table(u, v)
    return float(min(xy[..., 0].max(), -xy[..., 0].min()))


def test_all_object_image_falls_back(uint8_env):
    obs, info = uint8_env.reset(seed=0)
    assert obs.dtype == np.uint8
    full = np.full_like(obs, 255)
    agent = OracleAgent(obs_mode="uint8")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no partial-outline warning: nothing is planned
        a = agent.act(full, info)
    np.testing.assert_array_equal(a, FALLBACK_ACTION)
    assert a is not FALLBACK_ACTION
    d = agent.last_decision
    assert d.fingers is None and d.boundary is None
    assert d.note.startswith("object touches the image border")
    assert "no table seen" in d.note


def test_object_cut_by_the_border_plans_with_a_warning(uint8_env):
    uint8_env.reset(seed=0)
    half = _half_width_m(uint8_env)
    assert 0.15 < half < 0.25  # about 0.2 m at the default camera
    obs, info = uint8_env.reset(seed=0, options={"pose": (0.95 * half, 0.0, 0.0)})
    agent = OracleAgent(obs_mode="uint8")
    seg = agent.segment(obs, info)
    assert seg.mask[:, -1].any() and not seg.mask.all()  # cut by the right border only
    with pytest.warns(UserWarning, match="partial outline"):
        a = agent.act(obs, info)
    assert a.shape == (6,) and a.dtype == np.float32 and np.all(np.abs(a) <= 1)
    d = agent.last_decision
    assert d.note.startswith("object touches the image border (right")
    assert "partial outline" in d.note
    assert d.boundary is not None
    np.testing.assert_array_equal(d.boundary, seg.boundary)


def test_centred_object_plans_without_warning(uint8_env):
    obs, info = uint8_env.reset(seed=0, options={"pose": (0.0, 0.0, 0.0)})
    agent = OracleAgent(obs_mode="uint8")
    seg = agent.segment(obs, info)
    m = seg.mask
    assert not (m[0].any() or m[-1].any() or m[:, 0].any() or m[:, -1].any())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        a = agent.act(obs, info)
    d = agent.last_decision
    assert d.note == ""
    assert d.fingers is not None and d.fingers.shape == (3, 2)
    assert a.shape == (6,) and not np.array_equal(a, FALLBACK_ACTION)
    np.testing.assert_array_equal(agent.perceive(obs, info), seg.boundary)
