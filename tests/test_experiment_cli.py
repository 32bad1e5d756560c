"""Every experiment refuses a bad number or an --out it cannot write at its parse (argparse's
exit, code 2, with the option named), before any of its work: a negative seed, a count of
0, a NaN length, a file where a folder goes and the reverse."""

from __future__ import annotations

import argparse
import importlib

import pytest


class Parsed(Exception):
    """Raised in place of the command's work once its options parse."""


@pytest.fixture
def parse_only(monkeypatch):
    """Stop every command right after a parse that succeeds (raising :class:`Parsed` with
    the options), so that a type that stopped refusing fails here instead of running the
    experiment."""
    real = argparse.ArgumentParser.parse_args

    def parse_args(self, args=None, namespace=None):
        raise Parsed(real(self, args, namespace))

    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", parse_args)


#: (module, arguments, the option the message names, what the message says)
BAD = [
    ("robustness", ["--objects", "0"], "--objects", "positive integer"),
    ("robustness", ["--samples", "-1"], "--samples", "positive integer"),
    ("robustness", ["--finger-radius", "nan"], "--finger-radius", "finite number >= 0"),
    ("robustness", ["--clearance", "-1"], "--clearance", "finite number >= 0"),
    ("robustness", ["--seed", "-1"], "--seed", "integer >= 0"),
    ("thresholds", ["--width", "0"], "--width", "positive integer"),
    ("thresholds", ["--seed", "-3"], "--seed", "integer >= 0"),
    ("table1", ["--seed", "-1"], "--seed", "integer >= 0"),
    ("physics", ["--seed", "-1"], "--seed", "integer >= 0"),
    ("bench_evaluator", ["--seed", "-1"], "--seed", "integer >= 0"),
    ("bench_planner", ["--seed", "-1"], "--seed", "integer >= 0"),
    ("bench_catalogue", ["--object-seed", "-1"], "--object-seed", "integer >= 0"),
    ("compare", ["--seed", "-1"], "--seed", "integer >= 0"),
    ("fallback_tradeoff", ["--episodes", "0"], "--episodes", "positive integer"),
    ("best_of_hypotheses", ["--episodes", "0"], "--episodes", "positive integer"),
    ("kernel_outputs", ["--objects", "0"], "--objects", "positive integer"),
    ("bench_before", ["--rounds", "0"], "--rounds", "positive integer"),
    ("label_sets", ["--episodes", "0"], "--episodes", "positive integer"),
    ("tune_actor", ["--episodes", "0"], "--episodes", "positive integer"),
    ("perception_error", ["--episodes", "0"], "--episodes", "positive integer"),
    ("bench_planner", ["--objects", "0"], "--objects", "positive integer"),
    ("physics", ["--per-set", "0"], "--per-set", "positive integer"),
    ("physics", ["--finger-radius-mm", "inf"], "--finger-radius-mm", "finite number > 0"),
    ("physics", ["--friction", "-0.1"], "--friction", "finite number >= 0"),
    ("object_sets", ["--workers", "0"], "--workers", "positive integer"),
    ("label_sets", ["--seeds", "0"], "--seeds", "positive integer"),
    ("tune_actor", ["--consensus", "nan"], "--consensus", "finite number > 0"),
    ("rotation_range_accuracy", ["--cases", "0"], "--cases", "positive integer"),
    ("rotation_range_accuracy", ["--seed", "-1"], "--seed", "integer >= 0"),
    ("margin_resolution", ["--cages", "0"], "--cages", "positive integer"),
    ("margin_resolution", ["--seed", "-1"], "--seed", "integer >= 0"),
    ("kernel_cache_race", ["--rounds", "0"], "--rounds", "positive integer"),
    ("kernel_cache_race", ["--seconds", "nan"], "--seconds", "finite number > 0"),
]


@pytest.mark.parametrize(("module", "args", "option", "says"), BAD, ids=lambda v: str(v))
def test_a_bad_number_is_refused_at_the_parse(module, args, option, says, capsys, parse_only):
    main = importlib.import_module(f"experiments.{module}").main
    with pytest.raises(SystemExit) as exit_:
        main(args)
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert f"argument {option}: must be a" in err and says in err


FOLDER_OUT = [
    "compare",
    "physics",
    "refine_margin",
    "label_sets",
    "demo_evaluator",
    "table1",
    "robustness",
    "bench_env",
    "object_sets",
    "tune_actor",
    "kernel_cache_race",
    "rotation_range_accuracy",
    "margin_resolution",
]


@pytest.mark.parametrize("module", FOLDER_OUT)
def test_an_out_folder_that_is_a_file_is_refused_at_the_parse(module, tmp_path, capsys, parse_only):
    blocker = tmp_path / "a_file"
    blocker.write_text("keep me")
    main = importlib.import_module(f"experiments.{module}").main
    for out, says in (
        (blocker, "is a file; a folder is written there"),
        (blocker / "sub", "cannot be made"),
    ):
        with pytest.raises(SystemExit) as exit_:
            main(["--out", str(out)])
        assert exit_.value.code == 2
        assert f"argument --out: {out}" in (err := capsys.readouterr().err) and says in err
    assert blocker.read_text() == "keep me"


def test_the_perception_tables_out_is_a_file_not_a_folder(tmp_path, capsys, parse_only):
    from experiments.perception_error import main

    with pytest.raises(SystemExit) as exit_:
        main(["--smoke", "--out", str(tmp_path)])
    assert exit_.value.code == 2
    assert "is a folder; a file is written there" in capsys.readouterr().err


#: (module, arguments) that must still parse: zero where zero is allowed, huge seeds, an
#: existing folder, a folder to be made, a symbolic link to a folder
GOOD = [
    ("robustness", ["--seed", "0", "--clearance", "0", "--finger-radius", "0"]),
    ("compare", ["--seed", "1" + "0" * 30]),
    ("physics", ["--friction", "0", "--stress", "0", "--finger-radius-mm", "1.5"]),
    ("bench_planner", ["--objects", "1", "--seed", "0"]),
    ("label_sets", ["--episodes", "1", "--seeds", "1", "--workers", "1"]),
    ("perception_error", ["--episodes", "1"]),
]


@pytest.mark.parametrize(("module", "args"), GOOD, ids=lambda v: str(v)[:40])
def test_good_options_still_parse(module, args, parse_only):
    main = importlib.import_module(f"experiments.{module}").main
    with pytest.raises(Parsed):
        main(args)


@pytest.mark.parametrize("module", FOLDER_OUT)
def test_an_existing_new_or_linked_out_folder_parses(module, tmp_path, parse_only):
    main = importlib.import_module(f"experiments.{module}").main
    (tmp_path / "real").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "real")
    for out in (tmp_path / "real", tmp_path / "new" / "deeper", tmp_path / "link"):
        with pytest.raises(Parsed) as parsed:
            main(["--out", str(out)])
        assert str(parsed.value.args[0].out) == str(out)


@pytest.mark.parametrize("module", ["robustness", "object_sets", "bench_planner", "table1"])
def test_a_default_out_is_not_checked_where_a_run_never_writes_it(
    module, tmp_path, monkeypatch, parse_only
):
    (tmp_path / "results").write_text("a file where the default folder would be")
    monkeypatch.chdir(tmp_path)
    main = importlib.import_module(f"experiments.{module}").main
    with pytest.raises(Parsed):
        main([])
