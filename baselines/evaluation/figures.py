"""Figures of an evaluation: the paper's Fig. 6 per mission, and the cost distributions.

Both are written as PNG, atomically. Matplotlib is imported on first use (Agg backend).
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np

from auv_gym.io import write_atomic
from auv_gym.validation import require_extra
from baselines.evaluation.agents import REFERENCE_AGENT
from baselines.evaluation.records import Evaluation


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
                   levels=8, linewidths=0.6, cmap="viridis", zorder=0)  # fmt: skip


def fig6(ev: Evaluation, mission: str, path: Path, background: Any = None) -> None:
    """Fig. 6 for one mission: a panel per setting with every agent's episode-0 trajectory,
    the episode's current field (quiver) and the targets (dashed circles of radius delta).

    ``background`` (an :class:`auv_gym.fields.UncertaintyField`) adds ``R`` as contours.
    """
    from auv_gym.currents import CurrentBank
    from auv_gym.envs.rendering import draw_mission

    plt = _pyplot()
    n = len(ev.settings)
    fig, axes = plt.subplots(1, n, figsize=(5.2 * n, 5.4), squeeze=False)
    wp = ev.missions[mission]
    for ax, s in zip(axes[0], ev.settings, strict=True):
        cfg = s.config(ev.base_config)
        place = ev.placements.get((s.name, mission))
        bank = CurrentBank.from_config(cfg) if place is not None else None
        trajs = {a: ev.trajectories[(a, s.name, mission)][:, :2] for a in ev.agents
                 if (a, s.name, mission) in ev.trajectories}  # fmt: skip
        if background is not None:
            _contours(ax, background, np.concatenate([wp, *trajs.values()]))
        draw_mission(ax, wp, cfg.delta, bank=bank, placement=place, trajectories=trajs)
        ax.set_title(s.label)
        ax.legend(loc="best", fontsize=8)
    fig.suptitle(f"Mission {mission}: trajectories of episode 0 (same noise for every agent)")
    _save_figure(fig, path)
    plt.close(fig)


def cost_figure(ev: Evaluation, path: Path, reference: str = REFERENCE_AGENT) -> None:
    """Distributions of mission cost per agent (a panel per setting, all missions; a failed
    mission at its failure charge, :func:`~baselines.evaluation.records.mission_cost`),
    and of the paired differences agent - reference."""
    plt = _pyplot()
    n = len(ev.settings)
    has_ref = reference in ev.agents and len(ev.agents) > 1
    rows = 2 if has_ref else 1
    fig, axes = plt.subplots(rows, n, figsize=(4.6 * n, 3.8 * rows), squeeze=False)
    rng = np.random.default_rng(0)  # jitter of the dots only
    ev.complete_mission_costs()
    index = {(r.agent, r.setting, r.mission, r.episode): r.mission_cost for r in ev.episodes}
    ref_missions = set(ev.missions_of(reference)) if has_ref else set()
    for k, s in enumerate(ev.settings):
        ax = axes[0][k]
        here = [a for a in ev.agents if ev.runs(a, s.name)]
        data = [[r.mission_cost for r in ev.episodes if r.agent == a and r.setting == s.name]
                for a in here]  # fmt: skip
        ax.boxplot(data, showfliers=False)
        ax.set_xticks(range(1, len(here) + 1), here, rotation=30, fontsize=8)
        for j, d in enumerate(data):
            ax.plot(1 + j + rng.uniform(-0.15, 0.15, len(d)), d, ".", ms=3, alpha=0.5)
        ax.set_title(s.label)
        ax.set_ylabel("mission cost")
        if not has_ref or not ev.runs(reference, s.name):
            continue
        ax2 = axes[1][k]
        for a in here:
            if a != reference:
                keys = [(m, e) for m in ev.missions_of(a) if m in ref_missions
                        for e in range(ev.n_episodes)]  # fmt: skip
                d = [index[(a, s.name, m, e)] - index[(reference, s.name, m, e)] for m, e in keys]
                ax2.hist(d, bins=30, alpha=0.5, label=a)
        ax2.axvline(0.0, color="k", lw=0.8)
        ax2.set_xlabel(f"mission cost − {reference} (paired, per episode)")
        if len(here) > 1:
            ax2.legend(fontsize=8)
    fig.tight_layout()
    _save_figure(fig, path)
    plt.close(fig)
