"""A caller's error given to an agent or to the evaluation is a ValueError, not a result.

The cases an audit found answered silently: a perceiving agent that took a wrong-sized
observation or an info without a camera for an empty scene and returned the fallback
action; networks that crashed inside torch on an image of another size, or read the first
of several channels; a view env that showed another scene; an impossible Wilson count.
"""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest
import torch

import cage_env
from agents.base import FALLBACK_ACTION
from agents.baselines import TriangleHeuristicAgent
from agents.evaluation import run_episodes, wilson_interval
from agents.frames import camera_from_info, depth_metres, observation_uint8
from agents.oracle import OracleAgent
from agents.scorer.cem import ScorerCEMAgent
from agents.scorer.chosen import ScorerChosenActorAgent
from agents.scorer.model import ScorerNet
from agents.supervised import PlacementNet, SupervisedAgent


@pytest.fixture(scope="module")
def episode():
    env = gym.make(cage_env.ENV_ID, obs_mode="depth_m")
    obs, info = env.reset(seed=3)
    env.close()
    return obs, info


def _heights(obs, info):
    """The uint8 height observation of the depth observation ``obs``, as the env makes it."""
    return observation_uint8(obs, info)[..., None]


def _checked_actor():
    from agents.scorer.checked_actor import CheckedActorAgent

    return CheckedActorAgent(_actor())


def _cleared_actor():
    from agents.scorer.cleared import ClearedActorAgent

    return ClearedActorAgent(_actor())


@pytest.mark.parametrize(
    "agent", [OracleAgent, TriangleHeuristicAgent, _checked_actor, _cleared_actor]
)
def test_perceiving_agents_refuse_a_wrong_view_but_fall_back_on_an_empty_scene(agent, episode):
    obs, info = episode
    no_camera = {k: v for k, v in info.items() if k != "camera"}
    for bad, bad_info, match in (
        (obs[::2, ::2], info, r"image of the info's camera, \(64, 64\), got shape \(32, 32, 1\)"),
        (obs[None], info, r"got shape \(1, 64, 64, 1\)"),
        (obs.astype(np.int64), info, "uint8 heights or its float depth in metres"),
        (obs, no_camera, "with a 'camera' entry"),
        (_heights(obs, info).astype(np.float32), info, "must keep its uint8 dtype"),
    ):
        with pytest.raises(ValueError, match=match):
            agent().act(bad, bad_info)
    cam = camera_from_info(info)
    table = cam.depth_of_table(*cam.pixel_centres())[..., None]  # nothing on the table
    a = agent().act(table, info)
    np.testing.assert_array_equal(a, FALLBACK_ACTION)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(orientation_rad=float("nan")), "orientation_rad must be a finite number"),
        (dict(finger_radius_m=-1.0), "finger_radius_m must be a finite number >= 0 metres"),
        (dict(height_range_m=(0.1, 0.0)), "height_range_m must be two finite numbers lo < hi"),
        (dict(clearance_m=True), "clearance_m must be a finite number >= 0 metres"),
    ],
)
def test_triangle_heuristic_checks_its_settings_when_made(kw, match):
    with pytest.raises(ValueError, match=match):
        TriangleHeuristicAgent(**kw)


def test_oracle_checks_its_perception_settings_when_made():
    with pytest.raises(ValueError, match=r"does not take: \['bogus'\]"):
        OracleAgent(perception_kwargs={"bogus": 1})
    with pytest.raises(ValueError, match="height_range_m must be two finite numbers"):
        OracleAgent(height_range_m=(0.1, 0.0))
    OracleAgent(perception_kwargs={"smooth": 3})  # a keyword it takes


def _actor():
    torch.manual_seed(0)
    return PlacementNet(width=8, features_dim=16, hypotheses=4, crop=True).eval()


@pytest.mark.parametrize(
    ("shape", "match"),
    [
        ((32, 32, 1), r"reads \(B, 1, 64, 64\) images .* got \(1, 1, 32, 32\)"),
        ((1, 64, 64), r"one \(H, W\) or \(H, W, 1\) observation, got \(1, 64, 64\)"),
        ((64, 64, 3), r"one \(H, W\) or \(H, W, 1\) observation, got \(64, 64, 3\)"),
    ],
)
def test_the_actor_names_the_image_size_it_reads(shape, match):
    """A 32 x 32 image crashed inside torch ("mat1 and mat2 shapes cannot be multiplied");
    three channels were read as the first one."""
    with pytest.raises(ValueError, match=match):
        SupervisedAgent(_actor()).act(np.zeros(shape, np.uint8), {})


@pytest.mark.parametrize("shape", [(1, 64, 64), (64, 64, 3), (1, 64, 64, 1)])
def test_the_scorer_agents_refuse_what_is_not_one_height_image(shape):
    obs = np.zeros(shape, np.uint8)
    net = ScorerNet(width=4, embed=8)
    with pytest.raises(ValueError, match="ScorerCEMAgent needs the env's uint8 height"):
        ScorerCEMAgent(net, iterations=1, population=4).act(obs, {})
    with pytest.raises(ValueError, match="ScorerChosenActorAgent needs the env's uint8 height"):
        ScorerChosenActorAgent(_actor(), net).act(obs, {})


def test_a_view_env_of_another_scene_is_refused():
    env = gym.make(cage_env.ENV_ID, object_set="train")
    same = gym.make(cage_env.ENV_ID, object_set="train", obs_mode="depth_m")
    other = gym.make(cage_env.ENV_ID, object_set="test", obs_mode="depth_m")
    agent = OracleAgent()
    recs = run_episodes(agent, env, [1], view_env=same)
    assert len(recs) == 1
    with pytest.raises(ValueError, match="view_env shows another scene than env on seed 1"):
        run_episodes(agent, env, [1], view_env=other)
    for e in (env, same, other):
        e.close()


@pytest.mark.parametrize(("k", "n"), [(60, 50), (-1, 10), (2.5, 10), (5, 0)])
def test_wilson_interval_refuses_impossible_counts(k, n):
    with pytest.raises(ValueError, match=r"successes must be an integer in \[0, n\]"):
        wilson_interval(k, n)


def test_sb3_agent_reads_its_algorithm_from_the_zip_and_wants_uint8(tmp_path):
    """A PPO model under a path that says "sac", without the config.yml beside it, was
    loaded as SAC and refused with a misleading message; heights in [0, 1] were read as 0."""
    import shutil

    from agents import SB3Agent
    from agents.train import TrainConfig, train

    cfg = TrainConfig(
        algo="ppo", timesteps=64, n_envs=1, seed=0, out_dir=str(tmp_path / "run"),
        eval_freq=32, eval_episodes=1, progress_bar=False,
    )  # fmt: skip
    model = train(cfg).model_path
    moved = tmp_path / "ppo_vs_sac" / "model.zip"
    moved.parent.mkdir()
    shutil.copy(model, moved)
    agent = SB3Agent.load(moved)
    assert agent.name == "ppo"
    obs = np.zeros((64, 64, 1), np.uint8)
    np.testing.assert_array_equal(agent.act(obs[..., 0], {}), agent.act(obs, {}))
    with pytest.raises(ValueError, match="needs the env's uint8 observation"):
        agent.act(obs.astype(np.float32), {})
    text = tmp_path / "text" / "model.zip"
    text.parent.mkdir()
    text.write_text("not a zip")
    with pytest.raises(ValueError, match="is not a readable SB3 model"):
        SB3Agent.load(text)


@pytest.mark.parametrize(
    ("params", "match"),
    [
        (["steps:-5"], "steps must be an integer >= 1, got -5"),
        (["lr:fast"], "lr must be a finite number > 0, got 'fast'"),
        (["objects:0"], "objects must be an integer >= 1, got 0"),
        (["complete_weight:true"], "complete_weight must be a finite number >= 0, got True"),
    ],
)
def test_a_recipe_refuses_bad_numbers_before_any_work(params, match):
    """They were accepted, and the run died in torch after its labels had been made."""
    from agents.paths import HYPERPARAMS
    from agents.scorer.train import ScorerRecipe, load_recipe, parse_params

    with pytest.raises(ValueError, match=f"scorer.yml: {match}"):
        load_recipe(HYPERPARAMS / "scorer.yml", ScorerRecipe, parse_params(params))


def test_yaml_exponents_without_a_dot_are_numbers_and_every_shipped_recipe_loads():
    from agents.paths import HYPERPARAMS
    from agents.scorer.actor import ActorRecipe
    from agents.scorer.train import ScorerRecipe, load_recipe, parse_params

    assert parse_params(["lr:1e-3"]) == {"lr": "1e-3"}  # yaml 1.1: a string
    r = load_recipe(HYPERPARAMS / "scorer.yml", ScorerRecipe, parse_params(["lr:1e-3"]))
    assert r.lr == 0.001
    for name in ("scorer", "scorer_wide"):
        load_recipe(HYPERPARAMS / f"{name}.yml", ScorerRecipe)
    for name in ("actor", "actor_wide", "actor_labels"):
        load_recipe(HYPERPARAMS / f"{name}.yml", ActorRecipe)
    with pytest.raises(ValueError, match="temperature must be a finite number > 0"):
        ActorRecipe(temperature=0.0)
    from agents.scorer.choice import ChooserRecipe  # the three recipes take the same numbers

    for cls in (ScorerRecipe, ActorRecipe, ChooserRecipe):
        assert cls(steps=np.int64(100)).steps == 100
        with pytest.raises(ValueError, match="steps must be an integer >= 1"):
            cls(steps=0)


def test_the_training_commands_refuse_a_negative_seed(capsys):
    """numpy's generators refuse it, after labelling and a first training phase had run."""
    from agents.scorer.train import main

    with pytest.raises(SystemExit) as exit_:
        main(["--model", "scorer", "--seed", "-1"])
    assert exit_.value.code == 2 and "must be an integer >= 0" in capsys.readouterr().err


def _commands():
    """Each training command's ``main`` and what its ``--out`` names (a folder or a file)."""
    from agents.scorer import finetune, labels
    from agents.scorer import train as scorer_train
    from agents.supervised import dataset
    from agents.supervised import train as supervised_train
    from agents.train import main as sb3_main

    return [
        (scorer_train.main, ["--model", "scorer"], "folder"),
        (finetune.main, ["--actor", "models/actor/seed0.pt"], "folder"),
        (sb3_main, [], "folder"),
        (supervised_train.main, ["--data", "data/none.npz"], "file"),
        (labels.main, [], "file"),
        (dataset.main, [], "file"),
    ]


@pytest.mark.parametrize("which", range(6))
def test_the_training_commands_refuse_their_out_and_device_before_any_work(
    which, tmp_path, capsys, monkeypatch
):
    """``agents.scorer.train --out /etc/passwd`` labelled for minutes and would have lost its
    model at the save; ``--device gpu`` was torch's RuntimeError with a traceback. Every
    command now refuses both at its parse (exit code 2), before any label or step."""
    import agents.scorer.labels as labels_module

    def no_work(*args, **kwargs):
        raise AssertionError("work started before --out was checked")

    monkeypatch.setattr(labels_module, "make_labels", no_work)
    main, args, kind = _commands()[which]
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    bad = a_file if kind == "folder" else tmp_path / "d.npz"  # the .npz savers' own name
    if kind == "file":
        bad.mkdir()
    for argv, match in (
        ([*args, "--out", str(bad)], f"is a {'file' if kind == 'folder' else 'folder'}"),
        ([*args, "--out", str(a_file / "below")], "cannot be made: .* is a file, not a folder"),
    ):
        with pytest.raises(SystemExit) as exit_:
            main(argv)
        assert exit_.value.code == 2 and re.search(match, capsys.readouterr().err), argv
    if which in (0, 1, 2, 3):  # the commands that train take --device
        with pytest.raises(SystemExit) as exit_:
            main([*args, "--device", "gpu"])
        err = capsys.readouterr().err
        assert exit_.value.code == 2 and "device must be 'auto' or a torch device" in err


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(device="gpu"), "device must be 'auto' or a torch device"),
        (dict(num_threads=0), "num_threads must be an integer >= 1, got 0"),
        (dict(num_threads=1.7), "num_threads must be an integer >= 1, got 1.7"),
        (dict(num_threads=True), "num_threads must be an integer >= 1, got True"),
    ],
)
def test_the_actor_agent_refuses_a_bad_device_or_thread_count(kw, match):
    """0 threads was torch's RuntimeError, 1.7 one thread, True taken; "gpu" torch's error."""
    with pytest.raises(ValueError, match=match):
        SupervisedAgent(_actor(), **kw)


def test_an_agent_given_a_seed_for_its_rng_says_so_when_made():
    """``rng=0`` was taken and failed at the first act with an AttributeError."""
    from agents.scorer.checked import CheckedScorerAgent

    for make in (
        lambda: ScorerCEMAgent(ScorerNet(width=4, embed=8), rng=0),
        lambda: CheckedScorerAgent(ScorerNet(width=4, embed=8), rng=0),
        lambda: TriangleHeuristicAgent(rng=0),
    ):
        with pytest.raises(ValueError, match=r"rng must be a numpy.random.Generator .* got int"):
            make()


def test_the_cleared_actor_takes_numpy_metres_and_refuses_text():
    """``clearance_m=np.float32(0.002)`` was refused, unlike every other metres setting."""
    from agents.scorer.cleared import ClearedActorAgent

    c = ClearedActorAgent(_actor(), clearance_m=np.float32(0.002)).clearance_m
    assert type(c) is float and c == pytest.approx(0.002)
    with pytest.raises(ValueError, match=r"clearance_m must be a finite number of metres"):
        ClearedActorAgent(_actor(), clearance_m="0.002")


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("ThreeFingerCage-v0: [unclosed", "is not readable yaml"),
        ("3", r"has no 'ThreeFingerCage-v0' mapping \(it holds int\)"),
        ("other-v0: {n_envs: 1}", r"no 'ThreeFingerCage-v0' mapping \(it holds \['other-v0'\]\)"),
    ],
)
def test_hyperparameter_files_that_are_not_a_recipe(tmp_path, text, match):
    from agents.scorer.train import ScorerRecipe, load_recipe
    from agents.train import load_hyperparams

    bad = tmp_path / "bad.yml"
    bad.write_text(text)
    for call in (lambda: load_hyperparams("ppo", bad), lambda: load_recipe(bad, ScorerRecipe)):
        with pytest.raises(ValueError, match=match):
            call()


def test_finetune_names_a_mistyped_key_before_its_validation_episodes(tmp_path, monkeypatch):
    from agents.paths import HYPERPARAMS
    from agents.scorer import finetune as ft
    from agents.supervised.policy import save_placement_net

    actor = save_placement_net(_actor(), tmp_path / "actor.pt")
    hp = (HYPERPARAMS / "ppo_finetune.yml").read_text().replace("learning_rate:", "learning_rat:")
    (tmp_path / "hp.yml").write_text(hp)
    monkeypatch.setattr(ft, "_success", lambda *a: pytest.fail("validation ran first"))
    with pytest.raises(ValueError, match=r"hp.yml: unknown keys \['learning_rat'\]"):
        ft.finetune(actor, seed=0, hyperparams=tmp_path / "hp.yml")


def test_the_actor_says_when_it_places_fingers_on_an_empty_image():
    agent = SupervisedAgent(_actor())
    empty = np.zeros((64, 64, 1), np.uint8)
    a = agent.act(empty, {})
    assert a.shape == (6,) and "no object seen in the image" in agent.last_decision.note
    square = empty.copy()
    square[24:40, 24:40] = 60
    agent.act(square, {})
    assert agent.last_decision is None


def test_the_privileged_oracle_needs_an_info_dict():
    from agents.oracle import PrivilegedOracleAgent

    with pytest.raises(ValueError, match=r"needs info\['object_polygon'\]"):
        PrivilegedOracleAgent().act(np.zeros((64, 64, 1), np.uint8), None)


# ------------------------------------------------------------ settings checked when made
_TINY = dict(width=8, embed=16)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(sigma_m=True), "sigma_m must be a finite number > 0 metres, got True"),
        (dict(refine_clearance_m=True), "refine_clearance_m must be a finite number >= 0"),
        (dict(refine_sigma_m="0.002"), "refine_sigma_m must be a finite number > 0 metres"),
        (dict(refine_rounds=2.5), "refine_rounds must be an integer >= 0, got 2.5"),
        (dict(candidates=True), "candidates must be an integer in"),
        (dict(samples=True), "samples must be an integer >= 1, got True"),
        (dict(fallback_below=True, fallback_competes=True), "fallback_below must be None"),
        (
            dict(fallback_below=0.5, fallback_competes=True, compete_lead=True),
            r"compete_lead must be a number in \[0, 1\)",
        ),
        (dict(iterations=3.9), "iterations must be an integer >= 1, got 3.9"),
        (dict(population="256"), "population must be an integer >= 1"),
        (dict(push_px="0.15"), r"push_px must be a number of pixels in \[0, 5\]"),
        (dict(planner_sigma_m=True), "planner_sigma_m must be a finite number > 0 metres"),
    ],
)
def test_the_checked_agent_refuses_bools_text_and_fractions_as_settings(kw, match):
    """``sigma_m=True`` was a 1 m check, ``candidates=True`` one candidate, and 3.9
    iterations were 3; numpy's own numbers still work (below)."""
    from agents.scorer.checked import CheckedScorerAgent

    with pytest.raises(ValueError, match=match):
        CheckedScorerAgent(ScorerNet(**_TINY), **kw)


def test_the_checked_agent_takes_numpy_numbers_and_whole_floats():
    from agents.scorer.checked import CheckedScorerAgent

    a = CheckedScorerAgent(
        ScorerNet(**_TINY),
        sigma_m=np.float32(0.002),
        refine_rounds=6.0,
        iterations=np.int64(2),
        candidates=16.0,
        compete_samples=64.0,
    )
    assert (a.refine_rounds, a.iterations, a.candidates, a.compete_samples) == (6, 2, 16, 64)
    assert isinstance(a.sigma_m, float) and isinstance(a.candidates, int)
    assert a.refine_sigma_m == a.sigma_m == float(np.float32(0.002))
    for bad in (np.array([0.5, 0.6]), np.array([np.inf]), "inf"):  # numpy's own errors before
        with pytest.raises(ValueError, match="fallback_below must be None"):
            CheckedScorerAgent(ScorerNet(**_TINY), fallback_below=bad, fallback_competes=True)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        (dict(clearance_m=True), "clearance_m must be a finite number >= 0 metres"),
        (dict(sigma_m=True), "sigma_m must be a finite number > 0 metres"),
        (dict(fallback_points=3.9), "fallback_points must be an integer >= 3, got 3.9"),
        (dict(max_points="64"), "max_points must be an integer >= 3"),
    ],
)
def test_planner_options_refuse_bools_text_and_fractions(kw, match):
    from agents.oracle import PlannerOptions

    with pytest.raises(ValueError, match=match):
        PlannerOptions(**kw)


def test_planner_options_store_plain_numbers():
    """numpy numbers and whole floats are stored as Python numbers, so that the options'
    ``asdict`` (which ``experiments.compare`` writes as JSON) serialises."""
    import json
    from dataclasses import asdict

    from agents.oracle import PlannerOptions

    o = PlannerOptions(sigma_m=np.array(0.002), clearance_m=np.float32(0.001), max_points=64.0)
    assert json.loads(json.dumps(asdict(o)))["max_points"] == 64
    assert type(o.sigma_m) is float and type(o.max_points) is int


def test_the_actor_agent_refuses_a_text_or_bool_inflation():
    for inflate in ("0.1", True):
        with pytest.raises(ValueError, match=r"inflate must be a fraction in \(-0.5, 2\)"):
            SupervisedAgent(_actor(), inflate=inflate)


def test_a_height_image_cast_to_float_is_refused_not_read_as_an_empty_scene(episode):
    """Read as metres, a uint8 height image cast to float put the object tens of metres under
    the table, and every perceiving agent took it for an empty scene (the fallback action).
    The env's depth ends at the camera's far plane (5 m): past it, a ValueError."""
    from agents.scorer.checked import CheckedScorerAgent
    from agents.scorer.checked_actor import CheckedActorAgent
    from agents.scorer.cleared import ClearedActorAgent

    obs, info = episode
    heights = _heights(obs, info)
    assert heights.max() > 5  # the object stands in it
    cast = heights.astype(np.float32)
    for agent in (
        CheckedScorerAgent(ScorerNet(**_TINY), rng=np.random.default_rng(0), candidates=2),
        ClearedActorAgent(_actor()),
        CheckedActorAgent(_actor()),
    ):
        with pytest.raises(ValueError, match=r"metres in \[0, 5\] .* got values up to \d+"):
            agent.act(cast, info)
        agent.act(heights, info)  # the same image as the env gives it is read
        agent.act(obs, info)  # and so is the depth
    # at the far plane, missing readings (NaN, inf, 0, negative) and an empty table: read
    edge = np.where(np.isfinite(obs), obs, 0.0).astype(np.float64)
    edge[0, 0], edge[0, 1], edge[0, 2], edge[0, 3] = 5.0, np.nan, np.inf, -1.0
    np.testing.assert_array_equal(depth_metres(edge)[0, :4], [5.0, np.nan, np.inf, -1.0])
    np.testing.assert_array_equal(OracleAgent().act(np.zeros_like(obs), info), FALLBACK_ACTION)
    with pytest.raises(ValueError, match="got values up to 5.01"):
        depth_metres(np.where(np.isfinite(edge), edge, 0.0) + (edge == 5.0) * 0.01)


def test_the_hybrids_planner_plans_at_its_own_sigma(episode):
    """``planner_sigma_m`` is the fallback planner's robust sigma: on a fallback the hybrid
    takes exactly the depth oracle's plan at that sigma."""
    from agents.scorer.checked import CheckedScorerAgent

    obs, info = episode
    plans = []
    for sigma in (0.0016, None):
        agent = CheckedScorerAgent(
            ScorerNet(**_TINY),
            rng=np.random.default_rng(0),
            refine_rounds=0,
            samples=2,
            fallback_below=1.0,
            planner_sigma_m=sigma,
        )
        action = agent.act(obs, info)
        assert agent.fallbacks == 1 and agent.planner_wins == 1, agent.last_decision.note
        oracle = OracleAgent() if sigma is None else OracleAgent(sigma_m=sigma)
        np.testing.assert_array_equal(action, oracle.act(obs, info))
        plans.append(action)
    assert not np.array_equal(*plans)  # the two sigmas plan differently on this episode
