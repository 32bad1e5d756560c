"""The learned cage scorer: its labels against the env, its invariances, its search, its
training recipes and its checkpoints."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from agents.scorer.cem import ScorerCEMAgent, align_to, cem_search
from agents.scorer.labels import LabelSet, actions_to_world, label_actions, make_labels
from agents.scorer.model import ScorerEnsemble, ScorerNet, load_scorer, save_scorer
from agents.scorer.proposals import silhouette, silhouette_proposals

torch.set_num_threads(1)


def _square_image(lo=24, hi=40, level=60):
    img = np.zeros((64, 64), np.uint8)
    img[lo:hi, lo:hi] = level
    return img


# ----------------------------------------------------------------------------- proposals
def test_proposals_lie_outside_the_silhouette_and_spread_round_it():
    img = _square_image()
    cand = silhouette_proposals(img, 200, np.random.default_rng(1))
    px = 2 / 64
    half = 8 * px  # the square spans [-8, 8) pixels about the centre
    inside = (np.abs(cand) < half - px).all(axis=-1)
    assert not inside.any()
    ang = np.arctan2(cand[..., 1], cand[..., 0])
    gaps = np.diff(np.sort(ang, axis=1), axis=1)
    assert np.median(gaps) > np.deg2rad(60)  # three fingers spread round, not bunched


def test_silhouette_of_an_off_centre_square_by_hand():
    img = np.zeros((64, 64), np.uint8)
    img[0:4, 60:64] = 200  # 4 x 4 pixels in the top-right corner
    sil = silhouette(img)
    # pixel centres x: (60.5..63.5) * 2/64 - 1, y: 1 - (0.5..3.5) * 2/64
    assert np.allclose(sil.centre, [1 - 2 * 2 / 64, 1 - 2 * 2 / 64])
    assert len(sil.points) == 12 and not sil.empty  # a 4x4 block: 2x2 interior pixels
    empty = silhouette(np.zeros((64, 64), np.uint8))
    assert empty.empty
    cand = silhouette_proposals(np.zeros((64, 64), np.uint8), 4, np.random.default_rng(0))
    assert cand.shape == (4, 3, 2) and np.isfinite(cand).all()


@pytest.mark.parametrize(
    "bad", [np.zeros((64, 64), np.float32), np.zeros((2, 64, 64), np.uint8), np.zeros(5, np.uint8)]
)
def test_proposals_reject_what_is_not_a_height_image(bad):
    with pytest.raises(ValueError, match="uint8"):
        silhouette_proposals(bad, 3, np.random.default_rng(0))
    with pytest.raises(ValueError, match="n must be"):
        silhouette_proposals(_square_image(), 0, np.random.default_rng(0))


# ----------------------------------------------------------------------------- labels
@pytest.fixture(scope="module")
def tiny_labels():
    return make_labels(n_objects=4, shard_size=2, n_silhouette=12, n_jitter=6, workers=1)


def test_labels_are_the_envs_verdicts(tiny_labels):
    """Label candidates of an episode, then replay the episode (same seed and object) and step
    the env with each: its success verdict is the label."""
    import gymnasium as gym

    import cage_env
    from analytic import ConvexShape
    from cage_env.objects import ObjectSampler

    env = gym.make(cage_env.ENV_ID, object_set="train", object_pool_size=None)
    rng = np.random.default_rng(4)
    sampler = ObjectSampler("train", None)
    agree = []
    for k in range(3):
        obj = sampler.sample(rng)
        obs, info = env.reset(seed=k, options={"object": obj})
        shape = ConvexShape(obj.polygon, finger_radius=env.unwrapped.finger_radius_m)
        cand = silhouette_proposals(obs, 6, rng).reshape(-1, 6)
        cand = np.concatenate([cand, cand[:1]])
        cand[-1, 0] = 1.7  # outside [-1, 1]: labelled as the env clips it
        _, comp = label_actions(shape, info["object_pose"], env.unwrapped.camera, cand)
        for a, c in zip(cand, comp, strict=True):
            env.reset(seed=k, options={"object": obj})
            agree.append(env.step(a)[4]["is_success"] == bool(c))
    env.close()
    assert all(agree) and len(agree) == 21
    assert tiny_labels.complete[:, -1].all()  # the robust oracle's own placement cages
    assert (tiny_labels.robust[:, -1] > 0.5).all()
    assert tiny_labels.complete[:, 12:18].mean() > 0.3  # jittered oracle placements often cage


def test_robust_label_by_a_loop_over_draws(tiny_labels):
    """The robust label is the fraction of the draws under which the placement stays a
    complete cage: recomputed here one draw at a time with ``analytic.evaluate``."""
    from analytic import ConvexShape, evaluate
    from analytic.robust import finger_errors

    i = 1
    shape = ConvexShape(tiny_labels.polygon(i), finger_radius=0.005)
    cand = tiny_labels.candidates[i, -3:]
    rob, _ = label_actions(
        shape, tiny_labels.poses[i], tiny_labels.camera(i), cand, samples=16, seed=7
    )
    world = actions_to_world(cand, tiny_labels.camera(i))
    x, y, th = tiny_labels.poses[i]
    c, s = np.cos(th), np.sin(th)
    local = (world - [x, y]) @ np.array([[c, -s], [s, c]])
    err = finger_errors(0.001, 16, seed=7)
    slow = [np.mean([evaluate(shape, f + e).complete for e in err]) for f in local]
    assert np.allclose(rob, slow)


@pytest.mark.slow
def test_labels_do_not_depend_on_the_number_of_workers(tiny_labels):
    two = make_labels(n_objects=4, shard_size=2, n_silhouette=12, n_jitter=6, workers=2)
    for k in LabelSet._ARRAYS:
        a, b = getattr(two, k), getattr(tiny_labels, k)
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), k


def test_wide_labels_draw_the_wide_set_and_a_recipe_refuses_the_wrong_cache(tmp_path):
    from agents.scorer.train import ScorerRecipe, train_scorer
    from cage_env.objects import ObjectSampler

    wide = make_labels(
        n_objects=3, shard_size=3, n_silhouette=4, n_jitter=2, workers=1, object_set="wide"
    )
    assert wide.meta["object_set"] == "wide"
    # The shard's objects are the wide sampler's draws of the shard's stream, in order.
    rng = np.random.default_rng([0, 5081, 0])
    first = ObjectSampler("wide", None).sample(rng)
    assert np.allclose(wide.polygon(0), first.polygon)
    with pytest.raises(ValueError, match="object_set must be one of"):
        make_labels(n_objects=1, shard_size=1, workers=1, object_set="test")
    path = wide.save(tmp_path / "wide.npz")
    with pytest.raises(ValueError, match="labels of the 'wide' set"):
        train_scorer(ScorerRecipe(labels=str(path), steps=1), progress=False)


def test_label_set_round_trip_and_bad_files(tiny_labels, tmp_path):
    p = tiny_labels.save(tmp_path / "l.npz")
    back = LabelSet.load(p)
    assert np.array_equal(back.robust, tiny_labels.robust) and back.meta == tiny_labels.meta
    with pytest.raises(ValueError, match="no label set"):
        LabelSet.load(tmp_path / "missing.npz")
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="not a scorer label set"):
        LabelSet.load(bad)


# ----------------------------------------------------------------------------- the network
@settings(max_examples=20, deadline=None)
@given(st.integers(0, 5), st.integers(0, 2**16))
def test_score_does_not_depend_on_the_finger_order(k, seed):
    from agents.supervised.model import PERMUTATIONS

    torch.manual_seed(0)
    net = ScorerNet(width=8, embed=16).eval()
    img = torch.from_numpy(_square_image()).float()[None, None] / 255
    cand = torch.from_numpy(np.random.default_rng(seed).uniform(-1, 1, (1, 7, 3, 2))).float()
    with torch.no_grad():
        enc = net.encode(img)
        a = net.score(enc, cand)
        b = net.score(enc, cand[:, :, PERMUTATIONS[k]])
    assert torch.allclose(a, b, atol=1e-5)


def test_features_are_sampled_where_the_finger_is():
    """A feature map with one hot cell: sampling at that cell's crop-frame centre (x right,
    y up) reads it, the mirrored points do not."""
    fmap = torch.zeros(1, 1, 16, 16)
    fmap[0, 0, 2, 12] = 1.0  # row 2 (near the top), column 12 (right)
    x = (12 + 0.5) * 2 / 16 - 1
    y = 1 - (2 + 0.5) * 2 / 16
    pts = torch.tensor([[[x, y], [x, -y], [-x, y]]])
    out = ScorerNet.sample_features(fmap, pts)[0, :, 0]
    assert torch.allclose(out, torch.tensor([1.0, 0.0, 0.0]))


def test_align_to_picks_the_nearest_order_by_hand():
    ref = torch.tensor([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    t = ref[[2, 0, 1]][None] + 0.01
    assert torch.allclose(align_to(t, ref)[0], ref + 0.01)


class _Bowl(ScorerNet):
    """A 'scorer' with a known maximum: minus the squared distance (over the best finger order)
    to a target triplet, in the crop frame."""

    def __init__(self, target):
        super().__init__(width=4, embed=4)
        self.target = target

    def score_crop(self, enc, p):
        err = ((align_to(p[0], self.target) - self.target) ** 2).sum((-1, -2))
        return torch.stack([-50 * err, -50 * err], -1)[None]


def test_cem_finds_the_maximum_of_a_known_score():
    target = torch.tensor([[0.5, 0.1], [-0.3, 0.6], [-0.2, -0.7]])
    net = _Bowl(target).eval()
    img = torch.from_numpy(_square_image()).float()[None, None] / 255
    enc = net.encode(img)
    init = torch.from_numpy(np.random.default_rng(0).uniform(-1, 1, (64, 3, 2))).float()
    one = cem_search(
        net, enc, init, np.random.default_rng(1), iterations=1, population=64, elites=8
    )
    res = cem_search(
        net, enc, init, np.random.default_rng(1), iterations=8, population=64, elites=8
    )
    got = net.to_crop(enc, torch.from_numpy(res.best)[None, None])[0, 0]
    err = (align_to(got[None], target)[0] - target).norm(dim=-1).max()
    err1 = (
        (align_to(net.to_crop(enc, torch.from_numpy(one.best)[None, None])[0], target)[0] - target)
        .norm(dim=-1)
        .max()
    )
    assert float(err) < 0.03 < float(err1)  # the iterations, not the proposals, found it
    assert res.evaluated == 64 * 8 and res.score >= one.score
    assert np.all(np.diff(res.elite_scores) <= 1e-6)  # best first


def test_cem_agent_acts_and_rejects_float_observations():
    agent = ScorerCEMAgent(
        ScorerNet(width=4, embed=4), rng=np.random.default_rng(0), iterations=2, population=16
    )
    a = agent.act(_square_image()[..., None], {})
    assert a.shape == (6,) and a.dtype == np.float32 and np.all(np.abs(a) <= 1)
    with pytest.raises(ValueError, match="uint8"):
        agent.act(np.zeros((64, 64, 1), np.float32), {})
    with pytest.raises(ValueError, match=">= 1"):
        ScorerCEMAgent(ScorerNet(width=4, embed=4), iterations=0)
    with pytest.raises(ValueError, match="push_px"):
        ScorerCEMAgent(ScorerNet(width=4, embed=4), push_px=float("nan"))
    # the push moves each finger away from the silhouette's centre by exactly push_px pixels
    net = ScorerNet(width=4, embed=4)
    still, pushed = (
        ScorerCEMAgent(net, rng=np.random.default_rng(0), iterations=2, population=16, push_px=p)
        for p in (0.0, 1.0)
    )
    a0 = still.act(_square_image()[..., None], {}).reshape(3, 2)
    a1 = pushed.act(_square_image()[..., None], {}).reshape(3, 2)
    centre = silhouette(_square_image()).centre
    assert np.allclose(np.linalg.norm(a1 - a0, axis=1), 2 / 64, atol=1e-6)
    assert np.all(np.linalg.norm(a1 - centre, axis=1) > np.linalg.norm(a0 - centre, axis=1))


def test_scorer_checkpoint_round_trip_and_bad_files(tmp_path):
    net = ScorerNet(width=4, embed=8)
    p = save_scorer(net, tmp_path / "s.pt", {"seed": 3})
    back = load_scorer(p)
    assert back.extra == {"seed": 3} and back.config == net.config
    for k, v in net.state_dict().items():
        assert torch.equal(v, back.state_dict()[k])
    (tmp_path / "empty.pt").write_bytes(b"")
    with pytest.raises(ValueError, match="is empty, not a cage scorer"):
        load_scorer(tmp_path / "empty.pt")
    with pytest.raises(ValueError, match="no cage scorer at"):
        ScorerCEMAgent(tmp_path / "missing.pt")


# ----------------------------------------------------------------------------- recipes
#: A tiny actor recipe (keys of ActorRecipe) that trains in seconds.
_TINY_ACTOR = dict(
    width=4,
    features_dim=8,
    hypotheses=3,
    targets=2,
    steps=4,
    batch_images=2,
    eval_every=2,
    cem_iterations=2,
    cem_population=8,
    cem_elites=4,
)


def test_recipes_train_and_the_finetuned_policy_starts_at_the_actor(tiny_labels, tmp_path):
    from agents.scorer.actor import ActorRecipe, train_actor
    from agents.scorer.finetune import ActorInitPolicy
    from agents.scorer.train import HYPERPARAMS, ScorerRecipe, load_recipe, train_scorer
    from agents.supervised.policy import SupervisedAgent

    # the committed recipes parse
    assert load_recipe(HYPERPARAMS / "scorer.yml", ScorerRecipe).steps > 0
    assert load_recipe(HYPERPARAMS / "actor.yml", ActorRecipe).hypotheses > 1
    with pytest.raises(ValueError, match="unknown keys"):
        load_recipe(HYPERPARAMS / "scorer.yml", ScorerRecipe, {"stepz": 1})
    from agents.scorer.train import parse_params

    over = parse_params(["clear_weight:30", "clear_margin_m:0.003", "teacher:labels", "refine:0"])
    tuned = load_recipe(HYPERPARAMS / "actor.yml", ActorRecipe, over)
    assert (tuned.clear_weight, tuned.clear_margin_m, tuned.teacher, tuned.refine) == (
        30,
        0.003,
        "labels",
        0,
    )
    committed = load_recipe(HYPERPARAMS / "actor.yml", ActorRecipe)
    assert committed == ActorRecipe()  # the defaults are the committed recipe
    with pytest.raises(ValueError, match="KEY:VALUE"):
        parse_params(["clear_weight=30"])
    for bad in (-1, float("nan"), True):
        with pytest.raises(ValueError, match="clear_weight"):
            load_recipe(HYPERPARAMS / "actor.yml", ActorRecipe, {"clear_weight": bad})
    r = ScorerRecipe(
        width=4,
        embed=8,
        steps=6,
        batch_images=2,
        candidates_per_image=8,
        onpolicy_rounds=1,
        onpolicy_keep=2,
        onpolicy_steps=4,
        eval_every=5,
        curve_episodes=2,
        cem_iterations=2,
        cem_population=8,
        cem_elites=4,
    )
    res = train_scorer(r, labels=tiny_labels, device="cpu", progress=False)
    assert res.curve[-1]["step"] == 10 and res.onpolicy[0]["round"] == 1
    assert all(c["success"] in (0.0, 0.5, 1.0) for c in res.curve)  # 2 validation episodes
    ar = ActorRecipe(**_TINY_ACTOR, refine=2)
    assert ar.clear_weight > 0  # the committed recipe's penalty is the default: trained here
    actor = train_actor(ar, res.net, tiny_labels, device="cpu", progress=False).net
    assert actor.config["hypotheses"] == 3 and actor.config["refine"] == 2
    assert float(actor.refiner.out.weight.detach().abs().max()) > 0  # trained off the identity
    from dataclasses import replace

    for bad in (-1, True, 0.5):
        with pytest.raises(ValueError, match="refine"):
            replace(ar, refine=bad)
    by_labels = train_actor(
        replace(ar, teacher="labels", steps=2, curve_episodes=0, refine=0),
        res.net,
        tiny_labels,
        device="cpu",
        progress=False,
    )
    assert by_labels.net.config["hypotheses"] == 3 and by_labels.curve[-1]["success"] is None
    assert by_labels.net.refiner is None

    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    import cage_env

    venv = make_vec_env(cage_env.ENV_ID, n_envs=1, env_kwargs=dict(object_pool_size=8))
    obs = venv.reset()
    # a refiner far from the identity, so that a policy that skipped it could not match
    torch.nn.init.normal_(actor.refiner.out.weight, std=1.0)
    x = torch.from_numpy(np.ascontiguousarray(obs[0, ..., 0])).float()[None, None] / 255.0
    with torch.no_grad():
        from agents.supervised.crop import canonical_crop, from_crop

        crops, c, s = canonical_crop(x)
        coarse, logits = actor.coarse(crops)
        coarse = from_crop(coarse[0, int(logits.argmax())], c, s).clamp(-1, 1).reshape(6)
        assert (actor.place(x).reshape(6) - coarse).abs().max() > 1e-3
    acts = []
    for inflate in (0.0, 0.05):  # step 0 is the actor (refiner too) as SupervisedAgent runs it
        model = PPO(
            ActorInitPolicy,
            venv,
            n_steps=8,
            batch_size=8,
            device="cpu",
            policy_kwargs=dict(actor_config=actor.config, inflate=inflate),
        )
        model.policy.actor.load_state_dict(actor.state_dict())
        a, _ = model.predict(obs, deterministic=True)
        ref = SupervisedAgent(actor, inflate=inflate).act(obs[0], {})
        assert np.allclose(a[0], ref, atol=1e-6)
        acts.append(a[0])
    assert not np.allclose(acts[0], acts[1], atol=1e-4)  # the inflation moved the fingers
    with pytest.raises(ValueError, match="inflate"):
        PPO(ActorInitPolicy, venv, policy_kwargs=dict(actor_config=actor.config, inflate=5.0))
    venv.close()


def test_label_targets_rank_by_true_robust_success_and_skip_near_duplicates():
    """A hand case: 4 candidates on one 64-pixel image (1 pixel = 2/64 action units)."""
    from dataclasses import replace

    from agents.scorer.actor import ActorRecipe, label_targets
    from agents.scorer.labels import LabelSet

    base = np.array([[0.5, 0.0], [-0.25, 0.4], [-0.25, -0.4]], np.float32)
    near = base + np.float32(0.5 * 2 / 64)  # within half a pixel of the best: skipped
    far = base * np.float32(1.3)  # several pixels away: kept
    worse = base * np.float32(1.6)
    cands = np.stack([worse, near, base, far]).reshape(1, 4, 6)
    n = 1
    ls = LabelSet(
        images=np.zeros((n, 64, 64), np.uint8),
        candidates=cands,
        robust=np.array([[0.25, 0.9, 0.9, 0.5]], np.float32),
        complete=np.array([[True, False, True, True]]),  # the tie goes to the complete cage
        source=np.zeros((n, 4), np.uint8),
        oracle=np.full((n, 6), np.nan, np.float32),
        polygons=np.full((n, 3, 2), np.nan),
        poses=np.zeros((n, 3)),
        cameras=np.array(["{}"]),
        families=np.array(["triangle"]),
    )
    t, q = label_targets(ls, 1, 3)
    assert np.array_equal(t[0], np.stack([base, far, worse]))
    assert q[0].tolist() == pytest.approx([0.9, 0.5, 0.25])
    t, q = label_targets(replace(ls, robust=np.array([[0.25, 0.9, 0.9, 0.0]], np.float32)), 1, 4)
    assert np.array_equal(t[0], np.stack([base, worse, far, far]))  # padded with the last
    with pytest.raises(ValueError, match="n <= 1"):
        label_targets(ls, 2, 3)
    with pytest.raises(ValueError, match="teacher must be one of"):
        ActorRecipe(teacher="oracle")


def test_object_edges_measure_the_clearance_of_the_true_outline(tiny_labels):
    """The half-planes against shapely's distance to the true outline in the world frame: the
    same sign for every labelled candidate's fingers, and near the object (within 1 cm) the
    same distance, up to the camera's perspective (an edge's distance never more than 0.5 mm
    over; near a corner the half-planes give a lower bound)."""
    from shapely.geometry import Point, Polygon

    from agents.scorer.actor import object_edges
    from analytic.frames import actions_to_world
    from cage_env.objects import ConvexObject

    e = object_edges(tiny_labels, len(tiny_labels))
    for i in range(len(tiny_labels)):
        poly = Polygon(ConvexObject.at_pose_points(tiny_labels.polygon(i), tiny_labels.poses[i]))
        a = tiny_labels.candidates[i].reshape(-1, 2)
        w = actions_to_world(tiny_labels.candidates[i], tiny_labels.camera(i)).reshape(-1, 2)
        gap = (a @ e.normals[i].T - e.offsets[i]).max(axis=1) * e.metres[i]  # metres
        true = np.array(
            [poly.exterior.distance(Point(x)) * (-1 if poly.contains(Point(x)) else 1) for x in w]
        )
        assert np.array_equal(gap > 0, true > 0)
        near = np.abs(true) < 0.01
        assert near.sum() > 10 and np.all(gap[near] <= true[near] + 5e-4)
        assert np.median(np.abs(gap[near] - true[near])) < 2e-4
    with pytest.raises(ValueError, match="images"):
        object_edges(tiny_labels, 0)


def _tiny_ppo(actor):
    """(PPO with ActorInitPolicy started at ``actor``, its one-env vec env of 8 objects): two
    gradient steps per 8 env steps, a large learning rate so that 16 steps move the weights."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    import cage_env
    from agents.scorer.finetune import ActorInitPolicy
    from agents.train import set_quiet_logger

    venv = make_vec_env(cage_env.ENV_ID, n_envs=1, env_kwargs=dict(object_pool_size=8))
    model = PPO(
        ActorInitPolicy,
        venv,
        n_steps=8,
        batch_size=8,
        n_epochs=2,
        device="cpu",
        learning_rate=1e-2,
        seed=0,
        policy_kwargs=dict(actor_config=actor.config),
    )
    model.policy.actor.load_state_dict(actor.state_dict())
    set_quiet_logger(model)  # no empty SB3 folder in /tmp per learn()
    return model, venv


def test_critic_warmup_keeps_the_actor_frozen():
    """During the warm-up only the value function learns; after it the actor does too."""
    from agents.scorer.finetune import _warmup_callback
    from agents.supervised.model import PlacementNet

    actor = PlacementNet(width=4, features_dim=8, hypotheses=2, crop=True)
    model, venv = _tiny_ppo(actor)
    value0 = [p.detach().clone() for p in model.policy.value_head.parameters()]
    model.learn(16, callback=_warmup_callback(model.policy, 16))
    for k, v in actor.state_dict().items():
        assert torch.equal(model.policy.actor.state_dict()[k], v), k
    assert not all(
        torch.equal(a, b) for a, b in zip(value0, model.policy.value_head.parameters(), strict=True)
    )
    model.learn(16, callback=_warmup_callback(model.policy, 0), reset_num_timesteps=False)
    assert any(
        not torch.equal(model.policy.actor.state_dict()[k], v)
        for k, v in actor.state_dict().items()
    )
    venv.close()


def test_actor_anchor_pulls_the_fine_tuned_actor_toward_its_start():
    """anchor_to_start in a real PPO update: with the same seed and data, the anchored actor
    ends nearer its starting weights than the free one, by the decoupled pull's algebra
    (each step undoes ``rate`` of the drift), and the value net is not anchored."""
    from agents.scorer.finetune import anchor_to_start, check_anchor
    from agents.supervised.model import PlacementNet

    actor = PlacementNet(width=4, features_dim=8, hypotheses=2, crop=True)

    def drift(rate: float) -> tuple[float, float]:
        model, venv = _tiny_ppo(actor)
        value0 = [p.detach().clone() for p in model.policy.value_head.parameters()]
        if rate:
            anchor_to_start(model.policy.actor, model.policy.optimizer, rate)
        model.learn(16)
        venv.close()
        moved = sum(
            float((model.policy.actor.state_dict()[k].float() - v.float()).norm())
            for k, v in actor.state_dict().items()
        )
        vmoved = sum(
            float((a - b).detach().norm())
            for a, b in zip(value0, model.policy.value_head.parameters(), strict=True)
        )
        return moved, vmoved

    free, v_free = drift(0.0)
    held, v_held = drift(0.5)
    assert free > 0 and v_free > 0 and v_held > 0  # the value net learns in both
    assert held < 0.5 * free  # four gradient steps, each followed by undoing half the drift
    for bad in (-0.1, 1.0, True, float("nan"), "0.1"):
        with pytest.raises(ValueError, match="actor_anchor"):
            check_anchor(bad)


def test_finetune_takes_the_anchor_from_its_recipe_or_its_caller(tmp_path, monkeypatch):
    """finetune's actor_anchor: the yaml's key, overridden by the caller's value (the key is
    never passed on to PPO), recorded in the run's record; a bad value is a ValueError."""
    import yaml

    from agents.scorer.finetune import finetune
    from agents.supervised.model import PlacementNet
    from agents.supervised.policy import save_placement_net

    actor = tmp_path / "actor.pt"
    save_placement_net(PlacementNet(width=4, features_dim=8, hypotheses=2, crop=True), actor)
    hp = dict(
        n_envs=1, n_timesteps=16, n_steps=8, batch_size=8, n_epochs=1, actor_anchor=0.02,
        env_kwargs=dict(object_set="train", object_pool_size=8),
    )  # fmt: skip
    recipe = tmp_path / "ppo.yml"
    recipe.write_text(yaml.safe_dump({"ThreeFingerCage-v0": hp}))
    kw = dict(hyperparams=str(recipe), val_episodes=1, eval_every=None, progress=False)
    import agents.scorer.finetune as ft

    calls = []
    real = ft.anchor_to_start

    def recording(module, optimizer, rate):
        calls.append((module, optimizer, rate))
        return real(module, optimizer, rate)

    monkeypatch.setattr(ft, "anchor_to_start", recording)
    import tempfile

    system_tmp = tmp_path / "system_tmp"
    system_tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(system_tmp))  # where SB3's default logger goes
    assert finetune(actor, **kw)["actor_anchor"] == 0.02
    assert list(system_tmp.glob("SB3-*")) == []  # no empty SB3-<date-time> folder left
    assert len(calls) == 1 and calls[0][2] == 0.02
    assert type(calls[0][0]).__name__ == "PlacementNet"  # the policy's actor, not the critic
    assert isinstance(calls[0][1], torch.optim.Optimizer)
    assert finetune(actor, actor_anchor=0.0, **kw)["actor_anchor"] == 0.0
    assert len(calls) == 1  # no anchor: no hook
    with pytest.raises(ValueError, match="actor_anchor"):
        finetune(actor, actor_anchor=1.0, **kw)
    hp["actor_anchor"] = "1e-2"  # how YAML reads 1e-2 without a dot
    recipe.write_text(yaml.safe_dump({"ThreeFingerCage-v0": hp}).replace("'1e-2'", "1e-2"))
    assert finetune(actor, **kw)["actor_anchor"] == 0.01
    assert ft.check_anchor(np.float32(0.5)) == 0.5


def test_seed_table_with_one_and_three_seeds():
    """--quick trains one seed: the spread table says so instead of bootstrapping one value."""
    from agents.evaluation import AgentSummary
    from experiments.compare import seed_table

    def summ(name, rate):
        return AgentSummary(name, 100, rate, rate, 0.01, 0.9, 0.1, 0.001)

    one = seed_table([summ("scorer + CEM", 0.3)])
    assert any("n/a (one seed)" in line for line in one)
    three = seed_table(
        [
            summ("scorer + CEM", 0.3),
            summ("scorer + CEM (seed 1)", 0.2),
            summ("scorer + CEM (seed 2)", 0.4),
        ]
    )
    row = next(line for line in three if line.startswith("| scorer + CEM |"))
    assert "| 3 | 30.0%, 20.0%, 40.0% | 30.0% | 10.0 | 30.0% [20.0, 40.0] |" in row


def test_cem_agent_on_an_empty_image_falls_back_and_says_why():
    from agents.base import FALLBACK_ACTION

    agent = ScorerCEMAgent(ScorerNet(width=4, embed=4), iterations=2, population=8)
    a = agent.act(np.zeros((64, 64, 1), np.uint8), {})
    assert np.array_equal(a, FALLBACK_ACTION) and a is not FALLBACK_ACTION
    assert "no object" in agent.last_decision.note


# ------------------------------------------------------------------ checked scorer agent
def test_observation_uint8_of_a_depth_view_is_the_envs_uint8_observation():
    import gymnasium as gym

    import cage_env
    from agents.frames import observation_uint8

    e8 = gym.make(cage_env.ENV_ID, object_set="test")
    ed = gym.make(cage_env.ENV_ID, object_set="test", obs_mode="depth_m")
    for seed in (0, 1, 2):
        o8, _ = e8.reset(seed=seed)
        od, info = ed.reset(seed=seed)
        assert od.dtype == np.float32
        np.testing.assert_array_equal(
            observation_uint8(od, info, info["height_range_m"]), o8[..., 0]
        )
        np.testing.assert_array_equal(observation_uint8(o8, info), o8[..., 0])  # as it is
    with pytest.raises(ValueError, match="observation must be"):
        observation_uint8(np.zeros((2, 8, 8)), info)
    e8.close()
    ed.close()


def test_checked_agent_chooses_the_best_perceived_robust_success():
    """check() against a loop of analytic.robust.robust_success over the candidates: the
    depth oracle's plan and jittered copies of it (fractional robust successes), a copy of
    one of them (a tie) and fingers inside the object (never a cage); ties to the score
    (``tie_break="score"``; the margin's tie-break has a test of its own)."""
    import gymnasium as gym

    import cage_env
    from agents.frames import camera_from_info, world_to_action
    from agents.oracle import OracleAgent
    from agents.scorer.checked import CheckedScorerAgent, NoOutlineError
    from analytic import ConvexShape
    from analytic.frames import actions_to_world as to_world
    from analytic.robust import robust_success

    env = gym.make(cage_env.ENV_ID, object_set="test", obs_mode="depth_m")
    obs, info = env.reset(seed=4)
    sigma = 0.0015
    net = ScorerNet(width=8, embed=16)
    agent = CheckedScorerAgent(net, samples=16, sigma_m=sigma, tie_break="score")
    oracle = OracleAgent()
    plan = oracle.act(obs, info)  # the robust depth plan: a cage of the perceived outline
    outline = oracle.perceive(obs, info)
    shape = ConvexShape(outline, finger_radius=info["finger_radius_m"])
    cam = camera_from_info(info)
    base = to_world(plan[None], cam, clip=True)[0]  # (3, 2) world, metres
    rng = np.random.default_rng(0)
    world = [base] + [base + rng.normal(0, sd, (3, 2)) for sd in (0.001, 0.002, 0.003, 0.004)]
    world += [world[1], np.repeat(np.mean(outline, axis=0)[None], 3, 0)]  # a tie; inside
    actions = np.stack([world_to_action(f, cam) for f in world])
    scores = np.array([0.1, 0.5, 0.2, 0.3, 0.4, 0.9, 0.99])
    chk = agent.check(actions, scores, obs, info)
    fingers = to_world(actions, cam, clip=True)
    ref = np.array([robust_success(shape, f, sigma, samples=16, seed=0) for f in fingers])
    np.testing.assert_allclose(chk.robust, ref)
    assert 0.0 < ref.max() and len(np.unique(ref)) >= 3  # a real ranking, not all zeros
    assert ref[-1] == 0.0  # fingers inside the object never cage
    assert ref[1] == ref[5]  # the same placement twice: a tie ...
    want = max(range(len(ref)), key=lambda i: (ref[i], scores[i]))  # ... to the higher score
    assert chk.index == want and ref[chk.index] == ref.max()
    with pytest.raises(ValueError, match="actions but"):
        agent.check(actions, scores[:2], obs, info)
    table = np.full_like(obs, float(np.max(obs)))  # nothing above the table
    with pytest.raises(NoOutlineError):
        agent.check(actions, scores, table, info)
    env.close()


def test_checked_agent_acts_on_either_view_and_falls_back_on_an_empty_image():
    import gymnasium as gym

    import cage_env
    from agents.base import FALLBACK_ACTION
    from agents.scorer.checked import CheckedScorerAgent

    net = ScorerNet(width=8, embed=16)
    kw = dict(iterations=2, population=32, candidates=8, samples=4)
    agent = CheckedScorerAgent(net, rng=np.random.default_rng(0), **kw)
    for mode in ("depth_m", "uint8"):
        env = gym.make(cage_env.ENV_ID, object_set="test", obs_mode=mode)
        obs, info = env.reset(seed=1)
        a = agent.act(obs, info)
        assert a.shape == (6,) and a.dtype == np.float32 and np.all(np.abs(a) <= 1)
        assert agent.last_decision.note
        env.close()
    # the depth view reads as the env's uint8 image: the same candidates from either view
    from agents.frames import observation_uint8

    e8 = gym.make(cage_env.ENV_ID, object_set="test")
    ed = gym.make(cage_env.ENV_ID, object_set="test", obs_mode="depth_m")
    (o8, i8), (od, idd) = e8.reset(seed=2), ed.reset(seed=2)
    props = []
    for o, i in ((o8, i8), (od, idd)):
        img = observation_uint8(o, i, i["height_range_m"])
        fresh = CheckedScorerAgent(net, rng=np.random.default_rng(9), **kw)
        props.append(fresh.proposals(img, silhouette(img)))
    np.testing.assert_array_equal(props[0][0], props[1][0])
    e8.close()
    ed.close()
    empty = np.zeros((64, 64, 1), np.uint8)
    np.testing.assert_array_equal(agent.act(empty, info), FALLBACK_ACTION)
    assert "no object" in agent.last_decision.note
    # an info without a camera: the empty image still falls back, and a uint8 view is still
    # searched, its check skipped (the camera is built once per decision where there is one)
    np.testing.assert_array_equal(agent.act(empty, {}), FALLBACK_ACTION)
    a = agent.act(o8, {})
    assert a.shape == (6,) and "outline check skipped" in agent.last_decision.note
    for bad in (
        dict(candidates=0),
        dict(candidates=97),
        dict(samples=0),
        dict(sigma_m=float("nan")),
    ):
        with pytest.raises(ValueError):
            CheckedScorerAgent(net, **bad)


def test_ensemble_of_one_net_searches_as_that_net_and_rejects_bad_input():
    torch.manual_seed(0)
    net = ScorerNet(width=8, embed=16).eval()
    obs = _square_image()[..., None]
    kw = dict(iterations=2, population=32)
    a1 = ScorerCEMAgent(net, rng=np.random.default_rng(3), **kw).act(obs, {})
    a2 = ScorerCEMAgent(ScorerEnsemble([net], kappa=1.0), rng=np.random.default_rng(3), **kw)
    np.testing.assert_allclose(a2.act(obs, {}), a1, atol=1e-6)  # one member: sd 0
    with pytest.raises(ValueError, match="at least one"):
        ScorerEnsemble([])
    with pytest.raises(ValueError, match="kappa"):
        ScorerEnsemble([net], kappa=float("nan"))


def test_checked_agent_checks_the_actors_hypotheses_after_the_search():
    from agents.scorer.checked import CheckedScorerAgent
    from agents.supervised import PlacementNet

    torch.manual_seed(1)
    net = ScorerNet(width=8, embed=16).eval()
    actor = PlacementNet(width=8, features_dim=16, hypotheses=4, crop=True).eval()
    img = _square_image()
    sil = silhouette(img)
    kw = dict(iterations=2, population=32, candidates=8)
    plain = CheckedScorerAgent(net, rng=np.random.default_rng(5), **kw)
    both = CheckedScorerAgent(net, rng=np.random.default_rng(5), actor=actor, **kw)
    a0, s0, _ = plain.proposals(img, sil)
    a1, s1, _ = both.proposals(img, sil)
    assert a0.shape == (8, 6) and a1.shape == (12, 6)
    np.testing.assert_array_equal(a1[:8], a0)  # the search's candidates come first
    assert np.all(np.isinf(s1[8:])) and np.all(np.isfinite(s1[:8]))  # actor loses ties
    with torch.no_grad():
        chosen = actor.place(torch.from_numpy(img).float()[None, None] / 255.0)[0].numpy()
    d = np.abs(a1[8:].reshape(4, 3, 2) - chosen).max(axis=(1, 2))
    assert d.min() < 1e-6  # the actor's own choice is one of the hypotheses checked
    with pytest.raises(ValueError, match="distilled actor"):
        CheckedScorerAgent(net, actor=PlacementNet(width=8, features_dim=16))  # not on crops
    with pytest.raises(ValueError, match="distilled actor"):
        CheckedScorerAgent(net, actor=3)
    # on 4 dihedral views: the search's candidates, then the actor's 16 hypotheses of them
    four = CheckedScorerAgent(net, rng=np.random.default_rng(5), actor=actor, actor_views=4, **kw)
    a4, s4, _ = four.proposals(img, sil)
    assert a4.shape == (24, 6) and np.all(np.isinf(s4[8:]))
    np.testing.assert_array_equal(a4[:8], a0)
    with torch.no_grad():
        x = torch.from_numpy(img).float()[None, None] / 255.0
        every = actor.place_all(x, views=4)[0].numpy().reshape(16, 6)
    np.testing.assert_allclose(a4[8:], every, atol=1e-6)
    np.testing.assert_allclose(a4[8:12], a1[8:], atol=1e-6)  # view 0 is the plain pass
    with pytest.raises(ValueError, match="views must be"):
        CheckedScorerAgent(net, actor=actor, actor_views=9)
    with pytest.raises(ValueError, match="actor_views needs an actor"):
        CheckedScorerAgent(net, actor_views=4)


def test_a_shared_crop_gives_the_scorer_and_the_actor_what_their_own_crops_give():
    """The checked agent crops the image once for the scorer and the actor; each reads the
    same numbers as from a crop of its own, bit for bit, and a crop of another size is not
    read (the scorer makes its own) or refused (the actor)."""
    from agents.scorer.cem import image_tensor
    from agents.supervised import PlacementNet
    from agents.supervised.crop import canonical_crop

    torch.manual_seed(2)
    net = ScorerNet(width=8, embed=16).eval()
    actor = PlacementNet(width=8, features_dim=16, hypotheses=4, crop=True).eval()
    x = image_tensor(_square_image())
    with torch.inference_mode():
        crop = canonical_crop(x)
        own, shared = net.encode(x), net.encode(x, crop)
        for a, b in zip(own, shared, strict=True):
            assert torch.equal(a, b)
        small = canonical_crop(x, out_hw=(32, 32))  # not the scorer's 64 x 64: made again
        assert torch.equal(net.encode(x, small).fmap, own.fmap)
        ens = ScorerEnsemble([net, net], kappa=1.0)
        assert torch.equal(ens.encode(x, crop).fmap[1], own.fmap)
        for views in (1, 4):
            mine = actor.place_all(x, views=views)
            assert torch.equal(actor.place_all(x, views=views, crop=crop), mine)
        with pytest.raises(ValueError, match="crop must be canonical_crop"):
            actor.place_all(x, crop=small)


def test_the_checked_agent_crops_each_image_once(monkeypatch):
    """What the sharing is for: one canonical crop per decision, not one per network."""
    import agents.scorer.checked as checked_mod
    import agents.scorer.model as model_mod
    import agents.supervised.crop as crop_mod
    from agents.scorer.checked import CheckedScorerAgent
    from agents.supervised import PlacementNet

    torch.manual_seed(3)
    calls, real = [], crop_mod.canonical_crop

    def counted(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    for mod in (checked_mod, model_mod, crop_mod):  # where the names are looked up
        if hasattr(mod, "canonical_crop"):
            monkeypatch.setattr(mod, "canonical_crop", counted, raising=False)
    net = ScorerNet(width=8, embed=16).eval()
    actor = PlacementNet(width=8, features_dim=16, hypotheses=4, crop=True).eval()
    agent = CheckedScorerAgent(net, rng=np.random.default_rng(5), actor=actor, iterations=2,
                               population=32, candidates=8)  # fmt: skip
    img = _square_image()
    agent.proposals(img, silhouette(img))
    assert len(calls) == 1


def test_checked_agent_refines_to_a_complete_cage_of_the_perceived_outline(monkeypatch):
    """refine() from the check of jittered depth plans: the result is a complete cage of the
    perceived outline, scored as robust_success_batch scores it on the refinement's draws, at
    least the check's winner there; act() returns the action of those fingers."""
    import gymnasium as gym

    import cage_env
    from agents.frames import camera_from_info, world_to_action
    from agents.oracle import OracleAgent
    from agents.scorer.checked import CheckedScorerAgent
    from analytic import evaluate
    from analytic.frames import actions_to_world as to_world
    from analytic.robust import finger_errors, robust_success_batch

    env = gym.make(cage_env.ENV_ID, object_set="test", obs_mode="depth_m")
    obs, info = env.reset(seed=4)
    cam = camera_from_info(info)
    base = to_world(OracleAgent().act(obs, info)[None], cam, clip=True)[0]
    rng = np.random.default_rng(1)
    world = [base + rng.normal(0, 0.002, (3, 2)) for _ in range(6)]
    actions = np.stack([world_to_action(f, cam) for f in world])
    net = ScorerNet(width=8, embed=16)
    agent = CheckedScorerAgent(net, refine_rounds=3, refine_elites=3, refine_samples=16)
    chk = agent.check(actions, np.zeros(len(actions)), obs, info)
    fingers, score = agent.refine(chk)
    ev = evaluate(chk.shape, fingers)
    assert ev.valid and ev.complete
    eps = finger_errors(agent.sigma_m, 16, np.random.default_rng([0, 3]))
    on = robust_success_batch(
        chk.shape, np.stack([fingers, chk.world[chk.index]]), 1e-3, errors=eps
    )
    assert score == on[0] and on[0] >= on[1]
    # act() on the same candidates hands back the refined fingers (float32 actions: microns)
    monkeypatch.setattr(agent, "proposals", lambda *a: (actions, np.zeros(len(actions)), 0.5))
    a = agent.act(obs, info)
    assert "refined on the outline" in agent.last_decision.note
    np.testing.assert_array_equal(agent.last_decision.fingers, fingers)
    np.testing.assert_allclose(to_world(a[None], cam)[0], fingers, atol=1e-5)
    env.close()
    for bad in (
        dict(refine_rounds=-1),
        dict(refine_elites=0),
        dict(refine_samples=True),
        dict(refine_sigma_m=0.0),
        dict(refine_clearance_m=-1e-3),
        dict(refine_until="any"),
        dict(refine_rank="width"),
    ):
        with pytest.raises(ValueError, match="refine_"):
            CheckedScorerAgent(net, **bad)


def test_checked_agent_with_margin_ties_takes_the_widest_of_the_best(monkeypatch):
    """tie_break="margin": check() ranks by robust success, then by the Exp. (5) margin on the
    perceived outline (analytic.evaluate's, computed here separately), then by the score;
    refine() ends on a cage as robust as the default's and at least as wide."""
    import gymnasium as gym

    import cage_env
    from agents.frames import camera_from_info, world_to_action
    from agents.oracle import OracleAgent
    from agents.scorer.checked import CheckedScorerAgent
    from analytic import evaluate
    from analytic.frames import actions_to_world as to_world

    env = gym.make(cage_env.ENV_ID, object_set="test", obs_mode="depth_m")
    obs, info = env.reset(seed=1)
    cam = camera_from_info(info)
    base = to_world(OracleAgent().act(obs, info)[None], cam, clip=True)[0]
    centre = base.mean(axis=0)
    # the plan moved out from its centre by -0.5 to 1 mm: pairs of equal robustness, unequal width
    world = [
        base + d * (base - centre) / np.linalg.norm(base - centre, axis=1)[:, None]
        for d in (0.0, -0.0005, 0.0005, 0.001)
    ]
    actions = np.stack([world_to_action(f, cam) for f in world])
    scores = np.array([0.9, 0.1, 0.5, 0.2])
    net = ScorerNet(width=8, embed=16)
    before = dict(refine_rounds=4, refine_until="best", refine_rank="score")  # the tie-break's time
    wide = CheckedScorerAgent(net, samples=16, tie_break="margin", **before)
    plain = CheckedScorerAgent(net, samples=16, tie_break="score", **before)
    assert CheckedScorerAgent(net).tie_break == "margin"  # the default since its rule
    default = CheckedScorerAgent(net)  # the widening rule's refinement (refine_margin)
    assert (default.refine_rounds, default.refine_until, default.refine_rank) == (
        6,
        "rounds",
        "margin",
    )
    chk = wide.check(actions, scores, obs, info)
    fingers = to_world(actions, cam, clip=True)
    margin = np.array([evaluate(chk.shape, f).margin for f in fingers])
    top = np.flatnonzero(chk.robust == chk.robust.max())
    assert len(top) >= 2 and len(np.unique(margin[top])) == len(top)  # a real tie to break
    want = max(range(len(scores)), key=lambda i: (chk.robust[i], margin[i], scores[i]))
    first = max(range(len(scores)), key=lambda i: (chk.robust[i], scores[i]))
    assert chk.index == want != first  # the margin decides where the score would have
    assert plain.check(actions, scores, obs, info).index == first
    # the refinement from the same check: as good on its draws, at least as wide
    f_plain, s_plain = plain.refine(chk)
    f_wide, s_wide = wide.refine(chk)
    assert s_wide == s_plain
    assert evaluate(chk.shape, f_wide).margin >= evaluate(chk.shape, f_plain).margin
    assert evaluate(chk.shape, f_wide).complete
    # the defaults reach refine_placements: every round, survivors ranked by margin
    import analytic.robust_search as rs

    seen, real = {}, rs.refine_placements

    def spy(*args, **kwargs):
        seen.update(kwargs, eps=args[2])
        return real(*args, **kwargs)

    monkeypatch.setattr(rs, "refine_placements", spy)
    default.refine(chk)
    assert (seen["rounds"], seen["until"], seen["rank"]) == (6, "rounds", "margin")
    assert seen["eps"].shape == (32, 3, 2)  # the refinement's 32 draws
    env.close()
    with pytest.raises(ValueError, match="tie_break"):
        CheckedScorerAgent(net, tie_break="wide")


def test_checked_agent_falls_back_to_the_search_when_the_check_cannot_choose(monkeypatch):
    """act()'s two fallbacks: no outline to check on, and no candidate that cages it."""
    import gymnasium as gym

    import cage_env
    from agents.frames import observation_uint8
    from agents.scorer.checked import CheckedScorerAgent, NoOutlineError

    env = gym.make(cage_env.ENV_ID, object_set="test", obs_mode="depth_m")
    obs, info = env.reset(seed=2)
    env.close()
    kw = dict(iterations=2, population=32, candidates=8, samples=4, refine_rounds=2)
    torch.manual_seed(0)
    net = ScorerNet(width=8, embed=16)
    agent = CheckedScorerAgent(net, rng=np.random.default_rng(0), **kw)
    real = agent.check

    def no_outline(*args):
        raise NoOutlineError("none")

    def no_cage(*args):
        chk = real(*args)
        return chk._replace(robust=np.zeros_like(chk.robust))

    for fake, note in ((no_outline, "outline check skipped"), (no_cage, "no candidate cages")):
        monkeypatch.setattr(agent, "check", fake)
        agent.rng = np.random.default_rng(0)
        a = agent.act(obs, info)
        assert note in agent.last_decision.note
        fresh = CheckedScorerAgent(net, rng=np.random.default_rng(0), **kw)
        img = observation_uint8(obs, info, info["height_range_m"])
        np.testing.assert_array_equal(a, fresh.proposals(img, silhouette(img))[0][0])


def test_checked_agent_hands_a_weak_choice_to_the_planner(monkeypatch):
    """fallback_below: a refined score below it, or no candidate that cages the perceived
    outline, gives the depth oracle's plan on the perceived outline (counted in fallbacks);
    a score at the threshold keeps the refined fingers. OracleAgent.act is segment, then
    plan_outline."""
    import gymnasium as gym

    import cage_env
    from agents.frames import camera_from_info, world_to_action
    from agents.oracle import OracleAgent
    from agents.scorer.checked import CheckedScorerAgent

    env = gym.make(cage_env.ENV_ID, object_set="test", obs_mode="depth_m")
    obs, info = env.reset(seed=4)
    env.close()
    oracle = OracleAgent()
    planned, decision = oracle.plan_outline(oracle.segment(obs, info).boundary, info)
    np.testing.assert_array_equal(oracle.act(obs, info), planned)
    assert decision.fingers is not None  # a cage was found, so the test below can tell
    net = ScorerNet(width=8, embed=16)
    agent = CheckedScorerAgent(
        net,
        rng=np.random.default_rng(0),
        iterations=2,
        population=32,
        candidates=8,
        samples=4,
        fallback_below=0.9,
    )
    cands = np.stack([planned, planned])  # a cage of the perceived outline: the check passes
    monkeypatch.setattr(agent, "proposals", lambda *a: (cands, np.zeros(2), 0.5))
    moved = decision.fingers + np.array([0.001, 0.0])  # (3, 2) metres, not the planner's
    monkeypatch.setattr(agent, "refine", lambda chk: (moved, 0.5))
    np.testing.assert_array_equal(agent.act(obs, info), planned)
    assert agent.fallbacks == 1 and "below 0.9: the planner's fallback" in agent.last_decision.note
    assert agent.last_score == 0.5
    monkeypatch.setattr(agent, "refine", lambda chk: (moved, 0.9))  # at the threshold: kept
    a = agent.act(obs, info)
    assert agent.fallbacks == 1 and "fallback" not in agent.last_decision.note
    np.testing.assert_allclose(a, world_to_action(moved, camera_from_info(info)), atol=1e-6)
    real = agent.check
    monkeypatch.setattr(agent, "check", lambda *a: real(*a)._replace(robust=np.zeros(len(cands))))
    monkeypatch.setattr(agent, "repair", lambda chk: chk)  # nothing cages, even pushed
    np.testing.assert_array_equal(agent.act(obs, info), planned)
    assert agent.fallbacks == 2 and agent.last_decision.note.startswith("no candidate cages")
    assert agent.planner_wins == 2  # the plain hand-over takes every plan it asks for
    assert agent.last_score == 0.0
    for bad in (0.0, 1.5, -0.1, True, float("nan"), "0.5", -math.inf):
        with pytest.raises(ValueError, match="fallback_below"):
            CheckedScorerAgent(net, fallback_below=bad)
    # math.inf: every decision that has an outline goes to the planner, a perfect score too
    with pytest.raises(ValueError, match="math.inf needs fallback_competes"):
        CheckedScorerAgent(net, fallback_below=math.inf)
    every = CheckedScorerAgent(
        net, rng=np.random.default_rng(0), iterations=2, population=32, candidates=8,
        samples=4, fallback_below=math.inf, fallback_competes=True,
    )  # fmt: skip
    monkeypatch.setattr(every, "proposals", lambda *a: (cands, np.zeros(2), 0.5))
    monkeypatch.setattr(every, "refine", lambda chk: (moved, 1.0))
    monkeypatch.setattr(every, "compete_scores", lambda *a: (1.0, 1.0))  # a tie: the plan
    np.testing.assert_array_equal(every.act(obs, info), planned)
    assert every.fallbacks == 1 and every.planner_wins == 1 and every.last_score == 1.0
    assert "the planner asked on every decision: the planner's fallback" in every.last_decision.note


def test_competing_fallback_takes_the_plan_unless_the_learned_choice_scores_higher(monkeypatch):
    """fallback_competes: at a fallback the learned action and the planner's plan are scored
    on the competing fallback's common draws on the perceived outline (compete_scores, checked here
    against robust_success_batch on the same draws), and the plan is taken unless the
    learned action scores strictly higher; planner_wins counts the plans taken."""
    import gymnasium as gym

    import cage_env
    from agents.frames import camera_from_info, world_to_action
    from agents.oracle import OracleAgent
    from agents.scorer.checked import CheckedScorerAgent
    from analytic.frames import actions_to_world
    from analytic.robust import robust_success_batch

    env = gym.make(cage_env.ENV_ID, object_set="test", obs_mode="depth_m")
    obs, info = env.reset(seed=4)
    env.close()
    oracle = OracleAgent()
    seg = oracle.segment(obs, info)
    planned, decision = oracle.plan_outline(seg.boundary, info)
    assert decision.fingers is not None
    net = ScorerNet(width=8, embed=16)
    kw = dict(iterations=2, population=32, candidates=8, samples=4, fallback_below=0.9)
    agent = CheckedScorerAgent(net, rng=np.random.default_rng(0), fallback_competes=True, **kw)
    cands = np.stack([planned, planned])
    monkeypatch.setattr(agent, "proposals", lambda *a: (cands, np.zeros(2), 0.5))
    far = decision.fingers + np.array([0.3, 0.0])  # (3, 2) metres: cages nothing
    monkeypatch.setattr(agent, "refine", lambda chk: (far, 0.5))
    np.testing.assert_array_equal(agent.act(obs, info), planned)
    assert (agent.fallbacks, agent.planner_wins) == (1, 1)
    assert "the planner's fallback" in agent.last_decision.note
    _, shape = agent._perception.perceived_shape(obs, info)
    learned = np.clip(world_to_action(far, camera_from_info(info)), -1.0, 1.0)
    mine, theirs = agent.compete_scores(shape, learned, planned, info)
    # by hand: the executed fingers, 0.3 m from the object, cage under no draw; the plan is
    # a robust cage of the perceived outline
    assert mine == 0.0 and theirs > 0.5
    world = actions_to_world(np.stack([learned, planned]), camera_from_info(info), clip=True)
    np.testing.assert_allclose(world[1], decision.fingers, atol=1e-4)  # the plan as executed
    assert agent._compete_eps.shape == (agent.compete_samples, 3, 2)
    ref = robust_success_batch(shape, world, 0.002, errors=agent._compete_eps)
    assert theirs == ref[1]
    # the learned choice scores higher: it is kept, and the fallback is still counted; the
    # real scores are asked of exactly the action that is returned
    seen = []
    real_scores = agent.compete_scores

    def recording(shape, mine, plan, info):
        seen.append((np.array(mine), np.array(plan)))
        return real_scores(shape, mine, plan, info)

    monkeypatch.setattr(agent, "compete_scores", recording)
    planner = agent._perception
    far_plan = np.clip(world_to_action(far, camera_from_info(info)), -1.0, 1.0)
    monkeypatch.setattr(planner, "plan_outline", lambda b, i: (far_plan, decision))
    near = decision.fingers + np.array([0.0005, 0.0])
    monkeypatch.setattr(agent, "refine", lambda chk: (near, 0.5))
    a = agent.act(obs, info)
    np.testing.assert_allclose(a, world_to_action(near, camera_from_info(info)), atol=1e-6)
    np.testing.assert_array_equal(seen[-1][0], a)
    np.testing.assert_array_equal(seen[-1][1], far_plan)
    assert (agent.fallbacks, agent.planner_wins) == (2, 1)
    assert "kept over the planner's plan" in agent.last_decision.note
    np.testing.assert_allclose(agent.last_decision.fingers, near)
    monkeypatch.setattr(agent, "compete_scores", lambda *a: (0.6, 0.6))  # a tie: the plan
    np.testing.assert_array_equal(agent.act(obs, info), far_plan)
    assert (agent.fallbacks, agent.planner_wins) == (3, 2)
    # no candidate cages the perceived outline: the scorer's best competes with the plan
    monkeypatch.setattr(agent, "compete_scores", recording)
    real_check = agent.check
    monkeypatch.setattr(agent, "check", lambda *a: real_check(*a)._replace(robust=np.zeros(2)))
    monkeypatch.setattr(agent, "repair", lambda chk: chk)
    monkeypatch.setattr(planner, "plan_outline", lambda b, i: (far_plan, decision))
    np.testing.assert_array_equal(agent.act(obs, info), cands[0])  # it scores, the plan not
    np.testing.assert_array_equal(seen[-1][0], cands[0])
    assert (agent.fallbacks, agent.planner_wins) == (4, 2)
    assert agent.last_decision.note.startswith("no candidate cages")
    with pytest.raises(ValueError, match="finite \\(6,\\) actions"):
        agent.compete_scores(shape, np.zeros(5), planned, info)
    plain = CheckedScorerAgent(net, rng=np.random.default_rng(0), **kw)
    assert plain.fallback_competes is False
    with pytest.raises(ValueError, match="needs fallback_below"):
        CheckedScorerAgent(net, fallback_competes=True)
    with pytest.raises(ValueError, match="fallback_competes must be True or False"):
        CheckedScorerAgent(net, fallback_below=0.8, fallback_competes=1)


def _tradeoff_of(wrapped, recs, t, **kw):
    """experiments.fallback_tradeoff.tradeoff of the learned and oracle records ``recs``."""
    from experiments.fallback_tradeoff import tradeoff

    learned, oracle = recs["learned"], recs["oracle"]
    return tradeoff(
        wrapped.scores,
        [r.success for r in learned],
        [r.success for r in oracle],
        np.array([r.latency_s for r in learned]),
        np.array([r.latency_s for r in oracle]),
        [t],
        **kw,
    )


def test_compete_samples_choose_the_comparison_draws_only():
    """compete_samples: None makes the competing fallback compare on the refinement's own
    draws (the same array); a count, on that many draws of the same stream (the
    refinement's 32 are the first 32 of 64), at the refinement's sigma; the refinement
    keeps its own. The defaults: 32 to refine, 64 to compare. Bad values raise a ValueError
    naming the keyword."""
    from agents.scorer.checked import COMPETE_SAMPLES, REFINE_SAMPLES, CheckedScorerAgent

    net = ScorerNet(width=4, embed=8)
    plain = CheckedScorerAgent(
        net, rng=np.random.default_rng(0), refine_samples=32, compete_samples=None
    )
    assert plain._compete_eps is plain._refine_eps and plain.compete_samples == 32
    apart = CheckedScorerAgent(net, rng=np.random.default_rng(0))
    assert (REFINE_SAMPLES, COMPETE_SAMPLES) == (32, 64)
    assert (apart.refine_samples, apart.compete_samples) == (32, 64)
    assert apart._refine_eps.shape == (32, 3, 2) and apart._compete_eps.shape == (64, 3, 2)
    np.testing.assert_array_equal(apart._compete_eps[:32], apart._refine_eps)
    np.testing.assert_array_equal(apart._refine_eps, plain._refine_eps)
    wide = CheckedScorerAgent(net, rng=np.random.default_rng(0), refine_samples=64)
    np.testing.assert_array_equal(apart._compete_eps, wide._refine_eps)
    for bad in (0, 2.5, True, "64"):
        with pytest.raises(ValueError, match="compete_samples"):
            CheckedScorerAgent(net, rng=np.random.default_rng(0), compete_samples=bad)


def test_fresh_compete_draws_share_no_draw_with_the_refinement_the_check_or_the_planner():
    """compete_draws="fresh": the comparison's draws share no draw with the refinement's, the
    check's or any of the depth oracle's planner's streams (``default_rng([0, k])``, k = 1-5,
    at its 2 mm), at the same count and sigma; the refinement's draws stay as they are.
    "shared", the default, is the refinement's stream, and at 2 mm the planner's search
    stream too; the tuple (0, 4) of the first rule's run is the planner's final choice's."""
    from agents.oracle import DEPTH_SIGMA_M
    from agents.scorer.checked import (
        COMPETE_DRAWS_DEFAULT,
        COMPETE_FRESH_STREAM,
        CheckedScorerAgent,
    )
    from analytic.robust import finger_errors

    net = ScorerNet(width=4, embed=8)
    shared = CheckedScorerAgent(net, rng=np.random.default_rng(0))
    fresh = CheckedScorerAgent(net, rng=np.random.default_rng(0), compete_draws="fresh")
    assert COMPETE_DRAWS_DEFAULT == shared.compete_draws == "shared"
    assert COMPETE_FRESH_STREAM == (0, 6) and shared.compete_sigma_m == DEPTH_SIGMA_M
    assert fresh._compete_eps.shape == shared._compete_eps.shape == (64, 3, 2)
    np.testing.assert_array_equal(fresh._refine_eps, shared._refine_eps)
    planner = [finger_errors(DEPTH_SIGMA_M, 256, np.random.default_rng([0, k])) for k in range(6)]
    check = finger_errors(shared.sigma_m, shared.samples, 0)
    used = np.concatenate([fresh._refine_eps, shared._compete_eps, check, *planner])
    assert not {tuple(e.ravel()) for e in used} & {tuple(e.ravel()) for e in fresh._compete_eps}
    np.testing.assert_array_equal(shared._compete_eps, planner[3][:64])  # the planner's search
    first = CheckedScorerAgent(net, compete_draws=(0, 4))
    np.testing.assert_array_equal(first._compete_eps, planner[4][:64])  # its final choice
    # the same sigma: 384 normal numbers at 2 mm have a standard deviation near 2 mm
    assert abs(fresh._compete_eps.std() - fresh.compete_sigma_m) < 0.2e-3
    for bad in ("new", [0, 6], (0, -1), ()):
        with pytest.raises(ValueError, match="compete_draws must be"):
            CheckedScorerAgent(net, compete_draws=bad)


def test_compete_sigma_and_lead(monkeypatch):
    """compete_sigma_m draws the comparison's errors at its own sigma (the same normal stream,
    scaled); compete_lead keeps the learned choice only when it beats the plan by more than
    the lead (by hand: 0.9 against 0.85 wins at lead 0 and 0.04, loses at 0.05 and 0.1).
    Bad values raise a ValueError naming the keyword."""
    from agents.base import Decision
    from agents.scorer.checked import CheckedScorerAgent, CheckResult
    from analytic import ConvexShape

    net = ScorerNet(width=4, embed=8)
    base = CheckedScorerAgent(net, rng=np.random.default_rng(0))
    wide = CheckedScorerAgent(net, rng=np.random.default_rng(0), compete_sigma_m=0.003)
    np.testing.assert_allclose(wide._compete_eps, 1.5 * base._compete_eps, rtol=1e-12)
    np.testing.assert_array_equal(wide._refine_eps, base._refine_eps)
    tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]], finger_radius=0.005)
    chk = CheckResult(0, np.ones(1), np.zeros((1, 3, 2)), tri.vertices, tri)
    learned, planned = np.full(6, 0.1, np.float32), np.full(6, -0.1, np.float32)
    for lead, kept in ((0.0, True), (0.04, True), (0.05, False), (0.1, False)):
        agent = CheckedScorerAgent(
            net,
            rng=np.random.default_rng(0),
            fallback_below=0.8,
            fallback_competes=True,
            compete_lead=lead,
        )
        monkeypatch.setattr(agent, "compete_scores", lambda *a: (0.9, 0.85))
        monkeypatch.setattr(
            agent._perception, "plan_outline", lambda b, i: (planned, Decision(note="plan"))
        )
        got = agent._fall_back(chk, {}, "weak", learned)
        np.testing.assert_array_equal(got, learned if kept else planned)
        assert agent.planner_wins == (0 if kept else 1)
    for key, bad in (
        ("compete_sigma_m", 0.0),
        ("compete_sigma_m", math.nan),
        ("compete_lead", 1.0),
    ):
        with pytest.raises(ValueError, match=key):
            CheckedScorerAgent(net, rng=np.random.default_rng(0), **{key: bad})
    with pytest.raises(ValueError, match="compete_lead"):
        CheckedScorerAgent(net, rng=np.random.default_rng(0), compete_lead=-0.1)


def test_fallback_tradeoff_reproduces_the_hybrid_episode_for_episode():
    """experiments.fallback_tradeoff's row at a threshold equals running the hybrid
    (CheckedScorerAgent(fallback_below=t)) on the same episodes: same successes, same share
    of planner decisions. The agent's search draws before the fallback is decided, so the
    hybrid's kept decisions are the learned agent's."""
    from agents.oracle import OracleAgent
    from agents.scorer.checked import CheckedScorerAgent
    from experiments.compare import run_comparison
    from experiments.fallback_tradeoff import _Scored, tradeoff

    net = ScorerNet(width=8, embed=16)
    kw = dict(iterations=2, population=32, candidates=8, samples=4, refine_rounds=2)
    kw.update(refine_samples=8)
    wrapped = _Scored(CheckedScorerAgent(net, rng=np.random.default_rng(5), **kw))
    t = 1.0
    hybrid = CheckedScorerAgent(net, rng=np.random.default_rng(5), fallback_below=t, **kw)
    hybrid.name = "hybrid"
    recs, _ = run_comparison(
        {"learned": wrapped, "oracle": OracleAgent(), "hybrid": hybrid},
        episodes=4,
        seed=3,
        progress=False,
    )
    rows = _tradeoff_of(wrapped, recs, t)
    row = next(r for r in rows if r.threshold == t)
    assert row.fell_back == hybrid.fallbacks / 4 and hybrid.fallbacks > 0
    assert row.success == np.mean([r.success for r in recs["hybrid"]])
    kept = np.array(wrapped.scores) >= t
    np.testing.assert_array_equal(
        np.stack([r.action for r in recs["hybrid"]])[kept],
        np.stack([r.action for r in recs["learned"]])[kept],
    )
    fell = ~kept
    np.testing.assert_array_equal(
        np.stack([r.action for r in recs["hybrid"]])[fell],
        np.stack([r.action for r in recs["oracle"]])[fell],
    )
    with pytest.raises(ValueError, match="equal non-empty"):
        tradeoff([0.5], [True, False], [True], [0.1], [0.1], [0.5])
    with pytest.raises(ValueError, match="learned_wins"):
        tradeoff([0.5], [True], [True], [0.1], [0.1], [0.5], learned_wins=[1])


def test_fallback_tradeoff_reproduces_the_competing_hybrid_episode_for_episode():
    """The competing table of experiments.fallback_tradeoff at a threshold equals running
    CheckedScorerAgent(fallback_below=t, fallback_competes=True) on the same episodes: the
    same actions, successes and count of plans taken. The committed seed-0 scorer and actor,
    with the paper's planner (its contact cages score low under 2 mm draws) in the hybrid and
    as the oracle alike, so that the learned choice wins some of the competitions and loses
    others."""
    from agents.oracle import DEPTH_PAPER, OracleAgent
    from agents.scorer.checked import CheckedScorerAgent
    from experiments.compare import run_comparison
    from experiments.fallback_tradeoff import _Scored

    models = Path(__file__).resolve().parents[1] / "models"
    net = models / "scorer" / "seed0.pt"
    kw = dict(iterations=2, population=64, candidates=8, samples=8, refine_rounds=2)
    kw.update(refine_samples=16, actor=models / "actor" / "seed0.pt")
    wrapped = _Scored(CheckedScorerAgent(net, rng=np.random.default_rng(5), **kw))
    t = 1.0
    hybrid = CheckedScorerAgent(
        net, rng=np.random.default_rng(5), fallback_below=t, fallback_competes=True, **kw
    )
    hybrid.name = "hybrid"
    hybrid._perception = OracleAgent(**DEPTH_PAPER)
    recs, _ = run_comparison(
        {"learned": wrapped, "oracle": OracleAgent(**DEPTH_PAPER), "hybrid": hybrid},
        episodes=6,
        seed=3,
        progress=False,
    )
    learned = [r.action for r in recs["learned"]]
    wins = wrapped.learned_wins(learned, [r.action for r in recs["oracle"]])
    rows = _tradeoff_of(wrapped, recs, t, learned_wins=wins)
    row = next(r for r in rows if r.threshold == t)
    assert hybrid.fallbacks > 0
    assert row.fell_back == hybrid.planner_wins / 6
    # both branches ran: some asked decision kept the learned action, some took the plan
    asked = np.array(wrapped.scores) < t
    assert wins[asked].any() and not wins[asked].all()
    assert row.success == np.mean([r.success for r in recs["hybrid"]])
    took = (np.array(wrapped.scores) < t) & ~wins
    expect = np.where(took[:, None], np.stack([r.action for r in recs["oracle"]]), learned)
    np.testing.assert_array_equal(np.stack([r.action for r in recs["hybrid"]]), expect)


@pytest.mark.parametrize("object_set", ["edge", "beyond"])
def test_edge_and_beyond_validation_run_on_their_objects(object_set):
    from agents.baselines import RandomAgent
    from agents.scorer.train import Validation
    from cage_env.objects import family_range

    with pytest.raises(ValueError, match="object_set must be one of"):
        Validation(2, "test")  # the test set is never a validation set
    v = Validation(3, object_set)
    recs = v.records(RandomAgent(np.random.default_rng(0)))
    assert len(recs) == 3
    env = v.env.unwrapped
    assert env.object_set == object_set
    param = {"ellipse": "aspect", "egg": "width_ratio", "polygon": "n_sides"}
    for seed in v.seeds[:3]:  # every episode's object lies in its family's range of the set
        env.reset(seed=seed)
        obj = env._obj
        if obj.family in param:
            lo, hi = family_range(obj.family, object_set)
            assert lo <= dict(obj.params)[param[obj.family]] <= hi


@pytest.mark.parametrize("choice", ["scorer", "both"])
def test_scorer_chosen_actor_takes_the_hypothesis_the_scorer_ranks_first(choice):
    """The agent's action is the actor's hypothesis (``place_all``, the actor's own path) whose
    score is largest, the score computed here by the scorer's plain forward on the whole image
    (its own crop) and, for "both", plus the actor's log-softmax; on env observations of
    several objects. Bad observations and actors without hypotheses are refused."""
    import gymnasium as gym

    import cage_env
    from agents.scorer.chosen import ScorerChosenActorAgent
    from agents.supervised import PlacementNet
    from agents.supervised.crop import canonical_crop

    torch.manual_seed(1)
    actor = PlacementNet(width=4, features_dim=8, hypotheses=4, crop=True, refine=2).eval()
    scorer = ScorerNet(width=4, embed=8).eval()
    agent = ScorerChosenActorAgent(actor, scorer, choice=choice)
    env = gym.make(cage_env.ENV_ID, object_set="train")
    for seed in range(6):
        obs, info = env.reset(seed=seed)
        x = torch.from_numpy(np.ascontiguousarray(obs[..., 0])).float()[None, None] / 255.0
        with torch.no_grad():
            hyp = actor.place_all(x)  # (1, K, 3, 2)
            ref = scorer(x, hyp)[0, :, 0]
            if choice == "both":
                crops, _, s = canonical_crop(x)
                own = actor.forward_all(crops, s)[1][0]
                ref = torch.nn.functional.logsigmoid(ref) + torch.log_softmax(own, 0)
        want = int(ref.argmax())
        got = agent.act(obs, info)
        np.testing.assert_allclose(got, hyp[0, want].reshape(6).numpy(), atol=1e-5)
    env.close()
    with pytest.raises(ValueError, match="uint8 height observation"):
        agent.act(np.zeros((64, 64, 1), np.float32), {})
    with pytest.raises(ValueError, match="2 or more hypotheses"):
        ScorerChosenActorAgent(PlacementNet(width=4, features_dim=8, crop=True), scorer)


def test_compare_runs_the_actor_on_one_view_and_its_views_row_on_actor_views(tmp_path):
    """compare's actor row is the one-pass actor (1 view); the views row, named after
    ACTOR_VIEWS, runs the same file on ACTOR_VIEWS dihedral views."""
    from agents.scorer.actor import ACTOR_VIEWS
    from agents.supervised import PlacementNet
    from agents.supervised.policy import save_placement_net
    from experiments.compare import learned_agents

    save_placement_net(
        PlacementNet(width=4, features_dim=8, hypotheses=3, crop=True),
        tmp_path / "actor" / "seed0.pt",
    )
    found = learned_agents(tmp_path)
    assert found["distilled actor"].views == 1
    views = found[f"distilled actor, {ACTOR_VIEWS} dihedral views"]
    assert views.views == ACTOR_VIEWS and views.net is not found["distilled actor"].net


def test_wide_recipes_differ_from_the_train_recipes_only_in_their_data():
    """Each ``*_wide.yml`` is its train recipe on other images: the same keys and values but
    the label file (and the scorer's object set), so a wide model's training is the train
    model's recipe, as the yaml comments say."""
    from dataclasses import asdict

    from agents.scorer.actor import ActorRecipe
    from agents.scorer.choice import ChooserRecipe
    from agents.scorer.train import HYPERPARAMS, ScorerRecipe, load_recipe

    for stem, cls, data in (
        ("scorer", ScorerRecipe, {"labels", "object_set"}),
        ("actor", ActorRecipe, {"labels"}),
        ("chooser", ChooserRecipe, {"labels"}),
    ):
        base = asdict(load_recipe(HYPERPARAMS / f"{stem}.yml", cls))
        wide = asdict(load_recipe(HYPERPARAMS / f"{stem}_wide.yml", cls))
        assert {k for k in base if base[k] != wide[k]} == data, stem


def test_compare_runs_the_chooser_row_on_one_view_of_the_chooser_file(tmp_path):
    """The exact chooser's row loads ``chooser/seed<k>.pt`` (an actor with its chooser) on
    one view, as the actor's row does, and only where the file is."""
    from agents.scorer.choice import with_chooser
    from agents.supervised import PlacementNet
    from agents.supervised.policy import save_placement_net
    from experiments.compare import learned_agents

    actor = PlacementNet(width=4, features_dim=8, hypotheses=3, crop=True)
    save_placement_net(actor, tmp_path / "actor" / "seed0.pt")
    assert "distilled actor + exact chooser" not in learned_agents(tmp_path)
    save_placement_net(with_chooser(actor, 2), tmp_path / "chooser" / "seed1.pt")
    found = learned_agents(tmp_path)
    row = found["distilled actor + exact chooser (seed 1)"]
    assert row.views == 1 and row.net.config["choose"] == 2
    assert found["distilled actor"].net.config.get("choose", 0) == 0
    # a chooser of another actor than the same seed's is refused
    save_placement_net(with_chooser(actor, 2), tmp_path / "chooser" / "seed0.pt")
    assert "distilled actor + exact chooser" in learned_agents(tmp_path)
    other = PlacementNet(width=4, features_dim=8, hypotheses=3, crop=True)
    save_placement_net(with_chooser(other, 2), tmp_path / "chooser" / "seed0.pt")
    with pytest.raises(ValueError, match="was not trained for"):
        learned_agents(tmp_path)


def test_cleared_actor_moves_only_the_fingers_too_close_to_the_perceived_outline():
    """One finger at the perceived outline's centroid (inside), two well clear: after the
    clearance the first is at least ``clearance_m`` from the perceived outline (shapely's
    distance, independent of push_clear's edge tables) and the other two have not moved."""
    import gymnasium as gym
    from shapely.geometry import Point, Polygon

    import cage_env
    from agents.base import FALLBACK_ACTION, Agent
    from agents.frames import camera_from_info, world_to_action
    from agents.oracle import OracleAgent
    from agents.scorer.cleared import ClearedActorAgent
    from agents.supervised import PlacementNet
    from analytic.frames import actions_to_world

    env = gym.make(cage_env.ENV_ID, object_set="test", obs_mode="depth_m")
    obs, info = env.reset(seed=4)
    outline = OracleAgent().perceive(obs, info)  # (n, 2) world, metres
    poly, cam = Polygon(outline), camera_from_info(info)
    radius = info["finger_radius_m"]
    centre = np.asarray(poly.centroid.coords[0])
    far = np.linalg.norm(outline - centre, axis=1).max() + radius + 0.008  # clear by 8 mm
    world = np.stack([centre, centre + [far, 0.0], centre + [0.0, far]])  # (3, 2) metres
    fixed = world_to_action(world, cam)

    class Fixed(Agent):  # the actor's output, placed by hand
        def act(self, observation, info):
            return fixed.copy()

    net = PlacementNet(width=4, features_dim=8, hypotheses=2, crop=True)
    for c in (0.0005, 0.002):
        agent = ClearedActorAgent(net, clearance_m=c)
        agent.actor = Fixed()
        out = actions_to_world(agent.act(obs, info)[None], cam, clip=True)[0]
        gap = poly.distance(Point(out[0])) - radius  # the first finger's clearance, metres
        assert gap >= c - 1e-6 and gap < c + 0.01  # clear, and not thrown far
        np.testing.assert_allclose(out[1:], world[1:], atol=1e-6)  # already clear: unmoved
        assert agent.last_decision.note.startswith("1 finger(s) pushed")
    empty = np.full_like(obs, float(np.max(obs)))  # nothing above the table
    np.testing.assert_array_equal(agent.act(empty, info), FALLBACK_ACTION)
    env.close()
    with pytest.raises(ValueError, match="clearance_m"):
        ClearedActorAgent(net, clearance_m=float("nan"))


# ----------------------------------------------------------------------------- finger refiner
def test_refiner_patch_reads_the_pixels_round_the_finger_by_indexing():
    """A finger at the centre of pixel (row 3, column 5) of an 8 x 8 image whose pixels hold
    their own index: its radius-1 patch is that pixel's 3 x 3 neighbourhood, x offsets -1..1
    within a row, rows from one pixel below (row 4) to one above (row 2)."""
    from agents.supervised.model import FingerRefiner

    ref = FingerRefiner(radius=1, image_hw=(8, 8))
    img = torch.arange(64.0).view(1, 1, 8, 8)
    finger = torch.tensor([[[(5 + 0.5) * 2 / 8 - 1, 1 - (3 + 0.5) * 2 / 8]]])  # (1, 1, 2)
    patch = ref.patch(img, finger)[0, 0]
    expected = [8 * (3 - dy) + (5 + dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1)]
    assert patch.tolist() == [float(v) for v in expected]


@settings(max_examples=15, deadline=None)
@given(st.integers(1, 5), st.integers(1, 4), st.integers(0, 2**16))
def test_refiner_relabels_with_the_fingers_and_moves_at_most_its_radius(k, radius, seed):
    """Two images with different scales: relabelling the fingers relabels the moves, each
    image's moves are those it gets alone (the scale is per image), and no move exceeds the
    radius."""
    from agents.supervised.model import PERMUTATIONS, FingerRefiner

    torch.manual_seed(seed)
    ref = FingerRefiner(radius=radius)
    torch.nn.init.normal_(ref.out.weight, std=0.3)  # trained-looking, far from the identity
    with torch.no_grad():
        ref.mlp[0].weight[:, -1:].normal_(std=3.0)  # and the scale matters
    crops = torch.from_numpy(np.stack([_square_image(20, 44, 200), _square_image(26, 38, 90)]))
    crops = crops.float()[:, None] / 255
    f = torch.from_numpy(np.random.default_rng(seed).uniform(-0.9, 0.9, (2, 4, 3, 2))).float()
    scale = torch.tensor([0.4, 0.7])
    with torch.no_grad():
        moved = ref(crops, f, scale)
        relabelled = ref(crops, f[:, :, PERMUTATIONS[k]], scale)
        alone = ref(crops[1:], f[1:], scale[1:])
        other_scale = ref(crops[1:], f[1:], scale[:1])
    assert torch.allclose(relabelled, moved[:, :, PERMUTATIONS[k]], atol=1e-6)
    assert torch.allclose(alone, moved[1:], atol=1e-6)
    assert not torch.allclose(other_scale, moved[1:], atol=1e-6)
    step = radius * 2 / 64
    assert float((moved - f).abs().max()) <= step + 1e-6
    assert float((moved - f).abs().max()) > 0  # it does move


def test_refiner_learns_to_push_fingers_off_a_half_plane_object():
    """Hand-made task: the object fills one side of a random vertical or horizontal edge
    (either side), and fingers start within 2 pixels of it. Asked only to clear the edge by
    one pixel (the actor's clearance penalty, in one line), the refiner learns it from the
    patch: untrained, about 70% of the fingers fall short by more than a tenth of a pixel;
    trained, almost none."""
    from agents.supervised.model import FingerRefiner

    torch.manual_seed(0)
    gen = np.random.default_rng(0)
    px = 2 / 64
    xs = (torch.arange(64) + 0.5) * px - 1

    def batch(n):
        edge = torch.from_numpy(gen.uniform(-0.5, 0.5, n)).float()
        axis = torch.from_numpy(gen.integers(0, 2, n))  # 0: x edge, 1: y edge
        side = torch.from_numpy(gen.choice([-1.0, 1.0], n)).float()  # object where side*(u-edge)<0
        gx, gy = xs.view(1, 1, 64), xs.flip(0).view(1, 64, 1)  # x right, y up
        u = torch.where(axis.view(n, 1, 1) == 0, gx, gy)
        crops = ((side.view(n, 1, 1) * (u - edge.view(n, 1, 1))) < 0).float()[:, None] * 0.5
        off = torch.from_numpy(gen.uniform(-2 * px, 2 * px, n)).float()
        along = torch.from_numpy(gen.uniform(-0.5, 0.5, n)).float()
        pos = edge + side * off  # off > 0: outside
        f = torch.where(
            (axis == 0)[:, None], torch.stack([pos, along], 1), torch.stack([along, pos], 1)
        )
        return crops, f[:, None], edge, axis, side

    def short(f, edge, axis, side):  # how far each finger falls short of clearing by 1 px
        u = torch.where(axis == 0, f[:, 0, 0], f[:, 0, 1])
        return torch.relu(px - side * (u - edge))

    ref = FingerRefiner(radius=3)
    opt = torch.optim.Adam(ref.parameters(), lr=3e-3)
    crops, f, *geo = batch(400)
    before = float((short(f, *geo) > 0.1 * px).float().mean())
    for _ in range(300):
        c, g, *gg = batch(64)
        loss = (short(ref(c, g, torch.full((64,), 0.5)), *gg) ** 2).mean() * 1e3
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():
        after = float(
            (short(ref(crops, f, torch.full((400,), 0.5)), *geo) > 0.1 * px).float().mean()
        )
    assert 0.3 < before < 0.8 and after < 0.05, (before, after)


def test_the_refiner_loss_leaves_the_coarse_heads_gradient_as_it_was():
    """:func:`agents.scorer.actor._placement_loss` on a refining net: the trunk's and head's
    gradients equal those of the coarse loss alone (the refined fingers take the coarse ones
    with their gradient stopped), the refiner gets a gradient, and the hypotheses returned
    are the refined ones."""
    from agents.scorer.actor import _fit_loss, _placement_loss
    from agents.supervised import PlacementNet

    torch.manual_seed(0)
    net = PlacementNet(width=4, features_dim=8, hypotheses=2, crop=True, refine=2)
    torch.nn.init.normal_(net.refiner.out.weight, std=1.0)
    crops = torch.from_numpy(np.stack([_square_image(20, 44, 200)] * 2)).float()[:, None] / 255
    scale = torch.tensor([0.4, 0.6])
    g = torch.Generator().manual_seed(1)
    fit = dict(
        target=torch.rand(2, 3, 3, 2, generator=g) * 2 - 1,
        weights=torch.full((2, 3), 1 / 3),
        relax=0.05,
        clear_weight=10.0,
        normals=torch.nn.functional.normalize(torch.randn(2, 4, 2, generator=g), dim=-1),
        offsets=torch.full((2, 4), 0.2),
        need=torch.full((2,), 0.05),
    )
    coarse_params = list(net.trunk.parameters()) + list(net.head.parameters())
    loss, hyp, _ = _placement_loss(net, crops, scale, fit)
    full = torch.autograd.grad(loss, coarse_params + list(net.refiner.parameters()))
    alone = torch.autograd.grad(_fit_loss(net.coarse(crops)[0], **fit), coarse_params)
    for a, b in zip(full[: len(coarse_params)], alone, strict=True):
        assert torch.allclose(a, b, atol=1e-6)
    assert any(float(x.abs().max()) > 0 for x in full[len(coarse_params) :])
    assert torch.allclose(hyp, net.forward_all(crops, scale)[0])


def test_refining_placement_net_round_trips_and_refuses_bad_settings(tmp_path):
    from agents.supervised import PlacementNet
    from agents.supervised.policy import load_placement_net, save_placement_net

    torch.manual_seed(0)
    net = PlacementNet(width=4, features_dim=8, hypotheses=2, crop=True, refine=2).eval()
    torch.nn.init.normal_(net.refiner.out.weight, std=1.0)
    img = torch.from_numpy(_square_image()).float()[None, None] / 255
    crops = torch.zeros(1, 1, 64, 64)
    with pytest.raises(ValueError, match="scale"):
        net.forward_all(crops)
    with torch.no_grad():
        coarse = net.coarse(crops)[0]
        assert not torch.allclose(net.forward_all(crops, torch.ones(1))[0], coarse)
        save_placement_net(net, tmp_path / "a.pt")
        back = load_placement_net(tmp_path / "a.pt")
        assert back.config["refine"] == 2
        assert torch.equal(back.place(img), net.place(img))
        assert torch.equal(back.place_all(img), net.place_all(img))
    assert "refine" not in PlacementNet(width=4, features_dim=8).config  # old nets' configs
    old = load_placement_net(Path(__file__).resolve().parents[1] / "models" / "supervised.pt")
    assert old.refiner is None and "refine" not in old.config  # saved before the refiner
    for bad in (torch.ones(2), torch.zeros(1), torch.tensor([float("nan")])):
        with pytest.raises(ValueError, match="half-sizes"):
            net.forward_all(crops, bad)
    for bad in (-1, True, 1.5):
        with pytest.raises(ValueError, match="refine"):
            PlacementNet(width=4, features_dim=8, crop=True, refine=bad)
    with pytest.raises(ValueError, match="crop=True"):
        PlacementNet(width=4, features_dim=8, refine=2)
    with pytest.raises(ValueError, match="crop=True"):
        PlacementNet(width=4, head="heatmap", crop=True, refine=2)


@pytest.mark.parametrize("views", [1, 4])
def test_best_of_hypotheses_bounds_the_actors_own_choice(views):
    """On compare's first test episodes: the actor's own choice scores as the env scores it in
    compare (run_episodes of the same agent, on as many views), and the best of its
    hypotheses is at least its choice and at least the mean hypothesis."""
    import gymnasium as gym

    import cage_env
    from agents.evaluation import episode_seeds, run_episodes
    from agents.supervised import PlacementNet, SupervisedAgent
    from experiments.best_of_hypotheses import best_of_hypotheses
    from experiments.compare import ENV_KWARGS

    torch.manual_seed(3)
    net = PlacementNet(width=4, features_dim=8, hypotheses=4, crop=True, refine=2).eval()
    torch.nn.init.normal_(net.head.weight, std=0.3)  # spread hypotheses
    env = gym.make(cage_env.ENV_ID, object_set="test", **ENV_KWARGS)
    seeds = episode_seeds(6)
    row = best_of_hypotheses(net, env, seeds, views=views)
    agent = SupervisedAgent(net, views=views)
    ref = np.mean([r.success for r in run_episodes(agent, env, seeds)])
    env.close()
    assert row.chosen == pytest.approx(ref)
    assert row.best >= row.chosen and row.best >= row.mean >= 0.0


def test_pooled_actors_agree_with_each_actors_own_rows():
    """The ensemble table on compare's first test episodes, with the committed actors of
    seeds 0 and 1 and seed 0 beside its own copy: every actor's own choice is its
    best_of_hypotheses choice (which acts through SupervisedAgent), the best of all is at
    least each actor's best, the pooled choice of an actor beside its copy is its own
    choice, and no rate exceeds the best of all."""
    import gymnasium as gym

    import cage_env
    from agents.evaluation import episode_seeds
    from agents.paths import ROOT
    from agents.supervised.policy import load_placement_net
    from experiments.best_of_hypotheses import best_of_hypotheses, pooled
    from experiments.compare import ENV_KWARGS

    nets = [load_placement_net(ROOT / f"models/actor/seed{k}.pt").eval() for k in (0, 1)]
    env = gym.make(cage_env.ENV_ID, object_set="test", **ENV_KWARGS)
    seeds = episode_seeds(8)
    rows = [best_of_hypotheses(net, env, seeds) for net in nets]
    got = pooled(nets, env, seeds)
    twins = pooled([nets[0], nets[0]], env, seeds)
    # one memo shared by the tables, as main shares it: the same rows, and the ensemble's
    # actions are the per-actor table's own (the same float32 values), so it steps none again
    memo: dict = {}
    assert [best_of_hypotheses(net, env, seeds, memo=memo) for net in nets] == rows
    stepped = len(memo)
    assert stepped >= 2 * len(seeds)
    assert pooled(nets, env, seeds, memo) == got and len(memo) == stepped
    env.close()
    assert 0 < rows[0].chosen < rows[0].best  # a case where the choice matters
    assert got.own == pytest.approx([r.chosen for r in rows])
    assert max(r.best for r in rows) <= got.best <= rows[0].best + rows[1].best
    assert twins.own == pytest.approx((rows[0].chosen,) * 2)
    assert twins.pooled == pytest.approx(rows[0].chosen) == twins.any_own
    assert twins.consensus == pytest.approx(rows[0].chosen)  # the copy agrees with each one
    for r in (got, twins):
        assert max(*r.own, r.pooled, r.consensus, r.any_own) <= r.best <= 1.0


def test_the_outline_checks_choice_among_an_actors_hypotheses():
    """best_of_hypotheses' --check table on compare's first test episodes with the committed
    seed-0 actor, on one view and on 4 (and on the uint8 image): its own choice is
    best_of_hypotheses' choice (the SupervisedAgent's), the check's choice cages no more
    often than the best hypothesis, and a check that sees no outline leaves the actor's own
    choice on every episode."""
    import gymnasium as gym

    import cage_env
    from agents.evaluation import episode_seeds
    from agents.paths import ROOT
    from agents.scorer.checked_actor import CheckedActorAgent
    from agents.supervised.policy import load_placement_net
    from experiments.best_of_hypotheses import best_of_hypotheses, checked_choice
    from experiments.compare import ENV_KWARGS

    net = load_placement_net(ROOT / "models/actor/seed0.pt").eval()
    env = gym.make(cage_env.ENV_ID, object_set="test", **ENV_KWARGS)
    view = gym.make(cage_env.ENV_ID, object_set="test", obs_mode="depth_m", **ENV_KWARGS)
    seeds = episode_seeds(8)
    agent, agent4 = CheckedActorAgent(net, views=1), CheckedActorAgent(net, views=4)
    row = checked_choice(agent, env, view, seeds)

    # perception that counts nothing under 10 m as an object sees no outline at all
    blind_agent = CheckedActorAgent(net, views=1, perception_kwargs={"min_height_m": 10.0})
    blind = checked_choice(blind_agent, env, view, seeds)
    ref = best_of_hypotheses(net, env, seeds)
    row4 = checked_choice(agent4, env, view, seeds)
    ref4 = best_of_hypotheses(net, env, seeds, views=4)
    on_uint8 = checked_choice(agent, env, env, seeds)  # the check on the uint8 image
    env.close()
    view.close()
    assert on_uint8.own == row.own and on_uint8.checked <= on_uint8.best == row.best
    assert row.own == pytest.approx(ref.chosen) and row.best == pytest.approx(ref.best)
    assert row.checked <= row.best and row.no_outline == 0.0
    assert blind.checked == blind.own == row.own and blind.no_outline == 1.0
    assert row4.own == pytest.approx(ref4.chosen) and row4.best == pytest.approx(ref4.best)
    assert row4.checked <= row4.best


@pytest.mark.parametrize(
    "args, says",
    [
        (["--pool"], "--pool needs two actors or more"),
        (["--object-seed", "2"], "--object-seed is for a validation set"),
    ],
)
def test_best_of_hypotheses_refuses_a_pool_of_one_and_fresh_test_episodes(args, says, capsys):
    from experiments.best_of_hypotheses import main

    with pytest.raises(SystemExit) as e:
        main(args)
    assert e.value.code == 2 and says in capsys.readouterr().err


def test_tune_actor_table_has_a_column_pair_for_every_validation_set(tmp_path):
    """tune_actor's smoke table: its header, separator and every row have the same number of
    cells, a success and a valid column per validation set (beyond included), and the mean is
    that of the row's success cells; a --table that is not a plain .md name is refused."""
    from agents.scorer.train import Validation
    from experiments.tune_actor import main

    path = main(["--smoke", "--out", str(tmp_path), "--table", "t.md"])
    assert path == tmp_path / "t.md"
    table = [ln for ln in path.read_text().splitlines() if ln.startswith("|")]
    widths = {len(ln.strip("|").split("|")) for ln in table}
    assert widths == {2 + 2 * len(Validation.SETS) + 2}
    for name in Validation.SETS:
        assert f"{Validation.TITLES[name]}: success" in table[0]
    for row in table[2:]:
        cells = [c.strip() for c in row.strip("|").split("|")]
        succ = [float(x) for x in cells[2:-2:2]]
        assert float(cells[-2]) == pytest.approx(np.mean(succ), abs=5e-4)
    for bad in ("../t.md", "t.txt"):
        with pytest.raises(SystemExit):
            main(["--smoke", "--out", str(tmp_path), "--table", bad])


def test_tune_actor_sets_pick_the_columns_and_bad_sets_are_refused(tmp_path):
    """--sets gives a column pair per named set, in order, and names them in the command;
    unknown, repeated or empty names are an argparse error."""
    from agents.scorer.train import Validation
    from experiments.tune_actor import main

    path = main(["--smoke", "--out", str(tmp_path), "--table", "s.md", "--sets", "edge,train"])
    text = path.read_text()
    table = [ln for ln in text.splitlines() if ln.startswith("|")]
    assert {len(ln.strip("|").split("|")) for ln in table} == {2 + 2 * 2 + 2}
    head = table[0]
    assert head.index("edge: success") < head.index("train families: success")
    assert "beyond" not in head and "--sets edge,train" in text
    for bad in ("edge,edge", "train,nowhere", ",", "test"):
        with pytest.raises(SystemExit):
            main(["--smoke", "--out", str(tmp_path), "--sets", bad])
    assert "beyond_near" in Validation.ALL_SETS and "test" not in Validation.ALL_SETS


def test_proxy_verdict_is_the_written_rule_at_its_edges():
    """The stand-in's rule, worked out by hand: +2 points on beyond_near and -1 on the others
    pass (the edges are inclusive), +1.9 or -1.1 fail; malformed means are a ValueError."""
    from experiments.label_sets import proxy_verdict

    base = {"train": 0.90, "edge": 0.80, "beyond_near": 0.50}

    def verdict(dt, de, dn):
        other = {"train": 0.90 + dt, "edge": 0.80 + de, "beyond_near": 0.50 + dn}
        return proxy_verdict({"train": base, "wide_proxy": other})

    assert verdict(-0.01, -0.01, 0.02) == "wide_proxy"
    assert verdict(0.0, 0.0, 0.019) == "train"
    assert verdict(-0.011, 0.05, 0.10) == "train"
    assert verdict(0.05, -0.011, 0.10) == "train"
    assert verdict(0.10, 0.10, 0.0) == "train"
    for bad in (
        {"train": base},
        {"train": base, "wide": base},
        {"train": base, "wide_proxy": {"train": 0.9, "edge": 0.8}},
        None,
        {"train": base, "wide_proxy": [0.9, 0.8, 0.5]},
    ):
        with pytest.raises(ValueError, match="means must map"):
            proxy_verdict(bad)


def test_actor_training_is_deterministic_for_one_label_set_and_scorer(tiny_labels):
    """Two trainings of one recipe, seed, label set and scorer, validation episodes between
    their steps included, give identical weights (the README's retraining-noise paragraph
    rests on this)."""
    from agents.scorer.actor import ActorRecipe, train_actor

    torch.manual_seed(0)
    scorer = ScorerNet(width=4, embed=8)
    ar = ActorRecipe(**_TINY_ACTOR, curve_episodes=1)
    a, b = (
        train_actor(ar, scorer, tiny_labels, seed=3, device="cpu", progress=False).net
        for _ in range(2)
    )
    sa, sb = a.state_dict(), b.state_dict()
    assert sa.keys() == sb.keys()
    assert all(torch.equal(sa[k], sb[k]) for k in sa)
    from agents.checkpoints import weights_digest

    assert weights_digest(a) == weights_digest(b)


def test_actor_images_are_the_first_nine_tenths_of_each_label_set_in_order(tiny_labels):
    """Worked by hand: sets of 4 and 10 images keep 4 - max(1, 0) = 3 and 10 - 1 = 9, the
    first of each, one set after the other, outlines and poses with their images."""
    from agents.scorer.actor import actor_images
    from agents.scorer.labels import LabelSet

    ten = LabelSet.concatenate([tiny_labels] * 3, {}).head(10)
    both = actor_images([tiny_labels, ten])
    assert len(actor_images(tiny_labels)) == 3 and len(both) == 3 + 9
    assert np.array_equal(both.images[:3], tiny_labels.images[:3])
    assert np.array_equal(both.images[3:], ten.images[:9])
    assert np.array_equal(both.poses[3:7], tiny_labels.poses)
    assert list(both.families[3:7]) == list(tiny_labels.families)
    with pytest.raises(ValueError, match="at least one"):
        actor_images([])
    with pytest.raises(ValueError, match="2 images or more"):
        actor_images([tiny_labels, tiny_labels.head(1)])
    small = LabelSet(**{k: getattr(tiny_labels, k) for k in LabelSet._ARRAYS})
    small = LabelSet(**{**small.__dict__, "images": tiny_labels.images[:, :8, :8]})
    with pytest.raises(ValueError, match="one size"):
        actor_images([tiny_labels, small])
    with pytest.raises(ValueError, match=r"n in \[0, 4\]"):
        tiny_labels.head(-1)


def test_one_label_set_trains_the_same_actor_alone_or_as_a_list(tiny_labels):
    """The list form of one label set trains the actor of the set itself (the images kept are
    the old rule's, ``n - max(1, n // 10)``: the ordering test above)."""
    from agents.checkpoints import weights_digest
    from agents.scorer.actor import ActorRecipe, train_actor

    torch.manual_seed(0)
    scorer = ScorerNet(width=4, embed=8)
    ar = ActorRecipe(**_TINY_ACTOR, curve_episodes=0)
    alone, listed = (
        train_actor(ar, scorer, x, seed=3, device="cpu", progress=False).net
        for x in (tiny_labels, [tiny_labels])
    )
    assert weights_digest(alone) == weights_digest(listed)


@pytest.mark.parametrize(
    "extra, match",
    [
        ("data/b.npz", "a list of label-set paths"),
        (["data/b.npz", ""], "non-empty paths"),
        (["data/b.npz", 3], "non-empty paths"),
        (["data/b.npz", "data/b.npz"], "must not repeat"),
        (["data/scorer_labels.npz"], "must not repeat"),
        (["./data/scorer_labels.npz"], "must not repeat"),
    ],
)
def test_actor_recipe_refuses_bad_extra_labels(extra, match):
    from agents.scorer.actor import ActorRecipe

    with pytest.raises(ValueError, match=match):
        ActorRecipe(extra_labels=extra)
    assert ActorRecipe(extra_labels=["data/b.npz"]).extra_labels == ("data/b.npz",)


def test_actor_command_trains_on_its_extra_label_sets_and_logs_them(tiny_labels, tmp_path, capsys):
    """With ``extra_labels`` the command's actor takes every set's training images (its teacher
    runs on 3 + 3 images, not 3) and its log names each extra set by digest."""
    import json

    from agents.scorer.actor import ActorRecipe, train_actor_command
    from agents.scorer.labels import LabelSet
    from agents.scorer.model import save_scorer

    lp = tiny_labels.save(tmp_path / "labels.npz")
    other = LabelSet.concatenate([tiny_labels.head(2), tiny_labels.head(2)], {})
    op = other.save(tmp_path / "other.npz")
    torch.manual_seed(0)
    sp = save_scorer(ScorerNet(width=4, embed=8), tmp_path / "scorer.pt", {})
    runs, printed = {}, {}
    for name, extra in (("one", ()), ("two", (str(op),))):
        recipe = ActorRecipe(**_TINY_ACTOR, curve_episodes=0, labels=str(lp), extra_labels=extra)
        runs[name] = train_actor_command(
            recipe, seed=0, device="cpu", out=tmp_path / name, scorer=str(sp)
        )
        printed[name] = capsys.readouterr().out
    assert "teacher (cem): 3 images" in printed["one"]
    assert "teacher (cem): 6 images" in printed["two"]
    log = json.loads((tmp_path / "two" / "log.json").read_text())
    assert log["labels_digest"] == tiny_labels.digest()
    assert log["extra_labels_digests"] == [other.digest()]
    assert log["recipe"]["extra_labels"] == [str(op)]
    assert json.loads((tmp_path / "one" / "log.json").read_text())["extra_labels_digests"] == []
    from agents.checkpoints import weights_digest

    assert weights_digest(runs["one"].net) != weights_digest(runs["two"].net)


def test_actor_command_logs_the_digests_of_its_labels_and_scorer(tiny_labels, tmp_path):
    """``--model actor``'s log.json names its data by content: the label set's digest (equal
    to that of the file read back, and unchanged by a resave) and the scorer's weights digest
    (equal to that of the scorer file loaded back), so two trainings can be told apart by
    their inputs."""
    import json

    from agents.checkpoints import weights_digest
    from agents.scorer.actor import ActorRecipe, train_actor_command
    from agents.scorer.labels import LabelSet
    from agents.scorer.model import load_scorer, save_scorer

    lp = tiny_labels.save(tmp_path / "labels.npz")
    again = LabelSet.load(lp).save(tmp_path / "again.npz")
    torch.manual_seed(0)
    sp = save_scorer(ScorerNet(width=4, embed=8), tmp_path / "scorer.pt", {})
    recipe = ActorRecipe(**_TINY_ACTOR, curve_episodes=0, labels=str(lp))
    train_actor_command(recipe, seed=0, device="cpu", out=tmp_path / "run", scorer=str(sp))
    log = json.loads((tmp_path / "run" / "log.json").read_text())
    assert log["labels_digest"] == tiny_labels.digest() == LabelSet.load(again).digest()
    assert log["scorer_digest"] == weights_digest(load_scorer(sp))
