"""``auv-gym multiseed`` and ``auv-gym ship-best``: the multi-seed workflow's two steps
(the work is in :mod:`baselines.aggregate.multiseed` and
:mod:`baselines.aggregate.ship_best`; building these parsers imports neither);
``auv-gym dagger``: imitation of the oracle (:mod:`baselines.imitation`).

auv-gym multiseed runs/multiseed --out reports/multiseed --max-sa 3 --episodes 16 --workers 2
auv-gym ship-best results/multiseed/per_seed.csv runs/seed0 runs/multiseed [--force]
auv-gym dagger results/dagger/patch5 --seeds 0,1,2,3,4
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from baselines.cli.args import UsageError, nonneg_int, positive_float, positive_int


def cmd_multiseed(args: argparse.Namespace) -> int:
    """Evaluate every seed's model (a resumable sweep in ``--out``), then aggregate them
    with rliable and print the Markdown table."""
    from baselines.aggregate.compute import aggregate
    from baselines.aggregate.multiseed import DEFAULT_SETTINGS, discover_runs, run_multiseed
    from baselines.aggregate.report import markdown, write_aggregate

    try:
        models = discover_runs(args.runs)
        table = run_multiseed(
            models, args.out, backend=args.backend, workers=args.workers, address=args.address,
            settings=args.settings or list(DEFAULT_SETTINGS), episodes=args.episodes,
            seed=args.seed, max_sa=args.max_sa, random=args.random,
            mission_seed=args.mission_seed, group=args.group,
        )  # fmt: skip
        result = aggregate(table, 0, reps=args.reps)
        write_aggregate(result, table, args.out, force=args.force)
    except (TypeError, ImportError, RuntimeError) as exc:
        raise UsageError(str(exc)) from exc
    print(markdown(result))
    return 0


def cmd_ship_best(args: argparse.Namespace) -> int:
    """Ship each trained agent's best seed of ``per_seed.csv``."""
    from baselines.aggregate.ship_best import BEST_DIR, ship_best

    out = BEST_DIR if args.out is None else args.out
    for agent, dest in ship_best(args.per_seed, args.runs, out, args.force).items():
        print(f"{agent}: -> {dest}")
    return 0


def _ints(name: str, text: str) -> tuple[int, ...]:
    try:
        out = tuple(int(n) for n in text.split(","))
    except ValueError:
        raise UsageError(f"{name}: comma-separated integers >= 0 expected; got {text!r}") from None
    if any(n < 0 for n in out):
        raise UsageError(f"{name}: comma-separated integers >= 0 expected; got {text!r}")
    return out


def dagger_config(args: argparse.Namespace) -> Any:
    """The :class:`~baselines.imitation.dagger.DaggerConfig` of ``auv-gym dagger``'s flags
    (a ``ValueError`` naming the flag for a bad training tier or pool list)."""
    from auv_gym.benchmark.tiers import check_tier
    from baselines.imitation.dagger import DaggerConfig

    obs = {"patch_size": args.patch_size, "patch_spacing": args.patch_spacing}
    legs = _ints("--leg-pools", args.leg_pools) if args.leg_pools else ()
    pools = _ints("--pools", args.pools)
    try:
        train = tuple(check_tier(t) for t in args.train_tiers.split(","))
    except ValueError as exc:
        raise UsageError(f"--train-tiers: {exc}") from None
    if len(set(train)) != len(train):
        raise UsageError(f"--train-tiers: a tier is named twice; got {args.train_tiers!r}")
    if len(pools) != len(train):
        raise UsageError(f"--pools: one size per --train-tiers tier ({len(train)}); "
                         f"got {args.pools!r}")  # fmt: skip
    return DaggerConfig(tiers=train, rounds=args.rounds, grad_steps=args.grad_steps, obs=obs,
                        pool_sizes=pools, leg_pool_sizes=legs, oracle_h=args.oracle_h)  # fmt: skip


def cmd_dagger(args: argparse.Namespace) -> int:
    """Train, save and score the DAgger seeds (each seed's finished model and scores are
    kept), then print the IQM per tier and track."""
    from baselines.cli.args import set_torch_threads
    from baselines.imitation.experiment import aggregate_saved, run_experiment

    set_torch_threads(1)
    try:
        seeds = list(_ints("--seeds", args.seeds))
        cfg = dagger_config(args)
        tiers = args.tiers.split(",")
        res = aggregate_saved(args.out) if args.aggregate_only else run_experiment(
            args.out, seeds, cfg, tiers=tiers, episodes=args.episodes, force=args.force,
            log=lambda s: print(s, flush=True))  # fmt: skip
    except (ValueError, ImportError) as exc:
        raise UsageError(str(exc)) from exc
    for s in res.settings:
        for e in s.estimates:
            if e.agent == "DAgger" and e.metric == "iqm":
                print(f"{s.setting}: IQM {e.estimate:.3f} [{e.ci_low:.3f}, {e.ci_high:.3f}] "
                      f"({e.n_runs} seeds x {e.n_missions})")  # fmt: skip
    return 0


# fmt: off
def add_experiment_parsers(sub: Any) -> None:
    """The ``multiseed`` and ``ship-best`` sub-commands."""
    p = sub.add_parser("multiseed", help="evaluate every training seed, then aggregate them")
    p.add_argument("runs", nargs="+", help="run folders <agent>-s<seed>/ or folders of them")
    p.add_argument("--out", required=True, help="output folder (sweep results, reports, aggregate)")
    p.add_argument("--settings", nargs="+", default=None,
                   help="evaluation settings (default: b_gp_current c_gp_sigma025 "
                   "d_strong_currents)")
    p.add_argument("--episodes", type=positive_int, default=16, help="episodes per mission")
    p.add_argument("--seed", type=nonneg_int, default=0, help="evaluation seed (episode seeds)")
    p.add_argument("--max-sa", type=nonneg_int, default=None,
                   help="first N shipped missions (0: none)")
    p.add_argument("--random", type=nonneg_int, default=0, help="random missions added")
    p.add_argument("--mission-seed", type=nonneg_int, default=0)
    p.add_argument("--backend", choices=["auto", "process", "ray"], default="process")
    p.add_argument("--workers", type=positive_int, default=1)
    p.add_argument("--address", default=None, help="an existing Ray cluster")
    p.add_argument("--reps", type=positive_int, default=10_000, help="bootstrap resamples")
    p.add_argument("--force", action="store_true", help="replace existing aggregate files")
    p.add_argument("--group", action="store_true",
                   help="one evaluation per agent holding all its seeds (the blind HJB and "
                   "the oracle run once per agent instead of once per seed)")
    p.set_defaults(func=cmd_multiseed)

    p = sub.add_parser("ship-best", help="ship each trained agent's best seed")
    p.add_argument("per_seed", help="per_seed.csv of auv-gym aggregate")
    p.add_argument("runs", nargs="+", help="folders holding <agent>-s<seed>/ runs")
    p.add_argument("--out", default=None,
                   help="where to ship (default: the shipped baselines/models/best)")
    p.add_argument("--force", action="store_true", help="replace shipped files")
    p.set_defaults(func=cmd_ship_best)

    p = sub.add_parser("dagger", help="DAgger from the oracle into a patch-observation MLP")
    p.add_argument("out", type=Path, help="output folder (models/, scores/, aggregate/)")
    p.add_argument("--seeds", default="0,1,2,3,4", help="comma-separated DAgger seeds")
    p.add_argument("--rounds", type=positive_int, default=3, help="fits (round 0: BC)")
    p.add_argument("--grad-steps", type=positive_int, default=2000, help="Adam steps per fit")
    p.add_argument("--patch-size", type=positive_int, default=5)
    p.add_argument("--patch-spacing", type=float, default=0.1)
    p.add_argument("--train-tiers", default="calm,currents,strong",
                   help="comma-separated training tiers (one policy for all of them)")
    p.add_argument("--pools", default="6,20,20",
                   help="4-leg training missions per training tier (one per --train-tiers)")
    p.add_argument("--leg-pools", default="",
                   help="single-leg training missions per training tier (one per "
                   "--train-tiers; default: none)")
    p.add_argument("--oracle-h", type=positive_float, default=0.05,
                   help="the labelling oracle's grid step (the suite's references: 0.025)")
    p.add_argument("--episodes", type=positive_int, default=None,
                   help="suite episodes per mission and leg (default: all 32)")
    p.add_argument("--tiers", default="currents,strong,calm,noisy", help="tiers scored")
    p.add_argument("--aggregate-only", action="store_true",
                   help="only aggregate the seeds saved in OUT")
    p.add_argument("--force", action="store_true", help="retrain seeds saved already")
    p.set_defaults(func=cmd_dagger)
# fmt: on
