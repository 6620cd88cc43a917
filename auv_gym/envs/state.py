"""The episode state of the waypoint environments, one typed record per environment.

:class:`Episode` is the single env's state (Python floats), :class:`VectorEpisodes` the
vector env's (one array entry per sub-environment). ``reset`` fills the record, ``step``
advances it, and pickling, rendering and the privileged accessors read it; the envs keep
only make-time settings (spaces, the make-time config and mission) beside it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from gymnasium.utils import seeding
from numpy.typing import NDArray

from auv_gym.envs.common import REASON_RUNNING, PlacementTuple, Reason
from auv_gym.envs.reset_plan import ConfigPlan

Floats = NDArray[np.float64]
Ints = NDArray[np.int64]


@dataclass(slots=True)
class Episode:
    """The single env's episode: config plan, mission, vehicle, target and noise."""

    plan: ConfigPlan
    """The config in force, its current bank and the make-time mission under it."""
    waypoints: Floats = field(default_factory=lambda: np.zeros((2, 2)))
    """The mission, ``(n, 2)``; :attr:`targets` holds the same points as Python floats."""
    targets: list[tuple[float, float]] = field(default_factory=list)
    placement: PlacementTuple = (0, 0.0, 0.0, 0)
    """This episode's current placement (meaningless without a bank)."""
    x: float = 0.0
    y: float = 0.0
    theta: float = 0.0
    """Heading, wrapped to ``[-pi, pi)``."""
    cx: float = 0.0
    cy: float = 0.0
    """The current at the vehicle (world frame)."""
    k: int = 1
    """Index of the target waypoint (``1 .. n - 1``)."""
    r: float = 0.0
    phi: float = 0.0
    """Distance and viewing angle to the target."""
    steps: int = 0
    max_steps: int = 1
    done: bool = True
    """No step allowed: before the first reset and after an episode ends."""
    reason: Reason = REASON_RUNNING
    noise: list[float] = field(default_factory=list)
    """The current chunk of standard normals; :attr:`noise_pos` is the next one to use."""
    noise_pos: int = 0
    trajectory: list[tuple[float, float]] = field(default_factory=list)
    """Positions since the reset, the start first."""
    paid: float = 0.0
    """The sum of the episode's rewards so far (for ``failure_charge``)."""

    @property
    def time(self) -> float:
        """Time since the episode started, ``steps * dt``."""
        return self.steps * self.plan.config.dt


@dataclass(slots=True)
class VectorEpisodes:
    """The vector env's episodes: per sub-environment ``i``, entry ``i`` of each array."""

    plan: ConfigPlan
    """The config in force (shared by every sub-environment), its bank and mission."""
    rngs: list[np.random.Generator]
    """One generator per sub-environment."""
    x: Floats
    y: Floats
    theta: Floats
    cx: Floats
    cy: Floats
    r: Floats
    phi: Floats
    tx: Floats
    ty: Floats
    """The target waypoint's coordinates."""
    k: Ints
    steps: Ints
    max_steps: Ints
    n_wp: Ints
    """Waypoints in each mission; row ``i`` of :attr:`wp` holds them, zero-padded."""
    wp: Floats
    """``(num_envs, width, 2)``: the missions."""
    reason: Ints
    """Indices into :data:`~auv_gym.envs.common.REASONS`."""
    autoreset: NDArray[np.bool_]
    """Sub-environments whose episode ended: the next step resets them."""
    p_index: Ints
    p_sx: Floats
    p_sy: Floats
    p_sym: Ints
    """The current placements, ``(field, shift_x, shift_y, symmetry)`` per entry."""
    noise: Floats
    """``(num_envs, noise_chunk, n_substeps, 2)`` normals; :attr:`noise_pos` the next row."""
    noise_pos: Ints
    paid: Floats
    """The sum of each episode's rewards so far (for ``failure_charge``)."""
    needs_reset: bool = True
    """No step allowed before the first reset."""

    @classmethod
    def zeros(cls, num_envs: int, plan: ConfigPlan) -> VectorEpisodes:
        """The state before the first reset: unseeded generators, every array zero."""
        n = num_envs
        noise, noise_pos = new_noise(n, plan)
        return cls(
            plan=plan,
            rngs=[seeding.np_random(None)[0] for _ in range(n)],
            x=np.zeros(n),
            y=np.zeros(n),
            theta=np.zeros(n),
            cx=np.zeros(n),
            cy=np.zeros(n),
            r=np.zeros(n),
            phi=np.zeros(n),
            tx=np.zeros(n),
            ty=np.zeros(n),
            k=np.ones(n, dtype=np.int64),
            steps=np.zeros(n, dtype=np.int64),
            max_steps=np.ones(n, dtype=np.int64),
            n_wp=np.full(n, 2, dtype=np.int64),
            wp=np.zeros((n, 2, 2)),
            reason=np.zeros(n, dtype=np.int64),
            autoreset=np.zeros(n, dtype=bool),
            p_index=np.zeros(n, dtype=np.int64),
            p_sx=np.zeros(n),
            p_sy=np.zeros(n),
            p_sym=np.zeros(n, dtype=np.int64),
            noise=noise,
            noise_pos=noise_pos,
            paid=np.zeros(n),
        )


def new_noise(num_envs: int, plan: ConfigPlan) -> tuple[Floats, Ints]:
    """A fresh noise buffer for ``plan``'s config and its read positions, all exhausted
    (the first step of each sub-environment draws a chunk)."""
    cfg = plan.config
    pos = np.full(num_envs, cfg.noise_chunk, dtype=np.int64)
    return np.zeros((num_envs, cfg.noise_chunk, cfg.n_substeps, 2)), pos
