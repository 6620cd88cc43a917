"""Ship each agent's best training seed: ``baselines/models/best/<algo>_<setting>.zip``.

    python scripts/ship_best.py results/multiseed/per_seed.csv runs/seed0 runs/multiseed \\
        runs/offpolicy300k [--out baselines/models/best] [--force]

The best seed of an agent (``<algo>-<setting>`` in ``per_seed.csv``, written by ``auv-gym
aggregate``) is the one with the highest mean normalised score averaged over the
evaluation settings in the file (each setting's score is itself the mean over its missions;
ties go to the lower seed). Its run folder ``<algo>-<setting>-s<seed>/`` is looked up in
the given run roots, and its ``model.zip`` is shipped with the run's record
(``model.json``) plus a ``selection`` entry: the seed, the rule, every seed's scores and
the per-seed file. The selection is made on the evaluation missions themselves, so the
best seed's score is optimistic; the aggregate over seeds is the honest figure.

Existing files are not replaced without ``--force``; every file is written atomically.
Bad input: one line on stderr, exit status 2.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
RULE = "highest mean over settings of the per-setting mean normalised score; ties: lower seed"


class UsageError(ValueError):
    pass


def read_scores(path: Path) -> dict[str, dict[int, dict[str, float]]]:
    """``{agent: {seed: {setting: mean_score}}}`` of the trained agents in ``per_seed.csv``
    (agents named ``<algo>-<setting>``; the blind HJB and the oracle are left out)."""
    if not path.is_file():
        raise UsageError(f"per_seed: {path} is not a file")
    out: dict[str, dict[int, dict[str, float]]] = defaultdict(lambda: defaultdict(dict))
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    need = {"setting", "agent", "seed", "mean_score"}
    if not rows or not need <= set(rows[0]):
        raise UsageError(f"per_seed: {path} must be a per_seed.csv with columns {sorted(need)}")
    for row in rows:
        if "-" not in row["agent"]:
            continue
        out[row["agent"]][int(row["seed"])][row["setting"]] = float(row["mean_score"])
    if not out:
        raise UsageError(f"per_seed: {path} holds no trained agent")
    return out


def best_seed(seeds: dict[int, dict[str, float]]) -> int:
    """The seed with the highest mean over its settings (lower seed on ties); every seed
    must have been scored on the same settings."""
    settings = {frozenset(v) for v in seeds.values()}
    if len(settings) != 1:
        raise UsageError(
            f"seeds were scored on different settings: {sorted(map(sorted, settings))}"
        )
    return max(sorted(seeds), key=lambda s: sum(seeds[s].values()) / len(seeds[s]))


def find_run(agent: str, seed: int, roots: Sequence[Path]) -> Path:
    name = f"{agent}-s{seed}"
    found = [r / name for r in roots if (r / name / "model.zip").is_file()]
    if not found:
        raise UsageError(f"runs: no {name}/model.zip under {[str(r) for r in roots]}")
    if len(found) > 1:
        raise UsageError(f"runs: {name} found twice: {[str(p) for p in found]}")
    return found[0]


def ship(agent: str, run: Path, selection: dict[str, Any], out: Path) -> Path:
    from baselines.training.artifacts import ship_model

    algo, setting = agent.split("-", 1)
    with open(run / "model.json", encoding="utf-8") as fh:
        record = json.load(fh)
    record = {**record, "shipped": str(run / "model.zip"), "selection": selection}
    return ship_model(run / "model.zip", setting, record, out, algo)


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="ship_best", description=__doc__.split("\n\n")[0])
    p.add_argument("per_seed", type=Path, help="per_seed.csv of auv-gym aggregate")
    p.add_argument("runs", nargs="+", type=Path, help="folders holding <agent>-s<seed>/ runs")
    p.add_argument("--out", type=Path, default=ROOT / "baselines" / "models" / "best")
    p.add_argument("--force", action="store_true", help="replace shipped files")
    args = p.parse_args(argv)
    try:
        scores = read_scores(args.per_seed)
        plan = []
        for agent in sorted(scores):
            seed = best_seed(scores[agent])
            run = find_run(agent, seed, args.runs)
            algo, setting = agent.split("-", 1)
            dest = args.out / f"{algo}_{setting}.zip"
            if not args.force and (dest.exists() or dest.with_suffix(".json").exists()):
                raise UsageError(f"--out: {dest} exists; pass --force to replace it")
            sel = {"seed": seed, "rule": RULE, "per_seed_file": str(args.per_seed),
                   "scores": {str(s): v for s, v in sorted(scores[agent].items())}}  # fmt: skip
            plan.append((agent, run, sel))
    except UsageError as exc:
        print(f"ship_best: error: {exc}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    for agent, run, sel in plan:
        dest = ship(agent, run, sel, args.out)
        print(f"{agent}: seed {sel['seed']} ({run}) -> {dest}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
