"""Training-only: missions from a pool of pre-solved legs, and PPO shaped by the oracle.

Issue 20, item 2. The reward of ``AUVWaypoint-v0`` is shaped with the potential-based
term ``F = gamma Phi(s') - Phi(s)`` (Ng, Harada & Russell 1999: the optimal policies of
the shaped and the unshaped discounted problems are the same), with ``Phi`` minus the
oracle's cost-to-go (:class:`baselines.oracle.HJBOracleAgent`'s world-frame leg values,
the cost ``E int (1 + eps u^2) dt`` in the env's own reward units):

    Phi(s) = -( V_k(x, y, theta) + sum_{j > k} Vbar_j ),   s = (x, y, theta, k, mission)

``k`` is the target index, ``V_k`` the value table of leg ``k`` (from waypoint ``k - 1`` to
``k``) and ``Vbar_j`` the mean over headings of ``V_j`` at leg ``j``'s start: the legs to
come, so that ``Phi`` is a function of the full state (leg index and mission included)
that does not jump by a whole leg's cost at a handover. ``Phi = 0`` on a terminal state
(reached, lost, or a time limit whose return is settled by the failure charge): exactly
the transitions SB3 does not bootstrap. On a bootstrapped time-limit truncation
(``TimeLimit.truncated``) ``Phi(s_T)`` is the state's own potential: SB3 adds ``gamma
V'(s_T)`` of the shaped critic ``V' = V - Phi``, so the shaped return is the unshaped one
minus ``Phi(s_0)``, a constant of the start state, as it must be. The shaping terms of an
episode of ``T`` steps sum (discounted) to ``gamma^T Phi(s_T) - Phi(s_0)``.

States outside a leg's solved box: the box's edge is absorbing (``boundary_penalty``) and
the nodes next to it read high, so ``V_k`` is read at the point clamped into the box
shrunk by ``inset`` grid steps (default 2), plus the distance to that point at the
vehicle's speed ``v`` (continuous at the shrunk box's edge), at most ``boundary_penalty``.

Missions come from a :class:`MissionPool`: windows of ``legs`` consecutive legs of the
imitation pool's missions (:func:`baselines.training.pool.draw_pool`, the DAgger run's
4-leg missions and placements, checked disjoint from the suite's), each episode one
window drawn uniformly by a generator of the training seed. The legs are the oracle's
(disk cache: the DAgger run's solves are reused). :class:`MissionPoolVecEnv` runs
them (with or without potentials: the unshaped arm of a comparison trains on the same
pool); :class:`OracleShaping` adds ``F``. The evaluation and scored envs are never wrapped.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper

from auv_gym.benchmark.rollout import PlacementTuple
from auv_gym.benchmark.tiers import check_tier, tier_config
from auv_gym.config import AUVConfig
from auv_gym.envs.vector import AUVWaypointVectorEnv
from auv_gym.hjb.world.solution import LegSolution
from auv_gym.validation import check_int, check_range
from baselines.oracle import HJBOracleAgent, trilinear_corners
from baselines.sb3_vec import NativeVecEnv
from baselines.training.pool import draw_pool, training_config

#: The legs of the imitation pool's missions (``DaggerConfig.waypoints - 1``).
SOURCE_LEGS = 4
#: The config the DAgger run drew its pools with (``DaggerConfig().env_config(tier)``
#: without the tier; a test checks they are equal), so its missions, placements and
#: cached leg solves are the same.
SOURCE_CONFIG: Mapping[str, Any] = {"obs_mode": "patch", "dt": 0.05, "patch_size": 5,
                                    "patch_spacing": 0.1, "random_mission_waypoints": 5}  # fmt: skip
#: Keys of a hyperparameter entry's ``pool`` and their defaults (``tier`` is required).
POOL_DEFAULTS: Mapping[str, Any] = {"missions": 20, "legs": 2, "shaping": False, "h": 0.05,
                                    "inset": 2}  # fmt: skip
#: Config fields that fix the legs' physics and current fields: the env's must be the tier's.
PHYSICS = ("v", "sigma", "epsilon", "rho_min", "delta", "r_max", "boundary_penalty",
           "current_model", "current_strength", "current_strength_units",
           "current_length_scale", "current_grid_size", "current_grid_spacing",
           "current_bank_size", "current_bank_seed")  # fmt: skip
#: Entropy word of the window draws ("POOL").
_ENTROPY = 0x504F4F4C


def check_pool_spec(
    spec: Any, env_kwargs: Mapping[str, Any], where: str = "pool"
) -> dict[str, Any]:
    """A hyperparameter entry's ``pool: {tier, missions, legs, shaping, h, inset}``,
    checked and completed with :data:`POOL_DEFAULTS`; the env's physics must be the tier's."""
    if (
        not isinstance(spec, Mapping)
        or "tier" not in spec
        or not set(spec) <= {"tier", *POOL_DEFAULTS}
    ):
        raise ValueError(f"{where} must be a mapping with tier and optionally "
                         f"{list(POOL_DEFAULTS)}; got {spec!r}")  # fmt: skip
    out = {**POOL_DEFAULTS, **dict(spec)}
    out["tier"] = check_tier(out["tier"])
    out["missions"] = check_int(f"{where}.missions", out["missions"], 1, 1000)
    out["legs"] = check_int(f"{where}.legs", out["legs"], 1, SOURCE_LEGS)
    out["inset"] = check_int(f"{where}.inset", out["inset"], 0, 100)
    out["h"] = check_range(f"{where}.h", out["h"], 0.005, 0.5)
    if not isinstance(out["shaping"], bool):
        raise ValueError(f"{where}.shaping must be true or false; got {out['shaping']!r}")
    cfg, tier = AUVConfig().replace(**dict(env_kwargs)), tier_config(out["tier"])
    bad = [f for f in PHYSICS if getattr(cfg, f) != getattr(tier, f)]
    if bad:
        raise ValueError(f"{where}.tier {out['tier']!r}: env_kwargs set {bad} to other values "
                         "than the tier's (the pool's legs are solved in the tier's fields)")  # fmt: skip
    return out


@dataclass(frozen=True)
class MissionPool:
    """Training missions: every window of ``legs`` consecutive legs of the source
    ``missions`` (their ``placements``; ``None``: calm). Window ``w`` is legs ``a + 1 ..
    a + legs`` of mission ``s``, ``(s, a) = sources[w]``; with legs solved, ``solutions[s]``
    are mission ``s``'s legs."""

    tier: str
    missions: tuple[np.ndarray, ...]
    placements: tuple[PlacementTuple | None, ...]
    legs: int
    solutions: tuple[tuple[LegSolution, ...], ...] | None = None
    sources: tuple[tuple[int, int], ...] = field(init=False, repr=False)
    windows: tuple[np.ndarray, ...] = field(init=False, repr=False)
    tables: LegTables | None = field(init=False, repr=False)

    def __post_init__(self) -> None:
        check_int("legs", self.legs, 1, min(len(m) - 1 for m in self.missions))
        src = tuple((s, a) for s, m in enumerate(self.missions) for a in range(len(m) - self.legs))
        object.__setattr__(self, "sources", src)
        object.__setattr__(self, "windows", tuple(
            np.array(self.missions[s][a : a + self.legs + 1], dtype=np.float64) for s, a in src))  # fmt: skip
        sols = self.solutions
        object.__setattr__(self, "tables", None if sols is None else LegTables(self, sols))

    @classmethod
    def draw(cls, tier: str, missions: int, legs: int) -> MissionPool:
        """The windows of ``legs`` legs of the imitation pool's first ``missions`` missions."""
        pool = draw_pool(training_config(tier, **SOURCE_CONFIG), tier, missions)
        return cls(tier, pool.missions, pool.placements, legs)

    def window_placement(self, w: int) -> PlacementTuple | None:
        return self.placements[self.sources[w][0]]

    def solved(self, config: AUVConfig, h: float = 0.05, log: Any = None) -> MissionPool:
        """This pool with every leg solved (or loaded from the oracle's disk cache) in
        ``config``'s fields (a vector env of ``config`` runs each source mission)."""
        venv = AUVWaypointVectorEnv(num_envs=len(self.missions), config=config)
        options: dict[str, Any] = {"missions": list(self.missions)}
        if self.placements[0] is not None:
            options["current_placements"] = list(self.placements)
        venv.reset(seed=0, options=options)
        oracle = HJBOracleAgent(h=h, cache=True, max_legs=100_000, log=log).bind(venv)
        sols = tuple(tuple(oracle.mission_legs(i)) for i in range(len(self.missions)))
        venv.close()
        return MissionPool(self.tier, self.missions, self.placements, self.legs, sols)

    def potential(self, window: Any, x: Any, y: Any, theta: Any, k: Any,
                  inset: int = 2) -> np.ndarray:  # fmt: skip
        """``Phi`` (module docstring) of states ``(x, y, theta, k)`` in windows ``window``
        (all ``(n,)``; ``k`` the window's target index, clipped to ``1 .. legs``)."""
        if self.tables is None:
            raise ValueError("MissionPool.potential needs solved legs (MissionPool.solved)")
        w = np.asarray(window, dtype=np.int64)
        kk = np.clip(np.asarray(k, dtype=np.int64), 1, self.legs) - 1
        t = self.tables
        lid = t.leg_id[w, kk]
        values = t.values(lid, np.asarray(x, float), np.asarray(y, float), np.asarray(theta, float),
                          inset)  # fmt: skip
        return -(values + t.rest[w, kk])


class LegTables:
    """A pool's solved legs as one flat value table (one gather per step, whatever the
    legs): ``leg_id[w, k - 1]`` is window ``w``'s leg ``k`` and ``rest[w, k - 1]`` its
    ``sum_{j > k} Vbar_j`` over the window's legs (``Vbar_j``: the mean over the table's
    headings of leg ``j``'s value at its start)."""

    def __init__(self, pool: MissionPool, solutions: Sequence[Sequence[LegSolution]]) -> None:
        legs = [lg for mission in solutions for lg in mission]
        first = np.cumsum([0] + [len(m) for m in solutions])
        self.grid = np.array([(lg.xs[0], lg.ys[0], lg.h, lg.xs.size, lg.ys.size, lg.n_theta)
                              for lg in legs])  # fmt: skip
        self.box = np.array([(lg.xs[-1], lg.ys[-1], lg.config.v, lg.config.boundary_penalty)
                             for lg in legs])  # fmt: skip
        sizes = [lg.value.size for lg in legs]
        self.offset = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        self.flat = np.concatenate([lg.value.reshape(-1) for lg in legs])
        self.leg_id = np.array([[first[s] + a + j for j in range(pool.legs)]
                                for s, a in pool.sources], dtype=np.int64)  # fmt: skip
        vbar = np.array([float(np.mean(lg.value_at(lg.start[0], lg.start[1], lg.thetas)))
                         for lg in legs])  # fmt: skip
        self.rest = np.array([[vbar[ids[j + 1 :]].sum() for j in range(pool.legs)]
                              for ids in self.leg_id])  # fmt: skip

    def values(self, lid: np.ndarray, x: np.ndarray, y: np.ndarray, th: np.ndarray,
               inset: int) -> np.ndarray:  # fmt: skip
        """Leg ``lid[i]``'s value at ``(x[i], y[i], th[i])``, read at the point clamped into
        the box shrunk by ``inset`` grid steps, plus the distance to it over ``v``, at most
        the boundary penalty (module docstring)."""
        grid, (x1, y1, v, cap) = self.grid[lid], self.box[lid].T
        x0, y0, h = grid[:, 0], grid[:, 1], grid[:, 2]
        cx = np.clip(x, x0 + inset * h, x1 - inset * h)
        cy = np.clip(y, y0 + inset * h, y1 - inset * h)
        flat, weight = trilinear_corners(grid, cx, cy, th)
        out = (self.flat[flat + self.offset[lid]] * weight).sum(axis=0)
        return np.minimum(out + np.hypot(x - cx, y - cy) / v, cap)


class MissionPoolVecEnv(NativeVecEnv):
    """:class:`~baselines.sb3_vec.NativeVecEnv` whose episodes run the pool's windows
    (``window``: each sub-env's), drawn by ``np.random.default_rng([seed, "POOL"])``.
    With a solved pool it keeps ``phi`` (each sub-env's potential now; a finished one's
    new episode's first state) and ``phi_end`` (a finished sub-env's last state's)."""

    def __init__(self, venv: Any, pool: MissionPool, seed: int, inset: int = 2) -> None:
        super().__init__(venv)
        self.pool = pool
        self.inset = int(inset)
        self._rng = np.random.default_rng(np.random.SeedSequence([int(seed), _ENTROPY]))
        n = self.num_envs
        self.window = np.zeros(n, dtype=np.int64)
        self.phi = np.zeros(n)
        self.phi_end = np.zeros(n)
        self.episodes = 0

    @classmethod
    def make_pool(cls, num_envs: int, pool: MissionPool, seed: int, inset: int = 2,
                  **kwargs: Any) -> MissionPoolVecEnv:  # fmt: skip
        venv = gym.make_vec("AUVWaypoint-v0", num_envs=num_envs,
                            vectorization_mode="vector_entry_point", **kwargs)  # fmt: skip
        return cls(venv, pool, seed, inset)

    @property
    def native(self) -> Any:
        return getattr(self.venv, "unwrapped", self.venv)

    def _options_for(self, idx: np.ndarray) -> dict[str, Any]:
        self.window[idx] = self._rng.integers(0, len(self.pool.windows), size=idx.size)
        self.episodes += int(idx.size)
        opts: dict[str, Any] = {"missions": [self.pool.windows[w] for w in self.window]}
        if self.pool.placements[0] is not None:
            opts["current_placements"] = [self.pool.window_placement(int(w)) for w in self.window]
        return opts

    def _potentials(self) -> np.ndarray:
        if self.pool.solutions is None:
            return np.zeros(self.num_envs)
        ws = self.native.world_state()
        return self.pool.potential(self.window, ws.x, ws.y, ws.heading, ws.target, self.inset)

    def reset(self) -> Any:
        given = dict(self._options[0] or {}) if self._options else {}
        self._options = [{**given, **self._options_for(np.arange(self.num_envs))}] * self.num_envs
        obs = super().reset()
        self.phi = self._potentials()
        return obs

    def _reset_done(self, dones: np.ndarray) -> np.ndarray:
        self.phi_end = np.where(dones, self._potentials(), 0.0)
        opts = self._options_for(np.flatnonzero(dones))
        new_obs, _ = self.venv.reset(options={"reset_mask": dones, **opts})
        return np.asarray(new_obs)

    def step_wait(self) -> Any:
        out = super().step_wait()
        self.phi = self._potentials()
        return out


def pool_env(venv: Any) -> MissionPoolVecEnv:
    """The :class:`MissionPoolVecEnv` under SB3 wrappers."""
    env = venv
    while not isinstance(env, MissionPoolVecEnv):
        if not hasattr(env, "venv"):
            raise ValueError("OracleShaping needs a MissionPoolVecEnv underneath")
        env = env.venv
    return env


class OracleShaping(VecEnvWrapper):
    """``reward + gamma Phi(s') - Phi(s)`` with the pool env's potentials; ``Phi(s') = 0``
    where SB3 does not bootstrap (a finished episode not marked ``TimeLimit.truncated``)."""

    def __init__(self, venv: Any, gamma: float) -> None:
        super().__init__(venv)
        self.gamma = check_range("gamma", gamma, 0.0, 1.0)
        self._pool = pool_env(venv)
        if self._pool.pool.solutions is None:
            raise ValueError("OracleShaping needs a pool with solved legs (MissionPool.solved)")
        self._phi = np.zeros(venv.num_envs)

    def reset(self) -> Any:
        obs = self.venv.reset()
        self._phi = self._pool.phi.copy()
        return obs

    def step_wait(self) -> Any:
        obs, rewards, dones, infos = self.venv.step_wait()
        nxt = self._pool.phi.copy()
        target = self.gamma * nxt
        for i in np.flatnonzero(dones):
            boot = bool(infos[i].get("TimeLimit.truncated", False))
            target[i] = self.gamma * self._pool.phi_end[i] if boot else 0.0
        shaped = np.asarray(rewards, dtype=np.float64) + target - self._phi
        self._phi = nxt
        return obs, shaped.astype(np.float32), dones, infos


def make_pool_env(env_kwargs: Mapping[str, Any], n_envs: int, seed: int,
                  spec: Mapping[str, Any], log: Any = None) -> MissionPoolVecEnv:  # fmt: skip
    """The training env on ``spec``'s pool (:func:`check_pool_spec`), legs solved when
    ``spec["shaping"]``."""
    pool = MissionPool.draw(spec["tier"], spec["missions"], spec["legs"])
    if spec["shaping"]:
        pool = pool.solved(AUVConfig().replace(**dict(env_kwargs)), spec["h"], log)
    return MissionPoolVecEnv.make_pool(n_envs, pool, seed, spec["inset"], **dict(env_kwargs))
