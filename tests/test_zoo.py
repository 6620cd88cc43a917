"""rl-baselines3-zoo on AUVWaypoint-v0: the shipped zoo files match ppo.yml, and the zoo's
own ``train`` and ``enjoy`` run end to end on them (tiny budget, in subprocesses)."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from auv_gym.config import AUVConfig
from baselines import zoo

ROOT = Path(__file__).resolve().parent.parent

needs_zoo = pytest.mark.skipif(
    importlib.util.find_spec("rl_zoo3") is None and not os.environ.get("CI"),
    reason="rl_zoo3 is not installed (pip install 'auv_gym[zoo]'); CI runs this test",
)


@pytest.mark.parametrize("algo", zoo.ALGOS)
def test_every_preset_has_a_current_zoo_file(algo: str) -> None:
    from baselines.training.hyperparams import hyperparams_path

    assert zoo.stale_files() == [], "run: python -m baselines.zoo --write"
    with open(hyperparams_path(algo), encoding="utf-8") as fh:
        project = yaml.safe_load(fh)
    assert set(zoo.presets(algo=algo)) == set(project) and len(project) >= 2
    for preset, entry in project.items():
        with open(zoo.zoo_path(preset, algo=algo), encoding="utf-8") as fh:
            data = yaml.safe_load(fh)
        assert list(data) == [zoo.ENV_ID]
        z = dict(data[zoo.ENV_ID])
        # The zoo spelling of the reward normalisation; everything else verbatim.
        norm = z.pop("normalize", None)
        if entry.get("normalize_reward"):
            assert norm == {"norm_obs": False, "norm_reward": True}
        else:
            assert norm is None
        want = {k: v for k, v in entry.items() if k != "normalize_reward"}
        assert float(z.pop("n_timesteps")) == float(want.pop("n_timesteps"))
        assert z == want, (algo, preset)


def test_zoo_arguments_are_checked() -> None:
    from baselines.training import ALGOS

    assert zoo.ALGOS == ALGOS  # every algorithm the trainer has gets zoo files
    with pytest.raises(ValueError, match="algo must be one of"):
        zoo.zoo_path("paper", algo="a2c")
    with pytest.raises(ValueError, match="preset must be one of"):
        zoo.zoo_entry("patch", algo="sac")  # sac.yml has paper and extended only
    res = _run(["-m", "baselines.zoo", "--command", "paper", "--algo", "a2c"], 300)
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "--algo" in res.stderr
    res = _run(["-m", "baselines.zoo", "--command", "paper", "--algo", "td3"], 300)
    assert res.returncode == 0 and "--algo td3" in res.stdout and "zoo_td3_paper.yml" in res.stdout


def test_eval_kwargs_are_the_training_ones_at_the_default_dt() -> None:
    kw = zoo.eval_kwargs("extended")
    assert "dt" not in kw and kw["obs_mode"] == "extended"
    assert zoo.kwargs_args({"obs_mode": "paper", "sigma": 0.05}) == [
        "obs_mode:'paper'",
        "sigma:0.05",
    ]


def _run(args: list[str], timeout: float) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    return subprocess.run(
        [sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=timeout,
        env=env,
    )  # fmt: skip


@needs_zoo
@pytest.mark.parametrize("preset", ["paper", "extended"])
def test_zoo_train_and_enjoy_run_end_to_end(preset: str, tmp_path: Path) -> None:
    from stable_baselines3 import PPO

    logs = str(tmp_path / "logs")
    small = ["-params", "n_envs:2", "n_steps:64", "batch_size:64", "--eval-freq", "-1"]
    res = _run(zoo.train_command(preset, logs, n_timesteps=256, seed=1, extra=small), 600)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    run = tmp_path / "logs" / "ppo" / f"{zoo.ENV_ID}_1"
    with open(run / zoo.ENV_ID / "config.yml", encoding="utf-8") as fh:
        config = dict(yaml.unsafe_load(fh))  # the zoo writes it with its own YAML tags
    assert config["env_kwargs"] == zoo.zoo_entry(preset)["env_kwargs"]
    assert (run / zoo.ENV_ID / "vecnormalize.pkl").is_file()
    model = PPO.load(run / f"{zoo.ENV_ID}.zip", device="cpu")
    n_obs = 2 if preset == "paper" else 11
    assert model.observation_space.shape == (n_obs,) and model.num_timesteps == 256
    entry = zoo.zoo_entry(preset)
    assert model.gamma == entry["gamma"] and model.n_epochs == entry["n_epochs"]
    assert model.policy.net_arch == entry["policy_kwargs"]["net_arch"]

    res = _run(zoo.enjoy_command(logs, n_timesteps=1500), 600)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    returns = [float(x) for x in re.findall(r"Episode Reward: (-?[0-9.]+)", res.stdout)]
    assert returns, res.stdout[-3000:]
    # Raw returns: minus the cost, which is positive and at most the time limit
    # (time_per_leg x legs) times 1 + eps (u^2 <= 1), plus the boundary penalty.
    cfg = AUVConfig()
    legs = entry["env_kwargs"]["random_mission_waypoints"] - 1
    worst = (1 + cfg.epsilon) * cfg.time_per_leg * legs + cfg.boundary_penalty
    assert all(-worst <= r < 0 for r in returns), returns


@needs_zoo
@pytest.mark.parametrize(("algo", "preset"), [("sac", "paper"), ("td3", "extended")])
def test_zoo_offpolicy_train_and_enjoy_run_end_to_end(
    algo: str, preset: str, tmp_path: Path
) -> None:
    from stable_baselines3 import SAC, TD3

    logs = str(tmp_path / "logs")
    small = ["-params", "n_envs:2", "learning_starts:64", "batch_size:32", "--eval-freq", "-1"]
    cmd = zoo.train_command(preset, logs, n_timesteps=256, seed=2, extra=small, algo=algo)
    res = _run(cmd, 600)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    run = tmp_path / "logs" / algo / f"{zoo.ENV_ID}_1"
    with open(run / zoo.ENV_ID / "config.yml", encoding="utf-8") as fh:
        config = dict(yaml.unsafe_load(fh))
    entry = zoo.zoo_entry(preset, algo=algo)
    assert config["env_kwargs"] == entry["env_kwargs"]
    model = (SAC if algo == "sac" else TD3).load(run / f"{zoo.ENV_ID}.zip", device="cpu")
    n_obs = 2 if preset == "paper" else 11
    assert model.observation_space.shape == (n_obs,) and model.num_timesteps == 256
    assert model.gamma == entry["gamma"] and model.tau == entry["tau"]
    assert model.policy.net_arch == entry["policy_kwargs"]["net_arch"]
    if algo == "td3":
        # The zoo built the file's Gaussian exploration noise from noise_type / noise_std.
        assert config["noise_type"] == "normal" and config["noise_std"] == entry["noise_std"]
        assert model.policy_delay == entry["policy_delay"]
    else:
        assert model.action_noise is None and "noise_type" not in config

    # Enough steps for one whole episode at the env's default dt even when the untrained
    # policy runs to the time limit.
    cfg = AUVConfig()
    legs = entry["env_kwargs"]["random_mission_waypoints"] - 1
    n = int(np.ceil(cfg.time_per_leg * legs / cfg.dt)) + 10
    res = _run(zoo.enjoy_command(logs, n_timesteps=n, algo=algo), 600)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    assert re.findall(r"Episode Reward: (-?[0-9.]+)", res.stdout), res.stdout[-3000:]
