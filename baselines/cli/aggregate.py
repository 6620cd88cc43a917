"""``auv-gym aggregate``: rliable statistics of evaluation reports' normalised scores (the
statistics are in :mod:`baselines.aggregate`; building the parser imports none of it).

auv-gym aggregate reports/benchmark                        # one report, files written into it
auv-gym aggregate reports/multiseed --out reports/agg      # a multi-seed folder (its reports/)
auv-gym aggregate --table scores.csv --out reports/agg     # setting,agent,seed,mission,score
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from baselines.cli.args import UsageError, check_out_dir, claim, nonneg_int, positive_int


def confidence(text: str) -> float:
    """An interval coverage: a number in [0.5, 1)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number in [0.5, 1); got {text!r}") from None
    if not 0.5 <= value < 1.0:
        raise argparse.ArgumentTypeError(f"must be a number in [0.5, 1); got {text!r}")
    return value


# fmt: off
def add_aggregate_arguments(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """The aggregate's arguments, on ``p`` (a sub-command parser or a fresh one)."""
    p.add_argument("reports", nargs="*", default=[],
                   help="evaluation report folders (summary.json + scores.csv), or multi-seed "
                   "output folders (their reports/ subfolder)")
    p.add_argument("--table", action="append", default=[], metavar="CSV",
                   help="a score table CSV (setting, agent, seed, mission, score); repeatable")
    p.add_argument("--out", default=None,
                   help="output folder (default: the one report folder given)")
    p.add_argument("--reference", "--blind", dest="reference", default=None, metavar="AGENT",
                   help="the reference agent: scoring 0, and Y of P(X > Y) (default: HJB; "
                   "--blind is its old name)")
    p.add_argument("--oracle", default=None,
                   help="the agent scoring 1 (recorded; default: oracle)")
    p.add_argument("--settings", nargs="+", default=None, help="only these settings")
    p.add_argument("--reps", type=positive_int, default=10_000,
                   help="bootstrap resamples of intervals")
    p.add_argument("--profile-reps", type=positive_int, default=2_000,
                   help="bootstrap resamples of the performance profiles")
    p.add_argument("--confidence", type=confidence, default=0.95,
                   help="interval coverage, in [0.5, 1)")
    p.add_argument("--seed", type=nonneg_int, default=0, help="seed of every bootstrap")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--force", action="store_true", help="replace existing aggregate files")
    return p
# fmt: on


def _table(args: argparse.Namespace) -> Any:
    """The score table of the report folders (multi-seed folders: their ``reports/``) and
    ``--table`` CSV files."""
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


def _run(args: argparse.Namespace) -> int:
    from baselines.aggregate.compute import aggregate
    from baselines.aggregate.report import markdown, write_aggregate
    from baselines.evaluation.agents import ORACLE_AGENT, REFERENCE_AGENT

    out = _check_out(args)
    table = _table(args)
    blind = args.reference or REFERENCE_AGENT
    with claim(out / "aggregate.json", f"--out {str(out)!r}"):
        result = aggregate(table, args.seed, blind=blind, oracle=args.oracle or ORACLE_AGENT,
                           reps=args.reps, profile_reps=args.profile_reps,
                           confidence=args.confidence, settings=args.settings)  # fmt: skip
        write_aggregate(result, table, out, force=args.force, plots=not args.no_plots)
    print(markdown(result, table))
    print(f"aggregate written to {out}/")
    return 0


def cmd_aggregate(args: argparse.Namespace) -> int:
    """Compute and write the aggregate ``args`` describe; prints the Markdown table. The
    output folder is checked first, the input tables are read and checked next, and the
    folder is claimed (:func:`baselines.cli.args.claim`) while the aggregate is computed
    and written. rliable missing is a user error."""
    try:
        return _run(args)
    except ImportError as exc:  # rliable, imported on first use
        raise UsageError(f"needs rliable (pip install 'auv_gym[stats]'): {exc}") from exc
