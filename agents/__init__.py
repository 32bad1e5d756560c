"""Agents for ``ThreeFingerCage-v0``: one interface, ``act(observation, info) -> action``.

- :class:`OracleAgent`: the paper's pipeline from the observation (perception, planner);
- :class:`PrivilegedOracleAgent`: the planner on the true outline (the upper bound);
- :class:`RandomAgent` and :class:`TriangleHeuristicAgent` (the "daily cage");
- :class:`SB3Agent`: a PPO/SAC policy trained by ``python -m agents.train``;
- :class:`agents.supervised.SupervisedAgent`: a CNN trained on the privileged oracle's labels.

Torch and stable-baselines3 are imported only by the learned agents.

>>> import gymnasium as gym, cage_env
>>> env = gym.make("ThreeFingerCage-v0")
>>> obs, info = env.reset(seed=0)
>>> action = RandomAgent(rng=__import__("numpy").random.default_rng(0)).act(obs, info)
>>> env.action_space.contains(action)
True
>>> env.close()
"""

from .base import FALLBACK_ACTION, Agent, Decision
from .baselines import RandomAgent, TriangleHeuristicAgent
from .frames import action_to_world, camera_from_info, height_uint8_to_depth, world_to_action
from .oracle import OracleAgent, PlannerOptions, PrivilegedOracleAgent

__all__ = [
    "FALLBACK_ACTION",
    "Agent",
    "Decision",
    "OracleAgent",
    "PlannerOptions",
    "PrivilegedOracleAgent",
    "RandomAgent",
    "SB3Agent",
    "TriangleHeuristicAgent",
    "action_to_world",
    "camera_from_info",
    "height_uint8_to_depth",
    "world_to_action",
]


def __getattr__(name):  # lazy: SB3Agent pulls in torch and stable-baselines3
    if name == "SB3Agent":
        from .rl_policy import SB3Agent

        return SB3Agent
    raise AttributeError(f"module 'agents' has no attribute {name!r}")
