"""``InformativeConfig``: the frozen, validated parameters of ``AUVInformative-v0``
(docs/MODEL.md §6). The vehicle's physics is an :class:`~auv_gym.config.AUVConfig`."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any, Literal

from auv_gym.config import AUVConfig, replace_config, set_choice, set_int, set_range

ObsType = Literal["flat", "dict"]
OBS_TYPES: tuple[str, ...] = ("flat", "dict")

#: Default time budget (time units): the paper's 15-waypoint plan on the default field is
#: about 9 map units long (60 time units at v = 0.15); tracking it takes about 70.
DEFAULT_TIME_BUDGET = 80.0

#: Registered budget tiers ``(id, time_budget)``: short (the paper's plan does not fit),
#: default, long.
BUDGET_TIERS: tuple[tuple[str, float], ...] = (
    ("AUVInformative-Short-v0", 40.0),
    ("AUVInformative-v0", DEFAULT_TIME_BUDGET),
    ("AUVInformative-Long-v0", 120.0),
)


def default_physics() -> AUVConfig:
    """The paper's vehicle in GP gradient currents of RMS 0.4 v (MODEL.md §3, §6)."""
    return AUVConfig(current_model="gradient")


@dataclass(frozen=True)
class InformativeConfig:
    """Parameters of ``AUVInformative-v0`` (MODEL.md §6).

    - ``physics`` -- the vehicle, noise, currents, ``dt`` and ``delta`` (an
      :class:`AUVConfig`; default :func:`default_physics`; its ``r_max``, mission and
      observation fields are unused here).
    - ``time_budget`` -- the mission's time budget ``T``, time units, (0, 1e6].
    - ``d_r`` -- the paper's ``D_R``: a new site must be farther than this from every
      earlier one, map units, (0, 1e3] (paper: 0.3).
    - ``energy_weight`` -- ``lambda`` on ``(1 + epsilon u^2) dt`` per step, [0, 1e6].
    - ``harbour_radius`` -- land within this distance of the start or the end counts as
      water, map units, [0, 1e3] (default 0.2 = 2 delta: a U-turn's circle is
      ``2 v rho_min = 0.045`` across, and noise and current add about 0.05).
    - ``obs_type`` -- ``"flat"`` (a ``Box``) or ``"dict"`` (state, patch and map images).
    - ``patch_size`` (odd, [1, 31]), ``patch_spacing`` ((0, 1e3]) -- the egocentric patch of
      remaining information, ``k x k`` points ``s`` apart (default 9 x 0.1: 0.4 ahead,
      behind and to each side, just over ``D_R``).
    - ``map_size`` ([1, 64]), ``map_block`` ([1, 32]) -- the global map has ``G x G``
      blocks of ``b x b`` raster cells over the field's box (default 16 x 3: 48 x 48 cells,
      about 0.10 x 0.12 degrees on the default field).
    - ``random_fields`` ([1, 4096]), ``random_field_seed`` ([0, 2^63)) -- the bank of random
      multi-peak fields for ``field="random"``.
    - ``random_land`` -- the chance that a field of that bank has land (a random coast
      from one side and up to 2 islands, MODEL.md §6), [0, 1] (default 0.5; 0: no land).
    - ``random_dock`` -- the chance that a random endpoint on a field with docks is a dock
      (a coastal land node, under the harbour rule), else a point in water, [0, 1]
      (default 0.5; a training option: the suite's missions are fixed).
    - ``random_min_distance``, ``random_max_distance`` -- distance between the random start
      and end, map units, ``0 < min <= max <= 7`` (the random box is 5 x 6).
    """

    physics: AUVConfig = field(default_factory=default_physics)
    time_budget: float = DEFAULT_TIME_BUDGET
    d_r: float = 0.3
    energy_weight: float = 0.0
    harbour_radius: float = 0.2
    obs_type: ObsType = "flat"
    patch_size: int = 9
    patch_spacing: float = 0.1
    map_size: int = 16
    map_block: int = 3
    random_fields: int = 64
    random_field_seed: int = 0
    random_land: float = 0.5
    random_dock: float = 0.5
    random_min_distance: float = 1.0
    random_max_distance: float = 3.0

    def __post_init__(self) -> None:
        if not isinstance(self.physics, AUVConfig):
            raise ValueError(f"physics must be an AUVConfig; got {type(self.physics).__name__}")
        if self.physics.failure_charge:
            raise ValueError(
                "failure_charge must be False for AUVInformative (an AUVWaypoint-v0 training "
                "option); got True"
            )
        set_range(self, "time_budget", 0.0, 1e6, lo_open=True)
        set_range(self, "d_r", 0.0, 1e3, lo_open=True)
        set_range(self, "energy_weight", 0.0, 1e6)
        set_range(self, "harbour_radius", 0.0, 1e3)
        set_choice(self, "obs_type", OBS_TYPES)
        set_int(self, "patch_size", 1, 31, odd=True)
        set_range(self, "patch_spacing", 0.0, 1e3, lo_open=True)
        set_int(self, "map_size", 1, 64)
        set_int(self, "map_block", 1, 32)
        set_int(self, "random_fields", 1, 4096)
        set_int(self, "random_field_seed", 0, 2**63 - 1)
        set_range(self, "random_land", 0.0, 1.0)
        set_range(self, "random_dock", 0.0, 1.0)
        set_range(self, "random_min_distance", 0.0, 7.0, lo_open=True)
        set_range(
            self, "random_max_distance", self.random_min_distance, 7.0,
            lo_label="random_min_distance",
        )  # fmt: skip
        if self.time_budget / self.physics.dt > 1e7:
            raise ValueError(
                "time_budget / physics.dt (the step budget) must be <= 1e7; got "
                f"{self.time_budget / self.physics.dt:.4g}"
            )

    @property
    def max_steps(self) -> int:
        """The step budget ``M = ceil(T / dt)``."""
        return max(1, math.ceil(self.time_budget / self.physics.dt - 1e-9))

    def replace(self, **changes: Any) -> InformativeConfig:
        """A validated copy with ``changes`` (unknown names raise ``ValueError``)."""
        return replace_config(self, changes)


_OWN_FIELDS = frozenset(f.name for f in fields(InformativeConfig))
_PHYSICS_FIELDS = frozenset(f.name for f in fields(AUVConfig))


def config_from_kwargs(
    config: InformativeConfig | None, kwargs: Mapping[str, Any]
) -> InformativeConfig:
    """``config`` (default :class:`InformativeConfig`) with ``gym.make`` keywords applied:
    its own fields by name and any :class:`AUVConfig` field (routed into ``physics``)."""
    base = InformativeConfig() if config is None else config
    if not isinstance(base, InformativeConfig):
        raise ValueError(f"config must be an InformativeConfig; got {type(base).__name__}")
    own = {k: v for k, v in kwargs.items() if k in _OWN_FIELDS}
    phys = {k: v for k, v in kwargs.items() if k not in _OWN_FIELDS}
    unknown = sorted(k for k in phys if k not in _PHYSICS_FIELDS)
    if unknown:
        raise ValueError(
            f"unknown AUVInformative keyword(s) {unknown}; allowed: InformativeConfig "
            f"fields {sorted(_OWN_FIELDS)} and AUVConfig fields"
        )
    if phys:
        own["physics"] = replace_config(own.get("physics", base.physics), phys)
    return base.replace(**own) if own else base


__all__ = [
    "BUDGET_TIERS",
    "DEFAULT_TIME_BUDGET",
    "OBS_TYPES",
    "InformativeConfig",
    "config_from_kwargs",
    "default_physics",
]
