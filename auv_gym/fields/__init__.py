"""Uncertainty-reduction fields ``R(p)`` (docs/MODEL.md §1).

``R(p)``, ``p = (lon, lat)`` in degrees, is the squared-error reduction of an ocean-model
estimate obtained by observing point ``p``. In Anderson et al. (2012) it comes from ROMS
4D-Var data assimilation and is linearly interpolated between grid nodes; here it is an
:class:`UncertaintyField` on a rectilinear lon/lat grid with a boolean land mask, with

- bilinear interpolation ``field(points)`` for points of shape ``(..., 2)`` as (lon, lat),
  and ``fill_value`` (default 0: nothing is learnt where there is no model) outside the grid;
- :meth:`UncertaintyField.default` -- the synthetic California Current field shipped in
  ``auv_gym/data/default_field.npz`` (made by ``scripts/make_default_field.py``; see that
  script and :data:`DEFAULT_FIELD_FILE` for how);
- loaders for real data: :meth:`UncertaintyField.from_netcdf` (ROMS-style: ``lon_rho``,
  ``lat_rho``, ``mask_rho``; through xarray) and :meth:`UncertaintyField.from_npz`.

Loaders read ``R = 0`` on land nodes: :meth:`~UncertaintyField.from_netcdf` on every land
node (ROMS stores fill values there), :meth:`~UncertaintyField.from_npz` where a land node
holds a non-finite value (finite ones are kept, so ``to_npz``/``from_npz`` round-trips). A
non-finite value at a sea node, a missing variable, mismatched shapes or an unreadable file
raise ``ValueError`` naming the file. NaN query points raise ``ValueError`` naming
``points`` in every query (``__call__``, ``land_at``, the scalar and vector functions).

Modules: :mod:`~auv_gym.fields.loaders` (file formats), :mod:`~auv_gym.fields.field` (the
class and its one grid-location rule) and :mod:`~auv_gym.fields.synthetic` (the shipped
synthetic field and benchmark fields), in that import order.
"""

from __future__ import annotations

from auv_gym.fields.coast import add_random_land, random_land_mask
from auv_gym.fields.field import DEFAULT_FIELD_FILE, BoolArray, FloatArray, UncertaintyField
from auv_gym.fields.synthetic import (
    CALIFORNIA_BOX,
    CALIFORNIA_ENDPOINT_LATS,
    CALIFORNIA_RESOLUTION,
    CALIFORNIA_SEED,
    CALIFORNIA_TILT_COVARIANCE,
    CALIFORNIA_TILT_HEIGHT,
    make_california_field,
    random_peaks_field,
)

__all__ = [
    "CALIFORNIA_BOX",
    "CALIFORNIA_ENDPOINT_LATS",
    "CALIFORNIA_RESOLUTION",
    "CALIFORNIA_SEED",
    "CALIFORNIA_TILT_COVARIANCE",
    "CALIFORNIA_TILT_HEIGHT",
    "DEFAULT_FIELD_FILE",
    "BoolArray",
    "FloatArray",
    "UncertaintyField",
    "add_random_land",
    "make_california_field",
    "random_land_mask",
    "random_peaks_field",
]
