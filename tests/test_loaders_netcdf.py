"""UncertaintyField.from_netcdf: ROMS-style files, the optional mask, and damaged files."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from auv_gym.fields import UncertaintyField


def _write_roms(path, *, values=None, curvilinear=False, drop=None, flip=False):
    lon = np.linspace(-125.0, -122.0, 7)
    lat = np.linspace(35.0, 38.0, 5)
    if flip:
        lat = lat[::-1]
    lon2, lat2 = np.meshgrid(lon, lat)
    if curvilinear:
        lon2 = lon2 + 0.1 * lat2
    mask = np.ones((5, 7))
    mask[:, -2:] = 0.0  # land to the east
    vals = 1.0 + lon2 + 2.0 * lat2 if values is None else values
    vals = np.where(mask > 0, vals, np.nan)  # ROMS stores fill values on land
    ds = xr.Dataset(
        {
            "lon_rho": (("eta_rho", "xi_rho"), lon2),
            "lat_rho": (("eta_rho", "xi_rho"), lat2),
            "mask_rho": (("eta_rho", "xi_rho"), mask),
            "transport_err": (("ocean_time", "eta_rho", "xi_rho"), vals[None]),
        }
    )
    if drop:
        ds = ds.drop_vars(drop)
    ds.to_netcdf(path, engine="scipy", format="NETCDF3_64BIT")
    return lon, lat, vals, mask


@pytest.mark.parametrize("flip", [False, True])
def test_roms_netcdf_round_trip_zeroes_land_and_orders_latitude(tmp_path, flip):
    path = tmp_path / "roms.nc"
    lon, lat, vals, mask = _write_roms(path, flip=flip)
    field = UncertaintyField.from_netcdf(path, variable="transport_err")
    order = slice(None, None, -1) if flip else slice(None)
    np.testing.assert_allclose(field.lon, lon)
    np.testing.assert_allclose(field.lat, lat[order])
    np.testing.assert_array_equal(field.land, (mask == 0)[order])
    np.testing.assert_allclose(field.values, np.nan_to_num(vals, nan=0.0)[order])
    assert np.all(np.diff(field.lat) > 0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"curvilinear": True}, "curvilinear"),
        ({"values": np.full((5, 7), np.inf)}, "non-finite"),
    ],
)
def test_bad_roms_files_give_clear_errors(tmp_path, kwargs, match):
    path = tmp_path / "bad.nc"
    _write_roms(path, **kwargs)
    with pytest.raises(ValueError, match=match):
        UncertaintyField.from_netcdf(path, variable="transport_err")


def test_the_mask_is_optional_and_a_named_mask_is_required(tmp_path):
    path = tmp_path / "nomask.nc"
    lon, lat, vals, mask = _write_roms(path, values=np.full((5, 7), 2.5), drop=["mask_rho"])
    # Default: no mask_rho in the file, so every node is sea; the NaN the writer put on the
    # (former) land columns is then a non-finite value at a sea node.
    with pytest.raises(ValueError, match="non-finite values at sea nodes") as info:
        UncertaintyField.from_netcdf(path, variable="transport_err")
    assert str(path) in str(info.value)
    with pytest.raises(ValueError, match=r"missing variable\(s\) \['mask_rho'\]"):
        UncertaintyField.from_netcdf(path, variable="transport_err", mask="mask_rho")
    ds = xr.Dataset(
        {
            "lon_rho": (("eta_rho", "xi_rho"), np.meshgrid(lon, lat)[0]),
            "lat_rho": (("eta_rho", "xi_rho"), np.meshgrid(lon, lat)[1]),
            "transport_err": (("eta_rho", "xi_rho"), np.full((5, 7), 2.5)),
        }
    )
    ds.to_netcdf(path, engine="scipy")
    field = UncertaintyField.from_netcdf(path, variable="transport_err")
    assert not field.land.any() and np.all(field.values == 2.5)
    # mask=None ignores a mask the file does have.
    with_mask = tmp_path / "mask.nc"
    _write_roms(with_mask, values=np.full((5, 7), 2.5))
    with pytest.raises(ValueError, match="non-finite"):  # the land NaN are then at sea
        UncertaintyField.from_netcdf(with_mask, variable="transport_err", mask=None)
    assert UncertaintyField.from_netcdf(with_mask, variable="transport_err").land.sum() == 10


@pytest.mark.parametrize(
    "damage",
    [
        lambda raw: raw[: len(raw) // 2],
        lambda raw: raw[:40],
        lambda raw: b"CDF\x02" + bytes(range(256)) * 4,
        lambda raw: raw[:8] + b"\xff" * 32 + raw[40:],
        lambda raw: b"",
    ],
    ids=["half", "header only", "garbage after magic", "garbled header", "empty"],
)
@pytest.mark.filterwarnings("ignore:Cannot close a netcdf_file:RuntimeWarning")
def test_a_truncated_or_garbled_netcdf_is_a_value_error_naming_the_file(tmp_path, damage):
    good = tmp_path / "roms.nc"
    _write_roms(good)
    bad = tmp_path / "bad.nc"
    bad.write_bytes(damage(good.read_bytes()))
    with pytest.raises(ValueError) as info:
        UncertaintyField.from_netcdf(bad, variable="transport_err")
    assert type(info.value) is ValueError and str(bad) in str(info.value)
    with pytest.raises(FileNotFoundError):
        UncertaintyField.from_netcdf(tmp_path / "missing.nc", variable="transport_err")


def test_roms_file_with_mismatched_shapes_is_a_clear_error(tmp_path):
    lon2, lat2 = np.meshgrid(np.linspace(0, 1, 4), np.linspace(0, 1, 3))
    ds = xr.Dataset(
        {
            "lon_rho": (("eta_rho", "xi_rho"), lon2),
            "lat_rho": (("eta_rho", "xi_rho"), lat2),
            "mask_rho": (("eta_rho", "xi_rho"), np.ones((3, 4))),
            "err": (("eta_v", "xi_v"), np.zeros((2, 4))),
        }
    )
    path = tmp_path / "shape.nc"
    ds.to_netcdf(path, engine="scipy")
    with pytest.raises(ValueError, match="must match"):
        UncertaintyField.from_netcdf(path, variable="err")
