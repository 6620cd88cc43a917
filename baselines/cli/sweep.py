"""``auv-gym sweep``: the command-line face of :func:`baselines.sweep.run_sweep`.

auv-gym sweep runs/sweep --seeds 0 1 2 3 4 --presets paper extended   # PPO runs
auv-gym sweep runs/rollouts --spec sweep.yml --backend process --workers 2
auv-gym sweep runs/sweep --seeds 0 1 --address auto                   # an existing cluster
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from baselines.cli.args import UsageError
from baselines.sweep.backends import BACKENDS


def add_sweep_arguments(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The sweep's arguments, on ``p`` (a sub-command parser or a fresh one)."""
    p.add_argument("out", help="output folder: one <key>.json per finished task, failures.json")
    p.add_argument(
        "--spec",
        default=None,
        help="JSON/YAML sweep file (tasks or fn + grid + key); "
        "else a training grid from --seeds/--algos/--presets",
    )
    p.add_argument("--seeds", type=int, nargs="+", default=[0], help="training seeds")
    p.add_argument("--algos", nargs="+", default=["ppo"], help="training algorithms")
    p.add_argument(
        "--presets",
        nargs="+",
        default=["paper"],
        help="observation presets (entries of the hyperparameter file)",
    )
    p.add_argument(
        "--total-timesteps",
        type=int,
        default=0,
        help="env steps per training run (0 = the hyperparameter file's)",
    )
    p.add_argument("--runs-dir", default="runs", help="root folder of the training runs")
    p.add_argument(
        "--backend",
        choices=BACKENDS,
        default="auto",
        help="auto = Ray when installed, else the process pool",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="parallel tasks: pool processes / CPUs of a local Ray cluster "
        "(default: the CPU count)",
    )
    p.add_argument(
        "--address",
        default=None,
        help="an existing Ray cluster ('auto', 'ray://head:10001'); default: start a local one",
    )
    p.add_argument("--cpus-per-task", type=float, default=1.0, help="Ray CPUs reserved per task")
    p.add_argument("--retries", type=int, default=2, help="retries of a failed task")
    p.add_argument(
        "--task-timeout",
        type=float,
        default=None,
        metavar="SECONDS",
        help="kill an attempt (and its process group) after SECONDS; it counts as failed "
        "and is retried (default: no limit; a spec's own timeout wins)",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace results in out that another task wrote under the same key",
    )
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    return p  # fmt: skip


def sweep_tasks(args: argparse.Namespace) -> list[Any]:
    """The tasks ``args`` describe: the spec file's, or the training grid."""
    from baselines.sweep.spec import load_spec, train_tasks

    if args.spec:
        return load_spec(args.spec, "--spec")
    return train_tasks(
        args.seeds, args.algos, args.presets,
        total_timesteps=args.total_timesteps, runs_dir=args.runs_dir,
    )  # fmt: skip


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run the sweep ``args`` describe; 0 when every task finished, 1 when some failed. A
    ``TypeError`` of its task specs is a user error."""
    from baselines.sweep.engine import run_sweep

    try:
        report = run_sweep(
            sweep_tasks(args), args.out, backend=args.backend, workers=args.workers,
            address=args.address, cpus_per_task=args.cpus_per_task, retries=args.retries,
            task_timeout=args.task_timeout,
            overwrite=args.overwrite, log=None if args.quiet else sys.stderr,
        )  # fmt: skip
    except TypeError as exc:
        raise UsageError(str(exc)) from exc
    return 0 if report.ok else 1
