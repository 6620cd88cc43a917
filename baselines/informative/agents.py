"""Agents for ``AUVInformative-v0`` (MODEL.md §6), batched over the native vector env.

- :class:`WaypointTracker` -- the paper's HJB feedback on ``(r, phi)`` to the current
  waypoint, handing over inside its ``delta``-ball (MODEL.md §2); the last waypoint is the
  end. With the paper's plan it is the decoupled method; with
  :func:`baselines.informative.planner.plan_budgeted` the budget-aware planner.
- :class:`GreedyAgent` -- receding horizon: head for the raster cell of most remaining
  information per unit of travel time among those from which the end is still reachable
  within the time left (with a margin), tracked by the same feedback; home when none is.

Each agent's ``act(env, obs)`` returns ``(num_envs, 1)`` float32 actions; ``reset(i)``
starts sub-environment ``i``'s next episode.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from auv_gym.dynamics import relative_coordinates
from baselines.informative.guard import GUARD, LateSkipGuard, TimeRule
from baselines.informative.paths import LegModel, meets_land

FloatArray = NDArray[np.float64]


class WaypointTracker:
    """HJB tracking of one waypoint list per sub-environment (``waypoints[i]``: ``(m, 2)``,
    the first point the start, the last the end)."""

    def __init__(
        self,
        model: LegModel,
        waypoints: list[FloatArray],
        delta: float,
        *,
        guard: TimeRule | None = None,
        guard_every: int = 25,
    ) -> None:
        """``guard``: every ``guard_every`` steps, the :class:`LateSkipGuard` of that rule
        skips interior waypoints while the rest of the plan does not fit the time left
        (every baseline tracker has it, :data:`~baselines.informative.guard.GUARD`;
        ``None``: the plain tracker)."""
        self.model, self.delta = model, float(delta)
        self.guard = None if guard is None else LateSkipGuard(model, guard, guard_every)
        self._steps = 0
        width = max(len(w) for w in waypoints)
        self.wp = np.array(
            [np.concatenate([w, np.repeat(w[-1:], width - len(w), 0)]) for w in waypoints]
        )
        self.last = np.array([len(w) - 1 for w in waypoints])
        self.k = np.ones(len(waypoints), dtype=np.int64)

    def reset(self, i: int) -> None:
        self.k[i] = 1

    def act(self, env: Any, obs: Any = None) -> NDArray[np.float32]:
        s = env.world_state()
        ar = np.arange(len(self.k))
        while True:
            t = self.wp[ar, self.k]
            r, phi = relative_coordinates(s.x, s.y, s.heading, t[:, 0], t[:, 1])
            hand = (r <= self.delta) & (self.k < self.last)
            if not hand.any():
                break
            self.k[hand] += 1
        if self.guard is not None and self._steps % self.guard.every == 0 and obs is not None:
            self.guard.apply(env, s, _time_left(env, obs), self.wp, self.k, self.last)
            t = self.wp[ar, self.k]
            r, phi = relative_coordinates(s.x, s.y, s.heading, t[:, 0], t[:, 1])
        self._steps += 1
        return self.model.control(r, phi).astype(np.float32)[:, None]


class GreedyAgent:
    """The greedy receding-horizon law (see the module docstring).

    ``speed_factor`` inflates the straight-line travel time of the score, a cell is
    reachable when ``rule.need(E[T] to it + E[T] from it to the end)`` fits the time left
    (the trackers' :class:`~baselines.informative.guard.TimeRule`), and the target is
    re-chosen when it is measured (its cell's remaining value drops), reached, or every
    ``replan_steps``."""

    def __init__(
        self,
        model: LegModel,
        *,
        speed_factor: float = 1.25,
        rule: TimeRule = GUARD,
        replan_steps: int = 50,
    ) -> None:
        self.model = model
        self.speed_factor, self.rule, self.replan_steps = speed_factor, rule, replan_steps
        self._safe: dict[tuple[int, float, float], NDArray[np.bool_]] = {}
        self._targets: FloatArray | None = None
        self._cells: NDArray[np.intp] | None = None
        self._age: NDArray[np.int64] | None = None

    def reset(self, i: int) -> None:
        if self._age is not None:
            self._age[i] = self.replan_steps  # re-choose at once

    def _setup(self, n: int) -> None:
        self._targets = np.zeros((n, 2))
        self._cells = np.full(n, -1, dtype=np.intp)
        self._age = np.full(n, self.replan_steps, dtype=np.int64)

    def act(self, env: Any, obs: Any) -> NDArray[np.float32]:
        n = env.num_envs
        if self._age is None or len(self._age) != n:
            self._setup(n)
        assert self._targets is not None and self._cells is not None and self._age is not None
        s = env.world_state()
        raster = env.remaining_information()  # (n, H, W)
        flat = raster.reshape(n, -1)
        covered = (self._cells >= 0) & (flat[np.arange(n), np.maximum(self._cells, 0)] <= 0.0)
        near = (
            np.hypot(self._targets[:, 0] - s.x, self._targets[:, 1] - s.y)
            <= self.model.feedback.config.delta
        )
        need = (self._age >= self.replan_steps) | covered | (near & (self._cells >= 0))
        if need.any():
            self._choose(env, np.flatnonzero(need), s, flat, _time_left(env, obs))
        self._age += 1
        r, phi = relative_coordinates(s.x, s.y, s.heading, self._targets[:, 0], self._targets[:, 1])
        return self.model.control(r, phi).astype(np.float32)[:, None]

    def _choose(self, env: Any, idx: Any, s: Any, flat: FloatArray, left: FloatArray) -> None:
        assert self._targets is not None and self._cells is not None and self._age is not None
        cx, cy = (c.ravel() for c in env.fields.centres)
        end = env.core.end[idx]
        px, py = s.x[idx, None], s.y[idx, None]
        v = env.config.physics.v / self.speed_factor
        t0 = env.config.d_r / v
        go = np.hypot(cx - px, cy - py) / v
        value = flat[idx]
        ok = (value > 0.0) & (
            self.rule.need(self._expected(s, idx, end, cx, cy)) <= left[idx, None]
        )
        for row, i in enumerate(idx):
            ok[row] &= self._safe_cells(env, int(i))
        score = np.where(ok, value / (go + t0), -np.inf)
        for row, i in enumerate(idx):
            best, has = self._first_clear(env, int(i), score[row], (cx, cy))
            if not has and self._keep_cell(env, int(i)):
                continue  # the way home from here meets land: on via the cell
            self._targets[i] = (cx[best], cy[best]) if has else end[row]
            self._cells[i] = best if has else -1
        self._age[idx] = 0

    def _keep_cell(self, env: Any, i: int) -> bool:
        """Whether to keep flying to the current cell instead of home: the straight way home
        from the vehicle meets the drift clearance, and the vehicle is not yet at the cell
        (whose way to the end is clear, :meth:`_safe_cells`)."""
        assert self._targets is not None and self._cells is not None
        p = np.array([env.core.x[i], env.core.y[i]])
        if (
            self._cells[i] < 0
            or math.dist(p, self._targets[i]) <= 2 * self.model.feedback.config.delta
        ):
            return False
        field = env.fields.fields[int(env.core.field[i])]
        ends = np.stack([env.core.start[i], env.core.end[i]])
        return meets_land(field, np.stack([p, env.core.end[i]]), ends, env.config.harbour_radius)

    def _expected(self, s: Any, idx: Any, end: FloatArray, cx: Any, cy: Any) -> FloatArray:
        """``E[T]`` vehicle -> cell -> end per chooser and raster cell, with the turns."""
        px, py, th = s.x[idx, None], s.y[idx, None], s.heading[idx, None]
        a_go = np.arctan2(cy - py, cx - px)
        a_home = np.arctan2(end[:, 1:] - cy, end[:, :1] - cx)
        go = self.model.leg_time(np.hypot(cx - px, cy - py), _wrap(a_go - th))
        home = self.model.leg_time(np.hypot(end[:, :1] - cx, end[:, 1:] - cy), _wrap(a_home - a_go))
        return go + home

    def _first_clear(self, env: Any, i: int, score: FloatArray, centres: Any) -> tuple[int, bool]:
        """The best-scoring cell the straight line from the vehicle to it keeps its drift
        clearance off land (among the 8 best; ``(0, False)`` if none)."""
        order = np.argsort(score)[::-1][:32]
        field = env.fields.fields[int(env.core.field[i])]
        p = np.array([env.core.x[i], env.core.y[i]])
        ends = env.core.start[i : i + 1]
        for c in order:
            if not np.isfinite(score[c]):
                break
            leg = np.stack([p, (centres[0][c], centres[1][c])])
            if not meets_land(field, leg, ends, env.config.harbour_radius):
                return int(c), True
        return 0, False

    def _safe_cells(self, env: Any, i: int) -> NDArray[np.bool_]:
        """Cells whose straight line to the end keeps its drift clearance off land
        (:func:`~baselines.informative.paths.meets_land`; cached per field and end)."""
        f_idx = int(env.core.field[i])
        end = env.core.end[i]
        key = (f_idx, float(end[0]), float(end[1]))
        if key not in self._safe:
            field = env.fields.fields[f_idx]
            cx, cy = (c.ravel() for c in env.fields.centres)
            safe = np.ones(cx.size, dtype=bool)
            if field.land.any():
                for c in range(cx.size):
                    leg = np.stack([(cx[c], cy[c]), end])
                    safe[c] = not meets_land(field, leg, end[None], env.config.harbour_radius)
            self._safe[key] = safe
        return self._safe[key]


def _wrap(a: Any) -> Any:
    return np.angle(np.exp(1j * a))


def _time_left(env: Any, obs: Any) -> FloatArray:
    """Time left per sub-environment, from the observation's entry 2 (``1 - t / T``)."""
    state = obs["state"] if isinstance(obs, dict) else obs
    return np.asarray(state[:, 2], dtype=np.float64) * env.config.time_budget


def heading_law(obs: Any, gain: float = 3.0) -> NDArray[np.float32]:
    """``u = clip(k phi)`` to the end: the straight way home (a reference, not a baseline)."""
    state = obs["state"] if isinstance(obs, dict) else obs
    return np.clip(gain * state[:, 1:2], -1.0, 1.0).astype(np.float32)


__all__ = ["GreedyAgent", "WaypointTracker", "heading_law"]
