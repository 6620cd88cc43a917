"""Diagnose an off-policy learner on AUVWaypoint-v0 at a small budget (issue 20, item 5).

One run: an entry of ``baselines/hyperparams/sac.yml`` (default ``extended``) with
one-factor overrides, trained with :class:`baselines.training.diagnostics.OffPolicyDiagnostics`,
then its deterministic policy flown on ``--eval-episodes`` seeded evaluation episodes at
the env's default ``dt`` (the seeds the trainer's own evaluation uses: run seed + 1e6).
Writes ``<out>/<name>/diagnostics.csv``, ``episodes.csv`` and ``summary.json``.

    nice -n 19 python scripts/sac_diagnose.py base --steps 50000
    nice -n 19 python scripts/sac_diagnose.py ent3 --set target_entropy=-3
    nice -n 19 python scripts/sac_diagnose.py tqc --algo tqc
    nice -n 19 python scripts/sac_diagnose.py hjb --reference hjb     # the HJB law, no training

``--set KEY=VALUE`` (YAML value) overrides an algorithm keyword; ``--set env.KEY=VALUE`` an
env keyword; ``--norm-obs`` trains on ``VecNormalize`` observations (and evaluates with
its frozen statistics).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml
from stable_baselines3.common.vec_env import VecNormalize

from auv_gym.io import write_json_atomic, write_text_atomic
from baselines.training.diagnostics import OffPolicyDiagnostics, rows_to_csv
from baselines.training.envs import make_eval_env, make_train_env
from baselines.training.hyperparams import init_critic, load_hyperparams, make_model
from baselines.training.run import EVAL_SEED_OFFSET

OUT = Path("results/sac_diagnosis/runs")


def _overrides(pairs: list[str]) -> tuple[dict[str, Any], dict[str, Any]]:
    algo, env = {}, {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep:
            raise SystemExit(f"--set takes KEY=VALUE; got {pair!r}")
        target = env if key.startswith("env.") else algo
        target[key.removeprefix("env.")] = yaml.safe_load(value)
    return algo, env


def _model(args: argparse.Namespace, env: Any) -> tuple[Any, Any]:
    hp = load_hyperparams(args.preset, algo="sac" if args.algo in ("tqc", "crossq") else args.algo)
    algo_kw, env_kw = _overrides(args.set)
    q0 = algo_kw.pop("critic_init", hp.critic_init)
    hp = dataclasses.replace(hp, env_kwargs={**hp.env_kwargs, **env_kw}, critic_init=q0,
                             algo_kwargs={**hp.algo_kwargs, **algo_kw})  # fmt: skip
    if env is None:
        return hp, None
    if args.algo in ("sac", "td3"):
        return hp, make_model(hp, env, args.seed)
    import sb3_contrib  # not a declared dependency: pip install sb3-contrib to use these

    kw = dict(hp.algo_kwargs)
    policy = kw.pop("policy", "MlpPolicy")
    if args.algo == "crossq":  # CrossQ has no target networks and no tau
        kw.pop("tau", None)
    cls = {"tqc": sb3_contrib.TQC, "crossq": sb3_contrib.CrossQ}[args.algo]
    model = cls(policy, env, seed=args.seed, device="cpu", verbose=0, **kw)
    if hp.critic_init is not None:
        init_critic(model, hp.critic_init)
    return hp, model


def _fly(predict: Any, env: Any, n: int, seed: int, norm: Any) -> list[dict[str, Any]]:
    """First episode of each of ``n`` evaluation envs under ``predict(obs) -> actions``."""
    env.seed(seed)
    obs = env.reset()
    ret, steps, abs_u, sat = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    min_r = obs[:, 0].astype(np.float64).copy()
    done_rows: dict[int, dict[str, Any]] = {}
    while len(done_rows) < n:
        u = np.asarray(predict(norm.normalize_obs(obs) if norm else obs), dtype=np.float32)
        live = np.array([i not in done_rows for i in range(n)])
        abs_u += live * np.abs(u[:, 0])
        sat += live * (np.abs(u[:, 0]) > 0.95)
        obs, rew, dones, infos = env.step(u.reshape(n, 1))
        ret += live * rew
        steps += live
        min_r = np.where(live, np.minimum(min_r, obs[:, 0]), min_r)
        for i in np.flatnonzero(dones & live):
            done_rows[i] = {"episode": int(i), "return": float(ret[i]), "steps": int(steps[i]),
                            "reason": str(infos[i].get("reason")),
                            "waypoints_reached": int(infos[i].get("waypoints_reached", -1)),
                            "mean_abs_u": abs_u[i] / steps[i], "saturated": sat[i] / steps[i],
                            "min_r": float(min_r[i])}  # fmt: skip
    return [done_rows[i] for i in range(n)]


def _summary(episodes: list[dict[str, Any]]) -> dict[str, Any]:
    r = np.array([e["return"] for e in episodes])
    reasons = [e["reason"] for e in episodes]
    return {"eval_mean_return": float(r.mean()), "eval_se": float(r.std(ddof=1) / np.sqrt(r.size)),
            **{f"frac_{k}": reasons.count(k) / len(reasons) for k in ("reached", "lost", "time_limit")},
            "eval_mean_abs_u": float(np.mean([e["mean_abs_u"] for e in episodes])),
            "eval_saturated": float(np.mean([e["saturated"] for e in episodes]))}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("name")
    p.add_argument("--algo", default="sac", choices=("sac", "td3", "tqc", "crossq"))
    p.add_argument("--preset", default="extended")
    p.add_argument("--steps", type=int, default=50_000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--norm-obs", action="store_true")
    p.add_argument("--diag-freq", type=int, default=5_000)
    p.add_argument("--eval-episodes", type=int, default=32)
    p.add_argument("--reference", choices=("hjb",), default=None)
    p.add_argument("--out", default=str(OUT))
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    out = Path(args.out) / args.name
    if out.exists():
        print(f"{out} exists; choose another name", file=sys.stderr)
        return 2
    t0, c0 = time.perf_counter(), time.process_time()
    hp, _ = _model(args, None)
    eval_env = make_eval_env(hp.env_kwargs, args.eval_episodes, 0, wrap_normalize=False)
    rows: list[dict[str, float]] = []
    norm = None
    if args.reference == "hjb":
        from auv_gym.config import AUVConfig
        from baselines.hjb_agent import HJBAgent

        agent = HJBAgent.from_config(AUVConfig(**{k: v for k, v in hp.env_kwargs.items()
                                                  if k in ("sigma", "epsilon")}))  # fmt: skip
        predict: Any = lambda o: agent.predict(o)[0]  # noqa: E731
    else:
        env = make_train_env(hp.env_kwargs, hp.n_envs, args.seed, gamma=hp.gamma)
        if args.norm_obs:
            env = norm = VecNormalize(env, norm_obs=True, norm_reward=False, gamma=hp.gamma)
        _, model = _model(args, env)
        diag = OffPolicyDiagnostics(args.diag_freq, out / "diagnostics.csv")
        out.mkdir(parents=True)
        model.learn(total_timesteps=args.steps, callback=diag)
        rows = diag.rows
        model.save(out / "model.zip")
        if norm is not None:
            norm.save(str(out / "vecnormalize.pkl"))
        if norm is not None:
            norm.training = False
        predict = lambda o: model.predict(o, deterministic=True)[0]  # noqa: E731
    train_wall, train_cpu = time.perf_counter() - t0, time.process_time() - c0
    episodes = _fly(predict, eval_env, args.eval_episodes, args.seed + EVAL_SEED_OFFSET, norm)
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "episodes.csv", rows_to_csv(episodes))
    summary = {"name": args.name, "argv": sys.argv[1:] if argv is None else argv,
               "algo": args.algo, "steps": args.steps, "seed": args.seed,
               "overrides": args.set, "norm_obs": args.norm_obs, **_summary(episodes),
               "train_wall_s": train_wall, "train_cpu_s": train_cpu,
               "total_wall_s": time.perf_counter() - t0, "total_cpu_s": time.process_time() - c0,
               "last_diagnostics": rows[-1] if rows else None}  # fmt: skip
    write_json_atomic(out / "summary.json", summary)
    print(json.dumps({k: v for k, v in summary.items() if k != "last_diagnostics"}, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
