"""Fine-tune a PPO model of ``AUVInformative-v0`` on short dock-to-dock missions (issue 19).

    python scripts/finetune_informative_docks.py MODEL.zip OUT.zip [--steps 100000]
        [--seed 0] [--min-distance 0.3] [--max-distance 1.5] [--force]

A probe of the dock diagnosis (results/informative/learned_dock/README.md): the learned
agents never enter a dock, not even under their own exploration noise at the training
step, so they never see a dock entry pay. Here every training field has land
(``random_land = 1``), every endpoint is a dock (``random_dock = 1``) and the endpoints are
``min..max`` apart (default 0.3-1.5, against 1-3), so the vehicle starts near its dock
end. Training env otherwise as ``baselines/hyperparams/informative_dock_ppo.yml``
(``dt = 0.2``, geodesic distance shaping, random background, reward normalisation), one
torch thread. The model's own hyperparameters (learning rate schedule aside: a constant
1e-4) are kept. The scored env is never wrapped; score the result with
``scripts/probe_informative_docks.py`` or ``auv_gym.benchmark.evaluate``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("model", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--min-distance", type=float, default=0.3)
    ap.add_argument("--max-distance", type=float, default=1.5)
    ap.add_argument("--force", action="store_true", help="replace an existing OUT")
    args = ap.parse_args(argv)
    name = "finetune_informative_docks"
    if not args.model.is_file():
        print(f"{name}: no model file {args.model}", file=sys.stderr)
        return 2
    if args.out.exists() and not args.force:
        print(f"{name}: {args.out} exists (pass --force)", file=sys.stderr)
        return 2
    if not 1 <= args.steps <= 10**8:
        print(f"{name}: --steps must be in [1, 1e8]; got {args.steps}", file=sys.stderr)
        return 2
    import torch
    from stable_baselines3 import PPO

    from auv_gym.io import write_atomic
    from baselines.training.envs import make_train_env

    torch.set_num_threads(1)
    kwargs = {"field": "random", "dt": 0.2, "random_land": 1.0, "random_dock": 1.0,
              "random_min_distance": args.min_distance,
              "random_max_distance": args.max_distance}  # fmt: skip
    try:
        env = make_train_env(kwargs, 16, args.seed, normalize_reward=True, gamma=0.999,
                             env_id="AUVInformative-v0",
                             shaping={"distance_weight": 1.0, "background": 0.15,
                                      "distance": "geodesic"})  # fmt: skip
    except ValueError as exc:
        print(f"{name}: {exc}", file=sys.stderr)
        return 2
    model = PPO.load(str(args.model), env=env, device="cpu", seed=args.seed,
                     custom_objects={"learning_rate": 1e-4, "lr_schedule": lambda _: 1e-4})  # fmt: skip
    t0 = time.perf_counter()
    model.learn(args.steps, reset_num_timesteps=True)
    tmp = args.out.with_suffix(".tmp.zip")
    model.save(str(tmp))
    data = tmp.read_bytes()
    tmp.unlink()
    write_atomic(args.out, lambda fh: fh.write(data))
    print(f"{name}: {model.num_timesteps} steps in {time.perf_counter() - t0:.0f} s -> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
