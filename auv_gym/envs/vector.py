"""Native batched ``AUVWaypoint-v0``: one NumPy state for ``num_envs`` vehicles."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from auv_gym.config import AUVConfig
from auv_gym.currents import CurrentBank
from auv_gym.dynamics import NUMPY, euler_maruyama_step, relative_coordinates, wrap_angle
from auv_gym.envs import common
from auv_gym.envs.common import REASONS, PlacementTuple
from auv_gym.envs.options import vector_actions
from auv_gym.envs.reset_plan import ConfigPlan, check_vector_noise, plan_vector_reset
from auv_gym.envs.state import VectorEpisodes, new_noise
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
        check_vector_noise(num_envs, self.config)
        self._mission = None if mission is None else common.coerce_mission(mission, self.config)
        self.single_observation_space = space = common.observation_space(self.config)
        self._obs_low, self._obs_high = space.low, space.high
        self.single_action_space = common.action_space()
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.render_mode = None
        self._ar = np.arange(num_envs)
        self._all_true = np.ones(num_envs, dtype=bool)
        plan = ConfigPlan.make(self.config, self._mission)
        self._state = VectorEpisodes.zeros(num_envs, plan)

    # -- reset ----------------------------------------------------------------------------
    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        n = self.num_envs
        st = self._state
        plan = plan_vector_reset(
            self.config, self._mission, st.plan, n,
            first=st.needs_reset, seed=seed, options=options,
        )  # fmt: skip
        # Allocate before the first state change, so that a MemoryError changes nothing.
        noise = None if plan.config is st.plan else new_noise(n, plan.config)
        wp = st.wp
        if plan.width > wp.shape[1]:
            wp = np.zeros((n, plan.width, 2))
            wp[:, : st.wp.shape[1]] = st.wp
        # Everything is checked: from here on nothing raises, so a failed reset changed nothing.
        st.wp = wp
        if noise is not None:
            st.plan = plan.config
            st.noise, st.noise_pos = noise
        idx = plan.indices
        if plan.seeds is not None:
            for i in idx:
                st.rngs[i] = seeding.np_random(plan.seeds[i])[0]
        missions, headings, fixed = plan.missions, plan.headings, plan.placements
        for i in idx:
            self._reset_one(
                int(i),
                None if missions is None else missions[i],
                None if headings is None else headings[i],
                None if fixed is None else fixed[i],
            )
        st.autoreset[idx] = False
        self._update_targets(idx, at_reset=True)
        st.needs_reset = False
        return self._obs(), self._info(*(np.zeros(n) for _ in range(4)))

    def _reset_one(
        self,
        i: int,
        mission: np.ndarray | None,
        heading: float | None,
        fixed: tuple[int, float, float, int] | None = None,
    ) -> None:
        """Reset sub-environment ``i`` with the single env's draw order; ``fixed`` replaces
        the drawn current placement (which is still drawn, so the noise stays the seed's)."""
        st = self._state
        cfg, bank = st.plan.config, st.plan.bank
        mission, heading, placement = common.draw_episode_start(
            st.rngs[i], cfg, st.plan.default_mission if mission is None else mission, heading,
            bank,
        )  # fmt: skip
        chosen: PlacementTuple | None = placement if fixed is None else fixed
        if chosen is not None:
            st.p_index[i], st.p_sx[i], st.p_sy[i], st.p_sym[i] = chosen
        m = len(mission)  # <= the buffer's width, grown by reset
        st.wp[i, :m] = mission
        st.n_wp[i] = m
        st.x[i], st.y[i] = mission[0]
        st.theta[i] = wrap_angle(heading)
        st.k[i] = 1
        st.tx[i], st.ty[i] = mission[1]
        st.steps[i] = 0
        st.max_steps[i] = common.max_steps(cfg, m)
        st.reason[i] = _RUNNING
        st.paid[i] = 0.0
        st.noise_pos[i] = cfg.noise_chunk  # exhausted: the first step draws a chunk
        if bank is not None:
            one = slice(i, i + 1)
            cx, cy = bank.velocity(
                st.p_index[one], st.p_sx[one], st.p_sy[one], st.p_sym[one], st.x[one], st.y[one]
            )
            st.cx[i], st.cy[i] = float(cx[0]), float(cy[0])
        else:
            st.cx[i] = st.cy[i] = 0.0

    # -- step -----------------------------------------------------------------------------
    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        st = self._state
        if st.needs_reset:
            raise RuntimeError("step() called before reset()")
        cfg, bank = st.plan.config, st.plan.bank
        n = self.num_envs
        u = vector_actions(actions, n)
        resetting = st.autoreset
        any_reset = bool(resetting.any())
        active = ~resetting if any_reset else self._all_true

        noise = self._next_noise(active)
        h = cfg.substep_dt
        x, y, th = st.x, st.y, st.theta
        for s in range(cfg.n_substeps):
            x, y, th = euler_maruyama_step(
                x, y, th, u, st.cx, st.cy, noise[:, s, 0], noise[:, s, 1],
                v=cfg.v, sigma=cfg.sigma, rho_min=cfg.rho_min, dt=h, xp=NUMPY,
            )  # fmt: skip
            if bank is not None:
                st.cx, st.cy = bank.velocity(st.p_index, st.p_sx, st.p_sy, st.p_sym, x, y)
        st.x, st.y, st.theta = x, y, wrap_angle(th)
        st.steps += 1

        self._update_targets(None)
        reached = st.reason == _REACHED
        lost = ~reached & (st.r >= cfg.r_max)
        st.reason[lost] = _LOST
        terminated = reached | lost
        truncated = ~terminated & (st.steps >= st.max_steps)
        st.reason[truncated] = _TIME
        dt_term, r_control, r_boundary = common.step_reward(u, lost, cfg)
        r_time = np.full(n, dt_term)
        base = r_time + r_control + r_boundary
        r_fail = common.failure_reward(cfg, lost | truncated, st.paid, base, st.n_wp)
        rewards = base + r_fail

        if any_reset:
            idx = np.flatnonzero(resetting)
            for i in idx:
                self._reset_one(int(i), None, None)
            self._update_targets(idx, at_reset=True)
            rewards[idx] = 0.0
            terminated[idx] = False
            truncated[idx] = False
            r_time[idx] = r_control[idx] = r_boundary[idx] = r_fail[idx] = 0.0
        st.paid += rewards
        st.autoreset = terminated | truncated
        info = self._info(r_time, r_control, r_boundary, r_fail)
        return self._obs(), rewards, terminated, truncated, info

    # -- helpers --------------------------------------------------------------------------
    def _next_noise(self, active: np.ndarray) -> np.ndarray:
        """This step's ``(num_envs, n_substeps, 2)`` normals; ``active`` sub-environments
        whose chunk is used up draw a new one from their own generator (as the single env)."""
        st = self._state
        cfg = st.plan.config
        exhausted = (st.noise_pos >= cfg.noise_chunk) & active
        if exhausted.any():
            size = cfg.noise_chunk * cfg.n_substeps * 2
            shape = (cfg.noise_chunk, cfg.n_substeps, 2)
            for i in np.flatnonzero(exhausted):
                st.noise[i] = st.rngs[i].standard_normal(size).reshape(shape)
            st.noise_pos[exhausted] = 0
        noise = st.noise[self._ar, np.minimum(st.noise_pos, cfg.noise_chunk - 1)]
        st.noise_pos += 1
        return noise

    def _update_targets(self, idx: np.ndarray | None, at_reset: bool = False) -> None:
        """Recompute (r, phi) for ``idx`` (all if None) and hand over inside the ball;
        at a reset the last target is never marked reached (the first step does that)."""
        st = self._state
        delta = st.plan.config.delta
        sel = self._ar if idx is None else idx
        if idx is None:
            r, phi = relative_coordinates(st.x, st.y, st.theta, st.tx, st.ty)
        else:
            r, phi = relative_coordinates(
                st.x[sel], st.y[sel], st.theta[sel], st.tx[sel], st.ty[sel]
            )
        inside = r <= delta
        if inside.any():
            st.r[sel], st.phi[sel] = r, phi
            todo = sel[inside]
            while todo.size:
                last = st.k[todo] == st.n_wp[todo] - 1
                if not at_reset:
                    st.reason[todo[last]] = _REACHED
                adv = todo[~last]
                st.k[adv] += 1
                st.tx[adv] = st.wp[adv, st.k[adv], 0]
                st.ty[adv] = st.wp[adv, st.k[adv], 1]
                r2, p2 = relative_coordinates(
                    st.x[adv], st.y[adv], st.theta[adv], st.tx[adv], st.ty[adv]
                )
                st.r[adv], st.phi[adv] = r2, p2
                todo = adv[r2 <= delta]
        elif idx is None:
            st.r, st.phi = r, phi
        else:
            st.r[sel], st.phi[sel] = r, phi

    def _obs(self) -> np.ndarray:
        st = self._state
        cfg = st.plan.config
        r = np.minimum(st.r, 2.0 * cfg.r_max)
        if cfg.obs_mode == "paper":
            return np.stack((r, st.phi), axis=1).astype(np.float32)
        has = st.k + 1 < st.n_wp
        k_next = np.minimum(st.k + 1, st.n_wp - 1)
        to_next = (st.wp[self._ar, k_next, 0] - st.x, st.wp[self._ar, k_next, 1] - st.y)
        reached = common.targets_reached(st.reason == _REACHED, st.k, st.n_wp)
        features = common.extended_features(
            st.theta, (st.cx, st.cy), to_next, has.astype(np.float64),
            (reached, st.n_wp - 1), (st.steps, st.max_steps),
            v=cfg.v, v_r=cfg.v_r, xp=NUMPY,
        )  # fmt: skip
        obs = np.stack((r, st.phi, np.cos(st.phi), np.sin(st.phi), *features), axis=1).astype(
            np.float32
        )
        if cfg.obs_mode == "patch":
            patch = common.patch_features(
                None if st.plan.bank is None else self._patch_current,
                st.x[:, None], st.y[:, None], st.theta[:, None],
                common.patch_offsets(cfg), v=cfg.v, xp=NUMPY,
            )  # fmt: skip
            obs = np.concatenate((obs, patch.astype(np.float32)), axis=1)
        return np.clip(obs, self._obs_low, self._obs_high)

    def _patch_current(self, px: np.ndarray, py: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The current at ``(num_envs, m)`` points, row ``i`` in sub-environment ``i``'s field."""
        st = self._state
        assert st.plan.bank is not None  # only called with currents
        m = px.shape[1]
        cx, cy = st.plan.bank.velocity(
            np.repeat(st.p_index, m), np.repeat(st.p_sx, m), np.repeat(st.p_sy, m),
            np.repeat(st.p_sym, m), px.ravel(), py.ravel(), check=False,
        )  # fmt: skip
        return cx.reshape(px.shape), cy.reshape(px.shape)

    def _info(
        self, r_time: np.ndarray, r_control: np.ndarray, r_boundary: np.ndarray, r_fail: np.ndarray
    ) -> dict[str, Any]:
        st = self._state
        reached = common.targets_reached(st.reason == _REACHED, st.k, st.n_wp)
        info: dict[str, Any] = {
            **common.step_info(
                st.k.copy(), reached, st.theta.copy(), st.steps * st.plan.config.dt,
                r_time, r_control, r_boundary, r_fail, _REASON_NAMES[st.reason],
            ),
            "x": st.x.copy(),
            "y": st.y.copy(),
        }  # fmt: skip
        for key in list(info):
            info["_" + key] = self._all_true
        return info

    @property
    def waypoints(self) -> list[np.ndarray]:
        """Each sub-environment's current mission."""
        return [self._state.wp[i, : self._state.n_wp[i]].copy() for i in range(self.num_envs)]

    @property
    def current_placements(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """Per sub-environment ``(field index, shift_x, shift_y, symmetry)``."""
        st = self._state
        if st.plan.bank is None:
            return None
        return st.p_index, st.p_sx, st.p_sy, st.p_sym

    @property
    def episode_config(self) -> AUVConfig:
        """The config of the running episodes (``config`` with any reset overrides)."""
        return self._state.plan.config

    @property
    def current_bank(self) -> CurrentBank | None:
        """The shared :class:`auv_gym.currents.CurrentBank` (``None`` without currents)."""
        return self._state.plan.bank

    # -- privileged access (oracle agents; not part of the observation) -------------------
    def world_state(self) -> common.WorldState:
        """Every sub-environment's world-frame state: ``x``, ``y``, ``heading`` and
        ``target`` (int, the current target waypoint's index), each ``(num_envs,)``."""
        st = self._state
        return common.WorldState(st.x.copy(), st.y.copy(), st.theta.copy(), st.k.copy())

    def _check_sub_env(self, i: Any) -> int:
        return check_int("i", i, 0, self.num_envs - 1)

    def current_function(self, i: int) -> common.CurrentFunction | None:
        """Sub-environment ``i``'s current ``f(x, y) -> (c_x, c_y)`` (``None`` without one),
        as :meth:`AUVWaypointEnv.current_function <auv_gym.envs.waypoint.AUVWaypointEnv.current_function>`."""
        i = self._check_sub_env(i)
        st = self._state
        if st.plan.bank is None:
            return None
        placement = (int(st.p_index[i]), float(st.p_sx[i]), float(st.p_sy[i]), int(st.p_sym[i]))
        return common.placement_function(st.plan.bank, placement)

    def mission_waypoints(self, i: int) -> np.ndarray:
        """Sub-environment ``i``'s current mission, ``(n, 2)`` (a copy)."""
        i = self._check_sub_env(i)
        return self._state.wp[i, : self._state.n_wp[i]].copy()
