"""``auv-gym``: the benchmark's console script (thin; the work is in the library).

auv-gym evaluate                 # the shipped agents on the suite, vs its shipped references -> reports/suite/
auv-gym evaluate --full          # the full evaluation: every agent vs HJB and the oracle -> reports/evaluation/
auv-gym evaluate --full --all-legs   # ... with the oracle on every leg of every mission, 64 episodes
auv-gym score POLICY --tier all  # any policy (SB3 .zip, module:callable) on the suite
auv-gym suite info               # the suite's version, tiers, sizes and checksums (suite rebuild: recompute)
auv-gym leaderboard              # docs/LEADERBOARD.md from results/leaderboard/*.json
auv-gym plan --count 3           # SA-planned missions -> runs/missions/
auv-gym solve --sigma 0.25       # solve (and cache) the HJB feedback
auv-gym train --preset paper     # train PPO (--algo sac / td3: off-policy)
auv-gym figures reports/evaluation   # re-draw Fig. 6 and the cost distributions
auv-gym demo                     # one episode of each agent on one mission, as a PNG
auv-gym sweep runs/sweep --seeds 0 1 2   # resumable sweeps on Ray or a process pool
auv-gym aggregate reports/evaluation     # rliable IQM, profiles, P(improvement) of reports
auv-gym multiseed RUNS --out DIR         # evaluate every training seed, then aggregate
auv-gym ship-best per_seed.csv RUNS      # ship each agent's best seed (baselines/models/best)

Errors. A mistake in the command line, or in a file it names, is reported argparse style:
one line ``auv-gym <command>: error: <message>`` on stderr and exit status 2 (``aggregate``
included: it goes through the same parser and handler). The exceptions that count as
such user errors are :data:`USER_ERRORS`: :class:`UsageError` (raised here),
``ValueError`` (the library's convention for bad input: a field out of range, a damaged
file, an unknown name, a FIFO or device where a file belongs), and every ``OSError`` (a
missing or unreadable path, a name too long, a read-only or full disk, a file-size limit),
printed as ``<path>: <OS reason> [<ERRNO>]``. Every other exception is a bug and keeps its
traceback; so does a user error when the environment variable ``AUV_GYM_DEBUG`` is
true (``1``, ``true``, ``yes``, ``on``). ``sweep`` exits 1 when some task failed (listed
in ``<out>/failures.json``).

Concurrent commands: ``evaluate`` and ``aggregate`` claim their output folder with an
exclusive lock for the whole run (a second command into the same folder is refused at
once), and ``plan`` writes each mission and its manifest entry under the manifest's lock
(read, changed and written there). A report that ``evaluate --force`` replaces is kept
until the new one is complete (:func:`auv_gym.files.replace_dir`).

Nothing shipped in the package (``baselines/missions``, ``baselines/models``) is written
without an explicit flag (``plan --force``, ``train --ship``), and an existing output file
of ``plan`` or an existing training run is not overwritten without ``--force``.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import typing
from collections.abc import Sequence
from typing import Any

from auv_gym.validation import env_flag
from baselines.cli.aggregate import add_aggregate_arguments, cmd_aggregate
from baselines.cli.args import (
    HYPERPARAMS_FILE,
    PACKAGE_DIR,
    USER_ERRORS,
    ArgumentParser,
    LazyChoices,
    UsageError,
    check_out_dir,
    check_out_file,
    in_package,
    nonneg_float,
    nonneg_int,
    one_line,
    positive_float,
    positive_int,
)
from baselines.cli.commands import (
    cmd_demo,
    cmd_figures,
    cmd_plan,
    cmd_solve,
    cmd_train,
    train_args,
)
from baselines.cli.evaluate import (
    DEFAULT_AGENTS,
    DEFAULT_EPISODES,
    DEFAULT_ORACLE_LEGS,
    DEFAULT_ORACLE_SETTINGS,
    DEFAULT_RANDOM_MISSIONS,
    DEFAULT_REPORT_DIR,
    DEFAULT_SETTINGS,
    FULL_DEFAULTS,
    FULL_EPISODES,
    cmd_evaluate,
)
from baselines.cli.experiments import add_experiment_parsers
from baselines.cli.leaderboard import add_leaderboard_parser
from baselines.cli.score import add_score_parser
from baselines.cli.suite import DEFAULT_SUITE_DIR, SUITE_WORKERS, add_suite_parser
from baselines.cli.suite import cmd_evaluate as cmd_evaluate_main
from baselines.cli.sweep import add_sweep_arguments, cmd_sweep
from baselines.training.args import TrainArgs

#: The agents and settings of ``auv-gym demo`` (one episode each, no oracle solves).
DEMO_AGENTS = "HJB,PPO-paper,PPO-extended"
DEMO_SETTINGS = "a,b,c"
#: Where ``auv-gym plan`` writes by default (a user folder, not the shipped missions).
DEFAULT_PLAN_DIR = "runs/missions"


# fmt: off
def _add_mission_args(
    p: argparse.ArgumentParser, agents: str = DEFAULT_AGENTS, settings: str = DEFAULT_SETTINGS
) -> None:
    p.add_argument("--missions-dir", default=None,
                   help="folder of SA-planned mission JSON files (default: baselines/missions)")
    p.add_argument("--max-sa", type=nonneg_int, default=None,
                   help="use at most this many SA missions of --missions-dir (default: all)")
    p.add_argument("--random", type=nonneg_int, default=DEFAULT_RANDOM_MISSIONS,
                   help="random feasible missions between the default endpoints to add")
    p.add_argument("--mission-seed", type=nonneg_int, default=0,
                   help="seed of the random missions")
    p.add_argument("--agents", default=agents,
                   help="comma-separated: HJB, heading-law, compensating, oracle, PPO-<name> "
                   "(a shipped ppo_<name>.zip), PPO-* (every shipped one) or model .zip paths "
                   f"(default: {agents})")
    p.add_argument("--models-dir", default=None, help="shipped models (default baselines/models)")
    p.add_argument("--settings", default=settings,
                   help="a (no currents), b (GP currents), c (sigma 0.25), d (strong GP "
                   f"currents, RMS 0.8 v) (default: {settings})")
    p.add_argument("--seed", type=nonneg_int, default=0, help="seed of the episodes (CRN)")
    p.add_argument("--dt", type=positive_float, default=None,
                   help="control step (default: the env's)")
    p.add_argument("--torch-threads", type=positive_int, default=1, help="torch threads for PPO")


def _add_evaluate_args(p: argparse.ArgumentParser) -> None:
    """``auv-gym evaluate``'s own arguments (beside the mission and agent ones)."""
    p.add_argument("--episodes", type=positive_int, default=None,
                   help="episodes per tier (default: the whole suite); with --full: per "
                   f"mission (default {DEFAULT_EPISODES}, {FULL_EPISODES} with --all-legs)")
    p.add_argument("--out", default=None,
                   help=f"results folder (default {DEFAULT_SUITE_DIR}; with --full: the report "
                   f"folder, default {DEFAULT_REPORT_DIR})")
    p.add_argument("--force", action="store_true",
                   help="replace the results / report an --out folder already holds")
    p.add_argument("--full", action="store_true",
                   help="the full evaluation (missions, the oracle, a report with figures) "
                   "instead of the suite against its shipped references")
    p.add_argument("--no-figures", action="store_true", help="with --full: skip the PNG figures")
    p.add_argument("--all-legs", action="store_true",
                   help="with --full: the oracle on every leg of every mission in every setting")
    p.add_argument("--oracle-legs", type=positive_int, default=DEFAULT_ORACLE_LEGS,
                   help="without --full: the oracle runs the first this many legs of the "
                   f"SA-planned missions (default {DEFAULT_ORACLE_LEGS})")
    p.add_argument("--oracle-settings", default=DEFAULT_ORACLE_SETTINGS,
                   help="without --full: the settings the oracle runs in (default "
                   f"{DEFAULT_ORACLE_SETTINGS}: GP currents at RMS 0.4 v and 0.8 v)")
    p.add_argument("--oracle-missions-only", action="store_true",
                   help="without --full: evaluate every agent on the oracle's missions only")
    p.add_argument("--oracle-h", type=positive_float, default=None,
                   help="the oracle's grid step (solve_leg's h; default: 0.025, or 0.05 "
                   "where sigma^2 / v > 0.1, i.e. at sigma = 0.25)")
    p.add_argument("--oracle-n-theta", type=positive_int, default=64,
                   help="the oracle's headings (solve_leg's n_theta; default 64)")
    p.add_argument("--oracle-cache-dir", default="",
                   help="folder of the oracle's solved legs (default: the HJB cache folder)")
    p.add_argument("--quiet", action="store_true", help="no progress bar or solve lines")
    p.add_argument("--workers", type=positive_int, default=None,
                   help=f"without --full: processes scoring (agent, tier) pairs in parallel "
                   f"(default {SUITE_WORKERS})")


def add_train_arguments(p: argparse.ArgumentParser) -> None:
    """``auv-gym train`` 's options: one ``--<field>`` per :class:`TrainArgs` field, with its
    type (an integer's range from the field's ``min``), default, choices and help."""
    hints = typing.get_type_hints(TrainArgs)
    for f in dataclasses.fields(TrainArgs):
        meta, flag = f.metadata, "--" + f.name.replace("_", "-")
        if hints[f.name] is bool:
            negatable = meta.get("negatable", True)
            action = argparse.BooleanOptionalAction if negatable else "store_true"
            p.add_argument(flag, action=action, default=f.default, help=meta["help"])
            continue
        kind = str
        if hints[f.name] is int:
            kind = positive_int if meta.get("min", 0) >= 1 else nonneg_int
        choices = meta.get("choices")
        p.add_argument(flag, type=kind, default=f.default, choices=choices,
                       help=meta["help"] + (": %(choices)s" if choices else "")
                       + " (default: %(default)r)")


def _add_plan_parser(sub: Any) -> None:
    """``auv-gym plan``'s arguments."""
    p = sub.add_parser("plan", help="plan SA missions on the default field")
    p.add_argument("--count", type=positive_int, default=3,
                   help="missions (seeds seed .. seed+count-1)")
    p.add_argument("--seed", type=nonneg_int, default=0)
    p.add_argument("--method", default="paper", metavar="METHOD",
                   choices=LazyChoices("auv_gym.planning", "METHODS"),
                   help="the planner: %(choices)s (default: paper)")
    p.add_argument("--n", type=positive_int, default=15, help="waypoints N (paper: 15)")
    p.add_argument("--d-r", type=positive_float, default=0.3, help="D_R (paper: 0.3)")
    p.add_argument("--v-r", type=positive_float, default=2.0, help="V_R (paper: 2)")
    p.add_argument("--out", default=DEFAULT_PLAN_DIR,
                   help=f"mission folder (default: {DEFAULT_PLAN_DIR}; the shipped "
                   "baselines/missions needs --force)")
    p.add_argument("--force", action="store_true",
                   help="replace existing missions of the same name / write shipped data")
    p.add_argument("--keep-history", action="store_true", help="store the annealing record")
    p.set_defaults(func=cmd_plan)


def build_parser() -> argparse.ArgumentParser:
    """The ``auv-gym`` parser with its subcommands (it imports no library module but the
    sweep's backends)."""
    parser = ArgumentParser(
        prog="auv-gym", description="AUVWaypoint-v0 benchmark: PPO vs the paper's HJB feedback"
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {package_version()}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("evaluate", help="benchmark the agents (the README's main command)")
    _add_mission_args(p)
    _add_evaluate_args(p)
    # None: not given (the suite refuses the full evaluation's options; --full fills them in)
    p.set_defaults(func=cmd_evaluate_main, **dict.fromkeys(FULL_DEFAULTS))
    add_score_parser(sub)
    add_suite_parser(sub)
    add_leaderboard_parser(sub)

    _add_plan_parser(sub)

    p = sub.add_parser("solve", help="solve and cache the HJB feedback")
    p.add_argument("--sigma", type=positive_float, default=0.05,
                   help="noise intensity (paper: 0.05, 0.25)")
    p.add_argument("--method", default="policy_iteration", metavar="METHOD",
                   choices=LazyChoices("auv_gym.hjb", "METHODS"),
                   help="the solver: %(choices)s (default: policy_iteration)")
    p.add_argument("--n-r", type=nonneg_int, default=0, help="r intervals (0: default)")
    p.add_argument("--n-phi", type=nonneg_int, default=0, help="phi nodes (0: default)")
    p.add_argument("--n-controls", type=nonneg_int, default=0, help="controls (0: default)")
    p.set_defaults(func=cmd_solve)

    p = sub.add_parser("train", help="train PPO, SAC or TD3 on AUVWaypoint-v0")
    add_train_arguments(p)
    p.set_defaults(func=cmd_train)

    p = sub.add_parser("figures", help="re-draw Fig. 6 and the cost plot of a report folder")
    p.add_argument("report", nargs="?", default=DEFAULT_REPORT_DIR)
    p.set_defaults(func=cmd_figures)

    p = sub.add_parser("demo", help="one episode per agent on one mission, drawn as Fig. 6")
    _add_mission_args(p, DEMO_AGENTS, DEMO_SETTINGS)
    p.add_argument("--mission", default="", help="mission name (default: the first)")
    p.add_argument("--out", default="reports/demo.png", help="the PNG file")
    p.add_argument("--force", action="store_true", help="replace an existing --out file")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("sweep", help="resumable sweeps (training runs, tasks) on Ray or a pool")
    add_sweep_arguments(p)
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("aggregate", help="rliable IQM, profiles and P(improvement) of reports")
    add_aggregate_arguments(p)
    p.set_defaults(func=cmd_aggregate)
    add_experiment_parsers(sub)
    return parser
# fmt: on


def package_version() -> str:
    """The installed ``auv_gym`` distribution's version (``auv_gym.__version__`` when it is
    run from a source tree that is not installed)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("auv_gym")
    except PackageNotFoundError:
        from auv_gym import __version__

        return __version__


def main(argv: Sequence[str] | None = None) -> None:
    """Run one subcommand; a user error (:data:`USER_ERRORS`) exits 2 with one line; a
    subcommand that returns a nonzero status (``sweep`` with failed tasks) exits with it."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = argv
    try:
        status = args.func(args)
    except USER_ERRORS as exc:
        if env_flag("AUV_GYM_DEBUG"):
            raise
        parser.exit(2, f"auv-gym {args.command}: error: {one_line(exc)}\n")
    if isinstance(status, int) and status:
        sys.exit(status)


def exit_status(argv: Sequence[str]) -> int:
    """The status ``auv-gym ARGV`` exits with (0, 2 for a user error, a subcommand's own)."""
    try:
        main(argv)
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else 1
    return 0


__all__ = [
    "DEFAULT_AGENTS",
    "DEFAULT_EPISODES",
    "DEFAULT_ORACLE_LEGS",
    "DEFAULT_ORACLE_SETTINGS",
    "DEFAULT_SETTINGS",
    "DEMO_AGENTS",
    "DEMO_SETTINGS",
    "FULL_EPISODES",
    "DEFAULT_PLAN_DIR",
    "DEFAULT_RANDOM_MISSIONS",
    "DEFAULT_REPORT_DIR",
    "HYPERPARAMS_FILE",
    "PACKAGE_DIR",
    "USER_ERRORS",
    "ArgumentParser",
    "LazyChoices",
    "UsageError",
    "add_train_arguments",
    "build_parser",
    "check_out_dir",
    "check_out_file",
    "cmd_aggregate",
    "cmd_demo",
    "cmd_evaluate",
    "cmd_figures",
    "cmd_plan",
    "cmd_solve",
    "cmd_sweep",
    "cmd_train",
    "exit_status",
    "in_package",
    "main",
    "nonneg_float",
    "package_version",
    "nonneg_int",
    "positive_float",
    "positive_int",
    "train_args",
]
