"""Figures of an evaluation: the paper's Fig. 6 per mission, and the cost distributions.

Both are written as PNG, atomically. Matplotlib is imported on first use (Agg backend).
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym.currents import CurrentBank
from auv_gym.envs.rendering import draw_mission
from auv_gym.io import write_atomic
from auv_gym.validation import require_extra
from baselines.evaluation.agents import ORACLE_AGENT, REFERENCE_AGENT
from baselines.evaluation.missions import is_cut_kind
from baselines.evaluation.records import Evaluation, TrackKey


def _pyplot() -> Any:
    matplotlib = require_extra("matplotlib", "plot", "evaluation figures")
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _save_figure(fig: Any, path: Path) -> None:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    write_atomic(path, lambda fh: fh.write(buf.getvalue()))


def _contours(ax: Any, background: Any, points: np.ndarray) -> None:
    """``background``'s values (an UncertaintyField's ``R``) as contours around ``points``."""
    lo, hi = points.min(axis=0) - 0.4, points.max(axis=0) + 0.4
    ii = (background.lon >= lo[0]) & (background.lon <= hi[0])
    jj = (background.lat >= lo[1]) & (background.lat <= hi[1])
    if ii.sum() > 1 and jj.sum() > 1:
        ax.contour(background.lon[ii], background.lat[jj], background.values[np.ix_(jj, ii)],
                   levels=8, linewidths=0.6, colors=CONTOUR_COLOR, zorder=0)  # fmt: skip


#: Trajectory colours: the reference (blind HJB) and the oracle fixed, the others from a
#: palette without red (the waypoints' circles) and grey (the current's arrows).
REFERENCE_COLOR, ORACLE_COLOR = "tab:blue", "black"
#: The uncertainty field's contours: light, in no agent's colour.
CONTOUR_COLOR = "tan"
PALETTE = ("tab:orange", "tab:green", "darkviolet", "tab:brown", "tab:pink", "tab:olive",
           "tab:cyan", "gold", "navy", "lime")  # fmt: skip


def agent_colors(agents: list[str]) -> dict[str, str]:
    """A fixed colour per agent: the same agent keeps its colour in every panel."""
    out: dict[str, str] = {}
    rest = iter(PALETTE * (1 + len(agents) // len(PALETTE)))
    for a in agents:
        out[a] = {REFERENCE_AGENT: REFERENCE_COLOR, ORACLE_AGENT: ORACLE_COLOR}.get(a) or next(rest)
    return out


def fig6(ev: Evaluation, mission: str, path: Path, background: Any = None) -> None:
    """Fig. 6 for one mission: a panel per setting with every agent's episode-0 trajectory,
    the episode's current field (grey arrows) and the targets (red dashed circles of radius
    delta); one legend for all panels, an agent in the same colour everywhere.

    ``background`` (an :class:`auv_gym.fields.UncertaintyField`) adds ``R`` as contours.
    """
    plt = _pyplot()
    n = len(ev.settings)
    fig, axes = plt.subplots(1, n, figsize=(5.2 * n, 5.6), squeeze=False)
    wp = ev.missions[mission]
    colors = agent_colors(ev.agents)
    for ax, s in zip(axes[0], ev.settings, strict=True):
        cfg = s.config(ev.base_config)
        place = ev.placements.get((s.name, mission))
        bank = CurrentBank.from_config(cfg) if place is not None else None
        trajs = {a: ev.trajectories[key][:, :2] for a in ev.agents
                 if (key := TrackKey(a, s.name, mission)) in ev.trajectories}  # fmt: skip
        if background is not None:
            _contours(ax, background, np.concatenate([wp, *trajs.values()]))
        draw_mission(ax, wp, cfg.delta, bank=bank, placement=place, trajectories=trajs,
                     colors=colors)  # fmt: skip
        ax.set_title(s.label + ("" if trajs else "\n(no agent ran this mission here)"), fontsize=10)
    handles = _fig6_handles(colors, ev, mission)
    if background is not None:
        handles.append(_line(color=CONTOUR_COLOR, lw=0.8, label="uncertainty reduction R"))
    ncol = len(handles) if len(handles) <= 8 else (len(handles) + 1) // 2
    fig.legend(handles=handles, loc="lower center", ncol=ncol, fontsize=8, frameon=False)
    fig.suptitle(f"Mission {mission}: trajectories of episode 0 (same noise for every agent)")
    fig.tight_layout(rect=(0.0, 0.05 if len(handles) <= 8 else 0.09, 1.0, 1.0))
    _save_figure(fig, path)
    plt.close(fig)


def _line(**kwargs: Any) -> Any:
    from matplotlib.lines import Line2D

    return Line2D([], [], **kwargs)


def _fig6_handles(colors: dict[str, str], ev: Evaluation, mission: str) -> list[Any]:
    ran = [a for a in ev.agents if any((a, s.name, mission) in ev.trajectories
                                       for s in ev.settings)]  # fmt: skip
    out = [_line(color=colors[a], lw=1.6, label=a) for a in ran]
    out.append(
        _line(color="tab:red", ls="--", marker="o", mfc="none", lw=1, label="waypoint (δ-ball)")
    )
    if any(ev.placements.get((s.name, mission)) is not None for s in ev.settings):
        out.append(_line(color="0.6", marker=r"$\rightarrow$", ms=10, lw=0, label="current"))
    return out


def mission_groups_by_legs(ev: Evaluation) -> dict[str, list[str]]:
    """The missions in groups of one kind and one number of legs, ``{label: [names]}``:
    a cut of two legs never shares a box with the 14-leg missions it was cut from."""
    groups: dict[str, list[str]] = {}
    for name, wp in ev.missions.items():
        kind = ev.mission_kinds.get(name) or "missions"
        legs = len(wp) - 1
        label = kind if is_cut_kind(kind) else f"{kind}, {legs} legs"
        groups.setdefault(label, []).append(name)
    return groups


@dataclass(frozen=True)
class CostBox:
    """One agent's box in one panel of :func:`cost_figure`: its mission costs (failures at
    ``failure_charges``), failure rate and mean paired difference to the reference
    (``None`` for the reference itself or without paired episodes)."""

    agent: str
    costs: list[float]
    failed: float
    delta: float | None


def cost_panels(
    ev: Evaluation, reference: str = REFERENCE_AGENT
) -> dict[tuple[str, str], tuple[list[CostBox], list[float]]]:
    """``{(group label, setting name): (boxes, failure charges)}`` for every mission group of
    :func:`mission_groups_by_legs` and setting, boxes in agent order (agents that ran)."""
    index = {(r.agent, r.setting, r.mission, r.episode): r for r in ev.episodes}
    out: dict[tuple[str, str], tuple[list[CostBox], list[float]]] = {}
    for label, names in mission_groups_by_legs(ev).items():
        for s in ev.settings:
            boxes = []
            for a in ev.agents:
                recs = [r for m in names for e in range(ev.n_episodes)
                        if (r := index.get((a, s.name, m, e))) is not None]  # fmt: skip
                if not recs:
                    continue
                pairs = [(r, index[key]) for r in recs
                         if (key := (reference, s.name, r.mission, r.episode)) in index]  # fmt: skip
                delta = (float(np.mean([float(x.mission_cost) - float(y.mission_cost)  # type: ignore[arg-type]
                                        for x, y in pairs]))
                         if a != reference and pairs else None)  # fmt: skip
                boxes.append(CostBox(a, [float(r.mission_cost) for r in recs],  # type: ignore[arg-type]
                                     float(np.mean([not r.reached_all for r in recs])), delta))  # fmt: skip
            charges = sorted({float(r.failure_cost) for r in index.values()
                              if r.setting == s.name and r.mission in names
                              and r.failure_cost is not None})  # fmt: skip
            out[(label, s.name)] = (boxes, charges)
    return out


def cost_figure(ev: Evaluation, path: Path, reference: str = REFERENCE_AGENT) -> None:
    """Distributions of mission cost per agent: a row per mission group (one kind and one
    number of legs, :func:`mission_groups_by_legs`), a panel per setting
    (:func:`cost_panels`). A failed mission counts at its failure charge
    (:func:`~baselines.evaluation.records.mission_cost`, the dashed line); a panel with
    failures has a log axis, so that the completed missions stay readable beside them, one
    without a linear axis over the completed costs. Under each box: the failure rate and the
    mean paired difference to ``reference``."""
    plt = _pyplot()
    panels = cost_panels(ev, reference)
    groups = mission_groups_by_legs(ev)
    n, rows = len(ev.settings), len(groups)
    fig, axes = plt.subplots(rows, n, figsize=(4.8 * n, 3.9 * rows), squeeze=False)
    colors = agent_colors(ev.agents)
    for i, (label, names) in enumerate(groups.items()):
        for k, s in enumerate(ev.settings):
            ax = axes[i][k]
            ax.set_title(f"{s.label}\n{label}: {len(names)} mission{'s' * (len(names) > 1)}"
                         f" × {ev.n_episodes} episodes", fontsize=9)  # fmt: skip
            _cost_panel(ax, *panels[(label, s.name)], colors)
    fig.suptitle(f"Mission cost per agent and mission group (a failed mission at the failure "
                 f"charge); Δ: mean paired difference to {reference} on the same episodes",
                 fontsize=10)  # fmt: skip
    fig.tight_layout()
    _save_figure(fig, path)
    plt.close(fig)


def _cost_panel(
    ax: Any, boxes: list[CostBox], charges: list[float], colors: dict[str, str]
) -> None:
    if not boxes:
        ax.text(0.5, 0.5, "not run", ha="center", va="center", transform=ax.transAxes)
        ax.set_axis_off()
        return
    rng = np.random.default_rng(0)  # jitter of the dots only
    ax.boxplot([b.costs for b in boxes], showfliers=False, widths=0.6)
    for j, b in enumerate(boxes):
        ax.plot(1 + j + rng.uniform(-0.18, 0.18, len(b.costs)), b.costs, ".", ms=3, alpha=0.5,
                color=colors[b.agent])  # fmt: skip
    if any(b.failed > 0 for b in boxes):  # failures sit at the charge: a log axis keeps both
        ax.set_yscale("log")
        for c in charges:
            ax.axhline(c, color="tab:red", ls="--", lw=0.8)
            ax.annotate(f"failure charge {c:.0f}", (0.01, c), xycoords=("axes fraction", "data"),
                        xytext=(0, -9), textcoords="offset points", fontsize=7, color="tab:red")  # fmt: skip
        ax.set_ylabel("mission cost (log)")
    else:  # nothing failed: a linear axis over the completed missions
        note = ", ".join(f"{c:.0f}" for c in charges)
        ax.set_title(f"{ax.get_title()}\nnone failed (failure charge {note})", fontsize=9)
        ax.set_ylabel("mission cost")
    ticks = [f"{b.agent}\n{100 * b.failed:.0f} % failed"
             + ("" if b.delta is None else f"\nΔ {b.delta:+.1f}") for b in boxes]  # fmt: skip
    ax.set_xticks(range(1, len(boxes) + 1), ticks, fontsize=7)
    ax.grid(axis="y", alpha=0.3, which="both")
