"""Native batched ``AUVInformative-v0``: one :class:`InformativeCore` for ``num_envs``
vehicles (NEXT_STEP autoreset)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from auv_gym.envs import options as checks
from auv_gym.envs.common import WorldState, action_space
from auv_gym.envs.informative_config import InformativeConfig, config_from_kwargs
from auv_gym.envs.informative_core import REASONS, RUNNING, InformativeCore
from auv_gym.envs.informative_fields import FieldBank, make_bank
from auv_gym.validation import check_int

#: Options the informative envs' ``reset`` understands.
VECTOR_OPTIONS = ("heading", "reset_mask")


def build_core(
    n: int,
    config: InformativeConfig | None,
    field: Any,
    start: Any,
    end: Any,
    kwargs: dict[str, Any],
) -> InformativeCore:
    """Config, field bank and endpoints checked, as both envs build them.

    ``field`` is ``"default"``, ``"random"`` or an :class:`~auv_gym.fields.UncertaintyField`;
    ``start``/``end`` default to the field's ``default_endpoints`` (``"random"``: drawn
    per episode; giving them fixes them).
    """
    cfg = config_from_kwargs(config, kwargs)
    bank = make_bank(field, cfg)
    endpoints = _endpoints(bank, start, end)
    return InformativeCore(n, cfg, bank, endpoints)


def _endpoints(bank: FieldBank, start: Any, end: Any) -> tuple[np.ndarray, np.ndarray] | None:
    if start is None and end is None and bank.random:
        return None
    if start is None or end is None:
        from auv_gym.planning import default_endpoints

        ds, de = default_endpoints(bank.fields[0])
        start = ds if start is None else start
        end = de if end is None else end
    out = []
    for name, p in (("start", start), ("end", end)):
        arr = np.asarray(p, dtype=np.float64).reshape(-1)
        if arr.shape != (2,) or not np.all(np.isfinite(arr)) or not bank.inside(arr[0], arr[1]):
            raise ValueError(
                f"{name} must be a finite (lon, lat) pair inside the field's box "
                f"{bank.bounds}; got {np.asarray(p).tolist()}"
            )
        out.append(arr)
    return out[0], out[1]


class AUVInformativeVectorEnv(VectorEnv[Any, np.ndarray, np.ndarray]):
    """``num_envs`` ``AUVInformative-v0`` episodes as one batch (see
    :class:`auv_gym.envs.informative.AUVInformativeEnv` for the problem).

    ``reset(seed=s)`` seeds sub-environment ``i`` with ``s + i`` (or pass a list);
    sub-environment ``i`` seeded with ``s`` reproduces the single env seeded with ``s``.
    Options: ``"heading"`` (a scalar or one per sub-environment) and ``"reset_mask"``.
    ``copy=False`` returns the observation buffers themselves, which the next ``step`` or
    ``reset`` overwrites (as Gymnasium's ``copy=False`` vector envs; a fresh 1.4 MB array
    per step costs more than the step at 1024 sub-environments).
    ``info`` holds arrays (with ``_key`` masks): ``information``, ``measurements``,
    ``delivered``, ``x``, ``y``, ``time``, ``reason``.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        config: InformativeConfig | None = None,
        field: Any = "default",
        start: Any = None,
        end: Any = None,
        render_mode: str | None = None,
        copy: bool = True,
        **kwargs: Any,
    ) -> None:
        self.copy = bool(copy)
        self.num_envs = check_int("num_envs", num_envs, 1, 2**20)
        if render_mode is not None:
            raise ValueError("the vector env does not render")
        self.core = build_core(self.num_envs, config, field, start, end, kwargs)
        self.config = self.core.config
        self.single_observation_space = self.core.observer.space
        self.single_action_space = action_space()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.render_mode = None
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._needs_reset = True
        self._all = np.ones(self.num_envs, dtype=bool)

    @property
    def fields(self) -> FieldBank:
        return self.core.fields

    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[Any, dict[str, Any]]:
        n = self.num_envs
        opts = checks.check_options(options, VECTOR_OPTIONS)
        seeds = checks.check_vector_seeds(seed, n)
        headings = checks.check_headings(opts.get("heading"), n)
        mask = checks.check_reset_mask(opts.get("reset_mask"), n)
        if self._needs_reset and mask is not None and mask.size < n:
            raise ValueError("the first reset must reset every sub-environment (no reset_mask)")
        idx = np.arange(n) if mask is None else mask
        if seeds is not None:
            for i in idx:
                self.core.rngs[i] = seeding.np_random(seeds[i])[0]
        self.core.reset_many(idx, None if headings is None else [headings[i] for i in idx])
        self._autoreset[idx] = False
        self._needs_reset = False
        return self.core.observe(self.copy), self._info()

    def step(self, actions: Any) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if self._needs_reset:
            raise RuntimeError("step() called before reset()")
        u = checks.vector_actions(actions, self.num_envs)
        resetting = self._autoreset
        any_reset = bool(resetting.any())
        if any_reset:  # restarted within the step: reward 0, reason running
            reward = self.core.step(u, ~resetting, np.flatnonzero(resetting))
        else:
            reward = self.core.step(u, self._all)
        terminated = self.core.reason != RUNNING
        self._autoreset = terminated.copy()
        truncated = np.zeros(self.num_envs, dtype=bool)
        return self.core.observe(self.copy), reward, terminated, truncated, self._info()

    def upper_bound(self, i: int) -> float:
        """Sub-environment ``i``'s certified information bound (MODEL.md §6)."""
        from auv_gym.envs.informative_bound import episode_bound

        return episode_bound(self.core, check_int("i", i, 0, self.num_envs - 1))

    def remaining_information(self) -> np.ndarray:
        """``(num_envs, H, W)``: the remaining-information raster the observation reads
        (MODEL.md §6; cell centres in ``fields.centres``), a copy."""
        o = self.core.observer
        h, w = self.fields.shape
        return o.remaining[:, o.pad : o.pad + h, o.pad : o.pad + w].copy()

    def world_state(self) -> WorldState:
        """Every vehicle's ``x, y, heading`` ``(num_envs,)`` and ``target`` zeros."""
        c = self.core
        return WorldState(c.x.copy(), c.y.copy(), c.theta.copy(), np.zeros(self.num_envs, int))

    def _info(self) -> dict[str, Any]:
        c = self.core
        reached = c.reason == 1
        info = {
            "information": c.total.copy(),
            "measurements": c.count.copy(),
            "delivered": np.where(reached, c.total, 0.0),
            "x": c.x.copy(),
            "y": c.y.copy(),
            "time": c.steps * c.phys.dt,
            "reason": REASONS[c.reason],
        }
        for key in list(info):
            info["_" + key] = self._all
        return info
