"""The current-aware per-leg optimum as an agent: the world-frame HJB feedback (docs/MODEL.md §5).

:class:`HJBOracleAgent` is privileged: it knows the episode's mission and its true
current field, reads the world state ``(x, y, heading)`` and the target index from the
bound environment, and acts with the feedback of the world-frame chain solved for the
running leg (:func:`auv_gym.hjb.world.solver.solve_leg`), from the previous waypoint to the
target, in the episode's field. Legs are solved once per (physics, mission leg, current
placement) and kept in memory and, with ``cache=True``, on disk
(:mod:`auv_gym.hjb.world.cache`); the handover follows the env's target index, as the
env hands over.

It is the per-leg optimum: each leg's value is 0 on entering the target's delta-ball,
blind to the next leg, so an agent that sees the next waypoint can do slightly better
over a whole mission. The solve treats its box's edge as absorbing (``V = 100``); where
the box reaches the ``r_max`` disc around the target that is the env's own edge, elsewhere
the env has none; outside the box, or within one grid step of its edge, where the clamped
table would give the edge's control (mostly ``u = 0``), the agent steers by the
current-compensating law instead (:func:`baselines.classical.compensating_heading`,
``u = clip(k wrap(theta_des - theta))`` with ``k = fallback_gain``) and counts those
steps in ``fallback_steps`` (of ``steps`` counted actions).

    agent = HJBOracleAgent().bind(env)          # env: single or vector AUVWaypoint-v0
    action, _ = agent.predict(obs)

``set_active(mask)`` (the evaluation harness calls it) marks the sub-environments whose
actions count; the others get the action 0 and no leg is solved for them (a vector env's
early finishers autoreset into episodes nobody counts).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from auv_gym.config import AUVConfig
from auv_gym.dynamics import wrap_angle
from auv_gym.hjb import HJBConfig, HJBSolution, load_or_solve
from auv_gym.hjb.world.cache import leg_cache_path, load_or_solve_leg
from auv_gym.hjb.world.solution import LegSolution
from auv_gym.hjb.world.solver import DEFAULT_N_THETA, DEFAULT_TOL, leg_feedback, solve_leg
from baselines.classical import (
    WorldView,
    check_gain,
    clipped_action,
    compensating_heading,
    observation_batch,
)

LegKey = tuple[HJBConfig, tuple[float, float, float, float], str]


class HJBOracleAgent:
    """World-frame HJB feedback for the bound env's running leg and current.

    ``margin``, ``h``, ``n_theta``, ``tol``, ``handover`` are passed to :func:`solve_leg`
    (defaults: by sigma, :func:`auv_gym.hjb.world.solver.default_margin` and ``default_h``, 64
    headings, 1e-6, :func:`auv_gym.hjb.world.solver.default_handover`); within a leg's handover
    radius the agent acts with the relative-coordinate feedback the leg was solved with
    (the cached :func:`auv_gym.hjb.load_or_solve` of its physics, loaded once per
    config). ``cache=True`` stores and reuses solved legs in ``cache_dir`` (default
    :func:`auv_gym.hjb.default_cache_dir`); in memory the last ``max_legs`` legs are kept. Per step the cost is one vectorised trilinear lookup per
    distinct leg in the batch. ``log`` (e.g. ``print``) is given one line per leg solved
    or loaded from the disk cache. ``fallback_gain``: the gain ``k`` of the compensating
    law used near and outside the solved box; ``fallback_steps`` and ``steps`` count the
    sub-environment steps that used it and all acting sub-environment steps.
    """

    def __init__(
        self,
        *,
        margin: float | None = None,
        h: float | None = None,
        n_theta: int = DEFAULT_N_THETA,
        tol: float = DEFAULT_TOL,
        handover: float | None = None,
        cache: bool = True,
        cache_dir: str | os.PathLike[str] | None = None,
        max_legs: int = 256,
        progress: bool = False,
        log: Callable[[str], None] | None = None,
        fallback_gain: float = 3.0,
    ) -> None:
        self.resolution: dict[str, Any] = {
            "margin": margin, "h": h, "n_theta": n_theta, "tol": tol, "handover": handover,
        }  # fmt: skip
        self.cache = bool(cache)
        self.cache_dir = cache_dir
        self.max_legs = int(max_legs)
        self.progress = progress
        self.log = log
        self._view: WorldView | None = None
        self._legs: dict[LegKey, LegSolution] = {}
        self._configs: dict[AUVConfig, HJBConfig] = {}
        self._env_legs: dict[int, tuple[Any, LegSolution]] = {}
        self._blinds: dict[HJBConfig, HJBSolution] = {}  # the handover's relative solutions
        self._active: np.ndarray | None = None
        self.solves = 0
        self.fallback_gain = check_gain(fallback_gain)
        self.fallback_steps = 0
        self.steps = 0

    def bind(self, env: Any) -> HJBOracleAgent:
        """Read the world state, mission and current from ``env`` from now on; returns ``self``."""
        self._view = WorldView(env)
        self._env_legs = {}
        self._active = None
        return self

    def set_active(self, mask: Any) -> None:
        """Act only for the sub-environments where ``mask`` (``(n,)`` bool) is true; the
        others get the action 0 and no solve. ``None``: all (the default after ``bind``)."""
        self._active = None if mask is None else np.asarray(mask, dtype=bool).reshape(-1)

    def leg(self, i: int = 0) -> LegSolution:
        """The solved leg that sub-environment ``i`` is running now (solving it if needed)."""
        view = self._require_view()
        return self._leg_for(view, i, int(view.state()[3][i]))

    def mission_legs(self, i: int = 0) -> list[LegSolution]:
        """Every leg of sub-environment ``i``'s mission, in order (solving those not cached)."""
        view = self._require_view()
        return [self._leg_for(view, i, k) for k in range(1, len(view.mission(i)))]

    def _require_view(self) -> WorldView:
        if self._view is None:
            raise RuntimeError("HJBOracleAgent.predict needs bind(env) first")
        return self._view

    def _leg_for(self, view: WorldView, i: int, k: int) -> LegSolution:
        mission = view.mission(i)
        start, target = mission[k - 1], mission[k]
        env_config = view.config()
        config = self._configs.get(env_config)
        if config is None:
            config = self._configs[env_config] = HJBConfig.from_env_config(env_config)
        points = (float(start[0]), float(start[1]), float(target[0]), float(target[1]))
        key: LegKey = (config, points, view.current_key(i))
        leg = self._legs.get(key)
        if leg is None:
            leg = self._solve(config, start, target, view.current_function(i), key[2])
            if len(self._legs) >= self.max_legs:
                self._legs.pop(next(iter(self._legs)))
            self._legs[key] = leg
        return leg

    def _solve(
        self, config: HJBConfig, start: np.ndarray, target: np.ndarray, current: Any, ckey: str
    ) -> LegSolution:
        """One leg, from the disk cache (``cache``) or solved; logged with ``log``."""
        t0 = time.perf_counter()
        ckey_or_none = None if current is None else ckey
        cached = self.cache and leg_cache_path(
            config, start, target, "none" if current is None else ckey,
            cache_dir=self.cache_dir, **self.resolution,
        ).is_file()  # fmt: skip
        if self.cache:
            leg = load_or_solve_leg(
                config, start, target, current, current_key=ckey_or_none,
                cache_dir=self.cache_dir, progress=self.progress, **self.resolution,
            )  # fmt: skip
        else:
            leg = solve_leg(config, start, target, current, current_key=ckey,
                            progress=self.progress, **self.resolution)  # fmt: skip
        self.solves += 1
        if self.log is not None:
            how = "loaded" if cached else "solved"
            where = "no current" if current is None else "current"
            self.log(
                f"oracle: leg ({start[0]:.3f}, {start[1]:.3f}) -> ({target[0]:.3f}, "
                f"{target[1]:.3f}), sigma {config.sigma:g}, {where}: {how} in "
                f"{time.perf_counter() - t0:.1f} s ({self.solves} legs so far)"
            )
        return leg

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Action ``(1,)`` or ``(N, 1)`` float32 for the bound env's world state.

        ``observation`` only sets the output shape (its batch must match the env's);
        the feedback is deterministic and memoryless, ``state`` is passed through.
        """
        view = self._require_view()
        obs, single = observation_batch(observation)
        if obs.shape[0] != view.n:
            raise ValueError(f"observation batch {obs.shape[0]} != the bound env's {view.n}")
        x, y, th, k = view.state()
        active = self._active
        if active is None or active.shape != (view.n,):
            active = np.ones(view.n, dtype=bool)
        on = np.flatnonzero(active)
        u = np.zeros(view.n)
        if on.size:
            legs = self._legs_now(view, k, on)
            u[on] = _control_batch(legs, x[on], y[on], th[on])
            self._hand_over(legs, on, x, y, th, u)
            out = on[_near_edge(legs, x[on], y[on])]
            if out.size:
                u[out] = self._fallback(view, x, y, th, k)[out]
            self.fallback_steps += int(out.size)
            self.steps += int(on.size)
        return clipped_action(u, single), state

    def _hand_over(
        self,
        legs: list[LegSolution],
        on: np.ndarray,
        x: np.ndarray,
        y: np.ndarray,
        th: np.ndarray,
        u: np.ndarray,
    ) -> None:
        """Within a leg's handover radius, ``u`` (in place) is the relative-coordinate
        feedback the leg was solved with (:func:`auv_gym.hjb.world.solver.leg_feedback`)."""
        for i, lg in zip(on.tolist(), legs, strict=True):
            if not lg.hands_over:
                continue
            r = np.hypot(lg.target[0] - x[i], lg.target[1] - y[i])
            if r <= float(lg.handover):  # type: ignore[arg-type]
                blind = self._blinds.get(lg.config)
                if blind is None:
                    blind = self._blinds[lg.config] = load_or_solve(lg.config)
                feedback = leg_feedback(lg, blind)
                u[i] = float(feedback(x[i : i + 1], y[i : i + 1], th[i : i + 1])[0])

    def _fallback(
        self, view: WorldView, x: np.ndarray, y: np.ndarray, th: np.ndarray, k: np.ndarray
    ) -> np.ndarray:
        """The current-compensating law's ``(n,)`` controls for every sub-environment."""
        tgt = view.targets(k)
        cx, cy = view.current_at(x, y)
        th_des = compensating_heading(tgt[:, 0] - x, tgt[:, 1] - y, cx, cy, view.config().v)
        return np.clip(self.fallback_gain * wrap_angle(th_des - th), -1.0, 1.0)

    def _legs_now(self, view: WorldView, k: np.ndarray, which: np.ndarray) -> list[LegSolution]:
        """The running leg of the sub-environments ``which``, re-resolved only where the
        target, the placement, the mission or the config changed since the last step."""
        out = []
        for i in which.tolist():
            sig = (int(k[i]), view.placement(i), view.mission(i).tobytes(), view.config())
            cached = self._env_legs.get(i)
            if cached is None or cached[0] != sig:
                cached = (sig, self._leg_for(view, i, int(k[i])))
                self._env_legs[i] = cached
            out.append(cached[1])
        return out

    def __repr__(self) -> str:
        r = self.resolution
        return f"HJBOracleAgent(h={r['h']}, n_theta={r['n_theta']}, margin={r['margin']})"


def _near_edge(legs: list[LegSolution], x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``(n,)`` bool: ``(x[i], y[i])`` lies outside ``legs[i]``'s box or within one grid
    step ``h`` of its edge (where the absorbing edge shapes the control)."""
    lo_x = np.array([lg.xs[0] + lg.h for lg in legs])
    hi_x = np.array([lg.xs[-1] - lg.h for lg in legs])
    lo_y = np.array([lg.ys[0] + lg.h for lg in legs])
    hi_y = np.array([lg.ys[-1] - lg.h for lg in legs])
    return (x < lo_x) | (x > hi_x) | (y < lo_y) | (y > hi_y)


def _control_batch(
    legs: list[LegSolution], x: np.ndarray, y: np.ndarray, th: np.ndarray
) -> np.ndarray:
    """``legs[i].control_at(x[i], y[i], th[i])`` for every ``i`` (:func:`table_batch`)."""
    return np.clip(table_batch(legs, "control", x, y, th), -1.0, 1.0)


def table_batch(
    legs: Sequence[LegSolution], table: str, x: np.ndarray, y: np.ndarray, th: np.ndarray
) -> np.ndarray:
    """``legs[i]``'s ``table`` (``"control"`` or ``"value"``) at ``(x[i], y[i], th[i])``
    for every ``i``, vectorised over ``i`` (:func:`trilinear_corners`); only the table
    gathers are per distinct leg."""
    params = np.array(
        [(lg.xs[0], lg.ys[0], lg.h, lg.xs.size, lg.ys.size, lg.n_theta) for lg in legs]
    )
    flat, weight = trilinear_corners(params, x, y, th)
    out = np.zeros(len(legs))
    groups: dict[int, tuple[LegSolution, list[int]]] = {}
    for i, lg in enumerate(legs):
        groups.setdefault(id(lg), (lg, []))[1].append(i)
    for lg, members in groups.values():
        m = np.asarray(members)
        values = getattr(lg, table).reshape(-1)
        out[m] = (values[flat[:, m]] * weight[:, m]).sum(axis=0)
    return out


def trilinear_corners(
    params: np.ndarray, x: np.ndarray, y: np.ndarray, th: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The 8 corners' flat indices into each point's ``(n_theta, nx, ny)`` table and
    their trilinear weights, both ``(8, n)``; ``params`` ``(n, 6)`` holds each point's grid
    ``(x0, y0, h, nx, ny, n_theta)``. As :func:`auv_gym.hjb.world.solution.trilinear`:
    ``x, y`` clamped to the box, ``theta`` periodic; batched over points of different grids.
    """
    x0, y0, h, nx, ny, nt = np.asarray(params, dtype=np.float64).T
    fx = np.clip((x - x0) / h, 0.0, nx - 1.0)
    fy = np.clip((y - y0) / h, 0.0, ny - 1.0)
    i0 = np.minimum(fx.astype(np.int64), nx.astype(np.int64) - 2)
    j0 = np.minimum(fy.astype(np.int64), ny.astype(np.int64) - 2)
    tx, ty = fx - i0, fy - j0
    ft = np.mod(th + np.pi, 2.0 * np.pi) * (nt / (2.0 * np.pi))
    k0f = np.floor(ft)
    tk = ft - k0f
    nti, nxi, nyi = nt.astype(np.int64), nx.astype(np.int64), ny.astype(np.int64)
    k0 = k0f.astype(np.int64) % nti
    idx, wts = [], []
    for k, wk in ((k0, 1.0 - tk), ((k0 + 1) % nti, tk)):
        for di, wi in ((0, 1.0 - tx), (1, tx)):
            for dj, wj in ((0, 1.0 - ty), (1, ty)):
                idx.append((k * nxi + i0 + di) * nyi + j0 + dj)
                wts.append(wk * wi * wj)
    return np.stack(idx), np.stack(wts)
