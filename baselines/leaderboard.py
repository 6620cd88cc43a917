"""The suite's leaderboard: ``docs/LEADERBOARD.md`` generated from ``results/leaderboard``.

An entry is one JSON file ``results/leaderboard/<agent>.<tier>.json`` holding one object
with exactly the fields of :data:`FIELDS`:

- ``agent`` (a non-empty name), ``suite_version`` (must be the installed suite's
  :data:`auv_gym.benchmark.SUITE_VERSION`), ``tier`` (one of the suite's tiers);
- ``score`` and ``ci`` ``[low, high]`` (the mission track), ``leg_score`` and ``leg_ci``
  (the leg-efficiency track): finite numbers, ``low <= high``;
- ``seeds``: the training seeds of the agent's model(s) (``[]`` for an untrained law);
- ``command``: the ``auv-gym score`` line that produced it, on the whole suite (no
  ``--episodes`` or ``--seed``; ``--out`` and ``--force`` left out); ``date``: ``YYYY-MM-DD``.

:func:`entries_from_results` turns the ``--out`` file of ``auv-gym score`` into entries;
:func:`render` writes the Markdown (one table per tier, ranked by score). The command is
``auv-gym leaderboard`` (``--add RESULTS.json --agent NAME`` to add, ``--check`` to verify
that the Markdown is up to date).
"""

from __future__ import annotations

import json
import math
import re
import shlex
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from auv_gym.benchmark import SUITE_VERSION, TIER_IDS, TIERS
from auv_gym.files import read_text

#: The fields of an entry, in this order.
FIELDS = ("agent", "suite_version", "tier", "score", "ci", "leg_score", "leg_ci", "seeds",
          "command", "date")  # fmt: skip
#: Where the entries and the generated page live (relative to the repository root).
ENTRIES_DIR = Path("results/leaderboard")
PAGE = Path("docs/LEADERBOARD.md")
_DATE = re.compile(r"^\d{4}-\d{2}-\d{2}$")
_SLUG = re.compile(r"[^A-Za-z0-9_.-]+")


def _number(value: Any, field: str, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{where}: {field} must be a finite number; got {value!r}")
    return float(value)


def _interval(value: Any, field: str, where: str) -> list[float]:
    if not isinstance(value, list) or len(value) != 2:
        raise ValueError(f"{where}: {field} must be [low, high]; got {value!r}")
    lo, hi = (_number(v, field, where) for v in value)
    if lo > hi:
        raise ValueError(f"{where}: {field} must have low <= high; got {value!r}")
    return [lo, hi]


def _check_command(command: Any, where: str) -> None:
    if not isinstance(command, str) or not command.startswith("auv-gym score "):
        raise ValueError(f"{where}: command must be the 'auv-gym score ...' line; got {command!r}")
    words = command.split()
    partial = [w for w in words if w.split("=")[0] in ("--episodes", "--seed")]
    if partial:
        raise ValueError(
            f"{where}: command must score the whole suite (no --episodes / --seed); got {command!r}"
        )


def validate_entry(entry: Any, where: str = "entry") -> dict[str, Any]:
    """``entry`` checked against the schema (module docstring) and the installed suite;
    a ``ValueError`` naming ``where`` and the field otherwise."""
    if not isinstance(entry, Mapping):
        raise ValueError(f"{where}: an entry must be a JSON object; got {type(entry).__name__}")
    missing = [f for f in FIELDS if f not in entry]
    extra = sorted(set(entry) - set(FIELDS))
    if missing or extra:
        raise ValueError(f"{where}: missing fields {missing}, unknown fields {extra}")
    if not isinstance(entry["agent"], str) or not entry["agent"].strip():
        raise ValueError(f"{where}: agent must be a non-empty name; got {entry['agent']!r}")
    if entry["suite_version"] != SUITE_VERSION:
        raise ValueError(
            f"{where}: suite_version {entry['suite_version']!r} is not the suite's "
            f"{SUITE_VERSION!r}; re-score the agent"
        )
    if entry["tier"] not in TIERS:
        raise ValueError(f"{where}: tier must be one of {list(TIERS)}; got {entry['tier']!r}")
    seeds = entry["seeds"]
    if not isinstance(seeds, list) or any(
        isinstance(s, bool) or not isinstance(s, int) or s < 0 for s in seeds
    ):
        raise ValueError(f"{where}: seeds must be a list of integers >= 0; got {seeds!r}")
    _check_command(entry["command"], where)
    if not isinstance(entry["date"], str) or not _DATE.match(entry["date"]):
        raise ValueError(f"{where}: date must be YYYY-MM-DD; got {entry['date']!r}")
    out = {f: entry[f] for f in FIELDS}
    out["score"] = _number(entry["score"], "score", where)
    out["leg_score"] = _number(entry["leg_score"], "leg_score", where)
    out["ci"] = _interval(entry["ci"], "ci", where)
    out["leg_ci"] = _interval(entry["leg_ci"], "leg_ci", where)
    return out


def load_entries(folder: str | Path = ENTRIES_DIR) -> list[dict[str, Any]]:
    """Every ``*.json`` entry of ``folder``, validated; one (agent, tier) at most once."""
    entries: list[dict[str, Any]] = []
    seen: dict[tuple[str, str], str] = {}
    for path in sorted(Path(folder).glob("*.json")):
        text = read_text(path)  # regular files only: a FIFO named *.json would block
        try:
            data = json.loads(text)
        except ValueError as exc:
            raise ValueError(f"{path}: not valid JSON ({exc})") from exc
        entry = validate_entry(data, str(path))
        key = (entry["agent"], entry["tier"])
        if key in seen:
            raise ValueError(f"{path}: {key[0]} on {key[1]} is also in {seen[key]}")
        seen[key] = path.name
        entries.append(entry)
    return entries


def entry_name(entry: Mapping[str, Any]) -> str:
    """The file name of ``entry``: ``<agent>.<tier>.json`` (odd characters as ``-``)."""
    return f"{_SLUG.sub('-', entry['agent']).strip('-.') or 'agent'}.{entry['tier']}.json"


def scoring_command(command: str) -> str:
    """``command`` without the options that do not change the scores (``--out FILE``,
    ``--force``, ``--torch-threads N``)."""
    words, out = shlex.split(command), []
    skip = False
    for w in words:
        if skip:
            skip = False
        elif w in ("--out", "--torch-threads"):
            skip = True
        elif w != "--force" and not w.startswith(("--out=", "--torch-threads=")):
            out.append(w)
    return shlex.join(out)


def entries_from_results(
    doc: Mapping[str, Any], agent: str | None = None, seeds: Iterable[int] | None = None
) -> list[dict[str, Any]]:
    """The entries (one per tier) of an ``auv-gym score --out`` document; ``agent`` and
    ``seeds`` default to the document's (its policy's name, its training seed)."""
    try:
        name = agent or str(doc["agent"])
        trained = doc.get("training_seed")
        seed_list = list(seeds) if seeds is not None else ([] if trained is None else [trained])
        out = []
        for tier, r in doc["results"].items():
            raw = {"agent": name, "suite_version": doc["suite_version"], "tier": tier,
                   "score": r["score"], "ci": list(r["ci"]), "leg_score": r["leg_score"],
                   "leg_ci": list(r["leg_ci"]), "seeds": seed_list,
                   "command": scoring_command(doc["command"]),
                   "date": str(doc["date"])[:10]}  # fmt: skip
            out.append(validate_entry(raw, f"{name} on {tier}"))
    except (KeyError, TypeError, AttributeError) as exc:
        raise ValueError(f"not the results of auv-gym score --out (no field {exc})") from exc
    return out


def _cell(score: float, ci: list[float]) -> str:
    return f"{score:.3f} [{ci[0]:.3f}, {ci[1]:.3f}]"


def render(entries: Iterable[Mapping[str, Any]]) -> str:
    """``docs/LEADERBOARD.md``: one table per tier, ranked by the mission score."""
    entries = list(entries)
    lines = [
        f"# Leaderboard: suite `{SUITE_VERSION}`",
        "",
        "Generated by `auv-gym leaderboard` from `results/leaderboard/*.json`; do not edit by "
        "hand. Score: the mission track (0 = the blind HJB law, 1 = the oracle), paired per "
        "episode against the suite's shipped references, with its 95 % interval. Leg score: "
        "the leg-efficiency track (fixed single legs, no binding time limit). Seeds: the "
        "training seeds of the agent's model.",
        "",
        "Add an agent: `auv-gym score POLICY --tier all --out my.json`, then "
        "`auv-gym leaderboard --add my.json --agent NAME`.",
    ]
    for tier in TIERS:
        rows = sorted((e for e in entries if e["tier"] == tier),
                      key=lambda e: (-e["score"], e["agent"]))  # fmt: skip
        if not rows:
            continue
        lines += ["", f"## {tier} (`{TIER_IDS[tier]}`)", "",
                  "| rank | agent | score | leg score | seeds | date | command |",
                  "|---:|---|---|---|---|---|---|"]  # fmt: skip
        for rank, e in enumerate(rows, 1):
            seeds = ", ".join(str(s) for s in e["seeds"]) or "—"
            lines.append(
                f"| {rank} | {e['agent']} | {_cell(e['score'], e['ci'])} | "
                f"{_cell(e['leg_score'], e['leg_ci'])} | {seeds} | {e['date']} | "
                f"`{e['command']}` |"
            )
    return "\n".join(lines) + "\n"
