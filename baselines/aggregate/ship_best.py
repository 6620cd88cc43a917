"""Ship each trained agent's best seed: ``<out>/<algo>_<preset>.zip`` (``auv-gym ship-best``).

The best seed of an agent (``<algo>-<preset>`` in ``per_seed.csv``, written by ``auv-gym
aggregate``) is the one with the highest mean normalised score averaged over the
evaluation settings in the file (each setting's score is itself the mean over its missions;
ties go to the lower seed). Its run folder ``<algo>-<preset>-s<seed>/`` is looked up in
the given run roots, and its ``model.zip`` is shipped with the run's record
(``model.json``) plus a ``selection`` entry: the seed, the rule, every seed's scores and
the per-seed file. The selection is made on the evaluation missions themselves, so the
best seed's score is optimistic; the aggregate over seeds is the honest figure.

Every check runs before anything is written; existing files are not replaced without
``force``; every file is written atomically (:func:`baselines.training.artifacts.ship_model`).
"""

from __future__ import annotations

import csv
import json
import os
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from auv_gym.files import read_text
from baselines.training.artifacts import MODELS_DIR, ship_model

#: Where ``auv-gym ship-best`` ships by default.
BEST_DIR = MODELS_DIR / "best"
RULE = "highest mean over settings of the per-setting mean normalised score; ties: lower seed"


def read_scores(path: str | os.PathLike[str]) -> dict[str, dict[int, dict[str, float]]]:
    """``{agent: {seed: {setting: mean_score}}}`` of the trained agents in ``per_seed.csv``
    (agents named ``<algo>-<preset>``; the blind HJB and the oracle are left out)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"per_seed: {path} is not a file")
    out: dict[str, dict[int, dict[str, float]]] = defaultdict(lambda: defaultdict(dict))
    rows = list(csv.DictReader(read_text(path).splitlines()))
    need = {"setting", "agent", "seed", "mean_score"}
    if not rows or not need <= set(rows[0]):
        raise ValueError(f"per_seed: {path} must be a per_seed.csv with columns {sorted(need)}")
    for row in rows:
        if "-" not in row["agent"]:
            continue
        out[row["agent"]][int(row["seed"])][row["setting"]] = float(row["mean_score"])
    if not out:
        raise ValueError(f"per_seed: {path} holds no trained agent")
    return out


def best_seed(seeds: dict[int, dict[str, float]]) -> int:
    """The seed with the highest mean over its settings (lower seed on ties); every seed
    must have been scored on the same settings."""
    settings = {frozenset(v) for v in seeds.values()}
    if len(settings) != 1:
        raise ValueError(
            f"seeds were scored on different settings: {sorted(map(sorted, settings))}"
        )
    return max(sorted(seeds), key=lambda s: sum(seeds[s].values()) / len(seeds[s]))


def find_run(agent: str, seed: int, roots: Sequence[Path]) -> Path:
    """The one run folder ``<agent>-s<seed>/`` holding a ``model.zip`` under ``roots``."""
    name = f"{agent}-s{seed}"
    found = [r / name for r in roots if (r / name / "model.zip").is_file()]
    if not found:
        raise ValueError(f"runs: no {name}/model.zip under {[str(r) for r in roots]}")
    if len(found) > 1:
        raise ValueError(f"runs: {name} found twice: {[str(p) for p in found]}")
    return found[0]


def ship_plan(
    per_seed: str | os.PathLike[str],
    runs: Sequence[str | os.PathLike[str]],
    out: str | os.PathLike[str],
    force: bool = False,
) -> list[tuple[str, Path, dict[str, Any]]]:
    """``(agent, run folder, selection)`` of every agent, all checked (nothing written):
    an existing shipped file in ``out`` is refused unless ``force``."""
    scores = read_scores(per_seed)
    roots = [Path(r) for r in runs]
    plan = []
    for agent in sorted(scores):
        seed = best_seed(scores[agent])
        run = find_run(agent, seed, roots)
        algo, preset = agent.split("-", 1)
        dest = Path(out) / f"{algo}_{preset}.zip"
        if not force and (dest.exists() or dest.with_suffix(".json").exists()):
            raise ValueError(f"--out: {dest} exists; pass --force to replace it")
        sel = {"seed": seed, "rule": RULE, "per_seed_file": str(per_seed),
               "scores": {str(s): v for s, v in sorted(scores[agent].items())}}  # fmt: skip
        plan.append((agent, run, sel))
    return plan


def ship_best(
    per_seed: str | os.PathLike[str],
    runs: Sequence[str | os.PathLike[str]],
    out: str | os.PathLike[str] = BEST_DIR,
    force: bool = False,
) -> dict[str, Path]:
    """Ship every agent's best seed into ``out`` (:func:`ship_plan` first); agent -> zip."""
    plan = ship_plan(per_seed, runs, out, force)
    Path(out).mkdir(parents=True, exist_ok=True)
    shipped = {}
    for agent, run, sel in plan:
        algo, preset = agent.split("-", 1)
        record = {**json.loads(read_text(run / "model.json")),
                  "shipped": str(run / "model.zip"), "selection": sel}  # fmt: skip
        shipped[agent] = ship_model(run / "model.zip", preset, record, out, algo)
    return shipped
