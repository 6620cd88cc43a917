"""Classical guidance laws for ``AUVWaypoint-v0``: the benchmark's lower reference rows.

- :class:`HeadingLawAgent` -- ``u = clip(k phi)`` on the observation (``phi = obs[..., 1]``
  in both observation modes). Not privileged.
- :class:`CurrentCompensatingAgent` -- privileged: steers so that the ground velocity
  ``v (cos theta, sin theta) + c(x, y)`` points at the target waypoint, or where the
  cross current exceeds ``v`` drifts off it the least (:func:`compensating_heading`),
  ``u = clip(k wrap(theta_des - theta))``.

Privileged agents follow stable-baselines3's ``predict`` protocol plus ``bind(env)``: the
harness calls ``agent.bind(env)`` (a single or a vector environment, possibly wrapped)
before rolling out, and ``predict`` then reads the world state from it
(:class:`WorldView`). Every agent here is deterministic and memoryless.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from auv_gym.config import AUVConfig
from auv_gym.dynamics import wrap_angle
from auv_gym.validation import as_real_array, check_range


def _unwrap(env: Any) -> Any:
    """The environment object that has ``world_state`` (through wrappers and SB3 adapters)."""
    obj = env
    for _ in range(16):
        if hasattr(obj, "world_state"):
            return obj
        for name in ("unwrapped", "venv", "env"):
            inner = getattr(obj, name, None)
            if inner is not None and inner is not obj:
                obj = inner
                break
        else:
            break
    raise TypeError(
        f"bind(env) needs an AUVWaypoint-v0 environment (single or vector) exposing "
        f"world_state(); got {type(env).__name__}"
    )


class WorldView:
    """Uniform privileged access to a single or a vector ``AUVWaypoint-v0``.

    Arrays are ``(n,)`` with ``n = num_envs`` (1 for the single env).
    """

    def __init__(self, env: Any) -> None:
        self.env = _unwrap(env)
        self.vector = hasattr(self.env, "mission_waypoints")
        self.n = int(self.env.num_envs) if self.vector else 1

    def state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(x, y, heading, target index)``, each ``(n,)``."""
        ws = self.env.world_state()
        return (
            np.atleast_1d(np.asarray(ws.x, dtype=np.float64)),
            np.atleast_1d(np.asarray(ws.y, dtype=np.float64)),
            np.atleast_1d(np.asarray(ws.heading, dtype=np.float64)),
            np.atleast_1d(np.asarray(ws.target, dtype=np.int64)),
        )

    def config(self) -> AUVConfig:
        """The running episode's config."""
        cfg = getattr(self.env, "episode_config", None)
        return cfg if isinstance(cfg, AUVConfig) else self.env.config

    def mission(self, i: int) -> np.ndarray:
        """Sub-environment ``i``'s mission, ``(m, 2)``."""
        if self.vector:
            return np.asarray(self.env.mission_waypoints(i))
        return np.asarray(self.env.waypoints)

    def targets(self, k: np.ndarray) -> np.ndarray:
        """``(n, 2)`` current target waypoint of every sub-environment."""
        return np.stack([self.mission(i)[k[i]] for i in range(self.n)])

    def placement(self, i: int) -> tuple[int, float, float, int] | None:
        """Sub-environment ``i``'s current placement, or ``None`` without current."""
        if self.vector:
            placements = self.env.current_placements
            if placements is None:
                return None
            idx, sx, sy, sym = placements
            return (int(idx[i]), float(sx[i]), float(sy[i]), int(sym[i]))
        p = self.env.current_placement
        return None if p is None else (int(p[0]), float(p[1]), float(p[2]), int(p[3]))

    def current_key(self, i: int) -> str:
        """A string identifying sub-environment ``i``'s current field (``"none"``)."""
        p = self.placement(i)
        if p is None:
            return "none"
        b = self.env.current_bank
        bank = f"{b.model}:{b.n}:{b.spacing!r}:{b.amplitude!r}:{b.length_scale!r}:{b.size}:{b.seed}"
        return f"bank:{bank}:placement:{p[0]},{p[1]!r},{p[2]!r},{p[3]}"

    def current_function(self, i: int) -> Any:
        """Sub-environment ``i``'s current ``f(x, y) -> (cx, cy)`` or ``None``."""
        return self.env.current_function(i) if self.vector else self.env.current_function()

    def current_at(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each sub-environment's own current at its ``(x[i], y[i])``: two ``(n,)`` arrays."""
        bank = self.env.current_bank
        if bank is None:
            return np.zeros(self.n), np.zeros(self.n)
        if self.vector:
            idx, sx, sy, sym = self.env.current_placements
            cx, cy = bank.velocity(
                np.asarray(idx, dtype=np.intp),
                np.asarray(sx, dtype=np.float64),
                np.asarray(sy, dtype=np.float64),
                np.asarray(sym, dtype=np.intp),
                x,
                y,
            )
            return np.asarray(cx), np.asarray(cy)
        cx, cy = self.current_function(0)(x, y)
        return np.asarray(cx, dtype=np.float64), np.asarray(cy, dtype=np.float64)


def observation_batch(observation: Any) -> tuple[np.ndarray, bool]:
    """``(observations as (N, d), whether one (d,) observation was given)``, checked."""
    obs = as_real_array("observation", observation)
    if obs.ndim not in (1, 2) or obs.shape[-1] < 2:
        raise ValueError(f"observation must have shape (d,) or (N, d) with d >= 2; got {obs.shape}")
    return np.atleast_2d(obs), obs.ndim == 1


def clipped_action(u: np.ndarray, single: bool) -> np.ndarray:
    """The control ``clip(u, -1, 1)`` as float32 actions, ``(N, 1)`` or ``(1,)`` if ``single``."""
    a = np.clip(u, -1.0, 1.0).astype(np.float32)[:, None]
    return a[0] if single else a


def check_gain(k: float) -> float:
    """A guidance law's gain ``k``, checked: a real ``> 0``."""
    return check_range("k", k, 0.0, None, lo_open=True)


class HeadingLawAgent:
    """``u = clip(k phi)``: turn towards the target, saturating beyond ``1 / k`` rad."""

    def __init__(self, k: float = 3.0) -> None:
        self.k = check_gain(k)

    def bind(self, env: Any) -> HeadingLawAgent:
        """Nothing to read (the law uses the observation only); returns ``self``."""
        return self

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Action ``(1,)`` or ``(N, 1)`` float32 for an observation ``(d,)`` or ``(N, d)``."""
        obs, single = observation_batch(observation)
        return clipped_action(self.k * obs[:, 1], single), state

    def __repr__(self) -> str:
        return f"HeadingLawAgent(k={self.k})"


def compensating_heading(
    dx: np.ndarray, dy: np.ndarray, cx: np.ndarray, cy: np.ndarray, v: float
) -> np.ndarray:
    """Heading whose ground velocity ``v (cos, sin) + c`` points along ``(dx, dy)``.

    With ``e`` the unit line of sight and ``n`` its left normal, the ground velocity's
    cross-track part is ``c_n + v sin(theta - psi)`` (``c_n = c . n``, ``psi`` the
    bearing of ``e``).

    - ``|c_n| < v``: it is cancelled by ``sin(theta - psi) = -c_n / v``, taking the root
      that moves forward, ``theta = psi - asin(c_n / v)``; the ground speed along ``e``
      is then ``v sqrt(1 - (c_n / v)^2) + c . e``. Where that is not positive (a head
      current stronger than what is left of ``v``) the heading is ``psi``, which
      maximises the along-track speed ``v + c . e``.
    - ``|c_n| >= v`` (the cross current exceeds the vehicle's speed): no heading cancels
      it; ``theta = psi - sign(c_n) pi / 2`` compensates it fully, which minimises the
      cross-track drift to ``|c_n| - v`` (and so gives the ground velocity closest in
      direction to ``e`` among the headings with the least drift; its along-track speed
      is ``c . e``).
    """
    psi = np.arctan2(dy, dx)
    ex, ey = np.cos(psi), np.sin(psi)
    c_n = -ey * cx + ex * cy
    c_e = ex * cx + ey * cy
    s = c_n / v
    inside = np.abs(s) < 1.0
    s_ok = np.where(inside, s, 0.0)
    ground = v * np.sqrt(1.0 - s_ok * s_ok) + c_e
    ok = inside & (ground > 0.0)
    across = psi - np.sign(c_n) * (0.5 * np.pi)
    return np.where(ok, psi - np.arcsin(s_ok), np.where(inside, psi, across))


class CurrentCompensatingAgent:
    """Privileged guidance law: ``u = clip(k wrap(theta_des - theta))``.

    ``theta_des`` is :func:`compensating_heading` at the vehicle's position with the
    episode's true local current; call :meth:`bind` before :meth:`predict`.
    """

    def __init__(self, k: float = 3.0) -> None:
        self.k = check_gain(k)
        self._view: WorldView | None = None

    def bind(self, env: Any) -> CurrentCompensatingAgent:
        """Read the world state and the current from ``env`` from now on; returns ``self``."""
        self._view = WorldView(env)
        return self

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Action for the bound env's current world state (``observation`` sets the shape)."""
        if self._view is None:
            raise RuntimeError("CurrentCompensatingAgent.predict needs bind(env) first")
        obs, single = observation_batch(observation)
        view = self._view
        if obs.shape[0] != view.n:
            raise ValueError(f"observation batch {obs.shape[0]} != the bound env's {view.n}")
        x, y, th, k = view.state()
        tgt = view.targets(k)
        cx, cy = view.current_at(x, y)
        th_des = compensating_heading(tgt[:, 0] - x, tgt[:, 1] - y, cx, cy, view.config().v)
        return clipped_action(self.k * wrap_angle(th_des - th), single), state

    def __repr__(self) -> str:
        return f"CurrentCompensatingAgent(k={self.k})"
