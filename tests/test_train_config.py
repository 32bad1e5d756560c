"""``TrainConfig`` is the command line of ``python -m agents.train`` (issue 12, section 4):
every option is a field, its default the field's default, and each flag sets its field only."""

from __future__ import annotations

import dataclasses

import pytest

from agents import train as T
from agents.cli import cli_field, dataclass_from_args, dataclass_parser
from agents.train import TrainConfig
from analytic.checks import positive_int


def _default(f: dataclasses.Field):
    return f.default if f.default is not dataclasses.MISSING else f.default_factory()


def test_every_cli_default_is_the_dataclass_default(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    parser = TrainConfig.parser()
    for f in dataclasses.fields(TrainConfig):
        assert parser.get_default(f.name) == _default(f), f.name
    assert parser.parse_args([]).__dict__ == {
        f.name: _default(f) for f in dataclasses.fields(TrainConfig)
    }
    assert TrainConfig.from_argv([]) == TrainConfig()
    seen = []
    monkeypatch.setattr(
        T, "train", lambda cfg: seen.append(cfg) or T.TrainResult(None, None, 0, {})
    )
    T.main([])
    assert seen == [TrainConfig()]


#: One flag for each field, with a value other than the default: (argv, field, value).
FLAGS = [
    (["--algo", "sac"], "algo", "sac"),
    (["--timesteps", "64"], "timesteps", 64),
    (["--n-envs", "3"], "n_envs", 3),
    (["--seed", "7"], "seed", 7),
    (
        ["--env-kwargs", "object_set:test", "finger_radius_m=0.004"],
        "env_kwargs",
        {"object_set": "test", "finger_radius_m": 0.004},
    ),
    (["--device", "cpu"], "device", "cpu"),
    (["--hyperparams", "mine.yml"], "hyperparams", "mine.yml"),
    (["--out", "elsewhere"], "out_dir", "elsewhere"),
    (["--eval-freq", "10"], "eval_freq", 10),
    (["--eval-episodes", "3"], "eval_episodes", 3),
    (["--no-progress-bar"], "progress_bar", False),
    (["--vec-env", "dummy"], "vec_env", "dummy"),
]


def test_every_field_has_a_flag_test():
    assert sorted(name for _, name, _ in FLAGS) == sorted(
        f.name for f in dataclasses.fields(TrainConfig)
    )


@pytest.mark.parametrize("argv, name, value", FLAGS, ids=[a[0] for a, _, _ in FLAGS])
def test_each_flag_overrides_its_field_only(argv, name, value, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    cfg = TrainConfig.from_argv(argv)
    expected = TrainConfig(**{name: value})  # every other field at its default
    assert cfg == expected
    assert getattr(cfg, name) != getattr(TrainConfig(), name)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--eval-freq", "0"], "argument --eval-freq: must be a positive integer (>= 1), got '0'"),
        (["--vec-env", "threads"], "argument --vec-env: invalid choice: 'threads'"),
        (["--algo", "dqn"], "argument --algo: invalid choice: 'dqn'"),
        (["--env-kwargs", "oops"], "argument --env-kwargs: --env-kwargs entries must be key:value"),
        (["--seed", "x"], "argument --seed: invalid int value: 'x'"),
    ],
)
def test_bad_values_are_argparse_errors(argv, message, capsys):
    with pytest.raises(SystemExit) as err:
        TrainConfig.from_argv(argv)
    assert err.value.code == 2
    assert message in capsys.readouterr().err


def test_the_dataclass_checks_what_the_cli_checks():
    for kw, match in [
        (dict(eval_freq=0), "eval_freq"),
        (dict(eval_episodes=0), "eval_episodes"),
        (dict(timesteps=0), "timesteps"),
        (dict(vec_env="threads"), "vec_env"),
    ]:
        with pytest.raises(ValueError, match=match):
            TrainConfig(**kw)


def test_dataclass_parser_reads_types_flags_and_switches():
    @dataclasses.dataclass(frozen=True)
    class Run:
        steps: int = cli_field(100, type=positive_int, help="env steps")
        rate: float | None = cli_field(None, help="a rate")
        quiet: bool = cli_field(False, help="no output")
        name: str = cli_field("a", flag="--label", help="a label")
        hidden: int = 5  # no cli_field: not an option

    ap = dataclass_parser(Run)
    run = dataclass_from_args(Run, ap.parse_args(["--rate", "0.5", "--quiet", "--label", "b"]))
    assert run == Run(steps=100, rate=0.5, quiet=True, name="b", hidden=5)
    assert "--hidden" not in ap.format_help()

    @dataclasses.dataclass(frozen=True)
    class Untyped:
        mapping: dict = cli_field(default_factory=dict, help="needs a type=")

    with pytest.raises(ValueError, match="needs a type="):
        dataclass_parser(Untyped)
