"""The HJB solver's parameter set (MODEL.md §2): :class:`HJBConfig` is the model's
:class:`~auv_gym.config.Physics` record plus the Kushner–Dupuis grid (chosen defaults; the
paper states none of them)."""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from typing import Any, ClassVar

from auv_gym.config import (
    PHYSICS_FIELDS,
    AUVConfig,
    Physics,
    replace_config,
    set_int,
    set_range,
)
from auv_gym.validation import check_memory

#: Memory the Kushner–Dupuis chain may take: about eight float64 arrays of
#: ``n_controls x (n_r + 1) x n_phi`` (transition probabilities, costs, right-hand sides);
#: 4 GiB. The default grid (41 x 121 x 128) takes 40 MB.
MAX_CHAIN_BYTES = 4 * 2**30


@dataclass(frozen=True)
class HJBConfig(Physics):
    """Parameters of the stochastic optimal control problem and its Markov chain.

    Physics: the :class:`~auv_gym.config.Physics` fields (eq. 3–5, 9, 14–15, 23; the
    same record as the env's :class:`~auv_gym.config.AUVConfig`), except that ``sigma``
    must be positive (at least :attr:`SIGMA_MIN`): the chain's diffusion terms keep every
    state connected to the boundary.

    Kushner–Dupuis grid (chosen defaults):

    - ``n_r`` -- intervals in ``r`` from ``delta`` to ``r_max``: ``n_r + 1`` nodes, both
      ends absorbing (default 120, ``h_r = 3.4 / 120``).
    - ``n_phi`` -- periodic nodes in ``phi`` from ``-pi`` (default 128). Must be even, so
      that ``phi = 0`` is a node and the grid is symmetric under ``phi -> -phi`` (and so
      that the red–black Gauss–Seidel colouring is consistent across the periodic seam).
    - ``n_controls`` -- controls evenly spaced in ``[-1, 1]`` (default 41, step 0.05). Must
      be odd, so that ``u = 0`` is one of them.
    - ``tol`` -- value iteration stops when the sup-norm change of one sweep is below
      ``tol`` (paper: 1e-10).

    Ranges (``ValueError`` naming the field otherwise; NumPy scalars are accepted and
    stored as Python numbers): the physical fields as in :class:`~auv_gym.config.Physics`
    with ``sigma`` in ``[1e-6, 1e3]``; ``n_r`` in ``[2, 100000]``, ``n_phi`` even in
    ``[4, 100000]``, ``n_controls`` odd in ``[1, 10001]``, ``tol`` in ``(0, 1]``, and the
    chain at most :data:`MAX_CHAIN_BYTES` (``64 n_controls (n_r + 1) n_phi`` bytes).
    """

    SIGMA_MIN: ClassVar[float] = 1e-6

    n_r: int = 120
    n_phi: int = 128
    n_controls: int = 41
    tol: float = 1e-10

    def __post_init__(self) -> None:
        super().__post_init__()
        set_int(self, "n_r", 2, 100_000)
        set_int(self, "n_phi", 4, 100_000, even=True)
        set_int(self, "n_controls", 1, 10_001, odd=True)
        set_range(self, "tol", 0.0, 1.0, lo_open=True)
        nbytes = 8 * 8 * self.n_controls * (self.n_r + 1) * self.n_phi
        check_memory(
            "n_r, n_phi, n_controls",
            nbytes,
            MAX_CHAIN_BYTES,
            "about 8 float64 arrays of n_controls x (n_r + 1) x n_phi",
        )

    # -- named constructors -----------------------------------------------------------------
    @classmethod
    def from_env_config(cls, env_config: AUVConfig, **grid: Any) -> HJBConfig:
        """The config whose :class:`~auv_gym.config.Physics` fields are ``env_config``'s.

        ``grid`` overrides any other field (``n_r``, ``n_phi``, ``n_controls``, ``tol``).
        """
        if not isinstance(env_config, AUVConfig):
            raise TypeError(f"env_config must be an AUVConfig; got {type(env_config).__name__}")
        physics = {name: getattr(env_config, name) for name in PHYSICS_FIELDS}
        return replace_config(cls(), {**physics, **grid})

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> HJBConfig:
        """Inverse of :meth:`to_dict` (unknown names raise ``ValueError``)."""
        return replace_config(cls(), dict(data))

    def to_dict(self) -> dict[str, Any]:
        """Field names to values (JSON-serialisable)."""
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        """Canonical JSON (sorted keys, exact float repr): the cache key is its hash."""
        return json.dumps(self.to_dict(), sort_keys=True)

    def replace(self, **changes: Any) -> HJBConfig:
        """A validated copy with ``changes`` applied (unknown names raise ``ValueError``)."""
        out: HJBConfig = replace_config(self, changes)
        return out

    # -- derived values ---------------------------------------------------------------------
    @property
    def h_r(self) -> float:
        """Grid step in ``r``: ``(r_max - delta) / n_r``."""
        return (self.r_max - self.delta) / self.n_r

    @property
    def h_phi(self) -> float:
        """Grid step in ``phi``: ``2 pi / n_phi``."""
        return 2.0 * math.pi / self.n_phi
