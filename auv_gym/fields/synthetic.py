"""Synthetic fields: the stand-in for the paper's ROMS field shipped as the default, and
random multi-peak benchmark fields."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from auv_gym.fields.field import MAX_FIELD_BYTES, BoolArray, FloatArray, UncertaintyField
from auv_gym.validation import as_real, check_int, check_memory, check_range

#: Provenance defaults of the shipped synthetic field (``scripts/make_default_field.py``).
CALIFORNIA_BOX = (-126.0, -121.0, 34.0, 40.0)
CALIFORNIA_RESOLUTION = 0.025
CALIFORNIA_SEED = 2012
#: Height of the paper's added "small Gaussian of covariance 50", relative to the peak of
#: the concentrated region (the paper does not give it; docs/MODEL.md §1 makes it a parameter).
CALIFORNIA_TILT_HEIGHT = 0.05
#: Covariance of that Gaussian, deg² (paper: 50, read literally as 50·I).
CALIFORNIA_TILT_COVARIANCE = 50.0
#: Latitudes of the coastal start and end points (Fig. 3: both on the coast).
CALIFORNIA_ENDPOINT_LATS = (36.5, 38.0)


def _coast_node(lon: FloatArray, lat: FloatArray, land: BoolArray, at_lat: float) -> list[float]:
    """Westernmost land node of the row nearest ``at_lat`` whose east neighbour is land too
    (so a one-node island or rock is not taken for the coast)."""
    j = int(np.argmin(np.abs(lat - at_lat)))
    row = land[j]
    both = row[:-1] & row[1:]
    if not both.any():
        raise ValueError(f"no coastline in the grid row at latitude {lat[j]:.3f}")
    i = int(np.argmax(both))
    return [float(lon[i]), float(lat[j])]


def _california_base(x: FloatArray, y: FloatArray, resolution: float, seed: int) -> FloatArray:
    """``B + C`` of :func:`make_california_field` at the nodes ``(x, y)`` (lon, lat)."""
    from scipy.ndimage import gaussian_filter

    rng = np.random.default_rng(seed)
    relief = gaussian_filter(rng.standard_normal(x.shape), sigma=0.5 / resolution, mode="reflect")
    relief = (relief - relief.min()) / (relief.max() - relief.min())
    background = 0.02 + 0.03 * relief
    core = np.exp(-0.5 * (((x + 123.4) / 0.45) ** 2 + ((y - 37.0) / 0.25) ** 2))
    lobe = 0.5 * np.exp(-0.5 * ((x + 124.0) ** 2 + (y - 36.6) ** 2) / 0.2**2)
    out: FloatArray = background + core + lobe
    return out


def make_california_field(
    *,
    resolution: float = CALIFORNIA_RESOLUTION,
    seed: int = CALIFORNIA_SEED,
    tilt_height: float = CALIFORNIA_TILT_HEIGHT,
    tilt_covariance: float = CALIFORNIA_TILT_COVARIANCE,
    is_land: Callable[[FloatArray, FloatArray], BoolArray] | None = None,
) -> UncertaintyField:
    """Build the synthetic stand-in for the paper's ROMS field (what ``default()`` loads).

    On :data:`CALIFORNIA_BOX` (126°W–121°W, 34°N–40°N) at ``resolution`` degrees:

    ``R = B(p) + C(p) + T(p)`` at sea nodes, ``R = 0`` on land, where

    - ``B`` -- flat background 0.02 plus a weak smooth random relief of amplitude 0.03
      (white noise from ``np.random.default_rng(seed)`` smoothed by a Gaussian filter of
      0.5° standard deviation, rescaled to [0, 1]);
    - ``C`` -- the concentrated region offshore near 37°N: an anisotropic Gaussian of
      height 1 at (123.4°W, 37.0°N), standard deviations 0.45° (lon) and 0.25° (lat), and a
      weaker lobe of height 0.5 at (124.0°W, 36.6°N), standard deviation 0.2°;
    - ``T`` -- the paper's added Gaussian of covariance ``tilt_covariance``·I (50 deg²)
      centred on the peak of ``B + C``, of height ``tilt_height`` (0.05).

    Land is ``is_land(lat, lon)`` at the nodes, by default ``global_land_mask.globe.is_land``
    (the ``data`` extra). The metadata hold the recipe and the coastal start/end points at
    latitudes :data:`CALIFORNIA_ENDPOINT_LATS` (westernmost land node of those rows).
    """
    if is_land is None:
        try:
            from global_land_mask import globe
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ImportError(
                "make_california_field needs global-land-mask: pip install 'auv_gym[data]'"
            ) from exc
        is_land = globe.is_land
    lon0, lon1, lat0, lat1 = CALIFORNIA_BOX
    lon = np.round(np.arange(lon0, lon1 + resolution / 2, resolution), 6)
    lat = np.round(np.arange(lat0, lat1 + resolution / 2, resolution), 6)
    x, y = np.meshgrid(lon, lat)
    base = _california_base(x, y, resolution, seed)
    land = np.asarray(is_land(y, x), dtype=bool)
    sea_base = np.where(land, -np.inf, base)
    jp, ip = np.unravel_index(int(np.argmax(sea_base)), base.shape)
    peak = (float(lon[ip]), float(lat[jp]))
    tilt = tilt_height * np.exp(-0.5 * ((x - peak[0]) ** 2 + (y - peak[1]) ** 2) / tilt_covariance)
    values = np.where(land, 0.0, base + tilt)
    meta = {
        "synthetic": True,
        "recipe": "auv_gym.fields.make_california_field",
        "resolution": resolution,
        "seed": seed,
        "tilt_height": tilt_height,
        "tilt_covariance": tilt_covariance,
        "tilt_center": list(peak),
        "land_source": "global-land-mask (GLOBE 1 km)"
        if is_land.__module__.startswith("global_land_mask")
        else is_land.__module__,
        "start": _coast_node(lon, lat, land, CALIFORNIA_ENDPOINT_LATS[0]),
        "end": _coast_node(lon, lat, land, CALIFORNIA_ENDPOINT_LATS[1]),
    }
    return UncertaintyField(lon, lat, values, land, name="california-synthetic", metadata=meta)


def random_peaks_field(
    rng: np.random.Generator,
    *,
    n_peaks: int = 4,
    box: tuple[float, float, float, float] = (0.0, 8.0, 0.0, 8.0),
    min_separation: float = 2.5,
    sigma: float = 0.4,
    heights: tuple[float, float] = (0.5, 1.0),
    resolution: float = 0.04,
    margin: float = 1.0,
) -> UncertaintyField:
    """A multi-peak benchmark field: ``n_peaks`` Gaussian bumps a few degrees apart.

    Centres uniform in ``box`` shrunk by ``margin``, redrawn until every pair is at least
    ``min_separation`` apart; heights uniform in ``heights``; common standard deviation
    ``sigma`` (degrees); no land. With the paper's ``D_R = 0.3`` a bump holds a handful of
    useful points, so a 15-point path has to choose which peaks to visit.
    """
    if not isinstance(rng, np.random.Generator):
        raise ValueError("rng must be a numpy.random.Generator")
    lo0, lo1, la0, la1, n_peaks, margin, resolution = _check_peaks(box, n_peaks, margin, resolution)
    sigma = check_range("sigma", sigma, 0.0, None, lo_open=True)
    min_separation = check_range("min_separation", min_separation, 0.0, None)
    heights = _check_heights(heights)
    for _ in range(10_000):
        c = rng.uniform(
            [lo0 + margin, la0 + margin], [lo1 - margin, la1 - margin], size=(n_peaks, 2)
        )
        d = np.hypot(*(c[:, None, :] - c[None, :, :]).transpose(2, 0, 1))
        if n_peaks < 2 or d[np.triu_indices(n_peaks, 1)].min() >= min_separation:
            break
    else:
        raise ValueError(f"cannot place {n_peaks} peaks {min_separation} apart in {box}")
    h = rng.uniform(*heights, size=n_peaks)
    lon = np.round(np.arange(lo0, lo1 + resolution / 2, resolution), 9)
    lat = np.round(np.arange(la0, la1 + resolution / 2, resolution), 9)
    return UncertaintyField.from_gaussians(
        lon, lat, c, h, np.full(n_peaks, sigma), name="random-peaks"
    )


def _check_peaks(
    box: Any, n_peaks: Any, margin: Any, resolution: Any
) -> tuple[float, float, float, float, int, float, float]:
    """``box`` (lon0 < lon1, lat0 < lat1, finite), ``n_peaks >= 1``, ``margin`` in
    ``[0, half the box's narrower side)`` and ``resolution > 0`` with a grid small enough
    for :data:`MAX_FIELD_BYTES` (checked before any axis is built)."""
    try:
        lo0, lo1, la0, la1 = (as_real("box", v) for v in box)
    except (TypeError, ValueError):
        raise ValueError(f"box must be 4 reals (lon0, lon1, lat0, lat1); got {box!r}") from None
    if not (all(map(math.isfinite, (lo0, lo1, la0, la1))) and lo0 < lo1 and la0 < la1):
        raise ValueError(f"box must be finite with lon0 < lon1 and lat0 < lat1; got {box!r}")
    n_peaks = check_int("n_peaks", n_peaks, 1)
    margin = check_range("margin", margin, 0.0, min(lo1 - lo0, la1 - la0) / 2, hi_open=True)
    resolution = check_range("resolution", resolution, 0.0, None, lo_open=True)
    nx, ny = ((hi - lo) / resolution + 1.5 for lo, hi in ((lo0, lo1), (la0, la1)))
    check_memory("resolution, box, n_peaks", 8.0 * nx * ny * (2 * n_peaks + 4),
                 MAX_FIELD_BYTES, f"{ny:.3g} x {nx:.3g} nodes x ({n_peaks} peaks x 2 + 4) float64")  # fmt: skip
    return lo0, lo1, la0, la1, n_peaks, margin, resolution


def _check_heights(heights: Any) -> tuple[float, float]:
    try:
        lo, hi = (as_real("heights", v) for v in heights)
    except (TypeError, ValueError):
        raise ValueError(f"heights must be 2 reals (low, high); got {heights!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo <= hi):
        raise ValueError(f"heights must be finite with 0 <= low <= high; got {heights!r}")
    return lo, hi
