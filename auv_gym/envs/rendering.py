"""Matplotlib rendering of a mission, as in the paper's Fig. 6: the figures' drawing and the
single env's ``render()`` frames."""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

import numpy as np
from numpy.typing import NDArray

from auv_gym.config import AUVConfig
from auv_gym.currents import CurrentBank
from auv_gym.envs.common import PlacementTuple
from auv_gym.validation import require_extra

if TYPE_CHECKING:
    from matplotlib.axes import Axes


class Drawable(Protocol):
    """What :class:`MissionRenderer` reads of an env (``AUVWaypointEnv`` has it)."""

    @property
    def waypoints(self) -> NDArray[np.float64]: ...
    @property
    def episode_config(self) -> AUVConfig: ...
    @property
    def current_bank(self) -> CurrentBank | None: ...
    @property
    def current_placement(self) -> PlacementTuple | None: ...
    @property
    def trajectory(self) -> list[tuple[float, float]]: ...
    @property
    def elapsed_time(self) -> float: ...
    @property
    def target_index(self) -> int: ...


def draw_mission(
    ax: Axes,
    waypoints: np.ndarray,
    delta: float,
    *,
    bank: CurrentBank | None = None,
    placement: PlacementTuple | None = None,
    trajectories: dict[str, np.ndarray] | None = None,
    margin: float = 0.4,
    n_quiver: int = 25,
    colors: dict[str, str] | None = None,
) -> None:
    """Draw currents (quiver), waypoints as dashed circles of radius ``delta`` and the
    trajectories (``{label: (T, 2) array}``, coloured by ``colors[label]`` where given) on
    ``ax``."""
    mpatches = require_extra("matplotlib.patches", "plot", "drawing a mission")

    pts = [np.asarray(waypoints)]
    for tr in (trajectories or {}).values():
        if len(tr):
            pts.append(np.asarray(tr))
    allp = np.concatenate(pts)
    lo = allp.min(axis=0) - margin
    hi = allp.max(axis=0) + margin
    if bank is not None and placement is not None:
        xs = np.linspace(lo[0], hi[0], n_quiver)
        ys = np.linspace(lo[1], hi[1], n_quiver)
        i, sx, sy, sym = placement
        cx, cy = bank.grid_velocity(i, (sx, sy), sym, xs, ys)
        ax.quiver(xs, ys, cx, cy, color="0.6", width=0.002)
    for j, (px, py) in enumerate(waypoints):
        ax.add_patch(
            mpatches.Circle((px, py), delta, fill=False, linestyle="--", color="tab:red", lw=1)
        )
        ax.annotate(str(j + 1), (px, py), textcoords="offset points", xytext=(4, 4), fontsize=7)
    ax.plot(waypoints[:, 0], waypoints[:, 1], ":", color="tab:red", lw=0.8)
    for label, tr in (trajectories or {}).items():
        tr = np.asarray(tr)
        if len(tr):
            ax.plot(tr[:, 0], tr[:, 1], lw=1.2, label=label, color=(colors or {}).get(label))
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (lon)")
    ax.set_ylabel("y (lat)")


class MissionRenderer:
    """Renders an :class:`~auv_gym.envs.waypoint.AUVWaypointEnv` to RGB or a window."""

    def __init__(self, human: bool = False) -> None:
        matplotlib = require_extra(
            "matplotlib", "plot", "rendering (render_mode 'rgb_array' or 'human')"
        )
        if not human:
            matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        self._plt = plt
        self.human = human
        if human:
            plt.ion()
        self.fig, self.ax = plt.subplots(figsize=(6, 6), dpi=80)

    def draw(self, env: Drawable) -> np.ndarray | None:
        self.ax.clear()
        draw_mission(
            self.ax,
            env.waypoints,
            env.episode_config.delta,
            bank=env.current_bank,
            placement=env.current_placement,
            trajectories={"AUV": np.asarray(env.trajectory)},
        )
        x, y = env.trajectory[-1]
        self.ax.plot([x], [y], "ko", ms=4)
        self.ax.set_title(f"t = {env.elapsed_time:.2f}   target {env.target_index + 1}")
        self.fig.canvas.draw()
        if self.human:
            self._plt.pause(0.001)
            return None
        buf = np.asarray(self.fig.canvas.buffer_rgba())  # type: ignore[attr-defined]
        return np.ascontiguousarray(buf[..., :3])

    def close(self) -> None:
        self._plt.close(self.fig)
