"""Suite scores of the shaped / unshaped runs -> a score table for ``auv-gym aggregate``.

    python results/shaped/table.py results/shaped/scores/*.json --out results/shaped/score_table.csv
    auv-gym aggregate --table results/shaped/score_table.csv --out results/shaped/aggregate

Each input is an ``auv-gym score --out`` file named ``<agent>-s<seed>.json``. Rows: the
per-mission (mission track) and per-leg (leg track) normalised scores, setting
``<tier>-<track>``, and the blind law (``HJB``, 0) and the oracle (1) by definition.
Also prints, per file, the whole-track suite scores, reach and time-limit counts (Markdown).
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import re
from pathlib import Path

from auv_gym.io import write_text_atomic

TRACKS = {"mission": "missions", "leg": "legs"}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("scores", nargs="+", type=Path)
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["setting", "agent", "seed", "mission", "score"])
    refs = set()
    print("| run | tier | mission score [95 %] | leg score [95 %] | reached | time limit |")
    print("|---|---|---|---|---|---|")
    for path in sorted(args.scores):
        m = re.fullmatch(r"(.+)-s(\d+)", path.stem)
        if m is None:
            raise SystemExit(f"{path}: name must be <agent>-s<seed>.json")
        agent, seed = m.group(1), int(m.group(2))
        for tier, res in json.loads(path.read_text())["results"].items():
            for track, key in TRACKS.items():
                for row in res[key]:
                    w.writerow([f"{tier}-{track}", agent, seed, row["name"], row["score"]])
                    refs.add((f"{tier}-{track}", row["name"]))
            n = sum(r["episodes"] for r in res["missions"])
            print(f"| {path.stem} | {tier} | {res['score']:.3f} [{res['ci'][0]:.3f}, "
                  f"{res['ci'][1]:.3f}] | {res['leg_score']:.3f} [{res['leg_ci'][0]:.3f}, "
                  f"{res['leg_ci'][1]:.3f}] | {res['reached_rate']:.3f} of {n} | "
                  f"{res['time_limit_rate']:.3f} |")  # fmt: skip
    for setting, name in sorted(refs):
        w.writerow([setting, "HJB", 0, name, 0.0])
        w.writerow([setting, "oracle", 0, name, 1.0])
    write_text_atomic(args.out, buf.getvalue())


if __name__ == "__main__":
    main()
