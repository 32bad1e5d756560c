"""The distilled actor's hypotheses chosen by the outline check (``CheckedActorAgent``): its
action is the choice that ``experiments.best_of_hypotheses --check`` scores, that choice is
the perceived outline's most robust hypothesis, and it refuses bad input."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch

import cage_env
from agents.base import FALLBACK_ACTION
from agents.evaluation import episode_seeds
from agents.frames import observation_uint8
from agents.paths import ROOT
from agents.scorer.checked_actor import CheckedActorAgent
from agents.supervised import PlacementNet
from agents.supervised.policy import load_placement_net

torch.set_num_threads(1)


@pytest.fixture(scope="module")
def actor():
    return load_placement_net(ROOT / "models/actor/seed0.pt").eval()


@pytest.fixture(scope="module")
def envs():
    from experiments.compare import ENV_KWARGS

    pair = [
        gym.make(cage_env.ENV_ID, object_set="test", obs_mode=mode, **ENV_KWARGS)
        for mode in ("uint8", "depth_m")
    ]
    yield pair
    for env in pair:
        env.close()


@pytest.mark.parametrize("views", [1, 4])
def test_the_agent_plays_the_check_written_out_step_by_step(actor, envs, views):
    """On compare's first test episodes, ``act`` on the depth view returns the hypothesis
    that the check, written out here from its parts, chooses: the actor's hypotheses on the
    env's uint8 image of the same episode (crop, views, back to the action frame), the
    outline the depth oracle perceives, the evaluator's robust success at 2 mm on 16 draws
    (seed 0) and the Exp. (5) margin, and a sort by (robust, margin, probability, index)."""
    from agents.frames import camera_from_info
    from agents.oracle import OracleAgent
    from agents.scorer.cem import image_tensor
    from agents.supervised.crop import canonical_crop, from_crop
    from analytic.evaluator import exp5_margins
    from analytic.frames import actions_to_world
    from analytic.robust import robust_success_batch

    agent = CheckedActorAgent(actor, views=views)
    env, view = envs
    picked_other = 0
    for sd in episode_seeds(8):
        obs, _ = env.reset(seed=sd)
        depth, info = view.reset(seed=sd)
        with torch.no_grad():
            crops, c, s = canonical_crop(image_tensor(obs[..., 0]))
            fingers, logits = actor.views_all(crops, s, views)
            n = fingers.shape[1]
            acts = from_crop(fingers.reshape(1, -1, 2), c, s).reshape(n, 6).clamp(-1, 1).numpy()
            prob = torch.softmax(logits[0], 0).numpy()
        _, shape = OracleAgent().perceived_shape(depth, info)
        world = actions_to_world(acts, camera_from_info(info), clip=True)
        robust = robust_success_batch(shape, world, 0.002, samples=16, seed=0)
        margin = exp5_margins(shape, world)
        pick = min(range(n), key=lambda i: (-robust[i], -margin[i], -prob[i], i))
        np.testing.assert_allclose(agent.act(depth, info), acts[pick], atol=1e-6)
        assert agent.last_decision.note.startswith(f"hypothesis {pick + 1} of {n}")
        picked_other += pick != int(np.argmax(prob))
    assert picked_other > 0  # episodes where the check overrules the actor's own choice


def test_check_pick_is_a_sort_by_its_keys():
    """:func:`check_pick` against a sort of the indices by (robust, margin, score, index), on
    draws with many ties (robust in sixteenths, margins and scores on coarse grids)."""
    from agents.scorer.checked import check_pick

    rng = np.random.default_rng(0)
    for _ in range(300):
        k = int(rng.integers(1, 12))
        robust = rng.integers(0, 17, k) / 16
        margin = rng.integers(-2, 3, k) * 1e-3
        scores = rng.integers(0, 3, k) / 2
        want = min(range(k), key=lambda i: (-robust[i], -margin[i], -scores[i], i))
        assert check_pick(robust, margin, scores) == want
        want = min(range(k), key=lambda i: (-robust[i], -scores[i], i))
        assert check_pick(robust, None, scores) == want
    with pytest.raises(ValueError, match="one length K"):
        check_pick(np.ones(3), np.ones(2), np.ones(3))
    with pytest.raises(ValueError, match="scores must hold no NaN"):
        check_pick(np.ones(2), None, np.array([0.1, np.nan]))


def test_the_agent_on_an_empty_table_and_without_an_outline(actor, envs):
    _, view = envs
    depth, info = view.reset(seed=episode_seeds(1)[0])
    table = np.full_like(depth, float(np.nanmax(depth)))  # the farthest reading everywhere
    agent = CheckedActorAgent(actor)
    np.testing.assert_array_equal(agent.act(table, info), FALLBACK_ACTION)
    blind = CheckedActorAgent(actor, perception_kwargs={"min_height_m": 10.0})
    acts, prob = blind.hypotheses(observation_uint8(depth, info))
    a = blind.act(depth, info)
    np.testing.assert_array_equal(a, acts[int(np.argmax(prob))])
    assert blind.last_decision.note.startswith("no outline perceived")


def test_the_agent_refuses_bad_settings_and_input(actor, envs):
    one = PlacementNet(width=4, features_dim=8, hypotheses=1, crop=True)
    with pytest.raises(ValueError, match="2 or more hypotheses"):
        CheckedActorAgent(one)
    for key, bad in (("views", 0), ("views", True), ("sigma_m", -0.002), ("samples", 0)):
        with pytest.raises(ValueError, match=key):
            CheckedActorAgent(actor, **{key: bad})
    env, view = envs
    depth, info = view.reset(seed=episode_seeds(1)[0])
    agent = CheckedActorAgent(actor)
    img = observation_uint8(depth, info)
    acts, prob = agent.hypotheses(img)
    for bad, match in (
        (img[::2, ::2], r"the image size|64 x 64|64, 64"),
        (img.astype(np.float32), "uint8 height image"),
        (img[..., None], "uint8 height image"),
    ):
        with pytest.raises(ValueError, match=match):
            agent.hypotheses(bad)
    with pytest.raises(ValueError, match="prob must be 32 finite numbers"):
        agent.choose(acts, prob[:-1], depth, info)
    with pytest.raises(ValueError, match="prob must be 32 finite numbers"):
        agent.choose(acts, np.where(np.arange(32) == 3, np.nan, prob), depth, info)
    with pytest.raises(ValueError, match=r"actions must be \(K, 6\)"):
        agent.choose(acts.reshape(-1, 12), prob[:16], depth, info)


def test_the_refined_agent_without_its_search_checks_the_actors_hypotheses_alone(actor, envs):
    """``CheckedScorerAgent(search=False)``, the ablation of compare's row ``distilled actor,
    4 dihedral views + outline check + refinement``: without refinement its action is the
    actor's hypothesis that the check ranks first (robust, then margin, then the earlier),
    and it refuses to run without an actor."""
    from agents.frames import camera_from_info
    from agents.oracle import OracleAgent
    from agents.scorer.checked import CheckedScorerAgent
    from agents.scorer.model import load_scorer
    from analytic.evaluator import exp5_margins
    from analytic.frames import actions_to_world
    from analytic.robust import robust_success_batch

    scorer = load_scorer(ROOT / "models/scorer/seed0.pt")
    agent = CheckedScorerAgent(scorer, actor=actor, actor_views=4, search=False, refine_rounds=0)
    env, view = envs
    checked = 0
    for sd in episode_seeds(4):
        obs, _ = env.reset(seed=sd)
        depth, info = view.reset(seed=sd)
        hyps = CheckedActorAgent(actor, views=4).hypotheses(obs[..., 0])[0]
        _, shape = OracleAgent().perceived_shape(depth, info)
        world = actions_to_world(hyps, camera_from_info(info), clip=True)
        robust = robust_success_batch(shape, world, 0.002, samples=16, seed=0)
        margin = exp5_margins(shape, world)
        pick = min(range(len(hyps)), key=lambda i: (-robust[i], -margin[i], i))
        if robust[pick] > 0:  # else the agent plays the first hypothesis, with a note
            np.testing.assert_allclose(agent.act(depth, info), hyps[pick], atol=1e-6)
            assert "from the actor" in agent.last_decision.note
            checked += 1
    assert checked >= 3
    with pytest.raises(ValueError, match="search=False needs an actor"):
        CheckedScorerAgent(scorer, search=False)
    with pytest.raises(ValueError, match="search must be True or False"):
        CheckedScorerAgent(scorer, actor=actor, search=0)
