"""``ThreeFingerCage-v0``: a Gymnasium environment for three-finger caging of planar convex objects.

Importing the package registers the environment; ``gymnasium.make("cage_env:ThreeFingerCage-v0")``
imports it on demand (what subprocess vector envs need). ``MUJOCO_GL`` defaults to ``egl``
(headless) unless the user set it; it must be set before mujoco is first imported.

>>> import gymnasium as gym
>>> import cage_env
>>> env = gym.make("ThreeFingerCage-v0", sensor_noise="none")
>>> env.observation_space.shape, env.action_space.shape
((64, 64, 1), (6,))
>>> env.close()
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from .errors import GL_INSTALL_HINT as _HINT  # noqa: E402
from .errors import GLBackendError  # noqa: E402

try:
    import mujoco as _mujoco  # noqa: E402, F401  (imports its GL backend)
except Exception as _err:  # e.g. MUJOCO_GL=osmesa without libOSMesa
    raise GLBackendError(f"importing mujoco failed with MUJOCO_GL="
                         f"{os.environ.get('MUJOCO_GL')!r}: {type(_err).__name__}: {_err}. "
                         f"{_HINT}") from _err

import gymnasium as _gym  # noqa: E402

from .defaults import ENV_ID  # noqa: E402
from .env import ThreeFingerCageEnv  # noqa: E402
from .objects import (  # noqa: E402
    OBJECT_SETS,
    PAPER_OBJECTS,
    ConvexObject,
    ObjectSampler,
    named_object,
    valid_object_names,
)
from .sensor import SensorConfig  # noqa: E402

__all__ = [
    "ENV_ID",
    "OBJECT_SETS",
    "PAPER_OBJECTS",
    "ConvexObject",
    "GLBackendError",
    "ObjectSampler",
    "SensorConfig",
    "ThreeFingerCageEnv",
    "named_object",
    "valid_object_names",
]

if ENV_ID not in _gym.registry:
    _gym.register(id=ENV_ID, entry_point="cage_env.env:ThreeFingerCageEnv",
                  nondeterministic=False)
