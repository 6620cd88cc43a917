"""SAC and TD3 through the project's trainer: run folders, records, reloading, evaluation,
determinism, resume with the replay buffer, bad input, the sweep task."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
import yaml
from stable_baselines3 import PPO, SAC, TD3
from stable_baselines3.common.noise import NormalActionNoise

import auv_gym  # noqa: F401
from baselines.training import (
    ALGOS,
    EVAL_SEED_OFFSET,
    HYPERPARAMS_PATH,
    TrainArgs,
    load_hyperparams,
    load_model,
    make_eval_env,
    make_model,
    make_train_env,
    train,
)

#: Short legs (v_r 0.6; 5 time units at most) and tiny nets.
ENV = {"random_mission_waypoints": 2, "v_r": 0.6, "dt": 0.05, "max_time": 5.0}
COMMON = {"env_kwargs": ENV, "n_envs": 2, "n_timesteps": 1000, "policy": "MlpPolicy",
          "buffer_size": 5000, "learning_starts": 100, "batch_size": 32, "gamma": 0.99,
          "train_freq": 1, "gradient_steps": 1, "policy_kwargs": {"net_arch": [16]}}  # fmt: skip
TINY: dict[str, dict[str, Any]] = {
    "sac": {"tiny": {**COMMON, "normalize_reward": True, "learning_rate": "lin_1.0e-3"}},
    "td3": {
        "tiny": {
            **COMMON,
            "normalize_reward": False,
            "noise_type": "normal",
            "noise_std": 0.1,
            "policy_delay": 2,
        }
    },  # fmt: skip
}
CLASSES = {"sac": SAC, "td3": TD3}


def tiny_args(tmp_path: Path, algo: str, **kw: Any) -> TrainArgs:
    hp = tmp_path / f"{algo}.yml"
    hp.write_text(yaml.safe_dump(TINY[algo]))
    base: dict[str, Any] = dict(algo=algo, preset="tiny", hyperparams=str(hp),
                                runs_dir=str(tmp_path / "runs"), checkpoint_freq=500,
                                eval_freq=500, n_eval_episodes=2, eval_envs=2,
                                progress_bar=False, tensorboard=False)  # fmt: skip
    return TrainArgs(**{**base, **kw})


def first_episode_returns(model: Any, env_kwargs: dict[str, Any], seed: int) -> np.ndarray:
    """Each sub-environment's first episode return under ``model`` (deterministic), rolled
    out here on a fresh evaluation env (``(n,)``)."""
    env = make_eval_env(env_kwargs, 2, seed, wrap_normalize=False)
    env.seed(seed)
    obs = env.reset()
    total, done = np.zeros(2, dtype=np.float32), np.zeros(2, dtype=bool)
    while not done.all():
        action, _ = model.predict(obs, deterministic=True)
        obs, reward, ended, _ = env.step(action)
        total += np.where(done, 0.0, reward).astype(np.float32)  # float32 sums, as VecMonitor
        done |= ended
    env.close()
    return total


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_off_policy_run_writes_the_run_folder_and_reloads_as_its_class(
    tmp_path: Path, algo: str
) -> None:
    res = train(tiny_args(tmp_path, algo, tensorboard=True), command="pytest")
    run = res.run_dir
    assert run.name == f"{algo}-tiny-s0"
    for name in ("args.json", "model.zip", "model.json", "eval/evaluations.npz"):
        assert (run / name).is_file(), name
    ckpt = run / "checkpoints" / f"{algo}_500_steps.zip"
    assert ckpt.is_file() and ckpt.with_suffix(".json").is_file()
    assert (run / "checkpoints" / f"{algo}_replay_buffer_500_steps.pkl").is_file()
    assert not list((run / "checkpoints").glob("ppo_*"))
    assert (run / "tb" / f"{algo}_1").is_dir()  # tb_log_name is the algorithm
    record = json.loads((run / "model.json").read_text())
    assert record["algo"] == algo and record["total_timesteps"] == res.total_timesteps >= 1000
    assert record["hyperparams"]["algo"] == algo
    assert record["hyperparams_file"] == str(tmp_path / f"{algo}.yml")

    model = load_model(run / "model.zip")  # the class from the record beside it
    assert type(model) is CLASSES[algo]
    with pytest.raises(Exception):  # noqa: B017  (SB3 raises what the wrong class hits)
        PPO.load(str(run / "model.zip"), device="cpu")
    # The last evaluation equals the rollout, here, of the checkpoint saved at the same
    # step (model.zip has one more gradient step: off-policy training follows collection)
    # on the same seeded evaluation episodes at the default dt.
    with np.load(run / "eval" / "evaluations.npz") as ev:
        assert int(ev["timesteps"][-1]) == res.total_timesteps
        last = np.sort(ev["results"][-1])
        lengths = ev["ep_lengths"][-1]
    # At the env's default dt (0.02), not the training dt (0.05): a timed-out episode is
    # 5 / 0.02 = 250 steps, not 100.
    assert lengths.max() <= 250 and (lengths.max() == 250) == bool(np.any(last <= -5.0 + 1e-3))
    at_last = load_model(run / "checkpoints" / f"{algo}_1000_steps.zip", algo)
    again = np.sort(first_episode_returns(at_last, ENV, EVAL_SEED_OFFSET))
    np.testing.assert_array_equal(last, again)
    # A different seed of the same evaluation env gives other episodes (power of the check:
    # even a timed-out episode's control cost differs).
    other = np.sort(first_episode_returns(at_last, ENV, EVAL_SEED_OFFSET + 7))
    assert np.any(last != other), (last, other)


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_saved_model_runs_through_the_evaluation_harness(tmp_path: Path, algo: str) -> None:
    from baselines.aggregate.multiseed import model_agent
    from baselines.evaluation import Setting, evaluate, random_missions

    res = train(tiny_args(tmp_path, algo, total_timesteps=400, eval_freq=0, checkpoint_freq=0))
    agent = model_agent(f"{algo.upper()}-tiny", res.model_path)
    assert agent.obs_mode == "paper" and algo.upper() in agent.description
    assert type(agent.build(None)) is CLASSES[algo]  # type: ignore[arg-type]
    setting = Setting("a", "no currents", {"current_model": "none", "v_r": 0.6})
    ev = evaluate({agent.name: agent}, random_missions(1, 0, n=2), (setting,), episodes=2,
                  progress=False)  # fmt: skip
    costs = [e.cost for e in ev.episodes]
    assert len(costs) == 2 and all(np.isfinite(costs))


def policy_weights(model: Any) -> list[torch.Tensor]:
    return [p.detach().clone() for p in model.policy.parameters()]


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_same_seed_same_weights_other_seed_other_weights(tmp_path: Path, algo: str) -> None:
    kw = dict(total_timesteps=600, eval_freq=0, checkpoint_freq=0)
    a = train(tiny_args(tmp_path, algo, run_name="a", **kw))
    b = train(tiny_args(tmp_path, algo, run_name="b", **kw))
    c = train(tiny_args(tmp_path, algo, run_name="c", seed=1, **kw))
    wa, wb, wc = (policy_weights(load_model(r.model_path)) for r in (a, b, c))
    assert all(torch.equal(x, y) for x, y in zip(wa, wb, strict=True))
    assert not all(torch.equal(x, y) for x, y in zip(wa, wc, strict=True))


@pytest.mark.parametrize("algo", ["sac", "td3"])
def test_resume_continues_with_the_replay_buffer(tmp_path: Path, algo: str) -> None:
    first = train(tiny_args(tmp_path, algo, total_timesteps=500))
    ckpt = first.run_dir / "checkpoints" / f"{algo}_500_steps.zip"
    res = train(tiny_args(tmp_path, algo, total_timesteps=1000, resume=str(ckpt)))
    assert res.run_dir == first.run_dir and res.total_timesteps == 1000
    assert json.loads((res.run_dir / "model.json").read_text())["resumed_from"] == str(ckpt)
    # The buffer saved at 1000 steps holds both halves. A checkpoint is saved after the
    # env step and before that step's transition is stored, so each half adds 500 / 2 - 1
    # rows (n_envs = 2): 498 with the checkpoint's buffer loaded, 249 without.
    buf = res.run_dir / "checkpoints" / f"{algo}_replay_buffer_1000_steps.pkl"
    model = load_model(res.model_path)
    model.load_replay_buffer(str(buf))
    assert model.replay_buffer.size() == 2 * (500 // 2 - 1)
    with np.load(res.run_dir / "eval" / "evaluations.npz") as ev:
        assert list(ev["timesteps"]) == [500, 1000]
    other = "td3" if algo == "sac" else "sac"
    with pytest.raises(ValueError, match=f"{algo} checkpoint and algo is '{other}'"):
        train(tiny_args(tmp_path, other, total_timesteps=1500, resume=str(ckpt)))


def test_bad_algorithm_and_bad_keys_are_value_errors(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"algo must be one of \('ppo', 'sac', 'td3'\)"):
        TrainArgs(algo="a2c")
    assert TrainArgs().algo == "ppo" and TrainArgs().name == "ppo-paper-s0"
    assert TrainArgs(algo="td3", seed=2).name == "td3-paper-s2"
    assert TrainArgs().hyperparams_file == str(HYPERPARAMS_PATH)  # ppo.yml, as before
    assert Path(TrainArgs(algo="sac").hyperparams_file).name == "sac.yml"
    with pytest.raises(ValueError, match="algo"):
        load_hyperparams("paper", algo="dqn")
    path = tmp_path / "bad.yml"
    path.write_text(yaml.safe_dump({"x": {**COMMON, "n_epochs": 10}}))
    with pytest.raises(ValueError, match=r"\['n_epochs'\] are not stable_baselines3.SAC"):
        load_hyperparams("x", path, algo="sac")
    path.write_text(yaml.safe_dump({"x": {**COMMON, "noise_type": "ou", "noise_std": 0.1}}))
    with pytest.raises(ValueError, match="noise_type must be 'normal'"):
        load_hyperparams("x", path, algo="td3")
    path.write_text(yaml.safe_dump({"x": {**COMMON, "noise_type": "normal", "noise_std": -1}}))
    with pytest.raises(ValueError, match="noise_std"):
        load_hyperparams("x", path, algo="td3")
    path.write_text(yaml.safe_dump({"x": {"noise_type": "normal", "noise_std": 0.1}}))
    with pytest.raises(ValueError, match="not ppo"):
        load_hyperparams("x", path, algo="ppo")


def test_shipped_off_policy_files_load_with_ppos_env_keywords() -> None:
    for algo in ("sac", "td3"):
        for preset in ("paper", "extended"):
            hp = load_hyperparams(preset, algo=algo)
            assert hp.algo == algo
            assert hp.env_kwargs == load_hyperparams(preset).env_kwargs
            assert hp.algo_kwargs["buffer_size"] >= hp.n_timesteps
    td3 = load_hyperparams("paper", algo="td3")
    env = make_train_env(td3.env_kwargs, td3.n_envs, 0)
    model = make_model(td3, env, 0)
    env.close()
    assert isinstance(model, TD3) and isinstance(model.action_noise, NormalActionNoise)
    np.testing.assert_array_equal(model.action_noise._sigma, [0.1])
    assert set(ALGOS) == {"ppo", "sac", "td3"}


def test_cli_takes_algo_and_refuses_an_unknown_one(tmp_path: Path) -> None:
    from baselines.cli import main

    args = tiny_args(tmp_path, "td3")  # writes the YAML file
    main(["train", "--algo", "td3", "--preset", "tiny", "--hyperparams",
                 args.hyperparams, "--runs-dir", str(tmp_path / "cli"), "--total-timesteps",
                 "300", "--eval-freq", "0", "--checkpoint-freq", "0", "--no-progress-bar",
          "--no-tensorboard"])  # fmt: skip
    record = json.loads((tmp_path / "cli" / "td3-tiny-s0" / "model.json").read_text())
    assert record["algo"] == "td3" and record["command"].startswith("auv-gym train --algo td3")
    with pytest.raises(SystemExit) as exc:
        main(["train", "--algo", "a2c"])
    assert exc.value.code == 2


def test_a_sweep_task_trains_sac(tmp_path: Path) -> None:
    from baselines.sweep.tasks import execute, train_run

    args = tiny_args(tmp_path, "sac")
    out = execute("baselines.sweep.tasks:train_run", dict(
        preset="tiny", seed=3, algo="sac", total_timesteps=400, runs_dir=str(tmp_path / "sw"),
        hyperparams=args.hyperparams, eval_freq=0, checkpoint_freq=0, eval_envs=2,
        n_eval_episodes=2,
    ))  # fmt: skip
    assert out["ok"], out.get("error")
    assert out["result"]["algo"] == "sac" and out["result"]["seed"] == 3
    assert type(load_model(out["result"]["model_path"])) is SAC
    with pytest.raises(ValueError, match="algo must be one of"):
        train_run(preset="tiny", seed=0, algo="a2c", runs_dir=str(tmp_path / "sw"))
