"""Frozen, validated parameter sets.

Every parameter of ``shared/MODEL.md`` is a named field here, with its unit and its source
(``paper``: stated in Anderson et al. 2012; ``default``: chosen here where the paper is
silent). Map units are degrees of lon/lat (the paper's), time units are the paper's.

Variants are made with :func:`dataclasses.replace` (or :meth:`AUVConfig.replace`), which
re-runs the validation.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Literal

CurrentModel = Literal["none", "gradient", "stream"]
StrengthUnits = Literal["vehicle_speed", "absolute"]
ObsMode = Literal["paper", "extended"]

#: The model's physical parameters, shared by :class:`AUVConfig` and
#: :class:`auv_gym.hjb.HJBConfig`: paper values (Results) and MODEL.md §2 defaults.
PAPER_V = 0.15
PAPER_SIGMA = 0.05
PAPER_EPSILON = 0.1
PAPER_RHO_MIN = 0.15
DEFAULT_DELTA = 0.1
DEFAULT_R_MAX = 3.5
BOUNDARY_PENALTY = 100.0  # eq. 23

CURRENT_MODELS: tuple[str, ...] = ("none", "gradient", "stream")
STRENGTH_UNITS: tuple[str, ...] = ("vehicle_speed", "absolute")
OBS_MODES: tuple[str, ...] = ("paper", "extended")


def _check_range(
    name: str,
    value: float,
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
) -> None:
    """Raise ``ValueError`` naming ``name`` unless ``value`` is finite and in range."""
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if ok and lo is not None:
        ok = value > lo if lo_open else value >= lo
    if ok and hi is not None:
        ok = value < hi if hi_open else value <= hi
    if not ok:
        left = "-inf" if lo is None else f"{lo}"
        right = "inf" if hi is None else f"{hi}"
        lb = "(" if (lo_open or lo is None) else "["
        rb = ")" if (hi_open or hi is None) else "]"
        raise ValueError(
            f"{name} must be a finite number in {lb}{left}, {right}{rb}; got {value!r}"
        )


def _check_int(name: str, value: int, lo: int, hi: int | None = None) -> None:
    if (
        not isinstance(value, int)
        or isinstance(value, bool)
        or value < lo
        or (hi is not None and value > hi)
    ):
        rng = f"[{lo}, {hi}]" if hi is not None else f">= {lo}"
        raise ValueError(f"{name} must be an integer {rng}; got {value!r}")


def _check_choice(name: str, value: str, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ValueError(f"{name} must be one of {choices}; got {value!r}")


@dataclass(frozen=True)
class AUVConfig:
    """Parameters of ``AUVWaypoint-v0`` (MODEL.md §2–3).

    Vehicle and cost (paper values unless noted):

    - ``v`` -- vehicle speed through water, map units / time (paper: 0.15).
    - ``sigma`` -- white-noise intensity of eq. 3–4, map units / sqrt(time) (paper: 0.05;
      Fig. 6c uses 0.25).
    - ``epsilon`` -- quadratic control penalty of eq. 9 (paper: 0.1).
    - ``rho_min`` -- minimum turning radius; max turning rate is ``1/rho_min`` rad/time
      (paper: 0.15).
    - ``delta`` -- radius of the target ball around each waypoint (default 0.1; the paper
      is silent, its Fig. 4 starts at r = delta ~ 0.1).
    - ``r_max`` -- distance at which the vehicle counts as lost; absorbing with
      ``boundary_penalty`` as in eq. 23 (default 3.5 > V_R = 2).
    - ``boundary_penalty`` -- cost charged when r reaches ``r_max`` (eq. 23: 100).

    Time stepping (chosen defaults):

    - ``dt`` -- control step: the action is held for ``dt``. Default 0.02 (heading change
      per step ``dt/rho_min`` = 0.13 rad). The max turning rate is 6.7 rad/time and the
      tabulated HJB feedback switches from -1 to +1 across about one grid cell in phi, so a
      coarse step chatters. Measured (``scripts/bench_dt.py --episodes 16000``, README;
      SE 0.08 %): the HJB feedback's mean cost exceeds the continuous-time value V by
      0.5-1.0 % at dt = 0.05 (chattering from phi0 = pi), 0.35-0.5 % at 0.02, 0.3 % at 0.01,
      0.2 % at 0.005 and 0.1 % at 0.0025 -- roughly linear in dt below 0.02, where the
      hold and the step-resolved hit time, not chatter, make the gap. 0.02 is the coarsest
      step without chatter, and keeps a 2-unit leg at ~670 steps, a horizon a learning
      agent can handle; use ``dt=0.005`` for a 0.2 % match at 4x the steps.
    - ``n_substeps`` -- Euler–Maruyama substeps per control step (``dt / n_substeps`` each).

    Currents (MODEL.md §3):

    - ``current_model`` -- ``"none"``, ``"gradient"`` (the paper's: current = grad Phi of a
      GP scalar field) or ``"stream"`` (divergence-free: current = (dPsi/dy, -dPsi/dx)).
    - ``current_strength`` and ``current_strength_units`` -- RMS current speed, either as a
      fraction of ``v`` (``"vehicle_speed"``, default 0.4) or in map units / time
      (``"absolute"``). The literal reading of the paper's amplitude sigma*sqrt(2/pi)
      gives an RMS speed of about 2.8, nearly 20x the vehicle speed, contradicted by its
      Fig. 6 (the vehicle stays on track). At 0.4 v the current's speed (Rayleigh
      distributed) exceeds the vehicle speed at only exp(-1/0.16) ~ 0.2 % of points.
    - ``current_length_scale`` -- SE kernel length scale l, Cov = A exp(-|d|^2 / (2 l^2));
      the paper's exp(-50 |d|^2) is l = 0.1.
    - ``current_grid_size``, ``current_grid_spacing`` -- each sampled field lives on a
      periodic ``size x size`` grid of this spacing (default 512 x 0.025 = 12.8 map units,
      covering the paper's 5 x 6 degree area with margin).
    - ``current_bank_size``, ``current_bank_seed`` -- number of fields sampled once and
      shared by all episodes and sub-environments; each episode draws a field, a random
      shift and one of the 8 grid symmetries from its own seed (see ``auv_gym.currents``).

    Episodes:

    - ``max_time`` -- mission time limit (truncation); ``None`` means
      ``time_per_leg * (number of legs)``.
    - ``time_per_leg`` -- default 60 time units (a 2-unit leg takes about 14).
    - ``obs_mode`` -- ``"paper"`` (r, phi) or ``"extended"`` (see the env docstring).
    - ``random_mission_waypoints``, ``random_mission_min_step``, ``v_r`` -- missions drawn
      when none is given: that many waypoints (start included), consecutive steps uniform
      in ``[min_step, v_r)`` with uniformly random directions (V_R = 2, paper).
    - ``noise_chunk`` -- steps of noise drawn at once from an episode's generator.
    """

    v: float = PAPER_V
    sigma: float = PAPER_SIGMA
    epsilon: float = PAPER_EPSILON
    rho_min: float = PAPER_RHO_MIN
    delta: float = DEFAULT_DELTA
    r_max: float = DEFAULT_R_MAX
    boundary_penalty: float = BOUNDARY_PENALTY
    dt: float = 0.02
    n_substeps: int = 1
    current_model: CurrentModel = "none"
    current_strength: float = 0.4
    current_strength_units: StrengthUnits = "vehicle_speed"
    current_length_scale: float = 0.1
    current_grid_size: int = 512
    current_grid_spacing: float = 0.025
    current_bank_size: int = 16
    current_bank_seed: int = 0
    max_time: float | None = None
    time_per_leg: float = 60.0
    obs_mode: ObsMode = "paper"
    random_mission_waypoints: int = 5
    random_mission_min_step: float = 0.3
    v_r: float = 2.0
    noise_chunk: int = 256

    def __post_init__(self) -> None:
        _check_range("v", self.v, 0.0, None, lo_open=True)
        _check_range("sigma", self.sigma, 0.0, None)
        _check_range("epsilon", self.epsilon, 0.0, None)
        _check_range("rho_min", self.rho_min, 0.0, None, lo_open=True)
        _check_range("delta", self.delta, 0.0, None, lo_open=True)
        _check_range("r_max", self.r_max, self.delta, None, lo_open=True)
        _check_range("boundary_penalty", self.boundary_penalty, 0.0, None)
        _check_range("dt", self.dt, 0.0, 10.0, lo_open=True)
        _check_int("n_substeps", self.n_substeps, 1, 10_000)
        _check_choice("current_model", self.current_model, CURRENT_MODELS)
        _check_range("current_strength", self.current_strength, 0.0, None)
        _check_choice("current_strength_units", self.current_strength_units, STRENGTH_UNITS)
        _check_range("current_length_scale", self.current_length_scale, 0.0, None, lo_open=True)
        _check_int("current_grid_size", self.current_grid_size, 8, 8192)
        if self.current_grid_size % 2:
            raise ValueError(
                f"current_grid_size must be an even integer in [8, 8192]; "
                f"got {self.current_grid_size!r}"
            )
        _check_range("current_grid_spacing", self.current_grid_spacing, 0.0, None, lo_open=True)
        _check_int("current_bank_size", self.current_bank_size, 1, 4096)
        _check_int("current_bank_seed", self.current_bank_seed, 0)
        if self.max_time is not None:
            _check_range("max_time", self.max_time, 0.0, None, lo_open=True)
        _check_range("time_per_leg", self.time_per_leg, 0.0, None, lo_open=True)
        _check_choice("obs_mode", self.obs_mode, OBS_MODES)
        _check_int("random_mission_waypoints", self.random_mission_waypoints, 2, 10_000)
        _check_range("v_r", self.v_r, 0.0, None, lo_open=True)
        _check_range(
            "random_mission_min_step",
            self.random_mission_min_step,
            0.0,
            min(self.v_r, self.r_max - self.delta),
            hi_open=True,
        )
        _check_int("noise_chunk", self.noise_chunk, 1, 1_000_000)

    # -- derived values -------------------------------------------------------------------
    @property
    def max_turn_rate(self) -> float:
        """Maximum turning rate ``1/rho_min`` in rad per time unit."""
        return 1.0 / self.rho_min

    @property
    def substep_dt(self) -> float:
        """Euler–Maruyama step ``dt / n_substeps``."""
        return self.dt / self.n_substeps

    @property
    def current_rms_speed(self) -> float:
        """RMS current speed sqrt(E|c|^2) in map units / time (0 without currents)."""
        if self.current_model == "none":
            return 0.0
        if self.current_strength_units == "vehicle_speed":
            return self.current_strength * self.v
        return self.current_strength

    @property
    def current_amplitude(self) -> float:
        """GP variance ``A`` of Phi giving :attr:`current_rms_speed`.

        For Cov = A exp(-|d|^2/(2 l^2)) each gradient component has variance A / l^2, so
        E|grad Phi|^2 = 2 A / l^2 and A = (rms * l)^2 / 2 (the same for a stream function).
        """
        return 0.5 * (self.current_rms_speed * self.current_length_scale) ** 2

    def mission_time_limit(self, n_waypoints: int) -> float:
        """Truncation time for a mission with ``n_waypoints`` points (start included)."""
        if self.max_time is not None:
            return self.max_time
        return self.time_per_leg * max(n_waypoints - 1, 1)

    def replace(self, **changes: Any) -> AUVConfig:
        """A validated copy with ``changes`` applied (unknown names raise ``ValueError``)."""
        return replace_config(self, changes)


def replace_config(config: Any, changes: dict[str, Any]) -> Any:
    """``dataclasses.replace`` that names unknown fields in a ``ValueError``."""
    names = {f.name for f in dataclasses.fields(config)}
    unknown = sorted(set(changes) - names)
    if unknown:
        raise ValueError(
            f"unknown {type(config).__name__} field(s) {unknown}; allowed: {sorted(names)}"
        )
    return dataclasses.replace(config, **changes)
