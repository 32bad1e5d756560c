"""``ThreeFingerCage-v0``: a Gymnasium environment for three-finger caging of planar convex objects.

Importing the package registers the environment; ``gymnasium.make("cage_env:ThreeFingerCage-v0")``
imports it on demand (what subprocess vector envs need), and
``gymnasium.make_vec("ThreeFingerCage-v0", num_envs=K)`` builds the native batched vector env
:class:`~cage_env.vector.ThreeFingerCageVectorEnv` (same-step autoreset; see
:mod:`cage_env.vector`). ``MUJOCO_GL`` defaults to ``egl``
(headless) unless the user set it; it must be set before mujoco is first imported.
``LP_NUM_THREADS`` (Mesa llvmpipe's rasteriser threads) defaults to 0, rasterising in the
rendering thread, which is faster for these small images.

>>> import gymnasium as gym
>>> import cage_env
>>> env = gym.make("ThreeFingerCage-v0", sensor_noise="none")
>>> env.observation_space.shape, env.action_space.shape
((64, 64, 1), (6,))
>>> env.close()
>>> venv = gym.make_vec("ThreeFingerCage-v0", num_envs=4)  # native, same-step autoreset
>>> venv.observation_space.shape, venv.action_space.shape
((4, 64, 64, 1), (4, 6))
>>> venv.close()
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
# Mesa's software rasteriser (llvmpipe) rasterises in the rendering thread: for 64 x 64 depth
# images handing each frame to rasteriser threads costs more than it saves (2-4x slower
# renders on a busy 2-core machine; the images are identical). Read when the GL driver
# loads, so it must be set before the first render; set LP_NUM_THREADS yourself to override.
os.environ.setdefault("LP_NUM_THREADS", "0")

from .errors import GL_INSTALL_HINT as _HINT  # noqa: E402
from .errors import GLBackendError  # noqa: E402

try:
    import mujoco as _mujoco  # noqa: E402, F401  (imports its GL backend)
except Exception as _err:  # e.g. MUJOCO_GL=osmesa without libOSMesa
    raise GLBackendError(
        f"importing mujoco failed with MUJOCO_GL="
        f"{os.environ.get('MUJOCO_GL')!r}: {type(_err).__name__}: {_err}. "
        f"{_HINT}"
    ) from _err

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

from .vector import (  # noqa: E402
    DummyStepWarning,
    ThreeFingerCageVectorEnv,
    as_sb3_vec_env,
)

__all__ += ["DummyStepWarning", "ThreeFingerCageVectorEnv", "as_sb3_vec_env"]

# entry_point: the plain ThreeFingerCageEnv, which warns (DummyStepWarning) when built by a
# Gymnasium sync/async vector env with next-step autoreset; vector_entry_point: the native
# same-step vector env, what gym.make_vec("ThreeFingerCage-v0", num_envs=K) builds.
if ENV_ID not in _gym.registry:
    _gym.register(
        id=ENV_ID,
        entry_point="cage_env.vector:make_env",
        vector_entry_point="cage_env.vector:ThreeFingerCageVectorEnv",
        nondeterministic=False,
    )
