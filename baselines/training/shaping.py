"""Training-only reward shaping for ``AUVInformative-v0`` (never used to score).

:class:`DistanceShaping` adds the potential-based term ``F = gamma Phi(s') - Phi(s)`` with
``Phi(s) = -w r(s)`` (``r`` = observation entry 0, the distance to the end) and
``Phi = 0`` at a terminal state (Ng, Harada & Russell 1999): the shaped and the unshaped
discounted problems have the same optimal policies, and the shaping gives the sparse
"deliver or lose everything" return of the env a dense homing signal. With
``distance="geodesic"``, ``r`` on a field with land is the water-path length to the end
instead (:func:`baselines.training.geodesic.water_distance`, once per episode), which goes
round a coast where the straight distance points into it. The wrapped env's own reward,
observation and termination are unchanged; the evaluation env is never shaped.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper

from auv_gym.envs.informative_obs import STATE_NAMES, block_means
from baselines.training.geodesic import nearest_node, water_distance

#: Distances :class:`DistanceShaping` offers.
DISTANCES = ("euclidean", "geodesic")
#: Water-distance tables :class:`GeodesicDistance` keeps (one per field and endpoints).
CACHE_SIZE = 32


class GeodesicDistance:
    """Each sub-env's water-path distance to its end, for the native env ``core``.

    A field without land gives the straight distance (observation entry 0); a field with
    land the :func:`~baselines.training.geodesic.water_distance` table of the episode's
    field, start and end (kept for :data:`CACHE_SIZE` episodes' endpoints) at the
    vehicle's nearest node. A node with no water path (never one a vehicle reaches on
    water) reads the straight distance plus the table's largest finite entry.
    """

    def __init__(self, core: Any) -> None:
        self.core = core
        self.tables: list[np.ndarray | None] = [None] * core.n
        self._cache: dict[tuple[Any, ...], np.ndarray] = {}

    def refresh(self, idx: Any) -> None:
        """Build (or fetch) the tables of the episodes sub-envs ``idx`` just started."""
        core = self.core
        for i in np.atleast_1d(idx):
            f = core.fields.fields[int(core.field[i])]
            if not f.land.any():
                self.tables[i] = None
                continue
            start, end = core.start[i].copy(), core.end[i].copy()
            key = (int(core.field[i]), start.tobytes(), end.tobytes())
            if key not in self._cache:
                if len(self._cache) >= CACHE_SIZE:
                    self._cache.pop(next(iter(self._cache)))
                d = water_distance(f, end, [start, end], core.config.harbour_radius)
                finite = np.isfinite(d)  # the end's own node is 0, so some entry is finite
                self._cache[key] = np.where(finite, d, -d[finite].max())
            self.tables[i] = self._cache[key]

    def __call__(self, r: np.ndarray) -> np.ndarray:
        """The distances of every sub-env now (``r``: the straight ones, obs entry 0)."""
        core = self.core
        out = np.asarray(r, dtype=np.float64).copy()
        for i, t in enumerate(self.tables):
            if t is not None:
                f = core.fields.fields[int(core.field[i])]
                d = float(t[nearest_node(f, np.array([core.x[i], core.y[i]]))])
                out[i] = d if d >= 0.0 else out[i] - d  # unreachable: r + largest finite
        return out


class DistanceShaping(VecEnvWrapper):
    """``reward + gamma Phi(s') - Phi(s)``, ``Phi = -distance_weight * d(s)``
    (``Phi(terminal) = 0``); ``d`` the straight distance to the end (observation entry 0,
    ``distance="euclidean"``) or the water-path one (``"geodesic"``,
    :class:`GeodesicDistance`); a flat ``Box`` observation only."""

    def __init__(
        self, venv: Any, distance_weight: float, gamma: float, distance: str = "euclidean"
    ) -> None:
        super().__init__(venv)
        if len(venv.observation_space.shape or ()) != 1:
            raise ValueError("DistanceShaping needs the flat Box observation (obs_type='flat')")
        if distance not in DISTANCES:
            raise ValueError(f"distance must be one of {DISTANCES}; got {distance!r}")
        self.weight = float(distance_weight)
        self.gamma = float(gamma)
        self.geodesic = GeodesicDistance(native_env(venv).core) if distance == "geodesic" else None
        self._phi = np.zeros(venv.num_envs)

    def potential(self, obs: Any) -> np.ndarray:
        """``Phi`` of every sub-env's current state."""
        r = np.asarray(obs)[:, 0].astype(np.float64)
        return -self.weight * (r if self.geodesic is None else self.geodesic(r))

    def reset(self) -> Any:
        obs = self.venv.reset()
        if self.geodesic is not None:
            self.geodesic.refresh(np.arange(self.num_envs))
        self._phi = self.potential(obs)
        return obs

    def step_wait(self) -> Any:
        obs, rewards, dones, infos = self.venv.step_wait()
        if self.geodesic is not None and np.any(dones):
            self.geodesic.refresh(np.flatnonzero(dones))
        phi_next = self.potential(obs)
        # A finished sub-env's obs is already the next episode's first; its target is 0.
        target = np.where(dones, 0.0, self.gamma * phi_next)
        shaped = rewards + (target - self._phi).astype(np.float32)
        self._phi = phi_next
        return obs, shaped, dones, infos


def native_env(venv: Any) -> Any:
    """The native batched env under SB3 wrappers (the first ``.venv`` with a ``core``)."""
    env = venv
    while not hasattr(env, "core"):
        if not hasattr(env, "venv"):
            raise ValueError("needs a NativeVecEnv of AUVInformative underneath")
        env = env.venv
    return env


class RandomBackground(VecEnvWrapper):
    """Training-only domain randomisation: the field ``R + b`` on water, ``b`` per episode.

    ``b`` is drawn per episode, uniform in ``[0, max_background]``, from
    ``np.random.default_rng(seed)``. Every new measurement site pays ``b`` more (taken back
    with the rest on failure), and the observation's patch and map show ``b`` more on every
    water cell not yet measured (the native env's remaining-information raster tells which),
    so the wrapped env is the env on the field ``R + b`` (up to the last step of an episode,
    whose site the autoreset hides). Why: the random training fields are zero between their
    peaks, while the suite's default field has a background of about 0.08 on all its water;
    an agent trained without one sees an input unlike any in training there, and one that
    never met a budget that binds (there is always more to measure) does not learn to turn
    home in time (results/informative/learned/README.md). It changes the optimal policies
    (it is not potential-based); the scored env is never wrapped.
    """

    def __init__(self, venv: Any, max_background: float, seed: int) -> None:
        super().__init__(venv)
        if len(venv.observation_space.shape or ()) != 1:
            raise ValueError("RandomBackground needs the flat Box observation (obs_type='flat')")
        self.max_background = float(max_background)
        native = native_env(venv)
        self._core = native.core
        cfg = native.core.config
        k2, g = cfg.patch_size**2, cfg.map_size
        self._patch = slice(len(STATE_NAMES), len(STATE_NAMES) + k2)
        self._map = slice(len(STATE_NAMES) + k2, len(STATE_NAMES) + k2 + g * g)
        self._rng = np.random.default_rng(seed)
        n = venv.num_envs
        self._b = np.zeros(n)
        self._given = np.zeros(n)
        self._count = np.zeros(n, dtype=np.int64)

    def _new_episodes(self, idx: Any) -> None:
        self._b[idx] = self._rng.uniform(0.0, self.max_background, np.size(idx))
        self._given[idx] = 0.0
        self._count[idx] = self._core.count[idx]

    def _observe(self, obs: Any) -> Any:
        """The patch and map with ``b`` added on the unmeasured water cells."""
        out = np.array(obs, dtype=np.float32, copy=True)
        b = self._b.astype(np.float32)[:, None]
        patch = out[:, self._patch]
        patch += np.where(patch > 0.0, b, np.float32(0.0))
        o = self._core.observer
        (h, w), (g, blk) = self._core.fields.shape, (self._core.config.map_size,
                                                     self._core.config.map_block)  # fmt: skip
        fresh = (o.remaining[:, o.pad : o.pad + h, o.pad : o.pad + w] > 0.0).astype(np.float32)
        out[:, self._map] += b * block_means(fresh, g, blk).reshape(len(out), -1)
        return out

    def reset(self) -> Any:
        obs = self.venv.reset()
        self._new_episodes(np.arange(self.num_envs))
        return self._observe(obs)

    def step_wait(self) -> Any:
        obs, rewards, dones, infos = self.venv.step_wait()
        count = self._core.count
        live = ~np.asarray(dones, dtype=bool)
        # a finished sub-env is already reset: its last step's site (if any) is not paid
        bonus = self._b * np.where(live, count - self._count, 0)
        self._given += bonus
        failed = np.array([bool(d) and infos[i].get("reason") != "reached"
                           for i, d in enumerate(dones)])  # fmt: skip
        bonus[failed] -= self._given[failed]
        self._count = count.copy()
        done_idx = np.flatnonzero(dones)
        if done_idx.size:
            self._new_episodes(done_idx)
        return self._observe(obs), rewards + bonus.astype(np.float32), dones, infos
