"""``auv-gym leaderboard``: ``docs/LEADERBOARD.md`` from ``results/leaderboard/*.json``.

    auv-gym leaderboard                                  # regenerate the page
    auv-gym leaderboard --add my.json --agent NAME       # add auv-gym score --out results
    auv-gym leaderboard --check                          # exit 1 if the page is stale

The entries and their schema: :mod:`baselines.leaderboard`.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from baselines.cli.args import UsageError, check_out_dir


def _add(args: argparse.Namespace, folder: Path) -> None:
    from auv_gym.files import read_text
    from auv_gym.io import write_json_atomic
    from baselines.leaderboard import entries_from_results, entry_name

    text = read_text(args.add)  # a FIFO or device: a ValueError naming it, not a hang
    try:
        doc = json.loads(text)
    except ValueError as exc:
        raise UsageError(f"--add {args.add!r}: not valid JSON ({exc})") from exc
    entries = entries_from_results(doc, args.agent, args.seeds)
    clash = [entry_name(e) for e in entries if (folder / entry_name(e)).exists()]
    if clash and not args.force:
        raise UsageError(f"{folder / clash[0]} already exists; pass --force to replace it")
    check_out_dir(folder, "--entries")
    folder.mkdir(parents=True, exist_ok=True)
    for entry in entries:
        write_json_atomic(folder / entry_name(entry), entry)
        print(f"wrote {folder / entry_name(entry)}")


def cmd_leaderboard(args: argparse.Namespace) -> int:
    from auv_gym.io import write_text_atomic
    from baselines.leaderboard import load_entries, render

    folder, page = Path(args.entries), Path(args.out)
    if args.add is not None:
        _add(args, folder)
    elif args.agent is not None or args.seeds is not None:
        raise UsageError("--agent and --seeds go with --add RESULTS.json")
    if not folder.is_dir():
        raise UsageError(f"--entries {args.entries!r} is not a folder")
    text = render(load_entries(folder))
    if args.check:
        current = page.read_text(encoding="utf-8") if page.is_file() else ""
        if current != text:
            print(f"{page} is not up to date with {folder}; run auv-gym leaderboard",
                  file=sys.stderr)  # fmt: skip
            return 1
        print(f"{page} is up to date")
        return 0
    write_text_atomic(page, text)
    print(f"wrote {page}")
    return 0


def add_leaderboard_parser(sub: Any) -> None:
    """``auv-gym leaderboard``'s arguments."""
    from baselines.cli.args import nonneg_int

    p = sub.add_parser("leaderboard", help="docs/LEADERBOARD.md from results/leaderboard")
    p.add_argument("--entries", default="results/leaderboard", help="the entries' folder")
    p.add_argument("--out", default="docs/LEADERBOARD.md", help="the generated page")
    p.add_argument("--add", default=None, metavar="RESULTS.json",
                   help="add the entries of an auv-gym score --out file first")  # fmt: skip
    p.add_argument("--agent", default=None, help="with --add: the agent's name")
    p.add_argument(
        "--seeds",
        type=nonneg_int,
        nargs="*",
        default=None,
        help="with --add: the training seeds (default: the model's record)",
    )
    p.add_argument("--force", action="store_true", help="with --add: replace existing entries")
    p.add_argument("--check", action="store_true",
                   help="write nothing; exit 1 if the page is not up to date")  # fmt: skip
    p.set_defaults(func=cmd_leaderboard)
