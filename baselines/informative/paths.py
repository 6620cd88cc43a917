"""Paths for the ``AUVInformative-v0`` baselines: the env's information rule along a
polyline, land checks along it, and leg times from the HJB feedback's ``E[T]``."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from auv_gym.config import AUVConfig
from auv_gym.hjb import HJBConfig, HJBSolution, load_or_solve

FloatArray = NDArray[np.float64]

#: Spacing of the samples along a planned polyline (map units): the vehicle moves
#: ``v dt = 0.003`` per step; 0.01 keeps a site within 0.01 of where the env takes it.
SAMPLE_SPACING = 0.01


def sample_polyline(points: FloatArray, spacing: float = SAMPLE_SPACING) -> FloatArray:
    """``(m, 2)`` points along the polyline, at most ``spacing`` apart, ends included."""
    out = [points[:1]]
    for a, b in zip(points[:-1], points[1:], strict=True):
        n = max(1, math.ceil(math.dist(a, b) / spacing))
        t = np.arange(1, n + 1)[:, None] / n
        out.append(a + t * (b - a))
    return np.concatenate(out)


def information_along(field: Any, samples: FloatArray, d_r: float) -> tuple[float, FloatArray]:
    """The env's rule on ``samples`` (the first is the start site): a sample farther than
    ``d_r`` from every earlier site is a site. Returns ``(information, sites)``."""
    sites = [samples[0]]
    last = samples[0]
    arr = np.array(sites)
    for p in samples[1:]:
        if math.dist(p, last) <= d_r:
            continue
        if np.min(np.hypot(*(arr - p).T)) > d_r:
            sites.append(p)
            last = p
            arr = np.array(sites)
    return float(np.sum(field(arr))), arr


#: Planned paths keep this far from land outside the harbours (map units): tracking
#: deviates by noise and current (about 0.05 over a leg at sigma = 0.05, RMS 0.4 v).
CLEARANCE = 0.1

_AROUND = np.array([[0.0, 0.0], [1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])


def crosses_land(
    field: Any, samples: FloatArray, ends: FloatArray, harbour: float, clearance: float = 0.0
) -> bool:
    """Whether a sample is outside the box, or on land or within ``clearance`` of it (land
    at the sample or ``clearance`` away along the axes), away from the harbours ``ends``."""
    if not np.all(field.contains(samples)):
        return True
    if not field.land.any():
        return False
    land = np.zeros(len(samples), dtype=bool)
    for d in _AROUND if clearance > 0 else _AROUND[:1]:
        land |= field.land_at(samples + clearance * d)
    if not land.any():
        return False
    near = np.zeros(len(samples), dtype=bool)
    for e in ends:
        near |= np.hypot(*(samples - e).T) <= harbour
    return bool(np.any(land & ~near))


@dataclass(frozen=True)
class LegModel:
    """The paper's feedback for ``physics`` and its expected hitting time ``E[T](r, phi)``
    (MODEL.md §2, Fig. 5), as two bilinear tables. The ``E[T]`` table (:attr:`times`, one
    sparse solve) is computed on first use: a tracker that only steers never pays for it.
    ``_times`` gives it instead (a table already at hand)."""

    feedback: HJBSolution
    _times: HJBSolution | None = None

    @classmethod
    def for_physics(cls, physics: AUVConfig) -> LegModel:
        return cls(load_or_solve(HJBConfig.from_env_config(physics)))

    @functools.cached_property
    def times(self) -> HJBSolution:
        """``E[T]`` under :attr:`feedback` as a table (``value_at``), computed once."""
        if self._times is not None:
            return self._times
        sol = self.feedback
        return HJBSolution.from_tables(sol.config, sol.hitting_time(), sol.control)

    def control(self, r: Any, phi: Any) -> FloatArray:
        return np.clip(self.feedback.control_at(r, phi), -1.0, 1.0)

    def path_time(self, points: FloatArray, first_phi: float | None = None) -> float:
        """Expected time to fly the polyline leg by leg: ``E[T]`` at each leg's length and
        the turn from the previous leg (the first leg at ``first_phi``, or the worst
        heading when ``None``); legs beyond ``r_max`` add their excess at speed ``v``."""
        cfg = self.feedback.config
        legs = np.diff(points, axis=0)
        length = np.hypot(legs[:, 0], legs[:, 1])
        ang = np.arctan2(legs[:, 1], legs[:, 0])
        turn = np.angle(np.exp(1j * (ang[1:] - ang[:-1])))
        r = np.clip(length, cfg.delta, cfg.r_max - cfg.h_r)
        extra = np.maximum(length - r, 0.0).sum() / cfg.v
        if first_phi is None:
            first = float(np.max(self.times.value_at(r[0], np.linspace(-math.pi, math.pi, 33))))
        else:
            first = float(self.times.value_at(r[0], first_phi))
        rest = float(np.sum(self.times.value_at(r[1:], turn))) if len(r) > 1 else 0.0
        return first + rest + extra
