"""Markdown table of the failure-charge measurement from ``auv-gym score --out`` files.

python results/failure_charge/table.py results/failure_charge/scores/*.json
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def row(path: Path) -> str:
    """One model's line: score, cost, and its 192 mission episodes by how they ended."""
    r = json.loads(path.read_text(encoding="utf-8"))["results"]["strong"]
    n = sum(m["episodes"] for m in r["missions"])
    count = {k: round(r[f"{k}_rate"] * n) for k in ("reached", "time_limit", "lost")}
    per = " ".join(
        f"{round(m['time_limit_rate'] * m['episodes'])}/{round(m['lost_rate'] * m['episodes'])}"
        for m in r["missions"]
    )
    lo, hi = r["ci"]
    return (
        f"| {path.stem} | {r['score']:.3f} [{lo:.3f}, {hi:.3f}] | {r['cost']:.1f} | "
        f"{count['reached']}/{n} | {count['time_limit']} | {count['lost']} | {per} |"
    )


def main(paths: list[str]) -> None:
    print("| model | score [95 %] | mean cost | reached | time limit | lost |"
          " time limit/lost per mission |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for p in paths:
        print(row(Path(p)))


if __name__ == "__main__":
    main(sys.argv[1:])
