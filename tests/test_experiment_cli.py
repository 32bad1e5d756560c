"""Every experiment refuses a bad number or an --out it cannot write at its parse (argparse's
exit, code 2, with the option named), before any of its work: a negative seed, a count of
0, a NaN length, a file where a folder goes and the reverse."""

from __future__ import annotations

import importlib

import pytest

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
]


@pytest.mark.parametrize(("module", "args", "option", "says"), BAD, ids=lambda v: str(v))
def test_a_bad_number_is_refused_at_the_parse(module, args, option, says, capsys):
    main = importlib.import_module(f"experiments.{module}").main
    with pytest.raises(SystemExit) as exit_:
        main(args)
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert f"argument {option}: must be a" in err and says in err


FOLDER_OUT = [
    "compare",
    "refine_margin",
    "label_sets",
    "demo_evaluator",
    "table1",
    "robustness",
    "bench_env",
    "object_sets",
    "tune_actor",
]


@pytest.mark.parametrize("module", FOLDER_OUT)
def test_an_out_folder_that_is_a_file_is_refused_at_the_parse(module, tmp_path, capsys):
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


def test_the_perception_tables_out_is_a_file_not_a_folder(tmp_path, capsys):
    from experiments.perception_error import main

    with pytest.raises(SystemExit) as exit_:
        main(["--smoke", "--out", str(tmp_path)])
    assert exit_.value.code == 2
    assert "is a folder; a file is written there" in capsys.readouterr().err
