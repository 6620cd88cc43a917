"""Paths for the ``AUVInformative-v0`` baselines: the env's information rule along a
polyline, land checks along it, and leg times from the HJB feedback's ``E[T]``."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import distance_transform_edt

from auv_gym.config import AUVConfig
from auv_gym.fields.grid import vector_lookup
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

_DISTANCE: dict[int, tuple[Any, Any]] = {}


def land_distance(field: Any, points: FloatArray) -> FloatArray:
    """Distance (map units) from the grid node nearest each point to the nearest land node
    (0 on land; a Euclidean distance transform of the land mask, cached per field)."""
    hit = _DISTANCE.get(id(field))
    if hit is None or hit[0] is not field:
        step = (abs(float(field.lat[1] - field.lat[0])), abs(float(field.lon[1] - field.lon[0])))
        table = distance_transform_edt(~field.land, sampling=step)
        hit = (field, vector_lookup(field.lon, field.lat, table, nearest=True, fill=np.inf))
        _DISTANCE[id(field)] = hit
    return np.asarray(hit[1](points[..., 0], points[..., 1]), dtype=np.float64)


def crosses_land(
    field: Any, samples: FloatArray, ends: FloatArray, harbour: float, clearance: Any = 0.0
) -> bool:
    """Whether a sample is outside the box, or, away from the harbours ``ends``, on land
    or within ``clearance`` of it (:func:`land_distance` of its nearest node) or of the
    box's edge. ``clearance``: one value or one per sample."""
    if not np.all(field.contains(samples)):
        return True
    c = np.asarray(clearance, dtype=np.float64)
    x, y = samples[:, 0], samples[:, 1]
    edge = np.minimum(
        np.minimum(x - field.lon.min(), field.lon.max() - x),
        np.minimum(y - field.lat.min(), field.lat.max() - y),
    )
    bad = edge < c
    if field.land.any():
        bad |= field.land_at(samples) if not np.any(c > 0) else land_distance(field, samples) <= c
    if not bad.any():
        return False
    near = np.zeros(len(samples), dtype=bool)
    for e in ends:
        near |= np.hypot(*(samples - e).T) <= harbour
    return bool(np.any(bad & ~near))


#: Tracking drift across a leg per unit of distance from its nearer end: the HJB feedback
#: aims at the waypoint, so a cross current bends the flown path downstream of the
#: straight leg (0.18 to 0.28 off legs of 0.6 to 1.3 near Santa Cruz on the coastal
#: mission, where vehicles ran aground with the clearance alone).
DRIFT = 0.6
#: Clearance within twice the harbour radius of the start and the end (map units): a
#: vehicle leaves its dock at a random heading (one ran aground 0.22 from the start,
#: 0.17 off its first leg, on the coastal mission at T = 120).
DEPART = 0.15


def meets_land(
    field: Any, points: FloatArray, ends: FloatArray, harbour: float, spacing: float = 0.02,
    depart: float = DEPART,
) -> bool:  # fmt: skip
    """Whether the polyline ``points`` comes within its *drift clearance* of land outside
    the harbours ``ends`` (or leaves the box): at each sample ``max(CLEARANCE, DRIFT d)``,
    ``d`` the distance to the nearer end of its leg, and at least ``depart`` (default
    :data:`DEPART`) within ``2 harbour`` of ``ends`` (:func:`crosses_land`)."""
    samples, clear = [], []
    for a, b in zip(points[:-1], points[1:], strict=True):
        length = math.dist(a, b)
        t = np.arange(max(1, math.ceil(length / spacing)) + 1) / max(1, math.ceil(length / spacing))
        samples.append(a + t[:, None] * (b - a))
        clear.append(np.maximum(CLEARANCE, DRIFT * length * np.minimum(t, 1.0 - t)))
    pts, c = np.concatenate(samples), np.concatenate(clear)
    for e in ends:  # leaving or entering a dock, the vehicle may first turn any way
        c = np.where(np.hypot(*(pts - e).T) <= 2.0 * harbour, np.maximum(c, depart), c)
    return crosses_land(field, pts, ends, harbour, c)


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

    def leg_time(self, length: Any, phi: Any) -> Any:
        """Expected time of straight legs of ``length`` entered at heading error ``phi``
        (vectorised): ``E[T](r, phi)`` up to ``r_max / 2``, the excess at speed ``v``
        (``E[T]`` is the exit time of ``delta < r < r_max``: near ``r_max`` it counts
        exits through the outer circle and falls, by up to 15 time units at ``phi = pi``;
        below ``r_max / 2`` it is ``(r - delta) / v`` plus a turn within 0.01)."""
        cfg = self.feedback.config
        length = np.asarray(length, dtype=np.float64)
        r = np.clip(length, cfg.delta, 0.5 * cfg.r_max)
        return self.times.value_at(r, phi) + np.maximum(length - r, 0.0) / cfg.v

    def path_time(self, points: FloatArray, first_phi: float | None = None) -> float:
        """Expected time to fly the polyline leg by leg: ``E[T]`` at each leg's length and
        the turn from the previous leg (the first leg at ``first_phi``, or the worst
        heading when ``None``), by :meth:`leg_time`."""
        legs = np.diff(points, axis=0)
        length = np.hypot(legs[:, 0], legs[:, 1])
        ang = np.arctan2(legs[:, 1], legs[:, 0])
        turn = np.angle(np.exp(1j * (ang[1:] - ang[:-1])))
        if first_phi is None:
            first = float(np.max(self.leg_time(np.full(33, length[0]),
                                               np.linspace(-math.pi, math.pi, 33))))  # fmt: skip
        else:
            first = float(self.leg_time(length[0], first_phi))
        rest = float(np.sum(self.leg_time(length[1:], turn))) if len(length) > 1 else 0.0
        return first + rest
