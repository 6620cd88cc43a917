"""The shipped agents' leaderboard entries: ``auv-gym score`` of each on every tier, added
to ``results/leaderboard`` and ``docs/LEADERBOARD.md`` regenerated.

    python scripts/leaderboard_shipped.py [--jobs 2] [--force] [--agents HJB,PPO-paper]

Run from the repository root. Each agent is one ``auv-gym score POLICY --tier all`` in its
own process (``--jobs`` at a time); an existing entry is replaced only with ``--force``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

#: Leaderboard name -> POLICY of ``auv-gym score`` (paths relative to the repository root).
SHIPPED = {
    "HJB": "HJB",
    "heading-law": "heading-law",
    "PPO-paper": "baselines/models/ppo_paper.zip",
    "PPO-extended": "baselines/models/ppo_extended.zip",
    "PPO-patch": "baselines/models/ppo_patch.zip",
    "PPO-patch_strong": "baselines/models/ppo_patch_strong.zip",
}


def _cli(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "baselines.cli", *args], check=True)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--jobs", type=int, default=2, help="agents scored at once (default 2)")
    p.add_argument("--force", action="store_true", help="replace existing entries")
    p.add_argument("--agents", default=",".join(SHIPPED), help="comma-separated names")
    args = p.parse_args(argv)
    names = [n.strip() for n in args.agents.split(",") if n.strip()]
    unknown = [n for n in names if n not in SHIPPED]
    if unknown:
        p.error(f"--agents: unknown {unknown}; allowed: {list(SHIPPED)}")
    with tempfile.TemporaryDirectory() as tmp:
        outs = {n: str(Path(tmp) / f"{n}.json") for n in names}
        with ThreadPoolExecutor(max(1, args.jobs)) as pool:
            list(pool.map(lambda n: _cli("score", SHIPPED[n], "--tier", "all", "--out", outs[n]),
                          names))  # fmt: skip
        for n in names:
            _cli(
                "leaderboard", "--add", outs[n], "--agent", n, *(["--force"] if args.force else [])
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
