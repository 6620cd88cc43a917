"""Environment throughput beside Gymnasium's CartPole-v1, measured in the same run.

    python scripts/bench_env.py [--steps 200000] [--num-envs 1024] [--out reports/bench_env.json]

Single env: steps/s through ``gym.make`` (with its default wrappers), actions pre-sampled.
Vector env: env-steps/s of the native ``make_vec`` env at ``--num-envs``, GP currents on.
Pin to one core with ``taskset -c 0`` for the "one core" figure.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import auv_gym  # noqa: F401
from auv_gym.io import write_json_atomic


def single_rate(env_id: str, steps: int, actions: np.ndarray, **kwargs: object) -> float:
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    t0 = time.perf_counter()
    for i in range(steps):
        _, _, term, trunc, _ = env.step(actions[i])
        if term or trunc:
            env.reset()
    return steps / (time.perf_counter() - t0)


def vector_rate(env_id: str, num_envs: int, steps: int, **kwargs: object) -> float:
    env = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point", **kwargs)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, (16, *env.action_space.shape)).astype(env.action_space.dtype)
    if env_id.startswith("CartPole"):
        acts = rng.integers(0, 2, (16, num_envs))
    for i in range(10):
        env.step(acts[i % 16])
    t0 = time.perf_counter()
    for i in range(steps):
        env.step(acts[i % 16])
    return steps * num_envs / (time.perf_counter() - t0)


def main() -> None:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--steps", type=int, default=200_000, help="single-env steps per measurement")
    p.add_argument("--num-envs", type=int, default=1024, help="vector env batch size")
    p.add_argument("--vec-steps", type=int, default=300, help="vector steps per measurement")
    p.add_argument("--out", type=Path, default=Path("reports/bench_env.json"))
    a = p.parse_args()
    rng = np.random.default_rng(0)
    cont = rng.uniform(-1, 1, (a.steps, 1)).astype(np.float32)
    disc = rng.integers(0, 2, a.steps)
    res = {
        "cartpole_single": single_rate("CartPole-v1", a.steps, disc),
        "auv_single_none": single_rate("AUVWaypoint-v0", a.steps, cont),
        "auv_single_gp": single_rate("AUVWaypoint-v0", a.steps, cont, current_model="gradient"),
        "cartpole_vector": vector_rate("CartPole-v1", a.num_envs, a.vec_steps),
        "auv_vector_none": vector_rate("AUVWaypoint-v0", a.num_envs, a.vec_steps),
        "auv_vector_gp": vector_rate(
            "AUVWaypoint-v0", a.num_envs, a.vec_steps, current_model="gradient"
        ),
    }
    res["ratio_single_none_vs_cartpole"] = res["auv_single_none"] / res["cartpole_single"]
    res["ratio_single_gp_vs_cartpole"] = res["auv_single_gp"] / res["cartpole_single"]
    res["num_envs"] = a.num_envs
    for k, v in res.items():
        print(f"{k:32s} {v:14,.2f}")
    write_json_atomic(a.out, res)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
