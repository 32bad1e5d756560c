"""The committed hyperparameter files run unchanged under rl-baselines3-zoo (rl_zoo3), and
agents.train reads them to the same policy.

``python -m rl_zoo3.train --algo ppo --env ThreeFingerCage-v0 --gym-packages cage_env
--conf-file agents/hyperparams/ppo.yml -n 256``: a few hundred steps, in a subprocess; the
zoo must finish, log ``rollout/success_rate`` (from the env's ``info["is_success"]``) and
save a model whose features extractor is ``agents.networks.SmallCNN``. Skipped without
rl_zoo3 (``pip install rl_zoo3``).
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rl_zoo3", reason="rl_zoo3 is not installed (pip install rl_zoo3)")
pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow


def test_policy_kwargs_read_alike_by_the_zoo_and_agents_train():
    import torch.nn as nn
    from rl_zoo3.utils import get_class_by_name

    from agents.networks import SmallCNN
    from agents.train import _policy_kwargs, load_hyperparams

    for algo in ("ppo", "sac"):
        hp = load_hyperparams(algo)
        assert "features_extractor" not in hp, "not a zoo key: the zoo passes it to the model"
        zoo = eval(hp["policy_kwargs"], {"get_class_by_name": get_class_by_name, "nn": nn})
        ours = _policy_kwargs(hp)
        assert ours == zoo and ours["features_extractor_class"] is SmallCNN


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_rl_zoo_trains_with_the_committed_yaml(algo, tmp_path):
    from stable_baselines3 import PPO, SAC

    cmd = [
        sys.executable,
        "-m",
        "rl_zoo3.train",
        "--algo",
        algo,
        "--env",
        "ThreeFingerCage-v0",
        "--gym-packages",
        "cage_env",
        "--conf-file",
        f"agents/hyperparams/{algo}.yml",
        "-n",
        "256",
        "--seed",
        "0",
        "--device",
        "cpu",
        "-f",
        str(tmp_path),
    ]
    # TMPDIR: where SB3 makes its logger's empty folder when the zoo gives it none
    env = dict(os.environ, OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", TMPDIR=str(tmp_path))
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert "success_rate" in proc.stdout, proc.stdout[-3000:]
    run = tmp_path / algo / "ThreeFingerCage-v0_1"
    assert (run / "ThreeFingerCage-v0" / "config.yml").is_file()
    assert list(run.glob("*.monitor.csv")), "the zoo's Monitor logs"
    model = (PPO if algo == "ppo" else SAC).load(run / "ThreeFingerCage-v0.zip", device="cpu")
    assert (
        type(
            model.policy.features_extractor
            if algo == "ppo"
            else model.policy.actor.features_extractor
        ).__name__
        == "SmallCNN"
    )
    assert model.num_timesteps >= 256
