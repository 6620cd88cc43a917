"""Matplotlib rendering of a mission, as in the paper's Fig. 6."""

from __future__ import annotations

from typing import Any

import numpy as np

from auv_gym.validation import require_extra


def draw_mission(
    ax: Any,
    waypoints: np.ndarray,
    delta: float,
    *,
    bank: Any = None,
    placement: tuple[int, float, float, int] | None = None,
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

    def draw(self, env: Any) -> np.ndarray | None:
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


def render_env(env: Any) -> np.ndarray | None:
    """The single env's ``render()``: a frame (``"rgb_array"``), a window (``"human"``) or,
    without a render mode, a warning and ``None``. The renderer is made on first use;
    before the first ``reset()`` a ``RuntimeError`` says to call it."""
    if env.render_mode is None:
        import gymnasium as gym

        gym.logger.warn("render() called without a render_mode; pass render_mode to make")
        return None
    if not env.trajectory:
        raise RuntimeError("render() called before reset(); call reset() first")
    if env._renderer is None:
        env._renderer = MissionRenderer(human=env.render_mode == "human")
    frame: np.ndarray | None = env._renderer.draw(env)
    return frame
