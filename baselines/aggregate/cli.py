"""``auv-gym aggregate``: rliable statistics of evaluation reports' normalised scores.

auv-gym aggregate reports/benchmark                        # one report, files written into it
auv-gym aggregate reports/multiseed --out reports/agg      # a multi-seed folder (its reports/)
auv-gym aggregate --table scores.csv --out reports/agg     # setting,agent,seed,mission,score
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from baselines.aggregate.table import ScoreTable
from baselines.evaluation.agents import ORACLE_AGENT, REFERENCE_AGENT


def add_aggregate_arguments(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The aggregate's arguments, on ``p`` (a sub-command parser or a fresh one)."""
    p.add_argument(
        "reports",
        nargs="*",
        default=[],
        help="evaluation report folders (summary.json + scores.csv), or multi-seed "
        "output folders (their reports/ subfolder)",
    )
    p.add_argument(
        "--table",
        action="append",
        default=[],
        metavar="CSV",
        help="a score table CSV (setting, agent, seed, mission, score); repeatable",
    )
    p.add_argument(
        "--out", default=None, help="output folder (default: the one report folder given)"
    )
    p.add_argument(
        "--blind",
        default=REFERENCE_AGENT,
        help="the agent scoring 0, reference of P(X > blind) (default: %(default)s)",
    )
    p.add_argument("--oracle", default=ORACLE_AGENT, help="the agent scoring 1 (recorded)")
    p.add_argument("--settings", nargs="+", default=None, help="only these settings")
    p.add_argument("--reps", type=int, default=10_000, help="bootstrap resamples of intervals")
    p.add_argument(
        "--profile-reps",
        type=int,
        default=2_000,
        help="bootstrap resamples of the performance profiles",
    )
    p.add_argument("--confidence", type=float, default=0.95, help="interval coverage")
    p.add_argument("--seed", type=int, default=0, help="seed of every bootstrap")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--force", action="store_true", help="replace existing aggregate files")
    return p  # fmt: skip


def _table(args: argparse.Namespace) -> ScoreTable:
    from baselines.aggregate.multiseed import REPORTS, seed_table
    from baselines.aggregate.table import merge, read_report, read_table_csv

    parts = []
    for r in map(Path, args.reports):
        if not (r / "summary.json").is_file() and (r / REPORTS).is_dir():
            parts.append(seed_table(r))
        else:
            parts.append(read_report(r))
    parts += [read_table_csv(t) for t in args.table]
    if not parts:
        raise ValueError("no input: give report folders and/or --table CSV files")
    return merge(parts)


def cmd_aggregate(args: argparse.Namespace) -> int:
    """Compute and write the aggregate ``args`` describe; prints the Markdown table."""
    from baselines.aggregate.compute import aggregate
    from baselines.aggregate.report import markdown, write_aggregate

    out = args.out
    if out is None:
        if len(args.reports) != 1 or args.table:
            raise ValueError("--out is needed unless exactly one report folder is given")
        out = args.reports[0]
    if args.seed < 0:
        raise ValueError(f"--seed must be >= 0; got {args.seed}")
    table = _table(args)
    result = aggregate(table, args.seed, blind=args.blind, oracle=args.oracle, reps=args.reps,
                       profile_reps=args.profile_reps, confidence=args.confidence,
                       settings=args.settings)  # fmt: skip
    write_aggregate(result, table, out, force=args.force, plots=not args.no_plots)
    print(markdown(result, table))
    print(f"aggregate written to {out}/")
    return 0


def aggregate_main(argv: Sequence[str] | None = None) -> int:
    """``auv-gym aggregate`` / ``python scripts/aggregate.py``; bad input: one line, status 2."""
    parser = add_aggregate_arguments(argparse.ArgumentParser(
        prog="auv-gym aggregate", description=(__doc__ or "").split("\n\n")[0],
    ))  # fmt: skip
    args = parser.parse_args(argv)
    try:
        return cmd_aggregate(args)
    except (ValueError, TypeError, ImportError) as exc:
        print(f"auv-gym aggregate: error: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 2
