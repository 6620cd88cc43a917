"""Navigable water of a random field with land, and random endpoints joined through it
(``AUVInformative-v0``, docs/MODEL.md §6).

A water node is *navigable* if it is farther than :data:`NAVIGABLE_CLEARANCE` from every
land node; navigable nodes are joined to their 4 neighbours (the segment between two
4-neighbours stays in their two nearest-node cells, both water). A point ``p`` reaches
the navigable nodes within ``harbour_radius`` of it (the env's harbour rule makes that
disc water, and a disc is convex) and its nearest node if that one is navigable. Two
endpoints are *connected* if they reach a common component: then a water path joins
them. A *dock* is a coastal land node (a 4-neighbour is water) that reaches a component
through its harbour, as the default mission's coastal endpoints.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from auv_gym.fields import UncertaintyField

#: Navigable water keeps this far from every land node (map units; the vehicle's U-turn
#: circle is 0.045 across, noise and current move it about 0.05 meanwhile).
NAVIGABLE_CLEARANCE = 0.1
#: Default chance that a random endpoint of a field with docks is a dock (else it is in
#: water; ``InformativeConfig.random_dock``).
DOCK_PROBABILITY = 0.5
#: Endpoint pairs drawn before :func:`draw_connected` gives up.
MAX_ENDPOINT_TRIES = 10_000

FloatArray = NDArray[np.float64]


class WaterMap:
    """The navigable components and the docks of one field for a harbour radius."""

    def __init__(self, field: UncertaintyField, harbour_radius: float) -> None:
        self.lon, self.lat = field.lon, field.lat
        self.dx = float(field.lon[1] - field.lon[0])
        self.dy = float(field.lat[1] - field.lat[0])
        self.radius = float(harbour_radius)
        land = field.land
        self.land = land
        if land.any():
            dist = ndimage.distance_transform_edt(~land, sampling=(self.dy, self.dx))
            navigable = ~land & (dist > NAVIGABLE_CLEARANCE)
        else:
            navigable = np.ones(land.shape, dtype=bool)
        self.labels = np.asarray(ndimage.label(navigable)[0], dtype=np.int64)
        water = ~land
        wet = np.zeros(land.shape, dtype=bool)
        wet[1:] |= water[:-1]
        wet[:-1] |= water[1:]
        wet[:, 1:] |= water[:, :-1]
        wet[:, :-1] |= water[:, 1:]
        j, i = np.nonzero(land & wet)
        pts = np.stack([self.lon[i], self.lat[j]], axis=1)
        keep = [k for k in range(len(pts)) if self.components(pts[k]).size]
        #: ``(K, 2)`` docks: coastal land nodes whose harbour reaches navigable water.
        self.docks: FloatArray = pts[keep]

    def _nearest(self, p: FloatArray) -> tuple[int, int]:
        i = min(max(round((float(p[0]) - self.lon[0]) / self.dx), 0), self.lon.size - 1)
        j = min(max(round((float(p[1]) - self.lat[0]) / self.dy), 0), self.lat.size - 1)
        return int(j), int(i)

    def on_land(self, p: FloatArray) -> bool:
        """Whether ``p``'s nearest node is land (the env's rule)."""
        return bool(self.land[self._nearest(p)])

    def navigable(self, p: FloatArray) -> bool:
        """Whether ``p``'s nearest node is navigable water."""
        return bool(self.labels[self._nearest(p)] > 0)

    def components(self, p: FloatArray) -> NDArray[np.int64]:
        """The labels of the navigable components ``p`` reaches (sorted, unique)."""
        j, i = self._nearest(p)
        labels = {int(self.labels[j, i])}
        r = self.radius
        if r > 0:
            nj, ni = math.ceil(r / self.dy) + 1, math.ceil(r / self.dx) + 1
            j0, j1 = max(j - nj, 0), min(j + nj + 1, self.lat.size)
            i0, i1 = max(i - ni, 0), min(i + ni + 1, self.lon.size)
            ddx = (self.lon[i0:i1] - float(p[0])) ** 2
            ddy = (self.lat[j0:j1] - float(p[1])) ** 2
            near = ddy[:, None] + ddx[None, :] <= r * r
            labels.update(np.unique(self.labels[j0:j1, i0:i1][near]).tolist())
        labels.discard(0)
        return np.array(sorted(labels), dtype=np.int64)

    def connected(self, a: FloatArray, b: FloatArray) -> bool:
        """Whether ``a`` and ``b`` reach a common navigable component."""
        return bool(np.intersect1d(self.components(a), self.components(b)).size)


def reflect_into(p: FloatArray, lo: FloatArray, hi: FloatArray) -> FloatArray:
    """``p`` reflected back into the box ``[lo, hi]`` (and clipped as a last resort)."""
    p = np.where(p < lo, 2 * lo - p, p)
    return np.asarray(np.clip(np.where(p > hi, 2 * hi - p, p), lo, hi), dtype=np.float64)


def _point(
    rng: np.random.Generator,
    water: WaterMap,
    box: tuple[FloatArray, FloatArray],
    anchor: FloatArray | None,
    distance: tuple[float, float],
    dock_probability: float,
) -> FloatArray | None:
    """A dock (chance ``dock_probability``) or a point whose nearest node is
    navigable, in the box ``[lo, hi]``, ``distance`` from ``anchor`` if given; ``None`` if
    this draw failed."""
    lo, hi = box
    if water.docks.size and rng.random() < dock_probability:
        d = water.docks
        ok = np.all((d >= lo) & (d <= hi), axis=1)
        if anchor is not None:
            r = np.hypot(*(d - anchor).T)
            ok &= (r >= distance[0]) & (r <= distance[1])
        cand = d[ok]
        return cand[int(rng.integers(len(cand)))].copy() if len(cand) else None
    if anchor is None:
        p = lo + rng.random(2) * (hi - lo)
    else:
        r = rng.uniform(*distance)
        a = rng.uniform(0.0, 2.0 * math.pi)
        p = reflect_into(anchor + r * np.array([math.cos(a), math.sin(a)]), lo, hi)
        if not distance[0] - 1e-9 <= math.hypot(*(p - anchor)) <= distance[1] + 1e-9:
            return None
    return p if water.navigable(p) else None


def draw_connected(
    rng: np.random.Generator,
    water: WaterMap,
    box: tuple[FloatArray, FloatArray],
    distance: tuple[float, float],
    dock_probability: float = DOCK_PROBABILITY,
) -> tuple[FloatArray, FloatArray]:
    """A start and an end in ``box`` ``distance[0]..distance[1]`` apart, each a dock
    (chance ``dock_probability``) or a point in navigable water, redrawn until they are
    connected through navigable water."""
    for _ in range(MAX_ENDPOINT_TRIES):
        s = _point(rng, water, box, None, distance, dock_probability)
        e = None if s is None else _point(rng, water, box, s, distance, dock_probability)
        if s is not None and e is not None and water.connected(s, e):
            return s, e
    raise RuntimeError(f"no connected endpoints in {MAX_ENDPOINT_TRIES} draws")
