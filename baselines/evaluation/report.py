"""Reports: ``table.md`` (Markdown), ``episodes.csv``, ``scores.csv``, ``summary.json``,
``trajectories.npz``.

:func:`write_report` writes them (and the figures of :mod:`baselines.evaluation.figures`)
atomically; :func:`load_evaluation` reads a report folder back into an
:class:`~baselines.evaluation.records.Evaluation`.
"""

from __future__ import annotations

import csv
import fnmatch
import io
import json
import math
from collections.abc import Mapping
from dataclasses import fields
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym.config import AUVConfig
from auv_gym.files import read_text, replace_dir
from auv_gym.io import write_atomic, write_json_atomic, write_text_atomic
from auv_gym.npz_archive import ArchiveError, NpzArchive, npz_member_checksum
from baselines.evaluation.agents import ORACLE_AGENT, REFERENCE_AGENT, Setting
from baselines.evaluation.figures import cost_figure, fig6
from baselines.evaluation.missions import UNSPECIFIED
from baselines.evaluation.records import EpisodeRecord, Evaluation, PlacementTuple, RunKey, TrackKey
from baselines.evaluation.score_report import (
    fmt_ci,
    fmt_rate,
    scope_title,
    score_table,
    scores_csv,
)
from baselines.evaluation.stats import GroupStats, PairedStats
from baselines.evaluation.summary import Summary, summarize


def _preamble(summary: Summary) -> str:
    labels = {s.name: s.label for s in summary.settings}
    return (
        "Mission cost (the benchmark's cost, and the basis of every difference and score): "
        "a completed mission (every waypoint reached) costs its eq.-9 cost, summed over the "
        "legs; a failed one (lost, or stopped by the time limit T_max) is charged "
        "(1 + ε) T_max + boundary penalty, more than any completed mission can cost, so "
        "that failing never pays. 'eq.-9 cost' is the paper's cost (−return: time + ε u² "
        "over the flown legs, + the boundary penalty when lost; nothing for unflown legs). "
        f"{summary.episodes_per_mission} episodes per mission, common random numbers "
        f"(seed {summary.seed}). Intervals: Student t per mission; over missions the "
        f"stratified mean of mission means (Welch–Satterthwaite t, the missions fixed); "
        f"'across missions': Student t over the per-mission mean differences (M − 1 "
        f"degrees of freedom, the missions a sample). 'All missions' leaves out the "
        f"missions cut to their first legs (they repeat legs of the full missions)."
        + (
            " Currents: one fixed placement per mission (its episode 0's, in "
            "`summary.json` under `current_placements`); headings and noise vary per "
            "episode, so the intervals hold for these current fields, not over fields."
            if summary.fixed_current
            else ""
        )
        + "".join(
            f" `{a}` ran only {len(ms)} of the {len(summary.missions)} missions: "
            f"{', '.join(f'`{m}`' for m in ms)}."
            for a, ms in summary.agent_missions.items()
        )
        + "".join(
            f" `{a}` ran only in the settings {', '.join(labels.get(s, s) for s in ss)}."
            for a, ss in summary.agent_settings.items()
        )
        + "".join(f" {note}" for note in (summary.run or {}).get("notes", []))
    )


def _row(g: GroupStats, p: PairedStats | None, label: str) -> str:
    diff = rel = across = "—"
    if p is not None and p.mission_cost is not None:
        diff = fmt_ci(p.mission_cost)
        rel = f"{100 * p.mission_cost.relative:+.1f} %"
        if p.mission_cost_across_missions is not None:
            across = fmt_ci(p.mission_cost_across_missions)
    return (
        f"| {label} | {g.agent} | {fmt_ci(g.mission_cost)} | {fmt_ci(g.cost)} "
        f"| {fmt_ci(g.mission_time)} "
        f"| {fmt_ci(g.waypoints_reached, 2)} | {fmt_rate(g.reached_all)} "
        f"| {fmt_rate(g.lost)} | {fmt_rate(g.truncated)} | {diff} | {rel} | {across} |"
    )


def markdown_table(summary: Summary, per_mission: bool = True) -> str:
    """The report's Markdown: a table over all missions, one per mission group, and (with
    ``per_mission``) one per mission."""
    labels = {s.name: s.label for s in summary.settings}
    ref = summary.reference
    conf = int(round(100 * summary.confidence))
    paired = {(p.agent, p.setting, p.mission): p for p in summary.paired}
    head = (f"| setting | agent | mission cost ({conf} % CI) | eq.-9 cost | mission time | "
            f"targets reached | all reached | lost | time limit | mission cost − {ref} "
            f"({conf} % CI) | relative | mission cost − {ref} across missions ({conf} % CI) |")  # fmt: skip
    rule = "|" + "---|" * 12
    lines = [_preamble(summary), ""]
    scopes = summary.scopes if per_mission else summary.scopes[: 1 + len(summary.mission_groups)]
    for scope in scopes:
        lines += [f"### {scope_title(summary, scope)}", "", head, rule]
        for g in summary.groups:
            if g.mission == scope:
                label = labels.get(g.setting, g.setting)
                lines.append(_row(g, paired.get((g.agent, g.setting, scope)), label))
        lines.append("")
    if summary.oracle is not None:
        lines += score_table(summary, per_mission)
    return "\n".join(lines)


#: ``episodes.csv``'s columns before the ``leg_time_<k>`` ones.
CSV_COLUMNS = tuple(f.name for f in fields(EpisodeRecord) if f.name != "leg_times")


def episodes_csv(ev: Evaluation) -> str:
    """All episodes, one row each; ``leg_time_<k>`` columns (blank where not reached)."""
    max_legs = max((len(r.leg_times) for r in ev.episodes), default=0)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*CSV_COLUMNS, *(f"leg_time_{k + 1}" for k in range(max_legs))])
    for r in ev.episodes:
        row = [getattr(r, c) for c in CSV_COLUMNS]
        row = [repr(v) if isinstance(v, float) else v for v in row]
        legs = [repr(t) if math.isfinite(t) else "" for t in r.leg_times]
        w.writerow(row + legs + [""] * (max_legs - len(legs)))
    return buf.getvalue()


def jsonable(obj: Any) -> Any:
    """Replace non-finite floats by None (strict JSON) and numpy scalars by Python ones."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


#: The files :func:`write_report` writes, beside one ``fig6_<mission>.png`` per mission.
REPORT_FILES = ("table.md", "episodes.csv", "summary.json", "scores.csv", "trajectories.npz",
                "costs.png")  # fmt: skip
#: The pattern of the per-mission figures.
REPORT_FIGURES = "fig6_*.png"


def is_report_file(name: str) -> bool:
    """Whether a file name in a report folder is one :func:`write_report` writes."""
    return name in REPORT_FILES or fnmatch.fnmatchcase(name, REPORT_FIGURES)


def write_report(
    ev: Evaluation,
    out_dir: str | Path,
    *,
    reference: str = REFERENCE_AGENT,
    oracle: str = ORACLE_AGENT,
    figures: bool = True,
    background: Any = None,
    echo: bool = True,
    extra: Mapping[str, Any] | None = None,
) -> dict[str, Path]:
    """Write ``table.md``, ``episodes.csv``, ``summary.json`` and the figures to ``out_dir``,
    and ``scores.csv`` when ``oracle`` (and ``reference``, the blind agent) was evaluated.

    Returns the paths by kind. ``extra`` is stored under ``"run"`` in the summary (e.g. the
    command line and the models' records); its ``"notes"`` (a list of sentences) are also
    stated in the table's preamble.

    The report is written into a staging folder first and swapped in only once complete
    (:func:`auv_gym.files.replace_dir`): a failed write (a full disk, a file-size limit)
    leaves the folder's earlier report as it was. The earlier report's files
    (:func:`is_report_file`) that the new one lacks, such as the figure of a mission no
    longer evaluated, are removed; other files in the folder are kept.
    """
    out = Path(out_dir)
    summary = summarize(ev, reference, oracle)
    if extra:
        summary.run = dict(extra)

    def build(stage: Path) -> dict[str, Path]:
        return _write_files(ev, stage, summary, reference, figures, background)

    staged = replace_dir(out, build, owned=is_report_file)
    paths = {kind: out / path.name for kind, path in staged.items()}
    if echo:
        print(markdown_table(summary, per_mission=False))
        print(f"report written to {out}/")
    return paths


def _write_files(
    ev: Evaluation, out: Path, summary: Summary, reference: str, figures: bool, background: Any
) -> dict[str, Path]:
    table = markdown_table(summary)
    paths = {
        "table": write_text_atomic(out / "table.md", "# AUVWaypoint-v0 evaluation\n\n" + table),
        "episodes": write_text_atomic(out / "episodes.csv", episodes_csv(ev)),
        "summary": write_json_atomic(out / "summary.json", jsonable(summary.to_dict())),
    }
    if summary.oracle is not None:
        paths["scores"] = write_text_atomic(out / "scores.csv", scores_csv(summary))
    paths["trajectories"] = save_trajectories(ev, out / "trajectories.npz")
    if figures:
        for m in ev.missions:
            paths[f"fig6_{m}"] = out / f"fig6_{m}.png"
            fig6(ev, m, paths[f"fig6_{m}"], background=background)
        paths["costs"] = out / "costs.png"
        cost_figure(ev, paths["costs"], reference)
    return paths


def save_trajectories(ev: Evaluation, path: Path) -> Path:
    """Episode-0 trajectories and current placements as ``.npz`` (for ``auv-gym figures``)."""
    keys = sorted(ev.trajectories)
    arrays: dict[str, np.ndarray] = {
        f"traj_{k}": ev.trajectories[key] for k, key in enumerate(keys)
    }
    pkeys = sorted(ev.placements)
    for k, key in enumerate(pkeys):
        p = ev.placements[key]
        arrays[f"place_{k}"] = np.full(4, np.nan) if p is None else np.asarray(p, dtype=np.float64)
    arrays["index_json"] = np.array(json.dumps({"trajectories": keys, "placements": pkeys}))
    # Over each member's dtype (byte order included), shape and bytes: an edited header fails.
    arrays["checksum"] = np.array(npz_member_checksum(arrays, sorted(arrays)))

    def write(fh: Any) -> None:
        np.savez_compressed(fh, **arrays)  # type: ignore[arg-type]

    return write_atomic(path, write)


def _record_from_row(row: Mapping[str, str]) -> EpisodeRecord:
    legs = [float(row[k]) if row[k] else math.nan for k in row if k.startswith("leg_time_")]
    n_targets = int(row["n_targets"])
    return EpisodeRecord(
        agent=row["agent"], setting=row["setting"], mission=row["mission"],
        episode=int(row["episode"]), seed=int(row["seed"]), n_targets=n_targets,
        mission_time=float(row["mission_time"]), cost=float(row["cost"]),
        cost_time=float(row["cost_time"]), cost_control=float(row["cost_control"]),
        cost_boundary=float(row["cost_boundary"]),
        waypoints_reached=int(row["waypoints_reached"]),
        reached_all=row["reached_all"] == "True", lost=row["lost"] == "True",
        truncated=row["truncated"] == "True", leg_times=legs[:n_targets],
        placement_field=_opt(int, row.get("placement_field")),
        placement_shift_x=_opt(float, row.get("placement_shift_x")),
        placement_shift_y=_opt(float, row.get("placement_shift_y")),
        placement_symmetry=_opt(int, row.get("placement_symmetry")),
        mission_cost=_opt(float, row.get("mission_cost")),
        failure_cost=_opt(float, row.get("failure_cost")),
    )  # fmt: skip


def _opt(kind: Any, text: str | None) -> Any:
    """``kind(text)``, or ``None`` for a blank or missing cell."""
    return None if not text else kind(text)


def _load_tracks(
    path: Path,
) -> tuple[dict[TrackKey, np.ndarray], dict[tuple[str, str], PlacementTuple | None]]:
    """The tracks and placements of ``trajectories.npz``, read through :class:`NpzArchive`
    (headers checked before any data); any damage is one ``ValueError`` naming ``path``."""
    trajectories: dict[TrackKey, np.ndarray] = {}
    placements: dict[tuple[str, str], PlacementTuple | None] = {}
    try:
        with NpzArchive(path) as npz:
            text = npz.read_text("index_json")
            index = json.loads(text)
            read = {"index_json": np.array(text)}
            for k, key in enumerate(index["trajectories"]):
                read[f"traj_{k}"] = npz.read(f"traj_{k}", kinds="f")
                trajectories[TrackKey(key[0], key[1], key[2])] = read[f"traj_{k}"]
            for k, key in enumerate(index["placements"]):
                p = read[f"place_{k}"] = npz.read(f"place_{k}", shape=(4,), kinds="f")
                placements[(key[0], key[1])] = (
                    None if np.isnan(p).any() else (int(p[0]), float(p[1]), float(p[2]), int(p[3]))
                )
            # Checked when present (reports written before the checksum have none).
            if "checksum" in npz.names and npz.read_text("checksum", max_chars=64) != (
                npz_member_checksum(read, sorted(read), npz.headers)
            ):
                raise ValueError("its checksum does not match its contents")
    except (ArchiveError, ValueError, KeyError, TypeError, IndexError) as exc:
        raise ValueError(f"{path} is not a valid trajectories file: {exc}") from None
    return trajectories, placements


def _kinds_of(summary: Mapping[str, Any]) -> dict[str, str]:
    """Mission kinds of a loaded summary (reports before kinds were recorded: the groups)."""
    if "mission_kinds" in summary:
        return dict(summary["mission_kinds"])
    kinds = dict.fromkeys(summary["missions"], UNSPECIFIED)
    for kind, names in summary.get("mission_groups", {}).items():
        kinds.update(dict.fromkeys(names, kind))
    return kinds


def load_evaluation(out_dir: str | Path) -> Evaluation:
    """Rebuild an :class:`Evaluation` from a report folder written by :func:`write_report`
    (``summary.json``, ``episodes.csv``, ``trajectories.npz``); a damaged file is one
    ``ValueError`` naming it."""
    out = Path(out_dir)
    path = out / "summary.json"
    try:
        summary = json.loads(read_text(path))
        path = out / "episodes.csv"
        with io.StringIO(read_text(path), newline="") as fh:
            records = [_record_from_row(row) for row in csv.DictReader(fh)]
    except (KeyError, TypeError, IndexError, AttributeError, ValueError) as exc:
        raise ValueError(
            f"{path} is not a valid report file: {type(exc).__name__}: {exc}"
        ) from None
    trajectories, placements = _load_tracks(out / "trajectories.npz")  # names its file
    path = out / "summary.json"
    try:
        return Evaluation(
            episodes=records,
            agents=list(summary["agents"]),
            settings=[Setting(**s) for s in summary["settings"]],
            missions={k: np.asarray(v, dtype=np.float64) for k, v in summary["missions"].items()},
            n_episodes=int(summary["episodes_per_mission"]),
            seed=int(summary["seed"]),
            base_config=AUVConfig(**summary["base_config"]),
            trajectories=trajectories,
            placements=placements,
            wall_time={RunKey.parse(k): v for k, v in summary.get("wall_time_s", {}).items()},
            mission_kinds=_kinds_of(summary),
            fixed_current=bool(summary.get("fixed_current", False)),
            agent_missions={k: list(v) for k, v in summary.get("agent_missions", {}).items()},
            agent_settings={k: list(v) for k, v in summary.get("agent_settings", {}).items()},
        )
    except (KeyError, TypeError, IndexError, AttributeError, ValueError) as exc:
        raise ValueError(
            f"{path} is not a valid report file: {type(exc).__name__}: {exc}"
        ) from None
