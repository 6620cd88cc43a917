"""``auv-gym aggregate``'s arguments (the statistics are in :mod:`baselines.aggregate`).

They are defined here, importing nothing of the library, so that ``auv-gym aggregate``
goes through the same parser and the same one-line error handler as every other
subcommand (``baselines.cli.main``).
"""

from __future__ import annotations

import argparse
from typing import Any

from baselines.cli.args import nonneg_int, positive_int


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
    p.add_argument("--blind", default=None,
                   help="the agent scoring 0, reference of P(X > blind) (default: HJB)")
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


def cmd_aggregate(args: argparse.Namespace) -> Any:
    """:func:`baselines.aggregate.cmd_aggregate`; rliable missing is a user error."""
    from baselines.cli.args import UsageError

    try:
        from baselines.aggregate.cli import cmd_aggregate as run
    except ImportError as exc:
        raise UsageError(f"auv-gym aggregate needs its extra dependencies: {exc}") from exc
    try:
        return run(args)
    except ImportError as exc:  # rliable, imported on first use
        raise UsageError(f"needs rliable (pip install 'auv_gym[stats]'): {exc}") from exc
