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
from baselines.cli.aggregate import add_aggregate_arguments as add_aggregate_arguments
from baselines.evaluation.agents import ORACLE_AGENT, REFERENCE_AGENT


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


def _check_out(args: argparse.Namespace) -> Path:
    """The output folder, checked before any work: a folder (or creatable), and holding
    no aggregate files unless ``--force``."""
    from baselines.aggregate.report import FILES
    from baselines.cli.args import UsageError, check_out_dir

    if args.out is None:
        if len(args.reports) != 1 or args.table:
            raise UsageError("--out is needed unless exactly one report folder is given")
        out = check_out_dir(args.reports[0], "report folder (the default --out)")
    else:
        out = check_out_dir(args.out, "--out")
    existing = [out / f for f in FILES if (out / f).exists()]
    if existing and not args.force:
        raise UsageError(f"--out: {existing[0]} exists; pass --force to replace it")
    return out


def cmd_aggregate(args: argparse.Namespace) -> int:
    """Compute and write the aggregate ``args`` describe; prints the Markdown table. The
    output folder is checked first, the input tables are read and checked next, and the
    folder is claimed (:func:`baselines.cli.args.claim`) while the aggregate is computed
    and written."""
    from baselines.aggregate.compute import aggregate
    from baselines.aggregate.report import markdown, write_aggregate
    from baselines.cli.args import claim

    out = _check_out(args)
    table = _table(args)
    blind = args.blind or REFERENCE_AGENT
    with claim(out / "aggregate.json", f"--out {str(out)!r}"):
        result = aggregate(table, args.seed, blind=blind, oracle=args.oracle or ORACLE_AGENT,
                           reps=args.reps, profile_reps=args.profile_reps,
                           confidence=args.confidence, settings=args.settings)  # fmt: skip
        write_aggregate(result, table, out, force=args.force, plots=not args.no_plots)
    print(markdown(result, table))
    print(f"aggregate written to {out}/")
    return 0


def aggregate_main(argv: Sequence[str] | None = None) -> int:
    """``auv-gym aggregate`` / ``python scripts/aggregate.py``: the status ``auv-gym
    aggregate ARGV`` exits with (bad input: one line, status 2)."""
    from baselines.cli import main

    try:
        main(["aggregate", *(sys.argv[1:] if argv is None else argv)])
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else 1
    return 0
