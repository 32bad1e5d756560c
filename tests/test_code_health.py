"""Defects found by trying bad input on the agents and the scripts (issue 12, section 5).

Corrupt model files give one clear ``ValueError`` naming the file; bad counts on the command
line are argparse errors (exit code 2); training never writes into the committed ``models/``
unless told to; the hyperparameter files ship with the package; smoke modes do not rely on
``assert``.
"""

from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
import zipfile
from importlib import resources
from pathlib import Path

import pytest

torch = pytest.importorskip("torch")
torch.set_num_threads(1)

REPO = Path(__file__).resolve().parents[1]


# ---------------------------------------------------------------------------- model files
def _bad_files(tmp_path: Path) -> dict[str, Path]:
    """Files that are not a saved model: empty, corrupt, a directory, a wrong payload."""
    empty = tmp_path / "empty.pt"
    empty.touch()
    corrupt = tmp_path / "corrupt.pt"
    corrupt.write_bytes(b"\x80\x04not a pickle at all" * 8)
    folder = tmp_path / "folder.pt"
    folder.mkdir()
    return {"empty": empty, "corrupt": corrupt, "directory": folder}


def test_placement_net_loader_names_the_bad_file(tmp_path):
    from agents.supervised import PlacementNet, SupervisedAgent
    from agents.supervised.policy import load_placement_net, save_placement_net

    files = _bad_files(tmp_path)
    wrong = tmp_path / "wrong.pt"
    torch.save({"weights": [1, 2, 3]}, wrong)
    tensor = tmp_path / "tensor.pt"
    torch.save(torch.zeros(3), tensor)
    other = save_placement_net(PlacementNet(width=8, features_dim=16), tmp_path / "w8.pt")
    blob = torch.load(other, weights_only=False)
    blob["config"]["width"] = 9  # the weights no longer fit the architecture
    mismatch = tmp_path / "mismatch.pt"
    torch.save(blob, mismatch)
    expected = "expected a .pt file written by agents.supervised.policy.save_placement_net"
    cases = {**files, "wrong keys": wrong, "tensor": tensor, "mismatch": mismatch}
    why = {
        "empty": "is empty",
        "corrupt": "unreadable: UnpicklingError",
        "directory": "is a directory",
        "wrong keys": r"holds a dict with keys \['weights'\]",
        "tensor": "holds a Tensor",
        "mismatch": "do not fit PlacementNet",
    }
    for kind, path in cases.items():
        for load in (load_placement_net, SupervisedAgent):
            with pytest.raises(ValueError, match=re.escape(str(path))) as err:
                load(path)
            assert expected in str(err.value), kind
            assert re.search(why[kind], str(err.value)), (kind, str(err.value))
    with pytest.raises(ValueError, match="no placement network at"):
        SupervisedAgent(tmp_path / "missing.pt")
    with pytest.raises(ValueError, match="net must be a PlacementNet or the path"):
        SupervisedAgent(42)
    assert isinstance(load_placement_net(other), PlacementNet)  # a good file still loads


def test_sb3_loader_names_the_bad_file(tmp_path):
    pytest.importorskip("stable_baselines3")
    from agents.rl_policy import SB3Agent

    files = _bad_files(tmp_path)
    not_sb3 = tmp_path / "other.zip"
    with zipfile.ZipFile(not_sb3, "w") as z:
        z.writestr("readme.txt", "not a model")
    expected = "expected the model.zip that `python -m agents.train` writes"
    why = {
        "empty": "is empty",
        "corrupt": "not a readable SB3 model (BadZipFile",  # no algorithm to read in it
        "directory": "is a directory",
        "zip": "not a readable SB3 model (KeyError",
    }
    for kind, path in {**files, "zip": not_sb3}.items():
        with pytest.raises(ValueError, match=re.escape(str(path))) as err:
            SB3Agent.load(path)
        assert expected in str(err.value) and why[kind] in str(err.value), (kind, err.value)
    run = tmp_path / "run"
    run.mkdir()
    (run / "model.zip").write_bytes(b"")
    with pytest.raises(ValueError, match=re.escape(f"did you mean {run / 'model.zip'}")):
        SB3Agent.load(run)
    (run / "config.yml").write_text("algo: [unclosed\n")
    (run / "model.zip").write_bytes(b"PK junk")
    with pytest.raises(ValueError, match="config.yml.*not readable yaml"):
        SB3Agent.load(run / "model.zip")


# ---------------------------------------------------------------------------- command lines
def _argparse_exit(main, argv, capsys) -> str:
    with pytest.raises(SystemExit) as err:
        main(argv)
    assert err.value.code == 2, argv
    return capsys.readouterr().err


@pytest.mark.parametrize(
    "argv",
    [
        ["--timesteps", "0"],
        ["--n-envs", "0"],
        ["--timesteps", "-5"],
        ["--n-envs", "-1"],
        ["--eval-episodes", "0"],
        ["--timesteps", "1.5"],
    ],
)
def test_train_cli_rejects_non_positive_counts(argv, capsys, monkeypatch):
    import agents.train as T

    monkeypatch.setattr(T, "train", lambda cfg: pytest.fail("train must not start"))
    err = _argparse_exit(T.main, argv, capsys)
    assert f"argument {argv[0]}: must be a positive integer (>= 1), got '{argv[1]}'" in err


@pytest.mark.parametrize(
    "argv", [["--epochs", "0"], ["--batch-size", "-3"], ["--lr", "0"], ["--max-seconds", "nan"]]
)
def test_supervised_train_cli_rejects_non_positive_values(argv, capsys):
    from agents.supervised.train import main

    err = _argparse_exit(main, ["--data", "no/such.npz", *argv], capsys)
    assert f"argument {argv[0]}: must be a" in err and repr(argv[1]) in err


@pytest.mark.parametrize("argv", [["--episodes", "0"], ["--episodes", "-2"]])
def test_compare_cli_rejects_non_positive_episodes(argv, capsys):
    from experiments.compare import main

    err = _argparse_exit(main, ["--smoke", *argv], capsys)
    assert f"argument --episodes: must be a positive integer (>= 1), got '{argv[1]}'" in err


def test_train_cli_exit_code_in_a_real_process():
    out = subprocess.run(
        [sys.executable, "-m", "agents.train", "--n-envs", "0"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 2, out.stderr
    assert "argument --n-envs: must be a positive integer" in out.stderr
    assert "Traceback" not in out.stderr


# ---------------------------------------------------------------------------- outputs
def test_train_output_defaults_to_runs_per_algorithm(tmp_path, monkeypatch):
    from agents.train import TrainConfig

    monkeypatch.chdir(tmp_path)
    for algo in ("ppo", "sac"):
        out = Path(TrainConfig(algo=algo).out_dir)
        assert out == tmp_path / "runs" / algo  # from the working directory, per algorithm
        assert REPO / "models" not in out.parents
    assert Path(TrainConfig(out_dir="mine").out_dir) == tmp_path / "mine"
    assert Path(TrainConfig(algo="sac", out_dir="x/{algo}").out_dir) == tmp_path / "x" / "sac"
    assert TrainConfig(out_dir=None).out_dir is None
    explicit = TrainConfig(out_dir=str(REPO / "models" / "ppo"))  # only when asked
    assert Path(explicit.out_dir) == REPO / "models" / "ppo"


def test_train_cli_default_output_follows_the_algorithm(tmp_path, monkeypatch):
    import agents.train as T

    seen = []
    monkeypatch.setattr(
        T, "train", lambda cfg: seen.append(cfg) or T.TrainResult(None, None, 0.0, {})
    )
    monkeypatch.chdir(tmp_path)
    T.main(["--algo", "sac", "--timesteps", "8"])
    T.main(["--algo", "ppo", "--out", "elsewhere"])
    assert [Path(c.out_dir) for c in seen] == [tmp_path / "runs" / "sac", tmp_path / "elsewhere"]


def test_supervised_cli_default_output_is_not_the_committed_model(tmp_path, monkeypatch):
    from agents.supervised import train as S

    saved = []
    fake = S.TrainResult(net=None, train_loss=0.0, val_loss=0.0, epochs=1, seconds=0.0)
    monkeypatch.setattr(
        S.PlacementDataset,
        "load",
        staticmethod(lambda path: type("D", (), {"meta": {}, "__len__": lambda self: 2})()),
    )
    monkeypatch.setattr(S, "train_placement", lambda ds, **kw: fake)
    monkeypatch.setattr(
        S, "save_placement_net", lambda net, out, extra: saved.append(out) or Path(out)
    )
    monkeypatch.chdir(tmp_path)
    S.main(["--data", "x.npz", "--device", "cpu"])
    S.main(["--data", "x.npz", "--device", "cpu", "--out", "models/supervised.pt"])
    assert saved == ["runs/supervised.pt", "models/supervised.pt"]  # the second: asked for


# ---------------------------------------------------------------------------- packaging
def test_hyperparams_are_found_through_importlib_resources():
    from agents.train import hyperparams_file, load_hyperparams

    for algo in ("ppo", "sac"):
        res = resources.files("agents").joinpath("hyperparams", f"{algo}.yml")
        assert res.is_file(), algo
        assert str(hyperparams_file(algo)) == str(res)
        assert load_hyperparams(algo)["policy"] == "CnnPolicy"
    with pytest.raises(ValueError, match="algo must be one of"):
        hyperparams_file("dqn")


def test_pyproject_declares_the_hyperparams_as_package_data():
    tomllib = pytest.importorskip("tomllib")
    cfg = tomllib.loads((REPO / "pyproject.toml").read_text())
    data = cfg["tool"]["setuptools"]["package-data"]["agents"]
    assert "hyperparams/*.yml" in data
    assert {"ppo.yml", "sac.yml", "scorer.yml", "actor.yml", "ppo_finetune.yml"} <= {
        p.name for p in (REPO / "agents" / "hyperparams").glob("*.yml")
    }


def test_non_editable_install_finds_the_hyperparams(tmp_path):
    """Build a wheel from a copy of the source, install it into a folder, load from there."""
    setuptools = pytest.importorskip("setuptools")
    pytest.importorskip("wheel")
    if int(setuptools.__version__.split(".")[0]) < 77:
        pytest.skip("pyproject needs setuptools >= 77 to build without isolation")
    import shutil

    src = tmp_path / "src"
    src.mkdir()
    for f in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(REPO / f, src / f)
    for pkg in ("analytic", "cage_env", "agents", "experiments"):
        shutil.copytree(REPO / pkg, src / pkg, ignore=shutil.ignore_patterns("__pycache__"))
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    wheels = tmp_path / "wheels"
    build = subprocess.run(
        [
            *pip,
            "wheel",
            str(src),
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "-w",
            str(wheels),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    if build.returncode != 0:
        pytest.skip(f"cannot build a wheel here: {build.stderr[-500:]}")
    [whl] = wheels.glob("*.whl")
    assert "agents/hyperparams/ppo.yml" in zipfile.ZipFile(whl).namelist()
    site = tmp_path / "site"
    subprocess.run(
        [*pip, "install", "--no-deps", "--no-index", "--target", str(site), str(whl)],
        check=True,
        timeout=300,
    )
    probe = (
        "import agents, agents.train as t; print(agents.__file__); "
        "print(t.load_hyperparams('sac')['policy'])"
    )
    out = subprocess.run(
        [sys.executable, "-c", probe],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "PYTHONPATH": str(site)},
    )
    assert out.returncode == 0, out.stderr
    where, policy = out.stdout.split()
    assert Path(where).is_relative_to(site) and policy == "CnnPolicy"


# ---------------------------------------------------------------------------- smoke modes
def test_experiments_check_with_exceptions_not_assert():
    """``python -O`` strips ``assert``: the scripts' smoke checks must raise explicitly."""
    found = []
    for f in sorted((REPO / "experiments").glob("*.py")):
        for node in ast.walk(ast.parse(f.read_text(), str(f))):
            if isinstance(node, ast.Assert):
                found.append(f"{f.name}:{node.lineno}")
    assert not found, f"assert statements used as checks: {found}"
