"""Train PPO on ``AUVWaypoint-v0`` (CleanRL-style entry point; the steps are in
:func:`baselines.train.train`).

    python scripts/train.py --setting paper --seed 0 --ship
    python scripts/train.py --setting paper --resume runs/ppo-paper-s0/checkpoints/ppo_400000_steps.zip

Hyperparameters come from ``baselines/hyperparams/ppo.yml`` (one entry per observation
setting); everything a run writes goes to ``runs/<run-name>/`` (arguments, TensorBoard
logs, checkpoints, evaluations, the final model and its JSON record).
"""

from __future__ import annotations

import dataclasses

from baselines.train import TrainArgs, args_parser, train


def main() -> None:
    parser = args_parser(TrainArgs, __doc__.splitlines()[0])
    args = TrainArgs(**vars(parser.parse_args()))
    print(f"run {args.name}: {dataclasses.asdict(args)}")
    result = train(args)
    print(
        f"done: {result.total_timesteps} steps in {result.wall_time:.0f} s -> {result.model_path}"
        f" (last eval mean return {result.record['last_eval_mean_return']})"
    )


if __name__ == "__main__":
    main()
