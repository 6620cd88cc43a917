"""The per-(run, mission) table of normalised scores that the aggregates are computed from.

One row per ``(setting, agent, seed, mission)``: the agent's normalised score on the
mission (docs/MODEL.md; 0 = the blind HJB, 1 = the oracle), one training seed ("run") of
the agent. Sources:

- an evaluation report folder (:func:`read_report`): ``summary.json`` lists the missions,
  ``scores.csv`` holds each agent's score per (setting, mission) scope; an agent named
  ``<agent>-s<seed>`` is seed ``seed`` of ``<agent>``, any other name is seed 0 (a
  deterministic agent such as the blind HJB or the oracle has one run); a score marked
  not available (the oracle's headroom not clearly positive) is NaN;
- a CSV with the columns :data:`TABLE_COLUMNS` (:func:`read_table_csv`); a blank or
  ``nan`` score is NaN.

A report's ``scores.csv`` also gives each row's mean mission cost (column
``mission_cost``), kept in :attr:`ScoreTable.costs` under the same key (a CSV table has
none; ``aggregate_scores.csv`` holds the scores only).

:func:`merge` joins tables; a row given twice must carry the same score (the blind HJB
and the oracle reappear in every per-seed report with the same value).
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym.files import read_text

#: Columns of a score table CSV (input and ``aggregate_scores.csv``).
TABLE_COLUMNS = ("setting", "agent", "seed", "mission", "score")
#: ``scores.csv`` columns read from an evaluation report.
REPORT_COLUMNS = ("setting", "mission", "agent", "available", "score")
#: An agent name ``<agent>-s<seed>``: seed ``seed`` of ``<agent>``.
SEED_SUFFIX = re.compile(r"^(?P<agent>.+)-s(?P<seed>[0-9]+)$")

Key = tuple[str, str, int, str]


def split_agent(name: str) -> tuple[str, int]:
    """``("PPO-paper", 3)`` for ``"PPO-paper-s3"``; ``(name, 0)`` without a seed suffix."""
    m = SEED_SUFFIX.match(name)
    return (m["agent"], int(m["seed"])) if m else (name, 0)


@dataclass
class ScoreTable:
    """``scores[(setting, agent, seed, mission)]``: a normalised score (NaN: not available);
    ``sources[key]``: the file it came from (for error messages); ``costs[key]``: the mean
    mission cost where the source gives one."""

    scores: dict[Key, float] = field(default_factory=dict)
    sources: dict[Key, str] = field(default_factory=dict)
    costs: dict[Key, float] = field(default_factory=dict)

    def add(self, key: Key, score: float, source: str, cost: float | None = None) -> None:
        """Add one row; a key already present must hold the same score (NaN equals NaN).
        A ``cost`` is kept where the key has none yet."""
        if cost is not None and key not in self.costs:
            self.costs[key] = float(cost)
        if key in self.scores:
            old = self.scores[key]
            if not (old == score or (math.isnan(old) and math.isnan(score))):
                raise ValueError(
                    f"score of (setting, agent, seed, mission) = {key} is {old!r} in "
                    f"{self.sources[key]} but {score!r} in {source}"
                )
            return
        self.scores[key] = float(score)
        self.sources[key] = source

    def settings(self) -> list[str]:
        return list(dict.fromkeys(k[0] for k in self.scores))

    def agents(self, setting: str) -> list[str]:
        return list(dict.fromkeys(k[1] for k in self.scores if k[0] == setting))

    def seeds(self, setting: str, agent: str) -> list[int]:
        return sorted({k[2] for k in self.scores if k[0] == setting and k[1] == agent})

    def missions(self, setting: str) -> list[str]:
        return list(dict.fromkeys(k[3] for k in self.scores if k[0] == setting))

    def matrix(self, setting: str, agent: str, missions: Iterable[str]) -> np.ndarray:
        """``(n_seeds, n_missions)`` scores of ``agent``, seeds ascending; every (seed,
        mission) must be present (a ``ValueError`` names the first gap and its source)."""
        missions = list(missions)
        seeds = self.seeds(setting, agent)
        out = np.empty((len(seeds), len(missions)))
        for i, s in enumerate(seeds):
            for j, m in enumerate(missions):
                key = (setting, agent, s, m)
                if key not in self.scores:
                    src = next(v for k, v in self.sources.items() if k[:3] == key[:3])
                    raise ValueError(
                        f"setting {setting!r}: agent {agent!r} seed {s} has no score on "
                        f"mission {m!r} (from {src}); every seed needs every mission"
                    )
                out[i, j] = self.scores[key]
        return out

    def to_csv(self) -> str:
        """The table as CSV (:data:`TABLE_COLUMNS`; NaN written blank)."""
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(TABLE_COLUMNS)
        for (setting, agent, seed, mission), v in self.scores.items():
            w.writerow([setting, agent, seed, mission, repr(v) if math.isfinite(v) else ""])
        return buf.getvalue()


def merge(tables: Iterable[ScoreTable]) -> ScoreTable:
    """One table with the rows of all (:meth:`ScoreTable.add` checks repeated rows)."""
    out = ScoreTable()
    for t in tables:
        for key, v in t.scores.items():
            out.add(key, v, t.sources[key], t.costs.get(key))
    return out


def _float(text: str, where: str) -> float:
    if text.strip() == "" or text.strip().lower() == "nan":
        return math.nan
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{where}: score must be a number or blank; got {text!r}") from None
    if math.isinf(value):
        raise ValueError(f"{where}: score must be finite or blank; got {text!r}")
    return value


def _whole(row: dict[Any, Any], header: Sequence[str], where: str) -> Mapping[str, str]:
    """``row`` if it has exactly one field per column (a short row: its first missing
    column named; a long one: its field count)."""
    missing = [c for c in header if row.get(c) is None]
    if missing:
        raise ValueError(
            f"{where}: too few fields ({len(header) - len(missing)} of {len(header)}); "
            f"column {missing[0]!r} is missing"
        )
    if None in row:
        raise ValueError(
            f"{where}: too many fields ({len(header) + len(row[None])}; the header has "
            f"{len(header)} columns)"
        )
    return row


def _rows(path: Path, columns: Iterable[str]) -> list[tuple[int, Mapping[str, str]]]:
    if not path.exists():  # a folder or a FIFO: refused by read_text, naming its kind
        raise ValueError(f"{path}: no such file")
    try:
        with io.StringIO(read_text(path), newline="") as fh:
            reader = csv.DictReader(fh)
            header = reader.fieldnames or []
            missing = [c for c in columns if c not in header]
            if missing:
                raise ValueError(
                    f"{path}: missing column(s) {missing}; it has {list(header)}, needs "
                    f"{list(columns)}"
                )
            return [(i + 2, _whole(row, header, f"{path} line {i + 2}"))
                    for i, row in enumerate(reader)]  # fmt: skip
    except (UnicodeDecodeError, csv.Error) as exc:
        raise ValueError(f"{path}: not a readable CSV file ({exc})") from None


def read_table_csv(path: str | Path) -> ScoreTable:
    """A score table from a CSV with the columns ``setting, agent, seed, mission, score``."""
    path = Path(path)
    table = ScoreTable()
    for line, row in _rows(path, TABLE_COLUMNS):
        where = f"{path} line {line}"
        blank = [c for c in ("setting", "agent", "mission", "seed") if not (row[c] or "").strip()]
        if blank:
            raise ValueError(f"{where}: column {blank[0]!r} is blank")
        try:
            seed = int(row["seed"])
        except ValueError:
            raise ValueError(f"{where}: seed must be an integer; got {row['seed']!r}") from None
        key = (row["setting"].strip(), row["agent"].strip(), seed, row["mission"].strip())
        table.add(key, _float(row["score"] or "", f"{where}, column 'score'"), str(path))
    if not table.scores:
        raise ValueError(f"{path}: no rows")
    return table


def _cost(text: str | None, where: str) -> float | None:
    """A mission cost cell: ``None`` when the column is absent or the cell blank."""
    if text is None or text.strip() == "":
        return None
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{where}: must be a number or blank; got {text!r}") from None
    return value if math.isfinite(value) else None


def _report_missions(folder: Path) -> list[str]:
    path = folder / "summary.json"
    if not path.exists():
        raise ValueError(f"{folder}: no summary.json (not an evaluation report folder)")
    try:
        summary = json.loads(read_text(path))
        missions = list(summary["missions"])
    except (ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"{path}: not a report summary (no 'missions' mapping: {exc})") from None
    if not missions:
        raise ValueError(f"{path}: 'missions' is empty")
    return missions


def read_report(folder: str | Path) -> ScoreTable:
    """Per-(seed, mission) scores of every agent and setting in a report folder.

    Only the per-mission scopes of ``scores.csv`` are read (not ``all``, the groups or
    ``oracle_missions``); a row with ``available`` not ``True`` is NaN.
    """
    folder = Path(folder)
    missions = set(_report_missions(folder))
    path = folder / "scores.csv"
    if not path.is_file():
        raise ValueError(
            f"{folder}: no scores.csv (the evaluation ran without the oracle and the blind HJB, "
            "so it has no normalised scores)"
        )
    table = ScoreTable()
    for line, row in _rows(path, REPORT_COLUMNS):
        if row["mission"] not in missions:
            continue
        where = f"{path} line {line}"
        available = row["available"].strip()
        if available not in ("True", "False"):
            raise ValueError(
                f"{where}: column 'available' must be True or False; got {available!r}"
            )
        score = _float(row["score"] or "", f"{where}, column 'score'")
        agent, seed = split_agent(row["agent"])
        table.add((row["setting"], agent, seed, row["mission"]),
                  score if available == "True" else math.nan, str(path),
                  _cost(row.get("mission_cost"), f"{where}, column 'mission_cost'"))  # fmt: skip
    if not table.scores:
        raise ValueError(f"{path}: no per-mission scores")
    return table


def read_sources(
    reports: Iterable[str | Path] = (), tables: Iterable[str | Path] = ()
) -> ScoreTable:
    """:func:`merge` of the report folders' and the CSV tables' rows."""
    parts = [read_report(r) for r in reports] + [read_table_csv(t) for t in tables]
    if not parts:
        raise ValueError("no input: give report folders and/or score-table CSV files")
    return merge(parts)
