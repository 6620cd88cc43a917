"""The current-aware optimum as an agent: the world-frame HJB feedback (docs/MODEL.md §5).

:class:`HJBOracleAgent` is privileged: it knows the episode's mission and its true
current field, reads the world state ``(x, y, heading)`` and the target index from the
bound environment, and acts with the feedback of the world-frame chain solved for the
running leg (:func:`auv_gym.hjb.world.solve_leg`), from the previous waypoint to the
target, in the episode's field. Legs are solved once per (physics, mission leg, current
placement) and kept in memory and, with ``cache=True``, on disk
(:mod:`auv_gym.hjb.world_cache`); the handover follows the env's target index, as the
env hands over.

    agent = HJBOracleAgent().bind(env)          # env: single or vector AUVWaypoint-v0
    action, _ = agent.predict(obs)
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from auv_gym.hjb import HJBConfig
from auv_gym.hjb.world import DEFAULT_H, DEFAULT_MARGIN, DEFAULT_N_THETA, DEFAULT_TOL, solve_leg
from auv_gym.hjb.world_cache import load_or_solve_leg
from auv_gym.hjb.world_solution import LegSolution
from baselines.classical import WorldView, _action, _batch

LegKey = tuple[HJBConfig, tuple[float, float, float, float], str]


class HJBOracleAgent:
    """World-frame HJB feedback for the bound env's running leg and current.

    ``margin``, ``h``, ``n_theta``, ``tol`` are passed to :func:`solve_leg` (defaults:
    0.5, 0.025, 64, 1e-6). ``cache=True`` stores and reuses solved legs in
    ``cache_dir`` (default :func:`auv_gym.hjb.default_cache_dir`); in memory the last
    ``max_legs`` legs are kept. Per step the cost is one vectorised trilinear lookup per
    distinct leg in the batch.
    """

    def __init__(
        self,
        *,
        margin: float = DEFAULT_MARGIN,
        h: float = DEFAULT_H,
        n_theta: int = DEFAULT_N_THETA,
        tol: float = DEFAULT_TOL,
        cache: bool = True,
        cache_dir: str | os.PathLike[str] | None = None,
        max_legs: int = 256,
        progress: bool = False,
    ) -> None:
        self.resolution: dict[str, Any] = {"margin": margin, "h": h, "n_theta": n_theta, "tol": tol}
        self.cache = bool(cache)
        self.cache_dir = cache_dir
        self.max_legs = int(max_legs)
        self.progress = progress
        self._view: WorldView | None = None
        self._legs: dict[LegKey, LegSolution] = {}
        self.solves = 0

    def bind(self, env: Any) -> HJBOracleAgent:
        """Read the world state, mission and current from ``env`` from now on; returns ``self``."""
        self._view = WorldView(env)
        return self

    def leg(self, i: int = 0) -> LegSolution:
        """The solved leg that sub-environment ``i`` is running now (solving it if needed)."""
        view = self._require_view()
        return self._leg_for(view, i, int(view.state()[3][i]))

    def _require_view(self) -> WorldView:
        if self._view is None:
            raise RuntimeError("HJBOracleAgent.predict needs bind(env) first")
        return self._view

    def _leg_for(self, view: WorldView, i: int, k: int) -> LegSolution:
        mission = view.mission(i)
        start, target = mission[k - 1], mission[k]
        config = HJBConfig.from_env_config(view.config())
        points = (float(start[0]), float(start[1]), float(target[0]), float(target[1]))
        key: LegKey = (config, points, view.current_key(i))
        leg = self._legs.get(key)
        if leg is None:
            current = view.current_function(i)
            if self.cache:
                leg = load_or_solve_leg(
                    config, start, target, current, current_key=None if current is None else key[2],
                    cache_dir=self.cache_dir, progress=self.progress, **self.resolution,
                )  # fmt: skip
            else:
                leg = solve_leg(
                    config,
                    start,
                    target,
                    current,
                    current_key=key[2],
                    progress=self.progress,
                    **self.resolution,
                )
            self.solves += 1
            if len(self._legs) >= self.max_legs:
                self._legs.pop(next(iter(self._legs)))
            self._legs[key] = leg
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
        obs, single = _batch(observation)
        if obs.shape[0] != view.n:
            raise ValueError(f"observation batch {obs.shape[0]} != the bound env's {view.n}")
        x, y, th, k = view.state()
        groups: dict[int, tuple[LegSolution, list[int]]] = {}
        for i in range(view.n):
            leg = self._leg_for(view, i, int(k[i]))
            groups.setdefault(id(leg), (leg, []))[1].append(i)
        u = np.empty(view.n)
        for leg, members in groups.values():
            idx = np.asarray(members)
            u[idx] = leg.control_at(x[idx], y[idx], th[idx])
        return _action(u, single), state

    def __repr__(self) -> str:
        r = self.resolution
        return f"HJBOracleAgent(h={r['h']}, n_theta={r['n_theta']}, margin={r['margin']})"
