"""The robust parts of the env: achievable robustness in info, reward_mode="robust", the
catalogue's table, and the oracles' planner options."""

from __future__ import annotations

import dataclasses
import json

import gymnasium as gym
import numpy as np
import pytest

import cage_env
from agents import OracleAgent, PlannerOptions, PrivilegedOracleAgent, oracle
from analytic import ConvexShape, robust_success_batch
from cage_env import catalogue


def _env(**kw):
    return gym.make(cage_env.ENV_ID, object_set="test", **kw)


def test_info_carries_the_objects_robustness_and_the_env_settings():
    env = _env(finger_radius_m=0.005)
    _, info = env.reset(seed=3)
    assert info["finger_radius_m"] == 0.005
    assert info["height_range_m"] == env.unwrapped.height_range_m
    assert info["object_robustness"] >= catalogue.ROBUSTNESS_BAR  # a default test object
    obj = env.unwrapped.object
    assert info["object_robustness"] == catalogue.achievable_robustness(obj.polygon)
    _, _, _, _, out = env.step(env.action_space.sample())
    assert out["object_robustness"] == info["object_robustness"]
    assert out["finger_radius_m"] == 0.005
    env.close()


def test_hard_objects_report_their_low_robustness():
    env = gym.make(cage_env.ENV_ID, object_set="hard")
    vals = [env.reset(seed=s)[1]["object_robustness"] for s in range(10)]
    assert all(v < catalogue.ROBUSTNESS_BAR for v in vals)
    env.close()


def test_robust_reward_is_the_robust_success_of_the_placement():
    env = _env(reward_mode="robust", robust_sigma_m=0.001, robust_samples=128)
    agent = PrivilegedOracleAgent()
    for seed in range(4):
        obs, info = env.reset(seed=seed)
        errors = env.unwrapped._errors.copy()
        _, reward, _, _, out = env.step(agent.act(obs, info))
        terms = [
            out[k]
            for k in ("reward_success", "reward_margin", "reward_near_miss", "reward_penetration")
        ]
        assert np.isclose(sum(terms), reward)
        # The env scores in the object's frame, local = (world - t) @ M: its draws are world
        # errors eps @ M.T. The same placement, scored again in the world frame:
        _, _, th = info["object_pose"]
        m = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        shape = ConvexShape(env.unwrapped.object_polygon, finger_radius=0.005)
        again = robust_success_batch(shape, out["fingers"][None], 0.001, errors=errors @ m.T)[0]
        assert abs(again - out["robust_success"]) <= 1 / 128  # one draw may round differently
        assert out["reward_success"] == pytest.approx(out["robust_success"])
        assert out["robust_success"] >= 0.8, "the privileged robust oracle's cage holds"
    # Far from the object: no cage under any error; inside it: only the penetration term.
    env.reset(seed=0)
    far = env.unwrapped.world_to_action(np.array([[0.0, -0.19], [0.19, 0.15], [-0.19, 0.15]]))
    _, r, _, _, out = env.step(far)
    assert out["robust_success"] == 0.0 and out["reward_success"] == 0.0 and r < 0
    env.reset(seed=0)
    c = env.unwrapped.object_polygon.mean(axis=0)
    _, r, _, _, out = env.step(env.unwrapped.world_to_action(np.array([c, c, c])))
    assert not out["valid"] and out["reward_success"] == 0.0 and r == out["reward_penetration"]
    env.close()


def test_robust_reward_is_reproducible_and_the_scene_does_not_change():
    a, b = _env(reward_mode="robust"), _env()
    for seed in (1, 2):
        oa, ia = a.reset(seed=seed)
        ob, ib = b.reset(seed=seed)
        assert np.array_equal(oa, ob) and ia["object_name"] == ib["object_name"]
    act = np.zeros(6, np.float32)
    r1 = [a.reset(seed=5)[0] is not None and a.step(act)[1] for _ in range(2)]
    assert r1[0] == r1[1]
    a.close()
    b.close()


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(success_bonus=float("nan")), "success_bonus"),
        (dict(success_bonus="1"), "success_bonus"),
        (dict(reward_mode="robust", robust_sigma_m=0.0), "robust_sigma_m"),
        (dict(robust_sigma_m=float("nan")), "robust_sigma_m"),
        (dict(robust_samples=0), "robust_samples"),
        (dict(robust_samples=2.5), "robust_samples"),
        (dict(reward_mode="exact"), "reward_mode"),
    ],
)
def test_bad_reward_arguments_are_rejected(kw, match):
    with pytest.raises(ValueError, match=match):
        cage_env.ThreeFingerCageEnv(object_set="paper", **kw)


def test_corrupt_robustness_table_names_the_file(tmp_path):
    bad = tmp_path / "t.json"
    for text in (
        "not json",
        json.dumps({"robustness": {"k": "x"}}),
        json.dumps([1, 2]),
        json.dumps({"robustness": {"k": 1.5}}),
    ):
        bad.write_text(text)
        with pytest.raises(ValueError, match="t.json"):
            catalogue.load_table(bad)
    assert catalogue.load_table(tmp_path / "missing.json") == {}


def test_outline_key_depends_on_outline_and_radius():
    p = np.array([[0.0, 0.0], [0.1, 0.0], [0.0, 0.1]])
    assert catalogue.outline_key(p, 0.005) == catalogue.outline_key(p.copy(), 0.005)
    assert catalogue.outline_key(p, 0.005) != catalogue.outline_key(p, 0.004)
    assert catalogue.outline_key(p, 0.005) != catalogue.outline_key(p * 1.001, 0.005)


def test_planner_options_are_frozen_and_validated():
    o = PlannerOptions()
    assert o.objective == "robust" and o.sigma_m == 0.001
    with pytest.raises(dataclasses.FrozenInstanceError):
        o.sigma_m = 0.002
    for kw, match in [
        (dict(objective="best"), "objective"),
        (dict(sigma_m=0.0), "sigma_m"),
        (dict(sigma_m=float("nan")), "sigma_m"),
        (dict(clearance_m=-1e-3), "clearance_m"),
        (dict(require_complete="sometimes"), "require_complete"),
    ]:
        with pytest.raises(ValueError, match=match):
            PlannerOptions(**kw)
    with pytest.raises(ValueError, match="unknown planner options"):
        OracleAgent(sigmaa_m=0.001)
    with pytest.raises(ValueError, match="not both"):
        OracleAgent(options=PlannerOptions(), sigma_m=0.002)


# The resolved options of each default oracle, as results/compare.md records them: the
# committed comparison depends on them, so a change of a default must show up here.
_RESOLVED = dict(
    method="lemma1",
    region=1.0,
    balance="max_min",
    require_complete="fallback",
    fallback_points=32,
    finger_radius_m=0.005,
    seed=0,
)


@pytest.mark.parametrize(
    "make, expected",
    [
        (
            lambda: PrivilegedOracleAgent(),
            dict(objective="robust", sigma_m=0.001, clearance_m=0.0001, max_points=None),
        ),
        (
            lambda: PrivilegedOracleAgent(**oracle.PRIVILEGED_PAPER),
            dict(objective="paper", sigma_m=0.001, clearance_m=0.0001, max_points=None),
        ),
        (
            lambda: OracleAgent(),
            dict(objective="robust", sigma_m=0.002, clearance_m=0.001, max_points=64),
        ),
        (
            lambda: OracleAgent(**oracle.DEPTH_PAPER),
            dict(objective="paper", sigma_m=0.002, clearance_m=0.003, max_points=64),
        ),
    ],
)
def test_default_oracles_resolve_to_the_pinned_options(make, expected):
    assert make().options.as_dict() == {**_RESOLVED, **expected}


def test_each_default_clearance_is_one_named_constant():
    assert PlannerOptions().clearance_m == oracle.MIN_CLEARANCE_M
    assert PlannerOptions().sigma_m == oracle.SIGMA_M
    assert PlannerOptions().max_points == oracle.MAX_POINTS
    assert PrivilegedOracleAgent().options.clearance_m == oracle.MIN_CLEARANCE_M
    assert OracleAgent().options.clearance_m == oracle.DEPTH_CLEARANCE_M
    assert OracleAgent(**oracle.DEPTH_PAPER).options.clearance_m == oracle.DEPTH_PAPER_CLEARANCE_M
    # the least clearance is the least: no default plans closer
    assert oracle.MIN_CLEARANCE_M <= oracle.DEPTH_CLEARANCE_M <= oracle.DEPTH_PAPER_CLEARANCE_M


def test_oracles_take_the_finger_radius_from_info():
    env = gym.make(cage_env.ENV_ID, object_set="paper", finger_radius_m=0.003)
    obs, info = env.reset(seed=0, options={"object": "paper_box"})
    from agents.oracle import _with_env_radius

    agent = PrivilegedOracleAgent()
    assert _with_env_radius(agent.options, info).finger_radius_m == 0.003
    assert _with_env_radius(agent.options, {}).finger_radius_m == 0.005
    _, _, _, _, out = env.step(agent.act(obs, info))
    assert out["is_success"]
    env.close()
