"""Tests of auv_gym.fields: interpolation, land mask, loaders, the shipped default field."""

from __future__ import annotations

import os

import numpy as np
import pytest

from auv_gym.fields import (
    CALIFORNIA_BOX,
    UncertaintyField,
    make_california_field,
)


def _bilinear_field(lon: np.ndarray, lat: np.ndarray) -> tuple[UncertaintyField, object]:
    """A field sampling f = 1 + 2x - 3y + 0.5xy, which bilinear interpolation reproduces."""

    def f(x, y):
        return 1.0 + 2.0 * x - 3.0 * y + 0.5 * x * y

    x, y = np.meshgrid(lon, lat)
    return UncertaintyField(lon, lat, f(x, y)), f


def test_interpolation_is_exact_for_bilinear_functions_on_uniform_and_nonuniform_grids():
    rng = np.random.default_rng(0)
    for lon in (np.linspace(-3.0, 2.0, 11), np.array([-3.0, -2.5, -1.0, 0.2, 0.3, 2.0])):
        lat = np.array([1.0, 1.7, 2.0, 3.5])
        field, f = _bilinear_field(lon, lat)
        pts = rng.uniform([lon[0], lat[0]], [lon[-1], lat[-1]], size=(500, 2))
        np.testing.assert_allclose(field(pts), f(pts[:, 0], pts[:, 1]), rtol=1e-12, atol=1e-12)
        # grid nodes and corners exactly
        np.testing.assert_allclose(field(np.array([lon[-1], lat[-1]])), f(lon[-1], lat[-1]))
        scalar, vector = field.scalar_function(), field.vector_function()
        np.testing.assert_allclose([scalar(a, b) for a, b in pts], field(pts), rtol=1e-13)
        np.testing.assert_allclose(vector(pts[:, 0], pts[:, 1]), field(pts), rtol=1e-13)


def test_points_outside_the_grid_get_the_fill_value_and_shapes_broadcast():
    field, _ = _bilinear_field(np.linspace(0, 1, 5), np.linspace(0, 1, 4))
    out = field(np.array([[[-0.1, 0.5], [0.5, 1.2]], [[0.5, 0.5], [2.0, 2.0]]]))
    assert out.shape == (2, 2)
    assert out[0, 0] == 0.0 and out[0, 1] == 0.0 and out[1, 1] == 0.0 and out[1, 0] != 0.0
    assert field.scalar_function()(-0.1, 0.5) == 0.0
    with pytest.raises(ValueError, match="points"):
        field(np.zeros((3, 3)))


def _brute_force(field: UncertaintyField, x: float, y: float) -> tuple[float, bool]:
    """R and land at one point by the documented rule, written out with plain loops."""
    lon, lat = field.lon.tolist(), field.lat.tolist()
    if not (lon[0] <= x <= lon[-1] and lat[0] <= y <= lat[-1]):
        return field.fill_value, False
    i = max(k for k in range(len(lon) - 1) if lon[k] <= x) if x < lon[-1] else len(lon) - 2
    j = max(k for k in range(len(lat) - 1) if lat[k] <= y) if y < lat[-1] else len(lat) - 2
    tx = (x - lon[i]) / (lon[i + 1] - lon[i])
    ty = (y - lat[j]) / (lat[j + 1] - lat[j])
    v = field.values
    r = (1 - tx) * (1 - ty) * v[j, i] + tx * (1 - ty) * v[j, i + 1]
    r += (1 - tx) * ty * v[j + 1, i] + tx * ty * v[j + 1, i + 1]
    return float(r), bool(field.land[j + (ty >= 0.5), i + (tx >= 0.5)])


@pytest.mark.parametrize(
    "lon", [np.linspace(0.0, 3.0, 7), np.array([0.0, 0.2, 1.0, 1.1, 2.5, 3.0])], ids=["u", "nu"]
)
def test_every_query_follows_the_one_location_rule(lon):
    rng = np.random.default_rng(7)
    lat = np.array([-1.0, 0.0, 0.5, 2.0])
    field = UncertaintyField(
        lon, lat, rng.random((4, lon.size)), rng.random((4, lon.size)) < 0.4, fill_value=-2.0
    )
    nodes = np.stack(np.meshgrid(lon, lat), axis=-1).reshape(-1, 2)
    mids = np.stack(np.meshgrid(0.5 * (lon[1:] + lon[:-1]), lat), axis=-1).reshape(-1, 2)
    pts = np.concatenate(
        [
            rng.uniform([-0.5, -1.5], [3.5, 2.5], size=(300, 2)),
            nodes,
            mids,  # exactly halfway in lon: the nearest node rounds up
            [[np.inf, 0.0], [-np.inf, 0.0], [1.0, np.inf], [3.0 + 1e-12, 0.0]],
        ]
    )
    expected = [_brute_force(field, x, y) for x, y in pts]
    r_ref = np.array([e[0] for e in expected])
    land_ref = np.array([e[1] for e in expected])
    np.testing.assert_allclose(field(pts), r_ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(field.land_at(pts), land_ref)
    vector = field.vector_function()
    np.testing.assert_allclose(vector(pts[:, 0], pts[:, 1]), r_ref, rtol=1e-12, atol=1e-12)
    scalar, land = field.scalar_function(), field.scalar_land_function()
    np.testing.assert_allclose([scalar(x, y) for x, y in pts], r_ref, rtol=1e-12, atol=1e-12)
    assert [land(x, y) for x, y in pts] == land_ref.tolist()
    inside = field.contains(pts)
    assert inside.sum() == 300 - np.sum(r_ref[:300] == -2.0) + len(nodes) + len(mids)
    fast = field.vector_function(assume_inside=True)
    np.testing.assert_allclose(
        fast(pts[inside, 0], pts[inside, 1]), r_ref[inside], rtol=1e-12, atol=1e-12
    )


def test_land_at_uses_the_nearest_node_and_is_false_outside():
    lon, lat = np.arange(4.0), np.arange(3.0)
    land = np.zeros((3, 4), dtype=bool)
    land[1, 2] = True
    field = UncertaintyField(lon, lat, np.zeros((3, 4)), land)
    pts = np.array([[2.0, 1.0], [1.6, 1.4], [2.4, 0.6], [1.4, 1.0], [2.0, 1.6], [9.0, 1.0]])
    expected = [True, True, True, False, False, False]
    assert field.land_at(pts).tolist() == expected
    scalar = field.scalar_land_function()
    assert [scalar(a, b) for a, b in pts] == expected


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"values": np.zeros((3, 3))}, "values must have shape"),
        ({"lon": np.array([0.0, 2.0, 1.0, 3.0])}, "lon must be strictly increasing"),
        ({"values": np.full((3, 4), np.nan)}, "finite"),
        ({"land": np.zeros((4, 3), dtype=bool)}, "land must have shape"),
    ],
)
def test_constructor_rejects_bad_input_with_named_errors(kwargs, match):
    args = {"lon": np.arange(4.0), "lat": np.arange(3.0), "values": np.zeros((3, 4))}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        UncertaintyField(**args)


def test_npz_round_trip_preserves_arrays_and_metadata(tmp_path):
    rng = np.random.default_rng(1)
    land = rng.random((5, 6)) < 0.3
    field = UncertaintyField(
        np.linspace(0, 1, 6),
        np.linspace(2, 3, 5),
        rng.random((5, 6)),
        land,
        name="x",
        metadata={"a": [1, 2]},
    )
    path = tmp_path / "f.npz"
    field.to_npz(path)
    back = UncertaintyField.from_npz(path)
    np.testing.assert_array_equal(back.values, field.values)
    np.testing.assert_array_equal(back.land, land)
    np.testing.assert_array_equal(back.lon, field.lon)
    assert back.name == "x" and back.metadata == {"a": [1, 2]}
    assert os.listdir(tmp_path) == ["f.npz"]  # atomic: no temporary file left behind


def test_npz_with_missing_arrays_is_a_clear_error(tmp_path):
    path = tmp_path / "bad.npz"
    np.savez(path, lon=np.arange(3.0), values=np.zeros((2, 3)))
    with pytest.raises(ValueError, match="missing array"):
        UncertaintyField.from_npz(path)


def _save(path, **arrays):
    np.savez(path, **arrays)
    return path


_LON, _LAT = np.arange(4.0), np.arange(3.0)


def test_npz_reads_nan_on_land_nodes_as_zero_and_keeps_finite_land_values(tmp_path):
    vals = np.ones((3, 4))
    land = np.zeros((3, 4), bool)
    land[:, 0] = True
    vals[:, 0] = np.nan  # fill values on land, as ROMS-derived files hold
    vals[0, 1] = 0.7
    land[0, 1] = True  # a finite value on land is kept (exact round trip)
    path = _save(tmp_path / "f.npz", lon=_LON, lat=_LAT, values=vals, land=land)
    field = UncertaintyField.from_npz(path)
    np.testing.assert_array_equal(field.values[:, 0], 0.0)
    assert field.values[0, 1] == 0.7 and np.all(field.values[:, 2:] == 1.0)
    np.testing.assert_array_equal(field.land, land)


@pytest.mark.parametrize(
    ("arrays", "match"),
    [
        (
            {"values": np.ones((4, 3))},
            r"values must have shape \(ny, nx\) = \(3, 4\); got \(4, 3\)",
        ),
        ({"values": np.ones((3, 4)), "land": np.zeros((3, 5), bool)}, r"land has shape \(3, 5\)"),
        ({"values": np.where(np.eye(3, 4) > 0, np.nan, 1.0)}, r"non-finite at 3 sea node"),
        (
            {"values": np.where(np.eye(3, 4) > 0, np.inf, 1.0), "land": np.eye(3, 4, k=1) > 0},
            r"non-finite at 3 sea node",
        ),
        ({"values": np.ones((3, 4)), "meta": np.array("{bad json")}, "meta is not valid JSON"),
        ({"values": np.ones((3, 4)), "meta": np.array("[1, 2]")}, "meta must be a JSON object"),
        ({"values": np.ones((3, 4)), "meta": np.arange(2)}, "meta must be a JSON string"),
    ],
)
def test_npz_with_bad_contents_is_a_clear_error_naming_the_file(tmp_path, arrays, match):
    path = _save(tmp_path / "bad.npz", lon=_LON, lat=_LAT, **arrays)
    with pytest.raises(ValueError, match=match) as info:
        UncertaintyField.from_npz(path)
    assert str(path) in str(info.value)


def test_a_file_that_is_not_an_npz_archive_is_a_clear_error(tmp_path):
    path = tmp_path / "f.npz"
    path.write_bytes(b"garbage, not a zip archive")
    with pytest.raises(ValueError, match=r"is not an \.npz archive") as info:
        UncertaintyField.from_npz(path)
    assert "pickle" not in str(info.value) and str(path) in str(info.value)
    np.save(tmp_path / "a.npy", np.ones(3))  # a .npy, not an .npz
    with pytest.raises(ValueError, match=r"is not an \.npz archive"):
        UncertaintyField.from_npz(tmp_path / "a.npy")
    good = _save(tmp_path / "g.npz", lon=_LON, lat=_LAT, values=np.ones((3, 4)))
    raw = good.read_bytes()
    (tmp_path / "cut.npz").write_bytes(raw[: len(raw) // 2])
    with pytest.raises(ValueError, match="damaged or unreadable"):
        UncertaintyField.from_npz(tmp_path / "cut.npz")
    with pytest.raises(FileNotFoundError):
        UncertaintyField.from_npz(tmp_path / "missing.npz")


_NAN_PTS = np.array([[0.5, 0.5], [np.nan, 0.5]])
_NAN_QUERIES = {
    "__call__": lambda f: f(_NAN_PTS),
    "land_at": lambda f: f.land_at(_NAN_PTS),
    "contains": lambda f: f.contains(_NAN_PTS),
    "scalar lon": lambda f: f.scalar_function()(float("nan"), 0.5),
    "scalar lat": lambda f: f.scalar_function()(0.5, float("nan")),
    "scalar land": lambda f: f.scalar_land_function()(float("nan"), 0.5),
    "vector": lambda f: f.vector_function()(_NAN_PTS[:, 0], _NAN_PTS[:, 1]),
}


@pytest.mark.parametrize("query", list(_NAN_QUERIES))
@pytest.mark.parametrize(
    "lon", [np.arange(3.0), np.array([0.0, 1.0, 3.0])], ids=["uniform", "nonuniform"]
)
def test_every_query_rejects_nan_points_naming_points(query, lon):
    field = UncertaintyField(lon, np.arange(2.0), np.ones((2, 3)))
    with pytest.raises(ValueError, match="points must not contain NaN"):
        _NAN_QUERIES[query](field)
    # Finite points outside the grid still get the fill value in every form.
    assert field.scalar_function()(-1.0, 0.5) == 0.0
    assert field.vector_function()(np.array([-1.0]), np.array([0.5]))[0] == 0.0
    assert field(np.array([-1.0, 0.5])) == 0.0


def test_default_field_is_the_synthetic_california_current_field():
    field = UncertaintyField.default()
    assert field.bounds == CALIFORNIA_BOX
    assert field.metadata["synthetic"] is True
    # the real coastline: inland at 121.5°W 37°N, open sea at 123°W 37°N
    assert field.land_at(np.array([[-121.5, 37.0], [-123.0, 37.0]])).tolist() == [True, False]
    assert np.all(field.values[field.land] == 0.0)
    peak = field.peak
    assert -124.0 < peak[0] < -122.5 and 36.5 < peak[1] < 37.5 and not field.land_at(peak)
    start, end = np.array(field.metadata["start"]), np.array(field.metadata["end"])
    assert field.land_at(np.stack([start, end])).all()
    # on the coast: a sea node within 0.05° to the west
    assert not field.land_at(np.stack([start, end]) - [0.05, 0.0]).any()
    # mostly flat with one concentrated region: 75% of the sea below a tenth of the peak,
    # under 5% of it above half the peak
    sea = field.values[~field.land]
    assert np.quantile(sea, 0.75) < 0.1 * sea.max()
    assert np.mean(sea > 0.5 * sea.max()) < 0.05


def test_default_field_is_reproduced_by_its_recipe():
    shipped = UncertaintyField.default()

    def is_land(lat, lon):  # the shipped mask, standing in for global-land-mask
        return shipped.land_at(np.stack([lon, lat], axis=-1))

    made = make_california_field(is_land=is_land)
    np.testing.assert_array_equal(made.land, shipped.land)
    np.testing.assert_allclose(made.values, shipped.values, rtol=1e-6, atol=1e-7)  # float32 file
    assert made.metadata["start"] == shipped.metadata["start"]
    assert made.metadata["end"] == shipped.metadata["end"]


def test_gaussian_bumps_match_their_formula():
    lon, lat = np.linspace(0, 4, 41), np.linspace(0, 3, 31)
    field = UncertaintyField.from_gaussians(
        lon, lat, [[1.0, 1.0], [3.0, 2.0]], [1.0, 0.5], [0.3, 0.5]
    )
    p = np.array([1.0, 2.0])
    expected = np.exp(-1.0 / (2 * 0.09)) + 0.5 * np.exp(-4.0 / (2 * 0.25))
    np.testing.assert_allclose(field(p), expected, rtol=1e-12)


def test_random_peaks_fields_have_separated_peaks_and_are_seeded():
    from auv_gym.fields import random_peaks_field

    a = random_peaks_field(np.random.default_rng(5))
    b = random_peaks_field(np.random.default_rng(5))
    np.testing.assert_array_equal(a.values, b.values)
    c = np.array(a.metadata["centers"])
    d = np.hypot(*(c[:, None] - c[None]).transpose(2, 0, 1))
    assert c.shape == (4, 2) and d[np.triu_indices(4, 1)].min() >= 2.5
    # bilinear error at a peak <= (h/2)^2 / (2 sigma^2) ~ 1.3e-3 relative
    np.testing.assert_allclose(a(c), a.metadata["heights"], rtol=3e-3)
