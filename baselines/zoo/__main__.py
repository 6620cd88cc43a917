"""``python -m baselines.zoo [--write | --check | --command PRESET [--algo ALGO]]``."""

from __future__ import annotations

import argparse
import os
import shlex
import sys

from baselines import zoo


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m baselines.zoo", description=zoo.__doc__.split("\n\n")[0]
    )
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--write", action="store_true", help="regenerate the zoo files from <algo>.yml")
    g.add_argument("--check", action="store_true", help="exit 1 if a zoo file is stale")
    g.add_argument("--command", metavar="PRESET", help="print the zoo train command of PRESET")
    p.add_argument(
        "--algo", default="ppo", help=f"algorithm of --command: one of {list(zoo.ALGOS)}"
    )
    args = p.parse_args(argv)
    if args.write:
        for path in zoo.write_files():
            print(path)
        return 0
    if args.check:
        stale = zoo.stale_files()
        for path in stale:
            print(f"stale: {path} (run python -m baselines.zoo --write)", file=sys.stderr)
        return 1 if stale else 0
    if args.algo not in zoo.ALGOS:
        print(f"--algo: must be one of {list(zoo.ALGOS)}; got {args.algo!r}", file=sys.stderr)
        return 2
    if args.command not in zoo.presets(algo=args.algo):
        print(
            f"--command: preset must be one of {zoo.presets(algo=args.algo)}"
            f" ({args.algo}.yml); got {args.command!r}",
            file=sys.stderr,
        )
        return 2
    cmd = zoo.train_command(args.command, "logs/", algo=args.algo)
    cmd[cmd.index("-conf") + 1] = os.path.relpath(cmd[cmd.index("-conf") + 1])
    print(shlex.join(["python", *cmd]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
