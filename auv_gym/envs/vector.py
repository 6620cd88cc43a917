"""Native batched ``AUVWaypoint-v0``: one NumPy state for ``num_envs`` vehicles."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from auv_gym.config import AUVConfig
from auv_gym.dynamics import NUMPY, euler_maruyama_step, relative_coordinates, wrap_angle
from auv_gym.envs import common
from auv_gym.envs import options as checks
from auv_gym.envs.common import REASONS
from auv_gym.validation import check_int

#: ``info["reason"]`` as integer codes, indices into :data:`~auv_gym.envs.common.REASONS`.
_RUNNING, _REACHED, _LOST, _TIME = range(4)
_REASON_NAMES = np.array(REASONS, dtype=object)


class AUVWaypointVectorEnv(VectorEnv[np.ndarray, np.ndarray, np.ndarray]):
    """``num_envs`` independent ``AUVWaypoint-v0`` episodes stepped as one batch.

    The physics is the single environment's (:func:`auv_gym.dynamics.euler_maruyama_step`
    and :meth:`auv_gym.currents.CurrentBank.velocity`, on arrays). Autoreset is
    ``NEXT_STEP``: the step after an episode ends returns the first observation of the next
    episode, reward 0, and ignores that sub-environment's action.

    Each sub-environment owns a generator (``reset(seed=s)`` seeds sub-environment ``i``
    with ``s + i``, or pass a list of seeds) and draws exactly as the single environment
    does (see its docstring): sub-environment ``i`` seeded with ``s`` reproduces the single
    environment seeded with ``s`` step for step, whatever the other sub-environments do.

    ``reset(options=...)`` accepts ``"mission"`` (one mission for every sub-environment),
    ``"missions"`` (a sequence of ``num_envs`` missions) and ``"heading"`` (a scalar or one
    per sub-environment) -- these apply to the episodes that reset starts, autoresets draw
    as usual --, ``"config"`` (AUVConfig overrides of the make-time config, in force for
    every later episode until a reset passes ``"config"`` again, as in the single env; only
    in a full reset) and ``"reset_mask"`` (reset only those sub-environments; the others
    keep running untouched; a boolean array of shape ``(num_envs,)``) and
    ``"current_placements"`` (``num_envs`` placements ``(field, shift_x, shift_y,
    symmetry)``, one per sub-environment, for the episodes that reset starts; needs
    currents; each placement is still drawn, so the noise stays the seed's: the single env's
    ``"current_placement"``). ``"mission"`` and ``"missions"`` together are an error. Everything is checked before anything changes:
    a reset that raises ``ValueError`` leaves every sub-environment as it was. ``info``
    holds arrays (with ``_key`` masks) of the single env's keys, with ``position`` split
    into ``x`` and ``y``.

    Actions have shape ``(num_envs, 1)`` (the action space) or ``(num_envs,)``, real and
    finite; anything else raises ``ValueError`` naming ``action`` and the expected shape.

    Privileged access (oracle agents): :meth:`world_state` (arrays ``(num_envs,)``),
    :meth:`current_function` and :meth:`mission_waypoints` for sub-environment ``i``.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        config: AUVConfig | None = None,
        mission: Any = None,
        render_mode: str | None = None,
        **kwargs: Any,
    ) -> None:
        num_envs = check_int("num_envs", num_envs, 1, 2**24)
        if render_mode is not None:
            raise ValueError("the vector env does not render; render a single env instead")
        self.num_envs = num_envs
        self.config = common.config_from_kwargs(config, kwargs)
        checks.check_vector_noise(num_envs, self.config)
        self._cfg = self.config
        self._mission = None if mission is None else common.coerce_mission(mission, self.config)
        self._plan = checks.ConfigPlan(self.config, common.bank_for(self.config), self._mission)
        self.single_observation_space = space = common.observation_space(self.config)
        self._obs_low, self._obs_high = space.low, space.high
        self.single_action_space = common.action_space()
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.render_mode = None

        n = num_envs
        self._ar = np.arange(n)
        self._rngs: list[np.random.Generator] = [seeding.np_random(None)[0] for _ in range(n)]
        self._x = np.zeros(n)
        self._y = np.zeros(n)
        self._theta = np.zeros(n)
        self._cx = np.zeros(n)
        self._cy = np.zeros(n)
        self._r = np.zeros(n)
        self._phi = np.zeros(n)
        self._tx = np.zeros(n)
        self._ty = np.zeros(n)
        self._k = np.ones(n, dtype=np.int64)
        self._steps = np.zeros(n, dtype=np.int64)
        self._max_steps = np.ones(n, dtype=np.int64)
        self._n_wp = np.full(n, 2, dtype=np.int64)
        self._wp = np.zeros((n, 2, 2))
        self._reason = np.zeros(n, dtype=np.int64)
        self._autoreset = np.zeros(n, dtype=bool)
        self._bank: Any = self._plan.bank
        self._needs_reset = True
        self._p_index = np.zeros(n, dtype=np.int64)
        self._p_sx = np.zeros(n)
        self._p_sy = np.zeros(n)
        self._p_sym = np.zeros(n, dtype=np.int64)
        self._alloc_noise()
        self._all_true = np.ones(n, dtype=bool)

    # -- reset ----------------------------------------------------------------------------
    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        n = self.num_envs
        plan = checks.plan_vector_reset(
            self.config, self._mission, self._plan, n,
            first=self._needs_reset, seed=seed, options=options,
        )  # fmt: skip
        # Allocate before the first state change, so that a MemoryError changes nothing.
        noise = None if plan.config is self._plan else self._new_noise(plan.config.config)
        wp = self._wp
        if plan.width > wp.shape[1]:
            wp = np.zeros((n, plan.width, 2))
            wp[:, : self._wp.shape[1]] = self._wp
        # Everything is checked: from here on nothing raises, so a failed reset changed nothing.
        self._wp = wp
        if noise is not None:
            self._plan = plan.config
            self._cfg = plan.config.config
            self._bank = plan.config.bank
            self._noise, self._noise_pos = noise
        idx = plan.indices
        if plan.seeds is not None:
            for i in idx:
                self._rngs[i] = seeding.np_random(plan.seeds[i])[0]
        missions, headings, fixed = plan.missions, plan.headings, plan.placements
        for i in idx:
            self._reset_one(
                int(i),
                None if missions is None else missions[i],
                None if headings is None else headings[i],
                None if fixed is None else fixed[i],
            )
        self._autoreset[idx] = False
        self._update_targets(idx, at_reset=True)
        self._needs_reset = False
        return self._obs(), self._info(np.zeros(n), np.zeros(n), np.zeros(n))

    def _alloc_noise(self) -> None:
        self._noise, self._noise_pos = self._new_noise(self._cfg)

    def _new_noise(self, cfg: AUVConfig) -> tuple[np.ndarray, np.ndarray]:
        """A fresh noise buffer and its (exhausted) read positions for ``cfg``."""
        pos = np.full(self.num_envs, cfg.noise_chunk, dtype=np.int64)
        return np.zeros((self.num_envs, cfg.noise_chunk, cfg.n_substeps, 2)), pos

    def _reset_one(
        self,
        i: int,
        mission: np.ndarray | None,
        heading: float | None,
        fixed: tuple[int, float, float, int] | None = None,
    ) -> None:
        """Reset sub-environment ``i`` with the single env's draw order; ``fixed`` replaces
        the drawn current placement (which is still drawn, so the noise stays the seed's)."""
        cfg = self._cfg
        rng = self._rngs[i]
        mission, heading, placement = common.draw_episode_start(
            rng, cfg, self._plan.default_mission if mission is None else mission, heading,
            self._bank,
        )  # fmt: skip
        if fixed is not None:
            placement = fixed
        if placement is not None:
            self._p_index[i], self._p_sx[i], self._p_sy[i], self._p_sym[i] = placement
        m = len(mission)  # <= the buffer's width, grown by reset
        self._wp[i, :m] = mission
        self._n_wp[i] = m
        self._x[i], self._y[i] = mission[0]
        self._theta[i] = wrap_angle(heading)
        self._k[i] = 1
        self._tx[i], self._ty[i] = mission[1]
        self._steps[i] = 0
        self._max_steps[i] = common.max_steps(cfg, m)
        self._reason[i] = _RUNNING
        self._noise_pos[i] = cfg.noise_chunk  # exhausted: the first step draws a chunk
        if self._bank is not None:
            cx, cy = self._bank.velocity(
                self._p_index[i : i + 1], self._p_sx[i : i + 1], self._p_sy[i : i + 1],
                self._p_sym[i : i + 1], self._x[i : i + 1], self._y[i : i + 1],
            )  # fmt: skip
            self._cx[i], self._cy[i] = float(cx[0]), float(cy[0])
        else:
            self._cx[i] = self._cy[i] = 0.0

    # -- step -----------------------------------------------------------------------------
    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if self._needs_reset:
            raise RuntimeError("step() called before reset()")
        cfg = self._cfg
        n = self.num_envs
        u = checks.vector_actions(actions, n)
        resetting = self._autoreset
        any_reset = bool(resetting.any())
        active = ~resetting if any_reset else self._all_true

        noise = self._next_noise(active)
        h = cfg.substep_dt
        x, y, th = self._x, self._y, self._theta
        for s in range(cfg.n_substeps):
            x, y, th = euler_maruyama_step(
                x, y, th, u, self._cx, self._cy, noise[:, s, 0], noise[:, s, 1],
                v=cfg.v, sigma=cfg.sigma, rho_min=cfg.rho_min, dt=h, xp=NUMPY,
            )  # fmt: skip
            if self._bank is not None:
                self._cx, self._cy = self._bank.velocity(
                    self._p_index, self._p_sx, self._p_sy, self._p_sym, x, y
                )
        self._x, self._y, self._theta = x, y, wrap_angle(th)
        self._steps += 1

        self._update_targets(None)
        reached = self._reason == _REACHED
        lost = ~reached & (self._r >= cfg.r_max)
        self._reason[lost] = _LOST
        terminated = reached | lost
        truncated = ~terminated & (self._steps >= self._max_steps)
        self._reason[truncated] = _TIME
        dt_term, r_control, r_boundary = common.step_reward(u, lost, cfg)
        r_time = np.full(n, dt_term)
        rewards = r_time + r_control + r_boundary

        if any_reset:
            idx = np.flatnonzero(resetting)
            for i in idx:
                self._reset_one(int(i), None, None)
            self._update_targets(idx, at_reset=True)
            rewards[idx] = 0.0
            terminated[idx] = False
            truncated[idx] = False
            r_time[idx] = r_control[idx] = r_boundary[idx] = 0.0
        self._autoreset = terminated | truncated
        return (
            self._obs(),
            rewards,
            terminated,
            truncated,
            self._info(r_time, r_control, r_boundary),
        )

    # -- helpers --------------------------------------------------------------------------
    def _next_noise(self, active: np.ndarray) -> np.ndarray:
        """This step's ``(num_envs, n_substeps, 2)`` normals; ``active`` sub-environments
        whose chunk is used up draw a new one from their own generator (as the single env)."""
        cfg = self._cfg
        exhausted = (self._noise_pos >= cfg.noise_chunk) & active
        if exhausted.any():
            size = cfg.noise_chunk * cfg.n_substeps * 2
            shape = (cfg.noise_chunk, cfg.n_substeps, 2)
            for i in np.flatnonzero(exhausted):
                self._noise[i] = self._rngs[i].standard_normal(size).reshape(shape)
            self._noise_pos[exhausted] = 0
        noise = self._noise[self._ar, np.minimum(self._noise_pos, cfg.noise_chunk - 1)]
        self._noise_pos += 1
        return noise

    def _update_targets(self, idx: np.ndarray | None, at_reset: bool = False) -> None:
        """Recompute (r, phi) for ``idx`` (all if None) and hand over inside the ball;
        at a reset the last target is never marked reached (the first step does that)."""
        delta = self._cfg.delta
        sel = self._ar if idx is None else idx
        if idx is None:
            r, phi = relative_coordinates(self._x, self._y, self._theta, self._tx, self._ty)
        else:
            r, phi = relative_coordinates(
                self._x[sel], self._y[sel], self._theta[sel], self._tx[sel], self._ty[sel]
            )
        inside = r <= delta
        if inside.any():
            self._r[sel], self._phi[sel] = r, phi
            todo = sel[inside]
            while todo.size:
                last = self._k[todo] == self._n_wp[todo] - 1
                if not at_reset:
                    self._reason[todo[last]] = _REACHED
                adv = todo[~last]
                self._k[adv] += 1
                self._tx[adv] = self._wp[adv, self._k[adv], 0]
                self._ty[adv] = self._wp[adv, self._k[adv], 1]
                r2, p2 = relative_coordinates(
                    self._x[adv], self._y[adv], self._theta[adv], self._tx[adv], self._ty[adv]
                )
                self._r[adv], self._phi[adv] = r2, p2
                todo = adv[r2 <= delta]
        elif idx is None:
            self._r, self._phi = r, phi
        else:
            self._r[sel], self._phi[sel] = r, phi

    def _obs(self) -> np.ndarray:
        cfg = self._cfg
        r = np.minimum(self._r, 2.0 * cfg.r_max)
        if cfg.obs_mode == "paper":
            return np.stack((r, self._phi), axis=1).astype(np.float32)
        has = self._k + 1 < self._n_wp
        k_next = np.minimum(self._k + 1, self._n_wp - 1)
        to_next = (
            self._wp[self._ar, k_next, 0] - self._x,
            self._wp[self._ar, k_next, 1] - self._y,
        )
        reached = common.targets_reached(self._reason == _REACHED, self._k, self._n_wp)
        features = common.extended_features(
            self._theta, (self._cx, self._cy), to_next, has.astype(np.float64),
            (reached, self._n_wp - 1), (self._steps, self._max_steps),
            v=cfg.v, v_r=cfg.v_r, xp=NUMPY,
        )  # fmt: skip
        obs = np.stack(
            (r, self._phi, np.cos(self._phi), np.sin(self._phi), *features), axis=1
        ).astype(np.float32)
        if cfg.obs_mode == "patch":
            patch = common.patch_features(
                None if self._bank is None else self._patch_current,
                self._x[:, None], self._y[:, None], self._theta[:, None],
                common.patch_offsets(cfg), v=cfg.v, xp=NUMPY,
            )  # fmt: skip
            obs = np.concatenate((obs, patch.astype(np.float32)), axis=1)
        return np.clip(obs, self._obs_low, self._obs_high)

    def _patch_current(self, px: np.ndarray, py: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The current at ``(num_envs, m)`` points, row ``i`` in sub-environment ``i``'s field."""
        m = px.shape[1]
        cx, cy = self._bank.velocity(
            np.repeat(self._p_index, m), np.repeat(self._p_sx, m), np.repeat(self._p_sy, m),
            np.repeat(self._p_sym, m), px.ravel(), py.ravel(), check=False,
        )  # fmt: skip
        return cx.reshape(px.shape), cy.reshape(px.shape)

    def _info(
        self, r_time: np.ndarray, r_control: np.ndarray, r_boundary: np.ndarray
    ) -> dict[str, Any]:
        reached = common.targets_reached(self._reason == _REACHED, self._k, self._n_wp)
        info = common.step_info(
            self._k.copy(), reached, self._theta.copy(), self._steps * self._cfg.dt,
            r_time, r_control, r_boundary, _REASON_NAMES[self._reason],
        )  # fmt: skip
        info["x"] = self._x.copy()
        info["y"] = self._y.copy()
        for key in list(info):
            info["_" + key] = self._all_true
        return info

    @property
    def waypoints(self) -> list[np.ndarray]:
        """Each sub-environment's current mission."""
        return [self._wp[i, : self._n_wp[i]].copy() for i in range(self.num_envs)]

    @property
    def current_placements(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """Per sub-environment ``(field index, shift_x, shift_y, symmetry)``."""
        if self._bank is None:
            return None
        return self._p_index, self._p_sx, self._p_sy, self._p_sym

    @property
    def current_bank(self) -> Any:
        return self._bank

    # -- privileged access (oracle agents; not part of the observation) -------------------
    def world_state(self) -> common.WorldState:
        """Every sub-environment's world-frame state: ``x``, ``y``, ``heading`` and
        ``target`` (int, the current target waypoint's index), each ``(num_envs,)``."""
        return common.WorldState(self._x.copy(), self._y.copy(), self._theta.copy(), self._k.copy())

    def _check_sub_env(self, i: Any) -> int:
        return check_int("i", i, 0, self.num_envs - 1)

    def current_function(
        self, i: int
    ) -> Callable[[Any, Any], tuple[np.ndarray, np.ndarray]] | None:
        """Sub-environment ``i``'s current ``f(x, y) -> (c_x, c_y)`` (``None`` without one),
        as :meth:`AUVWaypointEnv.current_function <auv_gym.envs.waypoint.AUVWaypointEnv.current_function>`."""
        i = self._check_sub_env(i)
        if self._bank is None:
            return None
        placement = (
            int(self._p_index[i]),
            float(self._p_sx[i]),
            float(self._p_sy[i]),
            int(self._p_sym[i]),
        )
        return common.placement_function(self._bank, placement)

    def mission_waypoints(self, i: int) -> np.ndarray:
        """Sub-environment ``i``'s current mission, ``(n, 2)`` (a copy)."""
        i = self._check_sub_env(i)
        return self._wp[i, : self._n_wp[i]].copy()
