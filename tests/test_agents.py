"""Every agent acts on the env; the oracle cages the paper's objects; frames round-trip."""

from __future__ import annotations

import time

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
cage_env = pytest.importorskip("cage_env")

from agents import (  # noqa: E402
    OracleAgent,
    PlannerOptions,
    PrivilegedOracleAgent,
    RandomAgent,
    TriangleHeuristicAgent,
    action_to_world,
    camera_from_info,
    height_uint8_to_depth,
    world_to_action,
)
from agents.evaluation import run_episodes, summarise  # noqa: E402

# the env and depth_env fixtures are tests/conftest.py's


def _agents():
    torch = pytest.importorskip("torch")
    torch.set_num_threads(1)
    from agents.supervised import PlacementNet, SupervisedAgent

    return [
        PrivilegedOracleAgent(),
        OracleAgent(),
        OracleAgent(obs_mode="uint8"),
        TriangleHeuristicAgent(rng=np.random.default_rng(0)),
        RandomAgent(rng=np.random.default_rng(0)),
        SupervisedAgent(PlacementNet(width=8, features_dim=16)),
    ]


def test_every_agent_acts_on_the_env(env, depth_env):
    for agent in _agents():
        view = depth_env if agent.obs_mode == "depth_m" else None
        t0 = time.perf_counter()
        recs = run_episodes(agent, env, [3, 4], view_env=view)
        elapsed = time.perf_counter() - t0
        # act alone is timed: each latency is positive, and together they are less than the
        # run, which also resets and steps the env
        assert 0 < sum(r.latency_s for r in recs) < elapsed, agent
        for r in recs:
            assert r.action.shape == (6,) and r.action.dtype == np.float32
            assert env.action_space.contains(r.action), agent
            assert np.isfinite(r.margin_m) and r.latency_s > 0


class _SlowAgent(RandomAgent):
    """A random agent that thinks for 30 ms."""

    def act(self, observation, info):
        time.sleep(0.03)
        return super().act(observation, info)


def test_perceiving_agents_read_the_sub_pixel_outline_by_default(depth_env):
    from agents.frames import observation_depth
    from agents.oracle import PERCEPTION_DEFAULTS
    from analytic.perception import extract_boundary

    assert PERCEPTION_DEFAULTS == {"subpixel": True}
    assert OracleAgent().perception_kwargs == PERCEPTION_DEFAULTS
    crack = OracleAgent(perception_kwargs={"subpixel": False, "smooth": 3})
    assert crack.perception_kwargs == {"subpixel": False, "smooth": 3}  # the agent's own win
    obs, info = depth_env.reset(seed=3)
    depth, cam = observation_depth(obs, info, None), camera_from_info(info)
    sub = OracleAgent().perceive(obs, info)
    np.testing.assert_array_equal(sub, extract_boundary(depth, cam, subpixel=True))
    np.testing.assert_array_equal(crack.perceive(obs, info), extract_boundary(depth, cam))
    assert not np.array_equal(sub, crack.perceive(obs, info))


def test_latency_is_the_wall_time_of_act_alone(env):
    t0 = time.perf_counter()
    recs = run_episodes(_SlowAgent(rng=np.random.default_rng(0)), env, [1, 2])
    elapsed = time.perf_counter() - t0
    lat = np.array([r.latency_s for r in recs])
    assert np.all(lat >= 0.03)  # seconds, not milliseconds, and the whole of act
    assert lat.sum() < elapsed - 1e-4  # reset and step are not counted
    s = summarise("slow", recs, recs)
    assert s.median_latency_ms == pytest.approx(1000 * np.median(lat))


def test_frames_round_trip_through_the_env_camera(env):
    obs, info = env.reset(seed=11)
    cam = camera_from_info(info)
    fingers = np.array([[0.01, -0.02], [0.05, 0.03], [-0.04, 0.02]])
    a = world_to_action(fingers, cam)
    assert np.allclose(a, env.unwrapped.world_to_action(fingers), atol=1e-6)
    assert np.allclose(action_to_world(a, cam), fingers, atol=1e-6)
    with pytest.raises(ValueError, match="finite"):
        world_to_action(np.full((3, 2), np.nan), cam)


def test_uint8_height_decodes_to_depth(env, depth_env):
    obs, info = env.reset(seed=5)
    obs_d, _ = depth_env.reset(seed=5)
    d = height_uint8_to_depth(obs, camera_from_info(info))
    ok = (obs_d[..., 0] > 0) & (obs[..., 0] > 0)  # readings present, above the table
    assert np.nanmax(np.abs(d[ok] - obs_d[..., 0][ok])) < 1e-3  # 0.5 mm height levels


_MOUSE = pytest.mark.xfail(
    reason="the egg-shaped mouse has no cage that survives 1 mm of finger "
    "error even on its true outline (results/table1.md: robustness "
    "0.00); from depth its cages break",
    strict=True,
)


@pytest.mark.parametrize(
    "name", [pytest.param(n, marks=_MOUSE) if n == "mouse" else n for n in cage_env.PAPER_OBJECTS]
)
def test_oracle_cages_the_paper_objects(name):
    # A paper-like sensor resolution (the paper's Kinect: 640 x 480): 256 x 256 pixels of
    # 1.6 mm, where the perceived outline is off by a standard deviation of about 0.5 mm
    # (results/perception_error.md): the robust planner for 1 mm with 1 mm clearance. At the
    # env's default 64 x 64 (6.5 mm pixels) see results/compare.md.
    env = gym.make(cage_env.ENV_ID, object_set="paper", obs_mode="depth_m", width=256, height=256)
    agent = OracleAgent(sigma_m=0.001, clearance_m=0.001)
    wins = 0
    for seed in range(3):
        obs, info = env.reset(seed=seed, options={"object": name})
        _, _, _, _, out = env.step(agent.act(obs, info))
        wins += out["is_success"]
    env.close()
    assert wins >= 2, f"OracleAgent caged {name} in {wins}/3 episodes"


def test_privileged_oracle_is_the_reference(env):
    priv = PrivilegedOracleAgent()
    recs = run_episodes(priv, env, range(6))
    s = summarise("priv", recs, recs)
    assert s.success_rate > 0
    assert s.margin_ratio == pytest.approx(1.0)


def test_bad_options_raise():
    with pytest.raises(ValueError, match="clearance_m"):
        PlannerOptions(clearance_m=-1.0)
    with pytest.raises(ValueError, match="require_complete"):
        PlannerOptions(require_complete="sometimes")
    with pytest.raises(ValueError, match="obs_mode"):
        OracleAgent(obs_mode="rgb")
    with pytest.raises(ValueError, match="rng"):
        RandomAgent(rng=42)
    with pytest.raises(ValueError, match="object_polygon"):
        PrivilegedOracleAgent().act(None, {"camera": {}})


def test_heuristic_fingers_cover_the_object():
    agent = TriangleHeuristicAgent(clearance_m=0.001)
    square = np.array([[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]])
    f = agent.fingers_for(square, 0.0)
    r = np.linalg.norm(f - [0.05, 0.05], axis=1)
    assert np.allclose(r, np.sqrt(2) * 0.05 + 0.005 + 0.001)


def test_last_decision_holds_the_decision_and_last_plan_is_a_deprecated_alias(env):
    from agents import Decision

    agent = TriangleHeuristicAgent()
    assert agent.last_decision is None
    obs, info = env.reset(seed=2)
    agent.act(obs, info)
    assert isinstance(agent.last_decision, Decision)
    with pytest.warns(DeprecationWarning, match="last_decision"):
        assert agent.last_plan is agent.last_decision
    with pytest.warns(DeprecationWarning, match="last_decision"):
        agent.last_plan = None
    assert agent.last_decision is None


def test_action_frames_have_one_home_in_analytic(env, rng):
    from analytic import frames

    obs, info = env.reset(seed=7)
    cam = camera_from_info(info)
    batch = rng.uniform(-1.2, 1.2, (20, 6))
    world = frames.actions_to_world(batch, cam)
    assert world.shape == (20, 3, 2)
    for a, w in zip(batch, world):  # the batch is the single conversion, bit for bit
        assert np.array_equal(w, frames.action_to_world(a, cam))
        assert np.array_equal(w, env.unwrapped.action_to_world(a))
        assert np.array_equal(w, action_to_world(a, cam))
    assert np.array_equal(frames.actions_to_world(batch.reshape(20, 3, 2), cam), world)
    clipped = frames.actions_to_world(batch, cam, clip=True)
    assert np.array_equal(clipped, frames.actions_to_world(np.clip(batch, -1, 1), cam))
    with pytest.raises(ValueError, match=r"\(M, 6\) or \(M, 3, 2\)"):
        frames.actions_to_world(np.zeros(6), cam)
    with pytest.raises(ValueError, match="NaN"):
        frames.actions_to_world(np.full((2, 6), np.nan), cam)
    assert action_to_world is frames.action_to_world and world_to_action is frames.world_to_action
    # the scorer's labels can switch to it: the same fingers, bit for bit
    labels = pytest.importorskip("agents.scorer.labels")
    assert np.array_equal(labels.actions_to_world(batch, cam), clipped)
