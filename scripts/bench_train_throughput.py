"""PPO training throughput: the project's trainer on its native vector adapter vs rl-zoo3.

Both paths train the same PPO configuration (the ``--preset`` entry of
``baselines/hyperparams/ppo.yml`` and the zoo file generated from it) with the same seed in
this one process, torch on one thread:

- project: :func:`baselines.training.make_train_env` (``VecMonitor(NativeVecEnv)`` with reward
  normalisation) and :func:`baselines.training.make_model`;
- zoo: ``rl_zoo3.exp_manager.ExperimentManager.setup_experiment()`` with the zoo file, which
  builds ``DummyVecEnv`` over ``n_envs`` single ``AUVWaypoint-v0`` envs (each in SB3's
  ``Monitor``) with the same normalisation, as ``python -m rl_zoo3.train`` does.

After one warm-up rollout each, the two models alternately ``learn`` ``--steps`` more env
steps, ``--repeats`` times; the medians of steps / wall second and their ratio are printed
(> 1: the project's path is faster), per wall second and per CPU second of this process
(the latter less sensitive to other load on a shared machine). The env alone is timed the same way (seeded random
actions through each path's vector env, no learning), which shows where a difference comes
from. Needs ``pip install 'auv_gym[zoo]'``.

    python scripts/bench_train_throughput.py --preset paper --steps 16384 --repeats 3
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))


def project_model(preset: str, seed: int, n_envs: int | None) -> Any:
    import dataclasses

    from baselines.training import load_hyperparams, make_model, make_train_env

    hp = load_hyperparams(preset)
    if n_envs:
        hp = dataclasses.replace(hp, n_envs=n_envs)
    gamma = float(hp.ppo_kwargs.get("gamma", 0.99))
    env = make_train_env(
        hp.env_kwargs, hp.n_envs, seed, normalize_reward=hp.normalize_reward, gamma=gamma
    )
    return make_model(hp, env, seed)


def zoo_model(preset: str, seed: int, n_envs: int | None, log_folder: str) -> Any:
    import contextlib
    import io

    from rl_zoo3.exp_manager import ExperimentManager

    import auv_gym  # noqa: F401  (what --gym-packages auv_gym does)
    from baselines import zoo

    em = ExperimentManager(
        argparse.Namespace(), "ppo", zoo.ENV_ID, log_folder, eval_freq=-1, save_freq=-1,
        config=str(zoo.zoo_path(preset)), seed=seed, verbose=0, device="cpu",
        hyperparams={"n_envs": n_envs} if n_envs else None,
    )  # fmt: skip
    with contextlib.redirect_stdout(io.StringIO()):  # the zoo prints its hyperparameters
        out = em.setup_experiment()
    assert out is not None
    return out[0]


def learn_rate(model: Any, steps: int) -> tuple[float, float]:
    """Env steps per wall second and per CPU second (this process) of ``model.learn(steps)``
    (whole rollouts and their updates)."""
    before = model.num_timesteps
    t0, c0 = time.perf_counter(), time.process_time()
    model.learn(total_timesteps=steps, reset_num_timesteps=False)
    n = model.num_timesteps - before
    return n / (time.perf_counter() - t0), n / (time.process_time() - c0)


def env_rate(venv: Any, steps: int, seed: int) -> tuple[float, float]:
    """Env steps per wall and per CPU second of ``venv.step`` with seeded random actions."""
    rng = np.random.default_rng(seed)
    n = venv.num_envs
    iters = max(steps // n, 1)
    actions = rng.uniform(-1.0, 1.0, size=(iters, n, 1)).astype(np.float32)
    venv.reset()
    t0, c0 = time.perf_counter(), time.process_time()
    for a in actions:
        venv.step(a)
    return iters * n / (time.perf_counter() - t0), iters * n / (time.process_time() - c0)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--preset", default="paper", help="entry of ppo.yml (and its zoo file)")
    p.add_argument(
        "--steps",
        type=int,
        default=0,
        help="env steps per timed learn call (0 = 2 rollouts of the entry)",
    )
    p.add_argument("--repeats", type=int, default=3, help="timed learn calls per path")
    p.add_argument("--n-envs", type=int, default=0, help="override the entry's n_envs")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    if args.repeats < 1 or args.steps < 0 or args.n_envs < 0:
        p.error("--repeats must be >= 1, --steps and --n-envs >= 0")  # fmt: skip
    import torch

    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory() as logs:
        models = {
            "project (NativeVecEnv)": project_model(args.preset, args.seed, args.n_envs or None),
            "zoo (DummyVecEnv)": zoo_model(args.preset, args.seed, args.n_envs or None, logs),
        }
        rollout = {k: m.n_steps * m.n_envs for k, m in models.items()}
        assert len(set(rollout.values())) == 1, rollout
        steps = args.steps or 2 * next(iter(rollout.values()))
        rates: dict[str, list[tuple[float, float]]] = {k: [] for k in models}
        envs: dict[str, list[tuple[float, float]]] = {k: [] for k in models}
        for m in models.values():  # warm-up: one rollout and update each
            m.learn(total_timesteps=1, reset_num_timesteps=False)
        for _ in range(args.repeats):
            for k, m in models.items():
                rates[k].append(learn_rate(m, steps))
                envs[k].append(env_rate(m.get_env(), steps, args.seed))
    n_envs = next(iter(models.values())).n_envs
    print(f"preset {args.preset}, {n_envs} envs, {steps} steps x {args.repeats} per path, "
          f"torch 1 thread; medians, steps per wall second and per CPU second of this process")  # fmt: skip
    med = {k: _medians(v) for k, v in rates.items()}
    env_med = {k: _medians(v) for k, v in envs.items()}
    for k in models:
        runs = ", ".join(f"{w:,.0f}" for w, _ in rates[k])
        print(f"  {k:24s} train {med[k][0]:8,.0f} wall, {med[k][1]:8,.0f} CPU (wall runs: {runs}); "
              f"env alone {env_med[k][0]:9,.0f} wall, {env_med[k][1]:9,.0f} CPU")  # fmt: skip
    a, b = models
    print(f"  ratio project / zoo: train {med[a][0] / med[b][0]:.2f}x wall, "
          f"{med[a][1] / med[b][1]:.2f}x CPU; env alone {env_med[a][0] / env_med[b][0]:.2f}x wall, "
          f"{env_med[a][1] / env_med[b][1]:.2f}x CPU")  # fmt: skip


def _medians(runs: list[tuple[float, float]]) -> tuple[float, float]:
    return statistics.median(w for w, _ in runs), statistics.median(c for _, c in runs)


if __name__ == "__main__":
    main()
