"""The time-budget rule shared by every ``AUVInformative-v0`` baseline (MODEL.md §6).

- :class:`TimeRule` -- an upper quantile of the time a vehicle still needs for a path
  whose expected time (``E[T]`` per leg from the HJB feedback,
  :meth:`~baselines.informative.paths.LegModel.path_time`) is ``E``:
  ``factor E + spread sqrt(E) + reserve``. The spread grows like the square root of the
  remaining time (currents and noise add up along the path); the reserve covers a
  missed handover ball near the end (a circle and a second approach, up to about 10
  time units in strong current).
- :class:`LateSkipGuard` -- the late-skip guard of the waypoint trackers: while the rule's
  time for the rest of the plan exceeds the time left, skip interior waypoints, heading
  for the first later waypoint (the end last) whose rest fits and whose straight leg
  from the vehicle keeps its drift clearance off land
  (:func:`~baselines.informative.paths.meets_land`); when none fits, the land-free one
  of least time.
  Every waypoint tracker of the baselines (the paper's and the adaptive decoupled
  method, the budget-aware planner) uses it with the same rule :data:`GUARD`, and the
  greedy law keeps the same rule's reserve.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from baselines.informative.paths import LegModel, meets_land

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class TimeRule:
    """``need(E) = factor E + spread sqrt(E) + reserve`` (time units): see the module."""

    factor: float = 1.25
    spread: float = 2.0
    reserve: float = 4.0

    def __post_init__(self) -> None:
        for name in ("factor", "spread", "reserve"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"TimeRule.{name} must be finite and >= 0, got {value!r}")

    def need(self, expected: Any) -> Any:
        e = np.maximum(expected, 0.0)
        return self.factor * e + self.spread * np.sqrt(e) + self.reserve


#: The rule of every baseline (calibrated on flights of seeds 50000.., docs/MODEL.md §6).
GUARD = TimeRule()


def heading_error(p: FloatArray, target: FloatArray, heading: float) -> float:
    """The angle from ``heading`` to the bearing ``p -> target`` in ``(-pi, pi]``."""
    to = target - p
    return float(np.angle(np.exp(1j * (math.atan2(to[1], to[0]) - heading))))


class LateSkipGuard:
    """The late-skip guard (see the module) for one :class:`TimeRule`."""

    def __init__(self, model: LegModel, rule: TimeRule = GUARD, every: int = 25) -> None:
        if every < 1:
            raise ValueError(f"LateSkipGuard.every must be >= 1, got {every!r}")
        self.model, self.rule, self.every = model, rule, int(every)

    def rest_time(self, p: FloatArray, heading: float, rest: FloatArray) -> float:
        """``E[T]`` of the polyline ``p -> rest[0] -> ... -> rest[-1]`` from ``heading``."""
        pts = np.concatenate([p[None], rest])
        return self.model.path_time(pts, heading_error(p, rest[0], heading))

    def choose(
        self, p: FloatArray, heading: float, wp: FloatArray, k: int, left: float, land: Any
    ) -> int:
        """The waypoint index to head for from ``p`` with ``left`` time: ``k`` if the rest
        ``wp[k:]`` fits, else the first later one that fits with a land-free leg, else the
        land-free one of least time (``k`` if every later leg crosses land). ``land(a, b)``
        says whether the straight leg ``a -> b`` meets land."""
        if self.rule.need(self.rest_time(p, heading, wp[k:])) <= left:
            return k
        best, best_t = k, math.inf
        for j in range(k + 1, len(wp)):
            if land(p, wp[j]):
                continue
            t = self.rest_time(p, heading, wp[j:])
            if self.rule.need(t) <= left:
                return j
            if t < best_t:
                best, best_t = j, t
        return best

    def apply(
        self, env: Any, state: Any, left: FloatArray, wp: FloatArray, k: Any, last: Any
    ) -> None:
        """Update the tracker's waypoint indices ``k`` (in place) for every sub-env:
        ``wp[i, : last[i] + 1]`` is sub-env ``i``'s plan, ``wp[i, last[i]]`` its end."""
        fields = env.fields.fields
        harbour = env.config.harbour_radius
        for i in range(len(k)):
            field = fields[int(env.core.field[i])]
            ends = np.stack([env.core.start[i], env.core.end[i]])

            def land(a: FloatArray, b: FloatArray, field: Any = field, ends: Any = ends) -> bool:
                return meets_land(field, np.stack([a, b]), ends, harbour)

            p = np.array([state.x[i], state.y[i]])
            k[i] = self.choose(p, float(state.heading[i]), wp[i, : last[i] + 1], int(k[i]),
                               float(left[i]), land)  # fmt: skip


__all__ = ["GUARD", "LateSkipGuard", "TimeRule", "heading_error"]
