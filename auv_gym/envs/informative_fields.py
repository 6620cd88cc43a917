"""The fields of ``AUVInformative-v0`` (MODEL.md §6): one fixed field or a bank of random
multi-peak fields on one grid, queried in a batch with a field index per point, and the
remaining-information raster the observation reads."""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray

from auv_gym.envs.informative_config import InformativeConfig
from auv_gym.envs.informative_water import WaterMap, draw_connected, reflect_into
from auv_gym.fields import UncertaintyField, add_random_land, random_peaks_field
from auv_gym.fields.grid import vector_lookup

#: The box of the random fields (lon0, lon1, lat0, lat1): 5 x 6, as the default field's.
RANDOM_BOX = (0.0, 5.0, 0.0, 6.0)
#: Random-field recipe (:func:`auv_gym.fields.random_peaks_field` arguments).
RANDOM_RECIPE: dict[str, Any] = {
    "n_peaks": 3, "box": RANDOM_BOX, "min_separation": 1.5, "sigma": 0.4,
    "heights": (0.5, 1.0), "resolution": 0.025, "margin": 0.6,
}  # fmt: skip
#: Random endpoints keep this far from the box edge, map units.
RANDOM_ENDPOINT_MARGIN = 0.3
#: Raster value of land and of points outside the box (forbidden).
FORBIDDEN = -1.0

IntArray = NDArray[np.intp]
FloatArray = NDArray[np.float64]


class FieldBank:
    """``F`` uncertainty fields on one grid (``F = 1`` for a fixed field).

    ``value(index, x, y)`` and ``land(index, x, y)`` equal ``fields[index](p)`` and
    ``fields[index].land_at(p)`` bit for bit (the same grid rule,
    :func:`auv_gym.fields.grid.vector_lookup`, reading a stack of tables). ``raster`` is
    ``(F, H, W)`` float32: ``R`` at the observation raster's cell centres, ``-1`` on land.
    """

    def __init__(
        self, fields: list[UncertaintyField], config: InformativeConfig, *, random: bool
    ) -> None:
        self.harbour_radius = config.harbour_radius
        self._water: dict[int, WaterMap] = {}
        f0 = fields[0]
        for f in fields[1:]:
            if not (np.array_equal(f.lon, f0.lon) and np.array_equal(f.lat, f0.lat)):
                raise ValueError("every field of a bank must share one grid")
        self.fields = fields
        self.random = random
        self.size = len(fields)
        self.bounds = f0.bounds
        ny, nx = f0.shape
        self._stride = ny * nx
        self._build_lookups()
        self.any_land = bool(any(f.land.any() for f in fields))
        self.max_value = float(max(f.values.max() for f in fields))
        n_cells = config.map_size * config.map_block
        x0, x1, y0, y1 = self.bounds
        self.cell = ((x1 - x0) / n_cells, (y1 - y0) / n_cells)
        self.shape = (n_cells, n_cells)
        cx = x0 + (np.arange(n_cells) + 0.5) * self.cell[0]
        cy = y0 + (np.arange(n_cells) + 0.5) * self.cell[1]
        self.centres = np.meshgrid(cx, cy)  # [j, i] at (cx[i], cy[j])
        self.raster = np.stack([_raster(f, *self.centres) for f in fields]).astype(np.float32)

    def _build_lookups(self) -> None:
        f0 = self.fields[0]
        vals = np.stack([f.values for f in self.fields])
        land = np.stack([f.land for f in self.fields])
        self._value = vector_lookup(f0.lon, f0.lat, vals, nearest=False, fill=f0.fill_value)
        self._land = vector_lookup(f0.lon, f0.lat, land, nearest=True, fill=False)
        self._land_in = vector_lookup(
            f0.lon, f0.lat, land, nearest=True, fill=False, assume_inside=True
        )

    def __getstate__(self) -> dict[str, Any]:
        # The lookups are closures (not picklable): pickle and deepcopy rebuild them.
        state = self.__dict__.copy()
        del state["_value"], state["_land"], state["_land_in"]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._build_lookups()

    def water(self, index: int) -> WaterMap:
        """Field ``index``'s navigable water (built on first use, then kept)."""
        if index not in self._water:
            self._water[index] = WaterMap(self.fields[index], self.harbour_radius)
        return self._water[index]

    def offset(self, index: IntArray) -> IntArray:
        return np.asarray(index, dtype=np.intp) * self._stride

    def value(self, index: IntArray, x: FloatArray, y: FloatArray) -> FloatArray:
        """``R`` of field ``index[j]`` at ``(x[j], y[j])`` (bilinear; 0 outside the box)."""
        return np.asarray(self._value(x, y, self.offset(index)), dtype=np.float64)

    def land(self, index: IntArray, x: FloatArray, y: FloatArray) -> NDArray[np.bool_]:
        """Land mask of field ``index[j]`` at the node nearest ``(x[j], y[j])``."""
        if not self.any_land:
            return np.zeros(np.shape(x), dtype=bool)
        return np.asarray(self._land(x, y, self.offset(index)), dtype=bool)

    def land_inside(self, index: IntArray, x: FloatArray, y: FloatArray) -> NDArray[np.bool_]:
        """:meth:`land` for points inside the box (finite); at a point outside the box the
        answer is meaningless (an in-range table read), so the caller masks those."""
        if not self.any_land:
            return np.zeros(np.shape(x), dtype=bool)
        return np.asarray(self._land_in(x, y, self.offset(index)), dtype=bool)

    def inside(self, x: FloatArray, y: FloatArray) -> NDArray[np.bool_]:
        x0, x1, y0, y1 = self.bounds
        return np.asarray((x >= x0) & (x <= x1) & (y >= y0) & (y <= y1), dtype=bool)


def _raster(f: UncertaintyField, cx: FloatArray, cy: FloatArray) -> FloatArray:
    pts = np.stack([cx, cy], axis=-1)
    return np.where(f.land_at(pts), FORBIDDEN, f(pts))


def random_field(seed: np.random.SeedSequence, land_probability: float) -> UncertaintyField:
    """One field of the random bank: peaks from ``seed``'s generator
    (:func:`~auv_gym.fields.random_peaks_field`, :data:`RANDOM_RECIPE`), then, with
    chance ``land_probability``, land from its first child's
    (:func:`~auv_gym.fields.add_random_land`): the peaks do not depend on the land."""
    peaks = random_peaks_field(np.random.default_rng(seed), **RANDOM_RECIPE)
    land_rng = np.random.default_rng(seed.spawn(1)[0])
    return add_random_land(peaks, land_rng, probability=land_probability)


@lru_cache(maxsize=4)
def _random_fields(count: int, seed: int, land_probability: float) -> tuple[UncertaintyField, ...]:
    seeds = np.random.SeedSequence(seed).spawn(count)
    return tuple(random_field(s, land_probability) for s in seeds)


def make_bank(field: Any, config: InformativeConfig) -> FieldBank:
    """The bank for ``field``: ``"default"`` (the shipped field), ``"random"`` (the bank of
    ``config.random_fields`` random fields) or an :class:`UncertaintyField`."""
    if isinstance(field, UncertaintyField):
        return FieldBank([field], config, random=False)
    if field == "default":
        return FieldBank([UncertaintyField.default()], config, random=False)
    if field == "random":
        fs = list(
            _random_fields(config.random_fields, config.random_field_seed, config.random_land)
        )
        return FieldBank(fs, config, random=True)
    raise ValueError(f"field must be 'default', 'random' or an UncertaintyField; got {field!r}")


#: Doubles an episode's field and endpoints consume (:func:`draw_endpoints`).
ENDPOINT_DRAWS = 5


def field_index(u: FloatArray, bank: FieldBank) -> int:
    """The field of an episode from its endpoint draws ``u`` (:func:`draw_endpoints`)."""
    return min(int(u[0] * bank.size), bank.size - 1)


def draw_field(rng: np.random.Generator, bank: FieldBank) -> int:
    """The field index of :func:`draw_endpoints`, consuming the same draws, for an env
    whose endpoints are fixed (the drawn ones would be discarded)."""
    return field_index(rng.random(ENDPOINT_DRAWS), bank)


def draw_endpoints(
    rng: np.random.Generator, bank: FieldBank, config: InformativeConfig, index: int | None = None
) -> tuple[int, FloatArray, FloatArray]:
    """Field index (``index`` if given), start and end of a random episode. Always
    consumes :data:`ENDPOINT_DRAWS` doubles ``u``.

    Endpoints keep :data:`RANDOM_ENDPOINT_MARGIN` from the box edge and are
    ``random_min_distance..random_max_distance`` apart. On a field without land: the start
    uniform, the end at a uniform distance in a uniform direction, reflected back into the
    box (and clipped as a last resort), from ``u[1:]``. On a field with land: each a dock
    (chance ``config.random_dock``) or a point in water, redrawn until a water path joins them
    (:func:`~auv_gym.envs.informative_water.draw_connected`, from a generator seeded by
    ``u[1:]``).
    """
    u = rng.random(ENDPOINT_DRAWS)
    index = field_index(u, bank) if index is None else int(index)
    x0, x1, y0, y1 = bank.bounds
    m = RANDOM_ENDPOINT_MARGIN
    lo, hi = np.array([x0 + m, y0 + m]), np.array([x1 - m, y1 - m])
    dist = (config.random_min_distance, config.random_max_distance)
    if bank.fields[index].land.any():
        child = np.random.default_rng(np.frombuffer(u[1:].tobytes(), dtype=np.uint32))
        s, e = draw_connected(child, bank.water(index), (lo, hi), dist, config.random_dock)
        return index, s, e
    start = lo + u[1:3] * (hi - lo)
    d = dist[0] + u[3] * (dist[1] - dist[0])
    a = 2.0 * math.pi * u[4]
    end = reflect_into(start + d * np.array([math.cos(a), math.sin(a)]), lo, hi)
    return index, start, end
