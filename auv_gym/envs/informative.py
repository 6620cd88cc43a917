"""``AUVInformative-v0``: gather information along the continuous path and bring it home
within a time budget, in uncertain currents (docs/MODEL.md §6)."""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from auv_gym.envs import options as checks
from auv_gym.envs.common import WorldState, action_space
from auv_gym.envs.informative_config import InformativeConfig
from auv_gym.envs.informative_core import REACHED, REASONS, RUNNING
from auv_gym.envs.informative_vector import build_core
from auv_gym.fields import UncertaintyField


class AUVInformativeEnv(gym.Env[Any, np.ndarray]):
    r"""
    ## Description

    The vehicle of ``AUVWaypoint-v0`` (same dynamics, currents and noise) leaves its start,
    measures along its path and must reach the end's ``delta``-ball within ``time_budget``.
    The start is the first measurement site; at the end of every step it measures at its
    position ``p`` if ``p`` is farther than ``d_r`` from every earlier site, gaining
    ``R(p)`` of the field (paper eq. 1–2 on the continuous path, MODEL.md §6).

    ## Action Space

    ``Box(-1, 1, (1,), float32)``: the turning control ``u`` (clipped), as AUVWaypoint.

    ## Observation Space

    ``obs_type="flat"``: ``Box((9 + k^2 + G^2,), float32)``: ``r, phi`` to the end (as
    AUVWaypoint's paper mode), time left ``1 - t/T``, local current (forward, left) / v,
    position in the box (0..1), ``cos theta, sin theta``; then the remaining information at
    a ``k x k`` egocentric patch and a ``G x G`` map (MODEL.md §6; ``-1`` marks land and the
    outside). ``obs_type="dict"``: ``{"state": (9,), "patch": (1, k, k), "map": (1, G, G)}``.

    ## Rewards

    The information a step gains (the start's comes with the first step)
    ``- energy_weight (1 + epsilon u^2) dt``. A failure (land, leaving the box, budget
    spent) subtracts everything gathered, so the information part of the return is the
    total if the end is reached, else 0.

    ## Episode End

    Terminated with ``info["reason"]`` ``"reached"``, ``"land"``, ``"out_of_bounds"`` or
    ``"budget"``. Never truncated (time left is observed).

    ## Arguments

    ``gym.make("AUVInformative-v0", field="default" | "random" | UncertaintyField,
    start=..., end=..., config=InformativeConfig(...), **fields)``: any
    :class:`InformativeConfig` field or :class:`~auv_gym.config.AUVConfig` field (physics)
    as a keyword. ``reset(options={"heading": h})`` fixes the start heading.

    ``info``: ``information`` (gathered so far), ``measurements`` (sites), ``delivered``
    (the information if reached, else 0), ``position``, ``time``, ``reason``.

    ## Randomness

    Per episode, from the env's generator: field index and endpoints (5 doubles, drawn even
    for a fixed field), heading, current placement, then the noise in chunks, so the noise
    depends only on the seed; the vector env draws the same way per sub-environment.
    """

    metadata = {"render_modes": [], "render_fps": 30}

    def __init__(
        self,
        config: InformativeConfig | None = None,
        field: Any = "default",
        start: Any = None,
        end: Any = None,
        render_mode: str | None = None,
        **kwargs: Any,
    ) -> None:
        if render_mode is not None:
            raise ValueError("AUVInformative-v0 does not render; render_mode must be None")
        self.render_mode = None
        self.core = build_core(1, config, field, start, end, kwargs)
        self.config: InformativeConfig = self.core.config
        self.observation_space = self.core.observer.space
        self.action_space = action_space()
        self._done = True
        self.trajectory: list[tuple[float, float]] = []

    def render(self) -> None:
        """Nothing to draw: AUVInformative-v0 has no render mode (render_mode is None)."""
        return None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        opts = checks.check_options(options, ("heading",))
        seed = checks.check_seed(seed)
        heading = None if opts.get("heading") is None else checks.check_heading(opts["heading"])
        super().reset(seed=seed)
        self.core.rngs[0] = self.np_random
        self.core.reset_one(0, heading)
        self._done = False
        self.trajectory = [self.position]
        return self._obs(), self._info()

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        if self._done:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        u = np.array([checks.single_action(action)])
        reward = self.core.step(u, np.ones(1, dtype=bool))
        terminated = bool(self.core.reason[0] != RUNNING)
        self._done = terminated
        self.trajectory.append(self.position)
        return self._obs(), float(reward[0]), terminated, False, self._info()

    def _obs(self) -> Any:
        obs = self.core.observe()
        if isinstance(obs, dict):
            return {k: v[0] for k, v in obs.items()}
        return obs[0]

    def _info(self) -> dict[str, Any]:
        c = self.core
        total = float(c.total[0])
        return {
            "information": total,
            "measurements": int(c.count[0]),
            "delivered": total if c.reason[0] == REACHED else 0.0,
            "position": self.position,
            "time": float(c.steps[0] * c.phys.dt),
            "reason": str(REASONS[c.reason[0]]),
        }

    # -- what agents and tests may read (not part of the observation) --------------------
    @property
    def position(self) -> tuple[float, float]:
        return (float(self.core.x[0]), float(self.core.y[0]))

    @property
    def field(self) -> UncertaintyField:
        """The running episode's uncertainty field."""
        return self.core.fields.fields[int(self.core.field[0])]

    @property
    def start(self) -> np.ndarray:
        return self.core.start[0].copy()

    @property
    def end(self) -> np.ndarray:
        return self.core.end[0].copy()

    @property
    def sites(self) -> np.ndarray:
        """``(measurements, 2)``: the measurement sites so far, in order."""
        return self.core.sites[0, : self.core.count[0]].copy()

    @property
    def elapsed_time(self) -> float:
        return float(self.core.steps[0] * self.core.phys.dt)

    def upper_bound(self) -> float:
        """The certified bound on the information any policy can gather in the running
        episode, on its noise (MODEL.md §6, :mod:`auv_gym.envs.informative_bound`)."""
        from auv_gym.envs.informative_bound import episode_bound

        return episode_bound(self.core, 0)

    def world_state(self) -> WorldState:
        """``x, y, heading`` (0-d arrays) and ``target`` 0 (there are no waypoints)."""
        c = self.core
        return WorldState(np.array(c.x[0]), np.array(c.y[0]), np.array(c.theta[0]), 0)

    def current_function(self) -> Any:
        """The episode's true current ``f(x, y) -> (c_x, c_y)`` (``None`` without one)."""
        from auv_gym.envs.common import placement_function

        c = self.core
        if c.currents is None:
            return None
        return placement_function(c.currents, tuple(a[0].item() for a in c.placement))
