"""Random land for the random benchmark fields (docs/MODEL.md §6): a smooth random
coastline entering the box from one side (bays and headlands) and a few small islands.

Pure functions of an explicit :class:`numpy.random.Generator`: the same generator state
gives the same land mask bit for bit.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from auv_gym.fields.field import BoolArray, FloatArray, UncertaintyField
from auv_gym.validation import check_int, check_range

#: Default recipe of :func:`random_land_mask` (map units of the random 5 x 6 box).
COAST_RECIPE: dict[str, Any] = {
    "depth": (0.6, 1.5), "wiggle": 0.8, "modes": 3, "islands": 2, "island_radius": (0.12, 0.3),
}  # fmt: skip
#: Land keeps at least this far from every peak centre of the field (map units).
PEAK_CLEARANCE = 0.3
#: Redraws of the land before :func:`add_random_land` gives up.
MAX_LAND_TRIES = 200


def _pair(name: str, value: Any) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be 2 reals (low, high); got {value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo <= hi):
        raise ValueError(f"{name} must be finite with 0 <= low <= high; got {value!r}")
    return lo, hi


def random_land_mask(
    rng: np.random.Generator,
    lon: FloatArray,
    lat: FloatArray,
    *,
    depth: tuple[float, float] = (0.6, 1.5),
    wiggle: float = 0.8,
    modes: int = 3,
    islands: int = 2,
    island_radius: tuple[float, float] = (0.12, 0.3),
) -> BoolArray:
    """A ``(lat.size, lon.size)`` land mask: a coast from one side plus islands.

    The side is uniform among the four. Along it, at fraction ``a`` in ``[0, 1]`` of its
    length, the land reaches ``d(a) = d0 + sum_k A_k sin(2 pi k a + phi_k)`` into the box
    (``d0`` uniform in ``depth``, ``A_k`` uniform in ``[0, wiggle / k]``, ``phi_k``
    uniform, ``k = 1..modes``), clipped to ``[0, half the box across]``: a smooth random
    coast with bays and headlands. Then ``0..islands`` (uniform) elliptical islands, centre
    uniform in the box, semi-axes uniform in ``island_radius``, orientation uniform.
    """
    if not isinstance(rng, np.random.Generator):
        raise ValueError("rng must be a numpy.random.Generator")
    d_lo, d_hi = _pair("depth", depth)
    r_lo, r_hi = _pair("island_radius", island_radius)
    wiggle = check_range("wiggle", wiggle, 0.0, None)
    modes = check_int("modes", modes, 0)
    islands = check_int("islands", islands, 0)
    lon, lat = np.asarray(lon, dtype=np.float64), np.asarray(lat, dtype=np.float64)
    x, y = np.meshgrid(lon, lat)
    x0, x1, y0, y1 = float(lon[0]), float(lon[-1]), float(lat[0]), float(lat[-1])
    side = int(rng.integers(4))  # 0 west, 1 east, 2 south, 3 north
    if side < 2:
        along, across, width = (y - y0) / (y1 - y0), (x - x0 if side == 0 else x1 - x), x1 - x0
    else:
        along, across, width = (x - x0) / (x1 - x0), (y - y0 if side == 2 else y1 - y), y1 - y0
    coast = np.full(x.shape, rng.uniform(d_lo, d_hi))
    k = np.arange(1, modes + 1)
    amp = rng.uniform(0.0, wiggle, modes) / k
    phase = rng.uniform(0.0, 2.0 * math.pi, modes)
    for kk, a, p in zip(k, amp, phase, strict=True):
        coast += a * np.sin(2.0 * math.pi * kk * along + p)
    land: BoolArray = across < np.clip(coast, 0.0, width / 2.0)
    for _ in range(int(rng.integers(islands + 1))):
        cx, cy = rng.uniform(x0, x1), rng.uniform(y0, y1)
        a, b = rng.uniform(r_lo, r_hi, 2)
        t = rng.uniform(0.0, math.pi)
        dx, dy = x - cx, y - cy
        u, w = dx * math.cos(t) + dy * math.sin(t), -dx * math.sin(t) + dy * math.cos(t)
        land |= (u / max(a, 1e-12)) ** 2 + (w / max(b, 1e-12)) ** 2 <= 1.0
    return land


def add_random_land(
    field: UncertaintyField,
    rng: np.random.Generator,
    *,
    probability: float = 0.5,
    **recipe: Any,
) -> UncertaintyField:
    """``field`` with random land (:func:`random_land_mask`) with probability
    ``probability``, else ``field`` itself.

    The land is redrawn until it keeps :data:`PEAK_CLEARANCE` from every peak centre of
    the field's metadata (``"centers"``, as :func:`random_peaks_field` records them); the
    values on land nodes become 0 (as the loaders read land). The first draw of ``rng``
    decides; the mask's recipe goes into the metadata under ``"land"``.
    """
    probability = check_range("probability", probability, 0.0, 1.0)
    if not rng.random() < probability:
        return field
    x, y = np.meshgrid(field.lon, field.lat)
    centres = np.asarray(field.metadata.get("centers", np.zeros((0, 2))), dtype=np.float64)
    near = np.zeros(x.shape, dtype=bool)
    for cx, cy in centres.reshape(-1, 2):
        near |= np.hypot(x - cx, y - cy) <= PEAK_CLEARANCE
    for _ in range(MAX_LAND_TRIES):
        land = random_land_mask(rng, field.lon, field.lat, **recipe)
        if not (land & near).any():
            break
    else:
        raise ValueError(f"no land mask clear of the peaks in {MAX_LAND_TRIES} draws")
    meta = {**field.metadata, "land": {"recipe": "auv_gym.fields.random_land_mask", **recipe}}
    values = np.where(land, 0.0, field.values)
    return UncertaintyField(field.lon, field.lat, values, land, name=f"{field.name}-coast",
                            fill_value=field.fill_value, metadata=meta)  # fmt: skip
