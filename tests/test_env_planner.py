"""Contract between the env and the analytic planner: the planner's fingers, placed through
``world_to_action``, cage the true object."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import cage_env  # noqa: F401
from analytic import plan_cage


@pytest.mark.parametrize("noise", ["none", "kinect"])
def test_planner_fingers_cage_95_percent_of_cageable_train_objects(noise):
    """``noise`` only changes the camera (tilt) used by world_to_action: the planner sees the
    true outline either way. The planner chooses among complete cages (``require_complete``):
    the paper's criteria alone pick a translational-only cage for a large share of objects."""
    n_objects = 40
    env = gym.make("ThreeFingerCage-v0", object_pool_size=n_objects, sensor_noise=noise)
    radius = env.unwrapped.finger_radius_m
    cageable = successes = 0
    failures = []
    for i in range(n_objects):
        obj = env.unwrapped._sampler.pool_entry(i)
        _, info = env.reset(seed=i, options={"object": obj})
        outline = info["object_polygon"]  # (64, 2) world: the vertices plus edge points
        plan = plan_cage(outline, finger_radius=radius, clearance=1e-4, require_complete=True)
        if not plan.complete:  # no boundary triplet of the outline cages it completely
            continue
        cageable += 1
        action = env.unwrapped.world_to_action(plan.fingers)
        assert np.all(np.abs(action) <= 1), "the planner's fingers are in the camera's view"
        _, reward, _, _, step_info = env.step(action)
        if step_info["is_success"]:
            successes += 1
            assert reward > 1
        else:
            failures.append((obj.name, step_info["reason"], step_info["margin"]))
    env.close()
    # measured: 37 of these 40 train objects (small rounded rectangles are the exception, for
    # 5 mm fingers no contact triplet of theirs is a complete cage)
    assert cageable >= 0.85 * n_objects
    assert successes >= 0.95 * cageable, failures
