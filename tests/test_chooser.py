"""The actor's exact chooser: its invariance, its place in the net, its data against the
evaluator, its training and its checkpoint."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from agents.scorer.choice import (
    ChooserRecipe,
    check_targets,
    choice_data,
    choice_metrics,
    listwise_loss,
    outline_checks,
    train_chooser,
    with_chooser,
)
from agents.scorer.labels import LabelSet, label_actions, make_labels
from agents.supervised import PlacementNet, SupervisedAgent
from agents.supervised.chooser import HypothesisChooser
from agents.supervised.policy import load_placement_net, save_placement_net

torch.set_num_threads(1)


@pytest.fixture(scope="module")
def tiny_labels():
    return make_labels(n_objects=4, shard_size=2, n_silhouette=4, n_jitter=2, workers=1)


def _chooser_logits(ch, data, n):
    """``ch``'s logits ``(n, V, K)`` of the first ``n`` images of ``data``, every view."""
    x, f, s, own = data.inputs[:n], data.features[:n], data.scale[:n], data.own[:n]
    with torch.no_grad():
        return torch.stack([ch.score(x[:, v], f[:, v], s, own[:, v]) for v in range(x.shape[1])], 1)


def _actor(seed=0, refine=2):
    torch.manual_seed(seed)
    return PlacementNet(width=4, features_dim=8, hypotheses=3, crop=True, refine=refine).eval()


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), k=st.integers(1, 5))
def test_chooser_score_does_not_depend_on_the_finger_order(seed, k):
    g = torch.Generator().manual_seed(seed)
    torch.manual_seed(seed)
    ch = HypothesisChooser(radius=2, features_dim=6).eval()
    crops = torch.rand(2, 1, 64, 64, generator=g)
    f = torch.rand(2, k, 3, 2, generator=g) * 2 - 1
    feats, scale = torch.rand(2, 6, generator=g), torch.rand(2, generator=g) + 0.2
    # every hypothesis relabelled by its own permutation
    perm = torch.stack([torch.randperm(3, generator=g) for _ in range(2 * k)]).view(2, k, 3)
    shuffled = f.gather(2, perm[..., None].expand(-1, -1, -1, 2))
    own = torch.rand(2, k, generator=g)
    with torch.no_grad():
        a, b = ch(crops, f, scale, feats, own), ch(crops, shuffled, scale, feats, own)
    assert torch.allclose(a, b, atol=1e-5)


def test_chooser_inputs_by_hand():
    """One finger's heights are the crop's pixels round it, and its distances to the others
    are the triangle's sides."""
    ch = HypothesisChooser(radius=1, features_dim=4)
    crops = torch.zeros(1, 1, 64, 64)
    crops[0, 0, 31, 32] = 1.0  # the pixel right of and above the crop's centre
    crops[0, 0, 30, 32] = 0.5  # the pixel above it (image rows run down)
    px = 2.0 / 64
    f = torch.tensor([[[[0.5 * px, 0.5 * px], [0.5 * px + 0.3, 0.5 * px], [0.5 * px, 0.9]]]])
    x = ch.inputs(crops, f, torch.tensor([0.5]))  # (1, 1, 3, 9 + 5)
    patch = x[0, 0, 0, :9].view(3, 3)  # rows y = -1, 0, 1 pixels; columns x = -1, 0, 1
    assert float(patch[1, 1]) == pytest.approx(1.0) and float(patch[2, 1]) == pytest.approx(0.5)
    assert float(patch.sum()) == pytest.approx(1.5)
    assert x[0, 0, 0, 9:11].tolist() == pytest.approx(f[0, 0, 0].tolist())
    side = np.hypot(0.3, 0.9 - 0.5 * px)
    assert x[0, 0, 0, 11:13].tolist() == pytest.approx([0.3, 0.9 - 0.5 * px], abs=1e-6)
    assert x[0, 0, 1, 11:13].tolist() == pytest.approx([0.3, side], abs=1e-6)
    assert float(x[0, 0, 2, 13]) == pytest.approx(np.log(0.5))


def test_with_chooser_keeps_the_actors_hypotheses_and_chooses_by_its_logits():
    actor = _actor()
    net = with_chooser(actor, 2).eval()
    torch.nn.init.normal_(net.chooser.out[-1].weight, std=1.0)
    crops, scale = torch.rand(2, 1, 64, 64), torch.tensor([0.4, 0.6])
    with torch.no_grad():
        f0, own = actor.forward_all(crops, scale)
        f1, logits = net.forward_all(crops, scale)
        feats = net.trunk(crops)
        assert torch.equal(f0, f1)
        assert torch.allclose(logits, net.chooser(crops, f1, scale, feats, own))
        assert not torch.allclose(logits, own)
        torch.nn.init.zeros_(net.chooser.out[-1].weight)
        torch.nn.init.zeros_(net.chooser.out[-1].bias)
        assert torch.equal(net.forward_all(crops, scale)[1], own)  # a zero correction
        chosen = net(crops, scale)
        assert torch.equal(chosen, f1[torch.arange(2), logits.argmax(1)])
    trainable = {n.split(".")[0] for n, p in net.named_parameters() if p.requires_grad}
    assert trainable == {"chooser"}
    with pytest.raises(ValueError, match="scale"):
        with_chooser(_actor(refine=0), 2).forward_all(crops)


def test_placement_net_refuses_a_chooser_it_cannot_use():
    for bad in (-1, True, 1.5):
        with pytest.raises(ValueError, match="choose must be"):
            PlacementNet(width=4, features_dim=8, hypotheses=3, crop=True, choose=bad)
    for kw in (dict(hypotheses=1, crop=True), dict(hypotheses=3), dict(head="heatmap", crop=True)):
        with pytest.raises(ValueError, match="choose needs"):
            PlacementNet(width=4, features_dim=8, choose=2, **kw)
    with pytest.raises(ValueError, match="radius"):
        HypothesisChooser(radius=0, features_dim=4)
    for bad in ("no", 0, None):
        with pytest.raises(ValueError, match="context"):
            PlacementNet(
                width=4, features_dim=8, hypotheses=3, crop=True, choose=2, choose_context=bad
            )
        with pytest.raises(ValueError, match="context"):
            HypothesisChooser(radius=1, features_dim=4, context=bad)
    old = load_placement_net(Path(__file__).resolve().parents[1] / "models/actor/seed0.pt")
    assert "choose" not in old.config and old.chooser is None  # saved before the chooser


def test_a_chooser_without_context_ignores_the_features_and_round_trips(tmp_path):
    net = with_chooser(_actor(), 2, context=False).eval()
    assert net.config["choose_context"] is False and not net.chooser.uses_features
    assert "choose_context" not in with_chooser(_actor(), 2).config  # only stored when False
    crops, f = torch.rand(2, 1, 64, 64), torch.rand(2, 3, 3, 2) * 2 - 1
    scale, own = torch.tensor([0.4, 0.6]), torch.rand(2, 3)
    with torch.no_grad():
        a = net.chooser(crops, f, scale, torch.zeros(2, 8), own)
        b = net.chooser(crops, f, scale, torch.randn(2, 8), own)
        assert torch.equal(a, b)
        full = with_chooser(_actor(), 2).chooser.eval()
        assert not torch.equal(
            full(crops, f, scale, torch.zeros(2, 8), own),
            full(crops, f, scale, torch.randn(2, 8), own),
        )
    save_placement_net(net, tmp_path / "n.pt")
    back = load_placement_net(tmp_path / "n.pt")
    assert back.config["choose_context"] is False and not back.chooser.uses_features
    with torch.no_grad():
        assert torch.equal(back.forward_all(crops, scale)[1], net.forward_all(crops, scale)[1])


def test_choice_data_are_the_envs_verdicts_of_the_views_hypotheses(tiny_labels):
    """The data's labels equal the evaluator's on the hypotheses that ``place_all`` gives on
    every view, and the data's own logits are the actor's on those views. On the committed
    actor, whose hypotheses cage on some views and not on others (an untrained one cages
    nowhere, and would not tell a wrong mapping from a right one)."""
    actor = load_placement_net(Path(__file__).resolve().parents[1] / "models/actor/seed0.pt")
    net = with_chooser(actor, 2)
    data = choice_data(net, tiny_labels, views=8, chunk=3)
    n, k = len(tiny_labels), 8
    assert data.complete.shape == (n, 8, k) and data.inputs.shape == (n, 8, k, 3, 25 + 5)
    assert bool(data.complete.any()) and not bool(data.complete.all())
    from agents.supervised.crop import canonical_crop
    from analytic import ConvexShape

    imgs = torch.from_numpy(tiny_labels.images).float()[:, None] / 255.0
    with torch.no_grad():
        hyps = actor.place_all(imgs, views=8).reshape(n, 8 * k, 6).numpy()
        crops, _, s = canonical_crop(imgs)
        own = actor.views_all(crops, s, 8)[1].view(n, 8, k)
    assert torch.allclose(data.own, own, atol=1e-4)  # batched differently
    for i in range(n):
        shape = ConvexShape(tiny_labels.polygon(i), finger_radius=0.005)
        rob, comp = label_actions(
            shape, tiny_labels.poses[i], tiny_labels.camera(i), hyps[i], seed=i
        )
        assert np.array_equal(data.complete[i].reshape(-1).numpy(), comp)
        assert np.array_equal(data.robust[i].reshape(-1).numpy(), rob)
    with pytest.raises(ValueError, match="views"):
        choice_data(net, tiny_labels, views=9)


def test_the_check_target_is_the_checked_agents_own_choice_in_each_view(tiny_labels):
    """``choice_data(check=True)`` and :func:`check_targets` choose, in each view and among
    4 views together, the hypothesis that ``CheckedScorerAgent.check`` itself chooses on the
    label set's uint8 image (its defaults; the scores the actor's softmax, as
    ``experiments.best_of_hypotheses --check`` gives it). On the committed actor, whose
    hypotheses the check scores differently (an untrained one's it would score 0 alike)."""
    from agents.scorer.checked import CheckedScorerAgent
    from agents.scorer.model import ScorerNet

    actor = load_placement_net(Path(__file__).resolve().parents[1] / "models/actor/seed0.pt")
    data = choice_data(with_chooser(actor, 2), tiny_labels, views=4, check=True)
    n, k = len(tiny_labels), 8
    assert data.check_robust.shape == data.check_margin.shape == (n, 4, k)
    assert float(data.check_robust.max()) > 0.0 and float(data.check_robust.min()) >= 0.0
    per_view, together = check_targets(data), check_targets(data, together=4)
    assert torch.equal(per_view.sum(-1), torch.ones(n, 4))
    assert torch.equal(together.flatten(1).sum(-1), torch.ones(n))
    checker = CheckedScorerAgent(ScorerNet(width=4, embed=8))
    imgs = torch.from_numpy(tiny_labels.images).float()[:, None] / 255.0
    with torch.no_grad():
        hyps = actor.place_all(imgs, views=4).reshape(n, 4, k, 6).numpy()
    for i in range(n):
        obs = tiny_labels.images[i][..., None]
        info = {"camera": tiny_labels.camera(i).as_dict(), "finger_radius_m": 0.005}
        for v in range(4):
            prob = torch.softmax(data.own[i, v], 0).numpy()
            chk = checker.check(hyps[i, v], prob, obs, info)
            assert int(per_view[i, v].argmax()) == chk.index
            assert np.allclose(data.check_robust[i, v].numpy(), chk.robust)
        prob = torch.softmax(data.own[i].reshape(-1), 0).numpy()
        chk = checker.check(hyps[i].reshape(-1, 6), prob, obs, info)
        assert int(together[i].reshape(-1).argmax()) == chk.index


def test_the_check_target_falls_to_the_actors_choice_where_no_outline_is_seen(tiny_labels):
    actor = load_placement_net(Path(__file__).resolve().parents[1] / "models/actor/seed0.pt")
    blank = replace(tiny_labels, images=np.zeros_like(tiny_labels.images))
    data = choice_data(with_chooser(actor, 2), blank, views=2, check=True)
    assert bool((data.check_robust == -1).all()) and bool(torch.isinf(data.check_margin).all())
    want = torch.nn.functional.one_hot(data.own.argmax(-1), data.own.shape[-1]).float()
    assert torch.equal(check_targets(data), want)
    with pytest.raises(ValueError, match="together must be an int that divides"):
        check_targets(data, together=3)
    with pytest.raises(ValueError, match="check=True"):
        check_targets(data._replace(check_robust=None))
    with pytest.raises(ValueError, match="actions must be"):
        outline_checks(blank, np.zeros((len(blank), 3, 5)), 0.005)


def test_choice_metrics_of_the_check_by_hand():
    """One image, 4 views of 2 hypotheses. The check's scores pick, per view, hypotheses 1,
    0, 0 and 1 (robust first, then margin); together, view 2's hypothesis 0 (robust 1.0 and
    the larger margin of the two at 1.0)."""
    from agents.scorer.choice import ChoiceData

    comp = torch.tensor([[[False, True], [False, False], [True, False], [False, False]]])
    rob = torch.tensor([[[0.5, 0.75], [0.25, 0.0], [1.0, 0.5], [0.0, 1.0]]])
    mar = torch.tensor([[[0.0, 0.0], [0.0, 0.0], [2e-3, 0.0], [0.0, 1e-3]]], dtype=torch.float64)
    own = torch.zeros(1, 4, 2)
    d = ChoiceData(None, None, None, own, comp, None, rob, mar)
    lg = torch.tensor([[[0.0, 1.0], [0.0, 1.0], [1.0, 0.0], [1.0, 0.0]]])  # picks 1, 1, 0, 0
    m = choice_metrics(lg, d, torch.tensor([0]))
    assert m["check"] == 0.5 and m["check_view0"] == 1.0  # views 0 and 2 of 4 cage
    assert m["check_views4"] == 1.0  # view 2's hypothesis 0, a cage
    assert m["check_agree"] == 0.5  # the logits pick the check's in views 0 and 2
    with pytest.raises(ValueError, match="divides the 4 views"):
        check_targets(d, together=3)


def test_the_check_recipe_trains_and_refuses_the_views_loss(tiny_labels):
    actor = load_placement_net(Path(__file__).resolve().parents[1] / "models/actor/seed0.pt")
    recipe = ChooserRecipe(target="check", steps=100, batch=8, eval_every=100, held_out=0.25)
    res = train_chooser(actor, recipe, tiny_labels, seed=0, device="cpu", progress=False)
    assert {"check", "check_view0", "check_agree", "check_views4"} <= set(res.metrics)
    assert 0.0 <= res.metrics["check_agree"] <= 1.0
    with pytest.raises(ValueError, match="target 'check' takes the loss"):
        ChooserRecipe(target="check", loss="views")


def test_choice_data_labels_the_action_that_the_agent_plays_at_its_inflation(tiny_labels):
    """With an inflation stored in the net (as ``models/supervised.pt`` has), the label of
    the hypothesis that the agent chooses is the env's verdict of the agent's action."""
    actor = load_placement_net(Path(__file__).resolve().parents[1] / "models/actor/seed0.pt")
    actor.extra = dict(actor.extra, inflate=0.1)
    net = with_chooser(actor, 2)
    data = choice_data(net, tiny_labels, views=1)
    agent = SupervisedAgent(actor)  # inflate=None: the stored 0.1
    assert agent.inflate == pytest.approx(0.1)
    from analytic import ConvexShape

    for i in range(len(tiny_labels)):
        played = agent.act(tiny_labels.images[i][..., None], {})
        shape = ConvexShape(tiny_labels.polygon(i), finger_radius=0.005)
        _, comp = label_actions(shape, tiny_labels.poses[i], tiny_labels.camera(i), played[None])
        j = int(data.own[i, 0].argmax())
        assert bool(data.complete[i, 0, j]) == bool(comp[0])


def test_choice_metrics_by_hand():
    comp = torch.tensor([[[False, True, False], [True, True, False]]])  # (1, 2 views, 3)
    from agents.scorer.choice import ChoiceData

    d = ChoiceData(None, None, None, torch.tensor([[[5.0, 0, 0], [0, 0, 9.0]]]), comp, None)
    m = choice_metrics(torch.tensor([[[0, 1.0, 0], [1.0, 0, 0]]]), d, torch.tensor([0]))
    assert m == dict(
        chooser=1.0, own=0.0, best=1.0, chooser_view0=1.0, own_view0=0.0, best_view0=1.0
    )


def test_choice_metrics_of_four_views_chosen_together_by_hand():
    from agents.scorer.choice import ChoiceData

    comp = torch.zeros(1, 4, 2, dtype=torch.bool)
    comp[0, 2, 1] = True  # only view 2's second hypothesis cages
    own = torch.zeros(1, 4, 2)
    own[0, 0, 0] = 5.0  # the logits' largest is view 0's first: no cage
    lg = own.clone()
    lg[0, 2, 1] = 6.0  # the chooser's largest, across the views, is the cage
    d = ChoiceData(None, None, None, own, comp, None)
    m = choice_metrics(lg, d, torch.tensor([0]))
    assert (m["chooser_views4"], m["own_views4"], m["best_views4"]) == (1.0, 0.0, 1.0)
    # per view the chooser picks the cage on view 2 only: 1 of 4 views
    assert m["chooser"] == 0.25 and m["best"] == 0.25


def test_listwise_loss_by_hand():
    lg = torch.tensor([[0.0, np.log(3.0), 0.0], [2.0, 0.0, 0.0], [1.0, 1.0, 5.0]])
    y = torch.tensor([[1.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.2, 0.2, 0.2]])
    # set 0: p = (1, 3, 1) / 5 and the share (1/2, 1/2, 0); sets 1 and 2 have nothing to choose
    want = -(0.5 * np.log(1 / 5) + 0.5 * np.log(3 / 5))
    assert float(listwise_loss(lg, y)) == pytest.approx(want, rel=1e-6)
    assert float(listwise_loss(lg[1:], y[1:])) == 0.0
    robust = torch.tensor([[0.75, 0.25, 0.0]])  # shared in proportion to the robust success
    p = torch.softmax(lg[:1], -1)[0]
    want = -(0.75 * torch.log(p[0]) + 0.25 * torch.log(p[1]))
    assert float(listwise_loss(lg[:1], robust)) == pytest.approx(float(want), rel=1e-6)


def test_training_the_chooser_lowers_its_loss_and_leaves_the_actor(tiny_labels, tmp_path):
    """On the committed actor, whose hypotheses differ (an untrained one cages nowhere)."""
    actor = load_placement_net(Path(__file__).resolve().parents[1] / "models/actor/seed0.pt")
    recipe = ChooserRecipe(steps=150, batch=16, eval_every=150, held_out=0.25)
    res = train_chooser(actor, recipe, tiny_labels, seed=0, device="cpu", progress=False)
    net = res.net
    for name, p in actor.state_dict().items():
        assert torch.equal(net.state_dict()[name], p)
    data = choice_data(with_chooser(actor, 3), tiny_labels, views=8)
    y = data.complete.float()[:3]
    assert bool((y.amax(-1) > y.amin(-1)).any())  # some views have a choice to make

    def loss(ch):
        return float(listwise_loss(_chooser_logits(ch, data, 3), y))

    torch.manual_seed(0)
    untrained = with_chooser(actor, 3).chooser
    assert loss(net.chooser) < loss(untrained) - 0.05
    assert set(res.metrics) >= {"chooser", "own", "best"}
    assert res.metrics["best"] >= max(res.metrics["chooser"], res.metrics["own"])
    save_placement_net(net, tmp_path / "c.pt", dict(inflate=0.0))
    back = load_placement_net(tmp_path / "c.pt")
    img = tiny_labels.images[0]
    x = torch.from_numpy(img).float()[None, None] / 255
    assert back.config["choose"] == 3
    with torch.no_grad():
        assert torch.equal(back.place(x, views=4), net.place(x, views=4))
    a = SupervisedAgent(back, views=4).act(img[..., None], {})
    assert a.shape == (6,) and np.all(np.abs(a) <= 1)


def test_chooser_recipe_refuses_bad_settings():
    r = ChooserRecipe()
    for key, bad in (
        ("target", "best"),
        ("loss", "mse"),
        ("radius", 0),
        ("radius", -1),
        ("eval_every", 0),
        ("lr", -1.0),
        ("weight_decay", float("nan")),
        ("labels", 3),
        ("context", "yes"),
        ("views", 9),
        ("steps", 0),
        ("batch", True),
        ("held_out", 1.0),
    ):
        with pytest.raises(ValueError, match=key):
            replace(r, **{key: bad})
    with pytest.raises(ValueError, match="several hypotheses"):
        train_chooser(PlacementNet(width=4, features_dim=8, crop=True), r, None, progress=False)


def test_chooser_command_logs_its_actor_and_labels(tiny_labels, tmp_path):
    from agents.checkpoints import weights_digest
    from agents.scorer.train import main

    labels_path = tiny_labels.save(tmp_path / "labels.npz")
    actor_path = save_placement_net(_actor(), tmp_path / "actor.pt", dict(inflate=0.0))
    out = tmp_path / "run"
    main(
        [
            "--model", "chooser", "--actor", str(actor_path), "--out", str(out),
            "--params", f"labels:{labels_path}", "steps:4", "batch:4", "eval_every:2",
            "held_out:0.25",
        ]
    )  # fmt: skip
    log = json.loads((out / "log.json").read_text())
    assert log["labels_digest"] == LabelSet.load(labels_path).digest()
    assert log["actor_digest"] == weights_digest(load_placement_net(actor_path))
    assert [c["step"] for c in log["curve"]] == [2, 4]
    # the actor's own logits before training: their choice and the chooser's own rate agree
    assert log["before"]["chooser"] == log["before"]["own"] == log["metrics"]["own"]
    assert load_placement_net(out / "actor.pt").extra["chooser"]["actor"] == str(actor_path)


def test_the_views_loss_trains_the_chooser_to_compare_an_images_views(tiny_labels):
    """``loss="views"``: the listwise loss over all the hypotheses of an image's views falls
    on the training images, and the log reports the 4 views chosen among together."""
    actor = load_placement_net(Path(__file__).resolve().parents[1] / "models/actor/seed0.pt")
    recipe = ChooserRecipe(loss="views", steps=150, batch=4, eval_every=150, held_out=0.25)
    res = train_chooser(actor, recipe, tiny_labels, seed=0, device="cpu", progress=False)
    assert {"chooser_views4", "own_views4", "best_views4"} <= set(res.metrics)
    data = choice_data(with_chooser(actor, 3), tiny_labels, views=8)

    def across(ch):
        lg = _chooser_logits(ch, data, 3).flatten(1)
        return float(listwise_loss(lg, data.complete[:3].float().flatten(1)))

    torch.manual_seed(0)
    assert across(res.net.chooser) < across(with_chooser(actor, 3).chooser) - 0.05
