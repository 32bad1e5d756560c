"""Tiny training runs (seconds): PPO, SAC and the supervised CNN; compare.py --smoke."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")
pytest.importorskip("cage_env")

torch.set_num_threads(1)


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_tiny_training_run(algo, tmp_path):
    from agents import SB3Agent
    from agents.train import TrainConfig, train

    cfg = TrainConfig(
        algo=algo,
        timesteps=64,
        n_envs=1,
        seed=0,
        out_dir=str(tmp_path / algo),
        eval_freq=32,
        eval_episodes=2,
        progress_bar=False,
    )
    res = train(cfg)
    assert res.model_path.exists() and (tmp_path / algo / "config.yml").exists()
    agent = SB3Agent.load(res.model_path)
    a = agent.act(np.zeros((64, 64, 1), np.uint8), {})
    assert a.shape == (6,) and np.all(np.abs(a) <= 1)


def test_a_run_without_out_leaves_nothing_in_the_temporary_folder(tmp_path, monkeypatch):
    """SB3's default logger makes an empty SB3-<date-time> folder in the system's temporary
    folder at every learn() without a tensorboard folder; a run without --out has none."""
    import tempfile

    from agents.train import TrainConfig, train

    system_tmp = tmp_path / "system_tmp"
    system_tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(system_tmp))
    cfg = TrainConfig(
        algo="ppo", timesteps=64, n_envs=1, seed=0, out_dir=None, eval_freq=32,
        eval_episodes=1, progress_bar=False,
    )  # fmt: skip
    train(cfg)
    assert list(system_tmp.glob("SB3-*")) == []  # torch's own caches may be there


def test_train_cli_parses_env_kwargs():
    from agents.train import _parse_env_kwargs, load_hyperparams

    assert _parse_env_kwargs(["object_set:train", "finger_radius_m=0.004"]) == {
        "object_set": "train",
        "finger_radius_m": 0.004,
    }
    with pytest.raises(ValueError, match="key:value"):
        _parse_env_kwargs(["oops"])
    assert load_hyperparams("ppo")["policy"] == "CnnPolicy"
    with pytest.raises(ValueError, match="algo"):
        from agents.train import TrainConfig

        TrainConfig(algo="dqn")


def test_set_loss_and_symmetries():
    from agents.supervised.model import PERMUTATIONS, dihedral, set_loss

    rng = np.random.default_rng(0)
    y = torch.tensor(rng.uniform(-1, 1, (4, 3, 2)), dtype=torch.float32)
    for p in PERMUTATIONS:
        assert float(set_loss(y[:, p], y)) == pytest.approx(0.0, abs=1e-7)
    img = torch.tensor(rng.random((4, 1, 8, 8)), dtype=torch.float32)
    for k in range(8):  # a symmetry keeps the pixel under each finger
        im2, y2 = dihedral(img, y, k)
        col = lambda f: ((f[..., 0] + 1) * 4).floor().clamp(0, 7).long()  # noqa: E731
        row = lambda f: ((1 - f[..., 1]) * 4).floor().clamp(0, 7).long()  # noqa: E731
        b = torch.arange(4)[:, None]
        assert torch.equal(img[b, 0, row(y), col(y)], im2[b, 0, row(y2), col(y2)])


@pytest.mark.parametrize("v", range(8))
def test_dihedral_views_are_closed_under_the_group(v):
    """The 8-view hypotheses of a crop and those of its symmetry ``v`` mapped back by
    ``undo_dihedral`` are the same set (the views of a transformed crop are the crop's views
    in another order), logits included; view 0 is the plain pass; the chosen view-8 action is
    the largest logit's; bad ``views`` are refused."""
    from agents.supervised import PlacementNet, SupervisedAgent
    from agents.supervised.model import dihedral, undo_dihedral

    torch.manual_seed(v)
    net = PlacementNet(width=4, features_dim=8, hypotheses=3, crop=True, refine=2).eval()
    crops = torch.rand(2, 1, 64, 64)
    scale = torch.tensor([0.3, 0.5])
    with torch.no_grad():
        f, lg = net.views_all(crops, scale, 8)  # (2, 24, 3, 2), (2, 24)
        f0, l0 = net.forward_all(crops, scale)
        moved, _ = dihedral(crops, crops.new_zeros(2, 0, 2), v)
        g, lh = net.views_all(moved, scale, 8)
    g = undo_dihedral(g, v)
    assert torch.allclose(f[:, :3], f0, atol=1e-6) and torch.allclose(lg[:, :3], l0, atol=1e-6)
    for b in range(2):
        i, j = lg[b].argsort(), lh[b].argsort()
        assert torch.allclose(lg[b, i], lh[b, j], atol=1e-5)
        assert torch.allclose(f[b, i], g[b, j], atol=1e-5)
    obs = np.zeros((64, 64, 1), np.uint8)
    obs[20:40, 18:46] = 150
    x = torch.from_numpy(obs[..., 0]).float()[None, None] / 255.0
    with torch.no_grad():
        every = net.place_all(x, views=8)[0]  # (24, 3, 2) action frame
    a = SupervisedAgent(net, inflate=0.0, views=8).act(obs, {})
    assert min(float((h.reshape(6) - torch.from_numpy(a)).abs().max()) for h in every) < 1e-5
    for bad in (0, 9, 2.0, True):
        with pytest.raises(ValueError, match="views must be"):
            SupervisedAgent(net, views=bad)
        with pytest.raises(ValueError, match="views must be"):
            net.place_all(x, views=bad)
    with pytest.raises(ValueError, match="views must be"):
        SupervisedAgent(PlacementNet(width=4, features_dim=8, crop=True), views=4)


@pytest.mark.parametrize("seed", range(3))
def test_consensus_scores_match_a_loop_over_views_and_relabellings(seed):
    """consensus_scores against a plain loop: for every hypothesis, count the other views
    holding a hypothesis whose fingers, under some relabelling, are all within the radius;
    the agent on views with consensus takes the hypothesis of the largest score."""
    import itertools
    import math

    from agents.supervised import PlacementNet, SupervisedAgent
    from agents.supervised.crop import canonical_crop
    from agents.supervised.model import consensus_scores

    g = torch.Generator().manual_seed(seed)
    views, k = 4, 3
    base = torch.rand(1, k, 3, 2, generator=g) * 2 - 1
    fingers = base.repeat(1, views, 1, 1) + 0.08 * torch.randn(1, views * k, 3, 2, generator=g)
    logits = torch.randn(1, views * k, generator=g)
    got = consensus_scores(fingers, logits, views, 0.12)
    for i in range(views * k):
        n = 0
        for v in range(views):
            if v == i // k:
                continue
            n += any(
                max(
                    math.dist(fingers[0, i, a].tolist(), fingers[0, j, p[a]].tolist())
                    for a in range(3)
                )
                <= 0.12
                for j in range(v * k, (v + 1) * k)
                for p in itertools.permutations(range(3))
            )
        assert float(got[0, i]) == pytest.approx(float(logits[0, i]) + math.log1p(n), abs=1e-6)
    torch.manual_seed(seed)
    net = PlacementNet(width=4, features_dim=8, hypotheses=3, crop=True, refine=2).eval()
    obs = np.zeros((64, 64, 1), np.uint8)
    obs[22:42, 16:44] = 140
    x = torch.from_numpy(obs[..., 0]).float()[None, None] / 255.0
    with torch.no_grad():
        crops, _, s = canonical_crop(x)
        f, lg = net.views_all(crops, s, 4)
        want = int(consensus_scores(f, lg, 4, 0.05).argmax())
        every = net.place_all(x, views=4)[0]
    a = SupervisedAgent(net, inflate=0.0, views=4, consensus=0.05).act(obs, {})
    np.testing.assert_allclose(a, every[want].reshape(6).numpy(), atol=1e-5)
    with pytest.raises(ValueError, match="consensus needs views"):
        SupervisedAgent(net, consensus=0.05)
    for bad in (True, float("inf"), "0.05"):  # True was a radius of 1, inf taken
        with pytest.raises(ValueError, match="consensus needs views > 1 and a finite radius"):
            SupervisedAgent(net, views=4, consensus=bad)
    with pytest.raises(ValueError, match="consensus needs views"):
        net.place(x, consensus=0.05)  # one view: nothing to agree
    with pytest.raises(ValueError, match="views must be an int >= 1 that divides"):
        consensus_scores(fingers, logits, 5, 0.12)  # 12 hypotheses in 5 views
    with pytest.raises(ValueError, match="radius must be"):
        consensus_scores(fingers, logits, views, True)
    with pytest.raises(ValueError, match="logits"):
        consensus_scores(fingers, logits[:, :5], views, 0.12)


def test_tiny_supervised_run(tmp_path):
    from agents.supervised import SupervisedAgent
    from agents.supervised.dataset import PlacementDataset, make_dataset
    from agents.supervised.policy import save_placement_net
    from agents.supervised.train import train_placement

    ds = make_dataset(n_shapes=4, poses_per_shape=2, seed=1, progress=False)
    path = ds.save(tmp_path / "ds.npz")
    ds2 = PlacementDataset.load(path)
    assert len(ds2) == len(ds) and ds2.meta["n_shapes"] == 4
    for kw in (dict(), dict(crop=True, hypotheses=3)):
        res = train_placement(ds2, epochs=2, width=8, features_dim=16, progress=False, **kw)
        p = save_placement_net(res.net, tmp_path / "sup.pt", dict(inflate=0.1))
        agent = SupervisedAgent(p)
        assert agent.inflate == 0.1
        a = agent.act(ds.images[0][..., None], {})
        assert a.shape == (6,) and np.all(np.abs(a) <= 1)
    with pytest.raises(ValueError, match="uint8"):
        agent.act(np.zeros((64, 64, 1), np.float32), {})


def test_crop_round_trip():
    from agents.supervised.crop import canonical_crop, from_crop, to_crop

    img = torch.zeros(2, 1, 64, 64)
    img[0, 0, 10:20, 40:50] = 0.2
    crops, c, s = canonical_crop(img)
    assert crops.shape == img.shape
    assert s[1] == 1.0 and torch.all(c[1] == 0)  # empty image: the whole view
    f = torch.rand(2, 3, 2) * 2 - 1
    assert torch.allclose(from_crop(to_crop(f, c, s), c, s), f, atol=1e-6)


def test_compare_smoke(tmp_path):
    from experiments.compare import main

    out = main(["--smoke", "--episodes", "2", "--out", str(tmp_path)])
    assert (tmp_path / "compare.md").exists()
    assert (tmp_path / "compare_bars.png").exists()
    assert (tmp_path / "compare_examples.png").exists()
    assert (tmp_path / "compare_hard.md").exists()
    names = [s.name for s in out["summaries"]]
    assert names[:4] == [
        "privileged robust oracle",
        "privileged paper oracle",
        "robust oracle (depth)",
        "paper oracle (depth)",
    ]
    rows = {s.name: s for s in out["summaries"]}
    assert 0.0 <= rows["privileged robust oracle"].robust_success <= 1.0
    lo, hi = rows["privileged robust oracle"].success_ci
    assert 0.0 <= lo <= rows["privileged robust oracle"].success_rate <= hi <= 1.0
    assert "hard" in (tmp_path / "compare_hard.md").read_text()
    # every agent paired with the depth oracle, and the per-episode CSV that the pairs
    # come from (recomputed here from the records)
    import csv

    from agents.evaluation import paired_difference
    from agents.oracle import OracleAgent
    from experiments.compare import PAIRED_WITH

    assert OracleAgent().name == PAIRED_WITH
    text = (tmp_path / "compare.md").read_text()
    assert f"Paired with the {PAIRED_WITH}, episode for episode" in text
    with open(tmp_path / "compare_episodes.csv") as fh:
        table = list(csv.DictReader(fh))
    recs = out["records"]
    assert len(table) == 2 and [int(r["seed"]) for r in table] == [
        r.seed for r in recs[PAIRED_WITH]
    ]
    for name, rs in recs.items():
        assert [int(r[name]) for r in table] == [int(x.success) for x in rs]
        if name != PAIRED_WITH:
            d = paired_difference([x.success for x in rs], [x.success for x in recs[PAIRED_WITH]])
            assert (
                f"| {name} | {d.only_first} | {d.only_second} | {100 * d.difference:+.1f} [" in text
            )
    assert (tmp_path / "compare_hard_episodes.csv").exists()
