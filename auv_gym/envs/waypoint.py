"""``AUVWaypoint-v0``: hit a sequence of waypoints under uncertain ocean currents."""

from __future__ import annotations

import math
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from auv_gym.config import AUVConfig
from auv_gym.currents import CurrentBank
from auv_gym.dynamics import SCALAR, euler_maruyama_step, relative_coordinates, wrap_angle
from auv_gym.envs import common
from auv_gym.envs.common import REASON_LOST, REASON_REACHED, REASON_TIME
from auv_gym.envs.options import single_action
from auv_gym.envs.rendering import MissionRenderer
from auv_gym.envs.reset_plan import ConfigPlan, plan_single_reset
from auv_gym.envs.state import Episode


class AUVWaypointEnv(gym.Env[np.ndarray, np.ndarray]):
    r"""
    ## Description

    A Dubins-like autonomous underwater vehicle moves at constant speed ``v`` and turns at
    a rate ``u / rho_min``, ``|u| <= 1``, while white noise of intensity ``sigma`` and,
    optionally, a spatially correlated Gaussian-process current push it around
    (Anderson et al., ASME DSCC 2012, eq. 3–5 and Results; ``docs/MODEL.md`` §2–3). It
    must hit the waypoints ``p_2, ..., p_N`` of a mission in order: reaching the ball of
    radius ``delta`` around the current target hands over to the next one (eq. 10–11 are
    then measured to the new target). The paper's feedback is a function of the distance
    ``r`` and the viewing angle ``phi`` to the current target only.

    World dynamics per control step ``dt`` (Euler–Maruyama, ``n_substeps`` substeps, the
    action held): ``x += (v cos(theta) + c_x(x, y)) h + sigma sqrt(h) N(0, 1)``, likewise
    ``y``; ``theta += (u / rho_min) h``. The physics is
    :func:`auv_gym.dynamics.euler_maruyama_step`, shared with the vector environment.

    ## Action Space

    ``Box(-1, 1, (1,), float32)``: the turning control ``u``. Any array-like holding
    exactly one real number is accepted (NumPy scalars too); values outside ``[-1, 1]``
    are clipped. A non-finite value, a string, a bool, ``None`` or a complex number raises
    ``ValueError`` naming ``action``.

    ## Observation Space

    ``obs_mode="paper"`` (default): ``Box((2,), float32)``

    | index | observation | min | max | unit |
    |-------|-------------|-----|-----|------|
    | 0 | ``r``, distance to the current target | 0 | 2 r_max | map units |
    | 1 | ``phi``, target bearing minus heading, wrapped | -pi | pi | rad |

    ``obs_mode="extended"``: ``Box((11,), float32)``, the above followed by

    | index | observation | range |
    |-------|-------------|-------|
    | 2, 3 | ``cos phi``, ``sin phi`` | [-1, 1] |
    | 4, 5 | local current (forward, left) in the vehicle frame, in units of ``v`` | [-10, 10] |
    | 6, 7 | vector to the waypoint after the target, vehicle frame, in units of ``v_r`` (0 if none) | |
    | 8 | 1 if a waypoint follows the target, else 0 | {0, 1} |
    | 9 | fraction of the mission's targets already reached | [0, 1] |
    | 10 | elapsed time / time limit | [0, 1] |

    ``obs_mode="patch"``: ``Box((11 + 2 k^2,), float32)``, the extended vector followed by
    the local currents at a ``k x k`` grid around the vehicle (``k = patch_size``, spacing
    ``s = patch_spacing``), in the vehicle frame: entries ``11 + 2 m`` and ``12 + 2 m``
    are the (forward, left) current in units of ``v``, each in ``[-10, 10]``, at grid point
    ``m = i k + j``, offset ``((i - (k-1)/2) s, (j - (k-1)/2) s)`` along the heading and
    the left axis (:func:`~auv_gym.envs.common.patch_features`; 0 without currents).

    ``r`` is clipped to ``2 r_max`` (the episode ends at ``r_max`` anyway).

    ## Rewards

    ``-(1 + epsilon u^2) dt`` per step, so the return is minus the paper's cost (eq. 9)
    summed over the legs; leaving ``r_max`` adds ``-boundary_penalty`` (eq. 23: 100). The
    terms are in ``info["reward_time"]``, ``info["reward_control"]`` and
    ``info["reward_boundary"]``. The hitting time is resolved to the step: the step that
    enters the target ball is charged in full. With ``failure_charge=True`` (training only;
    default off) the last step of a failed episode (lost or time limit) adds
    ``info["reward_failure"]`` so that the return is ``-failure_cost`` (MODEL.md §4), else 0.

    ## Starting State

    At ``p_1`` (the mission's first point) heading ``options["heading"]`` or, by default,
    uniform in ``[-pi, pi)``. Without a mission (at ``make`` or in ``reset`` options) each
    episode draws a random feasible one from the origin: ``random_mission_waypoints`` points,
    steps ``U[random_mission_min_step, v_r)`` in uniform directions.

    ## Episode End

    - Termination: the last waypoint's ``delta``-ball is reached (``info["reason"] ==
      "reached"``).
    - Termination: ``r >= r_max`` (``"lost"``), with the boundary penalty.
    - Truncation: elapsed time reaches ``max_time`` (default ``time_per_leg`` x legs),
      ``"time_limit"``.

    ## Arguments

    ```python
    >>> import gymnasium as gym, auv_gym
    >>> env = gym.make("AUVWaypoint-v0", current_model="gradient", sigma=0.05)
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape
    (2,)

    ```

    Every :class:`auv_gym.AUVConfig` field is a keyword (or pass ``config=AUVConfig(...)``),
    plus ``mission`` (an ``(n, 2)`` array-like or an object with ``.waypoints``) and
    ``render_mode`` (``"rgb_array"`` or ``"human"``). ``reset(options=...)`` takes
    ``"mission"`` and ``"heading"`` (for that episode only) and ``"config"`` (a dict of
    AUVConfig overrides of the make-time config; it stays in force for later resets that
    pass no ``"config"``, and ``"config": {}`` restores the make-time config; ``obs_mode``
    and ``patch_size`` are make-only) and ``"current_placement"`` (``(field, shift_x,
    shift_y, symmetry)``, for that episode; needs currents; the placement is still drawn,
    so the noise stays the seed's). Every option, the seed (an integer >= 0) and the config are checked
    before anything changes: a reset that raises ``ValueError`` leaves the env as it was.
    Mission coordinates must lie in ``[-1e4, 1e4]`` (:data:`auv_gym.config.MAX_COORDINATE`).

    ## Privileged access

    For oracle agents that know the world (not part of the observation):
    :meth:`world_state` (``x``, ``y``, ``heading``, target index, as
    :class:`~auv_gym.envs.common.WorldState`), :meth:`current_function` (the episode's true
    current as ``f(x, y) -> (c_x, c_y)``), :attr:`waypoints`, :attr:`target_index`,
    :attr:`elapsed_time`.

    ## Randomness

    All draws come from the env's generator, in a fixed order per episode: the random
    mission (always drawn, even when one is given), the heading (always drawn), the current
    placement (field, shift, symmetry; drawn even without currents, so that runs with and
    without currents share their noise), then the noise in chunks of ``noise_chunk`` steps.
    The noise an episode sees therefore depends only on the seed and the episode's place in
    the sequence, never on the actions; the vector environment draws the same way, so its
    sub-environment seeded with ``s`` reproduces this env seeded with ``s``.

    ## Vectorized environment

    ``gym.make_vec("AUVWaypoint-v0", num_envs=N, vectorization_mode="vector_entry_point")``
    gives :class:`auv_gym.envs.vector.AUVWaypointVectorEnv` (NEXT_STEP autoreset).

    ## Version History

    - v0: initial release.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 30}

    def __init__(
        self,
        config: AUVConfig | None = None,
        mission: Any = None,
        render_mode: str | None = None,
        **kwargs: Any,
    ) -> None:
        self.config = common.config_from_kwargs(config, kwargs)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']} or None; "
                f"got {render_mode!r}"
            )
        self.render_mode = render_mode
        self._mission = None if mission is None else common.coerce_mission(mission, self.config)
        self.observation_space = space = common.observation_space(self.config)
        self._obs_low, self._obs_high = space.low, space.high
        self.action_space = common.action_space()
        self._renderer: MissionRenderer | None = None
        self._state = Episode(ConfigPlan.make(self.config, self._mission))

    # -- reset ----------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        plan, seed, mission, heading, fixed = plan_single_reset(
            self.config, self._mission, self._state.plan, seed=seed, options=options
        )
        # Everything is checked: from here on nothing raises, so a failed reset changed nothing.
        super().reset(seed=seed)
        wp, heading, placement = common.draw_episode_start(
            self.np_random,
            plan.config,
            plan.default_mission if mission is None else mission,
            heading,
            plan.bank,
        )
        s = self._state = Episode(plan, waypoints=wp, targets=[(float(a), float(b)) for a, b in wp])
        if placement is not None:  # drawn first, so the noise stays the seed's
            idx, sx, sy, sym = placement if fixed is None else fixed
            s.placement = (int(idx), float(sx), float(sy), int(sym))
        s.x, s.y = s.targets[0]
        s.theta = wrap_angle(heading)
        s.cx, s.cy = self._current(s.x, s.y)
        s.max_steps = common.max_steps(plan.config, len(wp))
        s.done = False
        s.trajectory.append((s.x, s.y))
        # Hand over at reset too, but never end an episode there: a mission whose every
        # target lies within delta of the start terminates on its first step.
        self._update_target(at_reset=True)
        if self.render_mode == "human":
            self.render()
        return self._obs(), self._info(0.0, 0.0, 0.0, 0.0)

    # -- step -----------------------------------------------------------------------------
    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        s = self._state
        if s.done:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        u = single_action(action)
        cfg, has_current = s.plan.config, s.plan.bank is not None
        h = cfg.substep_dt
        x, y, th = s.x, s.y, s.theta
        for _ in range(cfg.n_substeps):
            if s.noise_pos >= len(s.noise):
                self._refill_noise()
            nx = s.noise[s.noise_pos]
            ny = s.noise[s.noise_pos + 1]
            s.noise_pos += 2
            x, y, th = euler_maruyama_step(
                x, y, th, u, s.cx, s.cy, nx, ny,
                v=cfg.v, sigma=cfg.sigma, rho_min=cfg.rho_min, dt=h, xp=SCALAR,
            )  # fmt: skip
            if has_current:  # without currents c stays (0, 0)
                s.cx, s.cy = self._current(x, y)
        s.x, s.y, s.theta = x, y, wrap_angle(th)
        s.steps += 1
        s.trajectory.append((x, y))

        self._update_target()
        terminated = s.reason == REASON_REACHED
        lost = not terminated and s.r >= cfg.r_max
        if lost:
            terminated = True
            s.reason = REASON_LOST
        truncated = not terminated and s.steps >= s.max_steps
        if truncated:
            s.reason = REASON_TIME
        s.done = terminated or truncated
        if self.render_mode == "human":
            self.render()
        r_time, r_control, r_boundary = common.step_reward(u, lost, cfg)
        base = r_time + r_control + r_boundary
        r_fail = common.failure_reward(cfg, lost or truncated, s.paid, base, len(s.targets))
        reward = base + r_fail
        s.paid += reward
        info = self._info(r_time, r_control, r_boundary, r_fail)
        return self._obs(), reward, terminated, truncated, info

    # -- helpers --------------------------------------------------------------------------
    def _current(self, x: float, y: float) -> tuple[float, float]:
        s = self._state
        bank = s.plan.bank
        if bank is None:
            return 0.0, 0.0
        i, sx, sy, sym = s.placement
        return bank.velocity_scalar(i, sx, sy, sym, x, y)

    def _refill_noise(self) -> None:
        s = self._state
        size = s.plan.config.noise_chunk * s.plan.config.n_substeps * 2
        s.noise = self.np_random.standard_normal(size).tolist()
        s.noise_pos = 0

    def _update_target(self, at_reset: bool = False) -> None:
        """Recompute (r, phi); hand over while inside the target ball (MODEL.md §2)."""
        s = self._state
        last = len(s.targets) - 1
        delta = s.plan.config.delta
        while True:
            tx, ty = s.targets[s.k]
            r, phi = relative_coordinates(s.x, s.y, s.theta, tx, ty, xp=SCALAR)
            if r > delta:
                break
            if s.k == last:
                if not at_reset:
                    s.reason = REASON_REACHED
                break
            s.k += 1
        s.r, s.phi = r, phi

    def _obs(self) -> np.ndarray:
        s = self._state
        cfg = s.plan.config
        r = min(s.r, 2.0 * cfg.r_max)
        if cfg.obs_mode == "paper":
            return np.array((r, s.phi), dtype=np.float32)
        n = len(s.targets)
        if s.k + 1 < n:
            nxw, nyw = s.targets[s.k + 1]
            to_next, has = (nxw - s.x, nyw - s.y), 1.0
        else:
            to_next, has = (0.0, 0.0), 0.0
        reached = common.targets_reached(s.reason == REASON_REACHED, s.k, n)
        features = common.extended_features(
            s.theta, (s.cx, s.cy), to_next, has, (reached, n - 1),
            (s.steps, s.max_steps), v=cfg.v, v_r=cfg.v_r, xp=SCALAR,
        )  # fmt: skip
        obs = np.array((r, s.phi, math.cos(s.phi), math.sin(s.phi), *features), dtype=np.float32)
        if cfg.obs_mode == "patch":
            patch = common.patch_features(self.current_function(), s.x, s.y, s.theta,
                                          common.patch_offsets(cfg), v=cfg.v, xp=SCALAR)  # fmt: skip
            obs = np.concatenate((obs, patch.astype(np.float32)))
        return np.clip(obs, self._obs_low, self._obs_high)

    def _info(
        self, r_time: float, r_control: float, r_boundary: float, r_fail: float
    ) -> dict[str, Any]:
        s = self._state
        reached = common.targets_reached(s.reason == REASON_REACHED, s.k, len(s.targets))
        info = common.step_info(
            s.k, reached, s.theta, s.time, r_time, r_control, r_boundary, r_fail, s.reason
        )
        return {**info, "position": (s.x, s.y)}

    @property
    def trajectory(self) -> list[tuple[float, float]]:
        """The positions of the running episode, the start first (empty before a reset)."""
        return self._state.trajectory

    @property
    def waypoints(self) -> np.ndarray:
        """The current episode's mission, ``(n, 2)``."""
        return self._state.waypoints

    @property
    def episode_config(self) -> AUVConfig:
        """The config of the running episode (``config`` with any reset overrides)."""
        return self._state.plan.config

    @property
    def current_placement(self) -> tuple[int, float, float, int] | None:
        """``(field index, shift_x, shift_y, symmetry)`` of this episode's current."""
        return None if self._state.plan.bank is None else self._state.placement

    @property
    def current_bank(self) -> CurrentBank | None:
        """The shared :class:`auv_gym.currents.CurrentBank` (``None`` without currents)."""
        return self._state.plan.bank

    @property
    def elapsed_time(self) -> float:
        """Time since the episode started, ``steps * dt``."""
        return self._state.time

    @property
    def target_index(self) -> int:
        """Index of the current target waypoint into :attr:`waypoints` (``1 .. n - 1``)."""
        return self._state.k

    # -- privileged access (oracle agents; not part of the observation) -------------------
    def world_state(self) -> common.WorldState:
        """The vehicle's world-frame state: ``x``, ``y``, ``heading`` as 0-d float arrays
        and ``target`` (int), the index of the current target waypoint."""
        s = self._state
        return common.WorldState(np.array(s.x), np.array(s.y), np.array(s.theta), s.k)

    def current_function(self) -> common.CurrentFunction | None:
        """The running episode's current as ``f(x, y) -> (c_x, c_y)``, or ``None`` without one.

        ``x``, ``y`` are arrays (or scalars) of one shape; the result has that shape, in map
        units per time: exactly the field the dynamics add to the drift
        (:meth:`auv_gym.currents.CurrentBank.placement_velocity` with this episode's
        placement). The function keeps the placement of the episode running when it was
        made; call again after a reset.
        """
        s = self._state
        if s.plan.bank is None:
            return None
        return common.placement_function(s.plan.bank, s.placement)

    # -- rendering ------------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        """A frame (``"rgb_array"``), a window (``"human"``) or, without a render mode, a
        warning and ``None``; before the first ``reset()`` a ``RuntimeError``."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode to make")
            return None
        if not self.trajectory:
            raise RuntimeError("render() called before reset(); call reset() first")
        if self._renderer is None:
            self._renderer = MissionRenderer(human=self.render_mode == "human")
        return self._renderer.draw(self)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
