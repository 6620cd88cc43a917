"""The paper's stochastic HJB feedback as an agent for ``AUVWaypoint-v0``.

The feedback ``u(r, phi)`` (Anderson et al. 2012, Fig. 4) is a function of the distance
and viewing angle to the current target only, which are the first two entries of the
environment's observation in both observation modes (``obs[..., 0] = r``,
``obs[..., 1] = phi``). Waypoint handover needs no memory: the environment measures
``(r, phi)`` to the new target after each hit (MODEL.md §2).

    >>> from auv_gym.hjb import HJBConfig
    >>> agent = HJBAgent.from_config(HJBConfig(n_r=20, n_phi=16), cache=False)
    >>> action, state = agent.predict(np.array([1.0, 0.5], dtype=np.float32))
    >>> action.shape, action.dtype, state is None
    ((1,), dtype('float32'), True)
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from auv_gym.config import AUVConfig
from auv_gym.hjb import HJBConfig, HJBSolution, load_or_solve, solve_hjb
from auv_gym.validation import as_real_array


class HJBAgent:
    """Tabulated HJB feedback with stable-baselines3's ``predict`` interface.

    Build it from a solved :class:`~auv_gym.hjb.HJBSolution`, from a config
    (:meth:`from_config`, solving or loading the cached solution), or from a saved
    solution file (:meth:`load`). The action is ``solution.control_at(r, phi)``, bilinear
    in the table and periodic in ``phi``, as ``float32`` in ``[-1, 1]``.
    """

    def __init__(self, solution: HJBSolution) -> None:
        if not isinstance(solution, HJBSolution):
            raise TypeError(f"solution must be an HJBSolution; got {type(solution).__name__}")
        self.solution = solution

    @classmethod
    def from_config(
        cls,
        config: HJBConfig | AUVConfig | None = None,
        cache: bool = True,
        *,
        method: str = "policy_iteration",
        progress: bool = False,
        **grid: Any,
    ) -> HJBAgent:
        """Solve (or, with ``cache=True``, load the cached solution of) ``config``.

        An :class:`~auv_gym.config.AUVConfig` contributes its physical fields
        (:meth:`HJBConfig.from_env_config`); ``grid`` overrides grid fields such as
        ``n_r`` or ``n_phi``. ``None`` means the defaults.
        """
        if config is None:
            config = HJBConfig()
        if isinstance(config, AUVConfig):
            config = HJBConfig.from_env_config(config, **grid)
        elif isinstance(config, HJBConfig):
            config = config.replace(**grid) if grid else config
        else:
            raise TypeError(
                f"config must be an HJBConfig or AUVConfig; got {type(config).__name__}"
            )
        solve = load_or_solve if cache else solve_hjb
        return cls(solve(config, method=method, progress=progress))

    @classmethod
    def load(cls, path: str | os.PathLike[str], config: HJBConfig | None = None) -> HJBAgent:
        """An agent from a file written by :meth:`save` / :meth:`HJBSolution.save`."""
        return cls(HJBSolution.load(path, config=config))

    def save(self, path: str | os.PathLike[str]) -> None:
        """Save the underlying solution (``.npz``, see :meth:`HJBSolution.save`)."""
        self.solution.save(path)

    @property
    def config(self) -> HJBConfig:
        return self.solution.config

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Action for one ``(d,)`` observation or a batch ``(N, d)``, ``d >= 2``.

        Returns ``(action, state)`` with ``action`` of shape ``(1,)`` or ``(N, 1)``,
        ``float32`` in ``[-1, 1]``; the feedback is memoryless and deterministic, so
        ``state`` is passed through and ``deterministic`` and ``episode_start`` are ignored.
        ``observation`` holds real numbers (:func:`auv_gym.validation.as_real_array`:
        strings, bools and complex numbers are refused).
        """
        obs = as_real_array("observation", observation)
        if obs.ndim not in (1, 2) or obs.shape[-1] < 2:
            raise ValueError(
                f"observation must have shape (d,) or (N, d) with d >= 2 (r, phi first); "
                f"got {obs.shape}"
            )
        u = self.solution.control_at(obs[..., 0], obs[..., 1])
        action = np.clip(u, -1.0, 1.0).astype(np.float32)[..., None]
        return action, state

    def __repr__(self) -> str:
        c = self.config
        return f"HJBAgent(n_r={c.n_r}, n_phi={c.n_phi}, sigma={c.sigma}, method={self.solution.method!r})"
