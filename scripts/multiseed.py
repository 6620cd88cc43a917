"""Multi-seed results: evaluate every seed's trained model, then aggregate with rliable.

The intended runs (5 PPO seeds per shipped setting; SAC and TD3, 3 seeds, on paper and
extended), each a resumable sweep (``auv-gym sweep``; ``--backend ray --address auto`` on
a cluster):

    # 1. train: one run folder <algo>-<setting>-s<seed>/model.zip per run
    auv-gym sweep runs/sweep-ppo --seeds 0 1 2 3 4 --algos ppo \\
        --settings paper extended patch --runs-dir runs/multiseed
    auv-gym sweep runs/sweep-offpolicy300k --spec results/multiseed/offpolicy_sweep.yml
    # 2. evaluate each seed beside the blind HJB and the oracle (common random numbers),
    #    then aggregate: IQM, profiles, P(X > HJB) per setting
    python scripts/multiseed.py runs/multiseed --out reports/multiseed --max-sa 3 \\
        --episodes 16 --workers 2
    # 3. re-aggregate with other bootstrap parameters, without re-evaluating
    auv-gym aggregate reports/multiseed --reps 50000 --force

Step 2 writes ``<out>/<run>.json`` per evaluated seed (finished ones are skipped on a
rerun), the per-seed reports under ``<out>/reports/<run>/``, and the aggregate files
(:mod:`baselines.aggregate.report`) into ``<out>``. The work is in
:func:`baselines.aggregate.run_multiseed` and :func:`baselines.aggregate.aggregate`.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence


def build_parser() -> argparse.ArgumentParser:
    from baselines.aggregate.multiseed import DEFAULT_SETTINGS

    p = argparse.ArgumentParser(prog="multiseed", description=__doc__.split("\n\n")[0])
    p.add_argument("runs", nargs="+", help="run folders <agent>-s<seed>/ or folders of them")
    p.add_argument("--out", required=True, help="output folder (sweep results, reports, aggregate)")
    p.add_argument("--settings", nargs="+", default=list(DEFAULT_SETTINGS))
    p.add_argument("--episodes", type=int, default=16, help="episodes per mission")
    p.add_argument("--seed", type=int, default=0, help="evaluation seed (episode seeds)")
    p.add_argument("--max-sa", type=int, default=None, help="first N shipped missions (0: none)")
    p.add_argument("--random", type=int, default=0, help="random missions added")
    p.add_argument("--mission-seed", type=int, default=0)
    p.add_argument("--backend", choices=["auto", "process", "ray"], default="process")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--address", default=None, help="an existing Ray cluster")
    p.add_argument("--reps", type=int, default=10_000, help="bootstrap resamples")
    p.add_argument("--force", action="store_true", help="replace existing aggregate files")
    p.add_argument(
        "--group",
        action="store_true",
        help="one evaluation per agent holding all its seeds (the blind HJB and "
        "the oracle run once per agent instead of once per seed)",
    )
    return p


def main(argv: Sequence[str] | None = None) -> int:
    from baselines.aggregate import aggregate, discover_runs, run_multiseed, write_aggregate
    from baselines.aggregate.report import markdown

    args = build_parser().parse_args(argv)
    try:
        models = discover_runs(args.runs)
        table = run_multiseed(
            models, args.out, backend=args.backend, workers=args.workers, address=args.address,
            settings=args.settings, episodes=args.episodes, seed=args.seed, max_sa=args.max_sa,
            random=args.random, mission_seed=args.mission_seed, group=args.group,
        )  # fmt: skip
        result = aggregate(table, 0, reps=args.reps)
        write_aggregate(result, table, args.out, force=args.force)
    except (ValueError, TypeError, ImportError, RuntimeError) as exc:
        print(f"multiseed: error: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 2
    print(markdown(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
