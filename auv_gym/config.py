"""Frozen, validated parameter sets.

Every parameter of ``docs/MODEL.md`` is a named field here, with its unit and its source
(``paper``: stated in Anderson et al. 2012; ``default``: chosen here where the paper is
silent). Map units are degrees of lon/lat (the paper's), time units are the paper's.

Variants are made with :func:`dataclasses.replace` (or :meth:`AUVConfig.replace`), which
re-runs the validation.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

from auv_gym.validation import check_bool, check_choice, check_int, check_memory, check_range

CurrentModel = Literal["none", "gradient", "stream"]
StrengthUnits = Literal["vehicle_speed", "absolute"]
ObsMode = Literal["paper", "extended", "patch"]

#: The model's physical parameters (:class:`Physics`): paper values (Results) and
#: MODEL.md §2 defaults.
PAPER_V = 0.15
PAPER_SIGMA = 0.05
PAPER_EPSILON = 0.1
PAPER_RHO_MIN = 0.15
DEFAULT_DELTA = 0.1
DEFAULT_R_MAX = 3.5
BOUNDARY_PENALTY = 100.0  # eq. 23

CURRENT_MODELS: tuple[str, ...] = ("none", "gradient", "stream")
STRENGTH_UNITS: tuple[str, ...] = ("vehicle_speed", "absolute")
OBS_MODES: tuple[str, ...] = ("paper", "extended", "patch")


#: Memory sampling the current bank may take at its peak: its ``B (n + 1)^2`` complex64
#: node currents (8 bytes each) plus the sampling buffers of one pair, 64 bytes per node
#: (:func:`bank_peak_bytes`): 4 GiB. The default bank (16 fields,
#: 512 x 512) takes 34 MB, 51 MB at its peak.
MAX_BANK_BYTES = 4 * 2**30

#: Bytes building a bank holds per grid node beyond the bank itself: the float64
#: spectrum, one pair's complex weights and its two gradient FFTs, one float64 part.
SAMPLING_BYTES_PER_NODE = 64


def bank_peak_bytes(n: int, size: int) -> int:
    """Peak memory of sampling a bank of ``size`` fields on an ``n x n`` grid, bytes: its
    ``size (n + 1)^2`` complex64 nodes plus :data:`SAMPLING_BYTES_PER_NODE` per node
    (measured with ``tracemalloc`` in ``tests/test_currents_strength.py``)."""
    return 8 * size * (n + 1) ** 2 + SAMPLING_BYTES_PER_NODE * n * n


#: Largest ``noise_chunk * n_substeps``: each (sub-)environment holds that many pairs of
#: float64 normals, 16 MiB at the limit.
MAX_NOISE_DRAWS = 2**20

#: Largest ``|coordinate|`` of a mission waypoint and largest ``r_max``, ``v_r``, map units.
#: At ``|x| <= 1e4`` the float64 spacing is at most ``1e4 * 2^-52 = 2.2e-12``, a million
#: times below the default step ``v dt = 3e-3`` (and the noise step ``sigma sqrt(dt) = 7e-3``):
#: positions keep about 9 significant digits of every step. Near ``1e15`` a step falls
#: below the spacing and the vehicle would stop moving. The paper's area is 5 x 6 degrees.
MAX_COORDINATE = 1e4


@dataclass(frozen=True)
class Physics:
    """The physical record of the model (eq. 3–5, 9, 23; MODEL.md §2), shared by the env's
    :class:`AUVConfig` and the solver's :class:`auv_gym.hjb.HJBConfig` (both extend it, so
    their constructors and ``to_dict`` keep these fields by name, first and in this order).

    - ``v`` -- vehicle speed through water, map units / time (paper: 0.15), [1e-6, 1e3].
    - ``sigma`` -- white-noise intensity of eq. 3–4, map units / sqrt(time) (paper: 0.05;
      Fig. 6c uses 0.25), [:attr:`SIGMA_MIN`, 1e3].
    - ``epsilon`` -- quadratic control penalty of eq. 9 (paper: 0.1), [0, 1e6].
    - ``rho_min`` -- minimum turning radius; max turning rate is ``1/rho_min`` rad/time
      (paper: 0.15), [1e-6, 1e6].
    - ``delta`` -- radius of the target ball around each waypoint (default 0.1; the paper
      is silent, its Fig. 4 starts at r = delta ~ 0.1), [1e-6, 1e3].
    - ``r_max`` -- distance at which the vehicle counts as lost, absorbing with
      ``boundary_penalty`` as in eq. 23 (default 3.5 > V_R = 2), (delta, 1e4].
    - ``boundary_penalty`` -- cost charged when r reaches ``r_max`` (eq. 23: 100), [0, 1e12].

    A ``ValueError`` names the field and its range otherwise; every real NumPy scalar is
    accepted and stored as a Python ``float``, a ``bool`` is refused.
    """

    #: Least ``sigma`` accepted: 0 for the env (a noiseless run is valid); the HJB chain
    #: needs diffusion (:class:`auv_gym.hjb.HJBConfig` sets 1e-6).
    SIGMA_MIN: ClassVar[float] = 0.0

    v: float = PAPER_V
    sigma: float = PAPER_SIGMA
    epsilon: float = PAPER_EPSILON
    rho_min: float = PAPER_RHO_MIN
    delta: float = DEFAULT_DELTA
    r_max: float = DEFAULT_R_MAX
    boundary_penalty: float = BOUNDARY_PENALTY

    def __post_init__(self) -> None:
        set_range(self, "v", 1e-6, 1e3)
        set_range(self, "sigma", self.SIGMA_MIN, 1e3)
        set_range(self, "epsilon", 0.0, 1e6)
        set_range(self, "rho_min", 1e-6, 1e6)
        set_range(self, "delta", 1e-6, 1e3)
        set_range(self, "r_max", self.delta, MAX_COORDINATE, lo_open=True, lo_label="delta")
        set_range(self, "boundary_penalty", 0.0, 1e12)

    def physics(self) -> Physics:
        """The physical record alone (e.g. to compare two configs' physics)."""
        return Physics(**{name: getattr(self, name) for name in PHYSICS_FIELDS})


#: The field names of :class:`Physics`, in order.
PHYSICS_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Physics))


@dataclass(frozen=True)
class AUVConfig(Physics):
    """Parameters of ``AUVWaypoint-v0`` (MODEL.md §2–3).

    Vehicle, noise, cost and the leg's geometry: the :class:`Physics` fields ``v``,
    ``sigma``, ``epsilon``, ``rho_min``, ``delta``, ``r_max``, ``boundary_penalty``.

    Time stepping (chosen defaults):

    - ``dt`` -- control step: the action is held for ``dt``. Default 0.02 (heading change
      per step ``dt/rho_min`` = 0.13 rad). The max turning rate is 6.7 rad/time and the
      tabulated HJB feedback switches from -1 to +1 across about one grid cell in phi, so a
      coarse step chatters. The gap between the HJB feedback's mean cost and the
      continuous-time value V shrinks roughly linearly in ``dt`` below 0.02, where the hold
      and the step-resolved hit time, not chatter, make it (the README gives the measured
      figures, ``scripts/bench_dt.py``). 0.02 is the coarsest step without chatter, and
      keeps a 2-unit leg at ~670 steps, a horizon a learning agent can handle; a smaller
      ``dt`` matches V more closely at proportionally more steps.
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
      the paper's exp(-50 |d|^2) is l = 0.1. The bank's grid must resolve it and the
      torus hold 8 of it: ``current_grid_spacing <= l / 2`` and ``current_grid_size *
      current_grid_spacing >= 8 l`` (default grid: l in [0.05, 1.6]; a narrower torus
      would lose RMS speed), checked when the bank is built.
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
    - ``obs_mode`` -- ``"paper"`` (r, phi), ``"extended"`` or ``"patch"`` (the extended
      vector plus a patch of local currents; see the env docstring).
    - ``patch_size``, ``patch_spacing`` -- the ``"patch"`` mode's egocentric grid: ``k x k``
      points (``k`` odd, so the vehicle sits on the centre point; default 5) spaced ``s``
      map units along the vehicle's forward and left axes (default 0.1, the default
      current length scale ``l``: neighbouring points then correlate at ``exp(-1/2) = 0.61``,
      neither redundant nor aliased, and the default patch reaches ``2 l`` ahead, behind and
      to each side, about a turning diameter). ``patch_size`` changes the observation
      space, so like ``obs_mode`` it is set at ``make`` time only.
    - ``random_mission_waypoints``, ``random_mission_min_step``, ``v_r`` -- missions drawn
      when none is given: that many waypoints (start included), consecutive steps uniform
      in ``[min_step, v_r)`` with uniformly random directions (V_R = 2, paper).
    - ``noise_chunk`` -- steps of noise drawn at once from an episode's generator.

    Training reward (opt-in; the default keeps the paper's reward):

    - ``failure_charge`` -- ``False`` (default) or ``True``: the last step of a failed
      episode (lost, or stopped by the time limit) is charged so that the episode's rewards
      sum to ``-failure_cost(n)`` (:meth:`failure_cost`), the benchmark's mission cost of a
      failure (docs/MODEL.md §4). Left out of :meth:`to_dict` while ``False``.

    Allowed ranges (a ``ValueError`` names the field otherwise; every real NumPy scalar is
    accepted and stored as a Python ``float`` / ``int``, a ``bool`` is refused). They are
    physical bounds far outside any useful setting, chosen so that no accepted config can
    overflow, lose a step below float precision or exhaust memory:

    | field | range | field | range |
    |-------|-------|-------|-------|
    | ``v`` | [1e-6, 1e3] | ``current_strength`` | [0, 1e3] |
    | ``sigma`` | [0, 1e3] | ``current_length_scale`` | [1e-6, 1e3] |
    | ``epsilon`` | [0, 1e6] | ``current_grid_size`` | even, [8, 8192] |
    | ``rho_min`` | [1e-6, 1e6] | ``current_grid_spacing`` | [1e-6, 1e3] |
    | ``delta`` | [1e-6, 1e3] | ``current_bank_size`` | [1, 4096] |
    | ``r_max`` | (delta, 1e4] | ``current_bank_seed`` | [0, 2^128] |
    | ``boundary_penalty`` | [0, 1e12] | ``max_time`` | None or (0, 1e7] |
    | ``dt`` | [1e-6, 10] | ``time_per_leg`` | (0, 1e6] |
    | ``n_substeps`` | [1, 10000] | ``random_mission_waypoints`` | [2, 10000] |
    | ``noise_chunk`` | [1, 1e6] | ``v_r`` | (0, 1e4] |
    | ``patch_size`` | odd, [1, 15] | ``patch_spacing`` | [1e-6, 1e3] |
    | ``failure_charge`` | bool | | |

    ``random_mission_min_step`` is in ``[0, min(v_r, r_max - delta))``. Memory is checked
    up front: the peak of sampling the bank, its ``current_bank_size (current_grid_size +
    1)^2`` complex64 nodes plus 64 bytes per node of one pair's sampling buffers, at most
    :data:`MAX_BANK_BYTES` (4 GiB; a 4096 grid holds at most 23 fields, an 8192 grid
    none), ``noise_chunk * n_substeps`` at most
    :data:`MAX_NOISE_DRAWS`. Mission coordinates are bounded by :data:`MAX_COORDINATE`.
    """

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
    patch_size: int = 5
    patch_spacing: float = 0.1
    failure_charge: bool = False

    #: Fields that :meth:`to_dict` leaves out at their default, so that a serialised
    #: default config (shipped summaries, caches) reads as it did before they existed.
    OPT_IN_FIELDS: ClassVar[tuple[str, ...]] = ("failure_charge",)

    def __post_init__(self) -> None:
        super().__post_init__()
        _validate_auv_config(self)

    def to_dict(self) -> dict[str, Any]:
        """Field names to values, less the :attr:`OPT_IN_FIELDS` at their default
        (``AUVConfig(**config.to_dict()) == config``)."""
        out = dataclasses.asdict(self)
        for f in dataclasses.fields(self):
            if f.name in self.OPT_IN_FIELDS and out[f.name] == f.default:
                del out[f.name]
        return out

    # -- derived values -------------------------------------------------------------------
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

    def failure_cost(self, n_waypoints: int) -> float:
        """The benchmark's charge for a failed mission of ``n_waypoints`` points (start
        included): ``(1 + epsilon) T_max + boundary_penalty``, ``T_max =``
        :meth:`mission_time_limit` (:func:`auv_gym.benchmark.costs.failure_cost`)."""
        t_max = self.mission_time_limit(int(n_waypoints))
        return float((1.0 + self.epsilon) * t_max + self.boundary_penalty)

    def replace(self, **changes: Any) -> AUVConfig:
        """A validated copy with ``changes`` applied (unknown names raise ``ValueError``)."""
        return replace_config(self, changes)


def _store(config: Any, name: str, value: Any) -> None:
    """Set a frozen dataclass field to its checked, coerced value."""
    object.__setattr__(config, name, value)


def set_range(
    config: Any,
    name: str,
    lo: float | None,
    hi: float | None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    lo_label: str | None = None,
    hi_label: str | None = None,
) -> None:
    """Check ``config.name`` with :func:`check_range` and store it as a Python float."""
    value = check_range(
        name,
        getattr(config, name),
        lo,
        hi,
        lo_open=lo_open,
        hi_open=hi_open,
        lo_label=lo_label,
        hi_label=hi_label,
    )
    _store(config, name, value)


def set_int(
    config: Any, name: str, lo: int, hi: int, *, even: bool = False, odd: bool = False
) -> None:
    """Check ``config.name`` with :func:`check_int` (odd on request) and store it as a
    Python int."""
    value = check_int(name, getattr(config, name), lo, hi, even=even)
    if odd and value % 2 == 0:
        raise ValueError(f"{name} must be an odd integer in [{lo}, {hi}]; got {value}")
    _store(config, name, value)


def set_choice(config: Any, name: str, choices: tuple[str, ...]) -> None:
    """Check ``config.name`` with :func:`check_choice` and store it as a ``str``."""
    _store(config, name, check_choice(name, getattr(config, name), choices))


def _validate_auv_config(c: AUVConfig) -> None:
    """The ranges of the :class:`AUVConfig` docstring beyond :class:`Physics`'s, then the
    memory caps."""
    set_range(c, "dt", 1e-6, 10.0)
    set_int(c, "n_substeps", 1, 10_000)
    set_choice(c, "current_model", CURRENT_MODELS)
    set_range(c, "current_strength", 0.0, 1e3)
    set_choice(c, "current_strength_units", STRENGTH_UNITS)
    set_range(c, "current_length_scale", 1e-6, 1e3)
    set_int(c, "current_grid_size", 8, 8192, even=True)
    set_range(c, "current_grid_spacing", 1e-6, 1e3)
    set_int(c, "current_bank_size", 1, 4096)
    set_int(c, "current_bank_seed", 0, 2**128)
    if c.max_time is not None:
        set_range(c, "max_time", 0.0, 1e7, lo_open=True)
    set_range(c, "time_per_leg", 0.0, 1e6, lo_open=True)
    set_choice(c, "obs_mode", OBS_MODES)
    set_int(c, "random_mission_waypoints", 2, 10_000)
    set_range(c, "v_r", 0.0, MAX_COORDINATE, lo_open=True)
    hi = min(c.v_r, c.r_max - c.delta)
    set_range(
        c,
        "random_mission_min_step",
        0.0,
        hi,
        hi_open=True,
        hi_label="min(v_r, r_max - delta)",
    )
    set_int(c, "noise_chunk", 1, 1_000_000)
    set_int(c, "patch_size", 1, 15, odd=True)
    set_range(c, "patch_spacing", 1e-6, 1e3)
    _store(c, "failure_charge", check_bool("failure_charge", c.failure_charge))
    n = c.current_grid_size
    check_memory(
        "current_grid_size, current_bank_size",
        bank_peak_bytes(n, c.current_bank_size),
        MAX_BANK_BYTES,
        f"peak of sampling the bank: {c.current_bank_size} fields x ({n} + 1)^2 nodes x 8 "
        f"bytes + {n}^2 nodes x {SAMPLING_BYTES_PER_NODE} bytes",
    )
    if c.noise_chunk * c.n_substeps > MAX_NOISE_DRAWS:
        raise ValueError(
            f"noise_chunk * n_substeps must be <= {MAX_NOISE_DRAWS}; got "
            f"{c.noise_chunk} * {c.n_substeps} = {c.noise_chunk * c.n_substeps}"
        )


def replace_config(config: Any, changes: dict[str, Any]) -> Any:
    """``dataclasses.replace`` that names unknown fields in a ``ValueError``."""
    names = {f.name for f in dataclasses.fields(config)}
    unknown = sorted((k for k in changes if k not in names), key=repr)
    if unknown:
        raise ValueError(
            f"unknown {type(config).__name__} field(s) {unknown}; allowed: {sorted(names)}"
        )
    return dataclasses.replace(config, **changes)
